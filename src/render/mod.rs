//! (gui) The wgpu point and line renderer, its orbit camera, the colours shared by every
//! view, and offscreen rendering with no window.

pub mod callback;
pub mod camera;
pub mod gpu;
pub mod headless;
pub mod style;
