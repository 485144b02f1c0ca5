//! Walks the command line's error paths (issue 15, item 5): every bad input gives a
//! failure whose message names the offending file by its full path, once, with what was
//! expected, and never repeats the operating system's text.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code may fail loudly

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// One bad input: a name, the arguments, the file the message must name, a phrase it must
/// hold, and the config folder (`XDG_CONFIG_HOME`) to run with.
struct Case {
    name: &'static str,
    args: Vec<String>,
    names: PathBuf,
    says: &'static str,
    config: Option<PathBuf>,
}

fn arg(p: &Path) -> String {
    p.display().to_string()
}

fn run_case(case: &Case, empty_config: &Path) -> String {
    let output = Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .args(&case.args)
        .env(
            "XDG_CONFIG_HOME",
            case.config.as_deref().unwrap_or(empty_config),
        )
        .output()
        .unwrap();
    assert!(!output.status.success(), "{}: it succeeded", case.name);
    // `models` reports each model's check on stdout and sums up on stderr.
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

#[test]
fn every_error_names_its_file_once_and_what_was_expected() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let empty_config = d.join("no-config");
    std::fs::create_dir(&empty_config).unwrap();
    let out = d.join("out");
    let mut cases = Vec::new();

    let missing = d.join("missing-room");
    cases.push(Case {
        name: "a path that does not exist",
        args: vec!["run".into(), arg(&missing), "--out".into(), arg(&out)],
        names: missing.clone(),
        says: "No such file or directory",
        config: None,
    });

    let photos = d.join("photos");
    std::fs::create_dir(&photos).unwrap();
    std::fs::write(photos.join("a.png"), b"").unwrap();
    std::fs::write(photos.join("b.png"), b"\x89PNG\r\n\x1a\n truncated").unwrap();
    std::fs::write(photos.join("notes.pdf"), b"%PDF-1.4").unwrap();
    cases.push(Case {
        name: "a photo folder with a 0-byte photo",
        args: vec![
            "run".into(),
            arg(&photos),
            "--backend".into(),
            "onnx".into(),
            "--pointmap-model".into(),
            arg(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/models/pointmap_pair.onnx")),
            "--out".into(),
            arg(&out),
        ],
        names: photos.join("a.png"),
        says: "the file is empty",
        config: None,
    });

    let npz = d.join("pairs.npz");
    std::fs::write(&npz, b"PK\x03\x04 half a zip").unwrap();
    cases.push(Case {
        name: "a half-downloaded pairs.npz",
        args: vec!["run".into(), arg(&npz), "--out".into(), arg(&out)],
        names: npz.clone(),
        says: "not a readable .npz archive",
        config: None,
    });

    let session = d.join("old.roomlayout.json");
    std::fs::write(
        &session,
        br#"{"format": "roomlayout.session", "version": 99}"#,
    )
    .unwrap();
    cases.push(Case {
        name: "a session of another version",
        args: vec!["render".into(), arg(&session), "--out".into(), arg(&out)],
        names: session.clone(),
        says: "malformed JSON",
        config: None,
    });

    let config = d.join("config");
    std::fs::create_dir_all(config.join("roomlayout")).unwrap();
    let models_json = config.join("roomlayout/models.json");
    std::fs::write(&models_json, br#"{"pointmap_modle": "x.onnx"}"#).unwrap();
    cases.push(Case {
        name: "models.json with a misspelt key",
        args: vec!["models".into()],
        names: models_json.clone(),
        says: "unknown field `pointmap_modle`",
        config: Some(config.clone()),
    });

    let not_a_model = d.join("model.onnx");
    std::fs::write(&not_a_model, b"not protobuf").unwrap();
    cases.push(Case {
        name: "a model file that is no model",
        args: vec![
            "models".into(),
            "--runtime".into(),
            "tract".into(),
            "--pointmap-model".into(),
            arg(&not_a_model),
        ],
        names: not_a_model.clone(),
        says: "pointmap model",
        config: None,
    });

    let cache = d.join("cache");
    std::fs::create_dir(&cache).unwrap();
    std::fs::copy(
        common::fixtures().join("reference-cache/plane_detection.json"),
        cache.join("plane_detection.json"),
    )
    .unwrap();
    cases.push(Case {
        name: "a reference cache missing its pointmaps",
        args: vec![
            "run".into(),
            arg(&cache),
            "--input-as".into(),
            "reference".into(),
            "--out".into(),
            arg(&out),
        ],
        names: cache.join("dust3r_output.npz"),
        says: "needs both",
        config: None,
    });

    let scene = d.join("scene");
    common::copy_tree(&common::fixtures().join("structured3d/scene_40000"), &scene);
    let room = scene.join("2D_rendering/4000");
    let layout = room.join("perspective/full/1/layout.json");
    std::fs::write(&layout, b"{\"junctions\": [], \"planes\": [").unwrap();
    cases.push(Case {
        name: "a truncated layout.json in a Structured3D room",
        args: vec!["run".into(), arg(&room), "--out".into(), arg(&out)],
        names: layout.clone(),
        says: "malformed JSON",
        config: None,
    });

    let blocker = d.join("a-file");
    std::fs::write(&blocker, b"").unwrap();
    let bad_out = blocker.join("out");
    cases.push(Case {
        name: "an export folder under a file",
        args: vec!["run".into(), "--out".into(), arg(&bad_out)],
        names: bad_out.clone(),
        says: "Not a directory",
        config: None,
    });

    let mut failures = Vec::new();
    for case in &cases {
        let message = run_case(case, &empty_config);
        let path = case.names.display().to_string();
        let times = message.matches(path.as_str()).count();
        let os_texts = message.matches("(os error").count();
        if times != 1 {
            failures.push(format!(
                "{}: names {path} {times} times: {message}",
                case.name
            ));
        } else if !message.contains(case.says) {
            failures.push(format!(
                "{}: does not say {:?}: {message}",
                case.name, case.says
            ));
        } else if os_texts > 1 {
            failures.push(format!("{}: the OS error twice: {message}", case.name));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
