//! Minimisers of the exact-likelihood fits: BFGS with a backtracking (Armijo) line search, with
//! central-difference gradients ([`bfgs`]) or with the objective's own exact gradient
//! ([`bfgs_grad`], e.g. the Kalman filter's derivative recursion of
//! [`crate::models::kalman::filter_grad`]). Both share one iteration ([`minimise`]).

/// Result of [`bfgs`].
#[derive(Clone, Debug, PartialEq)]
pub struct Minimum {
    /// Arg-min found.
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub f: f64,
    /// Iterations performed.
    pub iterations: usize,
    /// Whether a stopping test (gradient or stalled progress) was met before `max_iter`.
    pub converged: bool,
}

fn grad(f: &mut impl FnMut(&[f64]) -> f64, x: &[f64], h: f64) -> Vec<f64> {
    let mut xp = x.to_vec();
    (0..x.len())
        .map(|i| {
            let hi = h * (1.0 + x[i].abs());
            xp[i] = x[i] + hi;
            let fp = f(&xp);
            xp[i] = x[i] - hi;
            let fm = f(&xp);
            xp[i] = x[i];
            (fp - fm) / (2.0 * hi)
        })
        .collect()
}

/// What [`minimise`] asks of an objective.
trait Oracle {
    /// The value at a trial point, with the gradient when it comes at no extra cost.
    fn value(&mut self, x: &[f64]) -> (f64, Option<Vec<f64>>);
    /// The gradient at an accepted point whose [`Oracle::value`] gave none.
    fn gradient(&mut self, x: &[f64]) -> Vec<f64>;
}

/// Value only; gradients by central differences with relative step 1e-6.
struct CentralDifferences<F>(F);

impl<F: FnMut(&[f64]) -> f64> Oracle for CentralDifferences<F> {
    fn value(&mut self, x: &[f64]) -> (f64, Option<Vec<f64>>) {
        ((self.0)(x), None)
    }
    fn gradient(&mut self, x: &[f64]) -> Vec<f64> {
        grad(&mut self.0, x, 1e-6)
    }
}

/// Value and exact gradient in one call.
struct Exact<F>(F);

impl<F: FnMut(&[f64]) -> (f64, Vec<f64>)> Oracle for Exact<F> {
    fn value(&mut self, x: &[f64]) -> (f64, Option<Vec<f64>>) {
        let (f, g) = (self.0)(x);
        (f, Some(g))
    }
    fn gradient(&mut self, x: &[f64]) -> Vec<f64> {
        (self.0)(x).1
    }
}

/// Minimise `f` from `x0` by BFGS. Non-finite objective values are treated as +inf by the line search
/// (so `f` may return NaN outside its domain). Stops when the largest gradient component is below
/// `gtol`, or when 3 successive iterations lower f by less than 1e-15 (1 + |f|).
pub fn bfgs(f: impl FnMut(&[f64]) -> f64, x0: &[f64], gtol: f64, max_iter: usize) -> Minimum {
    minimise(&mut CentralDifferences(f), x0, gtol, max_iter)
}

/// Minimise `f` from `x0` by BFGS with the exact gradient: `fg(x)` returns (f(x), grad f(x)). The
/// line search evaluates both at every trial point (the gradient comes with the value in forward
/// mode, and the first trial step is usually accepted); a trial point with a non-finite gradient is
/// rejected like one with a non-finite value. Stopping tests as [`bfgs`].
pub fn bfgs_grad(fg: impl FnMut(&[f64]) -> (f64, Vec<f64>), x0: &[f64], gtol: f64, max_iter: usize) -> Minimum {
    minimise(&mut Exact(fg), x0, gtol, max_iter)
}

