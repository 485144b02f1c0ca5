//! The `run` and `eval` subcommands.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use roomlayout::eval::report::{FailedRoom, RoomOutcome, pool};
use roomlayout::eval::{
    PLANE_THRESHOLDS, evaluate_room, ground_truth_plane_count, mean, pose_accuracy,
};
use roomlayout::io::export::write_layout;
use roomlayout::io::input::{InputKind, InputSource, open_as, open_input};
use roomlayout::io::structured3d::{find_rooms, read_room, split_multiview};
use roomlayout::model::RoomInput;
use roomlayout::pipeline::{
    Observer, PoseSource, RunOptions, Stage, run as run_pipeline, run_input,
};
use serde_json::json;

/// The input of `run`: a room, a `pairs.npz` or a reference cache (read as `kind` when
/// given); the demo room when `None`.
fn load_as(
    input: Option<&Path>,
    kind: Option<InputKind>,
) -> anyhow::Result<(RoomInput, InputSource)> {
    match input {
        Some(path) => {
            let opened = match kind {
                Some(kind) => open_as(path, kind)?,
                None => open_input(path)?,
            };
            Ok((opened.room, opened.source))
        }
        None => Ok((roomlayout::synth::demo_room()?, InputSource::Photos)),
    }
}

/// A spinner for one run's stages (`{stage}: {percent}`, with the time elapsed).
fn stage_spinner() -> anyhow::Result<ProgressBar> {
    let spinner = ProgressBar::new_spinner();
    spinner.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{elapsed}]").context("progress template")?,
    );
    spinner.enable_steady_tick(std::time::Duration::from_millis(100));
    Ok(spinner)
}

/// Chooses the ONNX runtime before a run that needs it and says which (and any warning).
pub fn report_runtime(options: &RunOptions) -> anyhow::Result<()> {
    #[cfg(feature = "onnx")]
    if let roomlayout::pipeline::Backend::Onnx(models) = &options.backend {
        let runtime = roomlayout::infer::onnx::runtime(models.options.runtime)?;
        eprintln!("models run on {}", runtime.active.describe());
        if let Some(warning) = &runtime.warning {
            eprintln!("warning: {warning}");
        }
    }
    #[cfg(not(feature = "onnx"))]
    let _ = options;
    Ok(())
}

