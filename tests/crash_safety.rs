//! Writes that survive faults (issue 15, item 3): a writer killed with SIGKILL at random
//! moments 200 times leaves only files that parse, and its autosave holds every edit it
//! acknowledged; a full disk and a read-only folder give an error naming the file and
//! leave the previous exports intact.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code may fail loudly

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use rand::{Rng, SeedableRng};
use roomlayout::io::export::read_layout_file;
use roomlayout::io::session::read_session;

/// `target/debug/examples/NAME`: `cargo test` builds it beside the tests; when only this
/// test was built (`cargo test --test crash_safety`), it is built here.
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().unwrap().parent().unwrap();
    let path = profile_dir.join("examples").join(name);
    if !path.is_file() {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let status = Command::new(cargo)
            .args(["build", "--example", name])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .unwrap();
        assert!(status.success(), "building the example {name} failed");
    }
    assert!(path.is_file(), "{} is missing", path.display());
    path
}

/// Whether `name` is a temporary file of `write_atomic` (`.NAME.tmpPID-N`).
fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp")
}

/// Checks that the file parses in its format; the problem otherwise.
fn check_parses(path: &Path) -> Result<(), String> {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    if name.ends_with(".roomlayout.json") {
        read_session(path).map(drop).map_err(|e| e.to_string())
    } else if name == "layout.json" {
        read_layout_file(path).map(drop).map_err(|e| e.to_string())
    } else if name.ends_with(".glb") {
        let declared = bytes
            .get(8..12)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
        if bytes.get(..4) == Some(b"glTF") && declared == Some(bytes.len()) {
            Ok(())
        } else {
            Err(format!("not a whole glTF binary ({} bytes)", bytes.len()))
        }
    } else if name.ends_with(".ply") {
        let end = b"end_header\n";
        let at = bytes
            .windows(end.len())
            .position(|w| w == end)
            .ok_or("no end_header")?;
        let header = String::from_utf8_lossy(&bytes[..at]);
        let count: usize = header
            .lines()
            .find_map(|l| l.strip_prefix("element vertex "))
            .and_then(|n| n.trim().parse().ok())
            .ok_or("no vertex count")?;
        // x y z float, r g b uchar, view ushort, confidence float.
        let body = bytes.len() - at - end.len();
        if body == count * 21 {
            Ok(())
        } else {
            Err(format!("{count} vertices but {body} bytes of body"))
        }
    } else if name.ends_with(".obj") {
        let text = std::str::from_utf8(&bytes).map_err(|e| e.to_string())?;
        let known = [
            "#", "g", "o", "v", "f", "l", "vn", "vt", "usemtl", "mtllib", "s",
        ];
        if !text.ends_with('\n') {
            return Err("the last line is cut".into());
        }
        match text
            .lines()
            .find(|l| !l.is_empty() && !known.contains(&l.split_whitespace().next().unwrap_or("")))
        {
            Some(line) => Err(format!("unknown line {line:?}")),
            None => Ok(()),
        }
    } else if name.ends_with(".svg") {
        let text = std::str::from_utf8(&bytes).map_err(|e| e.to_string())?;
        if text.starts_with("<svg") && text.trim_end().ends_with("</svg>") {
            Ok(())
        } else {
            Err(format!("not a whole SVG ({} bytes)", bytes.len()))
        }
    } else if name.ends_with(".dxf") {
        let text = std::str::from_utf8(&bytes).map_err(|e| e.to_string())?;
        if text.trim_end().ends_with("EOF") {
            Ok(())
        } else {
            Err(format!("a DXF without its EOF ({} bytes)", bytes.len()))
        }
    } else if name == "transforms.json" {
        roomlayout::io::nerfstudio::read_transforms(path)
            .map(drop)
            .map_err(|e| e.to_string())
    } else if name.ends_with(".bin") {
        // The COLMAP model, read whole once all three files are there (a first export
        // killed between its renames has only some).
        let folder = path.parent().unwrap();
        let all_there = ["cameras.bin", "images.bin", "points3D.bin"]
            .iter()
            .all(|n| folder.join(n).is_file());
        if all_there {
            roomlayout::io::colmap::read_model(folder)
                .map(drop)
                .map_err(|e| e.to_string())
        } else {
            Ok(())
        }
    } else {
        Err("an unexpected file".into())
    }
}

