//! `roomlayout eval`: every room of a dataset run and scored, pooled into one report
//! ([`roomlayout::eval::dataset::evaluate_dataset`] does the work).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use roomlayout::eval::PlaneThreshold;
use roomlayout::eval::dataset::{
    PartialReport, Shard, evaluate_dataset, evaluate_shard, merge_partials,
};
use roomlayout::eval::report::RoomOutcome;

use super::console::{Console, JsonTarget};
use super::options::PipelineArgs;

/// The arguments of `eval`.
#[derive(clap::Args, Debug)]
pub(super) struct EvalArgs {
    /// A Structured3D dataset root, scene or room.
    #[arg(required_unless_present = "merge_shards")]
    dataset: Option<PathBuf>,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Also write the report as JSON to FILE, or to stdout with `-` (the text then goes
    /// to stderr); with --shard: the shard's partial report, which --merge-shards pools.
    #[arg(long, value_name = "FILE|-", value_parser = JsonTarget::parse)]
    json: Option<JsonTarget>,
    /// Evaluate only every N-th room from room K (K/N, 0 ≤ K < N), in the order an
    /// unsharded run takes them; needs --json for the partial report.
    #[arg(long, value_name = "K/N", requires = "json")]
    shard: Option<Shard>,
    /// Pool these partial reports (of every shard) exactly as one run would, instead of
    /// evaluating (`--merge` is the wall merge method's).
    #[arg(long, value_name = "PART", num_args = 1.., conflicts_with_all = ["dataset", "shard"])]
    merge_shards: Vec<PathBuf>,
    /// Put each room's annotated doors and windows in its layout's walls (as opening
    /// edits) before scoring: measures the openings' path from an annotation to a scored
    /// layout (a run's own layouts have no openings).
    #[arg(long)]
    openings_from_annotation: bool,
    /// Accept every door and window the views' sensor depth (Structured3D `depth.png`)
    /// suggests into each layout before scoring: measures the suggestions the window
    /// offers.
    #[arg(long, conflicts_with = "openings_from_annotation")]
    openings_from_depth: bool,
}

/// Evaluates the dataset (or one shard of it, or merges shards) with a progress bar and
/// prints the pooled figures and every failed room (and writes the JSON report, when asked).
pub(super) fn eval(args: EvalArgs, console: Console) -> anyhow::Result<()> {
    let console = console.for_json(args.json.as_ref());
    if !args.merge_shards.is_empty() {
        return merge(&args.merge_shards, args.json.as_ref(), &console);
    }
    let mut options = args.pipeline.options_for("eval")?;
    options.openings_from_annotation = args.openings_from_annotation;
    options.openings_from_depth = args.openings_from_depth;
    let Some(dataset) = args.dataset.as_deref() else {
        anyhow::bail!("eval: give a dataset, or --merge-shards PART…");
    };
    let json_path = args.json.as_ref();
    let started = Instant::now();
    let bar = console.progress(ProgressBar::new(0));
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
    if let (Some(shard), Some(path)) = (args.shard, json_path) {
        let part = evaluate_shard(
            dataset,
            &options,
            shard,
            &progress,
            &AtomicBool::new(false),
            &|| started.elapsed().as_secs_f64(),
        )?;
        bar.finish_and_clear();
        let failed = part
            .outcomes
            .iter()
            .filter(|(_, o)| matches!(o, RoomOutcome::Failed(_)))
            .count();
        console.say(format!(
            "{}: shard {}/{}: {} of {} room(s), {failed} failed or skipped, {:.1} s",
            dataset.display(),
            shard.index,
            shard.count,
            part.outcomes.len(),
            part.rooms_total,
            part.seconds
        ));
        let value = serde_json::to_value(&part).context("serialising the partial report")?;
        path.write(
            &value,
            "partial report (pool the shards with eval --merge-shards)",
            &console,
        )?;
        return Ok(());
    }
    let evaluation = evaluate_dataset(dataset, &options, &progress, &AtomicBool::new(false))?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let report = evaluation.to_json(dataset, &options, seconds)?;
    print_report(
        &dataset.display().to_string(),
        &evaluation,
        seconds,
        &report,
        json_path,
        &console,
    )
}

/// Pools partial reports (`--merge-shards`) and prints and writes the result as one run would.
fn merge(
    paths: &[PathBuf],
    json_path: Option<&JsonTarget>,
    console: &Console,
) -> anyhow::Result<()> {
    let parts = paths
        .iter()
        .map(|p| {
            let bytes = std::fs::read(p).map_err(|e| roomlayout::Error::io(p, e))?;
            let part: PartialReport = roomlayout::io::parse_json(p, &bytes)?;
            Ok((p.clone(), part))
        })
        .collect::<roomlayout::Result<Vec<_>>>()?;
    let evaluation = merge_partials(&parts)?;
    let first = &parts[0].1;
    let seconds: f64 = parts.iter().map(|(_, p)| p.seconds).sum();
    let report = evaluation.to_json_with(&first.dataset, first.options.clone(), seconds)?;
    print_report(
        &first.dataset,
        &evaluation,
        seconds,
        &report,
        json_path,
        console,
    )
}

/// Prints the pooled figures and every failed room, and writes the JSON report.
fn print_report(
    dataset: &str,
    evaluation: &roomlayout::eval::dataset::DatasetEvaluation,
    seconds: f64,
    report: &serde_json::Value,
    json_path: Option<&JsonTarget>,
    console: &Console,
) -> anyhow::Result<()> {
    let pooled = &evaluation.report;
    let failed = &pooled.rooms_failed;
    let view_mean = |i: usize| [pooled.re_iou, pooled.re_pe, pooled.re_ee, pooled.re_rmse][i];
    let (rra, rta, maa) = (pooled.rra15, pooled.rta15, pooled.maa30);
    console.say(format!(
        "{}: {} room(s) evaluated, {} failed or skipped, {:.1} s",
        dataset,
        pooled.rooms,
        failed.len(),
        seconds
    ));
    console.say(format!(
        "{:<14} {:>9} {:>9}   (evaluated rooms only: {:>9} {:>9})",
        "3D planes", "precision", "recall", "precision", "recall"
    ));
    for threshold in PlaneThreshold::ALL {
        let key = threshold.key();
        let get =
            |m: &std::collections::BTreeMap<String, f64>| m.get(key).copied().unwrap_or(f64::NAN);
        console.say(format!(
            "{:<14} {:>9.4} {:>9.4}   {:>31.4} {:>9.4}",
            key,
            get(&pooled.plane_precision),
            get(&pooled.plane_recall),
            get(&pooled.plane_precision_evaluated_only),
            get(&pooled.plane_recall_evaluated_only),
        ));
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
    console.say(format!(
        "re-IoU {:.4}  re-PE {:.4}  re-EE {:.2} px  re-RMSE {:.4} m over {} views{nan_note}",
        view_mean(0),
        view_mean(1),
        view_mean(2),
        view_mean(3),
        pooled.views_evaluated,
    ));
    let show = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    console.say(format!(
        "wall ends: mean {} m, median {} m over {} ends; footprint IoU: mean {} over {} rooms",
        show(pooled.wall_end_error_m.mean),
        show(pooled.wall_end_error_m.median),
        pooled.wall_end_error_m.count,
        show(pooled.footprint_iou.mean),
        pooled.footprint_iou.count,
    ));
    let openings = &pooled.openings;
    if openings.gt_openings + openings.predicted_openings + openings.on_unshown > 0 {
        let unshown = match openings.on_unshown {
            0 => String::new(),
            n => format!(
                "; {n} more on doors or windows the photos show too little of to count, left out"
            ),
        };
        console.say(format!(
            "doors and windows: precision {:.4} recall {:.4} ({} of {} annotated matched, {} in the layouts; width error {} m{unshown})",
            pooled.opening_precision,
            pooled.opening_recall,
            openings.matched,
            openings.gt_openings,
            openings.predicted_openings,
            show(openings.mean_width_error_m),
        ));
    }
    match (rra, rta, maa) {
        (Some(a), Some(b), Some(c)) => {
            console.say(format!("RRA@15 {a:.4}  RTA@15 {b:.4}  mAA@30 {c:.4}"))
        }
        _ => console.say("poses given: RRA/RTA/mAA not applicable"),
    }
    for f in failed {
        console.say(format!("  failed: {}: {}", f.room, f.reason));
    }
    if pooled.rooms_failed_unknown_gt > 0 {
        console.say(format!(
            "  {} failed room(s) excluded from the pooled precision and recall: their ground truth could not be read",
            pooled.rooms_failed_unknown_gt
        ));
    }
    if console.verbose() {
        for outcome in &evaluation.outcomes {
            if let RoomOutcome::Evaluated(room) = outcome {
                console.detail(room_line(room));
            }
        }
    }
    if let Some(target) = json_path {
        target.write(report, "report", console)?;
    }
    Ok(())
}

/// One evaluated room's line for `-v`: its plane precision and recall at 10°/0.15 m and
/// what it missed.
fn room_line(room: &roomlayout::eval::RoomMetrics) -> String {
    let tp = room.true_positives.at(PlaneThreshold::HEADLINE) as f64;
    let missed = if room.missed_planes.is_empty() {
        String::new()
    } else {
        let ids: Vec<String> = room
            .missed_planes
            .iter()
            .map(|(id, kind)| format!("{} {id}", kind.name()))
            .collect();
        format!("; missed {}", ids.join(", "))
    };
    format!(
        "  {}: plane precision {:.3}, recall {:.3} (10°, 0.15 m), {} views{missed}",
        room.room,
        tp / room.predicted_planes.max(1) as f64,
        tp / room.gt_planes.max(1) as f64,
        room.views.len(),
    )
}
