//! The AFL++ harness: `fuzz_reader TARGET` reads AFL's inputs and feeds them to the target
//! of that name (fuzz/README.md). Built with `cargo afl build -p roomlayout-fuzz`.

use roomlayout_fuzz::targets;

fn main() {
    let Some(name) = std::env::args().nth(1) else {
        eprintln!(
            "usage: fuzz_reader TARGET (one of {})",
            targets::TARGETS
                .iter()
                .map(|(n, _, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        );
        std::process::exit(2);
    };
    let Some(target) = targets::target(&name) else {
        eprintln!("fuzz_reader: no target {name:?}");
        std::process::exit(2);
    };
    // `fuzz_nohook!`: a crash is a panic that escapes the reader. A panic caught inside
    // (the patched ort-tract turns tract's panics on a malformed model into a load error,
    // vendor/ort-tract/PATCHED.md) is the error the user sees, not a crash.
    afl::fuzz_nohook!(|bytes: &[u8]| {
        let _ = target(bytes);
    });
}
