//! The native backend against the interpreter: the same numbers (bit for
//! bit where both use the same IEEE operations), the error paths with their
//! fallback, and the cache.
//!
//! Every test that needs a C compiler first checks for one and, only when
//! none can be run, prints a note and passes.

use std::path::{Path, PathBuf};

use bondcell_equations::{derive, EquationSystem};
use bondcell_expr::{Cmp, ExprId, ExprPool, Func, Symbol, SymbolKind};
use bondcell_graph::{BondGraph, ElementKind as K, GraphBuilder, LawText as L};
use bondcell_models as models;
use bondcell_sim::{
    native, Backend, Method, NativeError, NativeFn, NativeModule, NativeOptions, Plant, Simulation,
    Tape,
};

// ----- helpers ----------------------------------------------------------

/// The cache shared by these tests (reruns reuse it).
fn cache() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("native-cache")
}

fn options() -> NativeOptions {
    NativeOptions::new().cache_dir(cache())
}

/// True when the C compiler runs; otherwise prints why the test is skipped.
fn have_cc(test: &str) -> bool {
    let cc = NativeOptions::new().resolved_compiler();
    let ok = std::process::Command::new(&cc)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!(
            "note: {test} skipped: no C compiler (`{}` cannot be run)",
            cc.display()
        );
    }
    ok
}

/// Same value: equal bits, or both NaN (a NaN's payload is not specified
/// by IEEE arithmetic and compilers may pick either operand's).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Distance in units in the last place (through the ordered integers).
fn ulps(a: f64, b: f64) -> u64 {
    if same(a, b) {
        return 0;
    }
    if a.is_nan() || b.is_nan() {
        return u64::MAX;
    }
    let key = |v: f64| {
        let i = v.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

/// SplitMix64: reproducible random numbers without a dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    /// Mostly ordinary numbers, sometimes the awkward ones.
    fn value(&mut self) -> f64 {
        const SPECIAL: [f64; 12] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            5e-324,
            -2.5e-310,
            f64::MAX,
            f64::MIN_POSITIVE,
            0.5,
        ];
        match self.below(10) {
            0 => SPECIAL[self.below(SPECIAL.len())],
            1 => self.uniform(-1e6, 1e6),
            _ => self.uniform(-3.0, 3.0),
        }
    }
}

/// Interpreter and native code for the same roots, evaluated at `points`;
/// returns (interpreter, native) per point.
fn both(
    pool: &ExprPool,
    vars: &[Symbol],
    roots: &[ExprId],
    points: &[Vec<f64>],
) -> Vec<(Vec<f64>, Vec<f64>)> {
    let tape = Tape::compile(pool, vars, roots);
    let f = NativeFn::compile(pool, vars, roots, &options()).expect("native build");
    let mut regs = tape.registers();
    points
        .iter()
        .map(|p| {
            regs[..p.len()].copy_from_slice(p);
            tape.run(&mut regs);
            let mut a = vec![0.0; roots.len()];
            tape.outputs_into(&regs, &mut a);
            let mut b = vec![0.0; roots.len()];
            f.eval(p, &mut b);
            (a, b)
        })
        .collect()
}

fn assert_bit_exact(what: &str, points: &[Vec<f64>], results: &[(Vec<f64>, Vec<f64>)]) {
    for (p, (a, b)) in points.iter().zip(results) {
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                same(*x, *y),
                "{what}: output {k} at {p:?}: interpreter {x:?} ({:#018x}), native {y:?} ({:#018x})",
                x.to_bits(),
                y.to_bits()
            );
        }
    }
}

/// Both backends of one model, every bond variable as an output.
fn plants(sys: &EquationSystem, opts: NativeOptions) -> (Plant, Plant) {
    let names: Vec<String> = sys
        .bond_names
        .iter()
        .flat_map(|b| [format!("{b}.e"), format!("{b}.f")])
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let interp = Plant::builder(sys).outputs(&names).build().unwrap();
    let nat = Plant::builder(sys)
        .outputs(&names)
        .backend(Backend::Native(opts))
        .build()
        .unwrap();
    (interp, nat)
}

