use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Label of a pixel that belongs to no plane.
pub const NO_PLANE: u16 = u16::MAX;

/// A per-pixel depth image: z-depth along the camera's optical axis in metres, row-major,
/// `0.0` where there is no value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthMap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` depths in metres, row-major; `0.0` = no value.
    pub depth_m: Vec<f32>,
}

/// A per-pixel plane label image: an index into a view's plane list, or [`NO_PLANE`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneLabels {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` labels, row-major.
    pub labels: Vec<u16>,
}

fn check_len(what: &str, width: u32, height: u32, len: usize) -> Result<()> {
    if width as usize * height as usize != len {
        return Err(Error::Invalid(format!(
            "{what}: {width}×{height} needs {} values, found {len}",
            width as usize * height as usize
        )));
    }
    Ok(())
}

impl DepthMap {
    /// A depth map from row-major metres; fails when the length does not match.
    pub fn new(width: u32, height: u32, depth_m: Vec<f32>) -> Result<Self> {
        check_len("depth map", width, height, depth_m.len())?;
        Ok(DepthMap {
            width,
            height,
            depth_m,
        })
    }

    /// Depth in metres at `(column, row)`, `None` outside the image or where there is none.
    pub fn get(&self, column: u32, row: u32) -> Option<f32> {
        if column >= self.width || row >= self.height {
            return None;
        }
        let d = self.depth_m[row as usize * self.width as usize + column as usize];
        (d > 0.0 && d.is_finite()).then_some(d)
    }

    /// Number of pixels with a depth.
    pub fn valid_count(&self) -> usize {
        self.depth_m
            .iter()
            .filter(|d| **d > 0.0 && d.is_finite())
            .count()
    }
}

impl PlaneLabels {
    /// An all-[`NO_PLANE`] label image.
    pub fn empty(width: u32, height: u32) -> Self {
        PlaneLabels {
            width,
            height,
            labels: vec![NO_PLANE; width as usize * height as usize],
        }
    }

    /// Label images from row-major labels; fails when the length does not match.
    pub fn new(width: u32, height: u32, labels: Vec<u16>) -> Result<Self> {
        check_len("plane labels", width, height, labels.len())?;
        Ok(PlaneLabels {
            width,
            height,
            labels,
        })
    }

    /// Label at `(column, row)`, `None` outside the image or where no plane is.
    pub fn get(&self, column: u32, row: u32) -> Option<u16> {
        if column >= self.width || row >= self.height {
            return None;
        }
        let l = self.labels[row as usize * self.width as usize + column as usize];
        (l != NO_PLANE).then_some(l)
    }

    /// Pixel count of each label `0..plane_count`.
    pub fn counts(&self, plane_count: usize) -> Vec<usize> {
        let mut counts = vec![0; plane_count];
        for &l in &self.labels {
            if let Some(c) = counts.get_mut(l as usize) {
                *c += 1;
            }
        }
        counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accessors_and_sizes() {
        let d = DepthMap::new(2, 1, vec![0.0, 2.5]).unwrap();
        assert_eq!(d.get(0, 0), None);
        assert_eq!(d.get(1, 0), Some(2.5));
        assert_eq!(d.get(2, 0), None);
        assert_eq!(d.valid_count(), 1);
        assert!(DepthMap::new(2, 2, vec![1.0]).is_err());
        let l = PlaneLabels::new(3, 1, vec![0, NO_PLANE, 0]).unwrap();
        assert_eq!(l.counts(2), vec![2, 0]);
        assert_eq!(l.get(1, 0), None);
        assert!(PlaneLabels::new(1, 1, vec![]).is_err());
    }
}
