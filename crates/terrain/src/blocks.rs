//! The polyline's geometry prepared for contact queries: vertices closer in x than
//! [`MERGE_WIDTH`] merged into vertical faces, and a tree of height ranges over runs of
//! segments, so that a wheel's query visits the segments near the wheel rather than every
//! segment under it.
//!
//! The segments of a polyline are grouped in leaves of [`LEAF`] consecutive segments, and the
//! leaves in a binary tree; each node keeps the lowest and highest z of its segments' vertices.
//! With the x range of a node (its first and last vertex: x is sorted), that is a box that
//! holds all of the node's segments, and a lower bound on their distance from a wheel's
//! centre. A query walks the segments in order and skips a node whose bound is beyond what
//! could matter (see `contact::linear`).
//!
//! Building is linear in the number of vertices; the tree takes about an eighth of the
//! vertices' memory.

/// Vertices whose x differ by less than this from the first of a run are one vertical face,
/// m: the contact's touching tolerance ([`crate::TOUCH_TOLERANCE`], equal by a test; not
/// imported, so that the profile does not depend on the contact that queries it), so no
/// distance moves by more than the contact resolves (stairs of 10,000 steps with a run of
/// 1e-12 m had every step under each wheel).
pub(crate) const MERGE_WIDTH: f64 = 1e-9;

/// Segments per leaf of the tree.
pub(crate) const LEAF: usize = 16;

/// `points` (x non-decreasing) with every run of vertices spanning less than [`MERGE_WIDTH`]
/// in x replaced by a vertical face at the run's first x (at its last x for the final run of a
/// `bounded` polyline, which keeps the domain): its first height, then its lowest and highest
/// in the order they come, then its last, so that the face covers every height of the run.
pub(crate) fn merge_narrow(points: Vec<[f64; 2]>, bounded: bool) -> Vec<[f64; 2]> {
    let narrow = points
        .windows(2)
        .any(|w| w[1][0] != w[0][0] && w[1][0] - w[0][0] < MERGE_WIDTH);
    if !narrow {
        return points;
    }
    let n = points.len();
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && points[j + 1][0] - points[i][0] < MERGE_WIDTH {
            j += 1;
        }
        let run = &points[i..=j];
        let x = if bounded && j + 1 == n {
            run[run.len() - 1][0]
        } else {
            run[0][0]
        };
        let (mut low, mut high) = (0, 0);
        for (k, p) in run.iter().enumerate() {
            if p[1] < run[low][1] {
                low = k;
            }
            if p[1] > run[high][1] {
                high = k;
            }
        }
        let (a, b) = (low.min(high), low.max(high));
        for k in [0, a, b, run.len() - 1] {
            let z = run[k][1];
            if out.last().is_none_or(|q| q[0] != x || q[1] != z) {
                out.push([x, z]);
            }
        }
        i = j + 1;
    }
    out
}

/// The tree of height ranges over a polyline's segments (segment `k` joins vertices `k` and
/// `k + 1`).
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Blocks {
    /// `levels[0]` has one `[z_min, z_max]` per leaf; each next level one per pair of nodes of
    /// the level below; the last level has one node.
    levels: Vec<Vec<[f64; 2]>>,
    /// Number of segments.
    segments: usize,
}

/// The box that holds a run of segments: x from `x[0]` to `x[1]`, z from `z[0]` to `z[1]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    /// The x range.
    pub x: [f64; 2],
    /// The z range.
    pub z: [f64; 2],
}

impl Blocks {
    /// The tree over the segments of the polyline whose vertices have heights `zs`.
    pub fn new(zs: &[f64]) -> Blocks {
        let segments = zs.len().saturating_sub(1);
        if segments == 0 {
            return Blocks::default();
        }
        let mut leaves = Vec::with_capacity(segments.div_ceil(LEAF));
        for first in (0..segments).step_by(LEAF) {
            let last_vertex = (first + LEAF).min(segments);
            let range = zs[first..=last_vertex]
                .iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], &z| {
                    [lo.min(z), hi.max(z)]
                });
            leaves.push(range);
        }
        let mut levels = vec![leaves];
        while let Some(below) = levels.last().filter(|l| l.len() > 1) {
            let above = below
                .chunks(2)
                .map(|pair| {
                    pair.iter()
                        .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], r| {
                            [lo.min(r[0]), hi.max(r[1])]
                        })
                })
                .collect();
            levels.push(above);
        }
        Blocks { levels, segments }
    }

    /// Calls `visitor.segment(k)` for every segment `k` of `[first, end)` in order, except
    /// those of the nodes for which `visitor.skip(node)` is true, where it calls
    /// `visitor.skipped()` once instead. `skip` sees the nodes from the largest down, only
    /// those that overlap `[first, end)`, with their full segment range; `xs` are the
    /// polyline's vertex x.
    pub fn visit(&self, xs: &[f64], (first, end): (usize, usize), visitor: &mut impl Visitor) {
        let end = end.min(self.segments);
        if first >= end {
            return;
        }
        let top = self.levels.len() - 1;
        self.visit_node(xs, (top, 0), (first, end), visitor);
    }

    fn visit_node(
        &self,
        xs: &[f64],
        (level, index): (usize, usize),
        (first, end): (usize, usize),
        visitor: &mut impl Visitor,
    ) {
        let width = LEAF << level;
        let (a, b) = (index * width, ((index + 1) * width).min(self.segments));
        if b <= first || a >= end {
            return;
        }
        let Some(&z) = self.levels[level].get(index) else {
            return;
        };
        let node = Node {
            x: [xs[a], xs[b]],
            z,
        };
        if visitor.skip(&node) {
            visitor.skipped();
            return;
        }
        if level == 0 {
            (a.max(first)..b.min(end)).for_each(|k| visitor.segment(k));
            return;
        }
        for child in [2 * index, 2 * index + 1] {
            self.visit_node(xs, (level - 1, child), (first, end), visitor);
        }
    }
}

