//! GNSS receiver error model: horizontal noise, slowly varying vertical bias, outages and jumps.
//!
//! Horizontal error per axis: half of the variance white, half an AR(1) with a 20 s time constant, so
//! the radial RMS is `horiz_noise_m`. Vertical: white noise plus an AR(1) bias with time constant
//! `vert_bias_tau_s` and standard deviation `vert_bias_m`. Outages (like tunnels) and multipath jumps
//! are planned up front over the key-on time.

use super::types::{GnssJump, GnssOptions, GnssOutage};
use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

pub(crate) struct GnssNoise {
    ex: f64,
    ey: f64,
    bz: f64,
    o: GnssOptions,
}

fn n01(rng: &mut StdRng) -> f64 {
    StandardNormal.sample(rng)
}

impl GnssNoise {
    pub(crate) fn new(o: GnssOptions, rng: &mut StdRng) -> GnssNoise {
        let s_ar = o.horiz_noise_m / 2.0; // per axis: sigma^2 = h^2/2, half of it AR
        GnssNoise { ex: s_ar * n01(rng), ey: s_ar * n01(rng), bz: o.vert_bias_m * n01(rng), o }
    }

    /// Errors (east, north, up) of the next fix, `dt_s` after the previous one.
    pub(crate) fn next(&mut self, dt_s: f64, rng: &mut StdRng) -> (f64, f64, f64) {
        let s_ar = self.o.horiz_noise_m / 2.0;
        let phi = (-dt_s / 20.0).exp();
        let q = (1.0 - phi * phi).sqrt();
        self.ex = phi * self.ex + q * s_ar * n01(rng);
        self.ey = phi * self.ey + q * s_ar * n01(rng);
        let phz = (-dt_s / self.o.vert_bias_tau_s.max(1.0)).exp();
        self.bz = phz * self.bz + (1.0 - phz * phz).sqrt() * self.o.vert_bias_m * n01(rng);
        (self.ex + s_ar * n01(rng), self.ey + s_ar * n01(rng), self.bz + self.o.vert_noise_m * n01(rng))
    }
}

/// Picks a time in the key-on intervals (uniform over key-on time), keeping `margin_ns` to the end.
fn pick_time(on: &[(u64, u64)], margin_ns: u64, rng: &mut StdRng) -> Option<u64> {
    let usable: Vec<(u64, u64)> =
        on.iter().filter(|(a, b)| b.saturating_sub(*a) > margin_ns + 60_000_000_000).map(|&(a, b)| (a + 30_000_000_000, b - margin_ns)).collect();
    let total: u64 = usable.iter().map(|(a, b)| b - a).sum();
    if total == 0 {
        return None;
    }
    let mut x = rng.random_range(0..total);
    for (a, b) in usable {
        if x < b - a {
            return Some(a + x);
        }
        x -= b - a;
    }
    None
}

pub(crate) fn plan(o: &GnssOptions, on: &[(u64, u64)], rng: &mut StdRng) -> (Vec<GnssOutage>, Vec<GnssJump>) {
    let on_h: f64 = on.iter().map(|(a, b)| (b - a) as f64 / 3.6e12).sum();
    let n_out = o.min_dropouts.max((o.dropouts_per_hour * on_h).round() as usize);
    let mut outages: Vec<GnssOutage> = Vec::new();
    let (dmin, dmax) = (o.dropout_s.0.min(o.dropout_s.1), o.dropout_s.0.max(o.dropout_s.1));
    for _ in 0..n_out {
        for _try in 0..20 {
            let dur_ns = (rng.random_range(dmin..=dmax) * 1e9) as u64;
            let Some(t) = pick_time(on, dur_ns, rng) else { break };
            let end = t + dur_ns;
            if outages.iter().any(|g| t < g.end_ns + 30_000_000_000 && end + 30_000_000_000 > g.start_ns) {
                continue;
            }
            outages.push(GnssOutage { start_ns: t, end_ns: end, silent: rng.random_bool(0.5) });
            break;
        }
    }
    outages.sort_by_key(|g| g.start_ns);
    let (jmin, jmax) = (o.jumps.0.min(o.jumps.1), o.jumps.0.max(o.jumps.1));
    let n_jumps = rng.random_range(jmin..=jmax);
    let mut jumps: Vec<GnssJump> = Vec::new();
    for _ in 0..n_jumps {
        for _try in 0..20 {
            let Some(t) = pick_time(on, 10_000_000_000, rng) else { break };
            if outages.iter().any(|g| t + 10_000_000_000 > g.start_ns && t < g.end_ns + 10_000_000_000) {
                continue;
            }
            let mag = rng.random_range(o.jump_m.0.min(o.jump_m.1)..=o.jump_m.0.max(o.jump_m.1));
            let dir: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            jumps.push(GnssJump { start_ns: t, n_fixes: rng.random_range(1..=3), east_m: mag * dir.cos(), north_m: mag * dir.sin() });
            break;
        }
    }
    jumps.sort_by_key(|j| j.start_ns);
    (outages, jumps)
}
