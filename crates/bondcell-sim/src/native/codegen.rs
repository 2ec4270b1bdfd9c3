//! C99 source for expression DAGs: straight-line code with one `const
//! double` per node (the compiler allocates registers), in node-id order,
//! which is operands-before-users.
//!
//! Every operation is written so that its result is the one
//! [`Tape`](crate::Tape) computes, bit for bit where both are IEEE basic
//! operations: `x.powi(n)` as the same square-and-multiply chain as
//! `__powidf2`, `min`/`max` with the selects LLVM emits for `f64::min/max`,
//! tables with the same clamping, and no contraction into FMAs (the build
//! passes `-ffp-contract=off`).

use std::fmt::Write;

use bondcell_expr::{Cmp, ExprId, ExprPool, FastMap, Func, Node, Symbol, Table, TableId};

/// Bump when the generated code changes meaning: it is part of the cache key.
pub(crate) const CODEGEN_VERSION: u64 = 3;

/// From this many constant outputs on, a function copies them from a
/// static array.
const CONST_TABLE_MIN: usize = 16;

/// A C literal that reads back as exactly `v`: a hexadecimal float for
/// finite values (with the decimal as a comment), `HUGE_VAL` for
/// infinities, and the bit pattern for NaNs (payload and sign kept).
pub(crate) fn literal(v: f64) -> String {
    if v.is_nan() {
        return format!("bc_bits(0x{:016x}u)", v.to_bits());
    }
    if v.is_infinite() {
        return if v > 0.0 { "HUGE_VAL" } else { "(-HUGE_VAL)" }.to_string();
    }
    let bits = v.to_bits();
    let sign = if bits >> 63 == 1 { "-" } else { "" };
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let hex = if exp == 0 && frac == 0 {
        "0x0p+0".to_string()
    } else if exp == 0 {
        format!("0x0.{frac:013x}p-1022")
    } else {
        format!("0x1.{frac:013x}p{:+}", exp - 1023)
    };
    format!("{sign}{hex} /* {v:e} */")
}

/// Where each variable is read from: argument `x`, `u` or `w` (the three
/// pointer arguments of every kernel) at an offset.
pub(crate) fn var_sources(vars: &[Symbol], sizes: [usize; 3]) -> FastMap<Symbol, String> {
    let mut out = FastMap::default();
    let names = ["x", "u", "w"];
    let mut seg = 0;
    let mut start = 0;
    for (i, s) in vars.iter().enumerate() {
        while seg < 2 && i >= start + sizes[seg] {
            start += sizes[seg];
            seg += 1;
        }
        out.entry(*s)
            .or_insert_with(|| format!("{}[{}]", names[seg], i - start));
    }
    out
}

/// The source of one module: helpers, the tables every function uses, and
/// `void name(const double *x, const double *u, const double *w, double
/// *out)` per function.
pub(crate) struct Module<'p> {
    pool: &'p ExprPool,
    sources: FastMap<Symbol, String>,
    tables: Vec<TableId>,
    table_index: FastMap<TableId, usize>,
    /// Some function calls `tanh`: the source needs `bc_tanh`.
    uses_tanh: bool,
    bodies: String,
}

