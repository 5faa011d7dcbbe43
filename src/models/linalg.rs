//! Small linear-algebra helpers on top of faer 0.24 (least squares, spectral radius).

use faer::prelude::*;
use faer::{Mat, MatRef};

/// Least-squares solution of `a x = b` by Householder QR (faer), with a rank check: returns `None` when
/// a diagonal element of R is below `1e-12 * max |R_jj|` (collinear or constant columns), or when the
/// system has fewer rows than columns.
pub fn lstsq(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Option<Mat<f64>> {
    let (m, n) = (a.nrows(), a.ncols());
    if m < n || n == 0 || b.nrows() != m {
        return None;
    }
    let qr = a.qr();
    let r = qr.thin_R();
    let dmax = (0..n).map(|j| r[(j, j)].abs()).fold(0.0, f64::max);
    if !(dmax > 0.0) || (0..n).any(|j| !(r[(j, j)].abs() > 1e-12 * dmax)) {
        return None;
    }
    let x = qr.solve_lstsq(b);
    if x.col_iter().all(|c| c.iter().all(|v| v.is_finite())) { Some(x) } else { None }
}

/// Largest modulus of the eigenvalues of a square matrix (`None` if the eigen solver fails).
pub fn spectral_radius(m: MatRef<'_, f64>) -> Option<f64> {
    let ev = m.eigenvalues().ok()?;
    Some(ev.iter().map(|z| z.re.hypot(z.im)).fold(0.0, f64::max))
}

/// Cholesky factor L (lower) of a symmetric positive-definite matrix, or `None`.
pub fn cholesky_lower(m: MatRef<'_, f64>) -> Option<Mat<f64>> {
    let llt = m.llt(faer::Side::Lower).ok()?;
    Some(llt.L().to_owned())
}

/// Copy a faer matrix into row-major nested vectors (for serialisation).
pub fn to_rows(m: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lstsq_and_rank() {
        let a = Mat::from_fn(4, 2, |i, j| if j == 0 { 1.0 } else { i as f64 });
        let b = Mat::from_fn(4, 1, |i, _| 2.0 + 3.0 * i as f64);
        let x = lstsq(a.as_ref(), b.as_ref()).unwrap();
        assert!((x[(0, 0)] - 2.0).abs() < 1e-12 && (x[(1, 0)] - 3.0).abs() < 1e-12);
        let c = Mat::from_fn(4, 2, |_, _| 1.0);
        assert!(lstsq(c.as_ref(), b.as_ref()).is_none());
        let comp = Mat::from_fn(2, 2, |i, j| [[0.5, 0.3], [1.0, 0.0]][i][j]);
        let rho = spectral_radius(comp.as_ref()).unwrap();
        assert!((rho - (0.25 + (0.0625f64 + 0.3).sqrt())).abs() < 1e-12);
        let spd = Mat::from_fn(2, 2, |i, j| [[4.0, 2.0], [2.0, 3.0]][i][j]);
        let l = cholesky_lower(spd.as_ref()).unwrap();
        assert!((l[(0, 0)] - 2.0).abs() < 1e-14 && (l[(1, 0)] - 1.0).abs() < 1e-14);
    }
}
