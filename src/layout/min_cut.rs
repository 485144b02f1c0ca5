//! Graph partitioning for the global wall merge: the Stoer–Wagner minimum cut of a dense
//! weight matrix and connected components.

/// Stoer–Wagner global minimum cut of a dense symmetric weight matrix: one side.
pub(super) fn minimum_cut(weights: &[Vec<f64>]) -> Vec<usize> {
    let n = weights.len();
    let mut w: Vec<Vec<f64>> = weights.to_vec();
    let mut groups: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    let mut active: Vec<usize> = (0..n).collect();
    let mut best = (f64::INFINITY, vec![0]);
    while active.len() > 1 {
        let mut added = vec![false; n];
        let mut key = vec![0.0f64; n];
        let (mut previous, mut last) = (active[0], active[0]);
        for step in 0..active.len() {
            let next = active
                .iter()
                .copied()
                .filter(|&v| !added[v])
                .max_by(|&a, &b| key[a].total_cmp(&key[b]).then(b.cmp(&a)))
                .unwrap_or(active[0]);
            added[next] = true;
            if step > 0 {
                previous = last;
            }
            last = next;
            for &v in &active {
                if !added[v] {
                    key[v] += w[next][v];
                }
            }
        }
        let cut: f64 = active
            .iter()
            .filter(|&&v| v != last)
            .map(|&v| w[last][v])
            .sum();
        if cut < best.0 {
            best = (cut, groups[last].clone());
        }
        let moved = std::mem::take(&mut groups[last]);
        groups[previous].extend(moved);
        for &v in &active {
            let add = w[last][v];
            w[previous][v] += add;
            w[v][previous] = w[previous][v];
        }
        w[previous][previous] = 0.0;
        active.retain(|&v| v != last);
    }
    best.1
}

/// Connected components of `nodes` in the graph of positive weights, each sorted.
pub(super) fn components(nodes: &[usize], weight: &[Vec<f64>]) -> Vec<Vec<usize>> {
    let mut seen = vec![false; nodes.len()];
    let mut out = Vec::new();
    for start in 0..nodes.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut component = vec![nodes[start]];
        let mut frontier = vec![start];
        while let Some(i) = frontier.pop() {
            for j in 0..nodes.len() {
                if !seen[j] && weight[nodes[i]][nodes[j]] > 0.0 {
                    seen[j] = true;
                    component.push(nodes[j]);
                    frontier.push(j);
                }
            }
        }
        component.sort_unstable();
        out.push(component);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_cut_separates_the_weak_link() {
        // Two triangles joined by one weak edge.
        let mut w = vec![vec![0.0; 6]; 6];
        for (a, b, x) in [
            (0, 1, 3.0),
            (1, 2, 3.0),
            (0, 2, 3.0),
            (3, 4, 3.0),
            (4, 5, 3.0),
            (3, 5, 3.0),
            (2, 3, 0.5),
        ] {
            w[a][b] = x;
            w[b][a] = x;
        }
        let mut side = minimum_cut(&w);
        side.sort_unstable();
        assert!(side == vec![0, 1, 2] || side == vec![3, 4, 5], "{side:?}");
    }
}
