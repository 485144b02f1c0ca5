//! The whole photo path at full size: photos → pointmaps → alignment → f3, for a 5-photo
//! synthetic room, with the published architecture's graphs (random weights, which cost
//! what the real ones cost), fp32 and int8, complete and sparse pair graphs, and beside it
//! the PyTorch pipeline users run today (mini-dust3r's inference on the same pairs and
//! DUSt3R's global alignment).
//!
//! ```sh
//! cargo bench --bench network                      # everything (about 30 min on 2 cores)
//! cargo bench --bench network -- --only split-fp32-complete,pytorch-complete
//! cargo bench --bench network -- --list            # the configurations
//! ```
//!
//! The full-size files come from `${ROOMLAYOUT_MODEL_CACHE:-~/.cache/roomlayout/full}`;
//! missing ones are made first (`tools/full_models.sh`, `tools/quantize_onnx.py`: needs
//! python3 with torch, onnx, onnxruntime and mini-dust3r). Each configuration is one
//! `roomlayout run` process (or one Python process), so its peak memory is its own, and its
//! model files are read once before it starts, so the page cache holds them (as on a second
//! run) and the disk's speed does not count. The table
//! goes to stdout as markdown and to `target/bench-network.json`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};

/// One way to run the photo path.
struct Config {
    name: &'static str,
    what: &'static str,
    kind: Kind,
}

enum Kind {
    /// `roomlayout run` with these graphs (`encoder, Some(decoder)` or `one graph, None`),
    /// pair graph and extra flags.
    Roomlayout {
        model: &'static str,
        decoder: Option<&'static str>,
        graph: &'static str,
        flags: &'static [&'static str],
    },
    /// `tools/bench_pytorch_photos.py` with this DUSt3R scene graph.
    PyTorch { graph: &'static str },
}

const SPARSE: &str = "swin-1";

fn configs() -> Vec<Config> {
    let split = |name, what, int8: bool, graph, flags| Config {
        name,
        what,
        kind: Kind::Roomlayout {
            model: if int8 {
                "pointmap_full_encoder_int8.onnx"
            } else {
                "pointmap_full_encoder.onnx"
            },
            decoder: Some(if int8 {
                "pointmap_full_decoder_int8.onnx"
            } else {
                "pointmap_full_decoder.onnx"
            }),
            graph,
            flags,
        },
    };
    vec![
        split(
            "split-fp32-complete",
            "roomlayout, split graphs, fp32, complete graph",
            false,
            "complete",
            &[],
        ),
        Config {
            name: "onegraph-fp32-complete",
            what: "roomlayout, one graph, fp32, complete graph",
            kind: Kind::Roomlayout {
                model: "pointmap_full.onnx",
                decoder: None,
                graph: "complete",
                flags: &[],
            },
        },
        split(
            "split-int8-complete",
            "roomlayout, split graphs, int8, complete graph",
            true,
            "complete",
            &[],
        ),
        split(
            "split-fp32-sparse",
            "roomlayout, split graphs, fp32, sparse graph (swin-1)",
            false,
            SPARSE,
            &[],
        ),
        split(
            "split-int8-sparse",
            "roomlayout, split graphs, int8, sparse graph (swin-1)",
            true,
            SPARSE,
            &[],
        ),
        split(
            "split-fp32-complete-overlap",
            "roomlayout, split graphs, fp32, complete, encoder overlapped (--overlap-encoder)",
            false,
            "complete",
            &["--overlap-encoder"],
        ),
        Config {
            name: "pytorch-complete",
            what: "PyTorch: mini-dust3r inference (batch 1) + DUSt3R GA (150 it.), complete",
            kind: Kind::PyTorch { graph: "complete" },
        },
        Config {
            name: "pytorch-sparse",
            what: "PyTorch: mini-dust3r inference (batch 1) + DUSt3R GA (150 it.), swin-1",
            kind: Kind::PyTorch { graph: SPARSE },
        },
    ]
}

