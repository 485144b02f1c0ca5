//! The `roomlayout` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use roomlayout::align::global::AlignOptions;
use roomlayout::infer::oracle::OracleOptions;
use roomlayout::io::structured3d;
use roomlayout::model::{MergeMethod, Scale};
use roomlayout::pipeline::{DetectorSource, PoseSource, RunOptions};
use roomlayout::synth::{self, Shape, SynthOptions};

mod commands;

/// Room layout from a few unposed photos (after Plane-DUSt3R): floor, ceiling, walls,
/// their lines and junctions. Without a subcommand, opens the viewer.
#[derive(Parser, Debug)]
#[command(name = "roomlayout", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Open the desktop viewer/editor on PATH, or on the built-in demo room.
    View {
        /// An image folder, a Structured3D room or scene, a pairs.npz, a reference cache or a session.
        path: Option<PathBuf>,
        #[command(flatten)]
        pipeline: PipelineArgs,
    },
    /// Reconstruct a room's layout and export layout.json, layout.obj, layout.glb and cloud.ply.
    Run {
        /// A photo folder, a Structured3D room (or a scene/root holding one room), a
        /// pairs.npz or a reference cache; the built-in demo room when left out.
        input: Option<PathBuf>,
        /// Read INPUT as this kind, for a folder that holds more than one (a room folder
        /// with a pairs.npz in it).
        #[arg(long, value_enum)]
        input_as: Option<InputAs>,
        #[command(flatten)]
        pipeline: PipelineArgs,
        /// Output folder.
        #[arg(long, default_value = "roomlayout-out")]
        out: PathBuf,
    },
    /// Evaluate on every room of a Structured3D-format dataset.
    Eval {
        /// A Structured3D dataset root, scene or room.
        dataset: PathBuf,
        #[command(flatten)]
        pipeline: PipelineArgs,
        /// Also write the report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Write the oracle's pair predictions of a Structured3D room as a pairs.npz (DUSt3R's
    /// pairwise output, with the room's cameras as gt_world_from_cam), for other tools.
    Pairs {
        /// A Structured3D room folder (or a scene/root holding one room).
        room: PathBuf,
        /// The file to write.
        #[arg(long, default_value = "pairs.npz")]
        out: PathBuf,
        /// Pairs to write: complete, swin-K or oneref[-ID] (symmetrised).
        #[arg(long, default_value = "complete", value_parser = roomlayout::align::global::PairGraph::parse)]
        graph: roomlayout::align::global::PairGraph,
        /// Also write the network-resolution focal lengths (a network does not know them).
        #[arg(long)]
        with_focal: bool,
        /// Also write the oracle detector's regions as NonCuboid's boxes
        /// (plane_detection.json, photo pixels) to this file.
        #[arg(long)]
        detections: Option<PathBuf>,
        #[command(flatten)]
        pipeline: PipelineArgs,
    },
    /// Score a layout made by any tool against a Structured3D room's ground truth, as
    /// `eval` scores ours: LAYOUT is a layout.json, or any JSON with `cameras` (each with a
    /// row-major `world_from_cam`, in view order) and `planes` (each with `normal`, `offset`).
    Score {
        /// The Structured3D room folder.
        room: PathBuf,
        /// The layout to score.
        layout: PathBuf,
        /// The layout's cameras are the room's own (no similarity is solved).
        #[arg(long)]
        poses_given: bool,
        /// Write the counts and figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Global alignment of a pairs.npz: cameras, focal lengths and fused pointmaps.
    Align {
        /// DUSt3R-style pair predictions (see the README's formats).
        pairs: PathBuf,
        /// Pairs to use: complete, swin-K or oneref[-ID] (symmetrised).
        #[arg(long, default_value = "complete", value_parser = roomlayout::align::global::PairGraph::parse)]
        graph: roomlayout::align::global::PairGraph,
        /// Maximum alternation rounds.
        #[arg(long, default_value_t = 40)]
        iters: usize,
        /// The network is metric: keep pair scales at 1.
        #[arg(long)]
        metric: bool,
        /// Keep the world points free instead of on each view's pinhole camera rays
        /// (DUSt3R's parametrisation, the default).
        #[arg(long)]
        free_points: bool,
        /// Adam iterations of the refinement in DUSt3R's parametrisation after the
        /// alternation (0 skips it).
        #[arg(long, default_value_t = 0)]
        refine_iterations: usize,
        /// Write the result as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Render the app's panels of a reconstruction to PNG, with no window or display.
    Render {
        /// What `view` opens: a Structured3D room, a pairs.npz, a photo folder or a session
        /// (its settings and edits are used); the built-in demo room when left out.
        input: Option<PathBuf>,
        /// The pictures, comma-separated.
        #[arg(long, value_enum, default_value = "grid", value_delimiter = ',')]
        view: Vec<RenderView>,
        /// The PNG to write; with several views, a name containing {view}
        /// (for example shots/{view}.png).
        #[arg(long)]
        out: PathBuf,
        /// Picture size WIDTHxHEIGHT in points (pixels at --scale 1).
        #[arg(long, default_value = "1280x800", value_parser = parse_size)]
        size: (u32, u32),
        /// Pixels per point.
        #[arg(long, default_value_t = 1.0)]
        scale: f32,
        /// 3D camera: YAW,PITCH[,ZOOM] in degrees around the scene's up and a factor on the
        /// framed distance, e.g. 0,89 looks straight down; default: the window's framing.
        #[arg(long)]
        camera: Option<String>,
        /// Pointmap colours.
        #[arg(long, value_enum, default_value_t = PointColor::Plane)]
        color: PointColor,
        /// Bird's-eye step.
        #[arg(long, value_enum, default_value_t = BirdseyeStep::Clustered)]
        step: BirdseyeStep,
        #[command(flatten)]
        pipeline: PipelineArgs,
    },
    /// Generate synthetic rooms with exact ground truth in the Structured3D format.
    Synth {
        /// Output dataset root (scene_00000, scene_00001, … are written inside).
        #[arg(long)]
        out: PathBuf,
        /// Number of scenes (one room each).
        #[arg(long, default_value_t = 1)]
        scenes: usize,
        /// Seed: the same seed gives the same files.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Views per room: N or MIN..MAX.
        #[arg(long, default_value = "2..5", value_parser = synth::parse_view_range)]
        views: std::ops::RangeInclusive<usize>,
        /// Image size WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// Focal length in pixels (fx = fy).
        #[arg(long, default_value_t = 762.0)]
        focal: f64,
        /// Footprints to draw from, comma-separated: rectangle,l,u,t,z,cross,stair.
        #[arg(long, value_delimiter = ',', value_parser = parse_shape)]
        shapes: Option<Vec<Shape>>,
        /// Leave the rooms unfurnished.
        #[arg(long)]
        no_furniture: bool,
    },
    /// Print which ONNX runtime is active and which models are configured, each checked.
    Models {
        #[command(flatten)]
        models: ModelArgs,
    },
    /// Print what a path holds: scenes, rooms, views, image sizes, planes by kind.
    Info {
        /// A Structured3D dataset root, scene or room folder.
        path: PathBuf,
    },
}

/// `run --input-as`: what a folder is read as.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum InputAs {
    /// A folder of photos.
    Photos,
    /// A Structured3D dataset root, scene or room.
    Structured3d,
    /// DUSt3R's pair predictions (DIR/pairs.npz).
    Pairs,
    /// The reference pipeline's cache (dust3r_output.npz, plane_detection.json).
    Reference,
}

impl InputAs {
    fn kind(self) -> roomlayout::io::input::InputKind {
        use roomlayout::io::input::InputKind;
        match self {
            InputAs::Photos => InputKind::PhotoFolder,
            InputAs::Structured3d => InputKind::Structured3d,
            InputAs::Pairs => InputKind::PairsNpz,
            InputAs::Reference => InputKind::ReferenceCache,
        }
    }
}

/// Pipeline options shared by `run` and `eval`.
#[derive(clap::Args, Debug, Clone)]
struct PipelineArgs {
    /// f1/f2 backend.
    #[arg(long, value_enum, default_value_t = Backend::Oracle)]
    backend: Backend,
    /// Where the plane regions come from: the backend's detector, or the pointmap alone.
    #[arg(long, value_enum, default_value_t = Detector::Backend)]
    detector: Detector,
    /// Oracle errors: `realistic` (the default: errs like the real networks), `easy` (the
    /// earlier mild model), `exact`, a level of the realistic model (`0.5`, `2`), or
    /// PROFILE:LEVEL (`easy:2`); see docs of the oracle in the README.
    #[arg(long, default_value = "realistic", value_parser = parse_noise)]
    noise: (roomlayout::infer::oracle::NoiseProfile, f64),
    /// Sets one oracle error component to an absolute value, NAME=VALUE (repeatable), e.g.
    /// `--oracle-error bend_frac=0.05 --oracle-error wild_fraction=0`.
    #[arg(long = "oracle-error", value_name = "NAME=VALUE", value_parser = parse_oracle_error)]
    oracle_errors: Vec<(String, f64)>,
    /// Where the cameras come from.
    #[arg(long, value_enum, default_value_t = Poses::Align)]
    poses: Poses,
    /// Wall clustering: the paper's greedy Algorithm 1 or the global minimum-cut partition.
    #[arg(long, value_enum, default_value_t = Merge::Greedy)]
    merge: Merge,
    /// Adam iterations of the alignment's refinement in DUSt3R's parametrisation (cameras,
    /// focal lengths and pair similarities; depths in closed form); 0 skips it.
    #[arg(long, default_value_t = roomlayout::align::global::AlignOptions::default().refine_iterations)]
    refine_iterations: usize,
    /// The aligned pointmaps on the cameras' rays (DUSt3R's depth maps) instead of the
    /// predictions' mean; see "Global alignment" in the README for when it helps.
    #[arg(long)]
    points_on_rays: bool,
    /// Seed of the oracle's noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    models: ModelArgs,
}

/// Where the ONNX models are and how they run (flags, else the environment, else
/// `$XDG_CONFIG_HOME/roomlayout/models.json`).
#[derive(clap::Args, Debug, Clone, Default)]
struct ModelArgs {
    /// The pointmap network: one graph (img1, img2 → pts3d1, conf1, pts3d2, conf2), or the
    /// encoder when --pointmap-decoder is given.
    #[arg(long, env = "ROOMLAYOUT_POINTMAP_MODEL")]
    pointmap_model: Option<PathBuf>,
    /// The decoder-and-heads graph of a split pointmap network.
    #[arg(long, env = "ROOMLAYOUT_POINTMAP_DECODER")]
    pointmap_decoder: Option<PathBuf>,
    /// The NonCuboid plane detector (regions from its boxes; without it, from the pointmaps).
    #[arg(long, env = "ROOMLAYOUT_DETECTOR_MODEL")]
    detector_model: Option<PathBuf>,
    /// ONNX runtime: native when found (else tract, with a warning), native, or tract.
    #[arg(long, value_enum, env = "ROOMLAYOUT_RUNTIME")]
    runtime: Option<RuntimeArg>,
    /// Execution provider of the native runtime.
    #[arg(long, value_enum, env = "ROOMLAYOUT_EXECUTION_PROVIDER")]
    execution_provider: Option<ProviderArg>,
    /// Pairs per run of a model with a dynamic batch size.
    #[arg(long)]
    batch: Option<usize>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
enum RuntimeArg {
    /// Native ONNX Runtime when found, else tract.
    Auto,
    /// Native ONNX Runtime (ORT_DYLIB_PATH, or the onnxruntime Python package).
    Native,
    /// tract, pure Rust.
    Tract,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
enum ProviderArg {
    /// The CPU.
    Cpu,
    /// CUDA (native runtime with CUDA only).
    Cuda,
}

/// `models.json`: the same settings as the flags.
#[derive(serde::Deserialize, Default, Debug)]
#[serde(deny_unknown_fields)]
struct ModelConfig {
    pointmap_model: Option<PathBuf>,
    pointmap_decoder: Option<PathBuf>,
    detector_model: Option<PathBuf>,
    runtime: Option<RuntimeArg>,
    execution_provider: Option<ProviderArg>,
    batch: Option<usize>,
}

/// The config file's path: `$XDG_CONFIG_HOME/roomlayout/models.json`, else
/// `~/.config/roomlayout/models.json`.
fn model_config_path() -> Option<PathBuf> {
    std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .map(|d| d.join("roomlayout").join("models.json"))
}

impl ModelArgs {
    /// Flags (and environment) over the config file.
    fn resolved(&self) -> anyhow::Result<(ModelArgs, Option<PathBuf>)> {
        let path = model_config_path().filter(|p| p.is_file());
        let config: ModelConfig = match &path {
            Some(p) => roomlayout::io::read_json(p)?,
            None => ModelConfig::default(),
        };
        Ok((
            ModelArgs {
                pointmap_model: self.pointmap_model.clone().or(config.pointmap_model),
                pointmap_decoder: self.pointmap_decoder.clone().or(config.pointmap_decoder),
                detector_model: self.detector_model.clone().or(config.detector_model),
                runtime: self.runtime.or(config.runtime),
                execution_provider: self.execution_provider.or(config.execution_provider),
                batch: self.batch.or(config.batch),
            },
            path,
        ))
    }

    fn onnx_options(&self) -> roomlayout::infer::models::OnnxOptions {
        use roomlayout::infer::models::{ExecutionProvider, OnnxOptions, RuntimeChoice};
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
        }
    }

    /// The ONNX backend's models; an error naming where to set the pointmap model when
    /// there is none.
    fn onnx_models(&self) -> anyhow::Result<roomlayout::infer::models::OnnxModels> {
        use roomlayout::infer::models::{OnnxModels, PointmapModelFiles};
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
    /// The backend's plane detector (the oracle: the dataset's masks).
    Backend,
    /// Plane regions found in each view's own pointmap.
    Pointmap,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Poses {
    /// The dataset's cameras (the paper's "GT pose" ablation).
    Gt,
    /// Global alignment of the pair pointmaps.
    Align,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Merge {
    /// The paper's Algorithm 1.
    Greedy,
    /// Recursive minimum cut of the compatibility graph.
    Global,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum RenderView {
    /// The photos with their regions.
    Views,
    /// The fused pointmap in 3D.
    Pointmap,
    /// The wall merge from above.
    Birdseye,
    /// The layout's lines and junctions in 3D.
    Wireframe,
    /// The four panels in a 2×2 grid.
    Grid,
    /// The five pictures above.
    All,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum PointColor {
    /// The photo's colour.
    Photo,
    /// One colour per view.
    View,
    /// The colour of the plane (wall cluster, floor, ceiling) a point belongs to.
    Plane,
    /// A ramp over the network's confidence.
    Confidence,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum BirdseyeStep {
    /// Segments projected on the floor plane.
    Projected,
    /// After the Manhattan rotation.
    Rotated,
    /// Snapped to their axis.
    AxisAligned,
    /// The clustered walls over their members.
    Clustered,
}

#[cfg(feature = "gui")]
fn pictures(views: &[RenderView]) -> Vec<roomlayout::app::headless::Picture> {
    use roomlayout::app::Tab;
    use roomlayout::app::headless::Picture;
    let mut pictures: Vec<Picture> = Vec::new();
    for view in views {
        let more: &[Picture] = match view {
            RenderView::Views => &[Picture::Panel(Tab::Views)],
            RenderView::Pointmap => &[Picture::Panel(Tab::Pointmap)],
            RenderView::Birdseye => &[Picture::Panel(Tab::Birdseye)],
            RenderView::Wireframe => &[Picture::Panel(Tab::Wireframe)],
            RenderView::Grid => &[Picture::Grid],
            RenderView::All => &Picture::ALL,
        };
        for p in more {
            if !pictures.contains(p) {
                pictures.push(*p);
            }
        }
    }
    pictures
}

/// `--noise`: a profile, a level of the realistic profile, or PROFILE:LEVEL.
fn parse_noise(text: &str) -> Result<(roomlayout::infer::oracle::NoiseProfile, f64), String> {
    use roomlayout::infer::oracle::NoiseProfile;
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
fn parse_oracle_error(text: &str) -> Result<(String, f64), String> {
    roomlayout::infer::oracle::errors::parse_override(text).map_err(|e| e.to_string())
}

impl PipelineArgs {
    fn options(&self) -> anyhow::Result<RunOptions> {
        Ok(RunOptions {
            backend: match self.backend {
                Backend::Oracle => roomlayout::pipeline::Backend::Oracle,
                Backend::Onnx => roomlayout::pipeline::Backend::Onnx(self.models.onnx_models()?),
            },
            oracle: OracleOptions {
                noise: self.noise.1,
                profile: self.noise.0,
                overrides: self.oracle_errors.iter().cloned().collect(),
                seed: self.seed,
            },
            detector: match self.detector {
                Detector::Backend => DetectorSource::Oracle,
                Detector::Pointmap => DetectorSource::PlanesFromPointmap,
            },
            poses: match self.poses {
                Poses::Gt => PoseSource::GroundTruth,
                Poses::Align => PoseSource::Align,
            },
            merge: match self.merge {
                Merge::Greedy => MergeMethod::Greedy,
                Merge::Global => MergeMethod::Global,
            },
            refine_iterations: self.refine_iterations,
            points_on_rays: self.points_on_rays,
        })
    }
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{text}`: expected WIDTHxHEIGHT, e.g. 1280x720"))?;
    let parse = |s: &str| {
        s.parse::<u32>()
            .map_err(|_| format!("`{s}` is not a whole number"))
    };
    Ok((parse(w)?, parse(h)?))
}

fn parse_shape(text: &str) -> Result<Shape, String> {
    Shape::ALL
        .into_iter()
        .find(|s| s.name() == text.to_lowercase())
        .ok_or_else(|| {
            let names: Vec<&str> = Shape::ALL.iter().map(|s| s.name()).collect();
            format!("`{text}`: expected one of {}", names.join(", "))
        })
}

#[cfg(feature = "onnx")]
fn models_command(args: &ModelArgs) -> anyhow::Result<()> {
    use roomlayout::infer::models::PointmapModelFiles;
    use roomlayout::infer::onnx::pointmap::OnnxPointmapNetwork;
    let (m, config) = args.resolved()?;
    println!(
        "config: {}",
        match &config {
            Some(p) => p.display().to_string(),
            None => format!(
                "none ({} does not exist)",
                model_config_path()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "models.json".into())
            ),
        }
    );
    match roomlayout::infer::onnx::find_native_library() {
        Ok(Some(p)) => println!("native library: {}", p.display()),
        Ok(None) => println!(
            "native library: not found (ORT_DYLIB_PATH unset, no onnxruntime Python package)"
        ),
        Err(e) => println!("native library: {e}"),
    }
    let options = m.onnx_options();
    let runtime = roomlayout::infer::onnx::runtime(options.runtime)?;
    println!("runtime: {}", runtime.active.describe());
    if let Some(w) = &runtime.warning {
        println!("  warning: {w}");
    }
    let mut failed = 0;
    match m.pointmap_model.clone() {
        None => println!(
            "pointmap model: none (--pointmap-model, ROOMLAYOUT_POINTMAP_MODEL or models.json)"
        ),
        Some(model) => {
            let files = match m.pointmap_decoder.clone() {
                Some(decoder) => PointmapModelFiles::Split {
                    encoder: model,
                    decoder,
                },
                None => PointmapModelFiles::Pair { model },
            };
            match OnnxPointmapNetwork::load(&files, &options) {
                Ok(network) => println!("pointmap model: ok, {}", network.describe()),
                Err(e) => {
                    failed += 1;
                    println!("pointmap model: {e}");
                }
            }
        }
    }
    match &m.detector_model {
        None => println!("detector model: none (regions come from the pointmaps)"),
        Some(p) => match roomlayout::infer::onnx::detector::OnnxDetector::load(p, &options) {
            Ok(_) => println!("detector model: ok, {}", p.display()),
            Err(e) => {
                failed += 1;
                println!("detector model: {e}");
            }
        },
    }
    if failed > 0 {
        bail!("{failed} model(s) cannot be used (above)");
    }
    Ok(())
}

#[cfg(not(feature = "onnx"))]
fn models_command(_args: &ModelArgs) -> anyhow::Result<()> {
    bail!("this build has no ONNX backend: rebuild with the default `onnx` feature")
}

fn synth_command(
    out: PathBuf,
    scenes: usize,
    seed: u64,
    options: SynthOptions,
) -> anyhow::Result<()> {
    let bar = ProgressBar::new(scenes as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} synth [{bar:40}] {pos}/{len} scenes, {elapsed} elapsed, ETA {eta} {msg}",
        )
        .context("progress bar template")?
        .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    let mut views = 0;
    for index in 0..scenes {
        let scene = synth::generate_scene(seed, index, &options)
            .with_context(|| format!("generating scene {index}"))?;
        scene
            .write(&out)
            .with_context(|| format!("writing {}", out.join(&scene.scene_name).display()))?;
        views += scene.views.len();
        bar.set_message(format!(
            "last: {} ({}, {} views)",
            scene.scene_name,
            scene.shape.name(),
            scene.views.len()
        ));
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!(
        "wrote {scenes} scene(s), {views} view(s) to {} in {:.1} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn info_command(path: PathBuf) -> anyhow::Result<()> {
    let summary = structured3d::inspect(&path)?;
    print!("{}", summary.report());
    let failed = summary.failed().count();
    if failed > 0 {
        bail!(
            "{failed} room(s) under {} could not be read (listed above)",
            path.display()
        );
    }
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let command = match cli.command {
        Some(command) => command,
        // No subcommand: the viewer on the demo room, with the default options.
        None => Cli::try_parse_from(["roomlayout", "view"])?
            .command
            .ok_or_else(|| anyhow::anyhow!("no default command"))?,
    };
    match command {
        #[cfg(feature = "gui")]
        Command::View { path, pipeline } => {
            let options = pipeline.options()?;
            commands::report_runtime(&options)?;
            roomlayout::app::run_viewer(path, options)
        }
        #[cfg(not(feature = "gui"))]
        Command::View { .. } => {
            anyhow::bail!("this build has no viewer: rebuild with the default `gui` feature")
        }
        Command::Run {
            input,
            input_as,
            pipeline,
            out,
        } => commands::run(
            input,
            input_as.map(InputAs::kind),
            &pipeline.options()?,
            &out,
        ),
        Command::Eval {
            dataset,
            pipeline,
            json,
        } => commands::eval(&dataset, &pipeline.options()?, json.as_deref()),
        Command::Align {
            pairs,
            graph,
            iters,
            metric,
            free_points,
            refine_iterations,
            json,
        } => commands::align(
            &pairs,
            graph,
            AlignOptions {
                iterations: iters,
                pinhole: !free_points,
                refine_iterations,
                scale: if metric {
                    Scale::Metric
                } else {
                    Scale::Arbitrary
                },
                ..AlignOptions::default()
            },
            json.as_deref(),
        ),
        Command::Score {
            room,
            layout,
            poses_given,
            json,
        } => commands::score(&room, &layout, poses_given, json.as_deref()),
        Command::Pairs {
            room,
            out,
            graph,
            with_focal,
            detections,
            pipeline,
        } => commands::write_oracle_pairs(
            &room,
            &out,
            graph,
            with_focal,
            detections.as_deref(),
            &pipeline.options()?,
        ),
        #[cfg(feature = "gui")]
        Command::Render {
            input,
            view,
            out,
            size,
            scale,
            camera,
            color,
            step,
            pipeline,
        } => commands::render(commands::RenderArgs {
            input,
            pictures: pictures(&view),
            out,
            size,
            scale,
            camera,
            color_mode: match color {
                PointColor::Photo => roomlayout::render::gpu::ColorMode::Photo,
                PointColor::View => roomlayout::render::gpu::ColorMode::View,
                PointColor::Plane => roomlayout::render::gpu::ColorMode::Plane,
                PointColor::Confidence => roomlayout::render::gpu::ColorMode::Confidence,
            },
            step: match step {
                BirdseyeStep::Projected => roomlayout::app::birdseye::Step::Projected,
                BirdseyeStep::Rotated => roomlayout::app::birdseye::Step::Rotated,
                BirdseyeStep::AxisAligned => roomlayout::app::birdseye::Step::AxisAligned,
                BirdseyeStep::Clustered => roomlayout::app::birdseye::Step::Clustered,
            },
            options: pipeline.options()?,
        }),
        #[cfg(not(feature = "gui"))]
        Command::Render { .. } => {
            anyhow::bail!("this build cannot render: rebuild with the default `gui` feature")
        }
        Command::Synth {
            out,
            scenes,
            seed,
            views,
            size,
            focal,
            shapes,
            no_furniture,
        } => synth_command(
            out,
            scenes,
            seed,
            SynthOptions {
                views,
                width: size.0,
                height: size.1,
                focal_px: focal,
                furniture: !no_furniture,
                shapes: shapes.unwrap_or_else(|| Shape::ALL.to_vec()),
            },
        ),
        Command::Info { path } => info_command(path),
        Command::Models { models } => models_command(&models),
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}
