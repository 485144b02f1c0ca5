//! `roomlayout run`: one room's layout, exported.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Context;
use roomlayout::eval::{evaluate_room, evaluate_rooms, mean};
use roomlayout::io::export::write_layout_with;
use roomlayout::io::input::{
    InputKind, InputSource, is_photo, open_as, open_input, read_photo_files,
};
use roomlayout::model::{PoseSource, RoomInput};
use roomlayout::pipeline::{Observer, Stage, run_input};

use serde_json::json;

use super::console::{Console, JsonTarget};
use super::options::{PipelineArgs, Poses, report_runtime, stage_spinner};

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

/// The input of `run`: a room, a `pairs.npz` or a reference cache (read as `kind` when
/// given), or several photo files (a pattern among them expanded); the demo room when
/// `inputs` is empty.
fn load_as(
    inputs: &[PathBuf],
    kind: Option<InputKind>,
) -> anyhow::Result<(RoomInput, InputSource)> {
    let inputs = expand_patterns(inputs)?;
    match inputs.as_slice() {
        [] => Ok((roomlayout::synth::demo_room()?, InputSource::Photos)),
        [path] if path.is_dir() || kind.is_some() => {
            let opened = match kind {
                Some(kind) => open_as(path, kind)?,
                None => open_input(path)?,
            };
            Ok((opened.room, opened.source))
        }
        [path] if !is_photo(path) => {
            let opened = open_input(path)?;
            Ok((opened.room, opened.source))
        }
        photos => {
            if kind.is_some() {
                anyhow::bail!(
                    "--input-as reads one folder; {} photo files are read as photos already",
                    photos.len()
                );
            }
            let room = read_photo_files(photos, &AtomicBool::new(false))?;
            Ok((room, InputSource::Photos))
        }
    }
}

/// `count` photos of the one photo folder in `inputs`, in name order: evenly spaced, or
/// by photo similarity ([`roomlayout::model::keyframes`]).
fn pick_frames(
    inputs: &[PathBuf],
    count: usize,
    by: FramesBy,
    console: &Console,
) -> anyhow::Result<RoomInput> {
    let [folder] = inputs else {
        anyhow::bail!("--frames N picks photos from one folder; give one folder of photos");
    };
    anyhow::ensure!(
        count >= 2,
        "--frames {count}: a room needs at least 2 photos"
    );
    anyhow::ensure!(
        folder.is_dir(),
        "{}: --frames N picks photos from a folder of photos",
        folder.display()
    );
    let all = roomlayout::io::input::photo_paths(folder)?;
    anyhow::ensure!(
        all.len() >= 2,
        "{}: expected at least two photos (*.jpg, *.jpeg, *.png), found {}",
        folder.display(),
        all.len()
    );
    let picked = match by {
        FramesBy::Stride => evenly_spaced(all.len(), count),
        FramesBy::Similarity => by_similarity(&all, count)?,
    };
    let paths: Vec<PathBuf> = picked.iter().map(|&i| all[i].clone()).collect();
    let how = match by {
        FramesBy::Stride => "evenly spaced".to_string(),
        FramesBy::Similarity => "each unlike the last one picked".to_string(),
    };
    console.say(format!(
        "frames: {} of the {} photos of {} (one in {:.1}, {how})",
        paths.len(),
        all.len(),
        folder.display(),
        all.len() as f64 / paths.len() as f64
    ));
    let names: Vec<String> = paths
        .iter()
        .map(|p| {
            p.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        })
        .collect();
    console.detail(format!("  picked: {}", names.join(", ")));
    Ok(read_photo_files(&paths, &AtomicBool::new(false))?)
}

/// `count` of the photos at `paths` (a clip's frames, in order) picked by their
/// similarity: each photo is read and described once (in parallel), then dropped.
fn by_similarity(paths: &[PathBuf], count: usize) -> anyhow::Result<Vec<usize>> {
    use rayon::prelude::*;
    let descriptors = paths
        .par_iter()
        .map(|path| {
            let (photo, _) = roomlayout::io::read_photo(path)?;
            Ok(roomlayout::infer::descriptor::describe_photo(&photo))
        })
        .collect::<roomlayout::Result<Vec<_>>>()?;
    let similarity = roomlayout::infer::descriptor::similarities(&descriptors)?;
    Ok(roomlayout::model::keyframes(
        &similarity,
        paths.len(),
        count,
    )?)
}