/// What one configuration measured.
#[derive(serde::Serialize)]
struct Measured {
    name: String,
    what: String,
    pairs: usize,
    total_s: f64,
    /// Stage name → seconds (roomlayout's `time by stage`, or PyTorch's inference and
    /// alignment).
    stages: Vec<(String, f64)>,
    peak_memory_gib: f64,
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let all = configs();
    if args.iter().any(|a| a == "--list") {
        for c in &all {
            println!("{:30} {}", c.name, c.what);
        }
        return Ok(());
    }
    let only: Option<Vec<String>> = args
        .iter()
        .position(|a| a == "--only")
        .map(|i| {
            args.get(i + 1)
                .map(|l| l.split(',').map(str::to_string).collect())
                .context("--only needs a comma-separated list of configurations (--list)")
        })
        .transpose()?;
    if let Some(only) = &only
        && let Some(unknown) = only.iter().find(|o| !all.iter().any(|c| c.name == *o))
    {
        bail!("--only: no configuration `{unknown}` (--list shows them)");
    }
    let chosen: Vec<&Config> = all
        .iter()
        .filter(|c| only.as_ref().is_none_or(|o| o.iter().any(|n| n == c.name)))
        .collect();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cache = model_cache()?;
    ensure_models(&root, &cache, &chosen)?;
    let work = root.join("target").join("bench-network");
    let photos = ensure_photos(&work)?;
    let mut results = Vec::new();
    for config in chosen {
        eprintln!("== {} ({})", config.name, config.what);
        warm_page_cache(&cache, config)?;
        let measured = match &config.kind {
            Kind::Roomlayout {
                model,
                decoder,
                graph,
                flags,
            } => run_roomlayout(
                config,
                &cache,
                &photos,
                &work,
                (model, *decoder),
                graph,
                flags,
            )?,
            Kind::PyTorch { graph } => run_pytorch(config, &root, &cache, &photos, graph)?,
        };
        eprintln!(
            "   {:.1} s, {:.2} GiB, {}",
            measured.total_s,
            measured.peak_memory_gib,
            stages_text(&measured.stages)
        );
        results.push(measured);
    }
    println!("| configuration | pairs | total | stages | peak memory |");
    println!("|---|---|---|---|---|");
    for m in &results {
        println!(
            "| {} | {} | {:.1} s | {} | {:.2} GiB |",
            m.what,
            m.pairs,
            m.total_s,
            stages_text(&m.stages),
            m.peak_memory_gib
        );
    }
    let json = root.join("target").join("bench-network.json");
    std::fs::write(&json, serde_json::to_string_pretty(&results)?)
        .with_context(|| format!("writing {}", json.display()))?;
    eprintln!("wrote {}", json.display());
    Ok(())
}