impl<'p> Module<'p> {
    pub(crate) fn new(pool: &'p ExprPool, vars: &[Symbol], sizes: [usize; 3]) -> Module<'p> {
        Module {
            pool,
            sources: var_sources(vars, sizes),
            tables: Vec::new(),
            table_index: FastMap::default(),
            uses_tanh: false,
            bodies: String::new(),
        }
    }

    /// Append the function `name` computing `roots` into `out[0..]`.
    ///
    /// Many constant outputs (the zeros of a sparse Jacobian, most of a
    /// linear model's) come from one static array copied with `memcpy`:
    /// thousands of separate stores would cost little at run time but make
    /// the compiler's store passes quadratic (seconds for a 51-state
    /// Jacobian).
    pub(crate) fn function(&mut self, name: &str, roots: &[ExprId]) {
        let pool = self.pool;
        let mut s = String::with_capacity(64 * roots.len() + 256);
        // Finite constants can be static initialisers; NaN (written through
        // `bc_bits`) cannot.
        let folded = |r: &ExprId| pool.as_const(*r).filter(|v| v.is_finite());
        let n_const = roots.iter().filter(|r| folded(r).is_some()).count();
        let table = n_const >= CONST_TABLE_MIN;
        if table {
            let _ = write!(s, "static const double {name}_c[{}] = {{", roots.len());
            for (k, r) in roots.iter().enumerate() {
                if k % 4 == 0 {
                    s.push_str("\n    ");
                }
                let _ = write!(s, "{},", literal(folded(r).unwrap_or(0.0)));
            }
            s.push_str("\n};\n\n");
        }
        let _ = writeln!(
            s,
            "void {name}(const double *restrict x, const double *restrict u, \
             const double *restrict w, double *restrict out)\n{{"
        );
        // Silence "unused parameter" for kernels that ignore an argument.
        s.push_str("    (void)x; (void)u; (void)w;\n");
        let computed: Vec<ExprId> = roots
            .iter()
            .copied()
            .filter(|r| !table || folded(r).is_none())
            .collect();
        let order = pool.reachable(&computed);
        // The tape's fusion, the same bits: a tanh used once, by a product,
        // is computed inside it, skipped when the other factor is zero.
        let mut uses: std::collections::HashMap<ExprId, u32> = std::collections::HashMap::new();
        for &id in &order {
            for &o in pool.node(id).operands().as_slice() {
                *uses.entry(o).or_insert(0) += 1;
            }
        }
        for r in &computed {
            *uses.entry(*r).or_insert(0) += 1;
        }
        let mut scaled_tanh: std::collections::HashMap<ExprId, (ExprId, ExprId)> =
            std::collections::HashMap::new();
        let mut inside: std::collections::HashSet<ExprId> = std::collections::HashSet::new();
        for &id in &order {
            if let Node::Mul(a, b) = pool.node(id) {
                for (factor, t) in [(a, b), (b, a)] {
                    if let (Node::Call(Func::Tanh, x), Some(1)) = (pool.node(t), uses.get(&t)) {
                        if factor != t {
                            scaled_tanh.insert(id, (factor, x));
                            inside.insert(t);
                            break;
                        }
                    }
                }
            }
        }
        for &id in &order {
            if inside.contains(&id) {
                continue;
            }
            let n = |e: ExprId| format!("n{}", e.index());
            let rhs = match pool.node(id) {
                Node::Mul(..) if scaled_tanh.contains_key(&id) => {
                    self.uses_tanh = true;
                    let (factor, x) = scaled_tanh[&id];
                    let (f, x) = (n(factor), n(x));
                    format!("({f} == 0.0 && isfinite({x})) ? {f} * {x} : {f} * bc_tanh({x})")
                }
                Node::Const(bits) => literal(f64::from_bits(bits)),
                Node::Sym(sym) => match self.sources.get(&sym) {
                    Some(src) => src.clone(),
                    // As the tape: a symbol left over reads as NaN.
                    None => format!(
                        "{} /* unbound {} */",
                        literal(f64::NAN),
                        pool.symbol_name(sym)
                            .chars()
                            .map(|c| if c.is_ascii_alphanumeric() || "._".contains(c) {
                                c
                            } else {
                                '_'
                            })
                            .collect::<String>()
                    ),
                },
                Node::Add(a, b) => format!("{} + {}", n(a), n(b)),
                Node::Mul(a, b) => format!("{} * {}", n(a), n(b)),
                Node::Div(a, b) => format!("{} / {}", n(a), n(b)),
                Node::Neg(a) => format!("-{}", n(a)),
                Node::Pow(a, b) => match pool.as_const(b) {
                    // The tape's rule: integer exponents up to 64 by powi.
                    Some(e) if e.fract() == 0.0 && e.abs() <= 64.0 => {
                        powi(&mut s, &n(a), id, e as i32)
                    }
                    _ => format!("pow({}, {})", n(a), n(b)),
                },
                Node::Call(f, a) => {
                    self.uses_tanh |= f == Func::Tanh;
                    let name = match f {
                        Func::Sqrt => "sqrt",
                        Func::Sin => "sin",
                        Func::Cos => "cos",
                        Func::Tan => "tan",
                        Func::Atan => "atan",
                        // The interpreter's, not libm's (`crate::math`).
                        Func::Tanh => "bc_tanh",
                        Func::Exp => "exp",
                        Func::Ln => "log",
                        Func::Abs => "fabs",
                        Func::Sign => "bc_sign",
                    };
                    format!("{name}({})", n(a))
                }
                Node::Min(a, b) => format!("bc_min({}, {})", n(a), n(b)),
                Node::Max(a, b) => format!("bc_max({}, {})", n(a), n(b)),
                Node::Compare(c, a, b) => {
                    let op = match c {
                        Cmp::Lt => "<",
                        Cmp::Le => "<=",
                        Cmp::Gt => ">",
                        Cmp::Ge => ">=",
                        Cmp::Eq => "==",
                        Cmp::Ne => "!=",
                    };
                    format!("({} {op} {}) ? 1.0 : 0.0", n(a), n(b))
                }
                Node::If(c, a, b) => format!("({} != 0.0) ? {} : {}", n(c), n(a), n(b)),
                Node::Table(t, a) | Node::TableSlope(t, a) => {
                    let k = self.table(t);
                    let which = if matches!(pool.node(id), Node::Table(..)) {
                        "bc_table_value"
                    } else {
                        "bc_table_slope"
                    };
                    format!(
                        "{which}(bc_t{k}_x, bc_t{k}_y, {}, {})",
                        pool.table(t).x.len(),
                        n(a)
                    )
                }
            };
            let _ = writeln!(s, "    const double n{} = {rhs};", id.index());
        }
        if table {
            let _ = writeln!(s, "    memcpy(out, {name}_c, sizeof {name}_c);");
        }
        for (k, r) in roots.iter().enumerate() {
            if !table || folded(r).is_none() {
                let _ = writeln!(s, "    out[{k}] = n{};", r.index());
            }
        }
        s.push_str("}\n\n");
        self.bodies.push_str(&s);
    }

    fn table(&mut self, t: TableId) -> usize {
        if let Some(&k) = self.table_index.get(&t) {
            return k;
        }
        self.tables.push(t);
        self.table_index.insert(t, self.tables.len() - 1);
        self.tables.len() - 1
    }

    /// The whole translation unit, `header` (a comment) first.
    pub(crate) fn finish(&self, header: &str) -> String {
        let mut s = String::with_capacity(self.bodies.len() + 4096);
        s.push_str(header);
        s.push_str(PRELUDE);
        if self.uses_tanh {
            s.push_str(&crate::math::c_source());
        }
        if !self.tables.is_empty() {
            s.push_str(TABLE_HELPERS);
            for (k, &t) in self.tables.iter().enumerate() {
                table_arrays(&mut s, k, self.pool.table(t));
            }
        }
        s.push('\n');
        s.push_str(&self.bodies);
        s
    }
}

/// `base^n` as `__powidf2` computes it (libgcc and compiler-rt agree):
/// `y = x` or 1 by the lowest bit, then for each higher bit `x = x·x` and,
/// when set, `y = y·x`; `1/y` for negative `n`. The squarings are emitted
/// as extra locals before the node's own line; returns the node's value.
fn powi(s: &mut String, base: &str, id: ExprId, n: i32) -> String {
    let mut m = n.unsigned_abs();
    let mut x = base.to_string();
    let mut y: Option<String> = (m & 1 == 1).then(|| x.clone());
    let mut k = 0;
    loop {
        m >>= 1;
        if m == 0 {
            break;
        }
        let sq = format!("n{}_s{k}", id.index());
        let _ = writeln!(s, "    const double {sq} = {x} * {x};");
        x = sq;
        if m & 1 == 1 {
            y = Some(match y {
                // 1·x is exactly x: skip the multiplication by one.
                None => x.clone(),
                Some(prev) => {
                    let p = format!("n{}_p{k}", id.index());
                    let _ = writeln!(s, "    const double {p} = {prev} * {x};");
                    p
                }
            });
        }
        k += 1;
    }
    let y = y.unwrap_or_else(|| "1.0".to_string());
    if n < 0 {
        format!("1.0 / {y}")
    } else {
        y
    }
}

fn table_arrays(s: &mut String, k: usize, t: &Table) {
    for (axis, values) in [("x", &t.x), ("y", &t.y)] {
        let _ = write!(
            s,
            "static const double bc_t{k}_{axis}[{}] = {{",
            values.len()
        );
        for (i, v) in values.iter().enumerate() {
            if i % 4 == 0 {
                s.push_str("\n    ");
            }
            let _ = write!(s, "{},", literal(*v));
        }
        s.push_str("\n};\n");
    }
}

/// Helpers of every module. `bc_min`/`bc_max` are what LLVM emits for
/// `f64::min/max` on x86-64 (`isnan(a) ? b : (b < a ? b : a)`): a NaN
/// operand yields the other, equal operands (±0) the first.
const PRELUDE: &str = r#"#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

static inline double bc_bits(uint64_t b)
{
    union { uint64_t u; double d; } v;
    v.u = b;
    return v.d;
}

static inline double bc_min(double a, double b)
{
    return (a != a) ? b : ((b < a) ? b : a);
}

static inline double bc_max(double a, double b)
{
    return (a != a) ? b : ((b > a) ? b : a);
}

static inline double bc_sign(double a)
{
    return (a > 0.0) ? 1.0 : ((a < 0.0) ? -1.0 : 0.0);
}
"#;

/// `bondcell_expr::Table::value` and `slope`, statement for statement;
/// `inline`, so that a kernel does not spill every live value around a call
/// (all vector registers are caller-saved on x86-64).
const TABLE_HELPERS: &str = r#"
/* Segment i of [x[i], x[i+1]] holding v, clamped: the partition point of
   x[k] <= v, less one, within 0..n-2. */
static inline size_t bc_segment(const double *x, size_t n, double v)
{
    size_t lo = 0, hi = n, i;
    if (n < 2 || v <= x[0])
        return 0;
    if (v >= x[n - 1])
        return n - 2;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (x[mid] <= v)
            lo = mid + 1;
        else
            hi = mid;
    }
    i = lo == 0 ? 0 : lo - 1;
    return i < n - 2 ? i : n - 2;
}

