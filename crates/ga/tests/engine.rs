//! Tests of the robot-agnostic GA engine with toy problems.

use proptest::prelude::*;
use pumaga_core::Error;
use pumaga_ga::engine::{
    run, GaParams, GaProblem, GaResult, GaRng, IslandGa, IslandModel, Offspring, Scaling,
    Selection, Selector, SteadyState, Termination,
};
use rand::{Rng, SeedableRng};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::fmt::Debug;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

// ---------------------------------------------------------------- allocation counter
struct Counting;
thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        System.realloc(ptr, layout, new_size)
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;
fn allocations() -> u64 {
    ALLOCS.with(|c| c.get())
}

// ---------------------------------------------------------------- toy problems

/// Minimise Σ x² over [-5, 5]^D (optimum 0 at the origin). Real-coded: blend crossover,
/// multi-scale single-gene mutation. Operators allocate nothing (they overwrite the kid
/// buffers in place).
struct Sphere {
    dim: usize,
}

impl GaProblem for Sphere {
    type Genome = Vec<f64>;
    type Scratch = ();
    fn scratch(&self) {}
    fn create(&self, _: &mut (), rng: &mut GaRng) -> Option<Vec<f64>> {
        Some((0..self.dim).map(|_| rng.random_range(-5.0..5.0)).collect())
    }
    fn evaluate(&self, _: &mut (), g: &Vec<f64>) -> f64 {
        g.iter().map(|x| x * x).sum()
    }
    fn crossover(
        &self,
        _: &mut (),
        mom: &Vec<f64>,
        dad: &Vec<f64>,
        k1: &mut Vec<f64>,
        k2: &mut Vec<f64>,
        rng: &mut GaRng,
    ) -> Offspring {
        k1.clear();
        k2.clear();
        for (a, b) in mom.iter().zip(dad) {
            let u: f64 = rng.random_range(-0.25..1.25);
            k1.push(a + u * (b - a));
            k2.push(b + u * (a - b));
        }
        Offspring::Two
    }
    fn mutate(&self, _: &mut (), g: &mut Vec<f64>, rng: &mut GaRng) -> bool {
        let i = rng.random_range(0..g.len());
        let scale = 10f64.powi(-rng.random_range(0..7));
        g[i] += scale * rng.random_range(-1.0..1.0);
        true
    }
}

/// Genomes tagged with the island that created them (the workspace knows its island because
/// workspaces are created in island order). Objective = value; operators copy only.
struct Tagged {
    next_island: AtomicUsize,
}

impl GaProblem for Tagged {
    type Genome = (usize, f64);
    type Scratch = usize;
    fn scratch(&self) -> usize {
        self.next_island.fetch_add(1, Ordering::SeqCst)
    }
    fn create(&self, ws: &mut usize, rng: &mut GaRng) -> Option<(usize, f64)> {
        Some((*ws, rng.random_range(0.0..100.0)))
    }
    fn evaluate(&self, _: &mut usize, g: &(usize, f64)) -> f64 {
        g.1
    }
    fn crossover(
        &self,
        _: &mut usize,
        _: &(usize, f64),
        _: &(usize, f64),
        _: &mut (usize, f64),
        _: &mut (usize, f64),
        _: &mut GaRng,
    ) -> Offspring {
        Offspring::None
    }
    fn mutate(&self, _: &mut usize, _: &mut (usize, f64), _: &mut GaRng) -> bool {
        false
    }
}

/// Integers 0..40, objective = value; `same` is equality. Crossover = midpoint (one child),
/// mutation = ±1..3 clamped.
struct Discrete;

impl GaProblem for Discrete {
    type Genome = u32;
    type Scratch = ();
    fn scratch(&self) {}
    fn create(&self, _: &mut (), rng: &mut GaRng) -> Option<u32> {
        Some(rng.random_range(0..40))
    }
    fn evaluate(&self, _: &mut (), g: &u32) -> f64 {
        *g as f64
    }
    fn crossover(
        &self,
        _: &mut (),
        a: &u32,
        b: &u32,
        k1: &mut u32,
        _: &mut u32,
        _: &mut GaRng,
    ) -> Offspring {
        *k1 = (a + b) / 2;
        Offspring::One
    }
    fn mutate(&self, _: &mut (), g: &mut u32, rng: &mut GaRng) -> bool {
        let d: i64 = rng.random_range(-3..=3);
        let new = (*g as i64 + d).clamp(0, 39) as u32;
        let changed = new != *g;
        *g = new;
        changed
    }
    fn same(&self, a: &u32, b: &u32) -> bool {
        a == b
    }
}

/// Every individual has the same objective: nothing can ever improve.
struct Flat;

impl GaProblem for Flat {
    type Genome = f64;
    type Scratch = ();
    fn scratch(&self) {}
    fn create(&self, _: &mut (), rng: &mut GaRng) -> Option<f64> {
        Some(rng.random())
    }
    fn evaluate(&self, _: &mut (), _: &f64) -> f64 {
        1.0
    }
    fn crossover(
        &self,
        _: &mut (),
        a: &f64,
        b: &f64,
        k1: &mut f64,
        k2: &mut f64,
        _: &mut GaRng,
    ) -> Offspring {
        *k1 = *b;
        *k2 = *a;
        Offspring::Two
    }
    fn mutate(&self, _: &mut (), g: &mut f64, rng: &mut GaRng) -> bool {
        *g = rng.random();
        true
    }
}

/// `create` succeeds with probability `p_create`; half of the created genomes are infeasible.
struct Flaky {
    p_create: f64,
}

impl GaProblem for Flaky {
    type Genome = f64;
    type Scratch = ();
    fn scratch(&self) {}
    fn create(&self, _: &mut (), rng: &mut GaRng) -> Option<f64> {
        if rng.random_bool(self.p_create) {
            Some(rng.random_range(-1.0..1.0))
        } else {
            None
        }
    }
    fn evaluate(&self, _: &mut (), g: &f64) -> f64 {
        if *g < 0.0 {
            f64::INFINITY
        } else {
            *g
        }
    }
    fn crossover(
        &self,
        _: &mut (),
        a: &f64,
        b: &f64,
        k1: &mut f64,
        _: &mut f64,
        _: &mut GaRng,
    ) -> Offspring {
        *k1 = 0.5 * (a + b);
        Offspring::One
    }
    fn mutate(&self, _: &mut (), g: &mut f64, rng: &mut GaRng) -> bool {
        *g += rng.random_range(-0.1..0.1);
        true
    }
}

fn sphere_params() -> GaParams {
    GaParams {
        population_size: 30,
        islands: 4,
        replacement: 6,
        crossover_probability: 0.9,
        mutation_probability: 0.3,
        migration_count: 3,
        max_generations: 60,
        ..GaParams::default()
    }
}

/// Variable-length genome: a path of 8-connected cells on a 10 × 10 grid from (0, 0) to
/// (8, 2) around a wall at x = 4, y ∈ 0..=6. Objective = Euclidean length; a path with a
/// broken step or a blocked cell is infeasible. Creation is a biased random walk that may
/// fail; crossover swaps tails at a common cell (none: cancelled); mutation shortcuts a loop
/// or moves one cell.
struct GridPath;

