//! The JIT backend (Cranelift, feature `jit`) against the interpreter: bit
//! for bit on every operation at its edge inputs, on random DAGs, on the
//! reference and paper models (rates, outputs, switching functions,
//! Jacobian, Newton blocks) and on whole simulations; and the selection:
//! `Backend::Native` without a C compiler runs the JIT.
//!
//! None of these needs a C compiler.
#![cfg(feature = "jit")]

use bondcell_equations::{derive, EquationSystem};
use bondcell_expr::{Cmp, ExprId, ExprPool, Func, Symbol, SymbolKind};
use bondcell_graph::{BondGraph, ElementKind as K, GraphBuilder, LawText as L};
use bondcell_models as models;
use bondcell_sim::{
    Backend, Evaluator, Method, NativeError, NativeFn, NativeKind, NativeModule, NativeOptions,
    Plant, Simulation, Tape,
};

// ----- helpers ----------------------------------------------------------

/// The same bits, NaN payloads and signs included: the JIT runs the
/// interpreter's own instructions in the same operand order, so even the
/// NaN that propagates is the same one.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

/// SplitMix64.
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
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn value(&mut self) -> f64 {
        match self.below(10) {
            0 => EDGES[self.below(EDGES.len())],
            1 => self.uniform(-1e6, 1e6),
            _ => self.uniform(-3.0, 3.0),
        }
    }
}

/// The awkward inputs: signed zeros, subnormals, the normal range's ends,
/// infinities, NaNs (with payloads and sign), the tables' breakpoints and
/// the points just beside them, and where exp and tanh saturate.
const EDGES: [f64; 34] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    2.0,
    -2.0,
    0.5,
    3.0,
    -0.5,
    1e-8,
    5e-324,
    -5e-324,
    2.5e-310,
    f64::MIN_POSITIVE,
    f64::MAX,
    f64::MIN,
    1e300,
    -1e300,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    -f64::NAN,
    f64::from_bits(0x7ff8_0000_0000_1234),
    f64::from_bits(0x7ff0_0000_0000_0001),
    709.8,
    -745.2,
    20.0,
    -19.5,
    0.1,
    10.0,
    2.000_000_000_000_000_4,
    -1.999_999_999_999_999_8,
    1.0 + f64::EPSILON,
    std::f64::consts::PI,
];

/// `roots` over `vars` by the interpreter and by the JIT at every point;
/// panics at the first difference in any bit.
fn check(what: &str, pool: &ExprPool, vars: &[Symbol], roots: &[ExprId], points: &[Vec<f64>]) {
    let tape = Tape::compile(pool, vars, roots);
    let f = NativeFn::compile_jit(pool, vars, roots).expect("the JIT builds");
    assert_eq!(f.kind(), NativeKind::Jit);
    let mut regs = tape.registers();
    let mut a = vec![0.0; roots.len()];
    let mut b = vec![0.0; roots.len()];
    for p in points {
        regs[..p.len()].copy_from_slice(p);
        tape.run(&mut regs);
        tape.outputs_into(&regs, &mut a);
        f.eval(p, &mut b);
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(
                same(*x, *y),
                "{what}: output {k} at {p:?}: interpreter {x:?} ({:#018x}), JIT {y:?} ({:#018x})",
                x.to_bits(),
                y.to_bits()
            );
        }
    }
}

/// Every pair of edge values (and a third argument from a few).
fn edge_points(arity: usize) -> Vec<Vec<f64>> {
    let mut points = Vec::new();
    match arity {
        1 => points.extend(EDGES.iter().map(|&a| vec![a])),
        2 => {
            for &a in &EDGES {
                for &b in &EDGES {
                    points.push(vec![a, b]);
                }
            }
        }
        _ => {
            for &a in &EDGES {
                for &b in &EDGES {
                    for c in [7.0, -0.0, f64::NAN] {
                        points.push(vec![a, b, c]);
                    }
                }
            }
        }
    }
    let mut rng = Rng(arity as u64);
    points.extend((0..400).map(|_| (0..arity).map(|_| rng.value()).collect()));
    points
}

