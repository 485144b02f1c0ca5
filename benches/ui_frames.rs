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
        let (status, generation, textures) = (
            h.state().state().status.clone(),
            h.state().state().data_generation,
            h.state().view_textures().pending(),
        );
        frame(&mut h, &mut busy);
        // A slow frame says what changed in it.
        if let Some(last) = busy.last().filter(|d| d.as_millis() > 33) {
            println!(
                "  slow frame {} ({:.1} ms): textures pending {} -> {}, data {} -> {}, status {:?} -> {:?}",
                busy.len(),
                last.as_secs_f64() * 1000.0,
                textures,
                h.state().view_textures().pending(),
                generation,
                h.state().state().data_generation,
                status,
                h.state().state().status
            );
        }
        std::thread::sleep(Duration::from_millis(5));
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "never finished"
        );
    }
    let error = h.state().state().error.clone();
    assert!(error.is_none(), "{error:?}");
    assert!(dir.path().join("export/layout.json").is_file());

    // Taking a run in, alone: Ctrl+R, then frames until it is in; the frame that took it
    // in and the next 10 (textures and the point cloud are prepared off the thread).
    let mut take_in = Vec::new();
    let before = h.state().state().data_generation;
    h.key_press_modifiers(Modifiers::COMMAND, Key::R);
    h.step();
    while h.state().is_busy() {
        let had = h
            .state()
            .state()
            .result
            .as_ref()
            .map(|r| std::sync::Arc::as_ptr(&r.output));
        let start = Instant::now();
        h.step();
        let took = start.elapsed();
        let has = h
            .state()
            .state()
            .result
            .as_ref()
            .map(|r| std::sync::Arc::as_ptr(&r.output));
        if has != had || !take_in.is_empty() {
            take_in.push(took);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        h.state().state().data_generation > before,
        "the run was taken in"
    );
    for _ in 0..10 {
        frame(&mut h, &mut take_in);
    }

    // Edits, each applied and drawn: the time from the edit to the end of the frame
    // that shows it (a merge, a wall moved, a region's kind, undo, redo).
    let mut edits = Vec::new();
    let mut edit_and_draw =
        |h: &mut Harness<'static, RoomLayoutApp>,
         edit: &dyn Fn(&mut roomlayout::app::state::AppState) -> Result<(), String>| {
            let start = Instant::now();
            let done = edit(h.state_mut().state_mut());
            let applied = start.elapsed();
            h.step();
            edits.push(start.elapsed());
            let said = h.state().state().status.clone().unwrap_or_default();
            let said: String = said.chars().take(60).collect();
            println!(
                "  edit: applied in {:.2} ms, drawn by {:.2} ms ({})",
                applied.as_secs_f64() * 1000.0,
                start.elapsed().as_secs_f64() * 1000.0,
                match &done {
                    Ok(()) => said,
                    Err(why) => format!("refused: {}", why.chars().take(120).collect::<String>()),
                }
            );
            done
        };
    // Each is timed whether it applies or is refused (a refusal is checked as far as an
    // applied edit is); how many applied is printed.
    let walls =
        roomlayout::app::state::layout_walls(&h.state().state().result.as_ref().unwrap().layout);
    let mut applied = 0;
    // A wall moved a little, out or in (whichever the layout allows).
    for (wall, _) in walls.iter().take(4) {
        let wall = *wall;
        applied += usize::from(
            edit_and_draw(&mut h, &move |s| {
                s.edit(roomlayout::model::Edit::MoveWall { wall, offset: 0.02 })
                    .or_else(|_| {
                        s.edit(roomlayout::model::Edit::MoveWall {
                            wall,
                            offset: -0.02,
                        })
                    })
            })
            .is_ok(),
        );
    }
    let clusters = &h.state().state().result.as_ref().unwrap().clusters;
    let ids = clusters.cluster_ids();
    let merged: Vec<usize> = ids.iter().rev().take(2).copied().collect();
    // The kind edit: a region of a wall of several segments that the merge before it does
    // not touch, so that the edits after it still apply (the kind edit re-runs g1 and g2).
    let region = clusters
        .segments
        .iter()
        .rev()
        .find(|s| {
            !merged.contains(&s.cluster)
                && clusters
                    .segments
                    .iter()
                    .filter(|other| other.cluster == s.cluster)
                    .count()
                    > 1
        })
        .unwrap_or(&clusters.segments[0])
        .region;
    applied += usize::from(
        edit_and_draw(&mut h, &move |s| {
            s.selection.clusters = merged.iter().copied().collect();
            s.merge_selected()
        })
        .is_ok(),
    );
    applied += usize::from(
        edit_and_draw(&mut h, &move |s| {
            s.edit(roomlayout::model::Edit::SetKind {
                region,
                kind: roomlayout::model::RegionKind::NotPlane,
            })
        })
        .is_ok(),
    );
    for _ in 0..3 {
        applied += usize::from(edit_and_draw(&mut h, &|s| s.undo()).is_ok());
    }
    for _ in 0..3 {
        applied += usize::from(edit_and_draw(&mut h, &|s| s.redo()).is_ok());
    }
    println!("edits: {applied} of 12 applied, the others refused");
    settle(&mut h);

    // Tab switches: Ctrl+Tab through the tabs and back to Views; the switch frame and the
    // next 5 of each (the 3D tabs' frames include lavapipe rasterising the points on the
    // CPU, which a real GPU does apart from this thread).
    let mut tabs = Vec::new();
    let mut tabs_2d = Vec::new();
    for _ in 0..4 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Tab);
        let tab = format!("{:?}", h.state().tab());
        for _ in 0..6 {
            let start = Instant::now();
            h.step();
            let took = start.elapsed();
            tabs.push(took);
            if tab.contains("Views") || tab.contains("Birdseye") {
                tabs_2d.push(took);
            }
        }
    }
    settle(&mut h);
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
        "take_a_run_in": summary("the frame taking a run in and the next 10", &mut take_in),
        "edit_applied_and_drawn": summary("an edit applied (or refused) and its frame drawn (12 edits)", &mut edits),
        "tab_switch_views_birdseye": summary("tab switches to Views and Bird's-eye (6 frames each)", &mut tabs_2d),
        "tab_switch_all": summary("tab switches through all four tabs (6 frames each)", &mut tabs),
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