/// The BFGS iteration shared by [`bfgs`] and [`bfgs_grad`]: quasi-Newton direction, backtracking
/// Armijo line search (c = 1e-4, halving, at most 60 trials), inverse-Hessian update, and the
/// gradient and stall tests.
fn minimise(o: &mut impl Oracle, x0: &[f64], gtol: f64, max_iter: usize) -> Minimum {
    let n = x0.len();
    let mut x = x0.to_vec();
    let (mut fx, g0) = o.value(&x);
    if n == 0 || !fx.is_finite() {
        return Minimum { x, f: fx, iterations: 0, converged: n == 0 };
    }
    let mut g = match g0 {
        // An exact gradient that is not finite at the start: nothing to descend along.
        Some(g) if g.iter().any(|v| !v.is_finite()) => return Minimum { x, f: fx, iterations: 0, converged: false },
        Some(g) => g,
        None => o.gradient(&x),
    };
    let mut hinv = identity(n);
    let mut stall = 0;
    for it in 0..max_iter {
        if g.iter().all(|v| v.abs() < gtol) {
            return Minimum { x, f: fx, iterations: it, converged: true };
        }
        let (d, slope) = direction(&mut hinv, &g);
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..60 {
            let xn: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + step * b).collect();
            let (fnew, gn) = o.value(&xn);
            if fnew.is_finite() && fnew <= fx + 1e-4 * step * slope && gn.as_ref().is_none_or(|g| g.iter().all(|v| v.is_finite())) {
                accepted = Some((xn, fnew, gn));
                break;
            }
            step *= 0.5;
        }
        let Some((xn, fnew, gn)) = accepted else {
            // No decrease possible along d: at the numerical optimum.
            return Minimum { x, f: fx, iterations: it, converged: true };
        };
        let gn = gn.unwrap_or_else(|| o.gradient(&xn));
        update_inverse_hessian(&mut hinv, &x, &xn, &g, &gn);
        let dec = fx - fnew;
        x = xn;
        g = gn;
        fx = fnew;
        if dec < 1e-15 * (1.0 + fx.abs()) {
            stall += 1;
            if stall >= 3 {
                return Minimum { x, f: fx, iterations: it + 1, converged: true };
            }
        } else {
            stall = 0;
        }
    }
    Minimum { x, f: fx, iterations: max_iter, converged: false }
}

fn identity(n: usize) -> Vec<Vec<f64>> {
    (0..n).map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect()
}

/// The quasi-Newton direction -H g and its slope g'd; when it is not a descent direction, H is reset
/// to the identity (steepest descent).
fn direction(hinv: &mut Vec<Vec<f64>>, g: &[f64]) -> (Vec<f64>, f64) {
    let n = g.len();
    let d: Vec<f64> = (0..n).map(|i| -(0..n).map(|j| hinv[i][j] * g[j]).sum::<f64>()).collect();
    let slope: f64 = d.iter().zip(g).map(|(a, b)| a * b).sum();
    if slope < 0.0 {
        return (d, slope);
    }
    *hinv = identity(n);
    (g.iter().map(|v| -v).collect(), -g.iter().map(|v| v * v).sum::<f64>())
}

/// BFGS update of the inverse Hessian from the step x -> xn and the gradient change g -> gn
/// (skipped when the curvature s'y is not positive).
fn update_inverse_hessian(hinv: &mut [Vec<f64>], x: &[f64], xn: &[f64], g: &[f64], gn: &[f64]) {
    let n = x.len();
    let s: Vec<f64> = xn.iter().zip(x).map(|(a, b)| a - b).collect();
    let y: Vec<f64> = gn.iter().zip(g).map(|(a, b)| a - b).collect();
    let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
    if sy > 1e-300 {
        let hy: Vec<f64> = (0..n).map(|i| (0..n).map(|j| hinv[i][j] * y[j]).sum()).collect();
        let yhy: f64 = y.iter().zip(&hy).map(|(a, b)| a * b).sum();
        let rho = 1.0 / sy;
        for i in 0..n {
            for j in 0..n {
                hinv[i][j] += rho * ((1.0 + rho * yhy) * s[i] * s[j] - hy[i] * s[j] - s[i] * hy[j]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosenbrock() {
        let m = bfgs(|x| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2), &[-1.2, 1.0], 1e-9, 1000);
        assert!(m.converged);
        assert!((m.x[0] - 1.0).abs() < 1e-5 && (m.x[1] - 1.0).abs() < 1e-5, "{m:?}");
        let fg = |x: &[f64]| {
            let f = (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
            let g0 = -2.0 * (1.0 - x[0]) - 400.0 * x[0] * (x[1] - x[0] * x[0]);
            (f, vec![g0, 200.0 * (x[1] - x[0] * x[0])])
        };
        let m = bfgs_grad(fg, &[-1.2, 1.0], 1e-9, 1000);
        assert!(m.converged);
        // With the exact gradient the minimum is found to the gradient tolerance: |x - 1| ~ 1e-9.
        assert!((m.x[0] - 1.0).abs() < 1e-7 && (m.x[1] - 1.0).abs() < 1e-7, "{m:?}");
    }
}
