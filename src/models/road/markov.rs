//! Markov chain of a piecewise-constant road property over distance: speed signs and ground type
//! (thesis Sect. 2.3.2, eq. 2.18-2.20, Appendix A.2), and the road type derived from the speed limit (eq. 2.21).
//!
//! The property is right-continuous and piecewise constant in position x. Its changes (sign locations) form
//! the embedded chain `{V_k}` with no self-transitions (hollow count matrix `f_ij`); the length of a stretch in
//! state i is exponential with intensity `lambda_i` (eq. 2.15 per state), mean length `L_mi = 1 / lambda_i`
//! (eq. 2.20).
//!
//! Estimation from a grid (cell k starts at `k L_s`): a *run* is a maximal stretch of equal, known cells.
//! A transition i -> j is counted between two adjacent runs inside the same known stretch; no transition is
//! counted across a missing (None) cell, since what happened inside a gap is unknown.
//! **Censoring:** runs touching the record start/end or a gap are censored. The mean lengths are the MLE of an
//! exponential with right censoring: `lambda_i = (number of exits from i) / (total length in state i)`, where
//! the total length includes censored runs and an exit is a counted transition out of i. By memorylessness a
//! run that begins at the record start or after a gap (left-censored) and ends in a transition is an ordinary
//! exit. Thus censored runs add exposure but no exit; a state never left has no finite intensity (None).
//! `p_ij = f_ij / sum_j f_ij` (eq. 2.19, normalised over the row so that eq. A.21 holds; the thesis prints the
//! sum over i, a typo given Property A.2.1).

use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp};
use serde::{Deserialize, Serialize};

use super::{Fit, RoadEstimateError, UsedUnit};

/// Fitted Markov chain of a piecewise-constant property over distance (eq. 2.18-2.20).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MarkovChain<S> {
    /// State space `S_V = {v_1..v_n}`, ascending.
    pub states: Vec<S>,
    /// Hollow transition-count matrix `f_ij` (row i = from, column j = to; diagonal zero).
    pub counts: Vec<Vec<u64>>,
    /// Transition probabilities `p_ij` (eq. 2.19); None for a row with no observed exit.
    pub probabilities: Vec<Option<Vec<f64>>>,
    /// Total observed length in each state, m (censored runs included).
    pub exposure_m: Vec<f64>,
    /// Number of right-censored runs per state (ending at the record end or at a gap: exposure, no exit).
    pub censored_runs: Vec<u64>,
    /// Intensity of leaving each state, 1/m (= exits / exposure); None when never left.
    pub intensity_1pm: Vec<Option<f64>>,
    /// Mean length `L_mi = 1 / lambda_i` (eq. 2.20), m; None when never left (then > exposure).
    pub mean_length_m: Vec<Option<f64>>,
}

impl<S: Copy + PartialEq> MarkovChain<S> {
    /// Index of `state` in the state space.
    pub fn index_of(&self, state: S) -> Option<usize> {
        self.states.iter().position(|s| *s == state)
    }

    /// Number of counted transitions.
    pub fn n_transitions(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }
}

/// A run of one state over distance (simulation output, or a road-type run).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateRun<S> {
    /// Start distance, m.
    pub start_m: f64,
    /// End distance (exclusive), m.
    pub end_m: f64,
    /// The state.
    pub state: S,
}

/// Runs of equal known cells, as (start cell, end cell exclusive, state), and whether each run's end is
/// followed by a different known state (i.e. it ends in a transition).
pub(crate) fn cell_runs<S: Copy + PartialEq>(cells: &[Option<S>]) -> Vec<(usize, usize, S, bool)> {
    let mut out: Vec<(usize, usize, S, bool)> = Vec::new();
    let mut cur: Option<(usize, S)> = None;
    for (k, c) in cells.iter().enumerate() {
        match (cur, c) {
            (None, Some(s)) => cur = Some((k, *s)),
            (Some((a, s0)), Some(s)) if *s != s0 => {
                out.push((a, k, s0, true));
                cur = Some((k, *s));
            }
            (Some((a, s0)), None) => {
                out.push((a, k, s0, false));
                cur = None;
            }
            _ => {}
        }
    }
    if let Some((a, s0)) = cur {
        out.push((a, cells.len(), s0, false));
    }
    out
}