type Cell2 = (i32, i32);
const GOAL: Cell2 = (8, 2);

fn blocked(c: Cell2) -> bool {
    !(0..10).contains(&c.0) || !(0..10).contains(&c.1) || (c.0 == 4 && c.1 <= 6)
}
fn cheb(a: Cell2, b: Cell2) -> i32 {
    (a.0 - b.0).abs().max((a.1 - b.1).abs())
}

impl GaProblem for GridPath {
    type Genome = Vec<Cell2>;
    type Scratch = ();
    fn scratch(&self) {}
    fn create(&self, _: &mut (), rng: &mut GaRng) -> Option<Vec<Cell2>> {
        let mut p = vec![(0, 0)];
        for _ in 0..300 {
            let c = *p.last().unwrap();
            if c == GOAL {
                return Some(p);
            }
            let greedy = ((GOAL.0 - c.0).signum(), (GOAL.1 - c.1).signum());
            let step = if rng.random_bool(0.5) {
                greedy
            } else {
                (rng.random_range(-1..=1), rng.random_range(-1..=1))
            };
            let n = (c.0 + step.0, c.1 + step.1);
            if n != c && !blocked(n) {
                p.push(n);
            }
        }
        None
    }
    fn evaluate(&self, _: &mut (), g: &Vec<Cell2>) -> f64 {
        if g.first() != Some(&(0, 0)) || g.last() != Some(&GOAL) || g.iter().any(|&c| blocked(c)) {
            return f64::INFINITY;
        }
        let mut len = 0.0;
        for w in g.windows(2) {
            if cheb(w[0], w[1]) != 1 {
                return f64::INFINITY;
            }
            len += (((w[1].0 - w[0].0).pow(2) + (w[1].1 - w[0].1).pow(2)) as f64).sqrt();
        }
        len
    }
    fn crossover(
        &self,
        _: &mut (),
        mom: &Vec<Cell2>,
        dad: &Vec<Cell2>,
        k1: &mut Vec<Cell2>,
        k2: &mut Vec<Cell2>,
        rng: &mut GaRng,
    ) -> Offspring {
        // A random common interior cell (the "intersection configurations" of §3.2.1).
        let start = rng.random_range(1..mom.len().max(2));
        for off in 0..mom.len() {
            let i = 1 + (start - 1 + off) % (mom.len() - 1).max(1);
            if i >= mom.len() - 1 {
                continue;
            }
            if let Some(j) = dad[1..dad.len() - 1].iter().position(|&c| c == mom[i]) {
                let j = j + 1;
                k1.clear();
                k1.extend_from_slice(&mom[..i]);
                k1.extend_from_slice(&dad[j..]);
                k2.clear();
                k2.extend_from_slice(&dad[..j]);
                k2.extend_from_slice(&mom[i..]);
                return Offspring::Two;
            }
        }
        Offspring::None
    }
    fn mutate(&self, _: &mut (), g: &mut Vec<Cell2>, rng: &mut GaRng) -> bool {
        if g.len() < 3 {
            return false;
        }
        if rng.random_bool(0.5) {
            let i = rng.random_range(0..g.len() - 2);
            if let Some(j) = (i + 2..g.len()).rev().find(|&j| cheb(g[i], g[j]) <= 1) {
                g.drain(i + 1..j);
                return true;
            }
            false
        } else {
            let k = rng.random_range(1..g.len() - 1);
            let c = (
                g[k].0 + rng.random_range(-1..=1),
                g[k].1 + rng.random_range(-1..=1),
            );
            if c != g[k] && !blocked(c) && cheb(c, g[k - 1]) == 1 && cheb(c, g[k + 1]) == 1 {
                g[k] = c;
                return true;
            }
            false
        }
    }
    fn same(&self, a: &Vec<Cell2>, b: &Vec<Cell2>) -> bool {
        a == b
    }
}

/// Shortest 8-connected path length from (0, 0) to GOAL (Dijkstra), the independent check.
fn grid_optimum() -> f64 {
    let mut dist = [[f64::INFINITY; 10]; 10];
    let mut done = [[false; 10]; 10];
    dist[0][0] = 0.0;
    loop {
        let mut best: Option<Cell2> = None;
        for x in 0..10 {
            for y in 0..10 {
                if !done[x][y]
                    && dist[x][y].is_finite()
                    && best.is_none_or(|b| dist[x][y] < dist[b.0 as usize][b.1 as usize])
                {
                    best = Some((x as i32, y as i32));
                }
            }
        }
        let Some(c) = best else { break };
        done[c.0 as usize][c.1 as usize] = true;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let n = (c.0 + dx, c.1 + dy);
                if (dx, dy) == (0, 0) || blocked(n) {
                    continue;
                }
                let d = dist[c.0 as usize][c.1 as usize] + ((dx * dx + dy * dy) as f64).sqrt();
                if d < dist[n.0 as usize][n.1 as usize] {
                    dist[n.0 as usize][n.1 as usize] = d;
                }
            }
        }
    }
    dist[GOAL.0 as usize][GOAL.1 as usize]
}

// ---------------------------------------------------------------- selection

fn frequencies(sel: &Selector, draws: usize, seed: u64) -> Vec<f64> {
    let mut rng = GaRng::seed_from_u64(seed);
    let mut counts = vec![0usize; sel.len()];
    for _ in 0..draws {
        counts[sel.select(&mut rng)] += 1;
    }
    counts.iter().map(|&c| c as f64 / draws as f64).collect()
}

fn assert_matches(freq: &[f64], expected: &[f64], draws: usize) {
    for (i, (&f, &p)) in freq.iter().zip(expected).enumerate() {
        let sigma = (p * (1.0 - p) / draws as f64).sqrt();
        assert!(
            (f - p).abs() <= 5.0 * sigma + 1e-12,
            "index {i}: frequency {f} vs probability {p} (σ = {sigma})"
        );
    }
}

#[test]
fn roulette_linear_scaling_is_proportional_and_ignores_infeasible() {
    let params = GaParams {
        selection_pressure: 3.0,
        ..GaParams::default()
    };
    let mut sel = Selector::new(&params);
    sel.update([1.0, 2.0, 3.0, f64::INFINITY]);
    // Weights 1 + 2 (3 − f)/2: 3, 2, 1, 0.
    let expected = [3.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0, 0.0];
    for (i, p) in expected.iter().enumerate() {
        assert!((sel.probability(i) - p).abs() < 1e-15);
    }
    let draws = 120_000;
    let freq = frequencies(&sel, draws, 7);
    assert_matches(&freq, &expected, draws);
    assert_eq!(freq[3], 0.0, "an infeasible individual was selected");
}