/// What [`Blocks::visit`] calls.
pub(crate) trait Visitor {
    /// Whether to skip the segments of `node`.
    fn skip(&mut self, node: &Node) -> bool;
    /// Segment `k`, in order.
    fn segment(&mut self, k: usize);
    /// A run of segments was skipped.
    fn skipped(&mut self);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrow_runs_merge_at_the_contacts_touching_tolerance() {
        assert_eq!(MERGE_WIDTH, crate::contact::TOUCH_TOLERANCE);
    }

    #[test]
    fn narrow_runs_become_one_face_covering_their_heights() {
        // Stairs with a run of 1e-12: one face from the lowest to the highest step.
        let mut points = Vec::new();
        for k in 0..1000 {
            let x = 0.5 + k as f64 * 1e-12;
            points.push([x, k as f64 * 0.1]);
            points.push([x, (k + 1) as f64 * 0.1]);
        }
        assert_eq!(merge_narrow(points, false), vec![[0.5, 0.0], [0.5, 100.0]]);
        // A spike narrower than the width keeps its top; wide vertices are untouched.
        let spike = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0 + 1e-12, 5.0],
            [1.0 + 2e-12, 0.0],
            [2.0, 0.0],
        ];
        assert_eq!(
            merge_narrow(spike, false),
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 5.0], [1.0, 0.0], [2.0, 0.0]]
        );
        let wide = vec![[0.0, 0.0], [0.0, 1.0], [1e-6, 1.0]];
        assert_eq!(merge_narrow(wide.clone(), true), wide);
        // The last run of a bounded profile keeps the end of the domain.
        let end = vec![[0.0, 0.0], [1.0, 0.0], [1.0 + 1e-12, 1.0]];
        assert_eq!(
            merge_narrow(end, true),
            vec![[0.0, 0.0], [1.0 + 1e-12, 0.0], [1.0 + 1e-12, 1.0]]
        );
    }

    #[test]
    fn the_tree_visits_every_segment_in_order_and_skips_whole_nodes() {
        /// Records the segments; skips the nodes whose x starts at `beyond` or later.
        struct Record {
            beyond: f64,
            seen: Vec<usize>,
            runs: usize,
        }
        impl Visitor for Record {
            fn skip(&mut self, node: &Node) -> bool {
                assert!(node.x[0] < node.x[1]);
                assert!(node.z[0] >= 0.0 && node.z[1] <= 6.0);
                node.x[0] >= self.beyond
            }
            fn segment(&mut self, k: usize) {
                self.seen.push(k);
            }
            fn skipped(&mut self) {
                self.runs += 1;
            }
        }
        let n = 1000;
        let xs: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let zs: Vec<f64> = (0..n).map(|i| (i % 7) as f64).collect();
        let blocks = Blocks::new(&zs);
        let mut all = Record {
            beyond: f64::INFINITY,
            seen: Vec::new(),
            runs: 0,
        };
        blocks.visit(&xs, (3, 900), &mut all);
        assert_eq!(all.seen, (3..900).collect::<Vec<_>>());
        assert_eq!(all.runs, 0);
        // Skipping the nodes that hold only x from 500 on leaves a prefix of whole leaves.
        let mut prefix = Record {
            beyond: 500.0,
            seen: Vec::new(),
            runs: 0,
        };
        blocks.visit(&xs, (0, n - 1), &mut prefix);
        assert_eq!(prefix.seen, (0..512).collect::<Vec<_>>());
        assert!(
            (1..=10).contains(&prefix.runs),
            "{} skipped runs",
            prefix.runs
        );
        assert_eq!(Blocks::new(&[1.0]), Blocks::default());
    }
}