/// Fit the chain from grid cells (None = missing). Generic over the state type (speed limit in m/s, ground
/// type code, road-type class). `min_transitions`: fewer counted transitions gives `NotFitted`.
pub fn fit_chain<S: Copy + PartialOrd>(cells: &[Option<S>], spacing_m: f64, min_transitions: u64) -> Fit<MarkovChain<S>> {
    let runs = cell_runs(cells);
    if runs.is_empty() {
        return Fit::not_fitted("no known cells");
    }
    let mut states: Vec<S> = Vec::new();
    for r in &runs {
        if !states.contains(&r.2) {
            states.push(r.2);
        }
    }
    states.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let n = states.len();
    let idx = |s: S| states.iter().position(|x| *x == s).unwrap_or(0);
    let mut counts = vec![vec![0u64; n]; n];
    let mut exposure_m = vec![0.0; n];
    let mut censored_runs = vec![0u64; n];
    for (w, r) in runs.iter().enumerate() {
        let i = idx(r.2);
        exposure_m[i] += (r.1 - r.0) as f64 * spacing_m;
        if r.3 {
            if let Some(next) = runs.get(w + 1) {
                counts[i][idx(next.2)] += 1;
            }
        } else {
            censored_runs[i] += 1;
        }
    }
    let total: u64 = counts.iter().flatten().sum();
    if total < min_transitions {
        return Fit::not_fitted(format!(
            "{total} state changes observed over {:.0} m, need at least {min_transitions}",
            exposure_m.iter().sum::<f64>()
        ));
    }
    let mut probabilities = Vec::with_capacity(n);
    let mut intensity_1pm = Vec::with_capacity(n);
    let mut mean_length_m = Vec::with_capacity(n);
    for i in 0..n {
        let exits: u64 = counts[i].iter().sum();
        if exits == 0 {
            probabilities.push(None);
            intensity_1pm.push(None);
            mean_length_m.push(None);
        } else {
            probabilities.push(Some(counts[i].iter().map(|&c| c as f64 / exits as f64).collect()));
            intensity_1pm.push(Some(exits as f64 / exposure_m[i]));
            mean_length_m.push(Some(exposure_m[i] / exits as f64));
        }
    }
    Fit::Fitted {
        params: MarkovChain { states, counts, probabilities, exposure_m, censored_runs, intensity_1pm, mean_length_m },
        n_used: total,
        unit: UsedUnit::Transitions,
    }
}

/// Speed limits are quantised to 0.1 km/h before being used as states (`round(v * 36) / 36` m/s), so that
/// values that differ only by float noise form one state.
pub fn quantise_speed_limit_mps(v_mps: f64) -> f64 {
    (v_mps * 36.0).round() / 36.0
}

/// Fit the speed-sign chain (eq. 2.18-2.20) from a speed-limit grid signal, m/s (NaN = missing).
pub fn fit_speed_signs(speed_limit_mps: &[f64], spacing_m: f64, min_transitions: u64) -> Fit<MarkovChain<f64>> {
    let cells: Vec<Option<f64>> = speed_limit_mps.iter().map(|&v| v.is_finite().then(|| quantise_speed_limit_mps(v))).collect();
    fit_chain(&cells, spacing_m, min_transitions)
}

/// Fit a chain of integer codes stored as f64 (ground type, road type code; NaN = missing).
pub fn fit_code_chain(codes: &[f64], spacing_m: f64, min_transitions: u64) -> Fit<MarkovChain<u32>> {
    let cells: Vec<Option<u32>> = codes.iter().map(|&v| v.is_finite().then_some(v as u32)).collect();
    fit_chain(&cells, spacing_m, min_transitions)
}

