//! The oracle's error model: named components, each with its own knob, that add up to
//! what the real networks get wrong.
//!
//! Two profiles: [`NoiseProfile::Realistic`] (the default: errs like Plane-DUSt3R and
//! NonCuboid on Structured3D) and [`NoiseProfile::Easy`] (the earlier mild model, for
//! tests that need near-perfect input). The noise level scales every magnitude and
//! probability of the profile (0 = exact input); `--oracle-error NAME=VALUE` then sets one
//! component to an absolute value.

use std::collections::BTreeMap;

use crate::model::{NoiseProfile, OracleOptions};
use crate::{Error, Result};

/// Every error component of the oracle at one setting. Magnitudes are standard deviations
/// (or maxima, where said) of what the component draws; probabilities are per item.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ErrorModel {
    /// Per-pixel depth noise: each point moves along its ray by a factor 1 + N(0, σ²).
    pub depth_noise_frac: f64,
    /// Per-view smooth depth bending (a quadratic field over the image, the same in every
    /// pair that predicts the view): its largest factor at the corners, drawn in
    /// [0.5, 1.5] × this.
    pub bend_frac: f64,
    /// X^{i,i} predicted anew in each pair: a further bending field drawn per pair and
    /// view, same form, [0.5, 1.5] × this at the corners.
    pub repredict_bend_frac: f64,
    /// Boundary bleeding: depth mixed across plane boundaries over this many pixels
    /// (full mix at the boundary, fading linearly), so points fly between surfaces.
    pub bleed_px: f64,
    /// Per pair and view, the implied focal length is off by a factor 1 + N(0, σ²)
    /// (points scaled across the optical axis).
    pub focal_frac: f64,
    /// Per pair, X^{j,i} is rotated about camera i by N(0, σ²) degrees about a random axis.
    pub pair_rotation_deg: f64,
    /// Per pair, X^{j,i} is shifted by N(0, σ²) × the median depth per axis.
    pub pair_shift_frac: f64,
    /// Fraction of pixels in wild patches (blobs of 1–4 px radius whose depth is off by
    /// 15–40 %), whose confidence stays moderate (60 % of its raw value).
    pub wild_fraction: f64,
    /// Random part of the raw confidence, σ.
    pub confidence_jitter: f64,
    /// Detector: a region's mask spills over its boundary by up to this many pixels
    /// (drawn per region, half of the regions spill).
    pub mask_spill_px: f64,
    /// Detector: each boundary pixel takes its neighbour's label with this probability.
    pub boundary_flip_prob: f64,
    /// Detector: a wall region is cut in two at a random column (35–65 % of its width).
    pub split_prob: f64,
    /// Detector: two walls that touch in the image are reported as one region.
    pub merge_prob: f64,
    /// Detector: a region of at least [`small_region_px`](Self::small_region_px) is missed.
    pub miss_prob: f64,
    /// Detector: a region below [`small_region_px`](Self::small_region_px) is missed.
    pub miss_small_prob: f64,
    /// Detector: what counts as a small region, in network pixels (not scaled by the level).
    pub small_region_px: f64,
    /// Detector: per view, an invented region (a box of 5–15 % of the image, over whatever
    /// is there, with a random kind and a low score).
    pub false_region_prob: f64,
    /// Detector: a region reported with the wrong kind (wall ↔ floor or ceiling).
    pub wrong_kind_prob: f64,
    /// Detector: scores are 1 − this × U(0, 1).
    pub score_drop: f64,
    /// Box detector: each box edge moves by N(0, σ²) × the box's width (left and right
    /// edges) or height (top and bottom), as NonCuboid's boxes miss the planes' extents.
    #[serde(default)]
    pub box_corner_frac: f64,
}

/// The components by name, in the order docs/oracle.md lists them.
pub const COMPONENTS: [&str; 20] = [
    "depth_noise_frac",
    "bend_frac",
    "repredict_bend_frac",
    "bleed_px",
    "focal_frac",
    "pair_rotation_deg",
    "pair_shift_frac",
    "wild_fraction",
    "confidence_jitter",
    "mask_spill_px",
    "boundary_flip_prob",
    "split_prob",
    "merge_prob",
    "miss_prob",
    "miss_small_prob",
    "small_region_px",
    "false_region_prob",
    "wrong_kind_prob",
    "score_drop",
    "box_corner_frac",
];

