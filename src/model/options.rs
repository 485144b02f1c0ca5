//! How to run: the settings of a run, saved in session files and read by the pipeline,
//! the app and the command line.

use std::collections::BTreeMap;

use super::{MergeMethod, OnnxModels, PairGraph};

/// Where the cameras come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseSource {
    /// The dataset's cameras (the paper's "GT pose" ablation).
    GroundTruth,
    /// Global alignment of the pair pointmaps.
    Align,
    /// The cameras another tool gave with the photos ([`View::known_camera`](super::View::known_camera):
    /// `run --poses colmap:DIR`), every view's; the pair pointmaps are fused with them.
    Known,
}

/// Where the plane regions (f1) come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DetectorSource {
    /// The backend's detector as NonCuboid gives it: boxes with a class and a score,
    /// turned into regions on each view's pointmap ([`regions_from_boxes`](crate::infer::reference)).
    /// The oracle emits boxes from the ground truth with NonCuboid-like errors; the ONNX
    /// backend runs its detector model (or finds planes in the pointmaps without one).
    Boxes,
    /// The oracle's masks: the dataset's labels with mask errors, as regions (the name
    /// `oracle` is what sessions written before the box detector hold).
    #[serde(rename = "oracle")]
    OracleMasks,
    /// Regions found in each view's own pointmap ([`planes_from_pointmap`](crate::infer::planes_from_pointmap)).
    PlanesFromPointmap,
}

/// Which networks make f1 and f2 from photos.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Backend {
    /// Ground truth made to look like network output (needs a room with ground truth).
    #[default]
    Oracle,
    /// The real networks as ONNX models (feature `onnx`).
    Onnx(OnnxModels),
}

/// How to run (saved in session files).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct RunOptions {
    /// The f1/f2 backend for photos.
    pub backend: Backend,
    /// The oracle's settings.
    pub oracle: OracleOptions,
    /// Where the plane regions come from.
    pub detector: DetectorSource,
    /// Where the cameras come from.
    pub poses: PoseSource,
    /// Which view pairs the pointmap network runs on (and the alignment uses).
    pub pairs: PairGraph,
    /// Wall clustering method.
    pub merge: MergeMethod,
    /// Adam iterations of the alignment's refinement in DUSt3R's parametrisation
    /// ([`AlignOptions::refine_iterations`](crate::align::global::AlignOptions::refine_iterations); 0 skips it).
    pub refine_iterations: usize,
    /// Pointmaps on the cameras' rays ([`AlignOptions::points_on_rays`](crate::align::global::AlignOptions::points_on_rays)).
    pub points_on_rays: bool,
    /// The focal lengths in the photos' EXIF as the alignment's priors (`run --focal
    /// exif`). Off by default: on the realistic oracle of both generators even the true
    /// focal length as a prior lost planes (docs/pipeline.md, "Focal priors"); the EXIF
    /// value is still reported beside the estimate.
    pub exif_focal: bool,
    /// Regions from the detector's boxes, and also the planes the pointmap shows where no
    /// box is ([`regions_from_boxes`](crate::infer::reference)): walls a detector missed.
    /// Off by default: it recovered walls on both generators but cost the 20 synth rooms
    /// precision at other oracle seeds (docs/evaluation.md, "Both generators").
    pub unboxed_planes: bool,
    /// `eval`: the room's annotated doors and windows put in each layout's walls (as
    /// opening edits, [`crate::eval::openings::annotated_opening_edits`]) before it is
    /// scored, so that the openings' path from an annotation to a scored layout is
    /// measured. Off: a run's layouts have no openings.
    #[serde(default)]
    pub openings_from_annotation: bool,
    /// `eval`: every opening the views' sensor depth suggests
    /// ([`crate::edit::suggest_openings`]) accepted into each layout before it is scored,
    /// so that the suggestions' precision and recall are measured.
    #[serde(default)]
    pub openings_from_depth: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            backend: Backend::Oracle,
            oracle: OracleOptions::default(),
            detector: DetectorSource::Boxes,
            poses: PoseSource::Align,
            pairs: PairGraph::Auto,
            merge: MergeMethod::Greedy,
            refine_iterations: 0,
            points_on_rays: false,
            exif_focal: false,
            unboxed_planes: false,
            openings_from_annotation: false,
            openings_from_depth: false,
        }
    }
}

/// Settings of the oracle.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct OracleOptions {
    /// Noise level: every magnitude and probability of the profile times this (0 = exact
    /// input, 1 = the profile as documented).
    pub noise: f64,
    /// Which error magnitudes the level scales. Sessions written before profiles existed
    /// were made with the easy one.
    #[serde(default = "NoiseProfile::before_profiles")]
    pub profile: NoiseProfile,
    /// Components set to an absolute value after scaling (name → value; see
    /// [`COMPONENTS`](crate::infer::oracle::errors::COMPONENTS)).
    pub overrides: BTreeMap<String, f64>,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for OracleOptions {
    fn default() -> Self {
        OracleOptions {
            noise: 1.0,
            profile: NoiseProfile::Realistic,
            overrides: BTreeMap::new(),
            seed: 0,
        }
    }
}

impl OracleOptions {
    /// Exact input (no error at all).
    pub fn exact(seed: u64) -> Self {
        OracleOptions {
            noise: 0.0,
            seed,
            ..OracleOptions::default()
        }
    }

    /// `profile` at `level`.
    pub fn with(profile: NoiseProfile, level: f64, seed: u64) -> Self {
        OracleOptions {
            noise: level,
            profile,
            seed,
            ..OracleOptions::default()
        }
    }

    /// A short description: `realistic ×1`, `easy ×0.5`, `exact`, with overrides.
    pub fn describe(&self) -> String {
        let mut text = if self.noise == 0.0 && self.overrides.is_empty() {
            "exact".to_string()
        } else {
            let profile = match self.profile {
                NoiseProfile::Realistic => "realistic",
                NoiseProfile::Easy => "easy",
            };
            format!("{profile} ×{}", self.noise)
        };
        for (name, value) in &self.overrides {
            text.push_str(&format!(", {name}={value}"));
        }
        text
    }
}

/// Which set of error magnitudes the oracle starts from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseProfile {
    /// Errs like the real networks (bending, bleeding, per-pair re-prediction, focal and
    /// rigid errors of degrees, confident wild pixels; NonCuboid-like detections).
    #[default]
    Realistic,
    /// The earlier mild model: 1 % independent depth noise, 0.5° per pair, exact planes.
    Easy,
}

impl NoiseProfile {
    /// The profile a session written before profiles existed was made with.
    pub fn before_profiles() -> NoiseProfile {
        NoiseProfile::Easy
    }
}