#[test]
fn roulette_rank_scaling_ignores_spread() {
    let params = GaParams {
        scaling: Scaling::Rank,
        selection_pressure: 2.0,
        ..GaParams::default()
    };
    let mut sel = Selector::new(&params);
    sel.update([1.0, 1.001, 100.0, f64::INFINITY, f64::NAN]);
    // Ranks 0, 1, 2 of three feasible: weights 2, 1.5, 1.
    let expected = [2.0 / 4.5, 1.5 / 4.5, 1.0 / 4.5, 0.0, 0.0];
    let draws = 90_000;
    let freq = frequencies(&sel, draws, 11);
    assert_matches(&freq, &expected, draws);
    assert_eq!(freq[3] + freq[4], 0.0);

    // Linear scaling of the same objectives puts the first two almost level.
    let mut lin = Selector::new(&GaParams::default());
    lin.update([1.0, 1.001, 100.0, f64::INFINITY, f64::NAN]);
    assert!((lin.probability(0) - lin.probability(1)).abs() < 1e-4);
    assert!((lin.probability(0) / lin.probability(2) - 2.0).abs() < 1e-12);
}

#[test]
fn roulette_with_all_infeasible_or_equal_is_uniform() {
    let mut sel = Selector::new(&GaParams::default());
    sel.update([f64::INFINITY; 4]);
    let draws = 40_000;
    assert_matches(&frequencies(&sel, draws, 3), &[0.25; 4], draws);
    sel.update([2.5; 4]);
    assert_matches(&frequencies(&sel, draws, 4), &[0.25; 4], draws);
}

#[test]
fn tournament_selection_probabilities() {
    let params = GaParams {
        selection: Selection::Tournament,
        tournament_size: 3,
        ..GaParams::default()
    };
    let mut sel = Selector::new(&params);
    sel.update([0.5, 1.0, 2.0, 4.0, f64::INFINITY]);
    let n = 5.0f64;
    let expected: Vec<f64> = (0..5)
        .map(|i| ((n - i as f64) / n).powi(3) - ((n - i as f64 - 1.0) / n).powi(3))
        .collect();
    let total: f64 = (0..5).map(|i| sel.probability(i)).sum();
    assert!((total - 1.0).abs() < 1e-12);
    for (i, p) in expected.iter().enumerate() {
        assert!((sel.probability(i) - p).abs() < 1e-12);
    }
    let draws = 100_000;
    assert_matches(&frequencies(&sel, draws, 5), &expected, draws);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Whatever the objectives, roulette probabilities sum to one, are ordered like the
    /// objectives, are zero exactly for infeasible ones (if any is feasible), and the best
    /// feasible has `pressure` times the weight of the worst feasible.
    #[test]
    fn roulette_probabilities_are_ordered(
        mut obj in prop::collection::vec(prop_oneof![4 => -1e3..1e3f64, 1 => Just(f64::INFINITY)], 1..20),
        pressure in 1.0..5.0f64,
        rank in any::<bool>(),
    ) {
        obj.sort_by(|a, b| a.total_cmp(b));
        let params = GaParams {
            selection_pressure: pressure,
            scaling: if rank { Scaling::Rank } else { Scaling::Linear },
            ..GaParams::default()
        };
        let mut sel = Selector::new(&params);
        sel.update(obj.iter().copied());
        let p: Vec<f64> = (0..obj.len()).map(|i| sel.probability(i)).collect();
        prop_assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        let feasible: Vec<usize> = (0..obj.len()).filter(|&i| obj[i].is_finite()).collect();
        for i in 1..obj.len() {
            prop_assert!(p[i] <= p[i - 1] + 1e-12);
        }
        if let (Some(&b), Some(&w)) = (feasible.first(), feasible.last()) {
            for i in 0..obj.len() {
                prop_assert_eq!(p[i] == 0.0, !obj[i].is_finite());
            }
            if obj[w] > obj[b] {
                prop_assert!((p[b] / p[w] - pressure).abs() < 1e-9 * pressure);
            }
        }
    }
}

// ---------------------------------------------------------------- steady state

#[test]
fn steady_state_keeps_population_sorted_and_elitist() {
    let problem = Sphere { dim: 6 };
    let params = GaParams {
        islands: 1,
        population_size: 20,
        replacement: 20,
        mutation_probability: 1.0,
        ..GaParams::default()
    };
    let mut ga = SteadyState::new();
    let mut rng = GaRng::seed_from_u64(1);
    ga.initialise(&problem, &mut (), &params, &mut rng).unwrap();
    assert_eq!(ga.population().len(), 20);
    assert_eq!(ga.evaluations(), 20);
    let mut best = ga.best().unwrap().objective;
    for _ in 0..100 {
        ga.step(&problem, &mut (), &mut rng);
        let pop = ga.population();
        assert_eq!(pop.len(), 20);
        assert!(pop.windows(2).all(|w| w[0].objective <= w[1].objective));
        for m in pop {
            assert_eq!(
                m.objective.to_bits(),
                problem.evaluate(&mut (), &m.genome).to_bits()
            );
        }
        assert!(pop[0].objective <= best);
        best = pop[0].objective;
    }
    assert_eq!(ga.generation(), 100);
}

#[test]
fn steady_state_step_allocates_nothing_after_warm_up() {
    let problem = Sphere { dim: 6 };
    let params = GaParams {
        islands: 1,
        reject_duplicates: true,
        refine_probability: 0.5,
        ..GaParams::default()
    };
    let mut ga = SteadyState::new();
    let mut rng = GaRng::seed_from_u64(2);
    ga.initialise(&problem, &mut (), &params, &mut rng).unwrap();
    for _ in 0..20 {
        ga.step(&problem, &mut (), &mut rng);
    }
    let probe = allocations();
    std::hint::black_box(Vec::<u8>::with_capacity(16));
    assert!(
        allocations() > probe,
        "the allocation counter does not count"
    );
    let before = allocations();
    let evals = ga.evaluations();
    for _ in 0..200 {
        ga.step(&problem, &mut (), &mut rng);
    }
    assert!(ga.evaluations() > evals + 500);
    assert_eq!(allocations() - before, 0, "the GA loop allocated");
}

#[test]
fn duplicate_rejection_keeps_population_distinct() {
    let check = |reject: bool| -> bool {
        let params = GaParams {
            islands: 1,
            population_size: 20,
            replacement: 5,
            crossover_probability: 0.5,
            mutation_probability: 0.3,
            reject_duplicates: reject,
            ..GaParams::default()
        };
        let mut ga = SteadyState::new();
        let mut rng = GaRng::seed_from_u64(9);
        ga.initialise(&Discrete, &mut (), &params, &mut rng)
            .unwrap();
        let mut ever_duplicate = false;
        for _ in 0..200 {
            let pop = ga.population();
            let mut values: Vec<u32> = pop.iter().map(|m| m.genome).collect();
            values.sort();
            values.dedup();
            ever_duplicate |= values.len() < pop.len();
            ga.step(&Discrete, &mut (), &mut rng);
        }
        if reject {
            // Distinct values from 0..40 with selection towards 0: the best 20 is 0..20.
            let best: Vec<u32> = ga.population().iter().map(|m| m.genome).collect();
            assert_eq!(best, (0..20).collect::<Vec<_>>());
        }
        ever_duplicate
    };
    assert!(!check(true), "a duplicate entered the population");
    assert!(
        check(false),
        "without rejection, copies of parents should appear"
    );
}

