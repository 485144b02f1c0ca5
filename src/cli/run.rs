//! `roomlayout run`: one room's layout, exported.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Context;
use roomlayout::eval::{evaluate_room, evaluate_rooms, mean};
use roomlayout::io::export::write_layout;
use roomlayout::io::input::{
    InputKind, InputSource, is_photo, open_as, open_input, read_photo_files,
};
use roomlayout::model::{PoseSource, RoomInput};
use roomlayout::pipeline::{Observer, Stage, run_input};

use super::options::{PipelineArgs, report_runtime, stage_spinner};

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
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Output folder.
    #[arg(long, default_value = "roomlayout-out")]
    out: PathBuf,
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

/// Reconstructs the input, exports the layout and prints a summary (and, with ground
/// truth, the room's scores).
pub(super) fn run(args: RunArgs) -> anyhow::Result<()> {
    let options = &args.pipeline.options()?;
    let out = args.out.as_path();
    let started = Instant::now();
    let (room, source) = load_as(&args.inputs, args.input_as.map(InputAs::kind))?;
    report_runtime(options)?;
    let spinner = stage_spinner()?;
    let first_reports: Mutex<Vec<(Stage, Instant)>> = Mutex::new(Vec::new());
    let progress = |stage: Stage, fraction: f64| {
        spinner.set_message(format!("{}: {:.0} %", stage.name(), 100.0 * fraction));
        if let Ok(mut seen) = first_reports.lock()
            && !seen.iter().any(|(s, _)| *s == stage)
        {
            seen.push((stage, Instant::now()));
        }
    };
    // The pair graph is printed before the network runs on it.
    // A hidden spinner (no terminal: a log, a pipe) drops its `println`s, so the line then
    // goes to stderr directly.
    let notice = |line: String| {
        if spinner.is_hidden() {
            eprintln!("{line}");
        } else {
            spinner.println(line);
        }
    };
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
    write_layout(out, &output.layout, &room, &output.scene, &[], listed)
        .context("exporting the layout (nothing of a previous export was changed)")?;
    let (walls, floors, ceilings) = output.layout.counts();
    println!("{}: {} views", room.name, room.views.len());
    println!(
        "layout: {walls} wall(s), {floors} floor, {ceilings} ceiling; {} lines, {} junctions; {} wall segments in {} clusters ({:?} merge)",
        output.layout.lines.len(),
        output.layout.junctions.len(),
        output.clusters.segments.len(),
        output.clusters.cluster_ids().len(),
        output.clusters.method
    );
    for unseen in &output.clusters.unseen {
        let regions: Vec<String> = unseen
            .regions
            .iter()
            .map(|r| format!("{} region {}", room.views[r.view].name, r.region))
            .collect();
        let why = if unseen.behind_walls {
            "the photos that saw it see its place through a wall".to_string()
        } else {
            format!(
                "seen by {} of the {} photos that look at its place",
                unseen.seen_by, unseen.looked_at_by
            )
        };
        println!("left out a wall ({why}): {}", regions.join(", "));
    }
    if !output.other_rooms.is_empty() {
        println!(
            "the photos show {} rooms; layout.json lists them all (rooms), the other files hold room 1",
            output.other_rooms.len() + 1
        );
        for (k, (views, _, layout)) in output.rooms().into_iter().enumerate() {
            let (walls, floors, ceilings) = layout.counts();
            let names: Vec<&str> = views.iter().map(|&v| room.views[v].name.as_str()).collect();
            println!(
                "  room {}: {walls} wall(s), {floors} floor, {ceilings} ceiling, from views {}",
                k + 1,
                names.join(", ")
            );
        }
    }
    if room.views.len() > 1 {
        let name = |v: usize| {
            room.views
                .get(v)
                .map_or_else(|| v.to_string(), |view| view.name.clone())
        };
        for line in output.room_grouping.explain(&name) {
            println!("  {line}");
        }
    }
    for view in &output.views {
        for rejected in &view.rejected {
            println!(
                "  view {} region {} not used: {}",
                rejected.region.view, rejected.region.region, rejected.reason
            );
        }
    }
    let truth_rooms = room.ground_truth.as_ref().map_or(0, |t| t.rooms.len());
    if truth_rooms > 1 {
        let poses_given = options.poses == PoseSource::GroundTruth;
        for score in evaluate_rooms(&room, &output, poses_given)? {
            let tp = score.score.true_positives[1] as f64;
            println!(
                "ground-truth room {}: {} — plane precision {:.3}, recall {:.3} (10°, 0.15 m)",
                score.truth_room,
                match score.run_room {
                    Some(k) => format!("room {} ({} views)", k + 1, score.views.len()),
                    None => "no room found".to_string(),
                },
                tp / score.score.predicted_planes.max(1) as f64,
                tp / score.score.gt_planes.max(1) as f64,
            );
        }
    } else if room.ground_truth.is_some() {
        let metrics = evaluate_room(&room, &output, options.poses == PoseSource::GroundTruth)?;
        let tp = metrics.true_positives[1] as f64;
        println!(
            "against ground truth: plane precision {:.3}, recall {:.3} (10°, 0.15 m); re-IoU {:.4}, re-PE {:.4}, re-EE {:.2} px, re-RMSE {:.3} m",
            tp / metrics.predicted_planes.max(1) as f64,
            tp / metrics.gt_planes.max(1) as f64,
            mean(metrics.views.iter().map(|v| v[0])),
            mean(metrics.views.iter().map(|v| v[1])),
            mean(metrics.views.iter().map(|v| v[2])),
            mean(metrics.views.iter().map(|v| v[3])),
        );
        if !metrics.missed_planes.is_empty() || !metrics.unmatched_planes.is_empty() {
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
            println!(
                "  missed (ground-truth plane ids): {}; matching nothing (layout plane indices): {}",
                if missed.is_empty() {
                    "none".to_string()
                } else {
                    missed.join(", ")
                },
                if unmatched.is_empty() {
                    "none".to_string()
                } else {
                    unmatched.join(", ")
                },
            );
        }
        if let Some(errors) = metrics.pose_errors.as_ref().filter(|e| !e.is_empty()) {
            let mut rotation: Vec<f64> = errors.iter().map(|e| e.rotation_deg).collect();
            rotation.sort_by(f64::total_cmp);
            let at = |q: f64| rotation[((rotation.len() - 1) as f64 * q).round() as usize];
            println!(
                "cameras against ground truth, over all {} photo pairs: relative rotation error mean {:.3}°, median {:.3}°, 95th percentile {:.3}°, max {:.3}°",
                rotation.len(),
                mean(rotation.iter().copied()),
                at(0.5),
                at(0.95),
                at(1.0)
            );
        }
    }
    let seen = first_reports.into_inner().unwrap_or_default();
    println!(
        "time by stage: {}",
        stage_times(run_started, &seen, run_finished)
    );
    println!(
        "wrote {}/layout.json, layout.obj, layout.glb, cloud.ply, floorplan.svg, floorplan.dxf in {:.2} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    if let Some(peak_gib) = peak_memory_gib() {
        println!("peak memory: {peak_gib:.2} GiB");
    }
    Ok(())
}

/// This process's peak resident memory so far (Linux's `VmHWM`), GiB; `None` where
/// `/proc/self/status` does not say.
fn peak_memory_gib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / (1024.0 * 1024.0))
}

/// `detect planes 0.12 s, pair pointmaps 40.3 s, …`: each stage from its first progress
/// report to the next stage's (the first from the run's start; the last to its end).
fn stage_times(started: Instant, first_reports: &[(Stage, Instant)], finished: Instant) -> String {
    first_reports
        .iter()
        .enumerate()
        .map(|(k, (stage, at))| {
            let from = if k == 0 { started } else { *at };
            let to = first_reports.get(k + 1).map_or(finished, |(_, next)| *next);
            format!(
                "{} {:.2} s",
                stage.name(),
                to.duration_since(from).as_secs_f64()
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}
