//! `roomlayout run`: one room's layout, exported; [`inputs`] reads what it runs on,
//! [`summary`] says what came out.

mod inputs;
mod summary;

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Context;
use roomlayout::io::export::write_layout_with;
use roomlayout::io::input::{InputKind, InputSource};
use roomlayout::pipeline::{Observer, Stage, run_input};
use serde_json::json;

use super::console::{Console, JsonTarget};
use super::options::{PipelineArgs, Poses, report_runtime, stage_spinner};
use inputs::{load_as, pick_frames, set_focal_priors};
use summary::{focal_sources, ground_truth_scores, peak_memory_gib, stage_times};

/// The arguments of `run`.
#[derive(clap::Args, Debug)]
pub(super) struct RunArgs {
    /// A photo folder, a Structured3D room (or a scene/root holding one room), a
    /// pairs.npz or a reference cache; or two or more photo files (`a.jpg b.jpg c.jpg`,
    /// a shell's glob, or a quoted pattern such as 'photos/*.jpg'), one room in the order
    /// given; the built-in demo room when left out.
    #[arg(value_name = "INPUT")]
    inputs: Vec<PathBuf>,
    /// Read INPUT as this kind, for a folder that holds more than one (a room folder
    /// with a pairs.npz in it).
    #[arg(long, value_enum)]
    input_as: Option<InputAs>,
    /// Of a folder of photos (the frames of a clip, say), read only N, in name order: evenly
    /// spaced (the first and the last among them), or by photo similarity (--frames-by).
    #[arg(long, value_name = "N")]
    frames: Option<usize>,
    /// How --frames picks: `stride`, evenly spaced; `similarity`, the first frame and then
    /// each frame unlike the last one picked (the pair graph's photo descriptor), so that a
    /// pause gives no frames and fast motion more.
    #[arg(long, value_enum, default_value = "stride", requires = "frames")]
    frames_by: FramesBy,
    /// Each photo's focal length in pixels of the photo, taken as given: one number for
    /// all (`--focal 1520`), or a file of `NAME PX` lines, one a photo (NAME its file name
    /// or stem; `#` starts a comment); or `exif`: the focal lengths in the photos' EXIF,
    /// each taken where the pointmaps' estimate agrees within 1.25× (without `--focal` they
    /// are only reported).
    #[arg(long, value_name = "PX|FILE|exif")]
    focal: Option<String>,
    /// Put the fused points (at most 200 000, with their colours) into layout.glb too.
    #[arg(long)]
    glb_points: bool,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Output folder.
    #[arg(long, default_value = "roomlayout-out")]
    out: PathBuf,
    /// Also write the run's summary (views and focal lengths, the layout's counts, walls
    /// left out, rooms, scores, time by stage, files written) as JSON to FILE, or to
    /// stdout with `-` (the text then goes to stderr).
    #[arg(long, value_name = "FILE|-", value_parser = JsonTarget::parse)]
    json: Option<JsonTarget>,
}

/// `run --frames-by`: how frames are picked from a clip.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum FramesBy {
    /// Evenly spaced in name order.
    Stride,
    /// Each unlike the last one picked (photo descriptors).
    Similarity,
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
    fn kind(self) -> InputKind {
        match self {
            InputAs::Photos => InputKind::PhotoFolder,
            InputAs::Structured3d => InputKind::Structured3d,
            InputAs::Pairs => InputKind::PairsNpz,
            InputAs::Reference => InputKind::ReferenceCache,
        }
    }
}

