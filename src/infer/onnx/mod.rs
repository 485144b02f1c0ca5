//! (onnx) The real networks through ONNX Runtime (`ort`): the runtime chosen once per
//! process, models loaded with their signature checked, and the networks behind the f2
//! trait ([`pointmap`]).
//!
//! Runtimes: the native ONNX Runtime library, found at `ORT_DYLIB_PATH` or inside an
//! installed `onnxruntime` Python package (`onnxruntime/capi/libonnxruntime.so*`), loaded at
//! run time ([`native`]); else tract, pure Rust and CPU only, with a warning. Execution
//! providers (CUDA) apply to the native runtime only.

pub mod detector;
pub mod native;
pub mod pointmap;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ort::session::Session;
use ort::value::{TensorElementType, ValueType};

pub use crate::model::{ExecutionProvider, OnnxOptions, PointmapModelFiles, RuntimeChoice};
use crate::{Error, Result};

/// The runtime in use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ActiveRuntime {
    /// The native library at `library`, of version `version`.
    Native {
        /// The library file.
        library: PathBuf,
        /// Its version string.
        version: String,
    },
    /// tract.
    Tract,
}

impl ActiveRuntime {
    /// One line for reports: `native ONNX Runtime 1.32.0 (/path/libonnxruntime.so)`.
    pub fn describe(&self) -> String {
        match self {
            ActiveRuntime::Native { library, version } => {
                format!("native ONNX Runtime {version} ({})", library.display())
            }
            ActiveRuntime::Tract => "tract (pure Rust, CPU)".into(),
        }
    }
}

/// The chosen runtime, with a warning when the choice fell back.
#[derive(Clone, Debug)]
pub struct Runtime {
    /// What runs the models.
    pub active: ActiveRuntime,
    /// Why `Auto` ended on tract, if it did.
    pub warning: Option<String>,
    environment: ort::environment::Environment,
}

static RUNTIME: OnceLock<std::result::Result<(RuntimeChoice, Runtime), String>> = OnceLock::new();

/// Where the native library would come from: `ORT_DYLIB_PATH` (which must then exist), else
/// an installed `onnxruntime` Python package (asked of `python3`); `Ok(None)` when neither.
pub fn find_native_library() -> Result<Option<PathBuf>> {
    if let Some(path) = std::env::var_os("ORT_DYLIB_PATH").filter(|p| !p.is_empty()) {
        let path = PathBuf::from(path);
        if !path.is_file() {
            return Err(Error::Invalid(format!(
                "ORT_DYLIB_PATH={} does not name a file; point it at libonnxruntime.so (pip install onnxruntime ships one under onnxruntime/capi/) or unset it to use tract",
                path.display()
            )));
        }
        return Ok(Some(path));
    }
    let output = std::process::Command::new("python3")
        .args([
            "-c",
            "import onnxruntime, os; print(os.path.dirname(onnxruntime.__file__))",
        ])
        .stderr(std::process::Stdio::null())
        .output();
    let Ok(output) = output else {
        return Ok(None);
    };
    if !output.status.success() {
        return Ok(None);
    }
    let capi = PathBuf::from(String::from_utf8_lossy(&output.stdout).trim()).join("capi");
    let mut libraries: Vec<PathBuf> = std::fs::read_dir(&capi)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| n.starts_with("libonnxruntime.so"))
                })
                .collect()
        })
        .unwrap_or_default();
    libraries.sort();
    Ok(libraries.pop())
}

fn choose(choice: RuntimeChoice) -> std::result::Result<Runtime, String> {
    let (active, warning) = match choice {
        RuntimeChoice::Tract => {
            ort::set_api(ort_tract::api());
            (ActiveRuntime::Tract, None)
        }
        RuntimeChoice::Native => {
            let library = find_native_library().map_err(|e| e.to_string())?.ok_or_else(|| {
                "no native ONNX Runtime found: set ORT_DYLIB_PATH to libonnxruntime.so, or pip install onnxruntime (roomlayout finds the library inside the package), or use --runtime tract".to_string()
            })?;
            let version = native::install(&library)?;
            (ActiveRuntime::Native { library, version }, None)
        }
        RuntimeChoice::Auto => match find_native_library() {
            Ok(Some(library)) => match native::install(&library) {
                Ok(version) => (ActiveRuntime::Native { library, version }, None),
                Err(e) => {
                    ort::set_api(ort_tract::api());
                    (
                        ActiveRuntime::Tract,
                        Some(format!(
                            "the native ONNX Runtime could not be used ({e}); running the models with tract (pure Rust, slower)"
                        )),
                    )
                }
            },
            Ok(None) => {
                ort::set_api(ort_tract::api());
                (
                    ActiveRuntime::Tract,
                    Some("no native ONNX Runtime found (set ORT_DYLIB_PATH or pip install onnxruntime); running the models with tract (pure Rust, slower)".into()),
                )
            }
            Err(e) => return Err(e.to_string()),
        },
    };
    let environment = ort::init()
        .with_name("roomlayout")
        .build()
        .map_err(|e| format!("{}: creating the environment: {e}", active.describe()))?;
    Ok(Runtime {
        active,
        warning,
        environment,
    })
}

/// The process's runtime, chosen by the first call; a later call asking for another
/// explicit runtime is an error (a process holds one).
pub fn runtime(choice: RuntimeChoice) -> Result<&'static Runtime> {
    let (first, runtime) = RUNTIME
        .get_or_init(|| choose(choice).map(|r| (choice, r)))
        .as_ref()
        .map_err(|e| Error::Invalid(e.clone()))?;
    let conflict = matches!(
        (choice, &runtime.active),
        (RuntimeChoice::Native, ActiveRuntime::Tract)
            | (RuntimeChoice::Tract, ActiveRuntime::Native { .. })
    );
    if conflict {
        return Err(Error::Invalid(format!(
            "this process already runs models with {} (chosen as {first:?}); one process holds one runtime",
            runtime.active.describe()
        )));
    }
    Ok(runtime)
}