impl ErrorModel {
    /// `profile`'s magnitudes at level 1.
    pub fn of_profile(profile: NoiseProfile) -> ErrorModel {
        match profile {
            NoiseProfile::Realistic => ErrorModel::REALISTIC,
            NoiseProfile::Easy => ErrorModel::EASY,
        }
    }

    /// The error model `options` give (level, profile, overrides); an invalid level or
    /// override is an error.
    pub fn for_options(options: &OracleOptions) -> Result<ErrorModel> {
        if !(options.noise.is_finite() && options.noise >= 0.0) {
            return Err(Error::Invalid(format!(
                "oracle noise level must be a finite number ≥ 0, got {}",
                options.noise
            )));
        }
        ErrorModel::of_profile(options.profile)
            .scaled(options.noise)
            .with_overrides(&options.overrides)
    }
}

impl ErrorModel {
    /// No error at all.
    pub const EXACT: ErrorModel = ErrorModel {
        depth_noise_frac: 0.0,
        bend_frac: 0.0,
        repredict_bend_frac: 0.0,
        bleed_px: 0.0,
        focal_frac: 0.0,
        pair_rotation_deg: 0.0,
        pair_shift_frac: 0.0,
        wild_fraction: 0.0,
        confidence_jitter: 0.0,
        mask_spill_px: 0.0,
        boundary_flip_prob: 0.0,
        split_prob: 0.0,
        merge_prob: 0.0,
        miss_prob: 0.0,
        miss_small_prob: 0.0,
        small_region_px: 300.0,
        false_region_prob: 0.0,
        wrong_kind_prob: 0.0,
        score_drop: 0.0,
        box_corner_frac: 0.0,
    };

    /// The earlier mild model at level 1.
    pub const EASY: ErrorModel = ErrorModel {
        depth_noise_frac: 0.01,
        pair_rotation_deg: 0.5,
        pair_shift_frac: 0.01,
        confidence_jitter: 0.15,
        boundary_flip_prob: 0.25,
        split_prob: 0.08,
        miss_prob: 0.04,
        miss_small_prob: 0.16,
        small_region_px: 300.0,
        score_drop: 0.1,
        box_corner_frac: 0.02,
        ..ErrorModel::EXACT
    };

    /// The realistic default at level 1.
    pub const REALISTIC: ErrorModel = ErrorModel {
        depth_noise_frac: 0.005,
        bend_frac: 0.03,
        repredict_bend_frac: 0.01,
        bleed_px: 3.0,
        focal_frac: 0.03,
        pair_rotation_deg: 2.0,
        pair_shift_frac: 0.02,
        wild_fraction: 0.02,
        confidence_jitter: 0.3,
        mask_spill_px: 4.0,
        boundary_flip_prob: 0.25,
        split_prob: 0.15,
        merge_prob: 0.1,
        miss_prob: 0.03,
        miss_small_prob: 0.5,
        small_region_px: 2000.0,
        false_region_prob: 0.15,
        wrong_kind_prob: 0.05,
        score_drop: 0.3,
        box_corner_frac: 0.05,
    };

    /// Every magnitude and probability times `level` (probabilities capped at 0.9; the
    /// small-region size is a threshold and stays).
    pub fn scaled(&self, level: f64) -> ErrorModel {
        let p = |x: f64| (x * level).min(0.9);
        ErrorModel {
            depth_noise_frac: self.depth_noise_frac * level,
            bend_frac: self.bend_frac * level,
            repredict_bend_frac: self.repredict_bend_frac * level,
            bleed_px: self.bleed_px * level,
            focal_frac: self.focal_frac * level,
            pair_rotation_deg: self.pair_rotation_deg * level,
            pair_shift_frac: self.pair_shift_frac * level,
            wild_fraction: p(self.wild_fraction),
            confidence_jitter: self.confidence_jitter * level,
            mask_spill_px: self.mask_spill_px * level,
            boundary_flip_prob: p(self.boundary_flip_prob),
            split_prob: p(self.split_prob),
            merge_prob: p(self.merge_prob),
            miss_prob: p(self.miss_prob),
            miss_small_prob: p(self.miss_small_prob),
            small_region_px: self.small_region_px,
            false_region_prob: p(self.false_region_prob),
            wrong_kind_prob: p(self.wrong_kind_prob),
            score_drop: (self.score_drop * level).min(0.9),
            box_corner_frac: self.box_corner_frac * level,
        }
    }

