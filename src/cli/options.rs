//! Argument groups several subcommands share: the pipeline's options and the ONNX
//! models' (flags, environment, `models.json`), their parsers, and the progress spinner.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use super::console::Console;
use roomlayout::model::{DetectorSource, MergeMethod, OracleOptions, PoseSource, RunOptions};

/// Pipeline options shared by `run` and `eval`.
#[derive(clap::Args, Debug, Clone)]
pub(super) struct PipelineArgs {
    /// f1/f2 backend.
    #[arg(long, value_enum, default_value_t = Backend::Oracle)]
    backend: Backend,
    /// Where the plane regions come from: the backend's detector, or the pointmap alone.
    #[arg(long, value_enum, default_value_t = Detector::Backend)]
    detector: Detector,
    /// Oracle errors: `realistic` (the default: errs like the real networks), `easy` (the
    /// earlier mild model), `exact`, a level of the realistic model (`0.5`, `2`), or
    /// PROFILE:LEVEL (`easy:2`); see docs/oracle.md.
    #[arg(long, default_value = "realistic", value_parser = parse_noise)]
    noise: (roomlayout::model::NoiseProfile, f64),
    /// Sets one oracle error component to an absolute value, NAME=VALUE (repeatable), e.g.
    /// `--oracle-error bend_frac=0.05 --oracle-error wild_fraction=0`.
    #[arg(long = "oracle-error", value_name = "NAME=VALUE", value_parser = parse_oracle_error)]
    oracle_errors: Vec<(String, f64)>,
    /// Where the cameras come from: `align` (global alignment of the pair pointmaps), `gt`
    /// (the dataset's cameras, the paper's "GT pose" ablation), `colmap:DIR` (a COLMAP
    /// model's cameras, text or binary, matched to the photos by file name) or
    /// `realestate10k:FILE` (a RealEstate10K clip's cameras, matched to frames named by
    /// their timestamp); the last two for `run` only.
    #[arg(long, default_value = "align", value_parser = parse_poses)]
    poses: Poses,
    /// Which view pairs the pointmap network runs on: `auto` (complete up to 8 photos, else
    /// similar-12; swin-3 for a pairs file, which has no photos to compare), `complete`,
    /// `swin-K` (each with its next K, cyclically), `similar-K` (each with its K most
    /// similar photos, plus a spanning set) or `oneref[-ID]` (one reference with every
    /// other); both orders of each pair.
    #[arg(long, default_value = "auto", value_parser = roomlayout::model::PairGraph::parse)]
    graph: roomlayout::model::PairGraph,
    /// Wall clustering: the paper's greedy Algorithm 1 or the global minimum-cut partition.
    #[arg(long, value_enum, default_value_t = Merge::Greedy)]
    merge: Merge,
    /// Adam iterations of the alignment's refinement in DUSt3R's parametrisation (cameras,
    /// focal lengths and pair similarities; depths in closed form); 0 skips it.
    #[arg(long, default_value_t = roomlayout::align::global::AlignOptions::default().refine_iterations)]
    refine_iterations: usize,
    /// The aligned pointmaps on the cameras' rays (DUSt3R's depth maps) instead of the
    /// predictions' mean; see docs/pipeline.md#global-alignment for when it helps.
    #[arg(long)]
    points_on_rays: bool,
    /// With a box detector, also the planes the pointmap shows where no box is (walls the
    /// detector missed); see docs/evaluation.md#both-generators for what it gains and costs.
    #[arg(long)]
    unboxed_planes: bool,
    /// Seed of the oracle's noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    models: ModelArgs,
}

