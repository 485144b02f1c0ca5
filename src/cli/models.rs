//! `roomlayout models`: the active ONNX runtime and the configured models, each checked.

use super::options::ModelArgs;
#[cfg(feature = "onnx")]
use super::options::model_config_path;
use anyhow::bail;

use super::console::{Console, JsonTarget};

/// The arguments of `models`.
#[derive(clap::Args, Debug)]
pub(super) struct ModelsArgs {
    #[command(flatten)]
    models: ModelArgs,
    /// Also write the checks as JSON to FILE, or to stdout with `-` (the text then goes
    /// to stderr).
    #[arg(long, value_name = "FILE|-", value_parser = JsonTarget::parse)]
    json: Option<JsonTarget>,
}

/// Checks each configured model and says which runtime runs them (and, with `--json`,
/// writes the same as JSON: `config`, `native_library`, `runtime`, `warning`, and per
/// model its `path`, `ok` and `detail`).
#[cfg(feature = "onnx")]
pub(super) fn models(args: ModelsArgs, console: Console) -> anyhow::Result<()> {
    use roomlayout::infer::onnx::{check_detector, check_pointmap};
    use roomlayout::model::PointmapModelFiles;
    use serde_json::json;
    let console = console.for_json(args.json.as_ref());
    let (m, config) = args.models.resolved()?;
    console.say(format!(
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
    ));
    let native = roomlayout::infer::onnx::find_native_library();
    match &native {
        Ok(Some(p)) => console.say(format!("native library: {}", p.display())),
        Ok(None) => console
            .say("native library: not found (ORT_DYLIB_PATH unset, no onnxruntime Python package)"),
        Err(e) => console.say(format!("native library: {e}")),
    }
    let heic = roomlayout::io::heic::heic_decoder();
    match &heic {
        Ok(()) => console.say("HEIC photos: decoded (libheif)"),
        Err(why) => console.say(format!("HEIC photos: refused ({why})")),
    }
    let options = m.onnx_options();
    let runtime = roomlayout::infer::onnx::runtime(options.runtime)?;
    console.say(format!("runtime: {}", runtime.active.describe()));
    if let Some(w) = &runtime.warning {
        console.say(format!("  warning: {w}"));
    }
    let mut failed = 0;
    // Each model: `{path, ok, detail}`, or null when none is configured.
    let mut checked = |path: String, result: Result<String, String>| {
        failed += usize::from(result.is_err());
        let (ok, detail) = match result {
            Ok(detail) => (true, detail),
            Err(detail) => (false, detail),
        };
        json!({"path": path, "ok": ok, "detail": detail})
    };
    let pointmap = match m.pointmap_model.clone() {
        None => {
            console.say(
                "pointmap model: none (--pointmap-model, ROOMLAYOUT_POINTMAP_MODEL or models.json)",
            );
            serde_json::Value::Null
        }
        Some(model) => {
            let path = match &m.pointmap_decoder {
                Some(decoder) => format!("{} + {}", model.display(), decoder.display()),
                None => model.display().to_string(),
            };
            let files = match m.pointmap_decoder.clone() {
                Some(decoder) => PointmapModelFiles::Split {
                    encoder: model,
                    decoder,
                },
                None => PointmapModelFiles::Pair { model },
            };
            let result = check_pointmap(&files, &options);
            match &result {
                Ok(network) => console.say(format!("pointmap model: ok, {network}")),
                Err(e) => console.say(format!("pointmap model: {e}")),
            }
            checked(path, result)
        }
    };
    let detector = match &m.detector_model {
        None => {
            console.say("detector model: none (regions come from the pointmaps)");
            serde_json::Value::Null
        }
        Some(p) => {
            let result = check_detector(p, &options);
            match &result {
                Ok(path) => console.say(format!("detector model: ok, {path}")),
                Err(e) => console.say(format!("detector model: {e}")),
            }
            checked(p.display().to_string(), result)
        }
    };
    if let Some(target) = &args.json {
        let report = json!({
            "config": config,
            "native_library": match &native {
                Ok(path) => json!(path),
                Err(e) => json!({"error": e.to_string()}),
            },
            "runtime": runtime.active.describe(),
            "warning": runtime.warning,
            "pointmap_model": pointmap,
            "detector_model": detector,
            "heic": match &heic {
                Ok(()) => json!({"decoded": true}),
                Err(why) => json!({"decoded": false, "why": why}),
            },
        });
        target.write(&report, "report", &console)?;
    }
    if failed > 0 {
        bail!("{failed} model(s) cannot be used (above)");
    }
    Ok(())
}

/// This build has no ONNX backend.
#[cfg(not(feature = "onnx"))]
pub(super) fn models(_args: ModelsArgs, _console: Console) -> anyhow::Result<()> {
    bail!("this build has no ONNX backend: rebuild with the default `onnx` feature")
}
