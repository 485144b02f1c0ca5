//! The side bar's backend settings: oracle or ONNX, the model files (typed or picked in a
//! file dialog), the runtime and the execution provider, each change checked at once on
//! a thread as `roomlayout models` checks them, and remembered between runs (eframe
//! storage, [`super::Settings::backend`]).

use std::path::PathBuf;
use std::sync::mpsc::Receiver;

use eframe::egui::{self, Color32, RichText};

use super::RoomLayoutApp;
use super::jobs::DialogPurpose;
use crate::model::{
    Backend, ExecutionProvider, OnnxModels, OnnxOptions, PointmapModelFiles, RuntimeChoice,
};

/// The backend as chosen in the window (kept between runs).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct BackendSettings {
    /// The ONNX backend (else the oracle).
    pub onnx: bool,
    /// The pointmap network's `.onnx` (one graph, or the encoder of split graphs).
    pub pointmap_model: String,
    /// Split graphs' decoder (empty: one graph).
    pub pointmap_decoder: String,
    /// The detector's `.onnx` (empty: regions from the pointmaps).
    pub detector_model: String,
    /// Which runtime.
    pub runtime: RuntimeChoice,
    /// Where the models run.
    pub provider: ExecutionProvider,
}

impl BackendSettings {
    /// The run backend these settings give; an error says what is missing.
    pub fn backend(&self) -> Result<Backend, String> {
        if !self.onnx {
            return Ok(Backend::Oracle);
        }
        let path = |s: &str| {
            let t = s.trim();
            (!t.is_empty()).then(|| PathBuf::from(t))
        };
        let model = path(&self.pointmap_model)
            .ok_or("the ONNX backend needs a pointmap model (.onnx): type its path or pick it")?;
        let pointmap = match path(&self.pointmap_decoder) {
            Some(decoder) => PointmapModelFiles::Split {
                encoder: model,
                decoder,
            },
            None => PointmapModelFiles::Pair { model },
        };
        Ok(Backend::Onnx(OnnxModels {
            pointmap,
            detector: path(&self.detector_model),
            options: OnnxOptions {
                runtime: self.runtime,
                provider: self.provider,
                ..OnnxOptions::default()
            },
        }))
    }

    /// Settings showing `backend` (the one a session or the command line gave).
    pub fn from_backend(backend: &Backend) -> Self {
        match backend {
            Backend::Oracle => BackendSettings::default(),
            Backend::Onnx(m) => {
                let (model, decoder) = match &m.pointmap {
                    PointmapModelFiles::Pair { model } => {
                        (model.display().to_string(), String::new())
                    }
                    PointmapModelFiles::Split { encoder, decoder } => {
                        (encoder.display().to_string(), decoder.display().to_string())
                    }
                };
                BackendSettings {
                    onnx: true,
                    pointmap_model: model,
                    pointmap_decoder: decoder,
                    detector_model: m
                        .detector
                        .as_ref()
                        .map(|p| p.display().to_string())
                        .unwrap_or_default(),
                    runtime: m.options.runtime,
                    provider: m.options.provider,
                }
            }
        }
    }
}

/// A check's findings: a line per part (runtime, pointmap, detector), what it found or
/// why the part cannot be used.
pub type CheckLines = Vec<(String, Result<String, String>)>;

/// One model check: running, or its findings.
pub enum ModelCheckState {
    /// On its thread.
    Running(Receiver<Result<CheckLines, String>>),
    /// Done: a line per part (runtime, pointmap, detector) and whether it is usable.
    Done(CheckLines),
}

/// Checks the runtime and the models of `backend` as `roomlayout models` does (on the
/// caller's thread: seconds for full-size models).
fn check(backend: &Backend) -> Result<CheckLines, String> {
    let Backend::Onnx(models) = backend else {
        return Ok(Vec::new());
    };
    #[cfg(feature = "onnx")]
    {
        use crate::infer::onnx::{check_detector, check_pointmap, runtime};
        let options = &models.options;
        let runtime = runtime(options.runtime)
            .map(|r| match &r.warning {
                Some(w) => format!("{} ({w})", r.active.describe()),
                None => r.active.describe(),
            })
            .map_err(|e| e.to_string());
        let mut lines = vec![
            ("runtime".to_string(), runtime),
            (
                "pointmap model".to_string(),
                check_pointmap(&models.pointmap, options),
            ),
        ];
        if let Some(d) = &models.detector {
            lines.push(("detector model".to_string(), check_detector(d, options)));
        }
        Ok(lines)
    }
    #[cfg(not(feature = "onnx"))]
    {
        let _ = models;
        Err("this build has no ONNX backend: rebuild with the default `onnx` feature".into())
    }
}

impl RoomLayoutApp {
    /// Applies the backend settings to the run options and checks the models at once.
    pub(super) fn backend_changed(&mut self) {
        match self.settings.backend.backend() {
            Ok(backend) => {
                self.state.options.backend = backend.clone();
                self.model_check = match backend {
                    Backend::Oracle => None,
                    Backend::Onnx(_) => {
                        let work = move || check(&backend);
                        match super::background::spawn("roomlayout-model-check", work) {
                            Some(receiver) => Some(ModelCheckState::Running(receiver)),
                            None => Some(ModelCheckState::Done(vec![(
                                "check".into(),
                                Err("no thread could be started for the model check".into()),
                            )])),
                        }
                    }
                };
            }
            Err(e) => {
                self.state.options.backend = Backend::Oracle;
                self.model_check = Some(ModelCheckState::Done(vec![("models".into(), Err(e))]));
            }
        }
    }

