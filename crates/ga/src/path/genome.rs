//! The path chromosome of §3.2 (Figure 3.4): grid points and their adjacent configurations
//! from C^i to C^f, its eq. 3.6 objective, and the per-island scratch of its operators.

use crate::grid::{AdjacencyScratch, Node};

/// A path chromosome: grid points and their configurations, C^i first, C^f last. The
/// configurations are borrowed from the adjacency solver's cache (`'a`).
#[derive(Debug, Clone, Default)]
pub struct PathGenome<'a> {
    /// Grid point ids.
    pub cells: Vec<u32>,
    /// Configuration at each grid point.
    pub nodes: Vec<&'a Node>,
}

/// Same grid points and equal configurations. Paths mostly share their nodes (the adjacency
/// cache lends one node per solved adjacency), so a shared node is equal without reading it.
impl PartialEq for PathGenome<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.cells == other.cells
            && self
                .nodes
                .iter()
                .zip(&other.nodes)
                .all(|(&a, &b)| std::ptr::eq(a, b) || a == b)
    }
}

impl<'a> PathGenome<'a> {
    /// Number of configurations.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The configurations.
    pub fn configs(&self) -> Vec<Vec<f64>> {
        self.nodes.iter().map(|n| n.q.clone()).collect()
    }

    pub(super) fn clear(&mut self) {
        self.cells.clear();
        self.nodes.clear();
    }

    pub(super) fn push(&mut self, cell: u32, node: &'a Node) {
        self.cells.push(cell);
        self.nodes.push(node);
    }
}

/// Eq. 3.6 on the configurations' significant points (chord sums).
pub fn chord_length(g: &PathGenome) -> f64 {
    g.nodes
        .windows(2)
        .map(|w| {
            w[0].points
                .iter()
                .zip(&w[1].points)
                .map(|(a, b)| (b - a).norm())
                .sum::<f64>()
        })
        .sum()
}

/// Per-island scratch memory of the path GA (`W`: the adjacency solver's own scratch; `'a`:
/// the solver whose nodes the scratch chromosome borrows).
pub struct PathScratch<'a, W = AdjacencyScratch> {
    pub(super) adj: W,
    pub(super) nbrs: Vec<(u32, bool)>,
    pub(super) weights: Vec<f64>,
    /// `mark[c] == stamp`: grid point c is on the path being built.
    pub(super) mark: Vec<u32>,
    /// `dead[c] == stamp`: grid point c is a dead end for the current creation.
    pub(super) dead: Vec<u32>,
    /// Index + 1 of grid point c in a parent, when `pos_stamp[c] == stamp`.
    pub(super) pos: Vec<u32>,
    pub(super) pos_stamp: Vec<u32>,
    /// Times each grid point was a dead end in this island's creations: its weight in the
    /// ramification is halved each time (island-local, so deterministic).
    pub(super) dead_count: Vec<u8>,
    pub(super) stamp: u32,
    pub(super) cands: Vec<(usize, usize)>,
    pub(super) tmp: PathGenome<'a>,
    pub(super) backtracks: u64,
    /// Ramification steps taken by the creations run with this scratch (one island's).
    pub(super) create_steps: usize,
}

impl<W> PathScratch<'_, W> {
    /// Scratch memory for a grid of `n` points around the solver scratch `adj`.
    pub(crate) fn new(n: usize, adj: W) -> Self {
        PathScratch {
            adj,
            nbrs: Vec::with_capacity(26),
            weights: Vec::with_capacity(26),
            mark: vec![0; n],
            dead: vec![0; n],
            pos: vec![0; n],
            pos_stamp: vec![0; n],
            dead_count: vec![0; n],
            stamp: 0,
            cands: Vec::new(),
            tmp: PathGenome::default(),
            backtracks: 0,
            create_steps: 0,
        }
    }

    /// The adjacency solver's scratch.
    pub(crate) fn solver(&mut self) -> &mut W {
        &mut self.adj
    }

    /// Dead ends backtracked by the creations run with this scratch (§4.2.1.1).
    pub fn backtracks(&self) -> u64 {
        self.backtracks
    }

    pub(super) fn next_stamp(&mut self) -> u32 {
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.dead.iter_mut().for_each(|m| *m = 0);
            self.pos_stamp.iter_mut().for_each(|m| *m = 0);
            self.stamp = 1;
        }
        self.stamp
    }
}
