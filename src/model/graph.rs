//! Which view pairs the pointmap network runs on and the alignment uses.

use crate::{Error, Result};

/// [`PairGraph::Auto`] uses the complete graph up to this many views.
pub const AUTO_COMPLETE_MAX_VIEWS: usize = 8;
/// [`PairGraph::Auto`] pairs each view with this many next views above
/// [`AUTO_COMPLETE_MAX_VIEWS`] when there are no photos to compare (a pairs file).
pub const AUTO_WINDOW: usize = 3;
/// [`PairGraph::Auto`] pairs each photo with this many most similar photos above
/// [`AUTO_COMPLETE_MAX_VIEWS`] ([`PairGraph::Similar`]).
pub const AUTO_NEIGHBOURS: usize = 12;
/// A photo whose best similarity to any other is below this is reported as resembling
/// none ([`GraphChoice::weak_views`]): the spanning set links it, but its pairs may share
/// nothing.
pub const WEAK_SIMILARITY: f32 = 0.1;

/// Which view pairs to use (all symmetrised: both orders of each pair). Saved in session
/// files as its text (`auto`, `complete`, `swin-3`, `oneref-0`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum PairGraph {
    /// Chosen from the view count: [`PairGraph::Complete`] up to
    /// [`AUTO_COMPLETE_MAX_VIEWS`] views, else `Similar(AUTO_NEIGHBOURS)` where there are
    /// photos to compare, and `SlidingWindow(AUTO_WINDOW)` where there are none.
    #[default]
    Auto,
    /// Every ordered pair.
    Complete,
    /// Each view with the next K views (cyclically).
    SlidingWindow(usize),
    /// One reference view with every other.
    OneReference(usize),
    /// Each photo with its K most similar photos by a global descriptor of its pixels
    /// ([`crate::infer::descriptor`]), plus the maximum spanning tree of the similarities
    /// so the graph is connected.
    Similar(usize),
}

/// A pair graph chosen for a set of photos, with what the choice found.
#[derive(Clone, Debug, PartialEq)]
pub struct GraphChoice {
    /// The graph used ([`PairGraph::Auto`] resolved).
    pub graph: PairGraph,
    /// Its ordered pairs, sorted.
    pub pairs: Vec<(usize, usize)>,
    /// Photos that resemble no other ([`WEAK_SIMILARITY`]); empty for graphs not chosen
    /// from the photos.
    pub weak_views: Vec<WeakView>,
}

/// A photo that resembles no other photo of the set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeakView {
    /// The photo.
    pub view: usize,
    /// The photo it resembles most.
    pub best_match: usize,
    /// Their similarity (centred cosine, `[-1, 1]`).
    pub similarity: f32,
}

/// One line: the graph, its pair count, and each photo that resembles no other.
impl std::fmt::Display for GraphChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pair graph {}: {} pairs, every photo linked",
            self.graph,
            self.pairs.len()
        )?;
        for weak in &self.weak_views {
            write!(f, "; {weak}")?;
        }
        Ok(())
    }
}