#[test]
fn creation_retries_and_failure() {
    let params = GaParams {
        islands: 2,
        population_size: 10,
        replacement: 2,
        migration_count: 1,
        max_generations: 20,
        ..GaParams::default()
    };
    // A create that fails 80 % of the time still fills the populations.
    let res = run(&Flaky { p_create: 0.2 }, &params, 3).unwrap();
    assert!(res.is_feasible());
    assert!(res.best_objective >= 0.0 && res.best_objective < 0.2);
    assert_eq!(res.generations, 20);
    // A create that never succeeds is an error naming the island.
    match IslandModel::new(&Flaky { p_create: 0.0 }, &params, 3) {
        Err(Error::NoConvergence { reason }) => {
            assert!(reason.contains("island 0"), "{reason}");
            assert!(reason.contains("100 attempts"), "{reason}");
        }
        Err(e) => panic!("wrong error {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

#[test]
fn too_few_creations_fill_with_copies() {
    // 10 slots × 1 attempt with 30 % success: a few individuals, the rest copies.
    let params = GaParams {
        islands: 1,
        population_size: 10,
        replacement: 2,
        create_attempts: 1,
        ..GaParams::default()
    };
    let mut ga = SteadyState::new();
    let mut rng = GaRng::seed_from_u64(5);
    ga.initialise(&Flaky { p_create: 0.3 }, &mut (), &params, &mut rng)
        .unwrap();
    let pop = ga.population();
    assert_eq!(pop.len(), 10);
    assert!(ga.evaluations() < 10);
    assert!(pop.windows(2).all(|w| w[0].objective <= w[1].objective));
}

// ---------------------------------------------------------------- island model

#[test]
fn migration_follows_the_stepping_stone_ring() {
    let problem = Tagged {
        next_island: AtomicUsize::new(0),
    };
    let k = 4;
    let params = GaParams {
        islands: k,
        population_size: 10,
        replacement: 3,
        crossover_probability: 0.0,
        mutation_probability: 0.0,
        migration_count: 2,
        ..GaParams::default()
    };
    let mut model = IslandModel::new(&problem, &params, 42).unwrap();
    model.evolve(1, None);
    assert_eq!(model.generation(), 1);
    let before: Vec<Vec<(usize, f64)>> = (0..k)
        .map(|i| {
            let pop = model.island(i).population();
            assert!(
                pop.iter().all(|m| m.genome.0 == i),
                "island {i} holds foreign tags"
            );
            pop.iter().map(|m| m.genome).collect()
        })
        .collect();
    model.migrate();
    for i in 0..k {
        let from = (i + k - 1) % k;
        let pop = model.island(i).population();
        assert_eq!(pop.len(), 10);
        assert!(pop.windows(2).all(|w| w[0].objective <= w[1].objective));
        let mut immigrants: Vec<(usize, f64)> = pop
            .iter()
            .filter(|m| m.genome.0 != i)
            .map(|m| m.genome)
            .collect();
        immigrants.sort_by(|a, b| a.1.total_cmp(&b.1));
        assert_eq!(immigrants, before[from][..2].to_vec(), "island {i}");
        let mut natives: Vec<(usize, f64)> = pop
            .iter()
            .filter(|m| m.genome.0 == i)
            .map(|m| m.genome)
            .collect();
        natives.sort_by(|a, b| a.1.total_cmp(&b.1));
        assert_eq!(
            natives,
            before[i][..8].to_vec(),
            "island {i} lost a non-worst native"
        );
    }
    // Master record: the overall best over islands.
    let (bi, best) = model.best();
    let overall = before.iter().map(|p| p[0].1).fold(f64::INFINITY, f64::min);
    assert_eq!(best.objective, overall);
    assert_eq!(model.island(bi).population()[0].objective, overall);
}

#[test]
fn one_island_never_migrates_to_itself() {
    let problem = Tagged {
        next_island: AtomicUsize::new(0),
    };
    let params = GaParams {
        islands: 1,
        population_size: 5,
        replacement: 1,
        crossover_probability: 0.0,
        mutation_probability: 0.0,
        migration_count: 20, // ignored with one island
        ..GaParams::default()
    };
    let mut model = IslandModel::new(&problem, &params, 1).unwrap();
    let before: Vec<_> = model.island(0).population().to_vec();
    model.migrate();
    assert_eq!(model.island(0).population(), &before[..]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// The best objective of every island, and the overall best, never increases
    /// (generations, migrations), for any seed and epoch length.
    #[test]
    fn elitism_best_never_lost(seed in any::<u64>(), interval in 1u64..4, dup in any::<bool>()) {
        let params = GaParams {
            islands: 3,
            population_size: 12,
            replacement: 12,
            mutation_probability: 1.0,
            migration_count: 4,
            migration_interval: interval,
            reject_duplicates: dup,
            max_generations: 30,
            ..GaParams::default()
        };
        let res = run(&Sphere { dim: 4 }, &params, seed).unwrap();
        prop_assert_eq!(res.history.len(), 31);
        for w in res.history.windows(2) {
            for (now, before) in w[1].iter().zip(&w[0]) {
                prop_assert!(now <= before);
            }
        }
        let last = res.history.last().unwrap();
        for (ib, &b) in res.island_best.iter().zip(last) {
            prop_assert_eq!(ib.objective, b);
        }
        let min = last.iter().copied().fold(f64::INFINITY, f64::min);
        prop_assert_eq!(res.best_objective, min);
        prop_assert_eq!(res.best_objective, res.island_best[res.best_island].objective);
    }
}

#[test]
fn identical_for_any_thread_count() {
    let problem = Sphere { dim: 6 };
    let params = GaParams {
        migration_interval: 2,
        max_generations: 40,
        ..sphere_params()
    };
    let in_pool = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(&problem, &params, 2024).unwrap())
    };
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let a = in_pool(1);
    let b = in_pool(4);
    let c = in_pool(4);
    for other in [&b, &c] {
        assert_eq!(bits(&a.best), bits(&other.best));
        assert_eq!(a.best_objective.to_bits(), other.best_objective.to_bits());
        assert_eq!(a.best_island, other.best_island);
        assert_eq!(a.evaluations, other.evaluations);
        assert_eq!(a.generations, other.generations);
        assert_eq!(a.history.len(), other.history.len());
        for (x, y) in a.history.iter().zip(&other.history) {
            assert_eq!(bits(x), bits(y));
        }
        for (x, y) in a.island_best.iter().zip(&other.island_best) {
            assert_eq!(bits(&x.genome), bits(&y.genome));
            assert_eq!(x.objective.to_bits(), y.objective.to_bits());
        }
    }
    // A different seed gives a different run.
    let d = run(&problem, &params, 2025).unwrap();
    assert_ne!(bits(&a.best), bits(&d.best));
}

#[test]
fn sphere_converges_near_the_optimum() {
    let params = GaParams {
        max_generations: 400,
        ..sphere_params()
    };
    for seed in [7, 8, 9] {
        let res = run(&Sphere { dim: 6 }, &params, seed).unwrap();
        assert_eq!(res.termination, Termination::MaxGenerations);
        assert_eq!(res.generations, 400);
        assert!(
            res.best_objective < 1e-6,
            "seed {seed}: best {}",
            res.best_objective
        );
        assert!(res.best.iter().all(|x| x.abs() < 1e-3), "{:?}", res.best);
        // The initial best of 120 random points in [-5, 5]^6 is far worse.
        assert!(res.history[0].iter().all(|&b| b > 1.0));
        // Every island improved a lot, thanks to migration too.
        assert!(res.island_best.iter().all(|m| m.objective < 1e-4));
    }
}

#[test]
fn variable_length_grid_path_finds_the_shortest_path() {
    let optimum = grid_optimum();
    // Around the wall: (0,0)→(3,3)→(3,6)→(4,7)→(5,6)→(8,3)→(8,2) = 8√2 + 4.
    assert!(
        (optimum - (8.0 * 2f64.sqrt() + 4.0)).abs() < 1e-12,
        "{optimum}"
    );
    let params = GaParams {
        population_size: 30,
        islands: 3,
        replacement: 6,
        crossover_probability: 0.8,
        mutation_probability: 0.5,
        migration_count: 3,
        reject_duplicates: true,
        max_generations: 300,
        ..GaParams::default()
    };
    let res = run(&GridPath, &params, 5).unwrap();
    let best = res.best_objective;
    assert!(
        best >= optimum - 1e-9,
        "better than Dijkstra? {best} < {optimum}"
    );
    assert!(
        best < optimum + 1e-9,
        "best {best}, optimum {optimum}: {:?}",
        res.best
    );
    assert_eq!(
        GridPath.evaluate(&mut (), &res.best).to_bits(),
        best.to_bits()
    );
    assert!(res.history[0].iter().all(|&b| b > optimum + 1.0));
}

#[test]
fn cancellation_from_the_progress_callback() {
    let flag = Arc::new(AtomicBool::new(false));
    let mut seen = Vec::new();
    let params = GaParams {
        max_generations: 1_000_000,
        ..sphere_params()
    };
    let res = {
        let flag2 = flag.clone();
        IslandGa::new(&Sphere { dim: 6 }, params)
            .seed(3)
            .cancel_flag(flag.clone())
            .on_progress(|p| {
                seen.push((p.generation, p.best, p.island_best.to_vec()));
                if p.generation == 5 {
                    flag2.store(true, Ordering::Relaxed);
                }
            })
            .run()
            .unwrap()
    };
    assert_eq!(res.termination, Termination::Cancelled);
    assert_eq!(res.generations, 5);
    assert_eq!(res.history.len(), 6);
    assert_eq!(seen.len(), 6);
    for (g, (gen, best, islands)) in seen.iter().enumerate() {
        assert_eq!(*gen, g as u64);
        assert_eq!(islands.len(), 4);
        assert_eq!(islands, &res.history[g]);
        assert_eq!(*best, islands.iter().copied().fold(f64::INFINITY, f64::min));
    }
}

#[test]
fn cancellation_before_start_and_from_another_thread() {
    let flag = Arc::new(AtomicBool::new(true));
    let params = GaParams {
        max_generations: pumaga_ga::engine::MAX_GENERATIONS,
        ..sphere_params()
    };
    let res = IslandGa::new(&Sphere { dim: 6 }, params)
        .cancel_flag(flag)
        .run()
        .unwrap();
    assert_eq!(res.termination, Termination::Cancelled);
    assert_eq!(res.generations, 0);
    // Cancellation also stops the initial creations: one individual per island (there is
    // no creation deadline), not 30.
    assert_eq!(res.evaluations, 4);

    let flag = Arc::new(AtomicBool::new(false));
    let setter = {
        let flag = flag.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(30));
            flag.store(true, Ordering::Relaxed);
        })
    };
    let res = IslandGa::new(&Sphere { dim: 6 }, params)
        .cancel_flag(flag)
        .run()
        .unwrap();
    setter.join().unwrap();
    assert_eq!(res.termination, Termination::Cancelled);
    assert!(res.generations > 0);
    assert_eq!(res.history.len() as u64, res.generations + 1);
}

