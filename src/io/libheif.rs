//! HEIC/HEIF photos (iPhones' default) decoded by libheif, loaded at run time: Debian's
//! `libheif1` (any 1.x), or the library `ROOMLAYOUT_LIBHEIF` names. Nothing is linked at
//! build time, so a build with the `heic` feature runs where libheif is missing and then
//! refuses HEIC photos with what to install or how to convert them.
//!
//! libheif applies the file's own orientation (its `irot`/`imir` transforms) on decoding,
//! so the image is upright as the phone showed it; the focal length comes from the EXIF
//! block the file carries, as for a JPEG.
// The C library's functions, called as its header (libheif/heif.h) declares them.
#![allow(unsafe_code)]

use std::ffi::{CStr, c_char, c_int, c_void};
use std::path::Path;
use std::sync::OnceLock;

use super::limits;
use crate::model::FocalPrior;
use crate::{Error, Result};

/// `struct heif_error`, returned by value: `code` 0 is success.
#[repr(C)]
#[derive(Clone, Copy)]
struct HeifError {
    code: c_int,
    subcode: c_int,
    message: *const c_char,
}

/// `heif_colorspace_RGB`.
const COLORSPACE_RGB: c_int = 1;
/// `heif_chroma_interleaved_RGB`: 8 bits a channel, R G B interleaved.
const CHROMA_INTERLEAVED_RGB: c_int = 10;
/// `heif_channel_interleaved`.
const CHANNEL_INTERLEAVED: c_int = 10;

type Context = *mut c_void;
type Handle = *mut c_void;
type Image = *mut c_void;

/// The functions of libheif this reader calls.
struct Libheif {
    context_alloc: unsafe extern "C" fn() -> Context,
    context_free: unsafe extern "C" fn(Context),
    read_from_memory:
        unsafe extern "C" fn(Context, *const c_void, usize, *const c_void) -> HeifError,
    primary_handle: unsafe extern "C" fn(Context, *mut Handle) -> HeifError,
    handle_release: unsafe extern "C" fn(Handle),
    handle_width: unsafe extern "C" fn(Handle) -> c_int,
    handle_height: unsafe extern "C" fn(Handle) -> c_int,
    metadata_ids: unsafe extern "C" fn(Handle, *const c_char, *mut u32, c_int) -> c_int,
    metadata_size: unsafe extern "C" fn(Handle, u32) -> usize,
    metadata: unsafe extern "C" fn(Handle, u32, *mut c_void) -> HeifError,
    decode: unsafe extern "C" fn(Handle, *mut Image, c_int, c_int, *const c_void) -> HeifError,
    image_width: unsafe extern "C" fn(Image, c_int) -> c_int,
    image_height: unsafe extern "C" fn(Image, c_int) -> c_int,
    plane: unsafe extern "C" fn(Image, c_int, *mut c_int) -> *const u8,
    image_release: unsafe extern "C" fn(Image),
    /// Kept loaded while the function pointers above are used.
    _library: libloading::Library,
}

/// The library file names tried, in order, after `ROOMLAYOUT_LIBHEIF`.
const LIBRARY_NAMES: [&str; 5] = [
    "libheif.so.1",
    "libheif.so",
    "libheif.1.dylib",
    "libheif.dll",
    "heif.dll",
];

/// libheif, loaded once; the error says what was tried.
fn library() -> std::result::Result<&'static Libheif, String> {
    static LOADED: OnceLock<std::result::Result<Libheif, String>> = OnceLock::new();
    LOADED.get_or_init(load).as_ref().map_err(Clone::clone)
}

fn load() -> std::result::Result<Libheif, String> {
    let named = std::env::var_os("ROOMLAYOUT_LIBHEIF").filter(|p| !p.is_empty());
    let mut tried = Vec::new();
    let candidates: Vec<std::ffi::OsString> = named
        .into_iter()
        .chain(LIBRARY_NAMES.iter().map(Into::into))
        .collect();
    for name in candidates {
        // SAFETY: loading libheif runs its initialisers, which have no preconditions.
        match unsafe { libloading::Library::new(&name) } {
            Ok(library) => return bind(library).map_err(|e| format!("{}: {e}", name.display())),
            Err(e) => tried.push(format!("{} ({e})", name.display())),
        }
    }
    Err(format!("tried {}", tried.join(", ")))
}