impl std::fmt::Display for WeakView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "photo {} resembles no other photo (closest: photo {}, similarity {:.2}); only the spanning set links it, so its pairs may share nothing",
            self.view, self.best_match, self.similarity
        )
    }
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
        // `NAME-K` with K a whole number of at least 1.
        let count = |name: &str, k: &str| -> std::result::Result<usize, String> {
            match k.parse::<usize>() {
                Ok(0) => Err(format!("`{text}`: K must be at least 1")),
                Ok(k) => Ok(k),
                Err(_) => Err(format!("`{text}`: expected {name}-K with K a whole number")),
            }
        };
        if let Some(k) = text.strip_prefix("swin-") {
            return count("swin", k).map(PairGraph::SlidingWindow);
        }
        if let Some(k) = text.strip_prefix("similar-") {
            return count("similar", k).map(PairGraph::Similar);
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
            "`{text}`: expected auto, complete, swin-K, similar-K or oneref[-ID]"
        ))
    }

    /// The graph [`PairGraph::Auto`] stands for over `n` views without photos to compare
    /// (a pairs file); any other graph itself.
    pub fn resolve(&self, n: usize) -> PairGraph {
        match *self {
            PairGraph::Auto if n <= AUTO_COMPLETE_MAX_VIEWS => PairGraph::Complete,
            PairGraph::Auto => PairGraph::SlidingWindow(AUTO_WINDOW),
            other => other,
        }
    }

    /// The graph [`PairGraph::Auto`] stands for over `n` photos that can be compared; any
    /// other graph itself.
    pub fn resolve_for_photos(&self, n: usize) -> PairGraph {
        match *self {
            PairGraph::Auto if n <= AUTO_COMPLETE_MAX_VIEWS => PairGraph::Complete,
            PairGraph::Auto => PairGraph::Similar(AUTO_NEIGHBOURS),
            other => other,
        }
    }

    /// The graph over `n` photos, checked to be connected. `similarity` holds their
    /// pairwise similarities (row-major `n × n`, from
    /// [`crate::infer::descriptor::similarities`]); only [`PairGraph::Similar`] needs it.
    pub fn choose(&self, n: usize, similarity: Option<&[f32]>) -> Result<GraphChoice> {
        let graph = self.resolve_for_photos(n);
        let (pairs, weak_views) = match (graph, similarity) {
            (PairGraph::Similar(k), Some(similarity)) => {
                if similarity.len() != n * n {
                    return Err(Error::Invalid(format!(
                        "pair graph: {} similarities for {n} photos, expected {}",
                        similarity.len(),
                        n * n
                    )));
                }
                similar_pairs(n, similarity, k)
            }
            (other, _) => (other.pairs(n)?, Vec::new()),
        };
        check_connected(n, &pairs)?;
        Ok(GraphChoice {
            graph,
            pairs,
            weak_views,
        })
    }

    /// The ordered pairs of the graph over `n` views, sorted ([`PairGraph::Auto`] as
    /// [`Self::resolve`] says). [`PairGraph::Similar`] needs photos: [`Self::choose`].
    pub fn pairs(&self, n: usize) -> Result<Vec<(usize, usize)>> {
        let mut pairs = Vec::new();
        match self.resolve(n) {
            PairGraph::Auto => {
                return Err(Error::Invalid(
                    "the automatic pair graph did not resolve to a graph".into(),
                ));
            }
            PairGraph::Similar(k) => {
                return Err(Error::Invalid(format!(
                    "similar-{k} chooses the pairs by comparing the photos, and this input has no photos; use complete, swin-K or oneref"
                )));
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
            PairGraph::Similar(k) => write!(f, "similar-{k}"),
        }
    }
}

/// Each photo with its `k` most similar photos, both orders, plus the maximum spanning
/// tree of the similarities (Kruskal), so every photo is linked; and the photos whose best
/// similarity is under [`WEAK_SIMILARITY`].
fn similar_pairs(n: usize, similarity: &[f32], k: usize) -> (Vec<(usize, usize)>, Vec<WeakView>) {
    let mut linked = std::collections::BTreeSet::new();
    let mut weak_views = Vec::new();
    for i in 0..n {
        let mut others: Vec<usize> = (0..n).filter(|&j| j != i).collect();
        others.sort_by(|&a, &b| {
            similarity[i * n + b]
                .total_cmp(&similarity[i * n + a])
                .then(a.cmp(&b))
        });
        if let Some(&best) = others.first()
            && similarity[i * n + best] < WEAK_SIMILARITY
        {
            weak_views.push(WeakView {
                view: i,
                best_match: best,
                similarity: similarity[i * n + best],
            });
        }
        for &j in others.iter().take(k) {
            linked.insert((i.min(j), i.max(j)));
        }
    }
    let mut edges: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect();
    edges.sort_by(|a, b| {
        similarity[b.0 * n + b.1]
            .total_cmp(&similarity[a.0 * n + a.1])
            .then(a.cmp(b))
    });
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for (i, j) in edges {
        let (a, b) = (root(&mut parent, i), root(&mut parent, j));
        if a != b {
            parent[a] = b;
            linked.insert((i, j));
        }
    }
    let mut pairs: Vec<(usize, usize)> = linked
        .into_iter()
        .flat_map(|(i, j)| [(i, j), (j, i)])
        .collect();
    pairs.sort_unstable();
    (pairs, weak_views)
}

