//! `roomlayout render`: the app's panels of a reconstruction as PNG, with no window.

use std::path::PathBuf;

#[cfg(feature = "gui")]
use anyhow::{Context, bail};

use super::console::Console;
use super::options::{PipelineArgs, parse_size};
#[cfg(feature = "gui")]
use super::options::{report_runtime, stage_spinner};

/// The arguments of `render`.
#[derive(clap::Args, Debug)]
pub(super) struct RenderArgs {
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

/// The distinct pictures the views name, in order.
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

#[cfg(feature = "gui")]
impl PointColor {
    fn mode(self) -> roomlayout::render::gpu::ColorMode {
        use roomlayout::render::gpu::ColorMode;
        match self {
            PointColor::Photo => ColorMode::Photo,
            PointColor::View => ColorMode::View,
            PointColor::Plane => ColorMode::Plane,
            PointColor::Confidence => ColorMode::Confidence,
        }
    }
}

#[cfg(feature = "gui")]
impl BirdseyeStep {
    fn step(self) -> roomlayout::app::birdseye::Step {
        use roomlayout::app::birdseye::Step;
        match self {
            BirdseyeStep::Projected => Step::Projected,
            BirdseyeStep::Rotated => Step::Rotated,
            BirdseyeStep::AxisAligned => Step::AxisAligned,
            BirdseyeStep::Clustered => Step::Clustered,
        }
    }
}

/// Opens and runs the input, then draws the chosen panels offscreen.
#[cfg(feature = "gui")]
pub(super) fn render(args: RenderArgs, console: Console) -> anyhow::Result<()> {
    use roomlayout::app::headless::{CameraView, PictureOptions, open_and_run, render_pictures};
    use roomlayout::pipeline::Stage;

    let pictures = pictures(&args.view);
    let run_options = args.pipeline.options_for("render")?;
    let out_template = args.out.to_string_lossy().into_owned();
    if pictures.len() > 1 && !out_template.contains("{view}") {
        bail!(
            "{} views were asked for but --out {out_template:?} has no {{view}} to tell their files apart (for example shots/{{view}}.png)",
            pictures.len()
        );
    }
    if args.size.0 < 64 || args.size.1 < 64 || args.size.0 > 8192 || args.size.1 > 8192 {
        bail!(
            "--size {}x{}: each side must be within 64..8192 points",
            args.size.0,
            args.size.1
        );
    }
    if !(args.scale > 0.0 && args.scale <= 8.0) {
        bail!("--scale {}: expected a factor within (0, 8]", args.scale);
    }
    let camera = args
        .camera
        .as_deref()
        .map(CameraView::parse)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let mut settings = roomlayout::app::Settings::default();
    settings.scene.color_mode = args.color.mode();
    settings.step = args.step.step();
    report_runtime(&run_options, &console)?;
    let spinner = stage_spinner(&console)?;
    let progress = |stage: Stage, fraction: f64| {
        spinner.set_message(format!("{}: {:.0} %", stage.name(), 100.0 * fraction));
    };
    let mut state =
        open_and_run(args.input.as_deref(), &run_options, &progress).map_err(anyhow::Error::msg)?;
    if let Some(note) = state.error.take() {
        spinner.suspend(|| console.warn(note));
    }
    spinner.set_message("rendering");
    let options = PictureOptions {
        size_pt: [args.size.0 as f32, args.size.1 as f32],
        scale: args.scale,
        camera,
        settings,
    };
    let images = render_pictures(&mut state, &pictures, &options)?;
    spinner.finish_and_clear();
    for (picture, image) in pictures.iter().zip(images) {
        let path = std::path::PathBuf::from(out_template.replace("{view}", picture.name()));
        let mut png = Vec::new();
        image
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .with_context(|| format!("encoding {}", path.display()))?;
        roomlayout::io::write_atomic(&path, &png)?;
        console.say(format!(
            "{}: {} ({}x{} px)",
            picture.name(),
            path.display(),
            image.width(),
            image.height()
        ));
    }
    Ok(())
}

/// This build cannot render.
#[cfg(not(feature = "gui"))]
pub(super) fn render(_args: RenderArgs, _console: Console) -> anyhow::Result<()> {
    anyhow::bail!("this build cannot render: rebuild with the default `gui` feature")
}