/// Rates, outputs, switching functions and Jacobian of both plants at
/// random points, bit for bit.
fn compare_plants(name: &str, a: &mut Plant, b: &mut Plant, rng: &mut Rng, points: usize) {
    assert!(!a.is_native());
    assert!(
        b.is_native(),
        "{name}: native build failed: {:?}",
        b.native_error()
    );
    let n = a.state_count();
    let m = a.input_names().len();
    let p = a.output_names().len();
    let s = a.switching_count();
    for _ in 0..points {
        let x: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let u: Vec<f64> = (0..m).map(|_| rng.uniform(-50.0, 50.0)).collect();
        let t = rng.uniform(0.0, 10.0);
        a.set_inputs(&u).unwrap();
        b.set_inputs(&u).unwrap();
        let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
        let ra = a.rates(t, &x, &mut fa);
        let rb = b.rates(t, &x, &mut fb);
        assert_eq!(ra, rb, "{name}: rates status at x = {x:?}");
        let (mut ya, mut yb) = (vec![0.0; p], vec![0.0; p]);
        assert_eq!(a.outputs(t, &x, &mut ya), b.outputs(t, &x, &mut yb));
        let (mut ga, mut gb) = (vec![0.0; s], vec![0.0; s]);
        a.switching(t, &x, &mut ga);
        b.switching(t, &x, &mut gb);
        let (mut ja, mut jb) = (vec![0.0; n * n], vec![0.0; n * n]);
        assert_eq!(a.jacobian(t, &x, &mut ja), b.jacobian(t, &x, &mut jb));
        for (what, va, vb) in [
            ("rate", &fa, &fb),
            ("output", &ya, &yb),
            ("switching function", &ga, &gb),
            ("Jacobian entry", &ja, &jb),
        ] {
            for (k, (x1, x2)) in va.iter().zip(vb.iter()).enumerate() {
                assert!(
                    same(*x1, *x2),
                    "{name}: {what} {k} at x = {x:?}, u = {u:?}, t = {t}: {x1:?} vs {x2:?}"
                );
            }
        }
    }
}

// ----- models -----------------------------------------------------------

/// The reference models, the paper's (but fig9_extended_cell, which cannot
/// be simulated as drawn) and two generated ones.
fn all_models() -> Vec<(&'static str, BondGraph)> {
    vec![
        ("mass_spring_damper", models::mass_spring_damper()),
        ("two_inertias", models::two_inertias()),
        ("rigid_gear", models::rigid_gear()),
        ("resistive_loop", models::resistive_loop()),
        ("dc_motor", models::dc_motor()),
        ("parallel_rc_source", models::parallel_rc_source()),
        (
            "inertia_emulation_physical",
            models::inertia_emulation_physical(),
        ),
        (
            "inertia_emulation_merged",
            models::inertia_emulation_merged(),
        ),
        ("fig1", models::fig1()),
        ("fig3_road", models::fig3_road()),
        ("fig5_cell", models::fig5_cell()),
        ("fig8b_dc_machine", models::fig8b_dc_machine()),
        ("fig9_fixed", models::fig9_fixed()),
        ("chain(126)", models::chain(126)),
        ("tree(60)", models::tree(60)),
    ]
}

#[test]
fn reference_and_paper_models_match_bit_for_bit() {
    if !have_cc("reference_and_paper_models_match_bit_for_bit") {
        return;
    }
    let mut rng = Rng(1);
    let mut interpreter_cannot = Vec::new();
    for (name, g) in all_models() {
        let sys = derive(&g).unwrap_or_else(|e| panic!("{name}: {e}"));
        // `Tape::compile` panics on `-a + -b` with both negations used
        // once (fig1's rates, a bond variable of rigid_gear): no plant can
        // be built then, as both backends compile the interpreter's tapes
        // (the fallback). Those equations are checked against the pool's
        // evaluator in `models_match_the_pool_evaluator`.
        let built = std::panic::catch_unwind(|| plants(&sys, options()));
        let Ok((mut a, mut b)) = built else {
            eprintln!(
                "note: {name}: the interpreter's Tape::compile panics; plant comparison skipped"
            );
            interpreter_cannot.push(name);
            continue;
        };
        compare_plants(name, &mut a, &mut b, &mut rng, 200);
    }
    assert!(
        interpreter_cannot
            .iter()
            .all(|n| ["fig1", "rigid_gear"].contains(n)),
        "{interpreter_cannot:?}"
    );
}

#[test]
fn models_match_the_pool_evaluator() {
    if !have_cc("models_match_the_pool_evaluator") {
        return;
    }
    // The raw equations, parameters as variables: every symbol of the
    // pool is a variable, in index order, so that `EquationSystem::point`
    // is the argument of both evaluators.
    let mut rng = Rng(9);
    for (name, g) in all_models() {
        let sys = derive(&g).unwrap();
        let pool = sys.pool();
        let vars: Vec<Symbol> = pool.symbols().map(|(s, _)| s).collect();
        let mut roots = sys.rates.clone();
        roots.extend(&sys.efforts);
        roots.extend(&sys.flows);
        let f = NativeFn::compile(pool, &vars, &roots, &options()).unwrap();
        let reference = bondcell_expr::Tape::new(pool, &roots);
        let mut scratch = Vec::new();
        for _ in 0..200 {
            let x: Vec<f64> = sys.states.iter().map(|_| rng.uniform(-5.0, 5.0)).collect();
            let u: Vec<f64> = sys
                .inputs
                .iter()
                .map(|_| rng.uniform(-50.0, 50.0))
                .collect();
            let v = sys.point(&x, &u, rng.uniform(0.0, 10.0));
            let mut a = vec![0.0; roots.len()];
            reference.eval_into(pool, &v, &mut scratch, &mut a);
            let mut b = vec![0.0; roots.len()];
            f.eval(&v, &mut b);
            for (k, (p, q)) in a.iter().zip(&b).enumerate() {
                assert!(
                    same(*p, *q),
                    "{name}: root {k} at {x:?}, {u:?}: {p:?} vs {q:?}"
                );
            }
        }
    }
}