/// Looks up every function (with the signature libheif/heif.h gives it) and initialises
/// the library's plugins where it has `heif_init` (1.13 and later).
fn bind(library: libloading::Library) -> std::result::Result<Libheif, String> {
    // SAFETY: each symbol is looked up with the type its C declaration has; the pointers
    // are used only while `library` (moved into the result) stays loaded.
    unsafe {
        macro_rules! symbol {
            ($name:literal) => {
                *library
                    .get(concat!($name, "\0").as_bytes())
                    .map_err(|e| format!("no {} ({e}); expected libheif 1.x", $name))?
            };
        }
        type Init = unsafe extern "C" fn(*const c_void) -> HeifError;
        if let Ok(init) = library.get::<Init>(b"heif_init\0") {
            check(init(std::ptr::null()), "initialising libheif")?;
        }
        Ok(Libheif {
            context_alloc: symbol!("heif_context_alloc"),
            context_free: symbol!("heif_context_free"),
            read_from_memory: symbol!("heif_context_read_from_memory_without_copy"),
            primary_handle: symbol!("heif_context_get_primary_image_handle"),
            handle_release: symbol!("heif_image_handle_release"),
            handle_width: symbol!("heif_image_handle_get_width"),
            handle_height: symbol!("heif_image_handle_get_height"),
            metadata_ids: symbol!("heif_image_handle_get_list_of_metadata_block_IDs"),
            metadata_size: symbol!("heif_image_handle_get_metadata_size"),
            metadata: symbol!("heif_image_handle_get_metadata"),
            decode: symbol!("heif_decode_image"),
            image_width: symbol!("heif_image_get_width"),
            image_height: symbol!("heif_image_get_height"),
            plane: symbol!("heif_image_get_plane_readonly"),
            image_release: symbol!("heif_image_release"),
            _library: library,
        })
    }
}

/// `Ok` for a success code, else the library's message after `doing`.
fn check(error: HeifError, doing: &str) -> std::result::Result<(), String> {
    if error.code == 0 {
        return Ok(());
    }
    let message = if error.message.is_null() {
        String::new()
    } else {
        // SAFETY: libheif's messages are NUL-terminated static strings.
        unsafe { CStr::from_ptr(error.message) }
            .to_string_lossy()
            .into_owned()
    };
    Err(format!(
        "{doing}: {message} (libheif error {}.{})",
        error.code, error.subcode
    ))
}

/// Whether libheif can be loaded here (for `models`-style reports and tests); the error
/// says what was tried.
pub fn libheif_available() -> std::result::Result<(), String> {
    library().map(|_| ())
}

/// Frees what libheif allocated, in reverse order, however decoding ends.
struct Owned<'a> {
    library: &'a Libheif,
    context: Context,
    handle: Handle,
    image: Image,
}

impl Drop for Owned<'_> {
    fn drop(&mut self) {
        // SAFETY: each pointer is null or was returned by the matching allocator and is
        // released once, here.
        unsafe {
            if !self.image.is_null() {
                (self.library.image_release)(self.image);
            }
            if !self.handle.is_null() {
                (self.library.handle_release)(self.handle);
            }
            if !self.context.is_null() {
                (self.library.context_free)(self.context);
            }
        }
    }
}

