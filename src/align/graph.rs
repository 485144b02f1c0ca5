//! Which view pairs an alignment uses.

use crate::{Error, Result};

/// Which view pairs to use (all symmetrised: both orders of each pair).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairGraph {
    /// Every ordered pair.
    Complete,
    /// Each view with the next K views (cyclically).
    SlidingWindow(usize),
    /// One reference view with every other.
    OneReference(usize),
}

impl PairGraph {
    /// Parses `complete`, `swin-K` or `oneref` / `oneref-ID`.
    pub fn parse(text: &str) -> std::result::Result<PairGraph, String> {
        if text == "complete" {
            return Ok(PairGraph::Complete);
        }
        if let Some(k) = text.strip_prefix("swin-") {
            let k: usize = k
                .parse()
                .map_err(|_| format!("`{text}`: expected swin-K with K a whole number"))?;
            if k == 0 {
                return Err(format!("`{text}`: K must be at least 1"));
            }
            return Ok(PairGraph::SlidingWindow(k));
        }
        if text == "oneref" {
            return Ok(PairGraph::OneReference(0));
        }
        if let Some(id) = text.strip_prefix("oneref-") {
            return id
                .parse()
                .map(PairGraph::OneReference)
                .map_err(|_| format!("`{text}`: expected oneref-ID with ID a view index"));
        }
        Err(format!(
            "`{text}`: expected complete, swin-K or oneref[-ID]"
        ))
    }

    /// The ordered pairs of the graph over `n` views.
    pub fn pairs(&self, n: usize) -> Result<Vec<(usize, usize)>> {
        let mut pairs = Vec::new();
        match *self {
            PairGraph::Complete => {
                for i in 0..n {
                    for j in 0..n {
                        if i != j {
                            pairs.push((i, j));
                        }
                    }
                }
            }
            PairGraph::SlidingWindow(k) => {
                for i in 0..n {
                    for step in 1..=k.min(n.saturating_sub(1)) {
                        let j = (i + step) % n;
                        for p in [(i, j), (j, i)] {
                            if !pairs.contains(&p) {
                                pairs.push(p);
                            }
                        }
                    }
                }
            }
            PairGraph::OneReference(r) => {
                if r >= n {
                    return Err(Error::Invalid(format!(
                        "oneref-{r}: there are only {n} views"
                    )));
                }
                for j in (0..n).filter(|&j| j != r) {
                    pairs.push((r, j));
                    pairs.push((j, r));
                }
            }
        }
        pairs.sort_unstable();
        Ok(pairs)
    }
}
