//! Small dense linear algebra: Gaussian elimination, LU with partial
//! pivoting, the eigenvalues of a real matrix (Hessenberg reduction and
//! the shifted QR algorithm) on row-major `n×n` slices; matrices as values
//! ([`Mat`]: products, powers, the exponential, the zero-order-hold
//! discretisation [`zoh`]); complex numbers and their Gaussian elimination
//! for frequency responses. One module for the workspace: the equations'
//! Newton steps, the simulator's stiff solver, implicit blocks,
//! linearisation and frequency responses, and the extended cell's
//! sampled-data analysis use it (feature `dense`, which needs `std`).
// Numerical kernels index several arrays in step; index loops read as the
// formulas they implement.
#![allow(clippy::needless_range_loop)]

use std::fmt;
use std::ops::{Add, Div, Index, IndexMut, Mul, Sub, SubAssign};

/// Solve `a·x = b` in place by Gaussian elimination with partial
/// pivoting: `b` becomes `x`, `a` is destroyed. False when singular or not
/// finite. Allocates nothing.
pub fn solve_in_place(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for col in 0..n {
        let mut piv = col;
        for row in col + 1..n {
            if a[row * n + col].abs() > a[piv * n + col].abs() {
                piv = row;
            }
        }
        let p = a[piv * n + col];
        if !(p.abs() > 0.0 && p.is_finite()) {
            return false;
        }
        if piv != col {
            for k in 0..n {
                a.swap(piv * n + k, col * n + k);
            }
            b.swap(piv, col);
        }
        for row in col + 1..n {
            let f = a[row * n + col] / a[col * n + col];
            for k in col..n {
                a[row * n + k] -= f * a[col * n + k];
            }
            b[row] -= f * b[col];
        }
    }
    for row in (0..n).rev() {
        let mut s = b[row];
        for k in row + 1..n {
            s -= a[row * n + k] * b[k];
        }
        b[row] = s / a[row * n + row];
    }
    b.iter().all(|v| v.is_finite())
}

/// An LU factorisation with row pivoting.
#[derive(Clone, Debug)]
pub struct Lu {
    n: usize,
    lu: Vec<f64>,
    perm: Vec<usize>,
}

impl Lu {
    /// Factor `a` (row-major, n×n). `None` when singular or not finite.
    pub fn factor(mut a: Vec<f64>, n: usize) -> Option<Lu> {
        let mut perm: Vec<usize> = (0..n).collect();
        for col in 0..n {
            let piv =
                (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))?;
            let p = a[piv * n + col];
            if p == 0.0 || !p.is_finite() {
                return None;
            }
            if piv != col {
                for k in 0..n {
                    a.swap(piv * n + k, col * n + k);
                }
                perm.swap(piv, col);
            }
            for row in col + 1..n {
                let f = a[row * n + col] / a[col * n + col];
                a[row * n + col] = f;
                for k in col + 1..n {
                    a[row * n + k] -= f * a[col * n + k];
                }
            }
        }
        Some(Lu { n, lu: a, perm })
    }

    /// Solve `A·x = b` in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.n;
        let mut y: Vec<f64> = self.perm.iter().map(|&p| b[p]).collect();
        for i in 0..n {
            for k in 0..i {
                y[i] -= self.lu[i * n + k] * y[k];
            }
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                y[i] -= self.lu[i * n + k] * y[k];
            }
            y[i] /= self.lu[i * n + i];
        }
        b.copy_from_slice(&y);
    }
}

/// A complex eigenvalue.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eigenvalue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Eigenvalue {
    /// Undamped natural frequency |λ| in rad/s.
    pub fn natural_frequency(self) -> f64 {
        self.re.hypot(self.im)
    }

    /// Damping ratio −Re λ / |λ| (1 for a real negative root).
    pub fn damping(self) -> f64 {
        let w = self.natural_frequency();
        if w == 0.0 {
            1.0
        } else {
            -self.re / w
        }
    }
}

