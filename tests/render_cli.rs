#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! `roomlayout render` end to end with no display: every view of the demo room, what the
//! pictures hold (the photos, each wall cluster's colour in the pointmap and bird's-eye,
//! the wireframe over the dark background), the grid against its reviewed snapshot, and
//! bad arguments refused with the reason.
#![cfg(feature = "gui")]

mod common;

use std::path::Path;
use std::process::{Command, Output};

use egui_kittest::SnapshotOptions;
use image::RgbaImage;
use roomlayout::io::session::{SessionFile, SessionInput, write_session};
use roomlayout::model::Edit;
use roomlayout::render::style::cluster_rgb;

/// Runs the binary with no display at all (no X11, no Wayland).
fn render(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .arg("render")
        .args(args)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn open(path: &Path) -> RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8()
}

/// Pixels within `tolerance` (per channel) of `rgb`.
fn count_near(image: &RgbaImage, rgb: [u8; 3], tolerance: i32) -> usize {
    image
        .pixels()
        .filter(|p| (0..3).all(|c| (p.0[c] as i32 - rgb[c] as i32).abs() <= tolerance))
        .count()
}

/// The demo room's wall clusters, as the same run finds them in-process.
/// The demo's wall clusters on the easy oracle (these tests check drawing, not the
/// pipeline: on realistic input a small cluster can hide behind another wall).
fn demo_wall_clusters() -> Vec<usize> {
    let options = roomlayout::model::RunOptions {
        oracle: roomlayout::model::OracleOptions::with(
            roomlayout::model::NoiseProfile::Easy,
            1.0,
            0,
        ),
        ..Default::default()
    };
    let state = roomlayout::app::headless::open_and_run(None, &options, &|_, _| {}).unwrap();
    state.result.unwrap().clusters.cluster_ids()
}

#[test]
fn every_view_of_the_demo_room_without_a_display() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("{view}.png");
    let o = render(&[
        "--view",
        "all",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "800x500",
        "--scale",
        "1.5",
        "--noise",
        "easy",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let mut pictures = std::collections::BTreeMap::new();
    for view in ["views", "pointmap", "birdseye", "wireframe", "grid"] {
        let path = dir.path().join(format!("{view}.png"));
        assert!(stdout.contains(&format!("{view}: ")), "{stdout}");
        let image = open(&path);
        assert_eq!(
            image.dimensions(),
            (1200, 750),
            "{view}: 800x500 points at scale 1.5"
        );
        pictures.insert(view, image);
    }
    let pixels = (1200 * 750) as usize;
    // The views panel shows the photos: thousands of distinct colours.
    let distinct: std::collections::HashSet<[u8; 4]> =
        pictures["views"].pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 5000, "views: {} colours", distinct.len());
    // Plane colouring: every wall cluster's colour is in the pointmap, and every cluster's
    // line is drawn in the bird's-eye plot.
    let clusters = demo_wall_clusters();
    assert!(clusters.len() >= 4, "{clusters:?}");
    for c in &clusters {
        let in_pointmap = count_near(&pictures["pointmap"], cluster_rgb(*c), 6);
        assert!(
            in_pointmap > 100,
            "wall cluster {c}: {in_pointmap} px in the pointmap"
        );
        let in_plot = count_near(&pictures["birdseye"], cluster_rgb(*c), 6);
        assert!(
            in_plot > 100,
            "wall cluster {c}: {in_plot} px in the bird's-eye plot"
        );
    }
    // The 3D panels are drawn over their dark background, not left empty.
    for view in ["pointmap", "wireframe"] {
        let background = count_near(&pictures[view], [24, 26, 30], 2);
        let drawn = pixels - background;
        assert!(
            drawn > pixels / 20 && background > pixels / 4,
            "{view}: {drawn} px drawn, {background} px background"
        );
    }
}

