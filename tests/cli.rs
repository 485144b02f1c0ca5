//! The `roomlayout` binary end to end.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::process::Command;

mod common;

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

/// `run` takes photo files one by one and as a quoted pattern: both reach the pipeline as
/// one room of those photos (named after their folder, views after the files; the oracle
/// then asks for ground truth, which plain photos lack); one photo, a pattern matching
/// nothing and `--input-as` with several files are refused with the reason.
#[test]
fn run_takes_photo_files_and_a_pattern() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("hall");
    std::fs::create_dir(&folder).unwrap();
    let photo = image::RgbImage::from_pixel(64, 48, image::Rgb([90, 120, 150]));
    let names = ["b.png", "a.png", "c.png"];
    for name in names {
        photo.save(folder.join(name)).unwrap();
    }
    let path = |name: &str| folder.join(name).to_str().unwrap().to_owned();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let pattern = format!("{}/*.png", folder.to_str().unwrap());
    let given = [path("b.png"), path("a.png"), path("c.png")];
    // `run INPUTS… --out OUT`, which fails here: what it said.
    let failed_run = |inputs: &[String]| -> String {
        let mut args = vec!["run"];
        args.extend(inputs.iter().map(String::as_str));
        args.extend(["--out", out]);
        let run = roomlayout(&args);
        assert!(!run.status.success());
        String::from_utf8_lossy(&run.stderr).into_owned()
    };
    for inputs in [given.to_vec(), vec![pattern.clone()]] {
        let said = failed_run(&inputs);
        assert!(said.contains("room hall view"), "{said}");
        assert!(said.contains("needs ground truth"), "{said}");
    }
    let refusals = [
        (vec![path("a.png")], "a.png: is one photo"),
        (
            vec![format!("{}/*.jpg", folder.to_str().unwrap())],
            "*.jpg: no file matches this pattern",
        ),
        (
            vec![
                path("a.png"),
                path("b.png"),
                "--input-as".into(),
                "photos".into(),
            ],
            "--input-as reads one folder",
        ),
    ];
    for (inputs, reason) in refusals {
        let said = failed_run(&inputs);
        assert!(said.contains(reason), "{said}");
    }
}