/// Eigenvalues of a real n×n matrix, sorted by real part then imaginary.
/// `None` if the QR iteration does not converge (30·n sweeps).
pub fn eigenvalues(a: &[f64], n: usize) -> Option<Vec<Eigenvalue>> {
    let mut h = a.to_vec();
    hessenberg(&mut h, n);
    let mut out = hqr(&mut h, n)?;
    out.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Some(out)
}

/// Reduce to upper Hessenberg form by Householder reflections (similarity).
fn hessenberg(a: &mut [f64], n: usize) {
    for k in 0..n.saturating_sub(2) {
        let alpha: f64 = (k + 1..n)
            .map(|i| a[i * n + k] * a[i * n + k])
            .sum::<f64>()
            .sqrt();
        if alpha == 0.0 {
            continue;
        }
        let mut v = vec![0.0; n];
        let x0 = a[(k + 1) * n + k];
        let sign = if x0 >= 0.0 { 1.0 } else { -1.0 };
        v[k + 1] = x0 + sign * alpha;
        for i in k + 2..n {
            v[i] = a[i * n + k];
        }
        let vv: f64 = v.iter().map(|x| x * x).sum();
        if vv == 0.0 {
            continue;
        }
        // A ← (I − 2vvᵀ/vᵀv) A (I − 2vvᵀ/vᵀv)
        for j in 0..n {
            let s: f64 = (k + 1..n).map(|i| v[i] * a[i * n + j]).sum::<f64>() * 2.0 / vv;
            for i in k + 1..n {
                a[i * n + j] -= s * v[i];
            }
        }
        for i in 0..n {
            let s: f64 = (k + 1..n).map(|j| a[i * n + j] * v[j]).sum::<f64>() * 2.0 / vv;
            for j in k + 1..n {
                a[i * n + j] -= s * v[j];
            }
        }
    }
}

