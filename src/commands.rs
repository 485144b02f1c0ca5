//! The `run` and `eval` subcommands.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use roomlayout::eval::{PLANE_THRESHOLDS, RoomMetrics, evaluate_room, mean, pose_accuracy};
use roomlayout::io::export::write_layout;
use roomlayout::io::input::{InputSource, open_input};
use roomlayout::io::structured3d::{find_rooms, read_room, split_multiview};
use roomlayout::model::RoomInput;
use roomlayout::pipeline::{
    Observer, PoseSource, RunOptions, Stage, run as run_pipeline, run_input,
};
use serde_json::json;

/// The input of `run`: a room, a `pairs.npz` or a reference cache; the demo room when `None`.
fn load(input: Option<&Path>) -> anyhow::Result<(RoomInput, InputSource)> {
    match input {
        Some(path) => {
            let opened = open_input(path)?;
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
    options: &RunOptions,
    out: &Path,
) -> anyhow::Result<()> {
    let started = Instant::now();
    let (room, source) = load(input.as_deref())?;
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
    let results: Vec<(String, Result<RoomMetrics, String>)> = rooms
        .par_iter()
        .map(|location| {
            let result = (|| -> roomlayout::Result<RoomMetrics> {
                let room = read_room(location)?;
                let output = run_pipeline(&room, options, &|_, _| {}, &AtomicBool::new(false))?;
                evaluate_room(&room, &output, poses_given)
            })();
            bar.inc(1);
            (location.name(), result.map_err(|e| e.to_string()))
        })
        .collect();
    bar.finish_and_clear();
    let mut failed: Vec<serde_json::Value> = skipped
        .iter()
        .map(|s| json!({"room": s.room, "reason": s.reason}))
        .collect();
    let mut metrics = Vec::new();
    for (room, result) in results {
        match result {
            Ok(m) => metrics.push(m),
            Err(reason) => failed.push(json!({"room": room, "reason": reason})),
        }
    }
    let sum = |f: &dyn Fn(&RoomMetrics) -> usize| metrics.iter().map(f).sum::<usize>();
    let predicted = sum(&|m| m.predicted_planes);
    let truth = sum(&|m| m.gt_planes);
    let mut precision = serde_json::Map::new();
    let mut recall = serde_json::Map::new();
    for (k, (_, _, key)) in PLANE_THRESHOLDS.iter().enumerate() {
        let tp = sum(&|m| m.true_positives[k]) as f64;
        precision.insert(key.to_string(), json!(tp / predicted.max(1) as f64));
        recall.insert(key.to_string(), json!(tp / truth.max(1) as f64));
    }
    let view_mean = |i: usize| {
        mean(
            metrics
                .iter()
                .flat_map(|m| m.views.iter().map(move |v| v[i])),
        )
    };
    let (rra, rta, maa) = if poses_given {
        (None, None, None)
    } else {
        let errors: Vec<_> = metrics
            .iter()
            .flat_map(|m| m.pose_errors.clone().unwrap_or_default())
            .collect();
        let (a, b, c) = pose_accuracy(&errors);
        (Some(a), Some(b), Some(c))
    };
    let seconds = started.elapsed().as_secs_f64();
    let report = json!({
        "dataset": dataset.display().to_string(),
        "rooms": metrics.len(),
        "rooms_failed": failed,
        "plane_precision": precision,
        "plane_recall": recall,
        "re_iou": view_mean(0),
        "re_pe": view_mean(1),
        "re_ee": view_mean(2),
        "re_rmse": view_mean(3),
        "rra15": rra,
        "rta15": rta,
        "maa30": maa,
        "seconds": seconds,
        "options": {
            "noise": options.oracle.noise,
            "seed": options.oracle.seed,
            "poses": if poses_given { "gt" } else { "align" },
            "merge": format!("{:?}", options.merge).to_lowercase(),
        },
    });
    println!(
        "{}: {} room(s) evaluated, {} failed or skipped, {:.1} s",
        dataset.display(),
        metrics.len(),
        failed.len(),
        seconds
    );
    println!("{:<14} {:>9} {:>9}", "3D planes", "precision", "recall");
    for (_, _, key) in PLANE_THRESHOLDS {
        println!(
            "{:<14} {:>9.4} {:>9.4}",
            key,
            report["plane_precision"][key].as_f64().unwrap_or(f64::NAN),
            report["plane_recall"][key].as_f64().unwrap_or(f64::NAN)
        );
    }
    println!(
        "re-IoU {:.4}  re-PE {:.4}  re-EE {:.2} px  re-RMSE {:.4} m",
        view_mean(0),
        view_mean(1),
        view_mean(2),
        view_mean(3)
    );
    match (rra, rta, maa) {
        (Some(a), Some(b), Some(c)) => println!("RRA@15 {a:.4}  RTA@15 {b:.4}  mAA@30 {c:.4}"),
        _ => println!("poses given: RRA/RTA/mAA not applicable"),
    }
    for f in &failed {
        println!(
            "  failed: {}: {}",
            f["room"].as_str().unwrap_or("?"),
            f["reason"].as_str().unwrap_or("?")
        );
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
    iterations: usize,
    metric: bool,
    json_path: Option<&Path>,
) -> anyhow::Result<()> {
    use roomlayout::align::global::{AlignOptions, align as align_pairs};
    use roomlayout::eval::pose_errors;
    use roomlayout::model::Scale;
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
    let options = AlignOptions {
        iterations,
        scale: if metric {
            Scale::Metric
        } else {
            Scale::Arbitrary
        },
        ..AlignOptions::default()
    };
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