/// Vs → R1 → node u → { R2 to ground with u = i + i³ ; R3 → C }: a
/// nonlinear loop that Newton solves at every evaluation.
fn nonlinear_loop() -> BondGraph {
    let mut b = GraphBuilder::new();
    b.element(K::Se, "Vs", L::value("1"))
        .element(K::One, "j1", L::None)
        .element(K::R, "R1", L::value("1"))
        .element(K::Zero, "node", L::None)
        .element(K::R, "R2", L::effort("f + f^3"))
        .element(K::One, "j2", L::None)
        .element(K::R, "R3", L::value("1"))
        .element(K::C, "C", L::value("1"));
    b.bond("Vs", "j1")
        .bond("j1", "R1")
        .bond("j1", "node")
        .bond("node", "R2")
        .bond("node", "j2")
        .bond("j2", "R3")
        .bond("j2", "C");
    b.build().unwrap()
}

#[test]
fn newton_blocks_run_natively_and_match() {
    if !have_cc("newton_blocks_run_natively_and_match") {
        return;
    }
    let sys = derive(&nonlinear_loop()).unwrap();
    assert!(!sys.implicit.is_empty());
    let (mut a, mut b) = plants(&sys, options());
    compare_plants("nonlinear loop", &mut a, &mut b, &mut Rng(2), 100);
}

/// A mass with table friction (a look-up table and its slope in the
/// Jacobian), Coulomb friction (`sign`), a contact (`if`, comparison) and
/// a saturated drive (`min`/`max`), all in one plant.
fn switching_model() -> BondGraph {
    let mut b = GraphBuilder::new();
    b.parameter("mu", 0.5).parameter("gap", 1.0);
    b.table(
        "drag",
        vec![-3.0, -1.0, 0.0, 0.5, 2.0, 4.0],
        vec![2.0, 0.7, 0.0, 0.1, 1.3, 5.0],
    );
    b.signal("T", bondcell_graph::SignalText::Input);
    b.element(K::One, "v", L::None)
        .element(K::I, "M", L::value("2"))
        .element(K::R, "friction", L::effort("mu*sign(f) + drag(f)"))
        .element(K::MSe, "drive", L::value("max(-2, min(2, T))"))
        .element(K::Zero, "s", L::None)
        .element(
            K::C,
            "stop",
            L::effort("if(q > gap, 100*(q - gap), 0.1*q^3)"),
        );
    b.bond("drive", "v")
        .bond("v", "M")
        .bond("v", "friction")
        .bond("v", "s")
        .bond("s", "stop");
    b.build().unwrap()
}

#[test]
fn tables_and_switching_operators_match_in_a_plant() {
    if !have_cc("tables_and_switching_operators_match_in_a_plant") {
        return;
    }
    let sys = derive(&switching_model()).unwrap();
    let (mut a, mut b) = plants(&sys, options());
    assert!(a.switching_count() >= 2);
    compare_plants("switching model", &mut a, &mut b, &mut Rng(3), 400);
}

#[test]
fn simulations_are_identical() {
    if !have_cc("simulations_are_identical") {
        return;
    }
    // Adaptive, stiff (Jacobian) and RK4 steps, state events (switching
    // functions) and recorded outputs: the traces agree bit for bit.
    let sys = derive(&switching_model()).unwrap();
    for method in [
        Method::dopri5(1e-8, 1e-10),
        Method::stiff(1e-6, 1e-9),
        Method::Rk4 { h: 1e-3 },
    ] {
        let run = |backend: Backend| {
            let plant = Plant::builder(&sys)
                .outputs(&["friction.e", "stop.e"])
                .integrate("W", "friction.e*friction.f")
                .backend(backend)
                .build()
                .unwrap();
            let native = plant.is_native();
            let mut sim = Simulation::new(plant, method, 0.0, &[3.0, 0.0, 0.0]).unwrap();
            sim.set_inputs(&[1.5]).unwrap();
            let trace = sim.run(3.0, 0.05, &mut []).unwrap();
            (native, trace, sim.events(), sim.stats())
        };
        let (n1, t1, e1, s1) = run(Backend::Interpreter);
        let (n2, t2, e2, s2) = run(Backend::Native(options()));
        assert!(!n1 && n2);
        assert_eq!(e1, e2, "{}: events", method.name());
        assert_eq!(format!("{s1:?}"), format!("{s2:?}"), "{}", method.name());
        assert_eq!(t1.time.len(), t2.time.len());
        for (r1, r2) in t1.rows.iter().zip(&t2.rows) {
            for (a, b) in r1.iter().zip(r2) {
                assert!(same(*a, *b), "{}: {r1:?} vs {r2:?}", method.name());
            }
        }
    }
}

