#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The Ray driver (`tools/ray_eval.py`) on a local Ray cluster that the test starts itself
//! (`ray start --head` on 127.0.0.1, token authentication with a token of its own): a
//! 20-room synthetic dataset, one Ray task per room, and the merged report equals the
//! unsharded `roomlayout eval` key by key. Ray runs from the virtual environment
//! `target/ray-venv` (`.ci/run` makes it; the test makes it when it is missing); only when
//! Ray cannot be installed there is the test skipped, saying so.

use std::path::{Path, PathBuf};
use std::process::Command;

const RAY: &str = "ray==2.61.0";

fn binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_roomlayout"))
}

/// The virtual environment's bin folder with Ray in it, made when missing; `None` when
/// Ray cannot be installed (no registry, no venv module).
fn ray_bin() -> Option<PathBuf> {
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/ray-venv");
    let bin = venv.join("bin");
    let has_ray = |bin: &Path| {
        Command::new(bin.join("python"))
            .args(["-c", "import ray"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if has_ray(&bin) {
        return Some(bin);
    }
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .status()
        .is_ok_and(|s| s.success())
        && Command::new(bin.join("pip"))
            .args(["install", "-q", RAY])
            .status()
            .is_ok_and(|s| s.success());
    (made && has_ray(&bin)).then_some(bin)
}

/// `program` run under coreutils' `timeout`: killed after `seconds` (exit status 124),
/// so a Ray that hangs fails the test instead of stalling the whole test run.
fn bounded(seconds: u32, program: impl AsRef<std::ffi::OsStr>) -> Command {
    let mut command = Command::new("timeout");
    command
        .arg("--kill-after=10")
        .arg(seconds.to_string())
        .arg(program);
    command
}

/// Seconds `ray start` may take; the driver's 20 rooms may take [`DRIVER_SECONDS`].
const START_SECONDS: u32 = 180;
const DRIVER_SECONDS: u32 = 600;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Stops the test's Ray cluster however the test ends.
struct Cluster {
    bin: PathBuf,
    env: Vec<(String, String)>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = bounded(60, self.bin.join("ray"))
            .arg("stop")
            .envs(self.env.iter().cloned())
            .output();
    }
}

fn report_without_time(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    v
}

#[test]
fn the_ray_driver_on_a_local_cluster_gives_the_unsharded_report() {
    let Some(bin) = ray_bin() else {
        eprintln!("skipped: Ray ({RAY}) cannot be installed into target/ray-venv here");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let synth = Command::new(binary())
        .args(["synth", "--out"])
        .arg(&data)
        .args([
            "--scenes",
            "20",
            "--seed",
            "5",
            "--size",
            "320x180",
            "--focal",
            "190",
            "--views",
            "2",
            "--no-furniture",
        ])
        .output()
        .unwrap();
    assert!(
        synth.status.success(),
        "{}",
        String::from_utf8_lossy(&synth.stderr)
    );
    let whole = dir.path().join("whole.json");
    let eval = Command::new(binary())
        .arg("eval")
        .arg(&data)
        .arg("--json")
        .arg(&whole)
        .output()
        .unwrap();
    assert!(
        eval.status.success(),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );

    // A cluster of this machine only, with a token of its own.
    let token = dir.path().join("token");
    let hex: String = (0..32)
        .map(|i| format!("{:02x}", (i * 37 + 11) % 256))
        .collect();
    std::fs::write(&token, hex).unwrap();
    let env = vec![
        (
            "RAY_AUTH_TOKEN_PATH".to_string(),
            token.display().to_string(),
        ),
        ("RAY_USAGE_STATS_ENABLED".to_string(), "0".to_string()),
    ];
    let port = free_port();
    let cluster = Cluster {
        bin: bin.clone(),
        env: env.clone(),
    };
    let started = bounded(START_SECONDS, bin.join("ray"))
        .args(["start", "--head", "--node-ip-address=127.0.0.1"])
        .arg(format!("--port={port}"))
        .args([
            "--num-cpus=2",
            "--include-dashboard=false",
            "--disable-usage-stats",
        ])
        .arg(format!("--temp-dir={}", dir.path().join("ray").display()))
        .envs(env.iter().cloned())
        .output()
        .unwrap();
    assert_ne!(
        started.status.code(),
        Some(124),
        "ray start did not finish in {START_SECONDS} s: {}",
        String::from_utf8_lossy(&started.stderr)
    );
    assert!(
        started.status.success(),
        "ray start: {}",
        String::from_utf8_lossy(&started.stderr)
    );
    let merged = dir.path().join("ray_report.json");
    let parts = dir.path().join("parts");
    let driver = bounded(DRIVER_SECONDS, bin.join("python"))
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tools/ray_eval.py"))
        .arg(&data)
        .arg("--binary")
        .arg(binary())
        .arg("--address")
        .arg(format!("127.0.0.1:{port}"))
        .arg("--out")
        .arg(&merged)
        .arg("--parts")
        .arg(&parts)
        .envs(env.iter().cloned())
        .output()
        .unwrap();
    drop(cluster);
    let stderr = String::from_utf8_lossy(&driver.stderr);
    assert_ne!(
        driver.status.code(),
        Some(124),
        "ray_eval.py did not finish in {DRIVER_SECONDS} s: {stderr}"
    );
    assert!(driver.status.success(), "ray_eval.py: {stderr}");
    assert!(
        stderr.contains("20/20 rooms"),
        "the progress bar counts the rooms: {stderr}"
    );
    assert_eq!(
        std::fs::read_dir(&parts).unwrap().count(),
        20,
        "one task per room"
    );
    let (a, b) = (report_without_time(&merged), report_without_time(&whole));
    assert_eq!(a["rooms"], 20);
    assert_eq!(a, b, "the Ray run's report equals the unsharded one");
}