#[test]
fn the_viewer_without_a_display_fails_with_the_reason() {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .args(["view", "some/room"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("no display")
            && stderr.contains("roomlayout run")
            && stderr.contains("roomlayout render"),
        "{stderr}"
    );
    assert!(!stderr.contains("winit"), "{stderr}");
}

#[test]
fn bad_synth_arguments_are_rejected() {
    let output = roomlayout(&["synth", "--out", "/tmp/x", "--views", "5..2"]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("MIN..MAX"));
    let output = roomlayout(&["synth", "--out", "/tmp/x", "--shapes", "hexagon"]);
    assert!(String::from_utf8_lossy(&output.stderr).contains("expected one of rectangle"));
}

#[test]
fn run_on_the_demo_room_exports_readable_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = roomlayout(&["run", "--noise", "0", "--out", out.to_str().unwrap()]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("layout: 6 wall(s), 1 floor, 1 ceiling"),
        "{stdout}"
    );
    assert!(
        stdout.contains("plane precision 1.000, recall 1.000"),
        "{stdout}"
    );
    let layout = roomlayout::io::export::read_layout_file(&out.join("layout.json")).unwrap();
    assert_eq!(layout.planes.len(), 8);
    assert_eq!(layout.cameras.len(), 3);
    assert_eq!(layout.cameras[0].intrinsics.width, 1280);
    assert!((layout.cameras[0].intrinsics.fx - 762.0).abs() < 1e-6);
    let obj = std::fs::read_to_string(out.join("layout.obj")).unwrap();
    assert_eq!(obj.lines().filter(|l| l.starts_with("g plane_")).count(), 8);
    let ply = std::fs::read(out.join("cloud.ply")).unwrap();
    let header_end = ply.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = String::from_utf8_lossy(&ply[..header_end]);
    let count: usize = header
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .unwrap()
        .parse()
        .unwrap();
    // x y z (3 × 4) + rgb (3) + view (2) + confidence (4) = 21 bytes per point.
    assert_eq!(ply.len() - header_end, count * 21);
    assert!(count > 100_000);
    // Ground-truth cameras instead of the (default) alignment.
    let gt = roomlayout(&[
        "run",
        "--poses",
        "gt",
        "--noise",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(gt.status.success());
    assert!(String::from_utf8_lossy(&gt.stdout).contains("plane precision 1.000, recall 1.000"));
}

#[test]
fn run_reads_a_reference_cache_and_a_pairs_file() {
    let fixtures = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/fixtures");
    let dir = tempfile::tempdir().unwrap();
    // The authors' cached outputs: f3 only, on their pointmaps and boxes.
    let out = dir.path().join("reference");
    let cache = fixtures.join("reference-cache/plane_detection.json");
    let run = roomlayout(&[
        "run",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("reference-cache: 3 views"), "{stdout}");
    assert!(
        stdout.contains("layout: 4 wall(s), 1 floor, 1 ceiling"),
        "{stdout}"
    );
    let layout = roomlayout::io::export::read_layout_file(&out.join("layout.json")).unwrap();
    assert_eq!(layout.cameras.len(), 3);
    // DUSt3R-style pair predictions: regions from the pointmaps, cameras aligned.
    let out = dir.path().join("pairs");
    let pairs = fixtures.join("pairs/two_views.npz");
    let run = roomlayout(&[
        "run",
        pairs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(String::from_utf8_lossy(&run.stdout).contains("2 views"));
    // A session is for the viewer and `render`.
    let session = dir.path().join("s.roomlayout.json");
    std::fs::write(&session, "{}").unwrap();
    let run = roomlayout(&["run", session.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("is a session"));
}

#[test]
fn eval_writes_the_report_with_every_key() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let synth = roomlayout(&[
        "synth",
        "--out",
        data.to_str().unwrap(),
        "--scenes",
        "2",
        "--seed",
        "4",
        "--size",
        "640x360",
        "--focal",
        "381",
    ]);
    assert!(synth.status.success());
    // A room with a single view is reported, not dropped.
    let single = data.join("scene_00001");
    let rooms = roomlayout::io::structured3d::find_rooms(&single).unwrap();
    for extra in &rooms[0].view_dirs[1..] {
        std::fs::remove_dir_all(extra).unwrap();
    }
    let report_path = dir.path().join("report.json");
    let eval = roomlayout(&[
        "eval",
        data.to_str().unwrap(),
        "--noise",
        "0",
        "--poses",
        "gt",
        "--merge",
        "global",
        "--json",
        report_path.to_str().unwrap(),
    ]);
    assert!(
        eval.status.success(),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report_path).unwrap()).unwrap();
    assert_eq!(report["rooms"], 1);
    assert_eq!(report["rooms_failed"].as_array().unwrap().len(), 1);
    assert!(
        report["rooms_failed"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("at least 2")
    );
    for key in ["5deg_0.10m", "10deg_0.15m", "15deg_0.20m", "30deg_0.40m"] {
        let p = report["plane_precision"][key].as_f64().unwrap();
        let r = report["plane_recall"][key].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p) && (0.0..=1.0).contains(&r));
    }
    // Its ground-truth planes count in the pooled recall with nothing found.
    let skipped_truth = report["rooms_failed"][0]["gt_planes"].as_u64().unwrap();
    assert!(skipped_truth >= 1, "{skipped_truth}");
    assert_eq!(report["rooms_failed_unknown_gt"], 0);
    let evaluated_recall = report["plane_recall_evaluated_only"]["10deg_0.15m"]
        .as_f64()
        .unwrap();
    assert!(evaluated_recall >= 0.99, "{evaluated_recall}");
    let pooled_recall = report["plane_recall"]["10deg_0.15m"].as_f64().unwrap();
    assert!(pooled_recall < evaluated_recall, "{pooled_recall}");
    for key in ["re_iou", "re_pe", "re_ee", "re_rmse", "seconds"] {
        assert!(report[key].is_number(), "{key}");
    }
    for key in ["rra15", "rta15", "maa30"] {
        assert!(report[key].is_null(), "{key}");
    }
    // With the default (aligned) cameras the pose metrics are there.
    let eval = roomlayout(&[
        "eval",
        data.to_str().unwrap(),
        "--noise",
        "0",
        "--json",
        report_path.to_str().unwrap(),
    ]);
    assert!(eval.status.success());
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report_path).unwrap()).unwrap();
    for key in ["rra15", "rta15", "maa30"] {
        assert_eq!(report[key], 1.0, "{key}");
    }
}

#[test]
fn align_reads_the_fixture_pairs_and_reports_pose_errors() {
    let dir = tempfile::tempdir().unwrap();
    let npz = common::fixtures().join("pairs/two_views.npz");
    let json = dir.path().join("align.json");
    let align = roomlayout(&[
        "align",
        npz.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        align.status.success(),
        "{}",
        String::from_utf8_lossy(&align.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(report["world_from_cam"].as_array().unwrap().len(), 2);
    assert_eq!(
        report["world_from_cam"][0][3],
        serde_json::json!([0.0, 0.0, 0.0, 1.0])
    );
    assert!((report["focal_px"][1].as_f64().unwrap() - 304.8).abs() < 1.0);
    assert_eq!(report["rra15"], 1.0);
    assert_eq!(report["rta15"], 1.0);
    // The fixture's pairs carry about 1° of rotation noise.
    assert!(report["mean_rot_err_deg"].as_f64().unwrap() < 2.0);
    for key in ["seconds", "final_loss", "maa30", "mean_trans_err_deg"] {
        assert!(report[key].is_number(), "{key}");
    }
    // A graph the file cannot serve, and a file that is not an npz.
    let swin = roomlayout(&["align", npz.to_str().unwrap(), "--graph", "oneref-5"]);
    assert!(!swin.status.success());
    assert!(
        String::from_utf8_lossy(&swin.stderr).contains("only 2 views"),
        "{}",
        String::from_utf8_lossy(&swin.stderr)
    );
    let bogus = dir.path().join("bogus.npz");
    std::fs::write(&bogus, b"not a zip").unwrap();
    let bad = roomlayout(&["align", bogus.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not a readable .npz archive"));
}

#[test]
fn run_takes_a_pair_graph_and_refuses_an_unknown_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // The demo room's 3 views: oneref-1 runs 4 pairs, and the layout is still exact.
    let run = roomlayout(&[
        "run",
        "--noise",
        "0",
        "--graph",
        "oneref-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("plane precision 1.000, recall 1.000"),
        "{stdout}"
    );
    assert!(stdout.contains("peak memory: "), "{stdout}");
    let bad = roomlayout(&["run", "--graph", "ring", "--out", out.to_str().unwrap()]);
    assert!(!bad.status.success());
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("`ring`: expected auto, complete, swin-K, similar-K or oneref[-ID]"),
        "{stderr}"
    );
    // A reference view the room lacks is named with the view count.
    let missing = roomlayout(&["run", "--graph", "oneref-7", "--out", out.to_str().unwrap()]);
    assert!(!missing.status.success());
    let stderr = String::from_utf8_lossy(&missing.stderr);
    assert!(
        stderr.contains("oneref-7: there are only 3 views"),
        "{stderr}"
    );
}

/// Runs the binary with `args` and its stdout closed before it writes.
fn with_closed_stdout(args: &[&str]) -> std::process::Output {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

/// Output into a pipe whose reader has gone (`roomlayout … | head`) ends the program
/// quietly with status 141, as SIGPIPE would, not with a panic.
#[test]
fn a_closed_pipe_on_stdout_ends_quietly() {
    let out = with_closed_stdout(&["eval", "--help"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    // clap writes help with its own error handling; a run that prints with println! is
    // the case the hook is for.
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/fixtures/structured3d"
    );
    let out = with_closed_stdout(&["info", fixture]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(141), "{stderr}");
}

/// `pairs` writes the oracle's predictions of the `--graph` pairs (as `run` would use them)
/// with the room's cameras, and `align` aligns the pairs a file holds (a sparse graph's
/// too) unless `--graph` asks for others.
#[test]
fn pairs_writes_the_graphs_pairs_and_align_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let synth = roomlayout(&[
        "synth",
        "--out",
        data.to_str().unwrap(),
        "--views",
        "4",
        "--size",
        "320x180",
        "--focal",
        "190",
    ]);
    assert!(
        synth.status.success(),
        "{}",
        String::from_utf8_lossy(&synth.stderr)
    );
    let scene = data.join("scene_00000");
    for (graph, count) in [("complete", 12), ("swin-1", 8), ("auto", 12)] {
        let file = dir.path().join(format!("{graph}.npz"));
        let out = roomlayout(&[
            "pairs",
            scene.to_str().unwrap(),
            "--graph",
            graph,
            "--out",
            file.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{graph}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let read = roomlayout::io::pairs_npz::read_pairs_npz(&file).unwrap();
        assert_eq!(read.view_count, 4, "{graph}");
        assert_eq!(read.pairs.len(), count, "{graph}");
        assert_eq!(read.gt_world_from_cam.map(|c| c.len()), Some(4), "{graph}");
    }
    let sparse = dir.path().join("swin-1.npz");
    let report = dir.path().join("align.json");
    let align = roomlayout(&[
        "align",
        sparse.to_str().unwrap(),
        "--json",
        report.to_str().unwrap(),
    ]);
    assert!(
        align.status.success(),
        "{}",
        String::from_utf8_lossy(&align.stderr)
    );
    assert!(String::from_utf8_lossy(&align.stdout).contains("4 views, 8 pairs"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["world_from_cam"].as_array().map(|a| a.len()), Some(4));
    let complete = roomlayout(&["align", sparse.to_str().unwrap(), "--graph", "complete"]);
    assert!(!complete.status.success());
    assert!(
        String::from_utf8_lossy(&complete.stderr).contains("the complete graph needs pair"),
        "{}",
        String::from_utf8_lossy(&complete.stderr)
    );
}

/// Shell completions and the manual pages come from the same definition as `--help`: they
/// name every command and the options of `run`.
#[test]
fn completions_and_manual_pages_name_every_command() {
    let commands = [
        "view", "run", "eval", "pairs", "score", "align", "render", "synth", "models", "info",
    ];
    for shell in ["bash", "zsh", "fish"] {
        let out = roomlayout(&["completions", shell]);
        assert!(out.status.success(), "{shell}");
        let script = String::from_utf8_lossy(&out.stdout);
        for command in commands {
            assert!(
                script.contains(command),
                "{shell} completions lack {command}"
            );
        }
        assert!(script.contains("poses"), "{shell}");
    }
    let bash = roomlayout(&["completions", "bash"]);
    assert!(String::from_utf8_lossy(&bash.stdout).contains("complete -F _roomlayout"));
    let bad = roomlayout(&["completions", "tcsh"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("possible values"));

    let page = roomlayout(&["man"]);
    assert!(page.status.success());
    let page = String::from_utf8_lossy(&page.stdout);
    assert!(
        page.starts_with(".ie") || page.contains(".TH roomlayout"),
        "{page}"
    );
    assert!(
        page.contains(".SH NAME") && page.contains(".SH SUBCOMMANDS"),
        "{page}"
    );
    let dir = tempfile::tempdir().unwrap();
    let out = roomlayout(&["man", "--out", dir.path().to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for command in commands {
        let page =
            std::fs::read_to_string(dir.path().join(format!("roomlayout-{command}.1"))).unwrap();
        assert!(page.contains(".TH roomlayout-"), "{command}");
    }
    let run_page = std::fs::read_to_string(dir.path().join("roomlayout-run.1")).unwrap();
    assert!(run_page.contains("colmap:DIR"), "{run_page}");
}

/// `--focal` gives every photo its focal length (one number, or a file of `NAME PX`
/// lines), taken as given: `run` says so per photo and `layout.json` records it; without
/// it the focal lengths are estimated and `run` says that. A file that misses a photo is
/// refused naming it.
#[test]
fn run_takes_focal_lengths_from_the_command_line_and_says_where_each_came_from() {
    let dir = tempfile::tempdir().unwrap();
    let room = common::fixture_room();
    let room = room.to_str().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let plain = roomlayout(&["run", room, "--noise", "0", "--out", out]);
    assert!(
        plain.status.success(),
        "{}",
        String::from_utf8_lossy(&plain.stderr)
    );
    let stdout = String::from_utf8_lossy(&plain.stdout);
    assert!(
        stdout.contains("focal lengths: estimated from the pointmaps"),
        "{stdout}"
    );
    let layout =
        roomlayout::io::export::read_layout_file(&dir.path().join("out/layout.json")).unwrap();
    assert_eq!(
        layout.cameras[0].focal_source,
        Some(roomlayout::model::FocalSource::Estimated)
    );

    let given = roomlayout(&["run", room, "--noise", "0", "--focal", "700", "--out", out]);
    assert!(
        given.status.success(),
        "{}",
        String::from_utf8_lossy(&given.stderr)
    );
    let stdout = String::from_utf8_lossy(&given.stdout);
    assert!(stdout.contains("focal of 0: 700.0 px, --focal"), "{stdout}");
    let layout =
        roomlayout::io::export::read_layout_file(&dir.path().join("out/layout.json")).unwrap();
    for camera in &layout.cameras {
        assert!((camera.intrinsics.fx - 700.0).abs() < 1e-9, "{camera:?}");
        assert!(matches!(
            camera.focal_source,
            Some(roomlayout::model::FocalSource::Prior {
                kind: roomlayout::model::FocalPriorKind::Given,
                ..
            })
        ));
    }
    let list = dir.path().join("focal.txt");
    std::fs::write(&list, "# photo  px\n0.png 690\n1 700\n").unwrap();
    let missing = roomlayout(&["run", room, "--focal", list.to_str().unwrap(), "--out", out]);
    assert!(!missing.status.success());
    let stderr = String::from_utf8_lossy(&missing.stderr);
    assert!(stderr.contains("no focal length for photo `2`"), "{stderr}");
    std::fs::write(&list, "0 690\n1 seven hundred\n").unwrap();
    let bad = roomlayout(&["run", room, "--focal", list.to_str().unwrap(), "--out", out]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("line 2: expected `NAME PX`"));
}

#[test]
fn json_on_stdout_quiet_and_verbose_runs_say_what_they_should() {
    let dir = tempfile::tempdir().unwrap();
    let room = common::fixture_room();
    let room = room.to_str().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();
    let parse = |output: &std::process::Output| -> serde_json::Value {
        let stdout = common::stdout_of_success(output);
        serde_json::from_str(&stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON alone ({e}): {stdout}"))
    };

    // `run --json -`: the summary alone on stdout, the text on stderr.
    let run = roomlayout(&["run", room, "--noise", "0", "--out", out, "--json", "-"]);
    let summary = parse(&run);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("layout: "), "{stderr}");
    let layout =
        roomlayout::io::export::read_layout_file(&dir.path().join("out/layout.json")).unwrap();
    let walls = layout
        .planes
        .iter()
        .filter(|p| p.kind == roomlayout::model::PlaneKind::Wall)
        .count();
    assert_eq!(summary["layout"]["walls"], walls);
    assert_eq!(
        summary["views"].as_array().unwrap().len(),
        layout.cameras.len()
    );
    assert_eq!(summary["views"][0]["focal_source"], "estimated");
    assert_eq!(summary["ground_truth"]["plane_recall"], 1.0);
    assert_eq!(summary["files"][0], "layout.json");
    assert!(summary["stage_seconds"].as_array().unwrap().len() >= 3);

    // `-q`: nothing but the JSON file's contents; `--json FILE` writes the same keys.
    let file = dir.path().join("run.json");
    let quiet = roomlayout(&[
        "-q",
        "run",
        room,
        "--noise",
        "0",
        "--out",
        out,
        "--json",
        file.to_str().unwrap(),
    ]);
    assert!(quiet.status.success());
    assert!(
        quiet.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&quiet.stdout)
    );
    assert!(
        quiet.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&quiet.stderr)
    );
    let written: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
    assert_eq!(written["layout"], summary["layout"]);

    // `-v`: the wall clusters' members and each view's focal length.
    let verbose = roomlayout(&["run", room, "--noise", "0", "--out", out, "-v"]);
    assert!(verbose.status.success());
    let stdout = String::from_utf8_lossy(&verbose.stdout);
    assert!(stdout.contains("  wall cluster 0: "), "{stdout}");
    assert!(stdout.contains("  focal of 0: "), "{stdout}");
    assert!(roomlayout(&["-q", "-v", "info", room]).status.code() == Some(2));

    // `info --json -` and `models --json -`.
    let info = parse(&roomlayout(&["info", room, "--json", "-"]));
    assert_eq!(info["rooms"].as_array().unwrap().len(), 1);
    assert_eq!(info["rooms"][0]["error"], serde_json::Value::Null);
    assert_eq!(
        info["rooms"][0]["views"].as_array().unwrap().len(),
        layout.cameras.len()
    );
    let models = Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .args(["models", "--json", "-"])
        .env_remove("ROOMLAYOUT_POINTMAP_MODEL")
        .env_remove("ROOMLAYOUT_DETECTOR_MODEL")
        .env("XDG_CONFIG_HOME", dir.path())
        .output()
        .unwrap();
    if cfg!(feature = "onnx") {
        let models = parse(&models);
        assert!(
            models["runtime"].as_str().unwrap().contains("ONNX"),
            "{models}"
        );
        assert_eq!(models["pointmap_model"], serde_json::Value::Null);
    }
}

#[test]
fn colour_only_where_a_terminal_would_show_it_and_never_with_no_color() {
    // A usage error is clap's, coloured when forced; NO_COLOR wins over the force, and a
    // pipe (this test's stdout and stderr) gets none by default.
    let error = |env: &[(&str, &str)]| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_roomlayout"));
        command.args(["run", "--no-such-option"]);
        command.env_remove("NO_COLOR").env_remove("CLICOLOR_FORCE");
        for (key, value) in env {
            command.env(key, value);
        }
        let output = command.output().unwrap();
        assert_eq!(output.status.code(), Some(2));
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    assert!(error(&[("CLICOLOR_FORCE", "1")]).contains('\x1b'));
    let plain = error(&[]);
    assert!(
        plain.contains("--no-such-option") && !plain.contains('\x1b'),
        "{plain:?}"
    );
    let no_color = error(&[("CLICOLOR_FORCE", "1"), ("NO_COLOR", "1")]);
    assert!(!no_color.contains('\x1b'), "{no_color:?}");
}

#[test]
fn frames_by_similarity_skip_a_pause_in_the_clip() {
    // 12 frames: 6 of a camera standing still, then 6 panning across a pattern.
    let dir = tempfile::tempdir().unwrap();
    let clip = dir.path().join("clip");
    std::fs::create_dir_all(&clip).unwrap();
    for frame in 0..12u32 {
        let shift = frame.saturating_sub(5) * 9;
        image::RgbImage::from_fn(96, 64, |x, y| {
            let u = x + shift;
            image::Rgb([
                ((u * 7) % 256) as u8,
                ((y * 5 + u / 3) % 256) as u8,
                if (u / 12 + y / 16) % 2 == 0 { 220 } else { 20 },
            ])
        })
        .save(clip.join(format!("frame_{frame:03}.png")))
        .unwrap();
    }
    let out = dir.path().join("out");
    let picked = roomlayout(&[
        "-v",
        "run",
        clip.to_str().unwrap(),
        "--frames",
        "4",
        "--frames-by",
        "similarity",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&picked.stdout);
    assert!(
        stdout.contains("frames: 4 of the 12 photos") && stdout.contains("unlike the last"),
        "{stdout}"
    );
    let line = stdout
        .lines()
        .find_map(|l| l.trim().strip_prefix("picked: "))
        .unwrap_or_else(|| panic!("{stdout}"));
    let frames: Vec<u32> = line
        .split(", ")
        .map(|name| {
            name["frame_".len()..name.len() - ".png".len()]
                .parse()
                .unwrap()
        })
        .collect();
    assert_eq!(frames.len(), 4, "{line}");
    assert_eq!(frames[0], 0);
    assert!(frames[1..].iter().all(|&f| f >= 6), "{line}");
    // Only with --frames.
    let alone = roomlayout(&["run", clip.to_str().unwrap(), "--frames-by", "similarity"]);
    assert_eq!(alone.status.code(), Some(2));
}