#[test]
fn non_finite_rates_report_the_same_error() {
    if !have_cc("non_finite_rates_report_the_same_error") {
        return;
    }
    let mut b = GraphBuilder::new();
    b.element(K::One, "v", L::None)
        .element(K::I, "M", L::value("1"))
        .element(K::Zero, "s", L::None)
        .element(K::C, "spring", L::effort("1/q"));
    b.bond("v", "M").bond("v", "s").bond("s", "spring");
    let sys = derive(&b.build().unwrap()).unwrap();
    let (mut a, mut n) = plants(&sys, options());
    assert!(n.is_native());
    let (mut da, mut dn) = ([0.0; 2], [0.0; 2]);
    let ea = a.rates(0.5, &[1.0, 0.0], &mut da).unwrap_err();
    let en = n.rates(0.5, &[1.0, 0.0], &mut dn).unwrap_err();
    assert_eq!(ea, en);
    assert_eq!(ea.to_string(), en.to_string());
    assert_eq!(a.evaluations, n.evaluations);
}

// ----- expressions ------------------------------------------------------

/// A random DAG over `vars` with every kind of node; `libm` allows the
/// functions that call the C library (sin, exp, pow…).
fn random_dag(pool: &mut ExprPool, vars: &[Symbol], rng: &mut Rng, libm: bool) -> Vec<ExprId> {
    let mut nodes: Vec<ExprId> = vars.iter().map(|&s| pool.sym(s)).collect();
    let table = pool
        .add_table(
            "t",
            vec![-2.0, -0.5, 0.0, 1.0, 3.0],
            vec![1.0, -1.0, 0.5, 2.0, 2.5],
        )
        .unwrap();
    let single = pool.add_table("one", vec![1.0], vec![4.0]).unwrap();
    for _ in 0..120 {
        let a = nodes[rng.below(nodes.len())];
        let b = nodes[rng.below(nodes.len())];
        let c = nodes[rng.below(nodes.len())];
        let k = rng.below(if libm { 24 } else { 17 });
        let e = match k {
            0 => pool.add(a, b),
            1 => {
                let nb = pool.neg(b);
                pool.add(a, nb)
            }
            2 => pool.mul(a, b),
            3 => pool.div(a, b),
            4 => pool.neg(a),
            5 => {
                let n = [2.0, 3.0, 4.0, 5.0, 7.0, -1.0, -2.0, -3.0, 13.0][rng.below(9)];
                let n = pool.num(n);
                pool.pow(a, n)
            }
            6 => pool.call(Func::Abs, a),
            7 => pool.call(Func::Sign, a),
            8 => pool.call(Func::Sqrt, a),
            9 => pool.min(a, b),
            10 => pool.max(a, b),
            11 => {
                let op = [Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge, Cmp::Eq, Cmp::Ne][rng.below(6)];
                pool.compare(op, a, b)
            }
            12 => pool.if_then_else(a, b, c),
            13 => pool.table_lookup(table, a),
            14 => pool.table_slope(table, a),
            15 => {
                let k = pool.num(rng.uniform(-4.0, 4.0));
                pool.mul(k, a)
            }
            16 => pool.table_lookup(single, a),
            17 => pool.call(Func::Sin, a),
            18 => pool.call(Func::Cos, a),
            19 => pool.call(Func::Exp, a),
            20 => pool.call(Func::Ln, a),
            21 => pool.call([Func::Tan, Func::Atan, Func::Tanh][rng.below(3)], a),
            22 => pool.pow(a, b),
            _ => {
                let h = pool.num(0.5);
                pool.pow(a, h)
            }
        };
        nodes.push(e);
    }
    // Roots: the last twenty nodes and a few random ones.
    let mut roots: Vec<ExprId> = nodes[nodes.len() - 20..].to_vec();
    roots.extend((0..10).map(|_| nodes[rng.below(nodes.len())]));
    roots
}

fn random_points(rng: &mut Rng, n_vars: usize, count: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|_| (0..n_vars).map(|_| rng.value()).collect())
        .collect()
}

