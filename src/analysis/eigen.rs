//! Eigenvalues of a real square matrix, in bounded time: the one eigen solver of the crate.
//!
//! nalgebra's Schur iteration runs until it converges, and on some matrices it never does (a
//! ring of four integrators — a signed permutation matrix, every eigenvalue of one modulus —
//! cycles forever: its Francis shifts have no exceptional shift, and its deflation test is
//! relative to the diagonal, which is zero there). So nalgebra is asked for a Schur form with an
//! iteration cap; when it gives up, the matrix is balanced, reduced to Hessenberg form and
//! handed to a capped double-shift QR with exceptional shifts (EISPACK's `hqr`); when that gives
//! up too, the caller gets an [`EigenError`], never a hang.

use nalgebra::{Complex, DMatrix, Schur};
use std::fmt;

/// Why the eigenvalues of a matrix are not available.
#[derive(Clone, Debug, PartialEq)]
pub enum EigenError {
    /// An entry of the matrix is NaN or infinite.
    NonFinite {
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// Neither QR iteration converged within its cap.
    NoConvergence {
        /// The matrix's order.
        n: usize,
        /// The iterations spent.
        iterations: usize,
    },
}

impl fmt::Display for EigenError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            EigenError::NonFinite { row, col, value } => write!(
                f,
                "the linear model's A matrix has a non-finite entry ({value} at row {}, column {}), \
                 so it has no eigenvalues",
                row + 1,
                col + 1
            ),
            EigenError::NoConvergence { n, iterations } => write!(
                f,
                "the eigenvalues of the {n}-state linear model did not converge in {iterations} QR \
                 iterations (with balancing and exceptional shifts), so they are not available"
            ),
        }
    }
}

impl std::error::Error for EigenError {}

/// QR sweeps allowed per eigenvalue, as in LAPACK's `dlahqr` (exceptional shifts at 10 and 20).
const SWEEPS_PER_EIGENVALUE: usize = 30;

/// The eigenvalues of the square matrix `a`, in no particular order; conjugate pairs exact.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, EigenError> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "eigenvalues of a non-square matrix");
    for col in 0..n {
        for row in 0..n {
            let value = a[(row, col)];
            if !value.is_finite() {
                return Err(EigenError::NonFinite { row, col, value });
            }
        }
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    // nalgebra converges in a few sweeps per eigenvalue when it converges at all; a third of
    // the fallback's allowance keeps a failed attempt cheap.
    let cap = SWEEPS_PER_EIGENVALUE / 3 * n.max(10);
    // The tolerance nalgebra's own `complex_eigenvalues` uses, so results are unchanged where it
    // converges.
    if let Some(s) = Schur::try_new(a.clone(), f64::EPSILON, cap) {
        return Ok(s.complex_eigenvalues().iter().copied().collect());
    }
    qr_fallback(a)
}

/// Balancing, Hessenberg reduction and the capped shifted QR: what [`eigenvalues`] falls back
/// to. Public so that it can be tested on matrices nalgebra does solve.
pub fn qr_fallback(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, EigenError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut m = a.clone();
    balance(&mut m);
    let h = nalgebra::linalg::Hessenberg::new(m).unpack_h();
    hqr(h)
}

/// Parlett–Reinsch balancing by powers of two (exact in floating point): a similarity that
/// makes each row and column norm comparable, so rounding in the QR is relative to the matrix.
fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    // Each pass changes scales by powers of 2; convergence is quick, but bounded regardless.
    for _ in 0..64 {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                c += a[(j, i)].abs();
                r += a[(i, j)].abs();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 && f < 1e150 {
                f *= 2.0;
                c *= 4.0;
            }
            while c > r * 2.0 && f > 1e-150 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
}

