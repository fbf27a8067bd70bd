//! Small dense linear algebra on fixed-size arrays: a linear solve for trim and eigenvalues
//! for the linear modes (README §3.3). No allocation, no external crate.
//!
//! Eigenvalues are the roots of the characteristic polynomial (Faddeev–LeVerrier, then
//! Aberth–Ehrlich iteration polished by Newton steps). That is accurate for the small,
//! well-scaled matrices of flight mechanics (5×5 here); it is not a general-purpose
//! eigenvalue solver for large or badly scaled matrices.

use std::ops::{Add, Div, Mul, Sub};

/// A complex number (an eigenvalue).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// `re + i·im`.
    pub const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    /// Modulus |z|.
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    fn recip(self) -> Self {
        let d = self.re * self.re + self.im * self.im;
        Self::new(self.re / d, -self.im / d)
    }
}

impl Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
}

impl Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
}

impl Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

impl Div for Complex {
    type Output = Complex;
    // Division is multiplication by the reciprocal.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Complex) -> Complex {
        self * o.recip()
    }
}

/// Solves `a·x = b` by Gaussian elimination with partial pivoting; `None` if `a` is singular
/// (a pivot below 1e-300 in magnitude) or the result is not finite.
pub fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for col in 0..N {
        let piv = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 || !a[piv][col].is_finite() {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let (pivot_row, pivot_b) = (a[col], b[col]);
        for (r, br) in a.iter_mut().zip(b.iter_mut()).skip(col + 1) {
            let f = r[col] / pivot_row[col];
            for (x, p) in r.iter_mut().zip(pivot_row.iter()).skip(col) {
                *x -= f * p;
            }
            *br -= f * pivot_b;
        }
    }
    let mut x = [0.0; N];
    for row in (0..N).rev() {
        let s: f64 = (row + 1..N).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Coefficients c_0…c_{N−1} of the monic characteristic polynomial
/// det(λI − A) = λ^N + c_{N−1} λ^{N−1} + … + c_0 (Faddeev–LeVerrier).
pub fn characteristic_polynomial<const N: usize>(a: &[[f64; N]; N]) -> [f64; N] {
    let mut c = [0.0; N];
    // M_0 = 0; M_k = A M_{k−1} + c_{N−k+1} I (c_N = 1); c_{N−k} = −tr(A M_k)/k.
    let mut m = [[0.0; N]; N];
    let mut c_prev = 1.0;
    for k in 1..=N {
        let mut next = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                next[i][j] = (0..N).map(|l| a[i][l] * m[l][j]).sum::<f64>();
            }
            next[i][i] += c_prev;
        }
        m = next;
        let tr: f64 = (0..N)
            .map(|i| (0..N).map(|l| a[i][l] * m[l][i]).sum::<f64>())
            .sum();
        c_prev = -tr / k as f64;
        c[N - k] = c_prev;
    }
    c
}

/// p(z) and p′(z) of the monic polynomial with lower coefficients `c` (Horner).
fn eval_poly<const N: usize>(c: &[f64; N], z: Complex) -> (Complex, Complex) {
    let mut p = Complex::new(1.0, 0.0);
    let mut dp = Complex::default();
    for k in (0..N).rev() {
        dp = dp * z + p;
        p = p * z + Complex::new(c[k], 0.0);
    }
    (p, dp)
}

/// Roots of the monic polynomial z^N + c_{N−1} z^{N−1} + … + c_0 (Aberth–Ehrlich), sorted by
/// real part, then imaginary part. Imaginary parts below 1e-10·(1 + |z|) are set to zero.
pub fn polynomial_roots<const N: usize>(c: &[f64; N]) -> [Complex; N] {
    // Start on a circle of the Cauchy radius, rotated off the real axis.
    let radius = 1.0 + c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut z: [Complex; N] = std::array::from_fn(|k| {
        let ang = 2.0 * std::f64::consts::PI * (k as f64 + 0.25) / N as f64 + 0.4;
        Complex::new(0.5 * radius * ang.cos(), 0.5 * radius * ang.sin())
    });
    for _ in 0..500 {
        let mut moved = 0.0f64;
        for k in 0..N {
            let (p, dp) = eval_poly(c, z[k]);
            if p.abs() == 0.0 {
                continue;
            }
            let ratio = p / dp;
            let mut s = Complex::default();
            for j in 0..N {
                if j != k {
                    s = s + (z[k] - z[j]).recip();
                }
            }
            let step = ratio / (Complex::new(1.0, 0.0) - ratio * s);
            if step.re.is_finite() && step.im.is_finite() {
                z[k] = z[k] - step;
                moved = moved.max(step.abs() / (1.0 + z[k].abs()));
            }
        }
        if moved < 1e-15 {
            break;
        }
    }
    for root in z.iter_mut() {
        if root.im.abs() < 1e-10 * (1.0 + root.abs()) {
            root.im = 0.0;
        }
    }
    z.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    z
}

/// Eigenvalues of a small real matrix (see the module note on accuracy), sorted by real part.
pub fn eigenvalues<const N: usize>(a: &[[f64; N]; N]) -> [Complex; N] {
    polynomial_roots(&characteristic_polynomial(a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_matches_known_solution() {
        let a = [[0.0, 2.0, 1.0], [1.0, -1.0, 0.5], [3.0, 0.0, -2.0]];
        let x = [1.5, -2.0, 0.25];
        let b: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| a[i][j] * x[j]).sum());
        let got = solve(a, b).unwrap();
        for i in 0..3 {
            assert!((got[i] - x[i]).abs() < 1e-14);
        }
        assert!(solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0]).is_none());
    }

    #[test]
    fn eigenvalues_of_a_block_matrix_with_known_spectrum() {
        // Blocks: [[σ, ω], [−ω, σ]] has σ ± iω; plus reals −22.4, 0.089 and 0, mixed by a
        // similarity transform so the matrix is full.
        let d = [
            [-1.14, 4.66, 0.0, 0.0, 0.0],
            [-4.66, -1.14, 0.0, 0.0, 0.0],
            [0.0, 0.0, -22.4, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.089, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        let t = [
            [1.0, 0.2, 0.0, 0.3, 0.1],
            [0.0, 1.0, 0.5, 0.0, 0.2],
            [0.1, 0.0, 1.0, 0.4, 0.0],
            [0.0, 0.3, 0.0, 1.0, 0.6],
            [0.2, 0.0, 0.1, 0.0, 1.0],
        ];
        // A = T D T⁻¹: solve T⁻¹ column by column.
        let mut tinv = [[0.0; 5]; 5];
        for j in 0..5 {
            let mut e = [0.0; 5];
            e[j] = 1.0;
            let col = solve(t, e).unwrap();
            for i in 0..5 {
                tinv[i][j] = col[i];
            }
        }
        let mul = |x: &[[f64; 5]; 5], y: &[[f64; 5]; 5]| -> [[f64; 5]; 5] {
            std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..5).map(|k| x[i][k] * y[k][j]).sum())
            })
        };
        let a = mul(&mul(&t, &d), &tinv);
        let ev = eigenvalues(&a);
        let want = [
            Complex::new(-22.4, 0.0),
            Complex::new(-1.14, -4.66),
            Complex::new(-1.14, 4.66),
            Complex::new(0.0, 0.0),
            Complex::new(0.089, 0.0),
        ];
        for (g, w) in ev.iter().zip(want) {
            assert!((*g - w).abs() < 1e-10, "{g:?} vs {w:?}");
        }
    }
}