/// Checks that the pairs link all `n` views, before the network runs on them: an error
/// names the views that no chain of pairs links to view 0.
pub fn check_connected(n: usize, pairs: &[(usize, usize)]) -> Result<()> {
    let mut neighbours = vec![Vec::new(); n];
    for &(i, j) in pairs {
        if i >= n || j >= n {
            return Err(Error::Invalid(format!(
                "pair graph: pair ({i}, {j}) names a view beyond the {n} views"
            )));
        }
        neighbours[i].push(j);
        neighbours[j].push(i);
    }
    let mut reached = vec![false; n];
    let mut stack = vec![0];
    if n > 0 {
        reached[0] = true;
    }
    while let Some(v) = stack.pop() {
        for &u in &neighbours[v] {
            if !reached[u] {
                reached[u] = true;
                stack.push(u);
            }
        }
    }
    let missing: Vec<String> = (0..n)
        .filter(|&v| !reached[v])
        .map(|v| v.to_string())
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    Err(Error::Invalid(format!(
        "the pair graph links {} of {n} views: view(s) {} share no chain of pairs with view 0, so they could not be placed; choose a graph that links every view",
        n - missing.len(),
        missing.join(", ")
    )))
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

/// `count` frames of a clip of `n` (in time order), picked by photo similarity
/// (`similarity`: `n × n`, row-major, as [`crate::infer::descriptor::similarities`] gives):
/// the first frame, then each frame whose similarity to the last one picked falls below a
/// threshold, the threshold chosen so that `count` are picked. Where the camera pauses
/// nothing new is picked; where it moves fast frames come closer together. All frames
/// when `count ≥ n`; ascending.
pub fn keyframes(similarity: &[f32], n: usize, count: usize) -> Result<Vec<usize>> {
    if similarity.len() != n * n {
        return Err(Error::Invalid(format!(
            "{} similarities for {n} frames; expected {}",
            similarity.len(),
            n * n
        )));
    }
    if count >= n {
        return Ok((0..n).collect());
    }
    if count <= 1 {
        return Ok(vec![0]);
    }
    let picked_below = |threshold: f32| {
        let mut picked = vec![0];
        for frame in 1..n {
            if let Some(&last) = picked.last()
                && similarity[last * n + frame] < threshold
            {
                picked.push(frame);
            }
        }
        picked
    };
    // Similarities lie in [-1, 1]: below -1.01 only the first frame is picked, below 1.01
    // every frame. Bisect for the lowest threshold that picks at least `count`.
    let (mut low, mut high) = (-1.01f32, 1.01f32);
    for _ in 0..48 {
        let middle = 0.5 * (low + high);
        if picked_below(middle).len() < count {
            low = middle;
        } else {
            high = middle;
        }
    }
    let mut picked = picked_below(high);
    // Equal similarities can make the count jump past `count`: the frames most like the
    // frame picked before them go first (never the first frame).
    while picked.len() > count {
        let most_alike = (1..picked.len())
            .max_by(|&a, &b| {
                let alike = |k: usize| similarity[picked[k - 1] * n + picked[k]];
                alike(a).total_cmp(&alike(b))
            })
            .unwrap_or(1);
        picked.remove(most_alike);
    }
    Ok(picked)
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

    /// Similarities of photos on a ring: neighbours along it are alike, others not.
    fn ring_similarity(n: usize) -> Vec<f32> {
        let mut s = vec![0f32; n * n];
        for i in 0..n {
            for j in 0..n {
                let d = (i as isize - j as isize).unsigned_abs();
                let d = d.min(n - d);
                s[i * n + j] = 1.0 / (1.0 + d as f32);
            }
        }
        s
    }

    #[test]
    fn similar_pairs_each_photo_with_its_nearest_and_stay_connected() {
        let n = 12;
        let choice = PairGraph::Auto
            .choose(n, Some(&ring_similarity(n)))
            .unwrap();
        assert_eq!(choice.graph, PairGraph::Similar(AUTO_NEIGHBOURS));
        // On a ring the K most similar are the K/2 on each side: a sliding window of K/2.
        assert_eq!(
            choice.pairs,
            PairGraph::SlidingWindow(AUTO_NEIGHBOURS / 2)
                .pairs(n)
                .unwrap()
        );
        assert!(choice.weak_views.is_empty());
        // Two groups that resemble nothing across: the spanning set still joins them.
        let mut two = vec![0f32; n * n];
        for i in 0..n {
            for j in 0..n {
                two[i * n + j] = if (i < 6) == (j < 6) { 0.9 } else { -0.5 };
            }
        }
        two[3 * n + 8] = -0.2;
        two[8 * n + 3] = -0.2;
        let choice = PairGraph::Similar(2).choose(n, Some(&two)).unwrap();
        assert!(choice.pairs.contains(&(3, 8)) && choice.pairs.contains(&(8, 3)));
        check_connected(n, &choice.pairs).unwrap();
        // Up to the limit, auto stays complete even with photos.
        let small = PairGraph::Auto
            .choose(5, Some(&ring_similarity(5)))
            .unwrap();
        assert_eq!(small.pairs, PairGraph::Complete.pairs(5).unwrap());
    }

    #[test]
    fn a_photo_like_no_other_is_reported_and_still_linked() {
        let n = 9;
        let mut s = ring_similarity(n);
        for j in 0..n {
            if j != 4 {
                s[4 * n + j] = -0.3;
                s[j * n + 4] = -0.3;
            }
        }
        s[4 * n + 7] = 0.05;
        s[7 * n + 4] = 0.05;
        let choice = PairGraph::Similar(3).choose(n, Some(&s)).unwrap();
        assert_eq!(
            choice.weak_views,
            vec![WeakView {
                view: 4,
                best_match: 7,
                similarity: 0.05
            }]
        );
        assert!(
            choice.weak_views[0]
                .to_string()
                .contains("photo 4 resembles no other")
        );
        assert!(choice.pairs.iter().any(|&(i, _)| i == 4));
    }

    #[test]
    fn a_graph_that_leaves_views_out_is_refused_before_the_network() {
        let error = check_connected(5, &[(0, 1), (1, 0), (2, 3), (3, 2)]).unwrap_err();
        assert!(
            error
                .to_string()
                .contains("links 2 of 5 views: view(s) 2, 3, 4"),
            "{error}"
        );
        assert!(check_connected(3, &[(0, 5)]).is_err());
        let bad = PairGraph::Similar(2).pairs(10).unwrap_err();
        assert!(bad.to_string().contains("has no photos"), "{bad}");
        assert!(PairGraph::Similar(2).choose(3, Some(&[1.0; 4])).is_err());
        assert!(PairGraph::Similar(2).choose(3, None).is_err());
        assert_eq!(PairGraph::parse("similar-5"), Ok(PairGraph::Similar(5)));
        assert!(PairGraph::parse("similar-0").is_err());
    }

    #[test]
    fn text_round_trips_through_serde() {
        for graph in [
            PairGraph::Auto,
            PairGraph::Complete,
            PairGraph::SlidingWindow(3),
            PairGraph::OneReference(2),
            PairGraph::Similar(4),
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

    #[test]
    fn keyframes_skip_a_pause_and_follow_the_motion() {
        // 10 frames standing still at 0, then 10 moving one step each (1..=10); frames are
        // as alike as they are close.
        let positions: Vec<f32> = (0..20)
            .map(|i| if i < 10 { 0.0 } else { (i - 9) as f32 })
            .collect();
        let n = positions.len();
        let similarity: Vec<f32> = (0..n * n)
            .map(|k| 1.0 - (positions[k / n] - positions[k % n]).abs() / 10.0)
            .collect();
        let picked = keyframes(&similarity, n, 4).unwrap();
        assert_eq!(picked.len(), 4);
        assert_eq!(picked[0], 0);
        // Nothing from the pause but its first frame; the rest spread over the motion.
        assert!(picked[1..].iter().all(|&f| f >= 10), "{picked:?}");
        let steps: Vec<usize> = picked.windows(2).skip(1).map(|w| w[1] - w[0]).collect();
        assert!(steps.iter().all(|&s| (2..=4).contains(&s)), "{picked:?}");
        assert_eq!(
            keyframes(&similarity, n, 30).unwrap(),
            (0..n).collect::<Vec<_>>()
        );
        assert_eq!(keyframes(&similarity, n, 1).unwrap(), vec![0]);
        assert!(keyframes(&similarity[1..], n, 4).is_err());
        // All frames alike: the count is still met.
        let same = vec![1.0f32; 36];
        assert_eq!(keyframes(&same, 6, 3).unwrap().len(), 3);
    }
}
