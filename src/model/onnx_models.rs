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
    /// The device the runtime runs the models on (CPU, CUDA, ...).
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

/// `models.json` (`$XDG_CONFIG_HOME/roomlayout/models.json`): the model settings the
/// command-line flags also give, every one optional; a flag wins over the file.
#[derive(Clone, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// The pointmap network's `.onnx` (one graph, or the encoder of split graphs).
    pub pointmap_model: Option<PathBuf>,
    /// The decoder-and-heads graph of split graphs.
    pub pointmap_decoder: Option<PathBuf>,
    /// The NonCuboid plane detector's `.onnx`.
    pub detector_model: Option<PathBuf>,
    /// Which runtime.
    pub runtime: Option<RuntimeChoice>,
    /// Where the models run.
    pub execution_provider: Option<ExecutionProvider>,
    /// Pairs per run of a model with a dynamic batch size (at least 1).
    pub batch: Option<usize>,
    /// Encode on a second thread beside the decoder.
    pub overlap_encoder: Option<bool>,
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
