//! Parent selection: roulette wheel on scaled fitness of a minimised objective, or tournament.

use super::params::{GaParams, Scaling, Selection};
use super::GaRng;
use rand::Rng;

/// Maps NaN to `+∞` (infeasible) and `−∞` to `−f64::MAX`, so that objectives are totally
/// ordered and scaling cannot overflow.
#[inline]
pub(crate) fn sanitize(f: f64) -> f64 {
    if f.is_nan() {
        f64::INFINITY
    } else if f == f64::NEG_INFINITY {
        -f64::MAX
    } else {
        f
    }
}

/// Parent selector of one population (GAlib's `GASelectionScheme`). [`Selector::update`] is
/// called once per generation with the objectives of the population sorted best first; then
/// [`Selector::select`] draws indices into that population.
#[derive(Debug, Clone)]
pub struct Selector {
    selection: Selection,
    scaling: Scaling,
    pressure: f64,
    tournament_size: usize,
    objectives: Vec<f64>,
    cumulative: Vec<f64>,
    last_positive: usize,
}

impl Selector {
    /// A selector with the scheme, scaling, pressure and tournament size of `params`.
    pub fn new(params: &GaParams) -> Self {
        Selector {
            selection: params.selection,
            scaling: params.scaling,
            pressure: params.selection_pressure,
            tournament_size: params.tournament_size.max(1),
            objectives: Vec::new(),
            cumulative: Vec::new(),
            last_positive: 0,
        }
    }

    /// Number of individuals the selector draws from.
    pub fn len(&self) -> usize {
        self.objectives.len()
    }

    /// True when there is nothing to select.
    pub fn is_empty(&self) -> bool {
        self.objectives.is_empty()
    }

    /// Recomputes the wheel for a population whose objectives (minimised, `+∞` = infeasible)
    /// are given best first. Allocates nothing once the buffers have grown to the population.
    pub fn update(&mut self, objectives: impl IntoIterator<Item = f64>) {
        self.objectives.clear();
        self.objectives.extend(objectives.into_iter().map(sanitize));
        self.cumulative.clear();
        if self.selection != Selection::Roulette {
            return;
        }
        let c = self.pressure;
        let (mut best, mut worst, mut feasible) = (f64::INFINITY, f64::NEG_INFINITY, 0usize);
        for &f in &self.objectives {
            if f.is_finite() {
                best = best.min(f);
                worst = worst.max(f);
                feasible += 1;
            }
        }
        let mut total = 0.0;
        let mut rank = 0usize;
        self.last_positive = 0;
        for (i, &f) in self.objectives.iter().enumerate() {
            let w = if feasible == 0 {
                1.0
            } else if !f.is_finite() {
                0.0
            } else {
                let t = match self.scaling {
                    // Halved differences cannot overflow even for objectives near ±f64::MAX.
                    Scaling::Linear if worst > best => {
                        (0.5 * worst - 0.5 * f) / (0.5 * worst - 0.5 * best)
                    }
                    Scaling::Rank if feasible > 1 => {
                        (feasible - 1 - rank) as f64 / (feasible - 1) as f64
                    }
                    _ => 0.0,
                };
                rank += 1;
                1.0 + (c - 1.0) * t
            };
            if w > 0.0 {
                self.last_positive = i;
            }
            total += w;
            self.cumulative.push(total);
        }
    }

    /// Probability that [`Selector::select`] returns index `i` (for the tournament, assuming
    /// the objectives are sorted best first and distinct).
    pub fn probability(&self, i: usize) -> f64 {
        let n = self.objectives.len();
        if i >= n {
            return 0.0;
        }
        match self.selection {
            Selection::Roulette => {
                let total = self.cumulative[n - 1];
                let prev = if i == 0 { 0.0 } else { self.cumulative[i - 1] };
                (self.cumulative[i] - prev) / total
            }
            Selection::Tournament => {
                let k = self.tournament_size as i32;
                let nf = n as f64;
                let a = (n - i) as f64 / nf;
                let b = (n - i - 1) as f64 / nf;
                a.powi(k) - b.powi(k)
            }
        }
    }

    /// Draws one index. Panics only if the selector is empty (the engine never calls it so).
    pub fn select(&self, rng: &mut GaRng) -> usize {
        let n = self.objectives.len();
        match self.selection {
            Selection::Roulette => {
                let total = self.cumulative[n - 1];
                let u = rng.random::<f64>() * total;
                let i = self.cumulative.partition_point(|&c| c <= u);
                i.min(self.last_positive)
            }
            Selection::Tournament => {
                let mut winner = rng.random_range(0..n);
                for _ in 1..self.tournament_size {
                    let j = rng.random_range(0..n);
                    let (fj, fw) = (self.objectives[j], self.objectives[winner]);
                    if fj < fw || (fj == fw && j < winner) {
                        winner = j;
                    }
                }
                winner
            }
        }
    }
}