/// Reconstructs the input, exports the layout and prints a summary (and, with ground
/// truth, the room's scores); with `--json`, the same summary as JSON.
pub(super) fn run(args: RunArgs, console: Console) -> anyhow::Result<()> {
    let console = console.for_json(args.json.as_ref());
    let mut options = args.pipeline.options()?;
    options.exif_focal = args.focal.as_deref() == Some("exif");
    let options = &options;
    let out = args.out.as_path();
    let started = Instant::now();
    let (mut room, source) = match args.frames {
        Some(count) => (
            pick_frames(&args.inputs, count, args.frames_by, &console)?,
            InputSource::Photos,
        ),
        None => load_as(&args.inputs, args.input_as.map(InputAs::kind))?,
    };
    let mut cameras_from = serde_json::Value::Null;
    match args.pipeline.known_poses() {
        Some(Poses::Colmap(dir)) => {
            let model = roomlayout::io::colmap::read_model(dir)?;
            let used = roomlayout::io::colmap::attach_known_cameras(&mut room, &model, dir)?;
            console.say(format!(
                "cameras: {used} of the {} images of the COLMAP model {} (the photos' own)",
                model.images.len(),
                dir.display()
            ));
            cameras_from = json!({"colmap": dir, "used": used});
        }
        Some(Poses::RealEstate10k(file)) => {
            let clip = roomlayout::io::realestate10k::read_cameras(file)?;
            let used = roomlayout::io::realestate10k::attach_known_cameras(&mut room, &clip, file)?;
            console.say(format!(
                "cameras: {used} of the {} frames of {} (clip {})",
                clip.frames.len(),
                file.display(),
                clip.video
            ));
            cameras_from = json!({"realestate10k": file, "used": used});
        }
        _ => {}
    }
    if let Some(focal) = args.focal.as_deref().filter(|f| *f != "exif") {
        set_focal_priors(&mut room, focal)?;
    }
    report_runtime(options, &console)?;
    let spinner = stage_spinner(&console)?;
    let first_reports: Mutex<Vec<(Stage, Instant)>> = Mutex::new(Vec::new());
    let progress = |stage: Stage, fraction: f64| {
        spinner.set_message(format!("{}: {:.0} %", stage.name(), 100.0 * fraction));
        if let Ok(mut seen) = first_reports.lock()
            && !seen.iter().any(|(s, _)| *s == stage)
        {
            seen.push((stage, Instant::now()));
        }
    };
    // The pair graph is printed before the network runs on it, above the spinner.
    let notice = |line: String| spinner.suspend(|| console.note(&line));
    let observer = Observer {
        progress: &progress,
        partial: None,
        notice: Some(&notice),
    };
    let run_started = Instant::now();
    let output = run_input(&room, &source, options, &observer, &AtomicBool::new(false))
        .with_context(|| format!("reconstructing {}", room.name))?;
    let run_finished = Instant::now();
    spinner.finish_and_clear();
    let rooms: Vec<(&[usize], &roomlayout::model::Layout)> = if output.other_rooms.is_empty() {
        Vec::new()
    } else {
        output.rooms().into_iter().map(|(v, _, l)| (v, l)).collect()
    };
    let listed = (!rooms.is_empty()).then_some((rooms.as_slice(), 0));
    let export = roomlayout::io::export::ExportOptions {
        glb_points: args.glb_points,
    };
    write_layout_with(
        out,
        &output.layout,
        &room,
        &output.scene,
        &[],
        listed,
        &export,
    )
    .context("exporting the layout (nothing of a previous export was changed)")?;
    let name = |v: usize| {
        room.views
            .get(v)
            .map_or_else(|| v.to_string(), |view| view.name.clone())
    };
    let (walls, floors, ceilings) = output.layout.counts();
    console.say(format!("{}: {} views", room.name, room.views.len()));
    let views = focal_sources(&room, &output.scene, &console)?;
    let cluster_count = output.clusters.cluster_ids().len();
    console.say(format!(
        "layout: {walls} wall(s), {floors} floor, {ceilings} ceiling; {} lines, {} junctions; {} wall segments in {cluster_count} clusters ({:?} merge)",
        output.layout.lines.len(),
        output.layout.junctions.len(),
        output.clusters.segments.len(),
        output.clusters.method
    ));
    let region_name =
        |r: &roomlayout::model::RegionRef| format!("{} region {}", name(r.view), r.region);
    for cluster in output.clusters.cluster_ids() {
        let members: Vec<String> = output
            .clusters
            .segments
            .iter()
            .filter(|s| s.cluster == cluster)
            .map(|s| region_name(&s.region))
            .collect();
        console.detail(format!("  wall cluster {cluster}: {}", members.join(", ")));
    }
    let mut left_out = Vec::new();
    for unseen in &output.clusters.unseen {
        let regions: Vec<String> = unseen.regions.iter().map(region_name).collect();
        let why = if unseen.behind_walls {
            "the photos that saw it see its place through a wall".to_string()
        } else {
            format!(
                "seen by {} of the {} photos that look at its place",
                unseen.seen_by, unseen.looked_at_by
            )
        };
        console.say(format!("left out a wall ({why}): {}", regions.join(", ")));
        left_out.push(json!({"why": why, "regions": regions}));
    }
    let mut rooms_json = Vec::new();
    if !output.other_rooms.is_empty() {
        console.say(format!(
            "the photos show {} rooms; layout.json lists them all (rooms), the other files hold room 1",
            output.other_rooms.len() + 1
        ));
        for (k, (views, _, layout)) in output.rooms().into_iter().enumerate() {
            let (walls, floors, ceilings) = layout.counts();
            let names: Vec<String> = views.iter().map(|&v| name(v)).collect();
            console.say(format!(
                "  room {}: {walls} wall(s), {floors} floor, {ceilings} ceiling, from views {}",
                k + 1,
                names.join(", ")
            ));
            rooms_json.push(json!({
                "views": names, "walls": walls, "floors": floors, "ceilings": ceilings,
            }));
        }
    }
    let grouping = if room.views.len() > 1 {
        output.room_grouping.explain(&name)
    } else {
        Vec::new()
    };
    for line in &grouping {
        console.say(format!("  {line}"));
    }
    let mut rejected_json = Vec::new();
    for view in &output.views {
        for rejected in &view.rejected {
            console.say(format!(
                "  view {} region {} not used: {}",
                rejected.region.view, rejected.region.region, rejected.reason
            ));
            rejected_json.push(json!({
                "view": name(rejected.region.view),
                "region": rejected.region.region,
                "reason": rejected.reason,
            }));
        }
    }
    let scores = ground_truth_scores(&room, &output, options, &console)?;
    let seen = first_reports.into_inner().unwrap_or_default();
    let stages = stage_times(run_started, &seen, run_finished);
    let by_stage: Vec<String> = stages
        .iter()
        .map(|(stage, seconds)| format!("{stage} {seconds:.2} s"))
        .collect();
    console.say(format!("time by stage: {}", by_stage.join(", ")));
    let seconds = started.elapsed().as_secs_f64();
    console.say(format!(
        "wrote {}/{} in {seconds:.2} s",
        out.display(),
        EXPORTED_FILES.join(", ")
    ));
    let peak_gib = peak_memory_gib();
    if let Some(peak_gib) = peak_gib {
        console.say(format!("peak memory: {peak_gib:.2} GiB"));
    }
    if let Some(target) = &args.json {
        let summary = json!({
            "input": room.name,
            "cameras_from": cameras_from,
            "views": views,
            "layout": {
                "walls": walls,
                "floors": floors,
                "ceilings": ceilings,
                "lines": output.layout.lines.len(),
                "junctions": output.layout.junctions.len(),
                "wall_segments": output.clusters.segments.len(),
                "wall_clusters": cluster_count,
                "merge": format!("{:?}", output.clusters.method).to_lowercase(),
            },
            "left_out_walls": left_out,
            "rooms": rooms_json,
            "grouping": grouping,
            "rejected_regions": rejected_json,
            "ground_truth": scores,
            "stage_seconds": stages
                .iter()
                .map(|(stage, seconds)| json!({"stage": stage, "seconds": seconds}))
                .collect::<Vec<_>>(),
            "out": out,
            "files": EXPORTED_FILES,
            "seconds": seconds,
            "peak_memory_gib": peak_gib,
        });
        target.write(&summary, "summary", &console)?;
    }
    Ok(())
}

/// What `run` writes into its output folder (`colmap/` a folder of three files).
const EXPORTED_FILES: [&str; 8] = [
    "layout.json",
    "layout.obj",
    "layout.glb",
    "cloud.ply",
    "floorplan.svg",
    "floorplan.dxf",
    "colmap/",
    "transforms.json",
];