/// The eigenvalues of an upper Hessenberg matrix by the implicit double-shift QR of EISPACK's
/// `hqr` (after Numerical Recipes, 3rd ed., §11.6.3), at most 30 sweeps per eigenvalue.
fn hqr(mut a: DMatrix<f64>) -> Result<Vec<Complex<f64>>, EigenError> {
    let n = a.nrows();
    let eps = f64::EPSILON;
    let mut w = vec![Complex::new(0.0, 0.0); n];
    let mut anorm = 0.0;
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            anorm += a[(i, j)].abs();
        }
    }
    if anorm == 0.0 {
        return Ok(w);
    }
    let mut iterations = 0;
    // `nn` is the last row of the active block, as a signed index so that it can pass below 0.
    let mut nn = n as isize - 1;
    let mut t = 0.0;
    while nn >= 0 {
        let mut its = 0;
        loop {
            let nu = nn as usize;
            // Look for a negligible subdiagonal element; rows l..=nn form the active block.
            let mut l = nu;
            while l > 0 {
                let mut s = a[(l - 1, l - 1)].abs() + a[(l, l)].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[(l, l - 1)].abs() <= eps * s {
                    a[(l, l - 1)] = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = a[(nu, nu)];
            if l == nu {
                // One root found.
                w[nu] = Complex::new(x + t, 0.0);
                nn -= 1;
            } else {
                let mut y = a[(nu - 1, nu - 1)];
                let mut ww = a[(nu, nu - 1)] * a[(nu - 1, nu)];
                if l == nu - 1 {
                    // Two roots found: the 2 × 2 block's, real or a conjugate pair.
                    let p = 0.5 * (y - x);
                    let q = p * p + ww;
                    let z = q.abs().sqrt();
                    x += t;
                    if q >= 0.0 {
                        let z = p + z.copysign(p);
                        w[nu - 1] = Complex::new(x + z, 0.0);
                        w[nu] = Complex::new(if z != 0.0 { x - ww / z } else { x + z }, 0.0);
                    } else {
                        w[nu] = Complex::new(x + p, -z);
                        w[nu - 1] = Complex::new(x + p, z);
                    }
                    nn -= 2;
                } else {
                    if its == SWEEPS_PER_EIGENVALUE {
                        return Err(EigenError::NoConvergence { n, iterations });
                    }
                    if its == 10 || its == 20 {
                        // Exceptional shift: breaks the cycles of the Francis shift.
                        t += x;
                        for i in 0..=nu {
                            a[(i, i)] -= x;
                        }
                        let s = a[(nu, nu - 1)].abs() + a[(nu - 1, nu - 2)].abs();
                        x = 0.75 * s;
                        y = x;
                        ww = -0.4375 * s * s;
                    }
                    its += 1;
                    iterations += 1;
                    sweep(&mut a, l, nu, x, y, ww);
                }
            }
            if nn < 0 || l + 1 >= nn as usize {
                break;
            }
        }
    }
    Ok(w)
}

/// One implicit double-shift QR sweep over rows `l..=nn` with shifts given by their sum
/// `x + y` and product `x·y − w`.
fn sweep(a: &mut DMatrix<f64>, l: usize, nn: usize, x: f64, y: f64, w: f64) {
    let eps = f64::EPSILON;
    // Find two consecutive small subdiagonal elements: the sweep starts at row m.
    let mut m = nn - 2;
    let (m, mut p, mut q, mut r) = loop {
        let z = a[(m, m)];
        let rr = x - z;
        let s = y - z;
        let p = (rr * s - w) / a[(m + 1, m)] + a[(m, m + 1)];
        let q = a[(m + 1, m + 1)] - z - rr - s;
        let r = a[(m + 2, m + 1)];
        let s = p.abs() + q.abs() + r.abs();
        let (p, q, r) = (p / s, q / s, r / s);
        if m == l {
            break (m, p, q, r);
        }
        let u = a[(m, m - 1)].abs() * (q.abs() + r.abs());
        let v = p.abs() * (a[(m - 1, m - 1)].abs() + z.abs() + a[(m + 1, m + 1)].abs());
        if u <= eps * v {
            break (m, p, q, r);
        }
        m -= 1;
    };
    for i in m..nn - 1 {
        a[(i + 2, i)] = 0.0;
        if i != m {
            a[(i + 2, i - 1)] = 0.0;
        }
    }
    // Chase the bulge down with 3 × 3 Householder reflections.
    let mut xk = 0.0;
    for k in m..nn {
        if k != m {
            p = a[(k, k - 1)];
            q = a[(k + 1, k - 1)];
            r = if k + 1 != nn { a[(k + 2, k - 1)] } else { 0.0 };
            xk = p.abs() + q.abs() + r.abs();
            if xk != 0.0 {
                p /= xk;
                q /= xk;
                r /= xk;
            }
        }
        let s = (p * p + q * q + r * r).sqrt().copysign(p);
        if s == 0.0 {
            continue;
        }
        if k == m {
            if l != m {
                a[(k, k - 1)] = -a[(k, k - 1)];
            }
        } else {
            a[(k, k - 1)] = -s * xk;
        }
        p += s;
        let (hx, hy, hz) = (p / s, q / s, r / s);
        let (q, r) = (q / p, r / p);
        for j in k..=nn {
            let mut p = a[(k, j)] + q * a[(k + 1, j)];
            if k + 1 != nn {
                p += r * a[(k + 2, j)];
                a[(k + 2, j)] -= p * hz;
            }
            a[(k + 1, j)] -= p * hy;
            a[(k, j)] -= p * hx;
        }
        let mmin = nn.min(k + 3);
        for i in l..=mmin {
            let mut p = hx * a[(i, k)] + hy * a[(i, k + 1)];
            if k + 1 != nn {
                p += hz * a[(i, k + 2)];
                a[(i, k + 2)] -= p * r;
            }
            a[(i, k + 1)] -= p * q;
            a[(i, k)] -= p;
        }
    }
}

/// A cheap bound when the eigenvalues are not available: every eigenvalue lies in a Gershgorin
/// disc, so |λ| ≤ max over rows of Σ_j |a_ij|.
pub fn gershgorin_radius(a: &DMatrix<f64>) -> f64 {
    a.row_iter()
        .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The A matrix of a ring of `n` integrators (each inverting) closed by an inverter when
    /// `n` is even, so that the loop is negative: x_{k+1}' = −x_k, x_1' = ±x_n.
    fn ring(n: usize, gains: &[f64]) -> DMatrix<f64> {
        let mut a = DMatrix::zeros(n, n);
        for k in 1..n {
            a[(k, k - 1)] = -gains[k];
        }
        // Loop sign: (−1)^n from the integrators, times −1 from the inverter when n is even.
        a[(0, n - 1)] = if n.is_multiple_of(2) {
            gains[0]
        } else {
            -gains[0]
        };
        a
    }

    /// The closed form: the characteristic polynomial of the ring is s^n + G = 0 with G the
    /// product of the gains, so λ = G^(1/n) · e^{iπ(2k+1)/n}.
    fn closed_form(n: usize, g: f64) -> Vec<Complex<f64>> {
        (0..n)
            .map(|k| {
                Complex::from_polar(g.powf(1.0 / n as f64), PI * (2 * k + 1) as f64 / n as f64)
            })
            .collect()
    }

    fn assert_same(mut got: Vec<Complex<f64>>, want: Vec<Complex<f64>>, tol: f64) {
        assert_eq!(got.len(), want.len());
        for w in want {
            let (i, d) = got
                .iter()
                .enumerate()
                .map(|(i, g)| (i, (g - w).norm()))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            assert!(d < tol, "no eigenvalue near {w}: nearest is {} off", d);
            got.swap_remove(i);
        }
    }

    #[test]
    fn the_fallback_solves_rings_where_francis_shifts_cycle() {
        for n in [3, 4, 5, 8, 12, 40] {
            let gains: Vec<f64> = (0..n).map(|k| 0.5 + 0.1 * (k % 7) as f64).collect();
            let g: f64 = gains.iter().product();
            let got = qr_fallback(&ring(n, &gains)).unwrap();
            assert_same(got, closed_form(n, g), 1e-6);
            assert_same(
                eigenvalues(&ring(n, &gains)).unwrap(),
                closed_form(n, g),
                1e-6,
            );
        }
    }

    #[test]
    fn the_fallback_agrees_with_a_triangular_and_a_companion_matrix() {
        // Upper triangular: the diagonal.
        let t = DMatrix::from_row_slice(3, 3, &[-1.0, 5.0, 7.0, 0.0, -2.0, 3.0, 0.0, 0.0, 4.0]);
        let want = [-1.0, -2.0, 4.0].map(|r| Complex::new(r, 0.0)).to_vec();
        assert_same(qr_fallback(&t).unwrap(), want, 1e-12);
        // (s + 1)(s + 2)(s² + 2s + 5): roots −1, −2, −1 ± 2i. Expanded: s⁴ + 5s³ + 13s² + 19s + 10.
        let c = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -10.0, -19.0, -13.0,
                -5.0,
            ],
        );
        let want = vec![
            Complex::new(-1.0, 0.0),
            Complex::new(-2.0, 0.0),
            Complex::new(-1.0, 2.0),
            Complex::new(-1.0, -2.0),
        ];
        assert_same(qr_fallback(&c).unwrap(), want, 1e-9);
    }

    #[test]
    fn a_non_finite_matrix_is_an_error_not_a_panic() {
        let mut a = DMatrix::zeros(3, 3);
        a[(1, 2)] = f64::NAN;
        let e = eigenvalues(&a).unwrap_err();
        assert!(
            matches!(e, EigenError::NonFinite { row: 1, col: 2, .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("row 2, column 3"), "{e}");
    }

    #[test]
    fn gershgorin_bounds_every_eigenvalue() {
        let a = ring(4, &[2.0, 1.0, 3.0, 0.5]);
        let r = gershgorin_radius(&a);
        assert_eq!(r, 3.0);
        assert!(closed_form(4, 3.0).iter().all(|l| l.norm() <= r));
    }
}