/// Where the ONNX models are and how they run (flags, else the environment, else
/// `$XDG_CONFIG_HOME/roomlayout/models.json`).
#[derive(clap::Args, Debug, Clone, Default)]
pub(super) struct ModelArgs {
    /// The pointmap network: one graph (img1, img2 → pts3d1, conf1, pts3d2, conf2), or the
    /// encoder when --pointmap-decoder is given.
    #[arg(long, env = "ROOMLAYOUT_POINTMAP_MODEL")]
    pub(super) pointmap_model: Option<PathBuf>,
    /// The decoder-and-heads graph of a split pointmap network.
    #[arg(long, env = "ROOMLAYOUT_POINTMAP_DECODER")]
    pub(super) pointmap_decoder: Option<PathBuf>,
    /// The NonCuboid plane detector (regions from its boxes; without it, from the pointmaps).
    #[arg(long, env = "ROOMLAYOUT_DETECTOR_MODEL")]
    pub(super) detector_model: Option<PathBuf>,
    /// ONNX runtime: native when found (else tract, with a warning), native, or tract.
    #[arg(long, value_enum, env = "ROOMLAYOUT_RUNTIME")]
    pub(super) runtime: Option<RuntimeArg>,
    /// Execution provider of the native runtime.
    #[arg(long, value_enum, env = "ROOMLAYOUT_EXECUTION_PROVIDER")]
    pub(super) execution_provider: Option<ProviderArg>,
    /// Pairs per run of a model with a dynamic batch size.
    #[arg(long)]
    pub(super) batch: Option<usize>,
    /// Split graphs: encode the next photo on a second thread while the decoder runs (each
    /// on half the cores); slower on 2 cores, meant for many cores or a GPU.
    #[arg(long)]
    pub(super) overlap_encoder: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum RuntimeArg {
    /// Native ONNX Runtime when found, else tract.
    Auto,
    /// Native ONNX Runtime (ORT_DYLIB_PATH, or the onnxruntime Python package).
    Native,
    /// tract, pure Rust.
    Tract,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ProviderArg {
    /// The CPU.
    Cpu,
    /// CUDA (native runtime with CUDA only).
    Cuda,
}

/// The config file's path: `$XDG_CONFIG_HOME/roomlayout/models.json`, else
/// `~/.config/roomlayout/models.json`.
pub(super) fn model_config_path() -> Option<PathBuf> {
    std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .map(|d| d.join("roomlayout").join("models.json"))
}

impl ModelArgs {
    /// Flags (and environment) over the config file.
    pub(super) fn resolved(&self) -> anyhow::Result<(ModelArgs, Option<PathBuf>)> {
        let path = model_config_path().filter(|p| p.is_file());
        let config = match &path {
            Some(p) => roomlayout::io::read_model_config(p)?,
            None => roomlayout::model::ModelConfig::default(),
        };
        Ok((
            ModelArgs {
                pointmap_model: self.pointmap_model.clone().or(config.pointmap_model),
                pointmap_decoder: self.pointmap_decoder.clone().or(config.pointmap_decoder),
                detector_model: self.detector_model.clone().or(config.detector_model),
                runtime: self.runtime.or(config.runtime.map(|r| match r {
                    roomlayout::model::RuntimeChoice::Auto => RuntimeArg::Auto,
                    roomlayout::model::RuntimeChoice::Native => RuntimeArg::Native,
                    roomlayout::model::RuntimeChoice::Tract => RuntimeArg::Tract,
                })),
                execution_provider: self.execution_provider.or(config.execution_provider.map(
                    |p| match p {
                        roomlayout::model::ExecutionProvider::Cpu => ProviderArg::Cpu,
                        roomlayout::model::ExecutionProvider::Cuda => ProviderArg::Cuda,
                    },
                )),
                batch: self.batch.or(config.batch),
                overlap_encoder: self.overlap_encoder || config.overlap_encoder.unwrap_or(false),
            },
            path,
        ))
    }

    pub(super) fn onnx_options(&self) -> roomlayout::model::OnnxOptions {
        use roomlayout::model::{ExecutionProvider, OnnxOptions, RuntimeChoice};
        let defaults = OnnxOptions::default();
        OnnxOptions {
            runtime: match self.runtime {
                None | Some(RuntimeArg::Auto) => RuntimeChoice::Auto,
                Some(RuntimeArg::Native) => RuntimeChoice::Native,
                Some(RuntimeArg::Tract) => RuntimeChoice::Tract,
            },
            provider: match self.execution_provider {
                None | Some(ProviderArg::Cpu) => ExecutionProvider::Cpu,
                Some(ProviderArg::Cuda) => ExecutionProvider::Cuda,
            },
            batch: self.batch.unwrap_or(defaults.batch),
            overlap_encoder: self.overlap_encoder,
        }
    }

    /// The ONNX backend's models; an error naming where to set the pointmap model when
    /// there is none.
    pub(super) fn onnx_models(&self) -> anyhow::Result<roomlayout::model::OnnxModels> {
        use roomlayout::model::{OnnxModels, PointmapModelFiles};
        let (m, _) = self.resolved()?;
        let Some(model) = m.pointmap_model.clone() else {
            anyhow::bail!(
                "--backend onnx needs a pointmap model: --pointmap-model FILE.onnx, ROOMLAYOUT_POINTMAP_MODEL, or \"pointmap_model\" in {}",
                model_config_path()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "$XDG_CONFIG_HOME/roomlayout/models.json".into())
            );
        };
        Ok(OnnxModels {
            pointmap: match m.pointmap_decoder.clone() {
                Some(decoder) => PointmapModelFiles::Split {
                    encoder: model,
                    decoder,
                },
                None => PointmapModelFiles::Pair { model },
            },
            detector: m.detector_model.clone(),
            options: m.onnx_options(),
        })
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Backend {
    /// Ground truth of a Structured3D-format room made to look like network output.
    Oracle,
    /// The real networks as ONNX models (--pointmap-model; regions from the pointmaps).
    Onnx,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Detector {
    /// The backend's plane detector as NonCuboid gives it: boxes turned into regions on the pointmaps (the oracle: boxes from the ground truth with NonCuboid-like errors; ONNX: the detector model)
    Backend,
    /// The oracle's masks: the dataset's labels with mask errors, as regions
    Masks,
    /// Plane regions found in each view's own pointmap.
    Pointmap,
}

/// `--poses`.
#[derive(Clone, Debug)]
pub(super) enum Poses {
    /// The dataset's cameras (the paper's "GT pose" ablation).
    Gt,
    /// Global alignment of the pair pointmaps.
    Align,
    /// The cameras of the COLMAP model in this folder.
    Colmap(PathBuf),
    /// The cameras of a RealEstate10K camera file.
    RealEstate10k(PathBuf),
}

/// `--poses`: `align`, `gt` or `colmap:DIR`.
fn parse_poses(text: &str) -> Result<Poses, String> {
    match text {
        "align" => Ok(Poses::Align),
        "gt" => Ok(Poses::Gt),
        _ => match text.split_once(':') {
            Some(("colmap", dir)) if !dir.is_empty() => Ok(Poses::Colmap(PathBuf::from(dir))),
            Some(("realestate10k", file)) if !file.is_empty() => {
                Ok(Poses::RealEstate10k(PathBuf::from(file)))
            }
            _ => Err(format!(
                "`{text}`: expected align, gt, colmap:DIR (a folder with cameras, images and \
                 points3D as .bin or .txt) or realestate10k:FILE (a clip's camera file)"
            )),
        },
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Merge {
    /// The paper's Algorithm 1.
    Greedy,
    /// Recursive minimum cut of the compatibility graph.
    Global,
}

/// `--noise`: a profile, a level of the realistic profile, or PROFILE:LEVEL.
pub(super) fn parse_noise(text: &str) -> Result<(roomlayout::model::NoiseProfile, f64), String> {
    use roomlayout::model::NoiseProfile;
    let (profile, level) = match text.split_once(':') {
        Some((p, l)) => (p, Some(l)),
        None => (text, None),
    };
    let profile = match profile.trim() {
        "realistic" => NoiseProfile::Realistic,
        "easy" => NoiseProfile::Easy,
        "exact" if level.is_none() => return Ok((NoiseProfile::Realistic, 0.0)),
        number if level.is_none() => {
            let level: f64 = number.parse().map_err(|_| {
                format!(
                    "{text:?}: expected realistic, easy, exact, a level (e.g. 0.5) or PROFILE:LEVEL"
                )
            })?;
            return check_level(level).map(|l| (NoiseProfile::Realistic, l));
        }
        other => return Err(format!("{other:?}: the profiles are realistic and easy")),
    };
    let level = match level {
        None => 1.0,
        Some(l) => l
            .trim()
            .parse()
            .map_err(|_| format!("{text:?}: the level {l:?} is not a number"))?,
    };
    check_level(level).map(|l| (profile, l))
}

fn check_level(level: f64) -> Result<f64, String> {
    if level.is_finite() && level >= 0.0 {
        Ok(level)
    } else {
        Err(format!(
            "the noise level must be a finite number ≥ 0, got {level}"
        ))
    }
}

/// `--oracle-error NAME=VALUE`.
pub(super) fn parse_oracle_error(text: &str) -> Result<(String, f64), String> {
    roomlayout::infer::oracle::errors::parse_override(text).map_err(|e| e.to_string())
}

impl PipelineArgs {
    /// The cameras `--poses colmap:DIR` or `realestate10k:FILE` names.
    pub(super) fn known_poses(&self) -> Option<&Poses> {
        match &self.poses {
            Poses::Colmap(_) | Poses::RealEstate10k(_) => Some(&self.poses),
            Poses::Gt | Poses::Align => None,
        }
    }

    /// The run's options for `command`, which takes no COLMAP model: `--poses colmap:DIR`
    /// is refused there, naming `run`, which does.
    pub(super) fn options_for(&self, command: &str) -> anyhow::Result<RunOptions> {
        if self.known_poses().is_some() {
            anyhow::bail!(
                "--poses colmap:DIR and realestate10k:FILE are read by `roomlayout run`; `roomlayout {command}` takes align or gt"
            );
        }
        self.options()
    }

    pub(super) fn options(&self) -> anyhow::Result<RunOptions> {
        Ok(RunOptions {
            backend: match self.backend {
                Backend::Oracle => roomlayout::model::Backend::Oracle,
                Backend::Onnx => roomlayout::model::Backend::Onnx(self.models.onnx_models()?),
            },
            oracle: OracleOptions {
                noise: self.noise.1,
                profile: self.noise.0,
                overrides: self.oracle_errors.iter().cloned().collect(),
                seed: self.seed,
            },
            detector: match self.detector {
                Detector::Backend => DetectorSource::Boxes,
                Detector::Masks => DetectorSource::OracleMasks,
                Detector::Pointmap => DetectorSource::PlanesFromPointmap,
            },
            poses: match self.poses {
                Poses::Gt => PoseSource::GroundTruth,
                Poses::Align => PoseSource::Align,
                Poses::Colmap(_) | Poses::RealEstate10k(_) => PoseSource::Known,
            },
            pairs: self.graph,
            merge: match self.merge {
                Merge::Greedy => MergeMethod::Greedy,
                Merge::Global => MergeMethod::Global,
            },
            refine_iterations: self.refine_iterations,
            points_on_rays: self.points_on_rays,
            exif_focal: false,
            unboxed_planes: self.unboxed_planes,
            openings_from_annotation: false,
            openings_from_depth: false,
        })
    }
}

pub(super) fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{text}`: expected WIDTHxHEIGHT, e.g. 1280x720"))?;
    let parse = |s: &str| {
        s.parse::<u32>()
            .map_err(|_| format!("`{s}` is not a whole number"))
    };
    Ok((parse(w)?, parse(h)?))
}

/// A spinner for one run's stages (`{stage}: {percent}`, with the time elapsed).
pub(super) fn stage_spinner(console: &Console) -> anyhow::Result<ProgressBar> {
    let spinner = console.progress(ProgressBar::new_spinner());
    spinner.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").context("progress template")?,
    );
    spinner.enable_steady_tick(std::time::Duration::from_millis(100));
    Ok(spinner)
}

/// Chooses the ONNX runtime before a run that needs it and says which (and any warning).
pub(super) fn report_runtime(options: &RunOptions, console: &Console) -> anyhow::Result<()> {
    #[cfg(feature = "onnx")]
    if let roomlayout::model::Backend::Onnx(models) = &options.backend {
        let runtime = roomlayout::infer::onnx::runtime(models.options.runtime)?;
        console.note(format!("models run on {}", runtime.active.describe()));
        if let Some(warning) = &runtime.warning {
            console.warn(warning);
        }
    }
    #[cfg(not(feature = "onnx"))]
    let _ = (options, console);
    Ok(())
}
