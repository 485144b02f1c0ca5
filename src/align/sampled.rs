//! What the global alignment keeps of each pair: its two pointmaps on a sample grid
//! ([`SampledPair`]), so the alignment's memory grows with the pairs used at a fraction
//! of their full size, and [`PairStore`], which takes pairs one at a time as the network
//! gives them, samples each at once, and keeps at full resolution only as many as a
//! memory budget allows (for the focal estimates and the fused full-resolution pointmaps).
//!
//! Resident memory per pair: 2 sides × ⌈W/s⌉ × ⌈H/s⌉ samples × 16 bytes (a point as three
//! `f32` and a confidence), s the sample stride: 295 KB at 512 × 288 and s = 4, 74 KB at
//! s = 8. A pair kept at full resolution costs 2 × W × H × 16 bytes (4.7 MB at 512 × 288).

use crate::model::{PairPrediction, Pointmap};
use crate::{Error, Result};

/// Sampled pointmaps held per alignment round at most (both sides of every pair): above
/// it the sample stride grows (×2 each step) from [`super::global::AlignOptions::sample_stride`].
/// 20 photos' complete graph at 512 × 288 and stride 4 is 7.0 M; 10 photos' is 1.7 M.
pub const MAX_SAMPLES_PER_ROUND: usize = 2_500_000;

/// Bytes of full-resolution pairs a [`PairStore`] keeps at most; above it, each view keeps
/// only its most confident led pairs (at least one).
pub const FULL_RESOLUTION_BUDGET_BYTES: usize = 1 << 30;

/// One side of a pair on its view's sample grid.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledSide {
    /// The predicted point (pair frame) at each sample.
    pub points: Vec<[f32; 3]>,
    /// Its confidence, 0 where the pixel is not confident ([`Pointmap::is_valid`]).
    pub confidence: Vec<f32>,
}

/// One ordered pair on the sample grids of its views.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledPair {
    /// The first view (the pair's frame is its camera).
    pub first: usize,
    /// The second view.
    pub second: usize,
    /// The first and the second view's pointmap, sampled.
    pub sides: [SampledSide; 2],
    /// Mean confidence of each full-resolution pointmap (all pixels).
    pub mean_confidence: [f64; 2],
}

/// Every pair of an alignment, sampled, with the views' sizes.
#[derive(Clone, Debug)]
pub struct SampledPairs {
    /// Number of views.
    pub view_count: usize,
    /// Each view's pointmap size (width, height), pixels.
    pub sizes: Vec<(u32, u32)>,
    /// Pixel stride of the sample grid, in both directions.
    pub stride: usize,
    /// The pairs, in the order of the pair list.
    pub pairs: Vec<SampledPair>,
}

/// The sample grid of a `width × height` view at `stride`: row-major pixel indices.
pub fn sample_grid(width: u32, height: u32, stride: usize) -> Vec<usize> {
    let stride = stride.max(1);
    (0..height as usize)
        .step_by(stride)
        .flat_map(|y| {
            (0..width as usize)
                .step_by(stride)
                .map(move |x| y * width as usize + x)
        })
        .collect()
}

/// The stride, from `base` doubling, at which `pair_count` pairs of `width × height`
/// pointmaps hold at most [`MAX_SAMPLES_PER_ROUND`] samples (both sides).
pub fn stride_for(pair_count: usize, width: u32, height: u32, base: usize) -> usize {
    let mut stride = base.max(1);
    while stride < 64 {
        let per_side = (width as usize).div_ceil(stride) * (height as usize).div_ceil(stride);
        if 2 * pair_count * per_side <= MAX_SAMPLES_PER_ROUND {
            break;
        }
        stride *= 2;
    }
    stride
}

fn mean_confidence(map: &Pointmap) -> f64 {
    map.confidence.iter().map(|c| *c as f64).sum::<f64>() / map.len().max(1) as f64
}

fn sample_side(map: &Pointmap, grid: &[usize]) -> SampledSide {
    SampledSide {
        points: grid.iter().map(|&i| map.points[i]).collect(),
        confidence: grid
            .iter()
            .map(|&i| {
                if map.is_valid(i) {
                    map.confidence[i]
                } else {
                    0.0
                }
            })
            .collect(),
    }
}

/// `pair` on the sample grids of its views at `stride`.
pub fn sample_pair(pair: &PairPrediction, stride: usize) -> SampledPair {
    let grid = |m: &Pointmap| sample_grid(m.width, m.height, stride);
    SampledPair {
        first: pair.first,
        second: pair.second,
        sides: [
            sample_side(&pair.points_first, &grid(&pair.points_first)),
            sample_side(&pair.points_second, &grid(&pair.points_second)),
        ],
        mean_confidence: [
            mean_confidence(&pair.points_first),
            mean_confidence(&pair.points_second),
        ],
    }
}