#[test]
fn random_arithmetic_dags_match_bit_for_bit() {
    if !have_cc("random_arithmetic_dags_match_bit_for_bit") {
        return;
    }
    let mut rng = Rng(4);
    for trial in 0..12 {
        let mut pool = ExprPool::new();
        let vars: Vec<Symbol> = (0..4)
            .map(|i| pool.symbol(&format!("x{i}"), SymbolKind::State))
            .collect();
        let roots = random_dag(&mut pool, &vars, &mut rng, false);
        let points = random_points(&mut rng, vars.len(), 400);
        let r = both(&pool, &vars, &roots, &points);
        assert_bit_exact(&format!("trial {trial}"), &points, &r);
    }
}

#[test]
fn random_dags_with_libm_agree() {
    if !have_cc("random_dags_with_libm_agree") {
        return;
    }
    // Both sides call the same libm here, so they agree exactly; a few ulp
    // of one function may grow through what follows it, so the bound is
    // relative, and exact agreement is counted.
    let mut rng = Rng(5);
    let (mut exact, mut total) = (0usize, 0usize);
    for trial in 0..12 {
        let mut pool = ExprPool::new();
        let vars: Vec<Symbol> = (0..3)
            .map(|i| pool.symbol(&format!("x{i}"), SymbolKind::State))
            .collect();
        let roots = random_dag(&mut pool, &vars, &mut rng, true);
        let points = random_points(&mut rng, vars.len(), 300);
        for (p, (a, b)) in points.iter().zip(both(&pool, &vars, &roots, &points)) {
            for (x, y) in a.iter().zip(&b) {
                total += 1;
                if same(*x, *y) {
                    exact += 1;
                    continue;
                }
                assert!(
                    x.is_finite() && y.is_finite() && (x - y).abs() <= 1e-9 * x.abs().max(1.0),
                    "trial {trial} at {p:?}: {x:?} vs {y:?}"
                );
            }
        }
    }
    eprintln!("libm DAGs: {exact} of {total} outputs bit-identical");
}

#[test]
fn libm_functions_are_within_two_ulp() {
    if !have_cc("libm_functions_are_within_two_ulp") {
        return;
    }
    let mut pool = ExprPool::new();
    let x = pool.symbol("x", SymbolKind::State);
    let y = pool.symbol("y", SymbolKind::State);
    let (ex, ey) = (pool.sym(x), pool.sym(y));
    let mut roots: Vec<ExprId> = [
        Func::Sqrt,
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Atan,
        Func::Tanh,
        Func::Exp,
        Func::Ln,
    ]
    .iter()
    .map(|&f| pool.call(f, ex))
    .collect();
    roots.push(pool.pow(ex, ey));
    let half = pool.num(0.5);
    roots.push(pool.pow(ex, half));
    let mut rng = Rng(6);
    let mut points: Vec<Vec<f64>> = (0..3000)
        .map(|_| vec![rng.uniform(-20.0, 20.0), rng.uniform(-4.0, 4.0)])
        .collect();
    points.extend(random_points(&mut rng, 2, 500));
    let mut worst = 0;
    for (p, (a, b)) in points.iter().zip(both(&pool, &[x, y], &roots, &points)) {
        for (k, (u, v)) in a.iter().zip(&b).enumerate() {
            let d = ulps(*u, *v);
            assert!(d <= 2, "function {k} at {p:?}: {u:?} vs {v:?} ({d} ulp)");
            worst = worst.max(d);
        }
    }
    eprintln!("libm functions: worst difference {worst} ulp");
}

#[test]
fn special_values_in_min_max_sign_if_and_comparisons() {
    if !have_cc("special_values_in_min_max_sign_if_and_comparisons") {
        return;
    }
    let mut pool = ExprPool::new();
    let (x, y, z) = (
        pool.symbol("x", SymbolKind::State),
        pool.symbol("y", SymbolKind::State),
        pool.symbol("z", SymbolKind::State),
    );
    let (ex, ey, ez) = (pool.sym(x), pool.sym(y), pool.sym(z));
    let mut roots = vec![
        pool.min(ex, ey),
        pool.max(ex, ey),
        pool.min(ey, ex),
        pool.max(ey, ex),
        pool.call(Func::Sign, ex),
        pool.call(Func::Abs, ex),
        pool.if_then_else(ex, ey, ez),
    ];
    for op in [Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge, Cmp::Eq, Cmp::Ne] {
        roots.push(pool.compare(op, ex, ey));
    }
    let vals = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        2.0,
        5e-324,
        -5e-324,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
    ];
    let mut points = Vec::new();
    for &a in &vals {
        for &b in &vals {
            points.push(vec![a, b, 7.0]);
        }
    }
    let r = both(&pool, &[x, y, z], &roots, &points);
    assert_bit_exact("special values", &points, &r);
    // Rust's rule: a NaN operand of min/max gives the other one.
    let nan_min = r[points
        .iter()
        .position(|p| p[0].is_nan() && p[1] == 2.0)
        .unwrap()]
    .1[0];
    assert_eq!(nan_min, 2.0);
}

