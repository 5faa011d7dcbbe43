//! Refusing sOC documents no simulator should run on: every fitted model's parameters are checked
//! (finite, variances >= 0, |phi| < 1 for the AR(1) models, probabilities in [0, 1] with rows summing to
//! 1, positive intensities and scales, ascending uniform bounds), and the first violation is reported
//! with its field path, e.g. `road.per_road_type[1].topography.phi: 1.2 is not < 1 in magnitude`.
//! Models reported `not_fitted` are not checked (they stay absent in the dOCs).
//!
//! JSON syntax errors (including `NaN`, which is not JSON) come from `serde_json` with a line and
//! column; [`json_error_field`] names the key being read there.

use super::SynthError;
use crate::models::fit::Fit as WFit;
use crate::models::mission::MissionSoc;
use crate::models::road::curviness::Curviness;
use crate::models::road::events::{PointEventModel, UniformBounds};
use crate::models::road::markov::MarkovChain;
use crate::models::road::{Fit, RoadSoc};
use crate::models::traffic::TrafficSoc;
use crate::models::weather::WeatherSoc;

/// Tolerance on a probability row's sum (rows are written with 17 significant digits).
pub const PROB_SUM_TOL: f64 = 1e-6;

struct V {
    err: Option<SynthError>,
}

impl V {
    fn fail(&mut self, field: String, detail: String) {
        if self.err.is_none() {
            self.err = Some(SynthError::Invalid { field, detail });
        }
    }
    fn finite(&mut self, f: &str, x: f64) -> bool {
        if x.is_finite() {
            return true;
        }
        self.fail(f.to_string(), format!("{x} is not a finite number"));
        false
    }
    fn nonneg(&mut self, f: &str, x: f64) {
        if self.finite(f, x) && x < 0.0 {
            self.fail(f.to_string(), format!("{x} is negative (a variance, scale or count cannot be)"));
        }
    }
    fn positive(&mut self, f: &str, x: f64) {
        if self.finite(f, x) && x <= 0.0 {
            self.fail(f.to_string(), format!("{x} must be > 0"));
        }
    }
    fn phi(&mut self, f: &str, x: f64) {
        if self.finite(f, x) && x.abs() >= 1.0 {
            self.fail(f.to_string(), format!("{x} is not < 1 in magnitude (the AR(1) would not be stationary)"));
        }
    }
    fn prob(&mut self, f: &str, x: f64) {
        if self.finite(f, x) && !(0.0..=1.0).contains(&x) {
            self.fail(f.to_string(), format!("{x} is not a probability in [0, 1]"));
        }
    }
    fn row(&mut self, f: &str, row: &[f64]) {
        for (j, &p) in row.iter().enumerate() {
            self.prob(&format!("{f}[{j}]"), p);
        }
        let s: f64 = row.iter().sum();
        if self.err.is_none() && (s - 1.0).abs() > PROB_SUM_TOL {
            self.fail(f.to_string(), format!("probabilities sum to {s}, not 1"));
        }
    }
    fn chain<S: Copy + Into<f64>>(&mut self, f: &str, c: &MarkovChain<S>) {
        let n = c.states.len();
        for (what, len) in [
            ("counts", c.counts.len()),
            ("probabilities", c.probabilities.len()),
            ("exposure_m", c.exposure_m.len()),
            ("intensity_1pm", c.intensity_1pm.len()),
        ] {
            if len != n {
                self.fail(format!("{f}.{what}"), format!("{len} entries for {n} states"));
            }
        }
        for (i, s) in c.states.iter().enumerate() {
            self.finite(&format!("{f}.states[{i}]"), (*s).into());
        }
        for (i, r) in c.probabilities.iter().enumerate() {
            if let Some(r) = r {
                if r.len() != n {
                    self.fail(format!("{f}.probabilities[{i}]"), format!("{} entries for {n} states", r.len()));
                }
                self.row(&format!("{f}.probabilities[{i}]"), r);
            }
        }
        for (i, l) in c.intensity_1pm.iter().enumerate() {
            if let Some(l) = l {
                self.positive(&format!("{f}.intensity_1pm[{i}]"), *l);
            }
        }
        for (i, e) in c.exposure_m.iter().enumerate() {
            self.nonneg(&format!("{f}.exposure_m[{i}]"), *e);
        }
    }
    fn bounds(&mut self, f: &str, b: &Fit<UniformBounds>) {
        if let Some(u) = b.params() {
            self.nonneg(&format!("{f}.min"), u.min);
            self.nonneg(&format!("{f}.max"), u.max);
            if self.err.is_none() && u.max < u.min {
                self.fail(format!("{f}.max"), format!("{} is below min {}", u.max, u.min));
            }
        }
    }
    fn events(&mut self, f: &str, m: &Fit<PointEventModel>) {
        if let Some(m) = m.params() {
            self.nonneg(&format!("{f}.intensity.intensity_1pm"), m.intensity.intensity_1pm);
            if let Some(p) = m.pass.params() {
                self.prob(&format!("{f}.pass.pass_probability"), p.pass_probability);
            }
            self.bounds(&format!("{f}.standstill_s"), &m.standstill_s);
            self.bounds(&format!("{f}.recommended_speed_mps"), &m.recommended_speed_mps);
        }
    }
    fn topo(&mut self, f: &str, t: &Fit<crate::models::road::topography::Topography>) {
        if let Some(t) = t.params() {
            self.positive(&format!("{f}.spacing_m"), t.spacing_m);
            self.phi(&format!("{f}.phi"), t.phi);
            self.nonneg(&format!("{f}.sigma2_e_pct2"), t.sigma2_e_pct2);
            self.nonneg(&format!("{f}.variance_pct2"), t.variance_pct2);
            self.finite(&format!("{f}.mean_pct"), t.mean_pct);
            self.finite(&format!("{f}.c_pct"), t.c_pct);
        }
    }
    fn curv(&mut self, f: &str, c: &Fit<Curviness>) {
        if let Some(c) = c.params() {
            self.positive(&format!("{f}.intensity_1pm"), c.intensity_1pm);
            self.nonneg(&format!("{f}.r_turn_m"), c.r_turn_m);
            self.finite(&format!("{f}.mu_c"), c.mu_c);
            self.nonneg(&format!("{f}.sigma_c"), c.sigma_c);
            self.finite(&format!("{f}.mu_l"), c.mu_l);
            self.nonneg(&format!("{f}.sigma_l"), c.sigma_l);
            self.prob(&format!("{f}.left_fraction"), c.left_fraction);
        }
    }
    fn ar1(&mut self, f: &str, a: &crate::models::ar1::Ar1) {
        self.finite(&format!("{f}.c"), a.c);
        self.phi(&format!("{f}.phi"), a.phi);
        self.nonneg(&format!("{f}.sigma2_e"), a.sigma2_e);
    }
}