// ----- one expression per operation --------------------------------------

#[test]
fn every_operation_matches_the_interpreter_bit_for_bit() {
    let mut pool = ExprPool::new();
    let (x, y, z) = (
        pool.symbol("x", SymbolKind::State),
        pool.symbol("y", SymbolKind::Input),
        pool.symbol("z", SymbolKind::State),
    );
    let (ex, ey, ez) = (pool.sym(x), pool.sym(y), pool.sym(z));
    let seven = pool
        .add_table(
            "seven",
            vec![-2.0, -0.5, 0.0, 0.1, 1.0, 3.0, 10.0],
            vec![1.0, -1.0, 0.5, 0.3, 2.0, 2.5, -7.0],
        )
        .unwrap();
    let two = pool
        .add_table("two", vec![0.0, 1.0], vec![3.0, -3.0])
        .unwrap();
    let one = pool.add_table("one", vec![1.0], vec![4.0]).unwrap();
    let half = pool.num(0.5);
    let two_c = pool.num(2.0);
    let mut cases: Vec<(String, usize, ExprId)> = Vec::new();
    let mut case = |name: &str, arity: usize, e: ExprId| cases.push((name.to_string(), arity, e));
    case("add", 2, pool.add(ex, ey));
    let ny = pool.neg(ey);
    case("sub (a + -b)", 2, pool.add(ex, ny));
    case("mul", 2, pool.mul(ex, ey));
    case("square", 1, pool.mul(ex, ex));
    case("div", 2, pool.div(ex, ey));
    case("neg", 1, pool.neg(ex));
    case("x^2", 1, pool.pow(ex, two_c));
    case("x^0.5", 1, pool.pow(ex, half));
    case("powf", 2, pool.pow(ex, ey));
    for f in [
        Func::Sqrt,
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Atan,
        Func::Tanh,
        Func::Exp,
        Func::Ln,
        Func::Abs,
        Func::Sign,
    ] {
        case(&format!("{f:?}"), 1, pool.call(f, ex));
    }
    let t = pool.call(Func::Tanh, ey);
    case("a*tanh(x) (fused)", 2, pool.mul(ex, t));
    case("min", 2, pool.min(ex, ey));
    case("max", 2, pool.max(ex, ey));
    for op in [Cmp::Lt, Cmp::Le, Cmp::Gt, Cmp::Ge, Cmp::Eq, Cmp::Ne] {
        case(&format!("{op:?}"), 2, pool.compare(op, ex, ey));
    }
    case("if", 3, pool.if_then_else(ex, ey, ez));
    for (name, t) in [("seven", seven), ("two", two), ("one", one)] {
        case(&format!("table {name}"), 1, pool.table_lookup(t, ex));
        case(&format!("slope {name}"), 1, pool.table_slope(t, ex));
    }
    let n_cases = cases.len();
    for (name, arity, e) in &cases {
        let mut points = edge_points(*arity);
        if name.starts_with("table") || name.starts_with("slope") {
            // Every breakpoint, and its neighbours.
            for v in [-2.0, -0.5, 0.0, 0.1, 1.0, 3.0, 10.0] {
                let v: f64 = v;
                points.push(vec![v]);
                points.push(vec![f64::from_bits(v.to_bits() + 1)]);
                points.push(vec![f64::from_bits(v.to_bits().wrapping_sub(1))]);
            }
        }
        check(name, &pool, &[x, y, z][..*arity], &[*e], &points);
    }
    assert!(n_cases >= 35, "{n_cases} cases");
}