/// The README's pictures are `screenshots/{view}.png`, made by exactly this command
/// (`roomlayout render --view all --out 'screenshots/{view}.png'`): they must still be what
/// the program draws. `UPDATE_SNAPSHOTS=1` rewrites them, as it does the window snapshots.
#[test]
fn the_readme_screenshots_are_the_current_programs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("{view}.png");
    let o = render(&["--view", "all", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // As the window snapshots: pictures drawn by egui alone must match exactly (to kittest's
    // default distance); those with a 3D panel allow a little rasteriser noise.
    let ui_only = SnapshotOptions::new()
        .threshold(0.6)
        .max_failed_pixels(0)
        .output_path("screenshots");
    let with_3d = SnapshotOptions::new()
        .threshold(2.0)
        .max_failed_pixels(500)
        .output_path("screenshots");
    let mut results = egui_kittest::SnapshotResults::new();
    for (view, options) in [
        ("views", &ui_only),
        ("pointmap", &with_3d),
        ("birdseye", &ui_only),
        ("wireframe", &with_3d),
        ("grid", &with_3d),
    ] {
        let image = open(&dir.path().join(format!("{view}.png")));
        results.add(egui_kittest::try_image_snapshot_options(
            &image, view, options,
        ));
    }
}

#[test]
fn the_camera_option_turns_the_3d_view() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let default = render(&[
        "--view",
        "wireframe",
        "--out",
        path("default.png").to_str().unwrap(),
        "--size",
        "400x300",
    ]);
    assert!(default.status.success(), "{}", stderr(&default));
    let above = render(&[
        "--view",
        "wireframe",
        "--out",
        path("above.png").to_str().unwrap(),
        "--size",
        "400x300",
        "--camera",
        "0,89,0.8",
    ]);
    assert!(above.status.success(), "{}", stderr(&above));
    let (a, b) = (open(&path("default.png")), open(&path("above.png")));
    let changed = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(changed > 400 * 300 / 10, "{changed} px changed");
}

#[test]
fn a_session_is_drawn_with_its_edits() {
    let state = roomlayout::app::headless::open_and_run(
        None,
        &roomlayout::model::RunOptions::default(),
        &|_, _| {},
    )
    .unwrap();
    let clusters = &state.result.as_ref().unwrap().clusters;
    let ids = clusters.cluster_ids();
    let (a, b) = (ids[0], ids[1]);
    let member = |c: usize| {
        clusters
            .segments
            .iter()
            .find(|s| s.cluster == c)
            .unwrap()
            .region
    };
    let mut session = SessionFile::new(SessionInput::Demo, state.options.clone());
    session.edits = vec![Edit::Merge {
        regions: vec![member(a), member(b)],
    }];
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("merged.roomlayout.json");
    write_session(&file, &session).unwrap();
    let picture = dir.path().join("birdseye.png");
    let o = render(&[
        file.to_str().unwrap(),
        "--view",
        "birdseye",
        "--out",
        picture.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let image = open(&picture);
    // The merge keeps the lower cluster number: b's colour is gone, a's is there (without
    // the edit every cluster's colour is drawn: see every_view_of_the_demo_room_…).
    let (keep, gone) = (a.min(b), a.max(b));
    assert!(count_near(&image, cluster_rgb(keep), 6) > 100);
    assert_eq!(
        count_near(&image, cluster_rgb(gone), 6),
        0,
        "cluster {gone} was merged"
    );
}

/// The viewer's open path (as the window's worker does it) on the authors' cached outputs,
/// and `render` on them.
#[test]
fn a_reference_cache_opens_runs_and_renders() {
    let cache = common::fixtures().join("reference-cache");
    let state = roomlayout::app::headless::open_and_run(
        Some(&cache),
        &roomlayout::model::RunOptions::default(),
        &|_, _| {},
    )
    .unwrap();
    assert!(state.error.is_none(), "{:?}", state.error);
    let result = state.result.as_ref().unwrap();
    assert_eq!(result.layout.counts(), (4, 1, 1));
    assert_eq!(state.loaded.as_ref().unwrap().room.views.len(), 3);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid.png");
    let o = render(&[cache.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for c in result.clusters.cluster_ids() {
        assert!(
            count_near(&open(&out), cluster_rgb(c), 6) > 50,
            "wall cluster {c}"
        );
    }
}

#[test]
fn bad_arguments_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = out.to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (
            &["--view", "side", "--out", out],
            "[possible values: views, pointmap, birdseye, wireframe, grid, all]",
        ),
        (&["--view", "views,grid", "--out", out], "has no {view}"),
        (
            &["--camera", "30", "--out", out],
            "expected YAW,PITCH[,ZOOM]",
        ),
        (
            &["--camera", "30,up", "--out", out],
            "\"up\" is not a number",
        ),
        (&["--size", "10x10", "--out", out], "within 64..8192"),
        (
            &["--color", "rainbow", "--out", out],
            "[possible values: photo, view, plane, confidence]",
        ),
    ];
    for (args, expected) in cases {
        let o = render(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr(&o).contains(expected), "{args:?}: {}", stderr(&o));
    }
    let missing = dir.path().join("no-such-room");
    let o = render(&[missing.to_str().unwrap(), "--out", out]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no-such-room"), "{}", stderr(&o));
    assert!(!Path::new(out).exists(), "nothing is written on failure");
}
