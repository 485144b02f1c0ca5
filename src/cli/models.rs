//! `roomlayout models`: the active ONNX runtime and the configured models, each checked.

use super::options::ModelArgs;
#[cfg(feature = "onnx")]
use super::options::model_config_path;
use anyhow::bail;

/// The arguments of `models`.
#[derive(clap::Args, Debug)]
pub(super) struct ModelsArgs {
    #[command(flatten)]
    models: ModelArgs,
}

/// Checks each configured model and says which runtime runs them.
#[cfg(feature = "onnx")]
pub(super) fn models(args: ModelsArgs) -> anyhow::Result<()> {
    use roomlayout::infer::onnx::{check_detector, check_pointmap};
    use roomlayout::model::PointmapModelFiles;
    let (m, config) = args.models.resolved()?;
    println!(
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
    );
    match roomlayout::infer::onnx::find_native_library() {
        Ok(Some(p)) => println!("native library: {}", p.display()),
        Ok(None) => println!(
            "native library: not found (ORT_DYLIB_PATH unset, no onnxruntime Python package)"
        ),
        Err(e) => println!("native library: {e}"),
    }
    let options = m.onnx_options();
    let runtime = roomlayout::infer::onnx::runtime(options.runtime)?;
    println!("runtime: {}", runtime.active.describe());
    if let Some(w) = &runtime.warning {
        println!("  warning: {w}");
    }
    let mut failed = 0;
    match m.pointmap_model.clone() {
        None => println!(
            "pointmap model: none (--pointmap-model, ROOMLAYOUT_POINTMAP_MODEL or models.json)"
        ),
        Some(model) => {
            let files = match m.pointmap_decoder.clone() {
                Some(decoder) => PointmapModelFiles::Split {
                    encoder: model,
                    decoder,
                },
                None => PointmapModelFiles::Pair { model },
            };
            match check_pointmap(&files, &options) {
                Ok(network) => println!("pointmap model: ok, {network}"),
                Err(e) => {
                    failed += 1;
                    println!("pointmap model: {e}");
                }
            }
        }
    }
    match &m.detector_model {
        None => println!("detector model: none (regions come from the pointmaps)"),
        Some(p) => match check_detector(p, &options) {
            Ok(path) => println!("detector model: ok, {path}"),
            Err(e) => {
                failed += 1;
                println!("detector model: {e}");
            }
        },
    }
    if failed > 0 {
        bail!("{failed} model(s) cannot be used (above)");
    }
    Ok(())
}

/// This build has no ONNX backend.
#[cfg(not(feature = "onnx"))]
pub(super) fn models(_args: ModelsArgs) -> anyhow::Result<()> {
    bail!("this build has no ONNX backend: rebuild with the default `onnx` feature")
}
