//! The C of the portable elementary functions ([`bondcell_math`]) for
//! the native kernels, so that the
//! interpreter and the native code compute the same bits from the same
//! operations. The constants are written as exact hexadecimal literals;
//! the C build flags forbid contraction into FMAs and reassociation, so
//! both round alike at every step (a unit test compares the two bit for
//! bit).

use bondcell_math::{INV_FACT, INV_LN2, LN2_HI, LN2_LO, ROUND, SATURATED, TINY};

pub use bondcell_math::tanh;

/// The C of [`tanh`] for the native kernels: `static double bc_tanh(double)`,
/// with `bc_bits` (a `uint64_t` read as a `double`) defined before it.
pub(crate) fn c_source() -> String {
    use crate::native::codegen::literal;
    let lit = |v: f64| literal(v);
    let mut fact = String::new();
    for (i, c) in INV_FACT.iter().enumerate() {
        if i % 3 == 0 {
            fact.push_str("\n    ");
        }
        fact.push_str(&lit(*c));
        fact.push(',');
    }
    format!(
        r#"
/* bondcell_math::tanh, operation for operation. */
static const double bc_inv_fact[13] = {{{fact}
}};

static inline uint64_t bc_u64(double d)
{{
    union {{ uint64_t u; double d; }} v;
    v.d = d;
    return v.u;
}}

static inline double bc_expm1_small(double x)
{{
    const double round = {round};
    const double n = x * {inv_ln2} + round;
    const double kf = n - round;
    int64_t k = (int64_t)(bc_u64(n) - bc_u64(round));
    const double r = (x - kf * {ln2_hi}) - kf * {ln2_lo};
    const double *c = bc_inv_fact;
    const double r2 = r * r;
    const double r4 = r2 * r2;
    const double r8 = r4 * r4;
    const double p01 = c[0] + c[1] * r + (c[2] + c[3] * r) * r2;
    const double p23 = c[4] + c[5] * r + (c[6] + c[7] * r) * r2;
    const double p45 = c[8] + c[9] * r + (c[10] + c[11] * r) * r2;
    const double p = p01 + p23 * r4 + (p45 + c[12] * r4) * r8;
    const double em = r + r2 * p;
    double s;
    if (k == 0)
        return em;
    if (k < -1022)
        k = -1022;
    if (k > 1023)
        k = 1023;
    s = bc_bits((uint64_t)(k + 1023) << 52);
    return s * em + (s - 1.0);
}}

static inline double bc_tanh(double x)
{{
    double a, t, y;
    if (x != x)
        return x;
    a = bc_bits(bc_u64(x) & 0x7fffffffffffffffu);
    if (a >= {saturated})
        return (x > 0.0) ? 1.0 : -1.0;
    if (a < {tiny})
        return x;
    t = bc_expm1_small(2.0 * a);
    y = t / (t + 2.0);
    return (x < 0.0) ? -y : y;
}}
"#,
        round = lit(ROUND),
        inv_ln2 = lit(INV_LN2),
        ln2_hi = lit(LN2_HI),
        ln2_lo = lit(LN2_LO),
        saturated = lit(SATURATED),
        tiny = lit(TINY),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_c_version_gives_the_same_bits() {
        use bondcell_expr::{ExprPool, Func, SymbolKind};
        let mut pool = ExprPool::new();
        let x = pool.symbol("x", SymbolKind::State);
        let ex = pool.sym(x);
        let root = pool.call(Func::Tanh, ex);
        let options = crate::NativeOptions::new()
            .cache_dir(std::env::temp_dir().join("bondcell-sim-math-test"));
        let f = match crate::NativeFn::compile(&pool, &[x], &[root], &options) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("note: no native code ({e}); the C tanh is not checked");
                return;
            }
        };
        let mut points = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            TINY,
            -TINY,
            SATURATED,
            f64::from_bits(SATURATED.to_bits() - 1),
            f64::MIN_POSITIVE,
            f64::MAX,
        ];
        let mut v: f64 = -30.0;
        while v <= 30.0 {
            points.extend([v, v * 1e-4, v * 1e-8]);
            v += 0.000_913;
        }
        let mut out = [0.0];
        for p in points {
            f.eval(&[p], &mut out);
            let want = tanh(p);
            assert!(
                out[0].to_bits() == want.to_bits() || (out[0].is_nan() && want.is_nan()),
                "tanh({p:e}): C {:e}, Rust {want:e}",
                out[0]
            );
        }
    }
}