    fn field(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "depth_noise_frac" => &mut self.depth_noise_frac,
            "bend_frac" => &mut self.bend_frac,
            "repredict_bend_frac" => &mut self.repredict_bend_frac,
            "bleed_px" => &mut self.bleed_px,
            "focal_frac" => &mut self.focal_frac,
            "pair_rotation_deg" => &mut self.pair_rotation_deg,
            "pair_shift_frac" => &mut self.pair_shift_frac,
            "wild_fraction" => &mut self.wild_fraction,
            "confidence_jitter" => &mut self.confidence_jitter,
            "mask_spill_px" => &mut self.mask_spill_px,
            "boundary_flip_prob" => &mut self.boundary_flip_prob,
            "split_prob" => &mut self.split_prob,
            "merge_prob" => &mut self.merge_prob,
            "miss_prob" => &mut self.miss_prob,
            "miss_small_prob" => &mut self.miss_small_prob,
            "small_region_px" => &mut self.small_region_px,
            "false_region_prob" => &mut self.false_region_prob,
            "wrong_kind_prob" => &mut self.wrong_kind_prob,
            "score_drop" => &mut self.score_drop,
            "box_corner_frac" => &mut self.box_corner_frac,
            _ => return None,
        })
    }

    /// This model with `overrides` (component name → absolute value) applied; an unknown
    /// name, a negative or non-finite value, or a probability above 1 is an error.
    pub fn with_overrides(mut self, overrides: &BTreeMap<String, f64>) -> Result<ErrorModel> {
        for (name, &value) in overrides {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::Invalid(format!(
                    "oracle error component {name}: the value must be a finite number ≥ 0, got {value}"
                )));
            }
            if (name.ends_with("_prob") || name == "wild_fraction") && value > 1.0 {
                return Err(Error::Invalid(format!(
                    "oracle error component {name} is a probability: at most 1, got {value}"
                )));
            }
            let Some(slot) = self.field(name) else {
                return Err(Error::Invalid(format!(
                    "unknown oracle error component {name:?}; the components are {}",
                    COMPONENTS.join(", ")
                )));
            };
            *slot = value;
        }
        Ok(self)
    }
}

/// Parses `NAME=VALUE` (one `--oracle-error` argument).
pub fn parse_override(text: &str) -> Result<(String, f64)> {
    let (name, value) = text.split_once('=').ok_or_else(|| {
        Error::Invalid(format!(
            "oracle error {text:?}: expected NAME=VALUE, e.g. bend_frac=0.05"
        ))
    })?;
    let name = name.trim().to_string();
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| Error::Invalid(format!("oracle error {name}: {value:?} is not a number")))?;
    let mut check = BTreeMap::new();
    check.insert(name.clone(), value);
    ErrorModel::EXACT.with_overrides(&check)?;
    Ok((name, value))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_component_has_a_name_and_a_slot() {
        let mut model = ErrorModel::EXACT;
        for name in COMPONENTS {
            assert!(model.field(name).is_some(), "{name}");
        }
        assert!(model.field("nonsense").is_none());
    }

    #[test]
    fn scaling_and_overrides() {
        let half = ErrorModel::REALISTIC.scaled(0.5);
        assert!((half.bend_frac - 0.015).abs() < 1e-12);
        assert_eq!(half.small_region_px, 2000.0);
        assert_eq!(ErrorModel::REALISTIC.scaled(100.0).split_prob, 0.9);
        assert_eq!(ErrorModel::REALISTIC.scaled(0.0).pair_rotation_deg, 0.0);
        let (name, value) = parse_override("bleed_px=5").unwrap();
        let mut o = BTreeMap::new();
        o.insert(name, value);
        assert_eq!(ErrorModel::EASY.with_overrides(&o).unwrap().bleed_px, 5.0);
        assert!(parse_override("bleed_px").is_err());
        assert!(parse_override("bleed_px=x").is_err());
        assert!(parse_override("split_prob=2").is_err());
        assert!(parse_override("bleed_px=-1").is_err());
        let err = parse_override("bleeding=1").unwrap_err().to_string();
        assert!(err.contains("bend_frac"), "{err}");
    }
}
