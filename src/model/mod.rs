//! The data that flows between the stages. Plain owned types, no behaviour beyond
//! accessors and validation, so io can read and write them and every stage can own them.

mod raster;
mod room;

pub use raster::{DepthMap, NO_PLANE, PlaneLabels};
pub use room::{
    PlaneKind, RoomGroundTruth, RoomInput, RoomPlane, Scale, View, ViewGroundTruth, ViewPlane,
};
