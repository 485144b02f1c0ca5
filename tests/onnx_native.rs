#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The ONNX path with the native ONNX Runtime, where its library is found (`ORT_DYLIB_PATH`
//! or the `onnxruntime` Python package; `.ci/run` installs the wheel). Without it each test
//! says so and passes: the tract tests cover the code; set ROOMLAYOUT_REQUIRE_NATIVE=1 to
//! make a missing library fail instead (CI does).
#![cfg(feature = "onnx")]

mod onnx_checks;

use roomlayout::model::RuntimeChoice::Native;

fn native_present() -> bool {
    let found = roomlayout::infer::onnx::find_native_library()
        .unwrap()
        .is_some();
    if !found {
        assert!(
            std::env::var_os("ROOMLAYOUT_REQUIRE_NATIVE").is_none(),
            "ROOMLAYOUT_REQUIRE_NATIVE is set but no native ONNX Runtime was found"
        );
        eprintln!("no native ONNX Runtime here: skipped (the tract tests cover the path)");
    }
    found
}

#[test]
fn preprocessing_reaches_the_model() {
    if native_present() {
        onnx_checks::preprocessing_reaches_the_model(Native);
    }
}

#[test]
fn split_matches_single() {
    if native_present() {
        onnx_checks::split_matches_single(Native);
    }
}

#[test]
fn whole_path() {
    if native_present() {
        onnx_checks::whole_path(Native);
    }
}

#[test]
fn wrong_models_are_refused() {
    if native_present() {
        onnx_checks::wrong_models_are_refused(Native);
    }
}

#[test]
fn detector_drives_the_regions() {
    if native_present() {
        onnx_checks::detector_drives_the_regions(Native);
    }
}

#[test]
fn real_architecture_matches_pytorch() {
    if native_present() {
        onnx_checks::real_architecture_matches_pytorch(Native, 1e-4);
    }
}