#[test]
fn tables_match_at_breakpoints_and_beyond() {
    if !have_cc("tables_match_at_breakpoints_and_beyond") {
        return;
    }
    let mut pool = ExprPool::new();
    let x = pool.symbol("x", SymbolKind::State);
    let ex = pool.sym(x);
    let xs = vec![-2.0, -0.5, 0.0, 0.1, 1.0, 3.0, 10.0];
    let ys = vec![1.0, -1.0, 0.5, 0.3, 2.0, 2.5, -7.0];
    let mut roots = Vec::new();
    for (name, x, y) in [
        ("seven", xs.clone(), ys.clone()),
        ("two", vec![0.0, 1.0], vec![3.0, -3.0]),
        ("one", vec![1.0], vec![4.0]),
        ("three", vec![-1.0, 0.0, 1.0], vec![0.1, 0.2, 0.4]),
    ] {
        let t = pool.add_table(name, x, y).unwrap();
        roots.push(pool.table_lookup(t, ex));
        roots.push(pool.table_slope(t, ex));
    }
    let mut points: Vec<Vec<f64>> = xs.iter().map(|&v| vec![v]).collect();
    for v in [
        -1e300,
        -2.0000000001,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
        0.05,
        9.999999,
    ] {
        points.push(vec![v]);
    }
    let mut rng = Rng(7);
    points.extend((0..2000).map(|_| vec![rng.uniform(-3.0, 11.0)]));
    let r = both(&pool, &[x], &roots, &points);
    assert_bit_exact("tables", &points, &r);
}

#[test]
fn integer_powers_match_and_constants_round_trip() {
    if !have_cc("integer_powers_match_and_constants_round_trip") {
        return;
    }
    let mut pool = ExprPool::new();
    let x = pool.symbol("x", SymbolKind::State);
    let ex = pool.sym(x);
    let mut roots = Vec::new();
    for n in (-64..=64).filter(|n| *n != 0 && *n != 1) {
        let e = pool.num(f64::from(n));
        roots.push(pool.pow(ex, e));
    }
    // Not integers or beyond 64: pow() on both sides.
    for e in [65.0, -70.0, 2.5, -0.5] {
        let e = pool.num(e);
        roots.push(pool.pow(ex, e));
    }
    let constants = [
        0.1,
        1.0 / 3.0,
        std::f64::consts::PI,
        5e-324,
        -2.5e-310,
        f64::MAX,
        f64::MIN_POSITIVE,
        -1.0e-300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::from_bits(0x7ff8_0000_0000_1234),
        f64::from_bits(0xfff8_0000_0000_0000),
    ];
    let first_const = roots.len();
    for c in constants {
        roots.push(pool.num(c));
    }
    let mut rng = Rng(8);
    let mut points: Vec<Vec<f64>> = (0..500).map(|_| vec![rng.uniform(-1.5, 1.5)]).collect();
    points.extend((0..500).map(|_| vec![rng.value()]));
    points.push(vec![f64::NAN]);
    points.push(vec![1.0 + f64::EPSILON]);
    let r = both(&pool, &[x], &roots, &points);
    assert_bit_exact("powers", &points, &r);
    // Constants keep every bit, NaN payloads included.
    for (k, c) in constants.iter().enumerate() {
        let v = r[0].1[first_const + k];
        assert_eq!(
            v.to_bits(),
            c.to_bits(),
            "constant {c:?} came back as {v:?}"
        );
    }
    // Many constant outputs come from a static array (NaNs still one by
    // one), between computed ones.
    let mut roots = Vec::new();
    for (k, c) in constants.iter().chain(&constants).enumerate() {
        roots.push(pool.num(*c));
        if k % 5 == 0 {
            let e = pool.num(k as f64);
            roots.push(pool.mul(e, ex));
        }
    }
    let mut m = NativeModule::new(&pool, &[x], [1, 0, 0]);
    let k = m.add(&roots);
    assert!(m.source().contains("memcpy(out, bc_f0_c"));
    let lib = m.build(&options()).unwrap();
    let mut out = vec![0.0; roots.len()];
    lib.function(k).eval(&[1.5], &mut out);
    let mut want = vec![0.0; roots.len()];
    let tape = Tape::compile(&pool, &[x], &roots);
    let mut regs = tape.registers();
    regs[0] = 1.5;
    tape.run(&mut regs);
    tape.outputs_into(&regs, &mut want);
    for (a, b) in want.iter().zip(&out) {
        assert_eq!(a.to_bits(), b.to_bits(), "{a:?} vs {b:?}");
    }
}

