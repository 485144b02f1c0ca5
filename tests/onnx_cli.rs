#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! `roomlayout run --backend onnx` and `roomlayout models` end to end: both runtimes (the
//! native one where its library is found), model paths from flags, the environment and the
//! config file, and a missing or broken runtime library refused with how to fix it.
#![cfg(feature = "onnx")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/models")
        .join(name)
}

/// The binary with a clean model environment and no config file (`XDG_CONFIG_HOME` = `config`).
fn roomlayout(config: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_roomlayout"));
    command.args(args).env("XDG_CONFIG_HOME", config);
    for var in [
        "ORT_DYLIB_PATH",
        "ROOMLAYOUT_POINTMAP_MODEL",
        "ROOMLAYOUT_POINTMAP_DECODER",
        "ROOMLAYOUT_DETECTOR_MODEL",
        "ROOMLAYOUT_RUNTIME",
        "ROOMLAYOUT_EXECUTION_PROVIDER",
    ] {
        command.env_remove(var);
    }
    for (k, v) in env {
        command.env(k, v);
    }
    command.output().unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn photos(dir: &Path) -> PathBuf {
    let photos = dir.join("photos");
    std::fs::create_dir_all(&photos).unwrap();
    for v in 0..3u32 {
        image::RgbImage::from_fn(640, 360, |x, y| {
            image::Rgb([((x + y + 50 * v) % 256) as u8, 90, 30])
        })
        .save(photos.join(format!("view{v}.png")))
        .unwrap();
    }
    photos
}

fn native_present() -> bool {
    roomlayout::infer::onnx::find_native_library()
        .unwrap()
        .is_some()
}

#[test]
fn run_with_the_onnx_backend_on_both_runtimes() {
    let dir = tempfile::tempdir().unwrap();
    let photos = photos(dir.path());
    let pair = model("pointmap_pair.onnx");
    let mut runtimes = vec!["tract"];
    if native_present() {
        runtimes.push("native");
    }
    for runtime in runtimes {
        let out = dir.path().join(runtime);
        let o = roomlayout(
            dir.path(),
            &[
                "run",
                photos.to_str().unwrap(),
                "--backend",
                "onnx",
                "--runtime",
                runtime,
                "--pointmap-model",
                pair.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            &[],
        );
        assert!(o.status.success(), "{runtime}: {}", text(&o));
        let t = text(&o);
        assert!(
            t.contains("layout: 3 wall(s), 1 floor, 1 ceiling"),
            "{runtime}: {t}"
        );
        let expected = if runtime == "tract" {
            "models run on tract"
        } else {
            "models run on native ONNX Runtime"
        };
        assert!(t.contains(expected), "{runtime}: {t}");
        assert!(out.join("layout.json").is_file());
    }
}

#[test]
fn model_paths_come_from_the_environment_and_the_config_file() {
    let dir = tempfile::tempdir().unwrap();
    // The environment: the split form.
    let o = roomlayout(
        dir.path(),
        &["models", "--runtime", "tract"],
        &[
            (
                "ROOMLAYOUT_POINTMAP_MODEL",
                model("pointmap_encoder.onnx").to_str().unwrap(),
            ),
            (
                "ROOMLAYOUT_POINTMAP_DECODER",
                model("pointmap_decoder.onnx").to_str().unwrap(),
            ),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("pointmap model: ok, encoder + decoder"),
        "{}",
        text(&o)
    );
    assert!(text(&o).contains("runtime: tract"), "{}", text(&o));
    // The config file.
    let config = dir.path().join("roomlayout");
    std::fs::create_dir_all(&config).unwrap();
    std::fs::write(
        config.join("models.json"),
        serde_json::json!({"pointmap_model": model("pointmap_pair.onnx"), "runtime": "tract"})
            .to_string(),
    )
    .unwrap();
    let o = roomlayout(dir.path(), &["models"], &[]);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("config: ") && t.contains("models.json"), "{t}");
    assert!(
        t.contains("pointmap model: ok, one graph with true_shape"),
        "{t}"
    );
    // A flag wins over the file.
    let o = roomlayout(
        dir.path(),
        &[
            "models",
            "--pointmap-model",
            model("wrong_names.onnx").to_str().unwrap(),
        ],
        &[],
    );
    assert!(!o.status.success());
    assert!(text(&o).contains("unexpected input `x1`"), "{}", text(&o));
    // An unknown key in the file is refused.
    std::fs::write(config.join("models.json"), r#"{"pointmap": "x.onnx"}"#).unwrap();
    let o = roomlayout(dir.path(), &["models"], &[]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("models.json") && text(&o).contains("unknown field `pointmap`"),
        "{}",
        text(&o)
    );
    // No pointmap model anywhere: run says where to set one.
    std::fs::remove_file(config.join("models.json")).unwrap();
    let o = roomlayout(dir.path(), &["run", "--backend", "onnx"], &[]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("--backend onnx needs a pointmap model: --pointmap-model"),
        "{}",
        text(&o)
    );
}

#[test]
fn a_missing_or_broken_runtime_library_is_refused_with_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let pair = model("pointmap_pair.onnx");
    let args = [
        "models",
        "--runtime",
        "native",
        "--pointmap-model",
        pair.to_str().unwrap(),
    ];
    // ORT_DYLIB_PATH naming nothing.
    let o = roomlayout(
        dir.path(),
        &args,
        &[("ORT_DYLIB_PATH", "/no/such/libonnxruntime.so")],
    );
    assert!(!o.status.success());
    let t = text(&o);
    assert!(
        t.contains("ORT_DYLIB_PATH=/no/such/libonnxruntime.so does not name a file")
            && t.contains("pip install onnxruntime"),
        "{t}"
    );
    // ORT_DYLIB_PATH naming a file that is no library.
    let o = roomlayout(
        dir.path(),
        &args,
        &[("ORT_DYLIB_PATH", pair.to_str().unwrap())],
    );
    assert!(!o.status.success());
    assert!(text(&o).contains("cannot be loaded"), "{}", text(&o));
    // No library at all (no ORT_DYLIB_PATH, no python3 on PATH): native is refused, auto
    // falls back to tract with a warning.
    let o = roomlayout(dir.path(), &args, &[("PATH", "/nonexistent")]);
    assert!(!o.status.success());
    assert!(
        text(&o).contains("no native ONNX Runtime found: set ORT_DYLIB_PATH"),
        "{}",
        text(&o)
    );
    let o = roomlayout(
        dir.path(),
        &["models", "--pointmap-model", pair.to_str().unwrap()],
        &[("PATH", "/nonexistent")],
    );
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("runtime: tract") && t.contains("warning: no native ONNX Runtime found"),
        "{t}"
    );
}

/// `render` (and so the viewer, which takes the same options) runs photos through the ONNX
/// networks: the bird's-eye picture of the test models' room.
#[cfg(feature = "gui")]
#[test]
fn photos_render_through_the_onnx_networks() {
    let dir = tempfile::tempdir().unwrap();
    let photos = photos(dir.path());
    let out = dir.path().join("birdseye.png");
    let o = roomlayout(
        dir.path(),
        &[
            "render",
            photos.to_str().unwrap(),
            "--backend",
            "onnx",
            "--runtime",
            "tract",
            "--pointmap-model",
            model("pointmap_pair.onnx").to_str().unwrap(),
            "--detector-model",
            model("detector.onnx").to_str().unwrap(),
            "--view",
            "birdseye",
            "--out",
            out.to_str().unwrap(),
        ],
        &[("DISPLAY", "")],
    );
    assert!(o.status.success(), "{}", text(&o));
    let image = image::open(&out).unwrap().to_rgba8();
    // Two wall clusters (0 and 1) are drawn in their colours.
    for c in [0, 1] {
        let rgb = roomlayout::render::style::cluster_rgb(c);
        let n = image
            .pixels()
            .filter(|p| (0..3).all(|k| (p.0[k] as i32 - rgb[k] as i32).abs() <= 6))
            .count();
        assert!(n > 100, "wall cluster {c}: {n} px");
    }
}
