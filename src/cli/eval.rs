//! `roomlayout eval`: every room of a dataset run and scored, pooled into one report
//! ([`roomlayout::eval::dataset::evaluate_dataset`] does the work).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use roomlayout::eval::PLANE_THRESHOLDS;
use roomlayout::eval::dataset::evaluate_dataset;

use super::options::PipelineArgs;

/// The arguments of `eval`.
#[derive(clap::Args, Debug)]
pub(super) struct EvalArgs {
    /// A Structured3D dataset root, scene or room.
    dataset: PathBuf,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Also write the report as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Evaluates the dataset with a progress bar and prints the pooled figures and every
/// failed room (and writes the JSON report, when asked).
pub(super) fn eval(args: EvalArgs) -> anyhow::Result<()> {
    let options = args.pipeline.options()?;
    let (dataset, json_path) = (args.dataset.as_path(), args.json.as_deref());
    let started = Instant::now();
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} eval [{bar:40}] {pos}/{len} rooms, {elapsed} elapsed, ETA {eta}",
        )
        .context("progress template")?
        .progress_chars("=> "),
    );
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let evaluation = evaluate_dataset(dataset, &options, &progress, &AtomicBool::new(false))?;
    bar.finish_and_clear();
    let pooled = &evaluation.report;
    let seconds = started.elapsed().as_secs_f64();
    let report = evaluation.to_json(dataset, &options, seconds)?;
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
