#![allow(dead_code)]
//! Helpers shared by the integration tests.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::path::PathBuf;

#[cfg(feature = "gui")]
pub mod ui;

/// `../shared/fixtures` beside the repository (as CI lays it out), or `$ROOMLAYOUT_FIXTURES`.
pub fn fixtures() -> PathBuf {
    std::env::var_os("ROOMLAYOUT_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/fixtures"))
}

/// The fixture room `scene_40000/2D_rendering/4000`.
pub fn fixture_room() -> PathBuf {
    fixtures().join("structured3d/scene_40000/2D_rendering/4000")
}

/// The pipeline run on the built-in demo room with the default options (the oracle at its
/// default noise), to the end.
pub fn demo_run() -> roomlayout::pipeline::RunOutput {
    let room = roomlayout::synth::demo_room().unwrap();
    roomlayout::pipeline::run(
        &room,
        &roomlayout::model::RunOptions::default(),
        &|_, _| {},
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap()
}

/// Copies a folder tree (to make a writable, breakable copy of a fixture).
pub fn copy_tree(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
            let mut permissions = std::fs::metadata(&target).unwrap().permissions();
            #[allow(clippy::permissions_set_readonly_false)]
            permissions.set_readonly(false);
            std::fs::set_permissions(&target, permissions).unwrap();
        }
    }
}

/// Steps the app's frames until its worker has nothing in flight (at most two minutes).
#[cfg(feature = "gui")]
pub fn settle(h: &mut egui_kittest::Harness<'static, roomlayout::app::RoomLayoutApp>) {
    for _ in 0..2400 {
        h.step();
        if !h.state().is_busy() {
            h.run_steps(3);
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    panic!("the worker did not finish");
}

/// The stdout of a command that must have succeeded; fails with its stderr otherwise.
pub fn stdout_of_success(output: &std::process::Output) -> String {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}