/// Takes the pairs of an alignment one at a time (in any order, from any thread through a
/// lock), samples each and keeps at full resolution those the budget allows.
#[derive(Debug)]
pub struct PairStore {
    view_count: usize,
    pair_count: usize,
    base_stride: usize,
    stride: Option<usize>,
    sizes: Vec<Option<(u32, u32)>>,
    sampled: Vec<Option<SampledPair>>,
    full: Vec<Option<PairPrediction>>,
    /// Full-resolution led pairs each view may keep; `None`: all.
    keep_per_view: Option<usize>,
    /// Per view, the (mean confidence, pair) of the led pairs it keeps.
    kept_led: Vec<Vec<(f64, usize)>>,
}

/// A [`PairStore`]'s contents once every pair is in.
#[derive(Debug)]
pub struct StoredPairs {
    /// Every pair, sampled.
    pub sampled: SampledPairs,
    /// The pairs kept at full resolution, in the order of the pair list.
    pub full: Vec<PairPrediction>,
    /// Each kept pair's index in the pair list (and in `sampled.pairs`).
    pub full_index: Vec<usize>,
}

impl PairStore {
    /// A store for `pair_count` pairs of `view_count` views whose pointmaps are
    /// `width × height` (the stride and what is kept at full resolution follow from
    /// these), sampled from `base_stride` up.
    pub fn new(
        view_count: usize,
        pair_count: usize,
        size: (u32, u32),
        base_stride: usize,
    ) -> PairStore {
        Self::with_budget(
            view_count,
            pair_count,
            size,
            base_stride,
            FULL_RESOLUTION_BUDGET_BYTES,
        )
    }

    /// [`Self::new`] with `budget_bytes` of full-resolution pairs instead of
    /// [`FULL_RESOLUTION_BUDGET_BYTES`].
    pub fn with_budget(
        view_count: usize,
        pair_count: usize,
        (width, height): (u32, u32),
        base_stride: usize,
        budget_bytes: usize,
    ) -> PairStore {
        let pair_bytes = 2 * width as usize * height as usize * 16;
        let keep_per_view = (pair_count * pair_bytes > budget_bytes)
            .then(|| (budget_bytes / (view_count.max(1) * pair_bytes.max(1))).max(1));
        PairStore {
            view_count,
            pair_count,
            base_stride,
            stride: None,
            sizes: vec![None; view_count],
            sampled: vec![None; pair_count],
            full: vec![None; pair_count],
            keep_per_view,
            kept_led: vec![Vec::new(); view_count],
        }
    }

    /// How many led pairs each view keeps at full resolution (`None`: every pair).
    pub fn keep_per_view(&self) -> Option<usize> {
        self.keep_per_view
    }

    /// Takes pair `index` of the list: checks it (views in range and not equal, one size
    /// per view, finite values, a confident pixel on each side), samples it and keeps it
    /// at full resolution if the budget allows.
    pub fn add(&mut self, index: usize, pair: PairPrediction) -> Result<()> {
        let first = pair.first;
        let what = format!("pair {index} ({first}, {})", pair.second);
        if index >= self.pair_count {
            return Err(Error::Invalid(format!(
                "{what}: the pair list has {} pairs",
                self.pair_count
            )));
        }
        if self.sampled[index].is_some() {
            return Err(Error::Invalid(format!("{what}: given twice")));
        }
        super::check_pair(index, &pair, &mut self.sizes)?;
        let stride = *self.stride.get_or_insert_with(|| {
            stride_for(
                self.pair_count,
                pair.points_first.width,
                pair.points_first.height,
                self.base_stride,
            )
        });
        let sampled = sample_pair(&pair, stride);
        let score = sampled.mean_confidence[0];
        self.sampled[index] = Some(sampled);
        let Some(keep) = self.keep_per_view else {
            self.full[index] = Some(pair);
            return Ok(());
        };
        let kept = &mut self.kept_led[first];
        if kept.len() < keep {
            kept.push((score, index));
            self.full[index] = Some(pair);
        } else if let Some(worst) = (0..kept.len()).min_by(|&a, &b| kept[a].0.total_cmp(&kept[b].0))
            && kept[worst].0 < score
        {
            self.full[kept[worst].1] = None;
            kept[worst] = (score, index);
            self.full[index] = Some(pair);
        }
        Ok(())
    }

