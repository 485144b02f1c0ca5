//! Which ONNX models to run and how: plain settings (saved in sessions), known to every
//! build; running them needs the `onnx` feature (`crate::infer::onnx`).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Which ONNX runtime to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RuntimeChoice {
    /// Native when its library is found, else tract (with a warning).
    #[default]
    Auto,
    /// The native library; an error when it is not found or does not load.
    Native,
    /// tract (pure Rust).
    Tract,
}

/// Where the models run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExecutionProvider {
    /// The CPU.
    #[default]
    Cpu,
    /// An NVIDIA GPU through CUDA: the native runtime built with CUDA (an error on tract).
    Cuda,
}

/// The model files.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "form")]
pub enum PointmapModelFiles {
    /// One graph for a pair.
    Pair {
        /// The `.onnx` file.
        model: PathBuf,
    },
    /// An encoder and a decoder-and-heads graph.
    Split {
        /// The encoder `.onnx`.
        encoder: PathBuf,
        /// The decoder `.onnx`.
        decoder: PathBuf,
    },
}

/// How the models run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct OnnxOptions {
    /// Which runtime.
    pub runtime: RuntimeChoice,
    /// Where.
    pub provider: ExecutionProvider,
    /// Pairs per run when the model's batch size is dynamic.
    pub batch: usize,
    /// Split graphs: encode the next photo on a second thread while the decoder runs, each
    /// session on half the cores. Off by default: on a 2-core CPU the two sessions contend
    /// and the run is slower (docs/benchmarks.md).
    pub overlap_encoder: bool,
}

impl Default for OnnxOptions {
    fn default() -> Self {
        OnnxOptions {
            runtime: RuntimeChoice::Auto,
            provider: ExecutionProvider::Cpu,
            batch: 2,
            overlap_encoder: false,
        }
    }
}

/// The networks of the `onnx` backend.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct OnnxModels {
    /// The pointmap network (f2).
    pub pointmap: PointmapModelFiles,
    /// The NonCuboid detector (f1); without it, regions come from the pointmaps.
    #[serde(default)]
    pub detector: Option<PathBuf>,
    /// Runtime, execution provider, batch size.
    #[serde(default)]
    pub options: OnnxOptions,
}
