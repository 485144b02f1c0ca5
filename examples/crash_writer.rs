//! The writer that `tests/crash_safety.rs` kills with SIGKILL: it runs the pipeline once on
//! a small synthetic room, prints `ready`, then loops forever making one edit at a time,
//! autosaving the session after each (printing `ack N` once the autosave holding N edits
//! is written, as the window acknowledges an edit), and every third edit exporting the
//! layout and saving the session beside it, as the window's Export and Save session do.
//!
//! `cargo run --example crash_writer -- DIR`

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use roomlayout::io::export::write_layout;
use roomlayout::io::session::{SessionFile, SessionInput, write_session};
use roomlayout::model::{Edit, RegionRef, RunOptions};
use roomlayout::synth::{SynthOptions, generate_scene};

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .ok_or_else(|| anyhow::anyhow!("usage: crash_writer DIR"))?,
    );
    let options = SynthOptions {
        views: 2..=2,
        width: 64,
        height: 36,
        focal_px: 38.0,
        furniture: false,
        ..Default::default()
    };
    let room = generate_scene(3, 0, &options)?.to_room_input()?;
    let run_options = RunOptions::default();
    let cancel = AtomicBool::new(false);
    let output = roomlayout::pipeline::run(&room, &run_options, &|_, _| {}, &cancel)?;
    let mut session = SessionFile::new(SessionInput::Demo, run_options);
    let autosave = dir.join("autosave.roomlayout.json");
    let export = dir.join("export");
    let mut stdout = std::io::stdout().lock();
    writeln!(stdout, "ready")?;
    stdout.flush()?;
    for n in 0usize.. {
        session.edits.push(Edit::NotWall {
            region: RegionRef {
                view: n % 2,
                region: n,
            },
        });
        write_session(&autosave, &session)?;
        writeln!(stdout, "ack {}", session.edits.len())?;
        stdout.flush()?;
        if n % 3 == 0 {
            write_layout(
                &export,
                &output.layout,
                &room,
                &output.scene,
                &session.edits,
                None,
            )?;
            write_session(&export.join("room.roomlayout.json"), &session)?;
        }
    }
    Ok(())
}