#[test]
fn stall_termination() {
    let params = GaParams {
        max_generations: 1000,
        stall_generations: Some(10),
        ..sphere_params()
    };
    let res = run(&Flat, &params, 1).unwrap();
    assert_eq!(res.termination, Termination::Stalled);
    assert_eq!(res.generations, 10);

    // On the sphere: the run stops exactly `stall` generations after the last improvement
    // of the overall best (read off the history).
    let params = GaParams {
        islands: 2,
        population_size: 10,
        replacement: 2,
        migration_count: 2,
        mutation_probability: 0.05,
        max_generations: 100_000,
        stall_generations: Some(15),
        stall_tolerance: 1e-3,
        ..GaParams::default()
    };
    let res = run(&Sphere { dim: 6 }, &params, 8).unwrap();
    assert_eq!(res.termination, Termination::Stalled);
    let overall: Vec<f64> = res
        .history
        .iter()
        .map(|h| h.iter().copied().fold(f64::INFINITY, f64::min))
        .collect();
    let mut best = overall[0];
    let mut last = 0;
    for (g, &b) in overall.iter().enumerate().skip(1) {
        if b < best - 1e-3 {
            best = b;
            last = g;
        }
    }
    assert!(last > 0);
    assert_eq!(res.generations, last as u64 + 15);
}

#[test]
fn time_budget_termination() {
    let params = GaParams {
        max_generations: pumaga_ga::engine::MAX_GENERATIONS,
        ..sphere_params()
    };
    let problem = Sphere { dim: 6 };
    let res = IslandGa::new(&problem, params)
        .deadline(Instant::now() + Duration::from_millis(50), false)
        .run()
        .unwrap();
    assert_eq!(res.termination, Termination::TimeBudget);
    assert!(res.elapsed >= Duration::from_millis(50));
    assert!(res.elapsed < Duration::from_secs(5));
    assert!(res.generations > 0);
}

/// A creation deadline bounds only the initial population: past it no individual can be
/// created (the run fails with NoConvergence); before it, the run goes on to its generation
/// limit, as without one.
#[test]
fn creation_deadline_bounds_only_the_initial_population() {
    let params = sphere_params();
    let problem = Sphere { dim: 6 };
    let Err(e) = IslandGa::new(&problem, params)
        .creation_deadline(Instant::now())
        .run()
    else {
        panic!("no individual can be created");
    };
    assert!(matches!(e, Error::NoConvergence { .. }), "{e}");
    let later = IslandGa::new(&problem, params)
        .seed(4)
        .creation_deadline(Instant::now() + Duration::from_secs(3600))
        .run()
        .unwrap();
    let free = IslandGa::new(&problem, params).seed(4).run().unwrap();
    assert_eq!(later.termination, free.termination);
    assert_eq!(later.generations, free.generations);
    assert_eq!(later.best_objective, free.best_objective);
}