/// Simulate the chain over `[0, length_m)` starting in state index `start`: run lengths ~ Exp(lambda_i),
/// next state ~ row i of P. A state without intensity (never left in the data) lasts to the end.
pub fn simulate_chain<S: Copy, R: Rng + ?Sized>(
    chain: &MarkovChain<S>,
    length_m: f64,
    start: usize,
    rng: &mut R,
) -> Result<Vec<StateRun<S>>, RoadEstimateError> {
    let n = chain.states.len();
    if start >= n || chain.intensity_1pm.len() != n || chain.probabilities.len() != n {
        return Err(RoadEstimateError::InvalidArgument {
            model: "markov_chain",
            what: "start",
            detail: format!("start state {start} not in a consistent chain of {n} states"),
        });
    }
    let mut out = Vec::new();
    let (mut x, mut i) = (0.0, start);
    while x < length_m {
        let len = match chain.intensity_1pm[i] {
            Some(l) if l > 0.0 => Exp::new(l)
                .map_err(|e| RoadEstimateError::InvalidArgument { model: "markov_chain", what: "intensity_1pm", detail: e.to_string() })?
                .sample(rng),
            _ => f64::INFINITY,
        };
        let end = (x + len).min(length_m);
        out.push(StateRun { start_m: x, end_m: end, state: chain.states[i] });
        x = end;
        let Some(Some(row)) = chain.probabilities.get(i) else { break };
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut next = i;
        for (j, p) in row.iter().enumerate() {
            acc += p;
            if u < acc {
                next = j;
                break;
            }
        }
        if next == i {
            // Round-off at the top of the row: take the last admissible state.
            next = row.iter().rposition(|&p| p > 0.0).unwrap_or(i);
        }
        i = next;
    }
    Ok(out)
}

