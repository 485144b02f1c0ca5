//! Loading the native ONNX Runtime library at run time and handing its C API to `ort`.
//!
//! `ort` is built with `alternative-backend` (so tract can stand in), which turns off its
//! own dynamic loading; this module does that loading instead: it opens the library, checks
//! its version, asks it for the C API table of the version `ort` was built for, and gives
//! that table to `ort::set_api`. The library stays loaded for the life of the process.
//! This is the crate's only `unsafe` code: calling into a C library cannot be checked by
//! the compiler.
#![allow(unsafe_code)]

use std::ffi::CStr;
use std::path::Path;

/// Opens `path`, checks that it is ONNX Runtime ≥ 1.`ort_sys::ORT_API_VERSION`, and
/// installs its C API in `ort`. Returns the library's version string.
pub fn install(path: &Path) -> Result<String, String> {
    // SAFETY: loading a shared library runs its initialisers; the path is the user's
    // ONNX Runtime library, whose initialisers are expected to be sound.
    let library = unsafe { libloading::Library::new(path) }
        .map_err(|e| format!("{}: cannot be loaded: {e}", path.display()))?;
    // SAFETY: `OrtGetApiBase` has this signature in every ONNX Runtime release.
    let get_api_base: libloading::Symbol<unsafe extern "C" fn() -> *const ort_sys::OrtApiBase> =
        unsafe { library.get(b"OrtGetApiBase") }.map_err(|_| {
            format!(
                "{}: is not ONNX Runtime (no `OrtGetApiBase` symbol)",
                path.display()
            )
        })?;
    // SAFETY: the function takes no arguments and returns a pointer to a static table.
    let base = unsafe { get_api_base() };
    if base.is_null() {
        return Err(format!("{}: `OrtGetApiBase` returned null", path.display()));
    }
    // SAFETY: `base` is non-null and points to the library's static `OrtApiBase`; the
    // version string it returns is a static NUL-terminated string.
    let version = unsafe { CStr::from_ptr(((*base).GetVersionString)()) }
        .to_string_lossy()
        .into_owned();
    let minor: u32 = version
        .split('.')
        .nth(1)
        .and_then(|m| m.parse().ok())
        .unwrap_or(0);
    if minor < ort_sys::ORT_API_VERSION {
        return Err(format!(
            "{}: ONNX Runtime {version} is too old; roomlayout needs 1.{} or newer (pip install onnxruntime)",
            path.display(),
            ort_sys::ORT_API_VERSION
        ));
    }
    // SAFETY: as above; `GetApi` returns null for an unsupported version, checked below.
    let api = unsafe { ((*base).GetApi)(ort_sys::ORT_API_VERSION) };
    if api.is_null() {
        return Err(format!(
            "{}: ONNX Runtime {version} does not offer API version {}",
            path.display(),
            ort_sys::ORT_API_VERSION
        ));
    }
    // SAFETY: `api` is non-null and points to the library's static API table, valid while
    // the library is loaded, which is forever (it is leaked below).
    let table = unsafe { (*api).clone() };
    std::mem::forget(library);
    if !ort::set_api(table) {
        return Err("an ONNX Runtime was already chosen in this process".into());
    }
    Ok(version)
}
