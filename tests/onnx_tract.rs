#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The ONNX path with the tract runtime (always available: pure Rust).
#![cfg(feature = "onnx")]

mod onnx_checks;

use roomlayout::model::RuntimeChoice::Tract;

#[test]
fn preprocessing_reaches_the_model() {
    onnx_checks::preprocessing_reaches_the_model(Tract);
}

#[test]
fn split_matches_single() {
    onnx_checks::split_matches_single(Tract);
}

#[test]
fn whole_path() {
    onnx_checks::whole_path(Tract);
}

#[test]
fn wrong_models_are_refused() {
    onnx_checks::wrong_models_are_refused(Tract);
}

#[test]
fn detector_drives_the_regions() {
    onnx_checks::detector_drives_the_regions(Tract);
}

#[test]
fn real_architecture_matches_pytorch() {
    onnx_checks::real_architecture_matches_pytorch(Tract, 1e-4);
}