/// Sample runs onto a grid of `n_cells` cells (cell k takes the state at `k L_s`); cells not covered are NaN.
pub fn runs_to_grid<S: Copy>(runs: &[StateRun<S>], spacing_m: f64, n_cells: usize, value: impl Fn(S) -> f64) -> Vec<f64> {
    let mut out = vec![f64::NAN; n_cells];
    let mut r = 0usize;
    for (k, cell) in out.iter_mut().enumerate() {
        let x = k as f64 * spacing_m;
        while r < runs.len() && runs[r].end_m <= x {
            r += 1;
        }
        if let Some(run) = runs.get(r)
            && run.start_m <= x
        {
            *cell = value(run.state);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn counts_and_censoring_by_hand() {
        // 1 1 2 2 2 _ 2 1 1 (spacing 10 m): transitions 1->2, 2->1 (after gap); none across the gap.
        let c = [Some(1u32), Some(1), Some(2), Some(2), Some(2), None, Some(2), Some(1), Some(1)];
        let Fit::Fitted { params: m, n_used, .. } = fit_chain(&c, 10.0, 1) else { panic!("not fitted") };
        assert_eq!(n_used, 2);
        assert_eq!(m.states, vec![1, 2]);
        assert_eq!(m.counts, vec![vec![0, 1], vec![1, 0]]);
        assert_eq!(m.exposure_m, vec![40.0, 40.0]);
        assert_eq!(m.mean_length_m, vec![Some(40.0), Some(40.0)]);
        assert_eq!(m.probabilities[0], Some(vec![0.0, 1.0]));
        assert!(!fit_chain(&[Some(1u32); 5], 10.0, 1).is_fitted());
        assert!(!fit_chain::<u32>(&[None; 5], 10.0, 1).is_fitted());
    }

    fn truth() -> MarkovChain<f64> {
        let l = [800.0, 1500.0, 3000.0];
        MarkovChain {
            states: vec![50.0 / 3.6, 70.0 / 3.6, 90.0 / 3.6],
            counts: vec![vec![0; 3]; 3],
            probabilities: vec![Some(vec![0.0, 0.6, 0.4]), Some(vec![0.5, 0.0, 0.5]), Some(vec![0.3, 0.7, 0.0])],
            exposure_m: vec![0.0; 3],
            censored_runs: vec![0; 3],
            intensity_1pm: l.iter().map(|x| Some(1.0 / x)).collect(),
            mean_length_m: l.iter().map(|x| Some(*x)).collect(),
        }
    }

    /// Known truth: 2000 km on a 10 m grid, 5 seeds. Tolerance 4 asymptotic standard errors: the mean length
    /// estimate has relative s.e. 1/sqrt(exits_i), p_ij has s.e. sqrt(p(1-p)/exits_i); the grid adds a
    /// bias below 2 % (runs shorter than a cell vanish), far inside 4 s.e. (~20 %).
    #[test]
    fn known_truth_speed_signs() {
        let t = truth();
        for seed in 1..=5u64 {
            let mut rng = StdRng::seed_from_u64(seed);
            let runs = simulate_chain(&t, 2.0e6, 0, &mut rng).unwrap();
            let g = runs_to_grid(&runs, 10.0, 200_000, |s| s);
            let Fit::Fitted { params: m, .. } = fit_speed_signs(&g, 10.0, 1) else { panic!("not fitted") };
            assert_eq!(m.states.len(), 3);
            for i in 0..3 {
                assert!((m.states[i] - quantise_speed_limit_mps(t.states[i])).abs() < 1e-12);
                let exits: u64 = m.counts[i].iter().sum();
                let se = t.mean_length_m[i].unwrap() / (exits as f64).sqrt();
                let err = m.mean_length_m[i].unwrap() - t.mean_length_m[i].unwrap();
                assert!(err.abs() < 4.0 * se, "seed {seed} state {i}: L_m err {err} se {se}");
                let (pe, pt) = (m.probabilities[i].clone().unwrap(), t.probabilities[i].clone().unwrap());
                for j in 0..3 {
                    let se = (pt[j] * (1.0 - pt[j]) / exits as f64).sqrt();
                    assert!((pe[j] - pt[j]).abs() <= 4.0 * se + 1e-12, "seed {seed} p[{i}][{j}]");
                }
                assert_eq!(m.counts[i][i], 0);
            }
        }
    }

    /// Known truth for the generic chain on codes (ground type): two states, p = 1 (hollow), mean lengths
    /// 2 km and 500 m, 3000 km on a 25 m grid with NaN gaps, 3 seeds; tolerance 4 s.e. as above.
    #[test]
    fn known_truth_ground_type_codes_with_gaps() {
        let t = MarkovChain {
            states: vec![3u32, 7],
            counts: vec![vec![0; 2]; 2],
            probabilities: vec![Some(vec![0.0, 1.0]), Some(vec![1.0, 0.0])],
            exposure_m: vec![0.0; 2],
            censored_runs: vec![0; 2],
            intensity_1pm: vec![Some(1.0 / 2000.0), Some(1.0 / 500.0)],
            mean_length_m: vec![Some(2000.0), Some(500.0)],
        };
        for seed in 3..6u64 {
            let mut rng = StdRng::seed_from_u64(seed);
            let runs = simulate_chain(&t, 3.0e6, 1, &mut rng).unwrap();
            let mut g = runs_to_grid(&runs, 25.0, 120_000, f64::from);
            for k in (0..g.len()).step_by(10_000) {
                g[k] = f64::NAN;
            }
            let Fit::Fitted { params: m, .. } = fit_code_chain(&g, 25.0, 1) else { panic!() };
            assert_eq!(m.states, vec![3, 7]);
            assert!(m.censored_runs.iter().sum::<u64>() >= 12);
            for i in 0..2 {
                let exits = m.counts[i][1 - i] as f64;
                let l = t.mean_length_m[i].unwrap();
                assert!((m.mean_length_m[i].unwrap() - l).abs() < 4.0 * l / exits.sqrt(), "seed {seed} state {i}");
            }
        }
        assert!(simulate_chain(&t, 1.0, 5, &mut StdRng::seed_from_u64(0)).is_err());
    }
}
