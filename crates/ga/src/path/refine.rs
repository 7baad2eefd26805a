//! Off-grid refinement of a verified path: shortcuts between its configurations, then the
//! joint-space relaxation of [`super::relax`]; every change passes the conservative motion
//! check and is kept only if the measured d_s (eq. 3.6) decreases.

use super::relax;
use crate::control::RunControl;
use crate::grid::{Adjacency, AdjacencyScratch};
use crate::problem::PlanningProblem;
use crate::result::{path_lengths, METRIC_RESOLUTION};
use pumaga_core::validity::{ValidityChecker, ValidityData};

/// A conservative check of joint-linear motions, with per-thread scratch memory: what the
/// refinement needs from the grid's adjacency or from the search checks.
pub trait MotionChecker: Sync {
    /// Per-thread scratch memory.
    type Scratch: Send;
    /// The problem whose motions are checked.
    fn problem(&self) -> &PlanningProblem;
    /// Fresh scratch memory.
    fn scratch(&self) -> Self::Scratch;
    /// Whether the joint-linear motion from `a` to `b` is certified free.
    fn motion_free(&self, ws: &mut Self::Scratch, a: &[f64], b: &[f64]) -> bool;
}

impl MotionChecker for Adjacency<'_> {
    type Scratch = AdjacencyScratch;
    fn problem(&self) -> &PlanningProblem {
        Adjacency::problem(self)
    }
    fn scratch(&self) -> AdjacencyScratch {
        Adjacency::scratch(self)
    }
    fn motion_free(&self, ws: &mut AdjacencyScratch, a: &[f64], b: &[f64]) -> bool {
        Adjacency::motion_free(self, ws, a, b)
    }
}

/// The search checks ([`ValidityChecker::motion_valid`]: clear by its margin, accepted by
/// `motion_is_free` too) of a problem.
pub struct SearchChecks<'a> {
    pub problem: &'a PlanningProblem,
    pub checker: &'a ValidityChecker,
}

impl MotionChecker for SearchChecks<'_> {
    type Scratch = ValidityData;
    fn problem(&self) -> &PlanningProblem {
        self.problem
    }
    fn scratch(&self) -> ValidityData {
        ValidityData::new(self.checker)
    }
    fn motion_free(&self, ws: &mut ValidityData, a: &[f64], b: &[f64]) -> bool {
        self.checker.motion_valid(ws, a, b)
    }
}

/// Off-grid refinement of a verified configuration sequence: shortcuts (replace a chain of up
/// to 8 motions by the direct joint-linear motion when that is shorter, measured on the
/// resampled path) and then a relaxation of the densified path (sweeps alternating
/// finite-difference descent steps on eq. 3.6 and smoothing steps toward the joint-space
/// midpoint of the neighbours). Every change is accepted only if the motions stay free
/// (conservative check); the relaxed path is kept only if its measured d_s is smaller.
///
/// `control`'s cancel flag and deadline stop the refinement (keeping what it has, every
/// accepted change verified): checked before every shortcut and after every relaxation sweep.
pub fn refine_path<M: MotionChecker>(
    adj: &M,
    configs: &mut Vec<Vec<f64>>,
    sweeps: usize,
    control: &RunControl,
) {
    let problem = adj.problem();
    let model = &problem.model;
    let mut ws = adj.scratch();
    let len = |c: &[Vec<f64>]| path_lengths(model, c, METRIC_RESOLUTION).0;
    let stop = || control.should_stop();
    // Shortcuts.
    let mut i = 0;
    while i + 2 < configs.len() && !stop() {
        let mut best_j = None;
        let max_j = (i + 8).min(configs.len() - 1);
        for j in (i + 2..=max_j).rev() {
            let chain = len(&configs[i..=j]);
            let direct = len(&[configs[i].clone(), configs[j].clone()]);
            if direct < chain - 1e-9 && adj.motion_free(&mut ws, &configs[i], &configs[j]) {
                best_j = Some(j);
                break;
            }
        }
        if let Some(j) = best_j {
            configs.drain(i + 1..j);
        }
        i += 1;
    }
    if stop() || sweeps == 0 {
        return;
    }
    let before = len(configs);
    let mut relaxed = configs.clone();
    relax::relax(adj, &mut relaxed, sweeps, &stop);
    if len(&relaxed) < before {
        *configs = relaxed;
    }
}