#[test]
fn max_generations_with_uneven_epochs() {
    let params = GaParams {
        migration_interval: 4,
        max_generations: 10,
        ..sphere_params()
    };
    let mut epochs = Vec::new();
    let res = IslandGa::new(&Sphere { dim: 3 }, params)
        .on_progress(|p| epochs.push(p.generation))
        .run()
        .unwrap();
    assert_eq!(res.generations, 10);
    assert_eq!(res.history.len(), 11);
    assert_eq!(epochs, vec![0, 4, 8, 10]);
    // Each island makes `replacement` evaluations at most per generation (copies that are
    // not mutated are not re-evaluated).
    assert!(res.evaluations <= 4 * 30 + 10 * 4 * 6);
    assert!(res.evaluations > 4 * 30 + 10 * 4 * 3);
}

// ---------------------------------------------------------------- the run driver

/// A progress report: (generation, island bests, best, evaluations).
type Report = (u64, Vec<f64>, f64, u64);

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// The driver's epoch loop written with the public `IslandModel` API (no cancellation, no
/// deadline): what `IslandGa::run` must reproduce bit for bit, with the progress reports it
/// must make.
fn reference<P: GaProblem>(
    problem: &P,
    params: &GaParams,
    seed: u64,
) -> (GaResult<P::Genome>, Vec<Report>) {
    let mut model = IslandModel::new(problem, params, seed).unwrap();
    let k = model.num_islands();
    let report = |model: &IslandModel<P>, reports: &mut Vec<Report>| {
        let islands = (0..k)
            .map(|i| model.island(i).population()[0].objective)
            .collect();
        let best = model.best().1.objective;
        reports.push((model.generation(), islands, best, model.evaluations()));
    };
    let mut reports = Vec::new();
    report(&model, &mut reports);
    let mut best_so_far = model.best().1.objective;
    let mut last_improvement = 0;
    let termination = loop {
        let g = model.generation();
        if g >= params.max_generations {
            break Termination::MaxGenerations;
        }
        if params
            .stall_generations
            .is_some_and(|s| g - last_improvement >= s)
        {
            break Termination::Stalled;
        }
        let epoch = params.migration_interval.min(params.max_generations - g);
        assert_eq!(model.evolve(epoch, None), epoch);
        model.migrate();
        for gen in g + 1..=model.generation() {
            let b = (0..k)
                .map(|i| model.island_history(i)[gen as usize])
                .fold(f64::INFINITY, f64::min);
            if b < best_so_far - params.stall_tolerance {
                best_so_far = b;
                last_improvement = gen;
            }
        }
        report(&model, &mut reports);
    };
    let generations = model.generation();
    let history = (0..=generations as usize)
        .map(|g| (0..k).map(|i| model.island_history(i)[g]).collect())
        .collect();
    let island_best = (0..k)
        .map(|i| model.island(i).population()[0].clone())
        .collect();
    let (best_island, best) = model.best();
    let res = GaResult {
        best: best.genome.clone(),
        best_objective: best.objective,
        best_island,
        island_best,
        history,
        generations,
        termination,
        evaluations: model.evaluations(),
        elapsed: Duration::ZERO,
    };
    (res, reports)
}

/// Every field but `elapsed` identical, floats bit for bit (`{:?}` prints the shortest
/// representation that reads back to the same bits, and tells −0 from +0).
fn assert_same_run<G: Debug>(a: &GaResult<G>, b: &GaResult<G>, what: &str) {
    assert_eq!(a.termination, b.termination, "{what}");
    assert_eq!(a.generations, b.generations, "{what}");
    assert_eq!(a.evaluations, b.evaluations, "{what}");
    let show = |r: &GaResult<G>| {
        format!(
            "{:?} {:?} {} {:?} {:?}",
            r.best, r.best_objective, r.best_island, r.island_best, r.history
        )
    };
    assert_eq!(show(a), show(b), "{what}");
}

fn assert_same_reports(a: &[Report], b: &[Report], what: &str) {
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}");
}

/// Runs the driver on pools of 1, 2 and 4 threads and checks result and progress
/// reports (made on the calling thread) against the reference loop.
fn check_against_reference<P: GaProblem>(problem: &P, params: &GaParams, seeds: &[u64], what: &str)
where
    P::Genome: Debug,
{
    for &seed in seeds {
        let (want, want_reports) = reference(problem, params, seed);
        for threads in [1, 2, 4] {
            let what = format!("{what}, seed {seed}, {threads} threads");
            let (got, reports) = pool(threads).install(|| {
                let caller = std::thread::current().id();
                let mut reports = Vec::new();
                let got = IslandGa::new(problem, *params)
                    .seed(seed)
                    .on_progress(|p| {
                        assert_eq!(
                            std::thread::current().id(),
                            caller,
                            "progress off the caller"
                        );
                        let b = (p.generation, p.island_best.to_vec(), p.best, p.evaluations);
                        reports.push(b);
                    })
                    .run()
                    .unwrap();
                (got, reports)
            });
            assert_same_run(&got, &want, &what);
            assert_same_reports(&reports, &want_reports, &what);
            // Without a progress callback too.
            let plain = pool(threads).install(|| run(problem, params, seed).unwrap());
            assert_same_run(&plain, &want, &what);
        }
    }
}

#[test]
fn island_run_equals_the_reference_epoch_loop() {
    let sphere = Sphere { dim: 6 };
    // 4 islands, migration after every generation, a stall long before max_generations.
    let stalling = GaParams {
        max_generations: 400,
        stall_generations: Some(6),
        stall_tolerance: 1e-2,
        ..sphere_params()
    };
    for seed in 0..3 {
        let (r, _) = reference(&sphere, &stalling, seed);
        assert_eq!(r.termination, Termination::Stalled, "seed {seed}");
        assert!(r.generations < 400);
    }
    check_against_reference(
        &sphere,
        &stalling,
        &[0, 1, 2],
        "4 islands, interval 1, stall",
    );
    // 3 islands, epochs of 3, max_generations not a multiple of 3.
    let uneven = GaParams {
        islands: 3,
        migration_interval: 3,
        max_generations: 50,
        migration_count: 2,
        ..sphere_params()
    };
    check_against_reference(&sphere, &uneven, &[0, 7], "3 islands, interval 3, max 50");
    // Epochs of 3 with a stall of 7 generations (decided at an epoch boundary).
    let uneven_stall = GaParams {
        max_generations: 1000,
        stall_generations: Some(7),
        stall_tolerance: 1e-3,
        ..uneven
    };
    for seed in [3, 4] {
        let (r, _) = reference(&sphere, &uneven_stall, seed);
        assert_eq!(r.termination, Termination::Stalled, "seed {seed}");
    }
    check_against_reference(
        &sphere,
        &uneven_stall,
        &[3, 4],
        "3 islands, interval 3, stall",
    );
    // One island: no migration.
    let single = GaParams {
        islands: 1,
        migration_interval: 2,
        max_generations: 25,
        ..sphere_params()
    };
    check_against_reference(&sphere, &single, &[5], "1 island");
    // Islands but no migrants.
    let apart = GaParams {
        migration_count: 0,
        max_generations: 20,
        ..sphere_params()
    };
    check_against_reference(&sphere, &apart, &[6], "no migrants");
    // No generation at all.
    let none = GaParams {
        max_generations: 0,
        ..sphere_params()
    };
    check_against_reference(&sphere, &none, &[8], "max_generations 0");
    // Duplicate rejection (immigrants too), a stall reached fast.
    let discrete = GaParams {
        population_size: 12,
        islands: 4,
        replacement: 3,
        migration_count: 3,
        mutation_probability: 0.5,
        reject_duplicates: true,
        max_generations: 200,
        stall_generations: Some(5),
        ..GaParams::default()
    };
    check_against_reference(
        &Discrete,
        &discrete,
        &[0, 1],
        "discrete, duplicates rejected",
    );
    // Variable-length genomes, infeasible individuals, cancelled crossovers.
    let grid = GaParams {
        population_size: 20,
        islands: 3,
        replacement: 4,
        crossover_probability: 0.8,
        mutation_probability: 0.5,
        migration_count: 3,
        migration_interval: 2,
        reject_duplicates: true,
        max_generations: 31,
        ..GaParams::default()
    };
    check_against_reference(&GridPath, &grid, &[2], "grid path");
}

