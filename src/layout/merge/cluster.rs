//! The two clustering methods over compatible segments: greedy (Algorithm 1) and
//! global (minimum cuts of the compatibility graph).

use super::*;

pub(super) fn class_order(segments: &[SegmentSteps]) -> Vec<Orientation> {
    let mut classes: Vec<Orientation> = segments.iter().map(|s| s.orientation).collect();
    classes.sort();
    classes.dedup();
    classes
}

/// Algorithm 1: per class, segments sorted by position join the nearest compatible
/// cluster that holds no segment of their view (unless the two touch: a split
/// detection); a cluster's extent is the union of its members' extents and its position
/// their length-weighted mean.
pub(super) fn greedy(check: &Compatibility) -> Vec<usize> {
    let segments = check.segments;
    let mut assignment = vec![usize::MAX; segments.len()];
    let mut next = 0;
    for class in class_order(segments) {
        let mut order: Vec<usize> = (0..segments.len())
            .filter(|&i| segments[i].orientation == class)
            .collect();
        order.sort_by(|&a, &b| {
            segments[a]
                .position
                .total_cmp(&segments[b].position)
                .then(a.cmp(&b))
        });
        struct State {
            id: usize,
            members: Vec<usize>,
            position: f64,
            length: f64,
            extent: (f64, f64),
        }
        let mut clusters: Vec<State> = Vec::new();
        for &s in &order {
            let seg = &segments[s];
            let u = seg.direction;
            let best = clusters
                .iter_mut()
                .filter(|c| {
                    c.members
                        .iter()
                        .all(|&m| check.same_view_allowed(&segments[m], seg))
                })
                .filter(|c| {
                    check.compatible(class, u, (c.position, c.extent), (seg.position, seg.extent))
                })
                .min_by(|a, b| {
                    (a.position - seg.position)
                        .abs()
                        .total_cmp(&(b.position - seg.position).abs())
                });
            match best {
                Some(c) => {
                    let w = seg.length().max(1e-9);
                    c.position = (c.position * c.length + seg.position * w) / (c.length + w);
                    c.length += w;
                    c.extent = (c.extent.0.min(seg.extent.0), c.extent.1.max(seg.extent.1));
                    c.members.push(s);
                    assignment[s] = c.id;
                }
                None => {
                    clusters.push(State {
                        id: next,
                        members: vec![s],
                        position: seg.position,
                        length: seg.length().max(1e-9),
                        extent: seg.extent,
                    });
                    assignment[s] = next;
                    next += 1;
                }
            }
        }
    }
    assignment
}

/// The global method: per class, the graph of compatible segment pairs, weighted by how
/// close and how overlapping they are; a connected part that still holds an incompatible
/// pair (two segments of one view, or a crossed gap) is split along its minimum cut,
/// recursively, until every part is consistent.
pub(super) fn global(check: &Compatibility) -> Vec<usize> {
    let (segments, thresholds) = (check.segments, check.thresholds);
    let mut assignment = vec![usize::MAX; segments.len()];
    let mut next = 0;
    for class in class_order(segments) {
        let nodes: Vec<usize> = (0..segments.len())
            .filter(|&i| segments[i].orientation == class)
            .collect();
        let n = nodes.len();
        let mut weight = vec![vec![0.0; n]; n];
        let mut conflict = vec![vec![false; n]; n];
        for a in 0..n {
            for b in a + 1..n {
                let (sa, sb) = (&segments[nodes[a]], &segments[nodes[b]]);
                let ok = check.same_view_allowed(sa, sb)
                    && check.compatible(
                        class,
                        sa.direction,
                        (sa.position, sa.extent),
                        (sb.position, sb.extent),
                    );
                if ok {
                    let closeness =
                        1.0 - (sa.position - sb.position).abs() / thresholds.merge_proximity;
                    let shorter = sa.length().min(sb.length()).max(1e-9);
                    let overlap = Compatibility::overlap(sa.extent, sb.extent).max(0.0) / shorter;
                    weight[a][b] = closeness.max(1e-3) * (1.0 + overlap);
                    weight[b][a] = weight[a][b];
                } else {
                    conflict[a][b] = true;
                    conflict[b][a] = true;
                }
            }
        }
        let mut stack: Vec<Vec<usize>> = components(&(0..n).collect::<Vec<_>>(), &weight);
        while let Some(part) = stack.pop() {
            let consistent = part.iter().all(|&a| part.iter().all(|&b| !conflict[a][b]));
            if consistent || part.len() < 2 {
                for &a in &part {
                    assignment[nodes[a]] = next;
                }
                next += 1;
                continue;
            }
            let sub: Vec<Vec<f64>> = part
                .iter()
                .map(|&a| part.iter().map(|&b| weight[a][b]).collect())
                .collect();
            let side = minimum_cut(&sub);
            let (left, right): (Vec<usize>, Vec<usize>) =
                (0..part.len()).partition(|i| side.contains(i));
            for half in [left, right] {
                let half: Vec<usize> = half.into_iter().map(|i| part[i]).collect();
                stack.extend(components(&half, &weight));
            }
        }
    }
    assignment
}