impl Runtime {
    /// Loads the model at `path` (`what` names it in errors) on `provider`, with
    /// `intra_threads` threads per operator when given (else the runtime's default).
    pub fn load(
        &self,
        path: &Path,
        what: &str,
        provider: ExecutionProvider,
        intra_threads: Option<usize>,
    ) -> Result<Session> {
        if !path.is_file() {
            return Err(Error::format(path, format!("{what}: no such model file")));
        }
        let failed = |e: String| Error::format(path, format!("{what}: {e}"));
        let mut builder = Session::builder(&self.environment).map_err(|e| failed(e.to_string()))?;
        if let Some(threads) = intra_threads {
            builder = builder
                .with_intra_threads(threads)
                .map_err(|e| failed(format!("setting {threads} threads: {e}")))?;
        }
        if provider == ExecutionProvider::Cuda {
            if matches!(self.active, ActiveRuntime::Tract) {
                return Err(failed(
                    "the CUDA execution provider needs the native ONNX Runtime (with CUDA); tract runs on the CPU only".into(),
                ));
            }
            builder = builder
                .with_execution_providers([ort::ep::CUDA::default().build()])
                .map_err(|e| failed(format!("enabling CUDA: {e}")))?;
        }
        builder.commit_from_file(path).map_err(|e| {
            failed(format!(
                "not a model {} can load: {e}",
                self.active.describe()
            ))
        })
    }
}

/// An input or output a model must have: its name, element types and rank.
#[derive(Clone, Debug)]
pub struct Port {
    /// The name.
    pub name: String,
    /// Accepted element types.
    pub types: Vec<TensorElementType>,
    /// Number of dimensions.
    pub rank: usize,
    /// Whether the model may leave it out.
    pub optional: bool,
}

impl Port {
    /// A required float32 port.
    pub fn float(name: &str, rank: usize) -> Port {
        Port {
            name: name.into(),
            types: vec![TensorElementType::Float32],
            rank,
            optional: false,
        }
    }

    /// An optional int32/int64 port (DUSt3R's `true_shape`).
    pub fn shape(name: &str) -> Port {
        Port {
            name: name.into(),
            types: vec![TensorElementType::Int32, TensorElementType::Int64],
            rank: 2,
            optional: true,
        }
    }

    fn describe(&self) -> String {
        let types: Vec<String> = self
            .types
            .iter()
            .map(|t| format!("{t:?}").to_lowercase())
            .collect();
        format!(
            "{} ({}, rank {}{})",
            self.name,
            types.join(" or "),
            self.rank,
            if self.optional { ", optional" } else { "" }
        )
    }
}

/// A model port as found: element type and shape (−1 for a dynamic dimension).
pub type Found = (TensorElementType, Vec<i64>);

/// Checks `outlets` (a session's inputs or outputs) against `expected`: every required
/// port present, nothing unexpected, each with an accepted type and its rank. Returns the
/// ports found, by expected name. `what` and `hint` go into the error.
pub fn check_ports(
    path: &Path,
    what: &str,
    direction: &str,
    outlets: &[ort::value::Outlet],
    expected: &[Port],
    hint: &str,
) -> Result<std::collections::BTreeMap<String, Found>> {
    let listing = expected
        .iter()
        .map(Port::describe)
        .collect::<Vec<_>>()
        .join(", ");
    let fail = |problem: String| {
        Error::format(
            path,
            format!("{what}: {problem}; expected {direction}s {listing}. {hint}"),
        )
    };
    let mut found = std::collections::BTreeMap::new();
    for outlet in outlets {
        let Some(port) = expected.iter().find(|p| p.name == outlet.name()) else {
            return Err(fail(format!("unexpected {direction} `{}`", outlet.name())));
        };
        let ValueType::Tensor { ty, shape, .. } = outlet.dtype() else {
            return Err(fail(format!("{direction} `{}` is not a tensor", port.name)));
        };
        if !port.types.contains(ty) {
            return Err(fail(format!(
                "{direction} `{}` is {}",
                port.name,
                format!("{ty:?}").to_lowercase()
            )));
        }
        let dims: Vec<i64> = shape.iter().copied().collect();
        if dims.len() != port.rank {
            return Err(fail(format!(
                "{direction} `{}` has rank {} ({dims:?})",
                port.name,
                dims.len()
            )));
        }
        found.insert(port.name.clone(), (*ty, dims));
    }
    if let Some(missing) = expected
        .iter()
        .find(|p| !p.optional && !found.contains_key(&p.name))
    {
        return Err(fail(format!("no {direction} `{}`", missing.name)));
    }
    Ok(found)
}

/// Loads the pointmap network and checks its ports: its description, or why it cannot be
/// used.
pub fn check_pointmap(
    files: &crate::model::PointmapModelFiles,
    options: &crate::model::OnnxOptions,
) -> std::result::Result<String, String> {
    pointmap::OnnxPointmapNetwork::load(files, options)
        .map(|n| n.describe())
        .map_err(|e| e.to_string())
}

/// Loads the detector and checks its ports: its path, or why it cannot be used.
pub fn check_detector(
    path: &Path,
    options: &crate::model::OnnxOptions,
) -> std::result::Result<String, String> {
    detector::OnnxDetector::load(path, options)
        .map(|_| path.display().to_string())
        .map_err(|e| e.to_string())
}