/// `roomlayout run`.
pub fn run(
    input: Option<std::path::PathBuf>,
    input_as: Option<InputKind>,
    options: &RunOptions,
    out: &Path,
) -> anyhow::Result<()> {
    let started = Instant::now();
    let (room, source) = load_as(input.as_deref(), input_as)?;
    report_runtime(options)?;
    let spinner = stage_spinner()?;
    let progress = |stage: Stage, fraction: f64| {
        spinner.set_message(format!("{}: {:.0} %", stage.name(), 100.0 * fraction));
    };
    let observer = Observer {
        progress: &progress,
        partial: None,
    };
    let output = run_input(&room, &source, options, &observer, &AtomicBool::new(false))
        .with_context(|| format!("reconstructing {}", room.name))?;
    spinner.finish_and_clear();
    write_layout(out, &output.layout, &room, &output.scene, &[])
        .with_context(|| format!("exporting to {}", out.display()))?;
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
    for view in &output.views {
        for rejected in &view.rejected {
            println!(
                "  view {} region {} not used: {}",
                rejected.region.view, rejected.region.region, rejected.reason
            );
        }
    }
    if room.ground_truth.is_some() {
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
    }
    println!(
        "wrote {}/layout.json, layout.obj, layout.glb, cloud.ply in {:.2} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `roomlayout eval`.
pub fn eval(dataset: &Path, options: &RunOptions, json_path: Option<&Path>) -> anyhow::Result<()> {
    let started = Instant::now();
    let (rooms, skipped) = split_multiview(find_rooms(dataset)?);
    if rooms.is_empty() && skipped.is_empty() {
        bail!("{}: no rooms found", dataset.display());
    }
    let bar = ProgressBar::new(rooms.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} eval [{bar:40}] {pos}/{len} rooms, {elapsed} elapsed, ETA {eta}",
        )
        .context("progress template")?
        .progress_chars("=> "),
    );
    let poses_given = options.poses == PoseSource::GroundTruth;
    let mut outcomes: Vec<RoomOutcome> = skipped
        .iter()
        .map(|s| {
            RoomOutcome::Failed(FailedRoom {
                room: s.room.clone(),
                reason: s.reason.clone(),
                gt_planes: None,
                views: None,
            })
        })
        .collect();
    outcomes.extend(
        rooms
            .par_iter()
            .map(|location| {
                let outcome = match read_room(location) {
                    Err(e) => RoomOutcome::Failed(FailedRoom {
                        room: location.name(),
                        reason: e.to_string(),
                        gt_planes: None,
                        views: None,
                    }),
                    Ok(room) => {
                        match run_pipeline(&room, options, &|_, _| {}, &AtomicBool::new(false))
                            .and_then(|output| evaluate_room(&room, &output, poses_given))
                        {
                            Ok(m) => RoomOutcome::Evaluated(m),
                            Err(e) => RoomOutcome::Failed(FailedRoom {
                                room: location.name(),
                                reason: e.to_string(),
                                gt_planes: ground_truth_plane_count(&room).ok(),
                                views: Some(room.views.len()),
                            }),
                        }
                    }
                };
                bar.inc(1);
                outcome
            })
            .collect::<Vec<_>>(),
    );
    bar.finish_and_clear();
    let pooled = pool(&outcomes, poses_given);
    let seconds = started.elapsed().as_secs_f64();
    let mut report = serde_json::to_value(&pooled).context("serialising the report")?;
    report["dataset"] = json!(dataset.display().to_string());
    report["seconds"] = json!(seconds);
    report["options"] = json!({
        "noise": options.oracle.noise,
        "noise_profile": options.oracle.profile,
        "oracle_errors": options.oracle.overrides,
        "seed": options.oracle.seed,
        "detector": options.detector,
        "poses": if poses_given { "gt" } else { "align" },
        "merge": format!("{:?}", options.merge).to_lowercase(),
    });
    let failed = &pooled.rooms_failed;
    let view_mean = |i: usize| [pooled.re_iou, pooled.re_pe, pooled.re_ee, pooled.re_rmse][i];
    let (rra, rta, maa) = (pooled.rra15, pooled.rta15, pooled.maa30);
    println!(
        "{}: {} room(s) evaluated, {} failed or skipped, {:.1} s",
        dataset.display(),
        pooled.rooms,
        failed.len(),
        seconds
    );
    println!(
        "{:<14} {:>9} {:>9}   (evaluated rooms only: {:>9} {:>9})",
        "3D planes", "precision", "recall", "precision", "recall"
    );
    for (_, _, key) in PLANE_THRESHOLDS {
        let get =
            |m: &std::collections::BTreeMap<String, f64>| m.get(key).copied().unwrap_or(f64::NAN);
        println!(
            "{:<14} {:>9.4} {:>9.4}   {:>31.4} {:>9.4}",
            key,
            get(&pooled.plane_precision),
            get(&pooled.plane_recall),
            get(&pooled.plane_precision_evaluated_only),
            get(&pooled.plane_recall_evaluated_only),
        );
    }
    let nan_note = if pooled.nan_views.values().any(|&n| n > 0) {
        format!(
            " (NaN views: re-IoU {}, re-PE {}, re-EE {}, re-RMSE {})",
            pooled.nan_views["re_iou"],
            pooled.nan_views["re_pe"],
            pooled.nan_views["re_ee"],
            pooled.nan_views["re_rmse"]
        )
    } else {
        String::new()
    };
    println!(
        "re-IoU {:.4}  re-PE {:.4}  re-EE {:.2} px  re-RMSE {:.4} m over {} views{nan_note}",
        view_mean(0),
        view_mean(1),
        view_mean(2),
        view_mean(3),
        pooled.views_evaluated,
    );
    let show = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    println!(
        "wall ends: mean {} m, median {} m over {} ends; footprint IoU: mean {} over {} rooms",
        show(pooled.wall_end_error_m.mean),
        show(pooled.wall_end_error_m.median),
        pooled.wall_end_error_m.count,
        show(pooled.footprint_iou.mean),
        pooled.footprint_iou.count,
    );
    match (rra, rta, maa) {
        (Some(a), Some(b), Some(c)) => println!("RRA@15 {a:.4}  RTA@15 {b:.4}  mAA@30 {c:.4}"),
        _ => println!("poses given: RRA/RTA/mAA not applicable"),
    }
    for f in failed {
        println!("  failed: {}: {}", f.room, f.reason);
    }
    if let Some(path) = json_path {
        let bytes = serde_json::to_vec_pretty(&report).context("serialising the report")?;
        roomlayout::io::write_atomic(path, &bytes)?;
        println!("report: {}", path.display());
    }
    Ok(())
}