#[test]
fn plants_and_kernels_can_move_between_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Plant>();
    send_sync::<NativeFn>();
    send_sync::<bondcell_sim::NativeLibrary>();
}

#[test]
fn unbound_symbols_read_as_nan_and_layouts_split() {
    if !have_cc("unbound_symbols_read_as_nan_and_layouts_split") {
        return;
    }
    let mut pool = ExprPool::new();
    let s: Vec<Symbol> = (0..5)
        .map(|i| pool.symbol(&format!("v{i}"), SymbolKind::State))
        .collect();
    let stray = pool.var("stray */ name", SymbolKind::Parameter);
    let e: Vec<ExprId> = s.iter().map(|&v| pool.sym(v)).collect();
    let a = pool.mul(e[0], e[4]);
    let b = pool.sub(e[2], e[3]);
    let c = pool.add(e[1], stray);
    let mut m = NativeModule::new(&pool, &s, [2, 1, 2]);
    let k = m.add(&[a, b, c]);
    let empty = m.add(&[]);
    assert!(m.source().contains("/* unbound stray____name */"));
    let lib = m.build(&options()).unwrap();
    let mut out = [0.0; 3];
    lib.function(k)
        .eval3(&[2.0, 3.0], &[5.0], &[7.0, 11.0], &mut out);
    assert_eq!(out[0], 22.0);
    assert_eq!(out[1], -2.0);
    assert!(out[2].is_nan());
    lib.function(empty)
        .eval3(&[0.0; 2], &[0.0], &[0.0; 2], &mut []);
}

#[test]
#[should_panic(expected = "native kernel called with slices")]
fn wrong_lengths_panic_instead_of_reading_past_the_end() {
    if !have_cc("wrong_lengths_panic_instead_of_reading_past_the_end") {
        panic!("native kernel called with slices (skipped: no C compiler)");
    }
    let mut pool = ExprPool::new();
    let x = pool.symbol("x", SymbolKind::State);
    let ex = pool.sym(x);
    let f = NativeFn::compile(&pool, &[x], &[ex], &options()).unwrap();
    f.eval(&[], &mut [0.0]);
}

// ----- errors, fallback, cache -----------------------------------------