#[test]
fn integer_powers_are_the_powi_chain_and_constants_keep_their_bits() {
    let mut pool = ExprPool::new();
    let x = pool.symbol("x", SymbolKind::State);
    let ex = pool.sym(x);
    let mut roots = Vec::new();
    for n in -64..=64 {
        let e = pool.num(f64::from(n));
        roots.push(pool.pow(ex, e));
    }
    // Not integers, or beyond 64: powf.
    for e in [65.0, -70.0, 2.5, -0.5] {
        let e = pool.num(e);
        roots.push(pool.pow(ex, e));
    }
    let first_const = roots.len();
    for c in EDGES {
        roots.push(pool.num(c));
    }
    let mut rng = Rng(8);
    let mut points = edge_points(1);
    points.extend((0..500).map(|_| vec![rng.uniform(-1.5, 1.5)]));
    check("powers", &pool, &[x], &roots, &points);
    // Constants keep every bit the pool holds, NaN payloads included.
    let f = NativeFn::compile_jit(&pool, &[x], &roots).unwrap();
    let mut out = vec![0.0; roots.len()];
    f.eval(&[1.5], &mut out);
    for (k, c) in EDGES.iter().enumerate() {
        let held = pool.as_const(roots[first_const + k]).unwrap();
        assert_eq!(
            out[first_const + k].to_bits(),
            held.to_bits(),
            "constant {c:?}"
        );
    }
}

// ----- random DAGs -------------------------------------------------------

/// A random DAG over `vars` with every kind of node.
fn random_dag(pool: &mut ExprPool, vars: &[Symbol], rng: &mut Rng) -> Vec<ExprId> {
    let mut nodes: Vec<ExprId> = vars.iter().map(|&s| pool.sym(s)).collect();
    let table = pool
        .add_table(
            "t",
            vec![-2.0, -0.5, 0.0, 1.0, 3.0],
            vec![1.0, -1.0, 0.5, 2.0, 2.5],
        )
        .unwrap();
    let single = pool.add_table("one", vec![1.0], vec![4.0]).unwrap();
    for _ in 0..150 {
        let a = nodes[rng.below(nodes.len())];
        let b = nodes[rng.below(nodes.len())];
        let c = nodes[rng.below(nodes.len())];
        let e = match rng.below(25) {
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
            23 => {
                let t = pool.call(Func::Tanh, b);
                pool.mul(a, t)
            }
            _ => {
                let h = pool.num(0.5);
                pool.pow(a, h)
            }
        };
        nodes.push(e);
    }
    let mut roots: Vec<ExprId> = nodes[nodes.len() - 20..].to_vec();
    roots.extend((0..10).map(|_| nodes[rng.below(nodes.len())]));
    roots
}

#[test]
fn random_dags_match_bit_for_bit() {
    let mut rng = Rng(11);
    for round in 0..12 {
        let mut pool = ExprPool::new();
        let vars: Vec<Symbol> = (0..4)
            .map(|i| pool.symbol(&format!("v{i}"), SymbolKind::State))
            .collect();
        let roots = random_dag(&mut pool, &vars, &mut rng);
        let points: Vec<Vec<f64>> = (0..300)
            .map(|_| (0..4).map(|_| rng.value()).collect())
            .collect();
        check(
            &format!("random DAG {round}"),
            &pool,
            &vars,
            &roots,
            &points,
        );
    }
}

#[test]
fn the_three_slices_and_unbound_symbols() {
    // Variables split over x, u, w as a plant passes them; a symbol not
    // among them reads as NaN, as in the tape.
    let mut pool = ExprPool::new();
    let s: Vec<Symbol> = (0..5)
        .map(|i| pool.symbol(&format!("v{i}"), SymbolKind::State))
        .collect();
    let free = pool.symbol("free", SymbolKind::Parameter);
    let e: Vec<ExprId> = s.iter().map(|&v| pool.sym(v)).collect();
    let ef = pool.sym(free);
    let a = pool.mul(e[0], e[2]);
    let b = pool.add(e[4], e[1]);
    let nf = pool.neg(ef);
    let c = pool.add(e[3], nf);
    let mut m = NativeModule::new(&pool, &s, [2, 1, 2]);
    let k = m.add(&[a, b, c, e[3]]);
    let lib = m.build_jit().unwrap();
    assert_eq!(lib.kind(), NativeKind::Jit);
    assert!(lib.compiled());
    let mut out = [0.0; 4];
    lib.function(k)
        .eval3(&[2.0, 3.0], &[5.0], &[7.0, 11.0], &mut out);
    assert_eq!(out[..2], [10.0, 14.0]);
    assert!(out[2].is_nan());
    assert_eq!(out[3], 7.0);
}

