//! The expression IR against independent arithmetic: simplification,
//! evaluation, derivatives (against finite differences), printing that
//! parses back to the same value, spans in errors, and depth.

use bondcell_expr::{parse, AutoSymbols, ExprError, ExprPool, Notation, SymbolKind};

fn pool_with(src: &str) -> (ExprPool, bondcell_expr::ExprId) {
    let mut pool = ExprPool::new();
    let e = pool
        .parse_in(src, &mut AutoSymbols(SymbolKind::Parameter))
        .unwrap();
    (pool, e)
}

fn values(pool: &ExprPool, pairs: &[(&str, f64)]) -> Vec<f64> {
    let mut v = vec![0.0; pool.symbol_count()];
    for (n, x) in pairs {
        if let Some(s) = pool.find_symbol(n) {
            v[s.index()] = *x;
        }
    }
    v
}

#[test]
fn obvious_simplifications() {
    let (mut p, _) = pool_with("x");
    let x = p.var("x", SymbolKind::Parameter);
    let (zero, one, two) = (p.num(0.0), p.num(1.0), p.num(2.0));
    assert_eq!(p.mul(zero, x), zero);
    assert_eq!(p.mul(one, x), x);
    assert_eq!(p.add(x, zero), x);
    let three = p.add(one, two);
    assert_eq!(p.as_const(three), Some(3.0));
    let nx = p.neg(x);
    assert_eq!(p.neg(nx), x);
    assert_eq!(p.sub(x, x), zero);
    // Hash-consing: a+b and b+a are one node.
    let y = p.var("y", SymbolKind::Parameter);
    assert_eq!(p.add(x, y), p.add(y, x));
    // a·(1/b) = a/b and (a·b)/b = a
    let inv = p.recip(y);
    let prod = p.mul(x, inv);
    assert_eq!(prod, p.div(x, y));
    let xy = p.mul(x, y);
    assert_eq!(p.div(xy, y), x);
}

#[test]
fn evaluation_matches_hand_arithmetic() {
    let (p, e) = pool_with("2*x^3 - sqrt(y)/4 + max(x, y) * sign(-x) + if(x > 1, 10, 20)");
    let v = values(&p, &[("x", 1.5), ("y", 16.0)]);
    // max(x, y) = 16 times sign(-x) = -1
    let expect = 2.0 * 1.5f64.powi(3) - 4.0 / 4.0 - 16.0 + 10.0;
    assert!((p.eval(e, &v) - expect).abs() < 1e-12);
}

#[test]
fn derivatives_match_finite_differences() {
    let laws = [
        "0.5*rho*cw*A*f*abs(f)",
        "120*(-2.03e-6*(f - 314)^2 + 1)",
        "exp(-f/3)*sin(2*f) + ln(1 + f^2) / (f^2 + 2)",
        "tanh(f) + atan(f) - cos(f)^2",
        "min(f, 2) + max(f*f, 3)",
    ];
    for law in laws {
        let (mut p, e) = pool_with(law);
        for name in ["rho", "cw", "A"] {
            p.symbol(name, SymbolKind::Parameter);
        }
        let f = p.find_symbol("f").unwrap();
        let d = p.derivative(e, f);
        for &x in &[-3.7, -0.4, 0.9, 2.5, 40.0] {
            let mut v = values(&p, &[("f", x)]);
            for name in ["rho", "cw", "A"] {
                v[p.find_symbol(name).unwrap().index()] = 1.1;
            }
            let h = 1e-6 * (1.0 + f64::abs(x));
            let mut vp = v.clone();
            let mut vm = v.clone();
            vp[f.index()] += h;
            vm[f.index()] -= h;
            let fd = (p.eval(e, &vp) - p.eval(e, &vm)) / (2.0 * h);
            let exact = p.eval(d, &v);
            assert!(
                (fd - exact).abs() <= 1e-6 * (1.0 + exact.abs()),
                "{law} at {x}: {exact} vs {fd}"
            );
        }
    }
}