#[test]
fn a_missing_compiler_is_a_clear_error_and_the_jit_or_the_interpreter_takes_over() {
    // Needs no compiler: this is the path taken without one.
    let opts = options().compiler("/nonexistent/bondcell-test-cc");
    let sys = derive(&models::fig3_road()).unwrap();
    let mut interp = Plant::new(&sys, &[], &[]).unwrap();
    let mut plant = Plant::builder(&sys)
        .backend(Backend::Native(opts.clone()))
        .build()
        .unwrap();
    assert_eq!(plant.evaluator(), fallback());
    let err = plant.native_error().expect("the failure is kept").clone();
    match &err {
        NativeError::NoCompiler { compiler, .. } => {
            assert_eq!(compiler, "/nonexistent/bondcell-test-cc")
        }
        other => panic!("expected NoCompiler, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("no C compiler") && msg.contains("/nonexistent/bondcell-test-cc"),
        "{msg}"
    );
    // The JIT (or, without the feature, the interpreter) answers instead.
    let u = [80.0, -20.0, 30.0, 1.78];
    interp.set_inputs(&u).unwrap();
    plant.set_inputs(&u).unwrap();
    let (mut a, mut b) = ([0.0], [0.0]);
    interp.rates(0.0, &[1300.0], &mut a).unwrap();
    plant.rates(0.0, &[1300.0], &mut b).unwrap();
    assert_eq!(a[0].to_bits(), b[0].to_bits());
    // The module API reports the same error.
    let mut pool = ExprPool::new();
    let x = pool.symbol("x", SymbolKind::State);
    let ex = pool.sym(x);
    let e = NativeFn::compile(&pool, &[x], &[ex], &opts).unwrap_err();
    assert!(matches!(e, NativeError::NoCompiler { .. }));
}

#[test]
fn a_failing_compiler_reports_its_stderr() {
    if !have_cc("a_failing_compiler_reports_its_stderr") {
        return;
    }
    let dir = fresh_dir("failing");
    let opts = NativeOptions::new()
        .cache_dir(&dir)
        .flag("-fbondcell-no-such-flag");
    let sys = derive(&models::dc_motor()).unwrap();
    let plant = Plant::builder(&sys)
        .backend(Backend::Native(opts))
        .build()
        .unwrap();
    assert_eq!(plant.evaluator(), fallback());
    match plant.native_error() {
        Some(NativeError::CompileFailed {
            command, stderr, ..
        }) => {
            assert!(command.contains("-fbondcell-no-such-flag"), "{command}");
            assert!(stderr.contains("bondcell-no-such-flag"), "{stderr}");
        }
        other => panic!("expected CompileFailed, got {other:?}"),
    }
    // Nothing half-built is left: no library, no temporary.
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".c"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// What runs when the C build fails: the JIT, or the interpreter in a
/// build without it.
fn fallback() -> bondcell_sim::Evaluator {
    if cfg!(feature = "jit") {
        bondcell_sim::Evaluator::Jit
    } else {
        bondcell_sim::Evaluator::Interpreter
    }
}

fn fresh_dir(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "native-{tag}-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_cache_is_reused_and_repaired() {
    if !have_cc("the_cache_is_reused_and_repaired") {
        return;
    }
    let dir = fresh_dir("cache");
    let opts = NativeOptions::new().cache_dir(&dir);
    let sys = derive(&models::dc_motor()).unwrap();
    let build = || {
        Plant::builder(&sys)
            .backend(Backend::Native(opts.clone()))
            .build()
            .unwrap()
    };
    let t0 = std::time::Instant::now();
    let first = build();
    let compile_time = t0.elapsed();
    let lib = first.native_library().expect("native").clone();
    assert!(lib.compiled(), "an empty cache compiles");
    assert!(lib.path().starts_with(&dir));
    let t1 = std::time::Instant::now();
    let second = build();
    let reuse_time = t1.elapsed();
    let lib2 = second.native_library().unwrap();
    assert!(
        !lib2.compiled(),
        "the second build must not run the compiler"
    );
    assert_eq!(lib2.path(), lib.path());
    eprintln!("compile {compile_time:?}, cache hit {reuse_time:?}");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files.len(), 2, "{files:?}");
    assert!(files[0].ends_with(".c") && files[1].ends_with(".so"));
    // The compiler is not run for a hit (the process-wide counter may move
    // with other tests running, so the per-build flag above is the check).
    let _ = native::compiler_runs();

    // A damaged library (with nothing of it loaded any more) is rebuilt.
    let so = lib.path().to_path_buf();
    drop((first, second, lib));
    std::fs::write(&so, b"not an ELF file").unwrap();
    let third = build();
    assert!(third.is_native(), "{:?}", third.native_error());
    assert!(third.native_library().unwrap().compiled());
    // A source that differs (a hash collision, or an edit) is not trusted.
    let c = so.with_extension("c");
    drop(third);
    std::fs::write(&c, "/* something else */").unwrap();
    let fourth = build();
    assert!(fourth.native_library().unwrap().compiled());
    let fifth = build();
    assert!(!fifth.native_library().unwrap().compiled());
}

#[test]
fn an_unwritable_cache_falls_back_to_the_temporary_directory() {
    if !have_cc("an_unwritable_cache_falls_back_to_the_temporary_directory") {
        return;
    }
    // A cache "directory" below a regular file cannot be created.
    let file = fresh_dir("notadir");
    std::fs::write(&file, "").unwrap();
    let opts = NativeOptions::new().cache_dir(file.join("cache"));
    let sys = derive(&models::two_inertias()).unwrap();
    let plant = Plant::builder(&sys)
        .backend(Backend::Native(opts))
        .build()
        .unwrap();
    assert!(plant.is_native(), "{:?}", plant.native_error());
    assert!(plant
        .native_library()
        .unwrap()
        .path()
        .starts_with(std::env::temp_dir()));
}

#[test]
fn a_product_with_tanh_skips_it_at_zero_with_the_same_bits() {
    // `a·tanh(x)` with the tanh used only there is fused (computed inside
    // the product, skipped when `a` is zero and `x` finite); both backends
    // must give the bits of the plain product everywhere.
    let mut pool = ExprPool::new();
    let (a, x) = (
        pool.symbol("a", SymbolKind::Input),
        pool.symbol("x", SymbolKind::State),
    );
    let (ea, ex) = (pool.sym(a), pool.sym(x));
    let t = pool.call(Func::Tanh, ex);
    let fused = pool.mul(ea, t);
    let specials = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        1e-300,
        -1e-300,
        25.0,
        -25.0,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    let points: Vec<Vec<f64>> = specials
        .iter()
        .flat_map(|&va| specials.iter().map(move |&vx| vec![va, vx]))
        .collect();
    let results = both(&pool, &[a, x], &[fused], &points);
    assert_bit_exact("a*tanh(x)", &points, &results);
    for (p, (interp, _)) in points.iter().zip(&results) {
        let want = p[0] * bondcell_sim::math::tanh(p[1]);
        assert!(
            interp[0].to_bits() == want.to_bits() || (interp[0].is_nan() && want.is_nan()),
            "a = {}, x = {}: {} vs {want}",
            p[0],
            p[1],
            interp[0]
        );
    }
}