/// The sphere whose last island evaluates slowly (its workspace knows its island: workspaces
/// are created in island order), so that the other islands finish their epochs first.
struct SlowLast {
    islands: usize,
    next: AtomicUsize,
}

impl GaProblem for SlowLast {
    type Genome = Vec<f64>;
    type Scratch = usize;
    fn scratch(&self) -> usize {
        self.next.fetch_add(1, Ordering::SeqCst) % self.islands
    }
    fn create(&self, _: &mut usize, rng: &mut GaRng) -> Option<Vec<f64>> {
        Sphere { dim: 6 }.create(&mut (), rng)
    }
    fn evaluate(&self, ws: &mut usize, g: &Vec<f64>) -> f64 {
        if *ws == self.islands - 1 {
            let t = Instant::now();
            while t.elapsed() < Duration::from_micros(20) {
                std::hint::spin_loop();
            }
        }
        Sphere { dim: 6 }.evaluate(&mut (), g)
    }
    fn crossover(
        &self,
        _: &mut usize,
        a: &Vec<f64>,
        b: &Vec<f64>,
        k1: &mut Vec<f64>,
        k2: &mut Vec<f64>,
        rng: &mut GaRng,
    ) -> Offspring {
        Sphere { dim: 6 }.crossover(&mut (), a, b, k1, k2, rng)
    }
    fn mutate(&self, _: &mut usize, g: &mut Vec<f64>, rng: &mut GaRng) -> bool {
        Sphere { dim: 6 }.mutate(&mut (), g, rng)
    }
}

#[test]
fn a_slow_island_does_not_change_a_stalled_run() {
    // Every island still improves, by less than the tolerance: the stall stops the run at
    // generation 4 (interval 1) or 6 (interval 3) whatever the islands' speeds.
    let problem = SlowLast {
        islands: 4,
        next: AtomicUsize::new(0),
    };
    for interval in [1, 3] {
        let params = GaParams {
            migration_interval: interval,
            max_generations: 100,
            stall_generations: Some(4),
            stall_tolerance: 1e3,
            ..sphere_params()
        };
        let (r, _) = reference(&problem, &params, 9);
        assert_eq!(r.termination, Termination::Stalled);
        check_against_reference(&problem, &params, &[9, 10], "slow last island");
    }
}

#[test]
fn island_run_with_a_busy_pool_thread_equals_the_epoch_loop() {
    // The pool's other thread sleeps while the run starts: the caller alone must get on
    // (the other thread joins late or never).
    let params = GaParams {
        max_generations: 40,
        migration_interval: 3,
        ..sphere_params()
    };
    let problem = Sphere { dim: 6 };
    let (want, _) = reference(&problem, &params, 11);
    let got = pool(2).install(|| {
        rayon::join(
            || std::thread::sleep(Duration::from_millis(100)),
            || run(&problem, &params, 11).unwrap(),
        )
        .1
    });
    assert_same_run(&got, &want, "helper busy");
}

#[test]
fn cancellation_in_the_progress_callback_ends_at_that_boundary_on_any_pool() {
    let problem = Sphere { dim: 6 };
    for (interval, at) in [(1, 5), (3, 6)] {
        let params = GaParams {
            migration_interval: interval,
            max_generations: 1_000_000,
            ..sphere_params()
        };
        // The run cancelled at `at` is the run stopped there by max_generations.
        let (mut want, want_reports) = reference(
            &problem,
            &GaParams {
                max_generations: at,
                ..params
            },
            3,
        );
        want.termination = Termination::Cancelled;
        for threads in [1, 2, 4] {
            let flag = Arc::new(AtomicBool::new(false));
            let mut reports = Vec::new();
            let res = pool(threads).install(|| {
                IslandGa::new(&problem, params)
                    .seed(3)
                    .cancel_flag(flag.clone())
                    .on_progress(|p| {
                        reports.push((p.generation, p.island_best.to_vec(), p.best, p.evaluations));
                        if p.generation >= at {
                            flag.store(true, Ordering::Relaxed);
                        }
                    })
                    .run()
                    .unwrap()
            });
            let what = format!("interval {interval}, {threads} threads");
            assert_same_run(&res, &want, &what);
            assert_same_reports(&reports, &want_reports, &what);
        }
    }
}

/// A consistent result of a run that ended early.
fn assert_consistent(res: &GaResult<Vec<f64>>, islands: usize) {
    assert_eq!(res.history.len() as u64, res.generations + 1);
    assert!(res.history.iter().all(|h| h.len() == islands));
    let last = res.history.last().unwrap();
    for (ib, &b) in res.island_best.iter().zip(last) {
        assert_eq!(ib.objective, b);
    }
    assert_eq!(
        res.best_objective,
        res.island_best[res.best_island].objective
    );
    assert_eq!(res.best, res.island_best[res.best_island].genome);
    assert_eq!(
        Sphere { dim: 6 }.evaluate(&mut (), &res.best),
        res.best_objective
    );
}

#[test]
fn deadlines_and_cancellation_end_the_run_on_any_pool() {
    let problem = Sphere { dim: 6 };
    let params = GaParams {
        max_generations: pumaga_ga::engine::MAX_GENERATIONS,
        ..sphere_params()
    };
    for threads in [1, 2, 4] {
        pool(threads).install(|| {
            for interval in [1, 3] {
                let params = GaParams {
                    migration_interval: interval,
                    ..params
                };
                // A deadline already passed: the initial populations only.
                let res = IslandGa::new(&problem, params)
                    .deadline(Instant::now(), false)
                    .run()
                    .unwrap();
                assert_eq!(res.termination, Termination::TimeBudget);
                assert_eq!(res.generations, 0);
                assert_consistent(&res, 4);
                // Tiny deadlines.
                for ms in [2, 3] {
                    let res = IslandGa::new(&problem, params)
                        .deadline(Instant::now() + Duration::from_millis(ms), false)
                        .run()
                        .unwrap();
                    assert_eq!(res.termination, Termination::TimeBudget);
                    assert_eq!(res.generations % interval, 0);
                    assert_consistent(&res, 4);
                }
                // Cancelled from another thread.
                let flag = Arc::new(AtomicBool::new(false));
                let setter = {
                    let flag = flag.clone();
                    std::thread::spawn(move || {
                        std::thread::sleep(Duration::from_millis(5));
                        flag.store(true, Ordering::Relaxed);
                    })
                };
                let res = IslandGa::new(&problem, params)
                    .cancel_flag(flag)
                    .run()
                    .unwrap();
                setter.join().unwrap();
                assert_eq!(res.termination, Termination::Cancelled);
                assert_consistent(&res, 4);
            }
        });
    }
}

