//! The transcendentals the controller needs, in portable `no_std` code.
//!
//! `core` has no `tanh` or `sqrt` and the crate takes no `libm`
//! dependency: both come from `bondcell-math`, portable `no_std` code
//! used with and without the `std` feature alike, and by the models'
//! evaluators too, so that the simulation, the generated code and a DSP
//! running this crate compute the same bits: the emulated road load's
//! fade is the road model's exactly. The portable `tanh` is also faster
//! on the sample's critical path than glibc's (41 against 52 ns for a
//! whole `step` at low speed, `benches/step.rs`).
//!
//! - [`tanh`]: the rolling-resistance fade `A·tanh(v/v0)`, once per
//!   sample; `|x| ≥ 20` returns `±1` at once (exactly what std returns
//!   there: `1 − 2/(e^{2x}+1)` rounds to 1 for `x > 19.06`).
//! - [`sqrt`]: `sin(atan(grade)) = grade/√(1+grade²)`, when the grade is
//!   set (construction, [`set_grade`](crate::CellController::set_grade)).

/// `|x|` without std (re-exported from `bondcell-blocks`).
pub(crate) use bondcell_blocks::abs;

/// `sign(x)` as the paper's Table II uses it: `1`, `−1`, or `0` at zero
/// (and for NaN).
#[inline]
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Hyperbolic tangent: `bondcell_math`'s, the same bits as the models'
/// (`±1` for `|x| ≥ 20`).
pub(crate) use bondcell_math::tanh;

/// Square root: `bondcell_math`'s.
pub(crate) use bondcell_math::sqrt;

/// `sin(atan(g)) = g/√(1+g²)`, the sine of the slope angle of a grade
/// `g` (rise over run); `±1` for a vertical `|g| > 1e8` (where `g²` would
/// lose `1`, or overflow).
pub(crate) fn sin_atan(g: f64) -> f64 {
    if abs(g) > 1e8 {
        return sign(g);
    }
    g / sqrt(1.0 + g * g)
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn std_tanh_is_exactly_one_where_the_shortcut_says_so() {
        let mut x: f64 = 20.0;
        while x < 40.0 {
            assert_eq!(x.tanh(), 1.0, "x = {x}");
            assert_eq!(tanh(x), 1.0);
            assert_eq!(tanh(-x), -1.0);
            x += 0.01;
        }
    }

    #[test]
    fn sin_atan_matches_trigonometry() {
        for &g in &[0.0_f64, 0.05, -0.08, 1.0, 3.0, -1e5, 1e9, -1e300] {
            let exact = g.atan().sin();
            assert!((sin_atan(g) - exact).abs() < 1e-15, "g = {g}");
        }
    }
}
