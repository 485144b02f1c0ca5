//! Replays every fuzz input kept in the repository through its reader: the minimised
//! crashers and hangs the fuzzer found (`fuzz/regressions/<target>/`, fixed since) and the
//! seed corpora (`fuzz/corpus/<target>/`). Each must come back, as an error or a result,
//! never a panic; an error must name the file it was read as.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code may fail loudly

#[path = "../fuzz/src/targets.rs"]
#[allow(dead_code)]
mod targets;

use std::path::Path;

fn inputs(folder: &str, target: &str) -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz")
        .join(folder)
        .join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<_> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.file_name().is_none_or(|n| n != "README.md"))
        .collect();
    files.sort();
    files
}

fn replay(folder: &str) -> usize {
    let mut count = 0;
    for &(name, target, file) in targets::TARGETS {
        for input in inputs(folder, name) {
            let bytes = std::fs::read(&input).unwrap();
            let outcome = std::panic::catch_unwind(|| target(&bytes));
            match outcome {
                Err(_) => panic!("{name}: {} panics", input.display()),
                Ok(Err(message)) => assert!(
                    message.contains(file),
                    "{name}: {}: the error does not name {file}: {message}",
                    input.display()
                ),
                Ok(Ok(())) => {}
            }
            count += 1;
        }
    }
    count
}

/// Every minimised crasher is now a clean result or error naming its file.
#[test]
fn fuzz_crashers_stay_fixed() {
    replay("regressions");
}

/// The seed corpora read without a panic, and every target has seeds.
#[test]
fn seed_corpora_read_cleanly() {
    for &(name, _, _) in targets::TARGETS {
        assert!(
            !inputs("corpus", name).is_empty(),
            "fuzz/corpus/{name} has no seeds (run make_corpus)"
        );
    }
    assert!(replay("corpus") >= targets::TARGETS.len());
}

/// Model files on which tract 0.23 panics while loading (a Reduce node's axes out of
/// range; a graph output no node produces) are a model that cannot be loaded, not an
/// abort: the patched ort-tract (vendor/ort-tract/PATCHED.md) catches the panic. So is
/// one whose node name holds a NUL byte (tract's message then held one, and ort-sys's
/// stub panicked making a C string of it).
#[cfg(feature = "onnx")]
#[test]
fn a_model_that_makes_tract_panic_is_an_error() {
    for name in [
        "reduce_axes_out_of_range.onnx.bin",
        "graph_output_of_no_node.onnx.bin",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fuzz/regressions/onnx_model")
            .join(name);
        let bytes = std::fs::read(&path).unwrap();
        let error = targets::onnx_model(&bytes).unwrap_err();
        assert!(
            error.contains("model.onnx")
                && error.contains("tract panicked while loading the model"),
            "{name}: {error}"
        );
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/regressions/onnx_model/nul_in_node_name.onnx.bin");
    let error = targets::onnx_model(&std::fs::read(&path).unwrap()).unwrap_err();
    assert!(
        error.contains("model.onnx") && error.contains('\u{FFFD}'),
        "{error}"
    );
}

/// The COLMAP models' and the RealEstate10K clip's seeds are whole, valid files (what the
/// fuzzer mutates is then a real model or clip, not an error path from the first byte).
#[test]
fn the_model_and_clip_seeds_parse() {
    for name in ["colmap_binary", "colmap_text", "realestate10k"] {
        let target = targets::target(name).unwrap();
        let seeds = inputs("corpus", name);
        assert!(!seeds.is_empty(), "{name} has no seeds");
        for seed in seeds {
            let bytes = std::fs::read(&seed).unwrap();
            assert_eq!(target(&bytes), Ok(()), "{}", seed.display());
        }
    }
}
