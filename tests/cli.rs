//! The `roomlayout` binary end to end.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::process::Command;

fn roomlayout(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn synth_writes_rooms_that_info_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let synth = roomlayout(&["synth", "--out", out, "--scenes", "3", "--seed", "1"]);
    assert!(
        synth.status.success(),
        "{}",
        String::from_utf8_lossy(&synth.stderr)
    );
    let stdout = String::from_utf8_lossy(&synth.stdout);
    assert!(stdout.contains("wrote 3 scene(s)"), "{stdout}");
    for scene in ["scene_00000", "scene_00001", "scene_00002"] {
        assert!(dir.path().join(scene).join("annotation_3d.json").is_file());
    }
    let info = roomlayout(&["info", out]);
    assert!(
        info.status.success(),
        "{}",
        String::from_utf8_lossy(&info.stderr)
    );
    let report = String::from_utf8_lossy(&info.stdout);
    assert!(report.contains("3 scene(s), 3 room(s)"), "{report}");
    assert!(report.contains("0 room(s) unreadable"), "{report}");
    assert!(report.contains("1280×720, fx 762.0 px"), "{report}");
    // Each room has 2..5 views.
    let views: usize = report
        .lines()
        .filter(|l| l.trim_start().starts_with("view "))
        .count();
    assert!((6..=15).contains(&views), "{report}");
    // Same seed, same files.
    let again = tempfile::tempdir().unwrap();
    let synth = roomlayout(&[
        "synth",
        "--out",
        again.path().to_str().unwrap(),
        "--scenes",
        "1",
        "--seed",
        "1",
        "--size",
        "1280x720",
    ]);
    assert!(synth.status.success());
    let rel = |root: &std::path::Path| {
        let rooms = roomlayout::io::structured3d::find_rooms(&root.join("scene_00000")).unwrap();
        std::fs::read(rooms[0].view_dirs[0].join("rgb_rawlight.png")).unwrap()
    };
    assert_eq!(rel(dir.path()), rel(again.path()));
}

#[test]
fn info_on_a_bad_path_fails_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let info = roomlayout(&["info", dir.path().to_str().unwrap()]);
    assert!(!info.status.success());
    assert!(String::from_utf8_lossy(&info.stderr).contains("not a Structured3D"));
}

#[test]
fn unfinished_subcommands_say_so_and_fail() {
    for args in [
        &["view", "some/room"][..],
        &["run", "--backend", "oracle", "x"],
        &["eval", "x"],
        &["align", "pairs.npz"],
        &["render", "x", "--view", "wireframe"],
    ] {
        let command = args[0];
        let output = roomlayout(args);
        assert!(!output.status.success(), "{command}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains("not implemented yet"),
            "{command}: {stderr}"
        );
    }
    // No subcommand opens the viewer, which is not there yet either.
    let output = roomlayout(&[]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("view` is not implemented yet"));
}

#[test]
fn bad_synth_arguments_are_rejected() {
    let output = roomlayout(&["synth", "--out", "/tmp/x", "--views", "5..2"]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("MIN..MAX"));
    let output = roomlayout(&["synth", "--out", "/tmp/x", "--shapes", "hexagon"]);
    assert!(String::from_utf8_lossy(&output.stderr).contains("expected one of rectangle"));
}
