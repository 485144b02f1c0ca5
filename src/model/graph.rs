//! Which view pairs the pointmap network runs on and the alignment uses.

use crate::{Error, Result};

/// [`PairGraph::Auto`] uses the complete graph up to this many views.
pub const AUTO_COMPLETE_MAX_VIEWS: usize = 8;
/// [`PairGraph::Auto`] pairs each view with this many next views above
/// [`AUTO_COMPLETE_MAX_VIEWS`].
pub const AUTO_WINDOW: usize = 3;

/// Which view pairs to use (all symmetrised: both orders of each pair). Saved in session
/// files as its text (`auto`, `complete`, `swin-3`, `oneref-0`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum PairGraph {
    /// Chosen from the view count: [`PairGraph::Complete`] up to
    /// [`AUTO_COMPLETE_MAX_VIEWS`] views, else `SlidingWindow(AUTO_WINDOW)`.
    #[default]
    Auto,
    /// Every ordered pair.
    Complete,
    /// Each view with the next K views (cyclically).
    SlidingWindow(usize),
    /// One reference view with every other.
    OneReference(usize),
}

impl PairGraph {
    /// Parses `auto`, `complete`, `swin-K` or `oneref` / `oneref-ID`.
    pub fn parse(text: &str) -> std::result::Result<PairGraph, String> {
        if text == "auto" {
            return Ok(PairGraph::Auto);
        }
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
            "`{text}`: expected auto, complete, swin-K or oneref[-ID]"
        ))
    }

    /// The graph [`PairGraph::Auto`] stands for over `n` views; any other graph itself.
    pub fn resolve(&self, n: usize) -> PairGraph {
        match *self {
            PairGraph::Auto if n <= AUTO_COMPLETE_MAX_VIEWS => PairGraph::Complete,
            PairGraph::Auto => PairGraph::SlidingWindow(AUTO_WINDOW),
            other => other,
        }
    }

    /// The ordered pairs of the graph over `n` views, sorted.
    pub fn pairs(&self, n: usize) -> Result<Vec<(usize, usize)>> {
        let mut pairs = Vec::new();
        match self.resolve(n) {
            PairGraph::Auto => {
                return Err(Error::Invalid(
                    "the automatic pair graph did not resolve to a graph".into(),
                ));
            }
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

impl std::fmt::Display for PairGraph {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PairGraph::Auto => write!(f, "auto"),
            PairGraph::Complete => write!(f, "complete"),
            PairGraph::SlidingWindow(k) => write!(f, "swin-{k}"),
            PairGraph::OneReference(r) => write!(f, "oneref-{r}"),
        }
    }
}

impl From<PairGraph> for String {
    fn from(graph: PairGraph) -> String {
        graph.to_string()
    }
}

impl TryFrom<String> for PairGraph {
    type Error = String;
    fn try_from(text: String) -> std::result::Result<PairGraph, String> {
        PairGraph::parse(&text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_is_complete_up_to_the_limit_then_a_window() {
        let n = AUTO_COMPLETE_MAX_VIEWS;
        assert_eq!(
            PairGraph::Auto.pairs(n).unwrap(),
            PairGraph::Complete.pairs(n).unwrap()
        );
        assert_eq!(
            PairGraph::Auto.resolve(n + 1),
            PairGraph::SlidingWindow(AUTO_WINDOW)
        );
        assert_eq!(
            PairGraph::Auto.pairs(20).unwrap().len(),
            20 * AUTO_WINDOW * 2,
            "each view with its next {AUTO_WINDOW}, both orders"
        );
    }

    #[test]
    fn text_round_trips_through_serde() {
        for graph in [
            PairGraph::Auto,
            PairGraph::Complete,
            PairGraph::SlidingWindow(3),
            PairGraph::OneReference(2),
        ] {
            let json = serde_json::to_string(&graph).unwrap();
            assert_eq!(json, format!("\"{graph}\""));
            assert_eq!(serde_json::from_str::<PairGraph>(&json).unwrap(), graph);
        }
        let bad = serde_json::from_str::<PairGraph>("\"ring\"").unwrap_err();
        assert!(bad.to_string().contains("expected auto, complete"), "{bad}");
    }

    #[test]
    fn run_options_keep_the_graph_and_older_sessions_get_auto() {
        let options = crate::model::RunOptions {
            pairs: PairGraph::SlidingWindow(2),
            ..Default::default()
        };
        let json = serde_json::to_value(&options).unwrap();
        assert_eq!(json["pairs"], "swin-2");
        let back: crate::model::RunOptions = serde_json::from_value(json.clone()).unwrap();
        assert_eq!(back.pairs, PairGraph::SlidingWindow(2));
        let mut older = json;
        older.as_object_mut().unwrap().remove("pairs");
        let back: crate::model::RunOptions = serde_json::from_value(older).unwrap();
        assert_eq!(back.pairs, PairGraph::Auto);
    }
}