/// Every file under `dir` but the temporaries, checked.
fn check_folder(dir: &Path, problems: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            check_folder(&path, problems);
        } else if !is_temporary(&name)
            && let Err(problem) = check_parses(&path)
        {
            problems.push(format!("{}: {problem}", path.display()));
        }
    }
}

/// A writer making edits, autosaving after each and exporting every third, is killed
/// with SIGKILL at a random moment 200 times. After every kill each file present parses,
/// and the autosave holds every edit acknowledged before the kill. Temporary files the
/// kills leave behind are removed by the next writer.
#[test]
fn sigkill_at_random_moments_leaves_whole_files_and_every_acknowledged_edit() {
    let writer = example("crash_writer");
    let dir = tempfile::tempdir().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let mut kills_after_an_ack = 0;
    for round in 0..200 {
        let mut child = Command::new(&writer)
            .arg(dir.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        let last_ack = Arc::new(AtomicUsize::new(0));
        let (ready_sender, ready) = std::sync::mpsc::channel();
        let reader = {
            let last_ack = last_ack.clone();
            std::thread::spawn(move || {
                for line in stdout.lines() {
                    let Ok(line) = line else { break };
                    if line == "ready" {
                        let _ = ready_sender.send(());
                    } else if let Some(n) = line.strip_prefix("ack ") {
                        last_ack.store(n.parse().unwrap(), Ordering::SeqCst);
                    }
                }
            })
        };
        ready
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| panic!("round {round}: the writer never got ready"));
        // Anywhere from before the first write to a few dozen writes in.
        std::thread::sleep(Duration::from_micros(rng.random_range(0..40_000)));
        child.kill().unwrap();
        let status = child.wait().unwrap();
        assert!(
            !status.success(),
            "round {round}: the writer ended by itself"
        );
        reader.join().unwrap();
        let acknowledged = last_ack.load(Ordering::SeqCst);

        let mut problems = Vec::new();
        check_folder(dir.path(), &mut problems);
        assert!(problems.is_empty(), "round {round}: {problems:#?}");
        if acknowledged > 0 {
            kills_after_an_ack += 1;
            let autosave = read_session(&dir.path().join("autosave.roomlayout.json")).unwrap();
            assert!(
                autosave.edits.len() >= acknowledged,
                "round {round}: {acknowledged} edits acknowledged, the autosave holds {}",
                autosave.edits.len()
            );
        }
    }
    assert!(
        kills_after_an_ack > 100,
        "only {kills_after_an_ack} of 200 kills came after an acknowledged edit"
    );
    // Leftovers of killed writers do not pile up: a writer that writes every file once
    // (4 edits: two exports) removes those of the dead; only its own may remain.
    let mut child = Command::new(&writer)
        .arg(dir.path())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = BufReader::new(child.stdout.take().unwrap());
    for line in stdout.lines() {
        if line.unwrap() == "ack 5" {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let own = format!(".tmp{}-", child.id());
    let mut stale = Vec::new();
    let folders = [
        dir.path().to_path_buf(),
        dir.path().join("export"),
        dir.path().join("export/colmap"),
    ];
    for folder in folders.iter().filter(|f| f.is_dir()) {
        for entry in std::fs::read_dir(folder).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            if is_temporary(&name) && !name.contains(&own) {
                stale.push(name);
            }
        }
    }
    assert!(
        stale.is_empty(),
        "temporaries of dead writers left: {stale:?}"
    );
}

/// Runs `script` in a new user and mount namespace (`unshare -r -m`), where it may mount
/// a tmpfs; `None` when this machine does not allow it.
fn in_mount_namespace(script: &str) -> Option<std::process::Output> {
    let allowed = Command::new("unshare")
        .args(["-r", "-m", "true"])
        .status()
        .is_ok_and(|s| s.success());
    if !allowed {
        eprintln!("skipped: `unshare -r -m` is not allowed here, so no small tmpfs can be mounted");
        return None;
    }
    Some(
        Command::new("unshare")
            .args(["-r", "-m", "sh", "-euc", script])
            .output()
            .unwrap(),
    )
}

/// On a full disk (a 32 MiB tmpfs filled up) and then on a read-only one, `roomlayout run`
/// (of another run, whose files differ) exits with an error naming the file and the
/// cause, and the export made before is byte for byte intact, all four files, with no
/// temporary file left.
#[test]
fn a_full_disk_and_a_read_only_folder_give_an_error_and_keep_the_previous_export() {
    let scratch = tempfile::tempdir().unwrap();
    let room = scratch.path().join("room");
    let synth = Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .args(["synth", "--out"])
        .arg(&room)
        .args([
            "--views",
            "2",
            "--size",
            "128x72",
            "--focal",
            "76",
            "--no-furniture",
        ])
        .output()
        .unwrap();
    assert!(synth.status.success(), "{synth:?}");
    let mount = scratch.path().join("disk");
    std::fs::create_dir(&mount).unwrap();
    let log = scratch.path().join("log");
    std::fs::create_dir(&log).unwrap();
    let script = format!(
        r#"
        exe='{exe}'; room='{room}'; disk='{disk}'; log='{log}'
        mount -t tmpfs -o size=32m tmpfs "$disk"
        "$exe" run "$room" --out "$disk/out" > "$log/first.out" 2>&1
        (cd "$disk/out" && find . -type f | sort | xargs sha256sum > "$log/sums")
        # Fill the disk to its last block.
        dd if=/dev/zero of="$disk/filler" bs=4096 2>/dev/null || true
        # A different run (regions from the pointmap): replaced files would differ.
        if "$exe" run "$room" --detector pointmap --out "$disk/out" > "$log/full.out" 2>&1; then echo 0 > "$log/full.rc"; else echo $? > "$log/full.rc"; fi
        (cd "$disk/out" && sha256sum -c "$log/sums" > "$log/full.check" 2>&1) && echo intact > "$log/full.state" || echo changed > "$log/full.state"
        (cd "$disk/out" && find . | sed 's|.*/||') > "$log/full.ls"
        rm "$disk/filler"
        mount -o remount,ro "$disk"
        if "$exe" run "$room" --detector pointmap --out "$disk/out" > "$log/ro.out" 2>&1; then echo 0 > "$log/ro.rc"; else echo $? > "$log/ro.rc"; fi
        (cd "$disk/out" && sha256sum -c "$log/sums" > "$log/ro.check" 2>&1) && echo intact > "$log/ro.state" || echo changed > "$log/ro.state"
        "#,
        exe = env!("CARGO_BIN_EXE_roomlayout"),
        room = room.display(),
        disk = mount.display(),
        log = log.display(),
    );
    let Some(output) = in_mount_namespace(&script) else {
        return;
    };
    let read = |name: &str| std::fs::read_to_string(log.join(name)).unwrap_or_default();
    assert!(
        output.status.success(),
        "the script failed: {output:?}\nfirst run: {}",
        read("first.out")
    );
    let first_sums = read("sums");
    assert!(first_sums.contains("layout.json"), "{first_sums}");
    assert!(first_sums.contains("colmap/points3D.bin"), "{first_sums}");
    for (case, cause) in [
        ("full", "No space left on device"),
        ("ro", "Read-only file system"),
    ] {
        let message = read(&format!("{case}.out"));
        assert_ne!(read(&format!("{case}.rc")).trim(), "0", "{case}: {message}");
        assert!(message.contains(cause), "{case}: {message}");
        assert!(
            message.contains("/out/"),
            "{case}: the error names no file: {message}"
        );
        assert_eq!(
            read(&format!("{case}.state")).trim(),
            "intact",
            "{case}: {}",
            read(&format!("{case}.check"))
        );
    }
    let listing = read("full.ls");
    assert!(
        !listing.lines().any(is_temporary),
        "a temporary file was left on the full disk: {listing}"
    );
}
