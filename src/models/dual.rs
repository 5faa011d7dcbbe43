//! Forward-mode automatic differentiation for the exact-likelihood fits: [`Dual`] carries a value
//! and its gradient with respect to `N` parameters, so one pass of the Kalman filter of
//! [`crate::models::kalman`] gives the likelihood and its exact gradient (instead of 2 N passes of
//! central differences). [`Real`] is the scalar interface the filter is written against; `f64` is
//! the plain (value-only) instance.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// `[f(0), .., f(N - 1)]` by a plain loop (`std::array::from_fn` is not always inlined, and its
/// copies dominated the filter's time).
#[inline(always)]
fn each<const N: usize>(f: impl Fn(usize) -> f64) -> [f64; N] {
    let mut d = [0.0; N];
    for k in 0..N {
        d[k] = f(k);
    }
    d
}

/// The arithmetic the filter, the stationarity transform and the Lyapunov solve need.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Add<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    /// A constant (zero derivative).
    fn cst(v: f64) -> Self;
    /// The value.
    fn val(self) -> f64;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Whether the value and every derivative are exactly 0.
    fn is_zero(self) -> bool;
    /// (Largest |derivative component| of `self - other`, largest |derivative component| of `self`);
    /// (0, 0) for `f64`, which has none.
    fn deriv_dev(self, other: Self) -> (f64, f64);
}

impl Real for f64 {
    #[inline(always)]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn val(self) -> f64 {
        self
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline(always)]
    fn deriv_dev(self, _: Self) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// A value `v` with its partial derivatives `d[k]` = dv / dx_k.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// Value.
    pub v: f64,
    /// Gradient.
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// The k-th independent variable with value `v` (derivative e_k).
    pub fn var(v: f64, k: usize) -> Self {
        let mut d = [0.0; N];
        d[k] = 1.0;
        Dual { v, d }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Dual { v: self.v + o.v, d: each(|k| self.d[k] + o.d[k]) }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Dual { v: self.v - o.v, d: each(|k| self.d[k] - o.d[k]) }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline(always)]
    #[allow(clippy::suspicious_arithmetic_impl)] // the product rule
    fn mul(self, o: Self) -> Self {
        Dual { v: self.v * o.v, d: each(|k| self.d[k] * o.v + self.v * o.d[k]) }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    #[allow(clippy::suspicious_arithmetic_impl)] // the quotient rule
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.v;
        let v = self.v * inv;
        Dual { v, d: each(|k| (self.d[k] - v * o.d[k]) * inv) }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Dual { v: -self.v, d: each(|k| -self.d[k]) }
    }
}

impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Dual { v: self.v + o, d: self.d }
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        Dual { v: self.v * o, d: each(|k| self.d[k] * o) }
    }
}

impl<const N: usize> AddAssign for Dual<N> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const N: usize> SubAssign for Dual<N> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<const N: usize> MulAssign for Dual<N> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const N: usize> Real for Dual<N> {
    #[inline(always)]
    fn cst(v: f64) -> Self {
        Dual { v, d: [0.0; N] }
    }
    #[inline(always)]
    fn val(self) -> f64 {
        self.v
    }
    #[inline(always)]
    fn ln(self) -> Self {
        let inv = 1.0 / self.v;
        Dual { v: self.v.ln(), d: each(|k| self.d[k] * inv) }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        let h = 0.5 / s;
        Dual { v: s, d: each(|k| self.d[k] * h) }
    }
    fn is_zero(self) -> bool {
        self.v == 0.0 && self.d.iter().all(|x| *x == 0.0)
    }
    fn deriv_dev(self, o: Self) -> (f64, f64) {
        let mut dev = 0.0f64;
        let mut scale = 0.0f64;
        for k in 0..N {
            dev = dev.max((self.d[k] - o.d[k]).abs());
            scale = scale.max(self.d[k].abs());
        }
        (dev, scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_a_composite() {
        // f(x, y) = ln(x y + 2) / sqrt(x) - y at (1.5, 0.7), against central differences.
        let f = |x: f64, y: f64| (x * y + 2.0).ln() / x.sqrt() - y;
        let (x, y) = (Dual::<2>::var(1.5, 0), Dual::<2>::var(0.7, 1));
        let r = ((x * y + 2.0).ln() / x.sqrt()) - y;
        let h = 1e-6;
        let gx = (f(1.5 + h, 0.7) - f(1.5 - h, 0.7)) / (2.0 * h);
        let gy = (f(1.5, 0.7 + h) - f(1.5, 0.7 - h)) / (2.0 * h);
        assert!((r.v - f(1.5, 0.7)).abs() < 1e-15);
        // Central differences at h = 1e-6 are accurate to about 1e-10 here.
        assert!((r.d[0] - gx).abs() < 1e-9 && (r.d[1] - gy).abs() < 1e-9, "{r:?} {gx} {gy}");
    }
}