/// Eigenvalues of an upper Hessenberg matrix by the Francis double-shift
/// QR algorithm with deflation.
fn hqr(a: &mut [f64], n: usize) -> Option<Vec<Eigenvalue>> {
    let at = |a: &[f64], i: usize, j: usize| a[i * n + j];
    let mut out = Vec::with_capacity(n);
    let norm: f64 = a
        .iter()
        .map(|x| x.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let mut hi = n;
    let mut iterations = 0;
    while hi > 0 {
        // Find a negligible subdiagonal element.
        let mut l = hi - 1;
        while l > 0 {
            let s = at(a, l - 1, l - 1).abs() + at(a, l, l).abs();
            let s = if s == 0.0 { norm } else { s };
            if at(a, l, l - 1).abs() <= f64::EPSILON * s {
                a[l * n + l - 1] = 0.0;
                break;
            }
            l -= 1;
        }
        let m = hi - 1;
        if l == m {
            out.push(Eigenvalue {
                re: at(a, m, m),
                im: 0.0,
            });
            hi -= 1;
            iterations = 0;
            continue;
        }
        if l + 1 == m {
            // A 2×2 block: its eigenvalues directly.
            let (p, q, r, s) = (
                at(a, m - 1, m - 1),
                at(a, m - 1, m),
                at(a, m, m - 1),
                at(a, m, m),
            );
            let tr = p + s;
            let det = p * s - q * r;
            let disc = tr * tr / 4.0 - det;
            if disc >= 0.0 {
                let d = disc.sqrt();
                out.push(Eigenvalue {
                    re: tr / 2.0 + d,
                    im: 0.0,
                });
                out.push(Eigenvalue {
                    re: tr / 2.0 - d,
                    im: 0.0,
                });
            } else {
                let d = (-disc).sqrt();
                out.push(Eigenvalue {
                    re: tr / 2.0,
                    im: d,
                });
                out.push(Eigenvalue {
                    re: tr / 2.0,
                    im: -d,
                });
            }
            hi -= 2;
            iterations = 0;
            continue;
        }
        iterations += 1;
        if iterations > 30 * n.max(1) {
            return None;
        }
        // Double shift from the trailing 2×2 (exceptional shifts now and then).
        let (mut s, mut t) = {
            let (p, q, r, w) = (
                at(a, m - 1, m - 1),
                at(a, m - 1, m),
                at(a, m, m - 1),
                at(a, m, m),
            );
            (p + w, p * w - q * r)
        };
        if iterations % 10 == 0 {
            let e = at(a, m, m - 1).abs() + at(a, m - 1, m - 2).abs();
            s = 1.5 * e;
            t = e * e;
        }
        // First column of (H − σ₁)(H − σ₂), then chase the bulge.
        let h00 = at(a, l, l);
        let h10 = at(a, l + 1, l);
        let mut x = h00 * h00 + at(a, l, l + 1) * h10 - s * h00 + t;
        let mut y = h10 * (h00 + at(a, l + 1, l + 1) - s);
        let mut z = if l + 2 <= m {
            h10 * at(a, l + 2, l + 1)
        } else {
            0.0
        };
        for k in l..m {
            let rows = if k + 2 <= m { 3 } else { 2 };
            let (v, beta) = householder3(x, y, if rows == 3 { z } else { 0.0 }, rows);
            if beta != 0.0 {
                let c0 = if k > l { k - 1 } else { l };
                // Left: rows k..k+rows, columns c0..n
                for j in c0..n {
                    let mut d = 0.0;
                    for r in 0..rows {
                        d += v[r] * a[(k + r) * n + j];
                    }
                    d *= beta;
                    for r in 0..rows {
                        a[(k + r) * n + j] -= d * v[r];
                    }
                }
                // Right: columns k..k+rows, rows 0..=min(k+3, m)
                let rmax = (k + 3).min(m);
                for i in 0..=rmax {
                    let mut d = 0.0;
                    for r in 0..rows {
                        d += a[i * n + k + r] * v[r];
                    }
                    d *= beta;
                    for r in 0..rows {
                        a[i * n + k + r] -= d * v[r];
                    }
                }
            }
            if k + 1 < m {
                x = at(a, k + 1, k);
                y = at(a, k + 2, k);
                z = if k + 3 <= m { at(a, k + 3, k) } else { 0.0 };
            }
        }
    }
    Some(out)
}

/// Householder vector v (v₀ = 1 scaling not assumed) and β = 2/vᵀv that
/// maps (x, y, z) onto a multiple of e₁.
fn householder3(x: f64, y: f64, z: f64, rows: usize) -> ([f64; 3], f64) {
    let z = if rows == 3 { z } else { 0.0 };
    let alpha = (x * x + y * y + z * z).sqrt();
    if alpha == 0.0 {
        return ([0.0; 3], 0.0);
    }
    let sign = if x >= 0.0 { 1.0 } else { -1.0 };
    let v = [x + sign * alpha, y, z];
    let vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    (v, 2.0 / vv)
}

// ---- Matrices as values: products, powers, the exponential, the
// ---- zero-order hold (the extended cell's sampled-data analysis).

/// A dense real matrix, row-major.
#[derive(Clone, PartialEq)]
pub struct Mat {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl fmt::Debug for Mat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "Mat {}x{}", self.rows, self.cols)?;
        for i in 0..self.rows {
            let row: Vec<String> = (0..self.cols)
                .map(|j| format!("{:12.5e}", self[(i, j)]))
                .collect();
            writeln!(f, "  [{}]", row.join(" "))?;
        }
        Ok(())
    }
}

impl Mat {
    /// All zeros.
    pub fn zeros(rows: usize, cols: usize) -> Mat {
        Mat {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }

    /// The identity.
    pub fn identity(n: usize) -> Mat {
        let mut m = Mat::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = 1.0;
        }
        m
    }