    /// The contents, once every pair of the list is in (an error names the first missing
    /// pair and the first view in none).
    pub fn into_stored(self) -> Result<StoredPairs> {
        if let Some(missing) = self.sampled.iter().position(Option::is_none) {
            return Err(Error::Invalid(format!(
                "pair {missing} of {} was never given",
                self.pair_count
            )));
        }
        let sizes = self
            .sizes
            .into_iter()
            .enumerate()
            .map(|(view, s)| s.ok_or_else(|| Error::Invalid(format!("view {view} is in no pair"))))
            .collect::<Result<Vec<_>>>()?;
        let (full_index, full) = self
            .full
            .into_iter()
            .enumerate()
            .filter_map(|(e, p)| p.map(|p| (e, p)))
            .unzip();
        Ok(StoredPairs {
            sampled: SampledPairs {
                view_count: self.view_count,
                sizes,
                stride: self.stride.unwrap_or(self.base_stride.max(1)),
                pairs: self.sampled.into_iter().flatten().collect(),
            },
            full,
            full_index,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(first: usize, second: usize, confidence: f32) -> PairPrediction {
        let map = |z: f32| {
            Pointmap::new(
                8,
                4,
                (0..32).map(|i| [i as f32, 1.0, z]).collect(),
                vec![confidence; 32],
            )
            .unwrap()
        };
        PairPrediction {
            first,
            second,
            points_first: map(2.0),
            points_second: map(3.0),
        }
    }

    #[test]
    fn samples_are_the_grid_pixels_and_unconfident_ones_weigh_nothing() {
        assert_eq!(sample_grid(8, 4, 4), vec![0, 4]);
        assert_eq!(sample_grid(8, 5, 4), vec![0, 4, 32, 36]);
        let mut p = pair(0, 1, 5.0);
        p.points_first.confidence[4] = 2.0;
        let s = sample_pair(&p, 4);
        assert_eq!(s.sides[0].points, vec![[0.0, 1.0, 2.0], [4.0, 1.0, 2.0]]);
        assert_eq!(s.sides[0].confidence, vec![5.0, 0.0]);
        assert_eq!(s.sides[1].confidence, vec![5.0, 5.0]);
        assert!((s.mean_confidence[0] - (31.0 * 5.0 + 2.0) / 32.0).abs() < 1e-9);
    }

    #[test]
    fn the_stride_grows_with_the_pairs() {
        assert_eq!(stride_for(90, 512, 288, 4), 4, "10 photos, complete");
        assert_eq!(stride_for(380, 512, 288, 4), 8, "20 photos, complete");
        assert_eq!(stride_for(1600, 512, 288, 4), 16);
    }

    #[test]
    fn over_budget_each_view_keeps_its_most_confident_led_pairs() {
        // 8×4 pairs are 1 KiB each: no budget is exceeded, everything is kept.
        let mut store = PairStore::new(3, 4, (8, 4), 4);
        assert_eq!(store.keep_per_view(), None);
        for (e, (i, j)) in [(0, 1), (1, 0), (1, 2), (2, 1)].into_iter().enumerate() {
            store.add(e, pair(i, j, 4.0 + e as f32)).unwrap();
        }
        let stored = store.into_stored().unwrap();
        assert_eq!(stored.full.len(), 4);
        assert_eq!(stored.sampled.sizes, vec![(8, 4); 3]);
        // Forced to one led pair per view: view 1 keeps the more confident of (1,0), (1,2).
        let mut store = PairStore::with_budget(3, 4, (8, 4), 4, 1024);
        assert_eq!(store.keep_per_view(), Some(1));
        for (e, (i, j)) in [(0, 1), (1, 0), (1, 2), (2, 1)].into_iter().enumerate() {
            store.add(e, pair(i, j, 4.0 + e as f32)).unwrap();
        }
        assert_eq!(store.into_stored().unwrap().full_index, vec![0, 2, 3]);
    }

    #[test]
    fn bad_and_missing_pairs_are_named() {
        let mut store = PairStore::new(2, 2, (8, 4), 4);
        assert!(
            store
                .add(0, pair(0, 0, 5.0))
                .unwrap_err()
                .to_string()
                .contains("with itself")
        );
        assert!(
            store
                .add(0, pair(0, 3, 5.0))
                .unwrap_err()
                .to_string()
                .contains("view 3 does not exist")
        );
        let mut unconfident = pair(0, 1, 5.0);
        unconfident.points_second.confidence = vec![1.0; 32];
        assert!(
            store
                .add(0, unconfident)
                .unwrap_err()
                .to_string()
                .contains("second pointmap has no pixel")
        );
        store.add(0, pair(0, 1, 5.0)).unwrap();
        assert!(
            store
                .add(0, pair(0, 1, 5.0))
                .unwrap_err()
                .to_string()
                .contains("given twice")
        );
        let missing = store.into_stored().unwrap_err();
        assert!(
            missing.to_string().contains("pair 1 of 2 was never given"),
            "{missing}"
        );
    }
}
