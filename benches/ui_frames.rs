#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The UI thread's frame times while the window works: idle, then while a pipeline run, an
//! export, a session save and autosaves after edits (merge, undo, redo) happen at once.
//! The app is driven through egui_kittest on wgpu (lavapipe here) with the Views tab
//! shown, so no 3D panel's rasterising counts; each frame is one `Harness::step`, which
//! runs the app's whole `ui`. Prints the median, 99th percentile and worst frame and
//! writes `target/bench-ui-frames.json`. Run: `cargo bench --bench ui_frames`; with
//! `UI_FRAMES_INPUT=PATH` it opens PATH (a 50-view room, say) instead of the demo room.

use std::time::{Duration, Instant};

use eframe::egui::{Key, Modifiers};
use egui_kittest::Harness;
use roomlayout::app::{AppConfig, RoomLayoutApp};

fn settle(h: &mut Harness<'static, RoomLayoutApp>) {
    for _ in 0..6000 {
        h.step();
        if !h.state().is_busy() {
            h.run_steps(3);
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the app did not settle");
}

fn summary(name: &str, frames: &mut [Duration]) -> serde_json::Value {
    frames.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1000.0;
    let median = ms(frames[frames.len() / 2]);
    let p99 = ms(frames[(frames.len() * 99 / 100).min(frames.len() - 1)]);
    let worst = ms(frames[frames.len() - 1]);
    println!(
        "{name}: {} frames, median {median:.2} ms, 99th percentile {p99:.2} ms, worst {worst:.2} ms",
        frames.len()
    );
    serde_json::json!({"frames": frames.len(), "median_ms": median, "p99_ms": p99, "worst_ms": worst})
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let config = AppConfig {
        input: std::env::var_os("UI_FRAMES_INPUT").map(std::path::PathBuf::from),
        session_path: dir.path().join("autosave.roomlayout.json"),
        export_dir: dir.path().join("export"),
        use_storage: false,
        options: Default::default(),
    };
    let mut h = Harness::builder()
        .with_size(eframe::egui::vec2(1400.0, 900.0))
        .wgpu()
        .build_eframe(move |cc| RoomLayoutApp::new(cc, config).unwrap());
    settle(&mut h);

    let mut idle = Vec::new();
    for _ in 0..200 {
        let start = Instant::now();
        h.step();
        idle.push(start.elapsed());
    }

    // Everything at once: a run, an export, a session save, and an edit, undo and redo each
    // autosaved, then frames until all is done.
    let clusters = h
        .state()
        .state()
        .result
        .as_ref()
        .unwrap()
        .clusters
        .cluster_ids();
    h.state_mut().state_mut().selection.clusters = clusters.iter().take(2).copied().collect();
    let mut busy = Vec::new();
    let frame = |h: &mut Harness<'static, RoomLayoutApp>, busy: &mut Vec<Duration>| {
        let start = Instant::now();
        h.step();
        busy.push(start.elapsed());
    };
    let started = Instant::now();
    h.key_press_modifiers(Modifiers::COMMAND, Key::E);
    frame(&mut h, &mut busy);
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    frame(&mut h, &mut busy);
    h.key_press(Key::M);
    frame(&mut h, &mut busy);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    frame(&mut h, &mut busy);
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    frame(&mut h, &mut busy);
    h.key_press_modifiers(Modifiers::COMMAND, Key::R);
    frame(&mut h, &mut busy);
    while h.state().is_busy() || busy.len() < 200 {
        frame(&mut h, &mut busy);
        std::thread::sleep(Duration::from_millis(5));
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "never finished"
        );
    }
    let error = h.state().state().error.clone();
    assert!(error.is_none(), "{error:?}");
    assert!(dir.path().join("export/layout.json").is_file());
    let autosave =
        roomlayout::io::session::read_session(&dir.path().join("autosave.roomlayout.json"))
            .unwrap();
    assert_eq!(autosave.edits.len(), 1);

    let peak_gib = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        })
        .map(|kib| kib / (1024.0 * 1024.0));
    if let Some(gib) = peak_gib {
        println!("peak memory: {gib:.2} GiB");
    }
    let report = serde_json::json!({
        "input": std::env::var("UI_FRAMES_INPUT").unwrap_or_else(|_| "demo".into()),
        "peak_memory_gib": peak_gib,
        "idle": summary("idle", &mut idle),
        "run_export_save_and_autosaves": summary("during a run, an export, a session save and 3 autosaves", &mut busy),
        "busy_seconds": started.elapsed().as_secs_f64(),
    });
    let name = if std::env::var_os("UI_FRAMES_INPUT").is_some() {
        "target/bench-ui-frames-input.json"
    } else {
        "target/bench-ui-frames.json"
    };
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(name);
    std::fs::write(&path, serde_json::to_vec_pretty(&report).unwrap()).unwrap();
    println!("written {}", path.display());
}