    /// From row-major data (`data.len() == rows·cols`).
    pub fn from_rows(rows: usize, cols: usize, data: &[f64]) -> Mat {
        assert_eq!(
            data.len(),
            rows * cols,
            "Mat::from_rows: {rows}x{cols} needs {} values",
            rows * cols
        );
        Mat {
            rows,
            cols,
            data: data.to_vec(),
        }
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Row-major data.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Every entry times `s`.
    pub fn scale(&self, s: f64) -> Mat {
        Mat {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().map(|v| v * s).collect(),
        }
    }

    /// The induced 1-norm (largest column sum of magnitudes).
    pub fn norm1(&self) -> f64 {
        (0..self.cols)
            .map(|j| (0..self.rows).map(|i| self[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// The block `rows r0..r0+nr`, `cols c0..c0+nc`.
    pub fn block(&self, r0: usize, c0: usize, nr: usize, nc: usize) -> Mat {
        let mut m = Mat::zeros(nr, nc);
        for i in 0..nr {
            for j in 0..nc {
                m[(i, j)] = self[(r0 + i, c0 + j)];
            }
        }
        m
    }

    /// Write `b` into this matrix with its top-left corner at `(r0, c0)`.
    pub fn set_block(&mut self, r0: usize, c0: usize, b: &Mat) {
        for i in 0..b.rows {
            for j in 0..b.cols {
                self[(r0 + i, c0 + j)] = b[(i, j)];
            }
        }
    }

    /// Row `i` as a 1×cols matrix.
    pub fn row(&self, i: usize) -> Mat {
        self.block(i, 0, 1, self.cols)
    }

    /// Column `j` as a rows×1 matrix.
    pub fn col(&self, j: usize) -> Mat {
        self.block(0, j, self.rows, 1)
    }

    /// `self^k` by repeated squaring.
    pub fn pow(&self, mut k: u32) -> Mat {
        assert_eq!(self.rows, self.cols, "Mat::pow of a non-square matrix");
        let mut base = self.clone();
        let mut out = Mat::identity(self.rows);
        while k > 0 {
            if k & 1 == 1 {
                out = &out * &base;
            }
            base = &base * &base;
            k >>= 1;
        }
        out
    }

    /// `e^A` for a square `A`: scaling and squaring. `A` is scaled by
    /// `2^−s` until its 1-norm is at most 1/2, the exponential of the
    /// scaled matrix summed as a Taylor series until the terms no longer
    /// change the sum (at most 30 terms; with ‖A/2^s‖ ≤ 1/2 the truncation
    /// after 18 terms is below 10⁻²³ relative), then squared `s` times.
    pub fn expm(&self) -> Mat {
        assert_eq!(self.rows, self.cols, "Mat::expm of a non-square matrix");
        let n = self.rows;
        let norm = self.norm1();
        assert!(
            norm.is_finite(),
            "Mat::expm of a matrix with non-finite entries"
        );
        let s = if norm > 0.5 {
            (norm / 0.5).log2().ceil() as i32
        } else {
            0
        };
        let a = self.scale(0.5f64.powi(s));
        let mut sum = Mat::identity(n);
        let mut term = Mat::identity(n);
        for k in 1..=30 {
            term = (&term * &a).scale(1.0 / k as f64);
            let before = sum.clone();
            sum = &sum + &term;
            if sum == before {
                break;
            }
        }
        for _ in 0..s {
            sum = &sum * &sum;
        }
        sum
    }
}

impl Index<(usize, usize)> for Mat {
    type Output = f64;
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        debug_assert!(i < self.rows && j < self.cols);
        &self.data[i * self.cols + j]
    }
}

impl IndexMut<(usize, usize)> for Mat {
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        debug_assert!(i < self.rows && j < self.cols);
        &mut self.data[i * self.cols + j]
    }
}

impl Mul for &Mat {
    type Output = Mat;
    fn mul(self, b: &Mat) -> Mat {
        assert_eq!(
            self.cols, b.rows,
            "Mat product {}x{} · {}x{}",
            self.rows, self.cols, b.rows, b.cols
        );
        let mut m = Mat::zeros(self.rows, b.cols);
        for i in 0..self.rows {
            for k in 0..self.cols {
                let a = self[(i, k)];
                if a == 0.0 {
                    continue;
                }
                for j in 0..b.cols {
                    m.data[i * b.cols + j] += a * b.data[k * b.cols + j];
                }
            }
        }
        m
    }
}

impl Add for &Mat {
    type Output = Mat;
    fn add(self, b: &Mat) -> Mat {
        assert_eq!(
            (self.rows, self.cols),
            (b.rows, b.cols),
            "Mat sum of different shapes"
        );
        Mat {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().zip(&b.data).map(|(x, y)| x + y).collect(),
        }
    }
}

impl Sub for &Mat {
    type Output = Mat;
    fn sub(self, b: &Mat) -> Mat {
        assert_eq!(
            (self.rows, self.cols),
            (b.rows, b.cols),
            "Mat difference of different shapes"
        );
        Mat {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().zip(&b.data).map(|(x, y)| x - y).collect(),
        }
    }
}

/// Exact discretisation of `ẋ = A x + B u` for an input held constant over
/// each period `h` (zero-order hold): `x[k+1] = Φ x[k] + Γ u[k]` with
/// `Φ = e^(A h)`, `Γ = ∫₀ʰ e^(A s) ds · B`, both read off one exponential
/// of the block matrix `[[A, B], [0, 0]]·h` (Van Loan).
pub fn zoh(a: &Mat, b: &Mat, h: f64) -> (Mat, Mat) {
    let (n, m) = (a.rows(), b.cols());
    assert_eq!(a.cols(), n);
    assert_eq!(b.rows(), n);
    let mut big = Mat::zeros(n + m, n + m);
    big.set_block(0, 0, &a.scale(h));
    big.set_block(0, n, &b.scale(h));
    let e = big.expm();
    (e.block(0, 0, n, n), e.block(0, n, n, m))
}

/// A complex number (`re + j·im`), for the frequency responses'
/// complex solves.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// `re + j·im`.
    pub const fn new(re: f64, im: f64) -> Complex {
        Complex { re, im }
    }

    /// `|z|`.
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    /// `arg z` in degrees, in (−180, 180].
    pub fn phase_deg(self) -> f64 {
        self.im.atan2(self.re).to_degrees()
    }

    /// `20·log10|z|` (dB).
    pub fn db(self) -> f64 {
        20.0 * self.abs().log10()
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

impl SubAssign for Complex {
    fn sub_assign(&mut self, o: Complex) {
        *self = *self - o;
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
    fn div(self, o: Complex) -> Complex {
        let d = o.re * o.re + o.im * o.im;
        Complex::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}

/// Solve the complex system `m·x = v` in place by Gaussian elimination
/// with partial pivoting (`x` in `v`, `m` destroyed); `false` if singular.
pub fn solve_complex_in_place(m: &mut [Complex], v: &mut [Complex], n: usize) -> bool {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))
            .unwrap_or(k);
        let pivot = m[p * n + k];
        if pivot.abs().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        if p != k {
            for j in 0..n {
                m.swap(p * n + j, k * n + j);
            }
            v.swap(p, k);
        }
        for i in k + 1..n {
            let f = m[i * n + k] / pivot;
            if f.re == 0.0 && f.im == 0.0 {
                continue;
            }
            for j in k..n {
                let t = m[k * n + j];
                m[i * n + j] -= f * t;
            }
            let t = f * v[k];
            v[i] -= t;
        }
    }
    for k in (0..n).rev() {
        let mut s = v[k];
        for j in k + 1..n {
            s -= m[k * n + j] * v[j];
        }
        v[k] = s / m[k * n + k];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9 * (1.0 + b.abs())
    }

    #[test]
    fn gaussian_elimination_in_place_solves_and_refuses_singular_systems() {
        // A pivot is needed: the first diagonal entry is zero.
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let a0 = a.clone();
        let mut b = vec![3.0, 2.0, 4.0];
        let b0 = b.clone();
        assert!(solve_in_place(&mut a, &mut b, 3));
        for row in 0..3 {
            let lhs: f64 = (0..3).map(|k| a0[row * 3 + k] * b[k]).sum();
            assert!(close(lhs, b0[row]), "row {row}: {lhs} vs {}", b0[row]);
        }
        let mut singular = vec![1.0, 2.0, 2.0, 4.0];
        assert!(!solve_in_place(&mut singular, &mut [1.0, 2.0], 2));
        let mut nan = vec![f64::NAN, 0.0, 0.0, 1.0];
        assert!(!solve_in_place(&mut nan, &mut [1.0, 1.0], 2));
    }

    #[test]
    fn lu_solves() {
        let a = vec![2.0, 1.0, 1.0, 1.0, 3.0, 2.0, 1.0, 0.0, 0.0];
        let lu = Lu::factor(a, 3).unwrap();
        let mut b = vec![4.0, 5.0, 6.0];
        lu.solve_in_place(&mut b);
        // Check by substitution.
        assert!(close(2.0 * b[0] + b[1] + b[2], 4.0));
        assert!(close(b[0] + 3.0 * b[1] + 2.0 * b[2], 5.0));
        assert!(close(b[0], 6.0));
    }

    #[test]
    fn eigenvalues_of_known_matrices() {
        // Companion matrix of (s+1)(s+2)(s+3)(s²+2s+5): roots −1, −2, −3, −1±2j.
        // s⁵ + 8s⁴ + 28s³ + 58s² + 67s + 30
        let c = [8.0, 28.0, 58.0, 67.0, 30.0];
        let n = 5;
        let mut a = vec![0.0; n * n];
        for j in 0..n {
            a[j] = -c[j];
        }
        for i in 1..n {
            a[i * n + i - 1] = 1.0;
        }
        let ev = eigenvalues(&a, n).unwrap();
        let want = [
            (-3.0, 0.0),
            (-2.0, 0.0),
            (-1.0, -2.0),
            (-1.0, 0.0),
            (-1.0, 2.0),
        ];
        assert_eq!(ev.len(), 5);
        for w in want {
            assert!(
                ev.iter()
                    .any(|e| (e.re - w.0).abs() < 1e-8 && (e.im - w.1).abs() < 1e-8),
                "{w:?} not in {ev:?}"
            );
        }
        // A rotation-like block and a symmetric matrix.
        let ev = eigenvalues(&[0.0, -4.0, 1.0, 0.0], 2).unwrap();
        assert!(close(ev[0].im.abs(), 2.0) && ev[0].re.abs() < 1e-12);
        let s = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
        let ev = eigenvalues(&s, 3).unwrap();
        let sum: f64 = ev.iter().map(|e| e.re).sum();
        assert!(close(sum, 9.0));
        assert!(ev.iter().all(|e| e.im == 0.0));
    }

    fn mat_close(a: &Mat, b: &Mat, tol: f64) -> bool {
        a.rows() == b.rows()
            && a.cols() == b.cols()
            && a.data()
                .iter()
                .zip(b.data())
                .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
    }

    #[test]
    fn products_powers_and_blocks() {
        let a = Mat::from_rows(2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let b = Mat::from_rows(3, 2, &[7.0, 8.0, 9.0, 10.0, 11.0, 12.0]);
        assert_eq!(&a * &b, Mat::from_rows(2, 2, &[58.0, 64.0, 139.0, 154.0]));
        assert_eq!(
            &a + &a,
            a.scale(2.0),
            "a sum is the scaled matrix, bit for bit"
        );
        assert_eq!(&a - &a, Mat::zeros(2, 3));
        assert_eq!(a.norm1(), 9.0);
        assert_eq!(a.row(1), Mat::from_rows(1, 3, &[4.0, 5.0, 6.0]));
        assert_eq!(a.col(2), Mat::from_rows(2, 1, &[3.0, 6.0]));
        let mut c = Mat::zeros(3, 3);
        c.set_block(1, 1, &Mat::identity(2));
        assert_eq!(c.block(1, 1, 2, 2), Mat::identity(2));
        assert_eq!(c[(0, 0)], 0.0);
        // A shear's powers: [[1, 1], [0, 1]]^k = [[1, k], [0, 1]].
        let shear = Mat::from_rows(2, 2, &[1.0, 1.0, 0.0, 1.0]);
        assert_eq!(shear.pow(0), Mat::identity(2));
        assert_eq!(shear.pow(13), Mat::from_rows(2, 2, &[1.0, 13.0, 0.0, 1.0]));
    }

    #[test]
    fn the_exponential_meets_closed_forms() {
        // Diagonal: e^diag(d) = diag(e^d), with scaling (‖A‖ > 1/2).
        let d = Mat::from_rows(2, 2, &[3.0, 0.0, 0.0, -0.25]);
        let want = Mat::from_rows(2, 2, &[3.0f64.exp(), 0.0, 0.0, (-0.25f64).exp()]);
        assert!(mat_close(&d.expm(), &want, 1e-13), "{:?}", d.expm());
        // A rotation generator: e^[[0, −θ], [θ, 0]] = [[cos θ, −sin θ], [sin θ, cos θ]].
        let th = 2.5f64;
        let r = Mat::from_rows(2, 2, &[0.0, -th, th, 0.0]);
        let want = Mat::from_rows(2, 2, &[th.cos(), -th.sin(), th.sin(), th.cos()]);
        assert!(mat_close(&r.expm(), &want, 1e-13), "{:?}", r.expm());
        // Nilpotent: e^[[0, 1], [0, 0]] = [[1, 1], [0, 1]].
        let n = Mat::from_rows(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert!(mat_close(
            &n.expm(),
            &Mat::from_rows(2, 2, &[1.0, 1.0, 0.0, 1.0]),
            1e-15
        ));
        assert_eq!(Mat::zeros(3, 3).expm(), Mat::identity(3));
    }

    #[test]
    fn zero_order_hold_meets_closed_forms() {
        // First order ẋ = a·x + b·u: Φ = e^(a·h), Γ = (e^(a·h) − 1)/a·b.
        let (a, b, h) = (-3.0f64, 2.0f64, 0.1f64);
        let (phi, gam) = zoh(&Mat::from_rows(1, 1, &[a]), &Mat::from_rows(1, 1, &[b]), h);
        assert!(close(phi[(0, 0)], (a * h).exp()));
        assert!(close(gam[(0, 0)], ((a * h).exp() - 1.0) / a * b));
        // The double integrator: Φ = [[1, h], [0, 1]], Γ = [h²/2, h].
        let (phi, gam) = zoh(
            &Mat::from_rows(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            &Mat::from_rows(2, 1, &[0.0, 1.0]),
            h,
        );
        assert!(mat_close(
            &phi,
            &Mat::from_rows(2, 2, &[1.0, h, 0.0, 1.0]),
            1e-15
        ));
        assert!(mat_close(
            &gam,
            &Mat::from_rows(2, 1, &[0.5 * h * h, h]),
            1e-15
        ));
    }

    #[test]
    fn complex_elimination_solves_and_refuses_singular_systems() {
        let c = Complex::new;
        // 2·y = 3 + j, j·x + (1 − j)·y = 1: a zero first pivot; checked by
        // substitution.
        let m0 = [c(0.0, 0.0), c(2.0, 0.0), c(0.0, 1.0), c(1.0, -1.0)];
        let v0 = [c(3.0, 1.0), c(1.0, 0.0)];
        let (mut m, mut v) = (m0, v0);
        assert!(solve_complex_in_place(&mut m, &mut v, 2));
        for row in 0..2 {
            let lhs = m0[row * 2] * v[0] + m0[row * 2 + 1] * v[1];
            assert!(
                close(lhs.re, v0[row].re) && close(lhs.im, v0[row].im),
                "row {row}: {lhs:?}"
            );
        }
        assert!(close((c(3.0, 4.0) / c(0.0, 1.0)).re, 4.0));
        assert!(close(c(3.0, 4.0).abs(), 5.0));
        assert!(close(c(0.0, 1.0).phase_deg(), 90.0));
        assert!(close(c(10.0, 0.0).db(), 20.0));
        let mut singular = [c(1.0, 1.0), c(2.0, 2.0), c(1.0, 1.0), c(2.0, 2.0)];
        assert!(!solve_complex_in_place(
            &mut singular,
            &mut [c(1.0, 0.0), c(0.0, 1.0)],
            2
        ));
    }
}
