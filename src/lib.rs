//! # roomlayout
//!
//! Reconstructs a room's layout — floor, ceiling and walls as 3D planes, the lines where
//! they meet, their junctions and adjacency — from a few unposed photos, after the
//! Plane-DUSt3R pipeline (ICLR 2025).
//!
//! The core is GUI-free: [`geom`] (planes, poses, intrinsics, robust fits, Procrustes),
//! [`model`] (the data that flows between stages), [`io`] (dataset readers and writers),
//! [`synth`] (procedural rooms with exact ground truth). Conventions: camera frames use
//! OpenCV axes (x right, y down, z forward); a transform is named for what it maps
//! (`world_from_cam` takes camera coordinates to world coordinates); planes are
//! `n·x + d = 0` with `|n| = 1` and `n` pointing into the room; lengths are metres unless
//! a name says otherwise; pixel centres sit at `+0.5`.
//!
//! ```
//! use glam::DVec3;
//! use roomlayout::geom::Plane;
//!
//! // Two walls of a room, x = 2 and y = 3, normals pointing into the room (towards −x, −y),
//! // meet in the vertical corner line through (2, 3, 0).
//! let east = Plane::new(DVec3::NEG_X, 2.0)?;
//! let north = Plane::new(DVec3::NEG_Y, 3.0)?;
//! let corner = east.intersect(&north).expect("the walls are not parallel");
//! assert!((corner.point - DVec3::new(2.0, 3.0, 0.0)).length() < 1e-12);
//! assert!(east.signed_distance(DVec3::new(1.0, 1.0, 1.5)) > 0.0); // inside the room
//! # Ok::<(), roomlayout::Error>(())
//! ```

pub mod align;
#[cfg(feature = "gui")]
pub mod app;
pub mod edit;
pub mod error;
pub mod eval;
pub mod geom;
pub mod infer;
pub mod io;
pub mod layout;
pub mod model;
pub mod pipeline;
#[cfg(feature = "gui")]
pub mod render;
pub mod synth;

pub use error::{Error, Result};