    /// Takes a finished model check.
    pub(super) fn poll_model_check(&mut self) {
        if let Some(ModelCheckState::Running(receiver)) = &self.model_check {
            match receiver.try_recv() {
                Ok(Ok(lines)) => self.model_check = Some(ModelCheckState::Done(lines)),
                Ok(Err(e)) => {
                    self.model_check = Some(ModelCheckState::Done(vec![("models".into(), Err(e))]))
                }
                Err(std::sync::mpsc::TryRecvError::Empty) => {}
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    self.model_check = Some(ModelCheckState::Done(vec![(
                        "check".into(),
                        Err("the model check stopped without an answer".into()),
                    )]))
                }
            }
        }
    }

    /// Whether a model check is running.
    pub(super) fn model_check_pending(&self) -> bool {
        matches!(self.model_check, Some(ModelCheckState::Running(_)))
    }

    /// The backend part of the Settings section.
    pub(super) fn backend_ui(&mut self, ui: &mut egui::Ui) {
        let mut changed = false;
        ui.horizontal(|ui| {
            ui.label("backend");
            changed |= ui
                .radio_value(&mut self.settings.backend.onnx, false, "oracle")
                .on_hover_text("ground truth made to look like network output (needs a room with ground truth)")
                .changed();
            changed |= ui
                .radio_value(&mut self.settings.backend.onnx, true, "ONNX")
                .on_hover_text("the real networks as ONNX models")
                .changed();
        });
        if self.settings.backend.onnx {
            let rows = [
                (
                    "pointmap",
                    DialogPurpose::PointmapModel,
                    "DUSt3R / Plane-DUSt3R .onnx (or the encoder)",
                ),
                (
                    "decoder",
                    DialogPurpose::PointmapDecoder,
                    "split graphs' decoder .onnx (empty: one graph)",
                ),
                (
                    "detector",
                    DialogPurpose::DetectorModel,
                    "NonCuboid detector .onnx (empty: regions from the pointmaps)",
                ),
            ];
            for (name, purpose, tip) in rows {
                ui.horizontal(|ui| {
                    let label = ui.label(name);
                    let text = match purpose {
                        DialogPurpose::PointmapModel => &mut self.settings.backend.pointmap_model,
                        DialogPurpose::PointmapDecoder => {
                            &mut self.settings.backend.pointmap_decoder
                        }
                        _ => &mut self.settings.backend.detector_model,
                    };
                    let field = ui
                        .add(
                            egui::TextEdit::singleline(text)
                                .hint_text(".onnx path")
                                .desired_width(140.0)
                                .id_salt(("model path", name)),
                        )
                        .labelled_by(label.id)
                        .on_hover_text(tip);
                    if field.lost_focus() {
                        changed = true;
                    }
                    if ui
                        .button("…")
                        .on_hover_text(format!("pick the {name} model"))
                        .clicked()
                    {
                        self.pick_model(purpose, &format!("The {name} model (.onnx)"));
                    }
                });
            }
            egui::ComboBox::from_label("runtime")
                .selected_text(match self.settings.backend.runtime {
                    RuntimeChoice::Auto => "auto",
                    RuntimeChoice::Native => "native",
                    RuntimeChoice::Tract => "tract",
                })
                .show_ui(ui, |ui| {
                    for (r, n, tip) in [
                        (
                            RuntimeChoice::Auto,
                            "auto",
                            "native when its library is found, else tract",
                        ),
                        (
                            RuntimeChoice::Native,
                            "native",
                            "the ONNX Runtime library (pip install onnxruntime)",
                        ),
                        (RuntimeChoice::Tract, "tract", "pure Rust, CPU only"),
                    ] {
                        changed |= ui
                            .selectable_value(&mut self.settings.backend.runtime, r, n)
                            .on_hover_text(tip)
                            .changed();
                    }
                });
            egui::ComboBox::from_label("provider")
                .selected_text(match self.settings.backend.provider {
                    ExecutionProvider::Cpu => "CPU",
                    ExecutionProvider::Cuda => "CUDA",
                })
                .show_ui(ui, |ui| {
                    changed |= ui
                        .selectable_value(
                            &mut self.settings.backend.provider,
                            ExecutionProvider::Cpu,
                            "CPU",
                        )
                        .changed();
                    changed |= ui
                        .selectable_value(
                            &mut self.settings.backend.provider,
                            ExecutionProvider::Cuda,
                            "CUDA",
                        )
                        .on_hover_text("an NVIDIA GPU: the native runtime built with CUDA")
                        .changed();
                });
            if ui
                .button("Check")
                .on_hover_text("load each model and check its ports, as `roomlayout models` does")
                .clicked()
            {
                changed = true;
            }
        }
        if changed {
            self.backend_changed();
        }
        match &self.model_check {
            Some(ModelCheckState::Running(_)) => {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label("checking the models…");
                });
            }
            Some(ModelCheckState::Done(lines)) if self.settings.backend.onnx => {
                for (what, result) in lines {
                    let (text, colour) = match result {
                        Ok(ok) => (
                            format!("{what}: ok, {ok}"),
                            Color32::from_rgb(120, 200, 120),
                        ),
                        Err(e) => (format!("{what}: {e}"), Color32::from_rgb(255, 110, 90)),
                    };
                    ui.label(RichText::new(text).small().color(colour));
                }
            }
            _ => {}
        }
    }
}