fn done(v: V) -> Result<(), SynthError> {
    match v.err {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Check the road sOC (paths under `road.`).
pub fn validate_road(r: &RoadSoc) -> Result<(), SynthError> {
    let mut v = V { err: None };
    v.positive("road.spacing_m", r.spacing_m);
    v.nonneg("road.length_m", r.length_m);
    if let Some(rt) = r.road_type.params() {
        let c = &rt.chain;
        let f = "road.road_type.chain";
        v.chain(
            f,
            &MarkovChain {
                states: c.states.iter().map(|&s| s as f64).collect(),
                counts: c.counts.clone(),
                probabilities: c.probabilities.clone(),
                exposure_m: c.exposure_m.clone(),
                censored_runs: c.censored_runs.clone(),
                intensity_1pm: c.intensity_1pm.clone(),
                mean_length_m: c.mean_length_m.clone(),
            },
        );
        if let Err(e) = rt.classes.validate() {
            v.fail("road.road_type.classes".into(), e.to_string());
        }
        if let Some(&s) = c.states.iter().find(|&&s| s >= rt.classes.len()) {
            v.fail("road.road_type.chain.states".into(), format!("class {s} is not one of the {} classes", rt.classes.len()));
        }
    }
    if let Some(c) = r.speed_signs.params() {
        v.chain("road.speed_signs", c);
        if let Some((i, s)) = c.states.iter().enumerate().find(|(_, s)| **s <= 0.0) {
            v.fail(format!("road.speed_signs.states[{i}]"), format!("speed limit {s} m/s must be > 0"));
        }
    }
    if let Some(c) = r.ground_type.params() {
        v.chain("road.ground_type", c);
    }
    v.events("road.stop_signs", &r.stop_signs);
    v.events("road.give_way", &r.give_way);
    v.events("road.traffic_lights", &r.traffic_lights);
    v.events("road.speed_bumps", &r.speed_bumps);
    v.events("road.unclassified_stops", &r.unclassified_stops);
    v.topo("road.topography", &r.topography);
    v.curv("road.curviness", &r.curviness);
    if let Some(x) = r.roughness.params() {
        v.phi("road.roughness.phi", x.phi);
        v.nonneg("road.roughness.laplace_scale", x.laplace_scale);
        v.finite("road.roughness.c", x.c);
        v.finite("road.roughness.mean", x.mean);
    }
    for (i, p) in r.per_road_type.iter().enumerate() {
        let f = format!("road.per_road_type[{i}]");
        if let Some(c) = p.speed_signs.params() {
            v.chain(&format!("{f}.speed_signs"), c);
        }
        v.events(&format!("{f}.stop_signs"), &p.stop_signs);
        v.events(&format!("{f}.give_way"), &p.give_way);
        v.events(&format!("{f}.traffic_lights"), &p.traffic_lights);
        v.events(&format!("{f}.speed_bumps"), &p.speed_bumps);
        v.topo(&format!("{f}.topography"), &p.topography);
        v.curv(&format!("{f}.curviness"), &p.curviness);
    }
    done(v)
}

/// Check the mission sOC (paths under `mission.`).
pub fn validate_mission(m: &MissionSoc) -> Result<(), SynthError> {
    let mut v = V { err: None };
    if let Some(i) = m.stops.intensity.params() {
        v.nonneg("mission.stops.intensity.intensity_1pm", i.intensity_1pm);
    }
    if let Some(l) = m.stops.duration_lognormal.params() {
        v.finite("mission.stops.duration_lognormal.mu", l.mu);
        v.nonneg("mission.stops.duration_lognormal.sigma", l.sigma);
    }
    if let Some(c) = m.cargo.params() {
        for (i, l) in c.legs.iter().enumerate() {
            if let Some(kg) = l.mass_kg {
                v.positive(&format!("mission.cargo.legs[{i}].mass_kg"), kg);
            }
        }
    }
    if let Some(p) = m.pto.params() {
        v.nonneg("mission.pto.mean_active_power_kw", p.mean_active_power_kw);
        v.nonneg("mission.pto.mean_active_period_s", p.mean_active_period_s);
        if let Some(x) = p.mean_inactive_period_s {
            v.nonneg("mission.pto.mean_inactive_period_s", x);
        }
    }
    done(v)
}

const SEASONS: [&str; 4] = ["djf", "mam", "jja", "son"];

/// Check the weather sOC (paths under `soc.`, as in the weather file).
pub fn validate_weather(w: &WeatherSoc) -> Result<(), SynthError> {
    use crate::models::season::Season;
    let mut v = V { err: None };
    if let Some(s) = w.seasons.params() {
        v.row("soc.seasons.share", &s.share);
    }
    for (name, f) in [("temperature", &w.temperature), ("humidity", &w.humidity)] {
        if let Some(m) = f.params() {
            v.finite(&format!("soc.{name}.deterministic.mean"), m.deterministic.mean);
            v.nonneg(&format!("soc.{name}.deterministic.daily.amplitude"), m.deterministic.daily.amplitude);
            for (k, s) in Season::ALL.iter().enumerate() {
                if let WFit::Fitted { params, .. } = m.residual.get(*s) {
                    v.ar1(&format!("soc.{name}.residual.{}", SEASONS[k]), params);
                }
            }
        }
    }
    if let Some(p) = w.pressure.params() {
        let b = &p.best;
        if b.d > 1 {
            v.fail("soc.pressure.best.d".into(), format!("{} is not 0 or 1", b.d));
        }
        v.nonneg("soc.pressure.best.sigma2_e", b.sigma2_e);
        for (i, a) in b.ar.iter().enumerate() {
            v.finite(&format!("soc.pressure.best.ar[{i}]"), *a);
        }
        if b.ar.len() == 1 {
            v.phi("soc.pressure.best.ar[0]", b.ar[0]);
        }
        for (i, a) in b.ma.iter().enumerate() {
            v.finite(&format!("soc.pressure.best.ma[{i}]"), *a);
        }
        if let Some(m) = b.mean {
            v.finite("soc.pressure.best.mean", m);
        }
    }
    for (k, s) in Season::ALL.iter().enumerate() {
        if let WFit::Fitted { params, .. } = w.precipitation.get(*s) {
            let f = format!("soc.precipitation.{}", SEASONS[k]);
            v.prob(&format!("{f}.occurrence.p_h11"), params.occurrence.p_h11);
            v.prob(&format!("{f}.occurrence.p_h22"), params.occurrence.p_h22);
            if let Some(g) = params.amount.params() {
                v.positive(&format!("{f}.amount.shape"), g.shape);
                v.positive(&format!("{f}.amount.rate"), g.rate);
                v.nonneg(&format!("{f}.amount.lower"), g.lower);
                v.nonneg(&format!("{f}.amount.resolution"), g.resolution);
                if g.sampler().is_err() {
                    v.fail(format!("{f}.amount"), format!("shape {} rate {} lower {}: no Gamma to sample", g.shape, g.rate, g.lower));
                }
            }
        }
        if let WFit::Fitted { params, .. } = w.wind.get(*s) {
            let f = format!("soc.wind.{}", SEASONS[k]);
            v.finite(&format!("{f}.mean_direction_deg"), params.mean_direction_deg);
            let var = &params.var;
            for (i, r) in var.sigma_u.iter().enumerate() {
                v.nonneg(&format!("{f}.var.sigma_u[{i}][{i}]"), r.get(i).copied().unwrap_or(f64::NAN));
            }
            for (i, c) in var.c.iter().enumerate() {
                v.finite(&format!("{f}.var.c[{i}]"), *c);
            }
        }
    }
    done(v)
}

/// Check the traffic sOC (paths under `soc.`).
pub fn validate_traffic(t: &TrafficSoc) -> Result<(), SynthError> {
    use crate::models::season::Season;
    let mut v = V { err: None };
    for (i, rt) in t.road_types.iter().enumerate() {
        if t.road_types[..i].iter().any(|r| r.road_type == rt.road_type) {
            v.fail(format!("soc.road_types[{i}].road_type"), format!("{:?} appears twice", rt.road_type));
        }
        if let WFit::Fitted { params, .. } = &rt.fundamental {
            let f = format!("soc.road_types[{i}].fundamental");
            v.positive(&format!("{f}.free_flow_speed_kmph"), params.free_flow_speed_kmph);
            v.positive(&format!("{f}.jam_density_veh_per_km"), params.jam_density_veh_per_km);
        }
        if let Some(c) = &rt.diagrams {
            if let Some(k) = c.chosen
                && !c.candidates.iter().any(|x| x.kind == k && x.fit.is_fitted())
            {
                v.fail(format!("soc.road_types[{i}].diagrams.chosen"), format!("{} has no fitted candidate", k.name()));
            }
            for (j, cand) in c.candidates.iter().enumerate() {
                if let WFit::Fitted { params, .. } = &cand.fit {
                    if params.diagram.kind() != cand.kind {
                        v.fail(
                            format!("soc.road_types[{i}].diagrams.candidates[{j}].fit.params.diagram.kind"),
                            format!("is not {}", cand.kind.name()),
                        );
                    }
                    for (name, x) in params.diagram.named_params() {
                        v.positive(&format!("soc.road_types[{i}].diagrams.candidates[{j}].fit.params.diagram.{name}"), x);
                    }
                }
            }
        }
        let mut models = vec![(format!("soc.road_types[{i}].density"), &rt.density)];
        for (j, l) in rt.per_speed_limit.iter().enumerate() {
            v.positive(&format!("soc.road_types[{i}].per_speed_limit[{j}].speed_limit_kmph"), l.speed_limit_kmph);
            if rt.per_speed_limit[..j].iter().any(|x| x.speed_limit_kmph == l.speed_limit_kmph) {
                v.fail(format!("soc.road_types[{i}].per_speed_limit[{j}].speed_limit_kmph"), format!("{} km/h appears twice", l.speed_limit_kmph));
            }
            models.push((format!("soc.road_types[{i}].per_speed_limit[{j}].density"), &l.density));
        }
        for (base, density) in models {
            for (k, s) in Season::ALL.iter().enumerate() {
                if let WFit::Fitted { params, .. } = density.get(*s) {
                    let f = format!("{base}.{}", SEASONS[k]);
                    v.finite(&format!("{f}.deterministic.mean"), params.deterministic.mean);
                    v.ar1(&format!("{f}.residual"), &params.residual);
                    v.positive(&format!("{f}.step_h"), params.step_h);
                }
            }
        }
    }
    done(v)
}

/// The JSON key being read at a `serde_json` error (`"key"` nearest before its line and column), to name
/// the field in a syntax or type error.
pub fn json_error_field(text: &str, e: &serde_json::Error) -> Option<String> {
    let (line, col) = (e.line(), e.column());
    if line == 0 {
        return None;
    }
    let mut off = 0usize;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            off += col.min(l.len());
            break;
        }
        off += l.len();
    }
    let head = &text[..off.min(text.len())];
    let colon = head.rfind("\":")?;
    let start = head[..colon].rfind('"')?;
    Some(head[start + 1..colon].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_field_of_a_nan() {
        let text = "{\n  \"a\": 1,\n  \"phi\": NaN\n}";
        let e = serde_json::from_str::<serde_json::Value>(text).unwrap_err();
        assert_eq!(json_error_field(text, &e).as_deref(), Some("phi"));
    }
}