/// `roomlayout align`.
pub fn align(
    path: &Path,
    graph: roomlayout::align::global::PairGraph,
    options: roomlayout::align::global::AlignOptions,
    json_path: Option<&Path>,
) -> anyhow::Result<()> {
    use roomlayout::align::global::align as align_pairs;
    use roomlayout::eval::pose_errors;
    let file = roomlayout::io::pairs_npz::read_pairs_npz(path)?;
    let wanted = graph.pairs(file.view_count)?;
    let mut pairs = Vec::with_capacity(wanted.len());
    for (i, j) in &wanted {
        let pair = file
            .pairs
            .iter()
            .find(|p| (p.first, p.second) == (*i, *j))
            .with_context(|| {
                format!(
                    "{}: the {graph:?} graph needs pair ({i}, {j}), which the file does not have",
                    path.display()
                )
            })?;
        pairs.push(pair.clone());
    }
    let started = Instant::now();
    let alignment = align_pairs(&pairs, file.view_count, &options)
        .with_context(|| format!("aligning {}", path.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    println!(
        "{}: {} views, {} pairs; {} rounds, final loss {:.6}, {:.3} s",
        path.display(),
        file.view_count,
        pairs.len(),
        alignment.iterations,
        alignment.final_loss,
        seconds
    );
    for (v, (pose, f)) in alignment
        .scene
        .world_from_cam
        .iter()
        .zip(&alignment.focal_px)
        .enumerate()
    {
        let known = file
            .focal_px
            .as_ref()
            .map_or(String::new(), |k| format!(" (file: {:.1})", k[v]));
        println!(
            "  view {v}: centre {:.4?}, focal {f:.1} px{known}",
            pose.translation.to_array()
        );
    }
    let mut report = json!({
        "world_from_cam": alignment.scene.world_from_cam,
        "focal_px": alignment.focal_px,
        "seconds": seconds,
        "final_loss": alignment.final_loss,
        "iterations": alignment.iterations,
        "pair_scales": alignment.pair_scales,
    });
    if let Some(truth) = &file.gt_world_from_cam {
        let errors = pose_errors(&alignment.scene.world_from_cam, truth);
        let (rra, rta, maa) = pose_accuracy(&errors);
        let rot = mean(errors.iter().map(|e| e.rotation_deg));
        let trans = mean(errors.iter().map(|e| e.translation_deg));
        println!(
            "against gt_world_from_cam: RRA@15 {rra:.3}, RTA@15 {rta:.3}, mAA@30 {maa:.3}; mean rotation error {rot:.3}°, mean translation direction error {trans:.3}°"
        );
        report["rra15"] = json!(rra);
        report["rta15"] = json!(rta);
        report["maa30"] = json!(maa);
        report["mean_rot_err_deg"] = json!(rot);
        report["mean_trans_err_deg"] = json!(trans);
    }
    if let Some(out) = json_path {
        let bytes = serde_json::to_vec_pretty(&report).context("serialising the result")?;
        roomlayout::io::write_atomic(out, &bytes)?;
        println!("result: {}", out.display());
    }
    Ok(())
}

/// The arguments of `roomlayout render`.
#[cfg(feature = "gui")]
pub struct RenderArgs {
    pub input: Option<std::path::PathBuf>,
    /// Distinct, in order.
    pub pictures: Vec<roomlayout::app::headless::Picture>,
    pub out: std::path::PathBuf,
    pub size: (u32, u32),
    pub scale: f32,
    pub camera: Option<String>,
    pub color_mode: roomlayout::render::gpu::ColorMode,
    pub step: roomlayout::app::birdseye::Step,
    pub options: RunOptions,
}

/// `roomlayout render`: opens and runs the input, then draws the chosen panels offscreen.
#[cfg(feature = "gui")]
pub fn render(args: RenderArgs) -> anyhow::Result<()> {
    use roomlayout::app::headless::{CameraView, PictureOptions, open_and_run, render_pictures};

    let pictures = args.pictures;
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
    settings.scene.color_mode = args.color_mode;
    settings.step = args.step;
    report_runtime(&args.options)?;
    let spinner = stage_spinner()?;
    let progress = |stage: Stage, fraction: f64| {
        spinner.set_message(format!("{}: {:.0} %", stage.name(), 100.0 * fraction));
    };
    let mut state = open_and_run(args.input.as_deref(), &args.options, &progress)
        .map_err(anyhow::Error::msg)?;
    if let Some(note) = state.error.take() {
        spinner.suspend(|| eprintln!("warning: {note}"));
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
        println!(
            "{}: {} ({}x{} px)",
            picture.name(),
            path.display(),
            image.width(),
            image.height()
        );
    }
    Ok(())
}

/// `roomlayout pairs`: the oracle's predictions of every pair of `graph` as a pairs.npz.
pub fn write_oracle_pairs(
    room_path: &Path,
    out: &Path,
    graph: roomlayout::align::global::PairGraph,
    with_focal: bool,
    detections: Option<&Path>,
    options: &RunOptions,
) -> anyhow::Result<()> {
    use roomlayout::infer::oracle::Oracle;
    use roomlayout::infer::{PlaneDetector, PointmapNetwork};
    use roomlayout::io::pairs_npz::{PairsFile, write_pairs_npz};
    let room = roomlayout::io::structured3d::read_single_room(room_path)?;
    let oracle = Oracle::new(&room, options.oracle.clone())?;
    let wanted = graph.pairs(room.views.len())?;
    let pairs = wanted
        .par_iter()
        .map(|&(i, j)| oracle.predict(&room, i, j))
        .collect::<roomlayout::Result<Vec<_>>>()?;
    let file = PairsFile {
        view_count: room.views.len(),
        pairs,
        focal_px: with_focal.then(|| oracle.views.iter().map(|v| v.intrinsics.fx).collect()),
        gt_world_from_cam: Some(oracle.views.iter().map(|v| v.world_from_cam).collect()),
    };
    write_pairs_npz(out, &file)?;
    if let Some(path) = detections {
        let regions = (0..room.views.len())
            .map(|v| oracle.detect(&room, v))
            .collect::<roomlayout::Result<Vec<_>>>()?;
        let photo_per_network_px = room.views[0].intrinsics.map_or(1.0, |k| {
            k.width as f64 / oracle.views[0].intrinsics.width as f64
        });
        let value =
            roomlayout::io::reference_cache::detections_json(&regions, photo_per_network_px);
        let bytes = serde_json::to_vec(&value).context("serialising the detections")?;
        roomlayout::io::write_atomic(path, &bytes)?;
        println!("detections written to {}", path.display());
    }
    println!(
        "{}: {} views, {} pairs ({}) written to {}",
        room.name,
        file.view_count,
        file.pairs.len(),
        options.oracle.describe(),
        out.display()
    );
    Ok(())
}

/// `roomlayout score`: another tool's planes scored as `eval` scores ours.
pub fn score(
    room_path: &Path,
    layout_path: &Path,
    poses_given: bool,
    json_path: Option<&Path>,
) -> anyhow::Result<()> {
    use roomlayout::geom::{Plane, Pose};
    let room = roomlayout::io::structured3d::read_single_room(room_path)?;
    let text = std::fs::read_to_string(layout_path)
        .with_context(|| format!("reading {}", layout_path.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not JSON", layout_path.display()))?;
    let cameras = value["cameras"]
        .as_array()
        .with_context(|| format!("{}: expected a `cameras` list", layout_path.display()))?;
    let poses = cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            serde_json::from_value::<Pose>(c["world_from_cam"].clone()).with_context(|| {
                format!(
                    "{}: cameras[{i}].world_from_cam is not a row-major 4×4 rigid transform",
                    layout_path.display()
                )
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if poses.len() != room.views.len() {
        bail!(
            "{}: {} cameras, but the room {} has {} views",
            layout_path.display(),
            poses.len(),
            room.name,
            room.views.len()
        );
    }
    let planes = value["planes"]
        .as_array()
        .with_context(|| format!("{}: expected a `planes` list", layout_path.display()))?
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let normal: [f64; 3] =
                serde_json::from_value(p["normal"].clone()).with_context(|| {
                    format!(
                        "{}: planes[{i}].normal is not three numbers",
                        layout_path.display()
                    )
                })?;
            let offset = p["offset"].as_f64().with_context(|| {
                format!(
                    "{}: planes[{i}].offset is not a number",
                    layout_path.display()
                )
            })?;
            Plane::new(glam::DVec3::from_array(normal), offset)
                .with_context(|| format!("{}: planes[{i}]", layout_path.display()))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let s = roomlayout::eval::score_planes(&room, &planes, &poses, poses_given)?;
    let mut precision = serde_json::Map::new();
    let mut recall = serde_json::Map::new();
    println!(
        "{}: {} predicted planes, {} ground-truth planes",
        layout_path.display(),
        s.predicted_planes,
        s.gt_planes
    );
    for (k, (_, _, key)) in PLANE_THRESHOLDS.iter().enumerate() {
        let tp = s.true_positives[k] as f64;
        let (p, r) = (
            tp / s.predicted_planes.max(1) as f64,
            tp / s.gt_planes.max(1) as f64,
        );
        println!("{key:<14} precision {p:.4} recall {r:.4}");
        precision.insert(key.to_string(), json!(p));
        recall.insert(key.to_string(), json!(r));
    }
    if let Some(path) = json_path {
        let mut report = serde_json::to_value(&s).context("serialising the score")?;
        report["plane_precision"] = precision.into();
        report["plane_recall"] = recall.into();
        let bytes = serde_json::to_vec_pretty(&report).context("serialising the score")?;
        roomlayout::io::write_atomic(path, &bytes)?;
    }
    Ok(())
}