fn stages_text(stages: &[(String, f64)]) -> String {
    stages
        .iter()
        .map(|(name, s)| format!("{name} {s:.1} s"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn model_cache() -> Result<PathBuf> {
    if let Some(dir) = std::env::var_os("ROOMLAYOUT_MODEL_CACHE") {
        return Ok(PathBuf::from(dir));
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .context("no ROOMLAYOUT_MODEL_CACHE, XDG_CACHE_HOME or HOME to find the model cache")?;
    Ok(base.join("roomlayout").join("full"))
}

/// Makes the full-size files the chosen configurations need, when missing.
fn ensure_models(root: &Path, cache: &Path, chosen: &[&Config]) -> Result<()> {
    let needs = |file: &str| chosen.iter().any(|c| uses(c, file));
    let missing = |file: &str| needs(file) && !cache.join(file).is_file();
    if missing("pointmap_full_decoder.onnx")
        || missing("pointmap_full.onnx")
        || missing("pointmap_full_decoder_int8.onnx")
        || chosen
            .iter()
            .any(|c| matches!(c.kind, Kind::PyTorch { .. }))
            && !cache.join("random_full_checkpoint.pth").is_file()
    {
        let mut command = Command::new("bash");
        command
            .arg(root.join("tools").join("full_models.sh"))
            .env("ROOMLAYOUT_MODEL_CACHE", cache);
        if !needs("pointmap_full.onnx") {
            command.arg("--split");
        }
        check(command, "tools/full_models.sh")?;
    }
    for (fp32, int8) in [
        (
            "pointmap_full_encoder.onnx",
            "pointmap_full_encoder_int8.onnx",
        ),
        (
            "pointmap_full_decoder.onnx",
            "pointmap_full_decoder_int8.onnx",
        ),
    ] {
        if missing(int8) {
            let mut command = Command::new("python3");
            command
                .arg(root.join("tools").join("quantize_onnx.py"))
                .arg(cache.join(fp32))
                .arg(cache.join(int8));
            check(command, "tools/quantize_onnx.py")?;
        }
    }
    Ok(())
}

/// Reads the configuration's model files once, so every configuration starts with them in
/// the page cache (as a user's second run does) and the disk's speed does not count.
fn warm_page_cache(cache: &Path, config: &Config) -> Result<()> {
    let files: Vec<&str> = match &config.kind {
        Kind::Roomlayout { model, decoder, .. } => {
            let mut files = vec![*model];
            files.extend(*decoder);
            if *model == "pointmap_full.onnx" {
                files.push("pointmap_full.onnx.data");
            }
            files
        }
        Kind::PyTorch { .. } => vec!["random_full_checkpoint.pth"],
    };
    for file in files {
        let path = cache.join(file);
        let mut reader =
            std::fs::File::open(&path).with_context(|| format!("opening {}", path.display()))?;
        std::io::copy(&mut reader, &mut std::io::sink())
            .with_context(|| format!("reading {}", path.display()))?;
    }
    Ok(())
}

fn uses(config: &Config, file: &str) -> bool {
    match &config.kind {
        Kind::Roomlayout { model, decoder, .. } => *model == file || *decoder == Some(file),
        Kind::PyTorch { .. } => file == "random_full_checkpoint.pth",
    }
}

/// Runs `command` to its end; its stdout, or an error with both streams when it fails.
fn stdout_of(mut command: Command, what: &str) -> Result<String> {
    let output = command
        .output()
        .with_context(|| format!("starting {what}"))?;
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    if !output.status.success() {
        bail!(
            "{what} failed ({}):\n{stdout}\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        );
    }
    Ok(stdout)
}

fn check(mut command: Command, what: &str) -> Result<()> {
    let status = command
        .status()
        .with_context(|| format!("starting {what}"))?;
    if !status.success() {
        bail!("{what} failed ({status})");
    }
    Ok(())
}

/// A 5-photo synthetic room (1280×720, seed 11) as a folder of photos, made once.
fn ensure_photos(work: &Path) -> Result<PathBuf> {
    let photos = work.join("photos5");
    if photos.is_dir() && std::fs::read_dir(&photos)?.count() == 5 {
        return Ok(photos);
    }
    let dataset = work.join("synth5");
    let _ = std::fs::remove_dir_all(&dataset);
    let mut command = Command::new(env!("CARGO_BIN_EXE_roomlayout"));
    command.args([
        "synth", "--scenes", "1", "--seed", "11", "--views", "5", "--out",
    ]);
    command.arg(&dataset);
    check(command, "roomlayout synth")?;
    let mut found = Vec::new();
    collect_named(&dataset, "rgb_rawlight.png", &mut found)?;
    found.sort();
    if found.len() != 5 {
        bail!(
            "{}: expected 5 rgb_rawlight.png, found {}",
            dataset.display(),
            found.len()
        );
    }
    std::fs::create_dir_all(&photos)?;
    for (i, path) in found.iter().enumerate() {
        std::fs::copy(path, photos.join(format!("view{i}.png")))
            .with_context(|| format!("copying {}", path.display()))?;
    }
    Ok(photos)
}

fn collect_named(dir: &Path, name: &str, found: &mut Vec<PathBuf>) -> Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        if path.is_dir() {
            collect_named(&path, name, found)?;
        } else if path.file_name().is_some_and(|n| n == name) {
            found.push(path);
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn run_roomlayout(
    config: &Config,
    cache: &Path,
    photos: &Path,
    work: &Path,
    (model, decoder): (&str, Option<&str>),
    graph: &str,
    flags: &[&str],
) -> Result<Measured> {
    let mut command = Command::new(env!("CARGO_BIN_EXE_roomlayout"));
    command
        .arg("run")
        .arg(photos)
        .args(["--backend", "onnx", "--runtime", "native"])
        .args(["--graph", graph])
        .arg("--pointmap-model")
        .arg(cache.join(model))
        .arg("--out")
        .arg(work.join(config.name));
    if let Some(decoder) = decoder {
        command.arg("--pointmap-decoder").arg(cache.join(decoder));
    }
    command.args(flags);
    let started = Instant::now();
    let stdout = stdout_of(command, &format!("{}: roomlayout run", config.name))?;
    let wall_s = started.elapsed().as_secs_f64();
    let line = |prefix: &str| {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(prefix))
            .with_context(|| format!("{}: no `{prefix}` line in:\n{stdout}", config.name))
    };
    let stages = line("time by stage: ")?
        .split(", ")
        .map(|part| {
            let (name, seconds) = part
                .rsplit_once(' ')
                .and_then(|(rest, unit)| (unit == "s").then_some(rest))
                .and_then(|rest| rest.rsplit_once(' '))
                .with_context(|| format!("{}: stage time `{part}`", config.name))?;
            Ok((name.to_string(), seconds.parse::<f64>()?))
        })
        .collect::<Result<Vec<_>>>()?;
    let peak = line("peak memory: ")?
        .trim_end_matches(" GiB")
        .parse::<f64>()
        .with_context(|| format!("{}: peak memory", config.name))?;
    let photo_count = std::fs::read_dir(photos)?.count();
    let pairs = roomlayout::model::PairGraph::parse(graph)
        .map_err(anyhow::Error::msg)?
        .pairs(photo_count)?
        .len();
    Ok(Measured {
        name: config.name.into(),
        what: config.what.into(),
        pairs,
        total_s: wall_s,
        stages,
        peak_memory_gib: peak,
    })
}

fn run_pytorch(
    config: &Config,
    root: &Path,
    cache: &Path,
    photos: &Path,
    graph: &str,
) -> Result<Measured> {
    let mut command = Command::new("python3");
    command
        .arg(root.join("tools").join("bench_pytorch_photos.py"))
        .arg(cache.join("random_full_checkpoint.pth"))
        .arg(photos)
        .args(["--graph", graph, "--niter", "150"]);
    let stdout = stdout_of(
        command,
        &format!("{}: bench_pytorch_photos.py", config.name),
    )?;
    let summary: serde_json::Value = stdout
        .lines()
        .last()
        .map(serde_json::from_str)
        .transpose()?
        .with_context(|| format!("{}: no JSON summary in:\n{stdout}", config.name))?;
    let number = |key: &str| {
        summary[key]
            .as_f64()
            .with_context(|| format!("{}: no `{key}` in {summary}", config.name))
    };
    Ok(Measured {
        name: config.name.into(),
        what: config.what.into(),
        pairs: number("pairs")? as usize,
        total_s: number("load_s")? + number("total_s")?,
        stages: vec![
            ("load model".into(), number("load_s")?),
            ("inference".into(), number("inference_s")?),
            ("global alignment".into(), number("align_s")?),
        ],
        peak_memory_gib: number("peak_rss_gib")?,
    })
}