/// `count` indices into `0..len`, evenly spaced with the first and the last (all of
/// them when `count ≥ len`).
fn evenly_spaced(len: usize, count: usize) -> Vec<usize> {
    if count >= len {
        return (0..len).collect();
    }
    let mut picked: Vec<usize> = (0..count)
        .map(|i| ((i * (len - 1)) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    picked.dedup();
    picked
}

/// Each input that does not exist and holds a pattern character (`*`, `?`, `[`) replaced
/// by the files it matches, sorted by name (as a shell expands it, for a shell that does
/// not, or a quoted pattern); a pattern that matches nothing is an error naming it.
fn expand_patterns(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut expanded = Vec::new();
    for input in inputs {
        let text = input.to_string_lossy();
        if input.exists() || !text.contains(['*', '?', '[']) {
            expanded.push(input.clone());
            continue;
        }
        let mut matched: Vec<PathBuf> = glob::glob(&text)
            .with_context(|| format!("{text}: not a valid file pattern"))?
            .collect::<Result<_, _>>()
            .with_context(|| format!("{text}: a match could not be read"))?;
        if matched.is_empty() {
            anyhow::bail!("{text}: no file matches this pattern");
        }
        matched.sort();
        expanded.extend(matched);
    }
    Ok(expanded)
}

/// Sets every photo's focal prior from `--focal`: a number of pixels for all, or a file of
/// `NAME PX` lines (NAME a photo's file name or stem), which must name every photo.
fn set_focal_priors(room: &mut RoomInput, focal: &str) -> anyhow::Result<()> {
    use roomlayout::model::{FocalPrior, FocalPriorKind};
    let valid = |px: f64| px.is_finite() && px > 0.0;
    if let Ok(px) = focal.parse::<f64>() {
        anyhow::ensure!(
            valid(px),
            "--focal {focal}: expected a focal length in pixels above 0"
        );
        for view in &mut room.views {
            view.focal_prior = Some(FocalPrior {
                focal_px: px,
                kind: FocalPriorKind::Given,
            });
        }
        return Ok(());
    }
    let path = std::path::Path::new(focal);
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--focal {focal}: neither a number nor a readable file"))?;
    let mut given: Vec<(String, f64)> = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let parsed = line
            .rsplit_once(char::is_whitespace)
            .and_then(|(name, px)| Some((name.trim().to_owned(), px.parse::<f64>().ok()?)))
            .filter(|(name, px)| !name.is_empty() && valid(*px));
        let Some(entry) = parsed else {
            anyhow::bail!(
                "{}: line {}: expected `NAME PX` (a photo and its focal length in pixels), found `{line}`",
                path.display(),
                number + 1
            );
        };
        given.push(entry);
    }
    for view in &mut room.views {
        let stem_of = |name: &str| {
            std::path::Path::new(name)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        };
        let found = given
            .iter()
            .find(|(name, _)| *name == view.name || stem_of(name).as_deref() == Some(&view.name));
        let Some(&(_, px)) = found else {
            anyhow::bail!(
                "{}: no focal length for photo `{}`",
                path.display(),
                view.name
            );
        };
        view.focal_prior = Some(FocalPrior {
            focal_px: px,
            kind: FocalPriorKind::Given,
        });
    }
    Ok(())
}

/// Prints where each camera's focal length came from (one line when none had a prior),
/// and returns each view as JSON: its name, photo size, focal length in photo pixels,
/// where that came from, and the focal length its EXIF gave (`null` when none).
fn focal_sources(
    room: &RoomInput,
    scene: &roomlayout::model::AlignedScene,
    console: &Console,
) -> anyhow::Result<Vec<serde_json::Value>> {
    use roomlayout::model::{FocalPriorKind, FocalSource};
    let exif = |v: usize| {
        room.views[v]
            .focal_prior
            .filter(|p| p.kind != FocalPriorKind::Given)
    };
    let mut views = Vec::new();
    let mut lines = Vec::new();
    let intrinsics = roomlayout::io::export::photo_intrinsics(room, scene)?;
    for (v, (view, photo)) in room.views.iter().zip(&intrinsics).enumerate() {
        let (width, height) = view.image.dimensions();
        let source = scene
            .focal_sources
            .get(v)
            .copied()
            .unwrap_or(FocalSource::Estimated);
        let unused = match (source, exif(v)) {
            (FocalSource::Estimated, Some(p)) => format!(
                " (its EXIF says {:.1} px, not used: --focal exif uses it)",
                p.focal_px
            ),
            _ => String::new(),
        };
        lines.push(format!(
            "focal of {}: {:.1} px, {}{unused}",
            view.name,
            photo.fx,
            source.describe()
        ));
        views.push(json!({
            "name": view.name,
            "file": view.file,
            "width_px": width,
            "height_px": height,
            "focal_px": photo.fx,
            "focal_source": source,
            "exif_focal_px": exif(v).map(|p| p.focal_px),
        }));
    }
    let all = |wanted: FocalSource| scene.focal_sources.iter().all(|s| *s == wanted);
    let no_exif = (0..room.views.len()).all(|v| exif(v).is_none());
    if no_exif && all(FocalSource::Estimated) {
        console.say(
            "focal lengths: estimated from the pointmaps (no photo had one in its EXIF; --focal gives one)",
        );
        for line in &lines {
            console.detail(format!("  {line}"));
        }
    } else if !all(FocalSource::Given) || console.verbose() {
        for line in &lines {
            console.say(line);
        }
    }
    Ok(views)
}

/// Prints the room's scores against its ground truth (one room, or each of several) and
/// returns them as JSON.
fn ground_truth_scores(
    room: &RoomInput,
    output: &roomlayout::pipeline::RunOutput,
    options: &roomlayout::model::RunOptions,
    console: &Console,
) -> anyhow::Result<serde_json::Value> {
    let poses_given = options.poses == PoseSource::GroundTruth;
    let truth_rooms = room.ground_truth.as_ref().map_or(0, |t| t.rooms.len());
    let rate = |tp: usize, of: usize| tp as f64 / of.max(1) as f64;
    if truth_rooms > 1 {
        let mut rooms = Vec::new();
        for score in evaluate_rooms(room, output, poses_given)? {
            let tp = score.score.true_positives[1];
            let (precision, recall) = (
                rate(tp, score.score.predicted_planes),
                rate(tp, score.score.gt_planes),
            );
            console.say(format!(
                "ground-truth room {}: {} — plane precision {precision:.3}, recall {recall:.3} (10°, 0.15 m)",
                score.truth_room,
                match score.run_room {
                    Some(k) => format!("room {} ({} views)", k + 1, score.views.len()),
                    None => "no room found".to_string(),
                },
            ));
            rooms.push(json!({
                "truth_room": score.truth_room,
                "run_room": score.run_room.map(|k| k + 1),
                "plane_precision": precision,
                "plane_recall": recall,
            }));
        }
        return Ok(json!({"thresholds": "10°, 0.15 m", "rooms": rooms}));
    }
    if room.ground_truth.is_none() {
        return Ok(serde_json::Value::Null);
    }
    let metrics = evaluate_room(room, output, poses_given)?;
    let tp = metrics.true_positives[1];
    let (precision, recall) = (
        rate(tp, metrics.predicted_planes),
        rate(tp, metrics.gt_planes),
    );
    let view_mean = |i: usize| mean(metrics.views.iter().map(|v| v[i]));
    console.say(format!(
        "against ground truth: plane precision {precision:.3}, recall {recall:.3} (10°, 0.15 m); re-IoU {:.4}, re-PE {:.4}, re-EE {:.2} px, re-RMSE {:.3} m",
        view_mean(0),
        view_mean(1),
        view_mean(2),
        view_mean(3),
    ));
    let missed: Vec<String> = metrics
        .missed_planes
        .iter()
        .map(|(id, kind)| format!("{} {id}", kind.name()))
        .collect();
    let unmatched: Vec<String> = metrics
        .unmatched_planes
        .iter()
        .map(|&k| match output.layout.planes.get(k) {
            Some(p) => format!("{} {k}", p.kind.name()),
            None => format!("plane {k}"),
        })
        .collect();
    if !missed.is_empty() || !unmatched.is_empty() {
        let list = |items: &[String]| {
            if items.is_empty() {
                "none".to_string()
            } else {
                items.join(", ")
            }
        };
        console.say(format!(
            "  missed (ground-truth plane ids): {}; matching nothing (layout plane indices): {}",
            list(&missed),
            list(&unmatched),
        ));
    }
    let mut rotation_deg = json!(null);
    if let Some(errors) = metrics.pose_errors.as_ref().filter(|e| !e.is_empty()) {
        let mut rotation: Vec<f64> = errors.iter().map(|e| e.rotation_deg).collect();
        rotation.sort_by(f64::total_cmp);
        let at = |q: f64| rotation[((rotation.len() - 1) as f64 * q).round() as usize];
        let mean_deg = mean(rotation.iter().copied());
        console.say(format!(
            "cameras against ground truth, over all {} photo pairs: relative rotation error mean {mean_deg:.3}°, median {:.3}°, 95th percentile {:.3}°, max {:.3}°",
            rotation.len(),
            at(0.5),
            at(0.95),
            at(1.0)
        ));
        rotation_deg = json!({
            "pairs": rotation.len(),
            "mean": mean_deg,
            "median": at(0.5),
            "p95": at(0.95),
            "max": at(1.0),
        });
    }
    let finite = |x: f64| x.is_finite().then_some(x);
    Ok(json!({
        "thresholds": "10°, 0.15 m",
        "plane_precision": precision,
        "plane_recall": recall,
        "re_iou": finite(view_mean(0)),
        "re_pe": finite(view_mean(1)),
        "re_ee_px": finite(view_mean(2)),
        "re_rmse_m": finite(view_mean(3)),
        "missed_planes": missed,
        "unmatched_planes": unmatched,
        "relative_rotation_error_deg": rotation_deg,
    }))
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

/// This process's peak resident memory so far (Linux's `VmHWM`), GiB; `None` where
/// `/proc/self/status` does not say.
fn peak_memory_gib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / (1024.0 * 1024.0))
}

/// Each stage's name and seconds, from its first progress report to the next stage's
/// (the first from the run's start; the last to its end).
fn stage_times(
    started: Instant,
    first_reports: &[(Stage, Instant)],
    finished: Instant,
) -> Vec<(&'static str, f64)> {
    first_reports
        .iter()
        .enumerate()
        .map(|(k, (stage, at))| {
            let from = if k == 0 { started } else { *at };
            let to = first_reports.get(k + 1).map_or(finished, |(_, next)| *next);
            (stage.name(), to.duration_since(from).as_secs_f64())
        })
        .collect()
}
