//! Closing the room where the views left it open, and the walls' order around it.

use glam::DVec2;

use super::{DraftWall, Thresholds};

/// Whether the 2D segments `p0–p1` and `q0–q1` cross (strictly, beyond `slack` from
/// their ends).
pub(super) fn segments_cross(p0: DVec2, p1: DVec2, q0: DVec2, q1: DVec2, slack: f64) -> bool {
    let d = p1 - p0;
    let e = q1 - q0;
    let denominator = d.perp_dot(e);
    if denominator.abs() < 1e-12 {
        return false;
    }
    let t = (q0 - p0).perp_dot(e) / denominator;
    let u = (q0 - p0).perp_dot(d) / denominator;
    let (lp, lq) = (d.length().max(1e-12), e.length().max(1e-12));
    t * lp > slack && (1.0 - t) * lp > slack && u * lq > slack && (1.0 - u) * lq > slack
}

/// Closes the room where views left it open: two open wall ends whose walls, extended
/// forward, meet without crossing another wall or a camera's line of sight to a wall it
/// saw are joined at that corner (nearest pairs first). Parallel open ends stay open,
/// since joining them would invent a wall.
pub(super) fn close_open_ends(
    walls: &mut [DraftWall],
    sight_lines: &[(DVec2, DVec2)],
    thresholds: &Thresholds,
) {
    let slack = thresholds.intersection_margin;
    let mut candidates = Vec::new();
    for a in 0..walls.len() {
        for b in a + 1..walls.len() {
            let Some(x) = walls[a].intersection(&walls[b]) else {
                continue;
            };
            // The extension needed at each wall's end towards x (only forward: beyond
            // the end, never cutting the wall short by more than the slack).
            let extension = |w: &DraftWall| -> Option<(usize, f64)> {
                let along = x.dot(w.direction);
                if along >= w.extent.1 - slack && w.corners[1].is_none() && !w.pinned[1] {
                    Some((1, along - w.extent.1))
                } else if along <= w.extent.0 + slack && w.corners[0].is_none() && !w.pinned[0] {
                    Some((0, w.extent.0 - along))
                } else {
                    None
                }
            };
            let (Some((ea, la)), Some((eb, lb))) = (extension(&walls[a]), extension(&walls[b]))
            else {
                continue;
            };
            candidates.push((la.max(0.0) + lb.max(0.0), a, ea, b, eb, x));
        }
    }
    candidates.sort_by(|p, q| p.0.total_cmp(&q.0));
    for (_, a, ea, b, eb, x) in candidates {
        if walls[a].corners[ea].is_some() || walls[b].corners[eb].is_some() {
            continue;
        }
        let blocked = [(a, ea), (b, eb)].iter().any(|&(w, e)| {
            let start = walls[w].end(e);
            walls.iter().enumerate().any(|(o, other)| {
                o != a && o != b && segments_cross(start, x, other.end(0), other.end(1), slack)
            }) || sight_lines
                .iter()
                .any(|&(c, p)| segments_cross(start, x, c, p, slack))
        });
        if blocked {
            continue;
        }
        for (w, e, other) in [(a, ea, b), (b, eb, a)] {
            walls[w].corners[e] = Some((x, other, f64::INFINITY));
            let along = x.dot(walls[w].direction);
            if e == 0 {
                walls[w].extent.0 = along;
            } else {
                walls[w].extent.1 = along;
            }
        }
    }
}

/// Walls in order around the room: follow corners; chains ordered by angle.
pub(super) fn wall_order(walls: &[DraftWall]) -> Vec<usize> {
    let centre = walls
        .iter()
        .map(|w| (w.end(0) + w.end(1)) / 2.0)
        .sum::<DVec2>()
        / walls.len().max(1) as f64;
    let mut used = vec![false; walls.len()];
    let mut chains: Vec<Vec<usize>> = Vec::new();
    // Start from walls with an open end first, so open chains are walked end to end.
    let mut starts: Vec<usize> = (0..walls.len())
        .filter(|&w| walls[w].corners.iter().any(|c| c.is_none()))
        .collect();
    starts.extend((0..walls.len()).filter(|&w| walls[w].corners.iter().all(|c| c.is_some())));
    for start in starts {
        if used[start] {
            continue;
        }
        let mut chain = vec![start];
        used[start] = true;
        let mut current = start;
        loop {
            let next = walls[current]
                .corners
                .iter()
                .flatten()
                .map(|&(_, o, _)| o)
                .find(|&o| !used[o]);
            match next {
                Some(n) => {
                    used[n] = true;
                    chain.push(n);
                    current = n;
                }
                None => break,
            }
        }
        chains.push(chain);
    }
    // Orient every chain counter-clockwise around the centre, then order chains by angle.
    let angle = |p: DVec2| (p - centre).y.atan2((p - centre).x);
    for chain in &mut chains {
        if chain.len() >= 2 {
            let (a, b) = (walls[chain[0]].end(0), walls[chain[chain.len() - 1]].end(1));
            let turn = (a - centre).perp_dot(b - centre);
            if turn < 0.0 {
                chain.reverse();
            }
        }
    }
    chains.sort_by(|a, b| {
        let mid = |c: &Vec<usize>| angle((walls[c[0]].end(0) + walls[c[0]].end(1)) / 2.0);
        mid(a).total_cmp(&mid(b))
    });
    chains.into_iter().flatten().collect()
}