#[test]
#[should_panic(expected = "JIT kernel called with slices")]
fn wrong_lengths_panic_instead_of_reading_past_the_end() {
    let mut pool = ExprPool::new();
    let x = pool.symbol("x", SymbolKind::State);
    let ex = pool.sym(x);
    let f = NativeFn::compile_jit(&pool, &[x], &[ex]).unwrap();
    f.eval(&[], &mut [0.0]);
}

// ----- plants ------------------------------------------------------------

/// The interpreter's plant and the JIT's, every bond variable an output.
fn plants(sys: &EquationSystem, backend: Backend) -> (Plant, Plant) {
    let names: Vec<String> = sys
        .bond_names
        .iter()
        .flat_map(|b| [format!("{b}.e"), format!("{b}.f")])
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let interp = Plant::builder(sys).outputs(&names).build().unwrap();
    let jit = Plant::builder(sys)
        .outputs(&names)
        .backend(backend)
        .build()
        .unwrap();
    (interp, jit)
}

fn compare_plants(name: &str, a: &mut Plant, b: &mut Plant, rng: &mut Rng, points: usize) {
    assert_eq!(a.evaluator(), Evaluator::Interpreter);
    assert_eq!(
        b.evaluator(),
        Evaluator::Jit,
        "{name}: the JIT did not build: {:?}",
        b.native_error()
    );
    assert!(b.is_native());
    let (n, m) = (a.state_count(), a.input_names().len());
    let (p, s) = (a.output_names().len(), a.switching_count());
    for _ in 0..points {
        let x: Vec<f64> = (0..n).map(|_| rng.uniform(-5.0, 5.0)).collect();
        let u: Vec<f64> = (0..m).map(|_| rng.uniform(-50.0, 50.0)).collect();
        let t = rng.uniform(0.0, 10.0);
        a.set_inputs(&u).unwrap();
        b.set_inputs(&u).unwrap();
        let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
        assert_eq!(a.rates(t, &x, &mut fa), b.rates(t, &x, &mut fb), "{name}");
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

/// Vs → R1 → node u → { R2 with u = i + i³ ; R3 → C }: Newton at every
/// evaluation.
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

/// Table friction, Coulomb friction (`sign`), a contact (`if`) and a
/// saturated drive (`min`/`max`) in one plant.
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
fn reference_paper_and_switching_models_match_bit_for_bit() {
    let mut rng = Rng(1);
    let models: Vec<(&str, BondGraph)> = vec![
        ("mass_spring_damper", models::mass_spring_damper()),
        ("two_inertias", models::two_inertias()),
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
        ("fig3_road", models::fig3_road()),
        ("fig5_cell", models::fig5_cell()),
        ("fig8b_dc_machine", models::fig8b_dc_machine()),
        ("fig9_fixed", models::fig9_fixed()),
        ("nonlinear loop (Newton)", nonlinear_loop()),
        ("switching model", switching_model()),
        ("chain(126)", models::chain(126)),
        ("tree(60)", models::tree(60)),
    ];
    for (name, g) in models {
        let sys = derive(&g).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (mut a, mut b) = plants(&sys, Backend::Jit);
        compare_plants(name, &mut a, &mut b, &mut rng, 150);
    }
}

#[test]
fn simulations_are_identical() {
    // Adaptive, stiff (Jacobian) and RK4 steps, state events and recorded
    // outputs: the traces agree bit for bit.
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
            let evaluator = plant.evaluator();
            let mut sim = Simulation::new(plant, method, 0.0, &[3.0, 0.0, 0.0]).unwrap();
            sim.set_inputs(&[1.5]).unwrap();
            let trace = sim.run(3.0, 0.05, &mut []).unwrap();
            (evaluator, trace, sim.events(), sim.stats())
        };
        let (n1, t1, e1, s1) = run(Backend::Interpreter);
        let (n2, t2, e2, s2) = run(Backend::Jit);
        assert_eq!((n1, n2), (Evaluator::Interpreter, Evaluator::Jit));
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

// ----- selection ---------------------------------------------------------

#[test]
fn without_a_c_compiler_native_runs_the_jit() {
    let opts = NativeOptions::new().compiler("/nonexistent/bondcell-test-cc");
    let sys = derive(&models::fig3_road()).unwrap();
    let (mut interp, mut plant) = plants(&sys, Backend::Native(opts));
    assert_eq!(plant.evaluator(), Evaluator::Jit);
    assert_eq!(plant.evaluator_name(), "JIT");
    assert!(plant.is_native());
    // Why C did not run is kept.
    match plant.native_error() {
        Some(NativeError::NoCompiler { compiler, .. }) => {
            assert_eq!(compiler, "/nonexistent/bondcell-test-cc")
        }
        other => panic!("expected NoCompiler, got {other:?}"),
    }
    let lib = plant.native_library().expect("the JIT's library");
    assert_eq!(lib.kind(), NativeKind::Jit);
    assert_eq!(lib.path(), std::path::Path::new(""));
    compare_plants(
        "fig3_road, Native without cc",
        &mut interp,
        &mut plant,
        &mut Rng(5),
        200,
    );
}

#[test]
fn the_evaluator_is_named() {
    let sys = derive(&models::dc_motor()).unwrap();
    let interp = Plant::new(&sys, &[], &[]).unwrap();
    assert_eq!(interp.evaluator_name(), "interpreter");
    assert!(!interp.is_native());
    assert!(interp.native_error().is_none());
    let jit = Plant::builder(&sys).backend(Backend::Jit).build().unwrap();
    assert_eq!(jit.evaluator_name(), "JIT");
    assert!(jit.native_error().is_none());
    assert_eq!(Evaluator::NativeC.name(), "native C");
    assert!(Evaluator::NativeC.is_native() && Evaluator::Jit.is_native());
    // With a C compiler, Native is C.
    let native = Plant::builder(&sys)
        .backend(Backend::Native(NativeOptions::new().cache_dir(
            std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("jit-test-cache"),
        )))
        .build()
        .unwrap();
    match native.native_error() {
        None => assert_eq!(native.evaluator(), Evaluator::NativeC),
        Some(e) => {
            eprintln!("note: no C compiler here ({e}): Native ran the JIT");
            assert_eq!(native.evaluator(), Evaluator::Jit);
        }
    }
}

#[test]
fn plants_and_kernels_can_move_between_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Plant>();
    send_sync::<NativeFn>();
    send_sync::<bondcell_sim::NativeLibrary>();
    let sys = derive(&models::two_inertias()).unwrap();
    let plant = Plant::builder(&sys).backend(Backend::Jit).build().unwrap();
    let model = std::sync::Arc::new(plant);
    let handles: Vec<_> = (0..2)
        .map(|i| {
            let mut p = (*model).clone();
            std::thread::spawn(move || {
                let mut dx = vec![0.0; p.state_count()];
                let x = vec![f64::from(i) + 0.5; p.state_count()];
                p.rates(0.0, &x, &mut dx).unwrap();
                dx
            })
        })
        .collect();
    for h in handles {
        assert!(h.join().unwrap().iter().all(|v| v.is_finite()));
    }
}