#[test]
fn printed_text_parses_back_to_the_same_value() {
    let sources = [
        "a - (b - c)",
        "a / (b * c)",
        "-(a + b) * c",
        "a ^ b ^ c",
        "(a ^ b) ^ c",
        "-a ^ 2",
        "a - -2",
        "abs(a - b) / (1 + c)",
        "if(a < b, a, b) + min(a, b, c)",
    ];
    for src in sources {
        let (p, e) = pool_with(src);
        let text = p.to_text(e);
        let (q, e2) = pool_with(&text);
        let vals = [("a", 1.7), ("b", 0.6), ("c", 1.3)];
        let (v1, v2) = (values(&p, &vals), values(&q, &vals));
        let (x, y) = (p.eval(e, &v1), q.eval(e2, &v2));
        assert!((x - y).abs() < 1e-12, "{src} → {text}: {x} vs {y}");
    }
}

#[test]
fn latex_uses_element_subscripts_and_fractions() {
    let mut p = ExprPool::new();
    let e = p
        .parse_in("I1.p/M + rho*J_cell", &mut AutoSymbols(SymbolKind::State))
        .unwrap();
    let tex = p.display(e, Notation::Latex);
    assert!(tex.contains("\\frac{p_{\\mathrm{I1}}}{M}"), "{tex}");
    assert!(
        tex.contains("\\rho") && tex.contains("J_{\\mathrm{cell}}"),
        "{tex}"
    );
}

#[test]
fn errors_point_at_the_culprit() {
    let e = parse("1 + * 2").unwrap_err();
    assert_eq!(e.span().map(|s| (s.start, s.end)), Some((4, 5)));
    let e = parse("sin(x").unwrap_err();
    assert!(matches!(e, ExprError::Syntax { .. }), "{e:?}");
    let e = parse("a < b < c").unwrap_err();
    assert!(e.to_string().contains("do not chain"));
    let mut p = ExprPool::new();
    let err = p
        .parse_in("frobnicate(2)", &mut AutoSymbols(SymbolKind::Parameter))
        .unwrap_err();
    assert!(
        matches!(err, ExprError::UnknownFunction { ref name, span } if name == "frobnicate" && span.start == 0 && span.end == 10)
    );
    let err = p
        .parse_in("sqrt(1, 2)", &mut AutoSymbols(SymbolKind::Parameter))
        .unwrap_err();
    assert!(matches!(
        err,
        ExprError::Arity {
            expected: 1,
            found: 2,
            ..
        }
    ));
    let err = parse("2 $ 3").unwrap_err();
    assert_eq!(err.span().map(|s| s.start), Some(2));
}

#[test]
fn deep_input_is_refused_not_a_stack_overflow() {
    let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
    assert!(parse(&deep).is_err());
    let long = vec!["x"; 100_000].join("+");
    assert!(parse(&long).is_err());
}

#[test]
fn deep_dags_evaluate_and_differentiate_without_recursion() {
    // A chain 10⁵ deep: x_{k+1} = 0.5·x_k + 1; every pass is a forward sweep.
    let mut p = ExprPool::new();
    let x = p.var("x", SymbolKind::State);
    let (half, one) = (p.num(0.5), p.num(1.0));
    let mut e = x;
    for _ in 0..100_000 {
        let h = p.mul(half, e);
        e = p.add(h, one);
    }
    let v = vec![3.0; p.symbol_count()];
    // Fixed point 2: x_n = 2 + (x0 − 2)·0.5ⁿ → 2.
    assert!((p.eval(e, &v) - 2.0).abs() < 1e-12);
    let s = p.find_symbol("x").unwrap();
    let d = p.derivative(e, s);
    assert_eq!(p.eval(d, &v), 0.0); // 0.5^100000 underflows to 0
    let text = p.to_text(e);
    assert!(text.contains('…'), "printing elides what no one can read");
}

#[test]
fn affine_split() {
    let (mut p, e) = pool_with("3 + 2*v - w*v");
    let v = p.find_symbol("v").unwrap();
    let (a, b) = p.affine_in(e, v).unwrap();
    let vals = values(&p, &[("w", 0.5), ("v", 9.0)]);
    assert_eq!(p.eval(a, &vals), 3.0);
    assert_eq!(p.eval(b, &vals), 1.5);
    let (mut p, e) = pool_with("v*abs(v)");
    let v = p.find_symbol("v").unwrap();
    assert!(p.affine_in(e, v).is_none());
}