/// The sphere, with an evaluation that panics after `after` calls.
struct Exploding {
    after: usize,
    calls: AtomicUsize,
}

impl GaProblem for Exploding {
    type Genome = Vec<f64>;
    type Scratch = ();
    fn scratch(&self) {}
    fn create(&self, ws: &mut (), rng: &mut GaRng) -> Option<Vec<f64>> {
        Sphere { dim: 3 }.create(ws, rng)
    }
    fn evaluate(&self, ws: &mut (), g: &Vec<f64>) -> f64 {
        if self.calls.fetch_add(1, Ordering::SeqCst) == self.after {
            panic!("evaluation exploded");
        }
        Sphere { dim: 3 }.evaluate(ws, g)
    }
    fn crossover(
        &self,
        ws: &mut (),
        a: &Vec<f64>,
        b: &Vec<f64>,
        k1: &mut Vec<f64>,
        k2: &mut Vec<f64>,
        rng: &mut GaRng,
    ) -> Offspring {
        Sphere { dim: 3 }.crossover(ws, a, b, k1, k2, rng)
    }
    fn mutate(&self, ws: &mut (), g: &mut Vec<f64>, rng: &mut GaRng) -> bool {
        Sphere { dim: 3 }.mutate(ws, g, rng)
    }
}

#[test]
fn a_panic_in_an_island_reaches_the_caller_on_any_pool() {
    for threads in [1, 2, 4] {
        // In the initial populations, then in an epoch.
        for after in [10, 4 * 30 + 100] {
            let problem = Exploding {
                after,
                calls: AtomicUsize::new(0),
            };
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                pool(threads).install(|| run(&problem, &sphere_params(), 0))
            }));
            let msg = r.expect_err("the panic must propagate");
            assert_eq!(
                msg.downcast_ref::<&str>(),
                Some(&"evaluation exploded"),
                "{threads} threads, after {after}"
            );
        }
    }
}

#[test]
fn island_run_allocates_nothing_per_generation() {
    // One thread: every allocation of the run is counted on this thread. The result's
    // history allocates one row per generation; the rest must not grow with the run.
    let params = GaParams {
        max_generations: 500,
        ..sphere_params()
    };
    let count = |generations: u64| {
        pool(1).install(|| {
            let params = GaParams {
                max_generations: generations,
                ..params
            };
            let before = allocations();
            let res = run(&Sphere { dim: 6 }, &params, 4).unwrap();
            let n = allocations() - before;
            drop(res);
            n
        })
    };
    let short = count(500);
    let long = count(1500);
    assert!(
        long - short <= 1000 + 16,
        "{short} allocations for 500 generations, {long} for 1500"
    );
}

// ---------------------------------------------------------------- parameters

fn field_of(e: Error) -> String {
    match e {
        Error::InvalidInput { field, .. } => field,
        e => panic!("unexpected error {e}"),
    }
}

#[test]
fn parameter_validation_names_the_field() {
    let ok = GaParams::default();
    assert!(ok.validate().is_ok());
    let cases: Vec<(GaParams, &str)> = vec![
        (
            GaParams {
                population_size: 0,
                ..ok
            },
            "population_size",
        ),
        (GaParams { islands: 0, ..ok }, "islands"),
        (
            GaParams {
                replacement: 0,
                ..ok
            },
            "replacement",
        ),
        (
            GaParams {
                replacement: 31,
                ..ok
            },
            "replacement",
        ),
        (
            GaParams {
                crossover_probability: 1.5,
                ..ok
            },
            "crossover_probability",
        ),
        (
            GaParams {
                crossover_probability: f64::NAN,
                ..ok
            },
            "crossover_probability",
        ),
        (
            GaParams {
                mutation_probability: -0.1,
                ..ok
            },
            "mutation_probability",
        ),
        (
            GaParams {
                refine_probability: 2.0,
                ..ok
            },
            "refine_probability",
        ),
        (
            GaParams {
                migration_count: 30,
                ..ok
            },
            "migration_count",
        ),
        (
            GaParams {
                migration_interval: 0,
                ..ok
            },
            "migration_interval",
        ),
        (
            GaParams {
                selection_pressure: 0.5,
                ..ok
            },
            "selection_pressure",
        ),
        (
            GaParams {
                selection_pressure: f64::INFINITY,
                ..ok
            },
            "selection_pressure",
        ),
        (
            GaParams {
                tournament_size: 0,
                ..ok
            },
            "tournament_size",
        ),
        (
            GaParams {
                create_attempts: 0,
                ..ok
            },
            "create_attempts",
        ),
        (
            GaParams {
                stall_generations: Some(0),
                ..ok
            },
            "stall_generations",
        ),
        (
            GaParams {
                stall_tolerance: -1.0,
                ..ok
            },
            "stall_tolerance",
        ),
    ];
    for (p, field) in cases {
        assert_eq!(field_of(p.validate().unwrap_err()), field);
        // The engine refuses them too, without panicking.
        assert_eq!(field_of(run(&Sphere { dim: 2 }, &p, 0).unwrap_err()), field);
    }
    // One island needs no migration bound; the message shows the value.
    assert!(GaParams {
        islands: 1,
        migration_count: 30,
        ..ok
    }
    .validate()
    .is_ok());
    let msg = GaParams {
        replacement: 31,
        ..ok
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(
        msg.contains("replacement") && msg.contains("31") && msg.contains("30"),
        "{msg}"
    );
}

#[test]
fn parameters_from_scenario_files() {
    let p: GaParams = serde_json::from_str(
        r#"{"population_size": 50, "selection": "tournament", "scaling": "rank",
            "stall_generations": 20}"#,
    )
    .unwrap();
    assert_eq!(p.population_size, 50);
    assert_eq!(p.selection, Selection::Tournament);
    assert_eq!(p.scaling, Scaling::Rank);
    assert_eq!(p.stall_generations, Some(20));
    // The wall-clock budget is the run control's, not a GA parameter.
    assert!(serde_json::from_str::<GaParams>(r#"{"time_budget": 1.5}"#).is_err());
    // Everything else is Table 3.9.
    assert_eq!(p.islands, 3);
    assert_eq!(p.replacement, 5);
    assert_eq!(p.crossover_probability, 0.95);
    assert_eq!(p.mutation_probability, 0.05);
    assert_eq!(p.migration_count, 7);
    assert_eq!(p.max_generations, 150);
    let unknown = serde_json::from_str::<GaParams>(r#"{"popsize": 30}"#).unwrap_err();
    assert!(unknown.to_string().contains("popsize"), "{unknown}");
    assert!(serde_json::from_str::<GaParams>(r#"{"selection": "best"}"#).is_err());
    let round: GaParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(round, p);
}