static inline double bc_table_value(const double *x, const double *y, size_t n, double v)
{
    size_t i;
    double s;
    if (n == 1)
        return y[0];
    if (v <= x[0])
        return y[0];
    if (v >= x[n - 1])
        return y[n - 1];
    i = bc_segment(x, n, v);
    s = (v - x[i]) / (x[i + 1] - x[i]);
    return y[i] + s * (y[i + 1] - y[i]);
}

static inline double bc_table_slope(const double *x, const double *y, size_t n, double v)
{
    size_t i;
    if (n < 2 || v < x[0] || v > x[n - 1])
        return 0.0;
    i = bc_segment(x, n, v);
    return (y[i + 1] - y[i]) / (x[i + 1] - x[i]);
}
"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_are_exact_forms() {
        assert_eq!(literal(1.0), "0x1.0000000000000p+0 /* 1e0 */");
        assert_eq!(literal(-0.5), "-0x1.0000000000000p-1 /* -5e-1 */");
        assert_eq!(literal(0.0), "0x0p+0 /* 0e0 */");
        assert_eq!(literal(-0.0), "-0x0p+0 /* -0e0 */");
        assert_eq!(
            literal(f64::from_bits(1)),
            "0x0.0000000000001p-1022 /* 5e-324 */"
        );
        assert_eq!(literal(f64::INFINITY), "HUGE_VAL");
        assert_eq!(literal(f64::NAN), "bc_bits(0x7ff8000000000000u)");
        assert_eq!(literal(0.1), "0x1.999999999999ap-4 /* 1e-1 */");
    }

    #[test]
    fn segments_follow_the_layout() {
        let mut pool = ExprPool::new();
        let s: Vec<Symbol> = (0..5)
            .map(|i| pool.symbol(&format!("v{i}"), bondcell_expr::SymbolKind::State))
            .collect();
        let m = var_sources(&s, [2, 0, 3]);
        assert_eq!(m[&s[0]], "x[0]");
        assert_eq!(m[&s[1]], "x[1]");
        assert_eq!(m[&s[2]], "w[0]");
        assert_eq!(m[&s[4]], "w[2]");
        let m = var_sources(&s, [0, 2, 3]);
        assert_eq!(m[&s[0]], "u[0]");
        assert_eq!(m[&s[2]], "w[0]");
    }

    #[test]
    fn powi_is_square_and_multiply() {
        let mut pool = ExprPool::new();
        let id = pool.num(3.0);
        let i = id.index();
        let mut s = String::new();
        let v = powi(&mut s, "a", id, 5);
        assert_eq!(
            s,
            format!(
                "    const double n{i}_s0 = a * a;\n    const double n{i}_s1 = n{i}_s0 * n{i}_s0;\n    const double n{i}_p1 = a * n{i}_s1;\n"
            )
        );
        assert_eq!(v, format!("n{i}_p1"));
        let mut s = String::new();
        assert_eq!(powi(&mut s, "a", id, -2), format!("1.0 / n{i}_s0"));
    }
}