/// Decodes the HEIC/HEIF photo `bytes` (read from `path`, which errors name) to 8-bit RGB,
/// upright, with the focal length its EXIF gives (`None` without one).
pub fn decode_heic(path: &Path, bytes: &[u8]) -> Result<(image::RgbImage, Option<FocalPrior>)> {
    let library = library().map_err(|why| {
        Error::format(
            path,
            format!(
                "is a HEIC photo, and libheif could not be loaded to decode it ({why}); install \
                 it (Debian: `apt install libheif1`) or set ROOMLAYOUT_LIBHEIF to the library, \
                 or convert the photo to JPEG (`heif-convert IMG.heic IMG.jpg`)"
            ),
        )
    })?;
    let failed = |why: String| Error::format(path, format!("is not a readable HEIC photo: {why}"));
    let mut owned = Owned {
        library,
        context: std::ptr::null_mut(),
        handle: std::ptr::null_mut(),
        image: std::ptr::null_mut(),
    };
    // SAFETY: the calls follow libheif's API: a context reads `bytes` (which outlive it:
    // `owned` is dropped before this function returns), the primary image's handle comes
    // from it, the image from the handle; every size and pointer is checked before use.
    unsafe {
        owned.context = (library.context_alloc)();
        if owned.context.is_null() {
            return Err(failed("libheif could not allocate a context".into()));
        }
        check(
            (library.read_from_memory)(
                owned.context,
                bytes.as_ptr().cast(),
                bytes.len(),
                std::ptr::null(),
            ),
            "reading the file",
        )
        .map_err(failed)?;
        check(
            (library.primary_handle)(owned.context, &mut owned.handle),
            "finding its primary image",
        )
        .map_err(failed)?;
        let (width, height) = (
            (library.handle_width)(owned.handle),
            (library.handle_height)(owned.handle),
        );
        let side_ok = |s: c_int| s > 0 && s as u32 <= limits::MAX_IMAGE_SIDE_PX;
        if !side_ok(width)
            || !side_ok(height)
            || width as u64 * height as u64 * 3 > limits::MAX_IMAGE_DECODE_BYTES
        {
            return Err(failed(format!(
                "its image is {width}×{height}; expected sides of 1 to {} pixels",
                limits::MAX_IMAGE_SIDE_PX
            )));
        }
        let focal = exif_block(library, owned.handle).and_then(|raw| {
            super::exif::focal_from_exif(&raw, width as u32, height as u32)
                .ok()
                .flatten()
        });
        check(
            (library.decode)(
                owned.handle,
                &mut owned.image,
                COLORSPACE_RGB,
                CHROMA_INTERLEAVED_RGB,
                std::ptr::null(),
            ),
            "decoding its image",
        )
        .map_err(failed)?;
        let (w, h) = (
            (library.image_width)(owned.image, CHANNEL_INTERLEAVED),
            (library.image_height)(owned.image, CHANNEL_INTERLEAVED),
        );
        let mut stride: c_int = 0;
        let plane = (library.plane)(owned.image, CHANNEL_INTERLEAVED, &mut stride);
        if plane.is_null() || !side_ok(w) || !side_ok(h) || (stride as i64) < 3 * w as i64 {
            return Err(failed(format!(
                "libheif gave no 8-bit RGB image ({w}×{h}, {stride} bytes a row)"
            )));
        }
        let (w, h, stride) = (w as usize, h as usize, stride as usize);
        let mut rgb = Vec::with_capacity(w * h * 3);
        for row in 0..h {
            rgb.extend_from_slice(std::slice::from_raw_parts(plane.add(row * stride), w * 3));
        }
        let image = image::RgbImage::from_raw(w as u32, h as u32, rgb)
            .ok_or_else(|| failed("its decoded image has the wrong size".into()))?;
        Ok((image, focal))
    }
}

/// The TIFF data of the handle's first `Exif` metadata block (HEIF stores a 4-byte offset
/// to the TIFF header before it), if any.
///
/// # Safety
/// `handle` is a live image handle of `library`.
unsafe fn exif_block(library: &Libheif, handle: Handle) -> Option<Vec<u8>> {
    let mut id = 0u32;
    let filter = c"Exif";
    // SAFETY: one id is asked for, into `id`; the size is what libheif reports for it and
    // the buffer has that size.
    unsafe {
        if (library.metadata_ids)(handle, filter.as_ptr(), &mut id, 1) < 1 {
            return None;
        }
        let size = (library.metadata_size)(handle, id);
        if size < 4 || size as u64 > limits::MAX_IMAGE_DECODE_BYTES {
            return None;
        }
        let mut data = vec![0u8; size];
        check(
            (library.metadata)(handle, id, data.as_mut_ptr().cast()),
            "reading EXIF",
        )
        .ok()?;
        let offset = u32::from_be_bytes([data[0], data[1], data[2], data[3]]) as usize;
        data.get(4 + offset..).map(<[u8]>::to_vec)
    }
}