#[test]
fn power_chains_are_refused_not_a_stack_overflow() {
    // Regression: the exponent recursion was not counted as nesting.
    let chain = vec!["x"; 5_000].join("^");
    assert!(parse(&chain).is_err());
    assert!(parse("x^y^z").is_ok());
}

/// Bilinear interpolation written out: find the cell, weigh its corners.
fn bilinear(xs: &[f64], ys: &[f64], z: &[Vec<f64>], x: f64, y: f64) -> f64 {
    let cell = |v: f64, b: &[f64]| -> (usize, f64) {
        if v <= b[0] {
            return (0, 0.0);
        }
        if v >= b[b.len() - 1] {
            return (b.len() - 2, 1.0);
        }
        let i = b.windows(2).position(|w| v <= w[1]).unwrap();
        (i, (v - b[i]) / (b[i + 1] - b[i]))
    };
    let ((i, s), (j, r)) = (cell(x, xs), cell(y, ys));
    (1.0 - r) * ((1.0 - s) * z[j][i] + s * z[j][i + 1])
        + r * ((1.0 - s) * z[j + 1][i] + s * z[j + 1][i + 1])
}

#[test]
fn two_dimensional_tables_interpolate_bilinearly_and_hold_at_the_edges() {
    let xs = vec![0.0, 100.0, 250.0, 400.0];
    let ys = vec![0.0, 0.5, 1.0];
    let z = vec![
        vec![0.0, -5.0, -10.0, -20.0],
        vec![10.0, 40.0, 55.0, 30.0],
        vec![20.0, 90.0, 120.0, 80.0],
    ];
    let mut pool = ExprPool::new();
    let m = pool
        .add_map("torque", xs.clone(), ys.clone(), z.clone())
        .unwrap();
    let (w, u) = (
        pool.var("w", SymbolKind::State),
        pool.var("u", SymbolKind::State),
    );
    let e = pool.map_lookup(m, w, u);
    let dw = pool.derivative(e, pool.find_symbol("w").unwrap());
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..500 {
        // Inside and beyond the edges on both axes.
        let (x, y) = (-50.0 + 500.0 * next(), -0.2 + 1.4 * next());
        let v = values(&pool, &[("w", x), ("u", y)]);
        let got = pool.eval(e, &v);
        let want = bilinear(&xs, &ys, &z, x, y);
        assert!((got - want).abs() < 1e-12, "({x}, {y}): {got} vs {want}");
        let h = 1e-6;
        let fd = (bilinear(&xs, &ys, &z, x + h, y) - bilinear(&xs, &ys, &z, x - h, y)) / (2.0 * h);
        if xs.iter().all(|b| (x - b).abs() > 1e-3) {
            assert!((pool.eval(dw, &v) - fd).abs() < 1e-6, "∂/∂w at ({x}, {y})");
        }
    }
    // Printed as written, not as its rows.
    assert_eq!(pool.to_text(e), "torque(w, u)");
    let three = pool.num(3.0);
    let scaled = pool.mul(three, e);
    assert_eq!(pool.to_text(scaled), "3*torque(w, u)");
    // At a breakpoint pair the table gives its entry.
    let v = values(&pool, &[("w", 250.0), ("u", 0.5)]);
    assert_eq!(pool.eval(e, &v), 55.0);
    // Rows that do not match the axes are refused with the row.
    let err = pool
        .add_map(
            "bad",
            xs.clone(),
            ys.clone(),
            vec![vec![0.0; 4], vec![0.0; 3], vec![0.0; 4]],
        )
        .unwrap_err();
    assert!(err.to_string().contains("row 2"), "{err}");
    assert!(pool
        .add_map("bad", xs, vec![0.0, 1.0, 1.0], z)
        .unwrap_err()
        .to_string()
        .contains("breakpoint 3"));
}
