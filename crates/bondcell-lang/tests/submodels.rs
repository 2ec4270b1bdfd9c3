//! Sub-model instances build the graph of the flattened text.

use std::collections::BTreeSet;

use bondcell_graph::Law;
use bondcell_lang::{load, render_all, Model, SourceFile};

fn ok(text: &str) -> Model {
    match load("t.bg", text) {
        Ok(m) => m,
        Err(d) => panic!("{}", render_all(&SourceFile::new("t.bg", text), &d)),
    }
}

fn errors(text: &str) -> String {
    match load("t.bg", text) {
        Ok(_) => panic!("loaded:\n{text}"),
        Err(d) => render_all(&SourceFile::new("t.bg", text), &d),
    }
}

/// Everything about a graph that should not depend on how it was written:
/// element kinds, names and laws, bond ends, parameter values. Instance
/// prefixes `x.` are spelled `x_` so that a flattened text can match.
fn shape(
    m: &Model,
) -> (
    BTreeSet<String>,
    BTreeSet<(String, String)>,
    BTreeSet<String>,
) {
    let g = &m.graph;
    let norm = |s: &str| s.replace('.', "_");
    let law = |l: &Law| -> String {
        match *l {
            Law::Junction => String::new(),
            Law::Source(x) | Law::Modulus(x) | Law::Linear(x) | Law::Effort(x) | Law::Flow(x) => {
                norm(&g.pool().to_text(x))
            }
        }
    };
    let elements = g
        .elements()
        .map(|(_, e)| format!("{} {} {}", e.kind.symbol(), norm(&e.name), law(&e.law)))
        .collect();
    let bonds = g
        .bonds()
        .map(|(_, b)| (norm(&g.element(b.tail).name), norm(&g.element(b.head).name)))
        .collect();
    let params = m
        .parameters
        .iter()
        .map(|p| format!("{} = {}", norm(&p.name), p.value))
        .collect();
    (elements, bonds, params)
}

const AXLE: &str = "\
model axle(J = 1 [kg*m^2], b = 0.1)
    param loss = 2*b
    1 w
    I Jw = J
    R bw : e = loss*f*abs(f)
    bond w -> Jw, bw
    port shaft = w
end
";

#[test]
fn two_instances_match_the_flattened_text() {
    let text = format!(
        "{AXLE}\
param J0 = 4
Se T = 1
1 hub
TF G = 0.5
use axle as front(J = J0/2)
use axle as rear(b = 0.3)
bond T -> hub -> G -> front.shaft
bond hub -> rear.shaft
"
    );
    let flat = "\
param J0 = 4
Se T = 1
1 hub
TF G = 0.5
param front_J = J0/2
param front_b = 0.1
param front_loss = 2*front_b
1 front_w
I front_Jw = front_J
R front_bw : e = front_loss*f*abs(f)
bond front_w -> front_Jw, front_bw
param rear_J = 1
param rear_b = 0.3
param rear_loss = 2*rear_b
1 rear_w
I rear_Jw = rear_J
R rear_bw : e = rear_loss*f*abs(f)
bond rear_w -> rear_Jw, rear_bw
bond T -> hub -> G -> front_w
bond hub -> rear_w
";
    let (a, b) = (ok(&text), ok(flat));
    assert_eq!(a.graph.element_count(), b.graph.element_count());
    assert_eq!(a.graph.bond_count(), b.graph.bond_count());
    assert_eq!(shape(&a), shape(&b));
    assert!(a.graph.find_element("front.Jw").is_some());
    assert!(a.graph.find_element("rear.bw").is_some());
    assert_eq!(a.parameter("front.J"), Some(2.0));
    assert_eq!(a.parameter("rear.loss"), Some(0.6));
    assert_eq!(a.unit("rear.J"), Some("kg*m^2"));
    assert_eq!(
        a.instances
            .iter()
            .map(|i| (i.name.as_str(), i.model.as_str()))
            .collect::<Vec<_>>(),
        [("front", "axle"), ("rear", "axle")]
    );
}

#[test]
fn nested_instances_forward_ports_and_parameters() {
    let text = format!(
        "{AXLE}\
model car(J = 1, k = 3)
    param Jc = k*J
    use axle as ax(J = Jc)
    signal w = flow(ax.shaft)
    port drive = ax.shaft
end
Se T = 1
use car as a(J = 2)
use car as b
bond T -> a.drive
1 j
bond j -> b.drive
Sf S = 1
bond S -> j
signal wa = flow(a.ax.Jw)
signal wb = b.w
"
    );
    let m = ok(&text);
    assert_eq!(m.parameter("a.ax.J"), Some(6.0));
    assert_eq!(m.parameter("b.ax.J"), Some(3.0));
    let g = &m.graph;
    let t = g.find_element("T").unwrap();
    assert_eq!(g.element(g.bond(g.element(t).bonds[0]).head).name, "a.ax.w");
    assert!(m.signals.iter().any(|s| s.name == "a.w"));
    assert_eq!(
        m.instances
            .iter()
            .map(|i| i.name.as_str())
            .collect::<Vec<_>>(),
        ["a", "a.ax", "b", "b.ax"]
    );
}

#[test]
fn order_does_not_matter() {
    // Bonds and uses before the declarations they name, the model last.
    let text = "\
bond T -> x.shaft
use m as x(R0 = 2)
Se T = 1
model m(R0 = 1)
    bond j -> r
    R r = R0
    1 j
    port shaft = j
end
";
    let m = ok(text);
    assert_eq!(m.graph.element_count(), 3);
    assert_eq!(m.parameter("x.R0"), Some(2.0));
}

#[test]
fn named_bonds_sensors_and_initial_states_inside_instances() {
    let text = "\
model spring(c = 0.5, x0 = 0.1)
    0 n
    C k = c init x0
    bond b: n -> k
    signal force = effort(b)
    signal stretch = state(k)
    port end1 = n
end
Sf v = 1
use spring as s1(x0 = 0.2)
use spring as s2
0 n
bond v -> n
bond n -> s1.end1
bond n -> s2.end1
signal F1 = s1.force
";
    let m = ok(text);
    let g = &m.graph;
    assert!(g.find_bond("s1.b").is_some() && g.find_bond("s2.b").is_some());
    let k1 = g.find_element("s1.k").unwrap();
    let k2 = g.find_element("s2.k").unwrap();
    assert_eq!(m.initial_state(k1), 0.2);
    assert_eq!(m.initial_state(k2), 0.1);
}

#[test]
fn nesting_and_size_limits() {
    // A chain m0 → m1 → … → m19: deeper than MAX_NESTING.
    let mut text = String::new();
    for i in 0..20 {
        text.push_str(&format!("model m{i}\n    1 j\n"));
        if i < 19 {
            text.push_str(&format!("    use m{} as x\n    bond j -> x.sh\n", i + 1));
        }
        text.push_str("    port sh = j\nend\n");
    }
    text.push_str("Se s = 1\nuse m0 as top\nbond s -> top.sh\n");
    let r = errors(&text);
    assert!(
        r.contains("error: sub-models nested more than 16 deep"),
        "{r}"
    );
    // Doubling at every level: 2^12 instances, refused at the limit.
    let mut text = String::new();
    for i in 0..12 {
        text.push_str(&format!("model d{i}\n    1 j\n"));
        if i < 11 {
            text.push_str(&format!(
                "    use d{} as a\n    use d{} as b\n    bond j -> a.sh\n    bond j -> b.sh\n",
                i + 1,
                i + 1
            ));
        }
        text.push_str("    port sh = j\nend\n");
    }
    text.push_str("Se s = 1\nuse d0 as top\nbond s -> top.sh\n");
    let started = std::time::Instant::now();
    let r = errors(&text);
    assert!(
        r.contains("error: more than 1000 sub-model instances"),
        "{r}"
    );
    assert!(started.elapsed().as_secs() < 20);
    // Direct recursion.
    let r = errors("model m\n    1 j\n    use m as again\n    port sh = j\nend\nuse m as x\n");
    assert!(
        r.contains("t.bg:3:5: error: model `m` instantiates itself")
            && r.contains("the cycle is m → m"),
        "{r}"
    );
}

#[test]
fn warnings_do_not_stop_a_model() {
    let text = "param unused = 3\ninput u\nmodel spare\n    1 j\nend\nSe F = 1\n1 v\nbond F -> v\n";
    let m = ok(text);
    let w = render_all(&m.source, &m.warnings);
    assert!(
        w.contains("t.bg:1:1: warning: parameter `unused` is never used"),
        "{w}"
    );
    assert!(
        w.contains("t.bg:2:1: warning: input `u` is never used"),
        "{w}"
    );
    assert!(
        w.contains("t.bg:3:7: warning: model `spare` is never used"),
        "{w}"
    );
}

#[test]
fn continuous_controllers_inside_instances_keep_their_own_integrals() {
    // A PI speed loop as a sub-model: its integral `z` becomes a state per
    // instance, with the instance's start.
    let text = "\
model cruise(kp = 800, ki = 200, z0 = 0)
    input r [m/s]
    signal v = flow(car)
    signal z = integ(r - v, z0) [m]
    MSe drive = kp*(r - v) + ki*z
    1 body
    I car = 1000
    R drag = 50
    bond drive -> body -> car, drag
end
use cruise as a
use cruise as b(z0 = 0.25)
";
    let m = ok(text);
    let values = m.graph.parameter_values();
    let integrals: Vec<(String, f64)> = m
        .graph
        .signals()
        .filter_map(|(_, s)| match s.source {
            bondcell_graph::SignalSource::Integral { start, .. } => {
                Some((s.name.clone(), m.graph.pool().eval(start, &values)))
            }
            _ => None,
        })
        .collect();
    assert_eq!(
        integrals,
        [("a.z".to_string(), 0.0), ("b.z".to_string(), 0.25)]
    );
}

#[test]
fn integ_outside_a_whole_signal_is_refused_where_it_is_written() {
    let text = "\
input u
signal y = 2*integ(u)
Se E = 1
R Rl = integ(u)
bond E -> Rl
";
    let e = errors(text);
    assert!(e.contains("t.bg:2:14"), "{e}");
    assert!(e.contains("whole definition of a signal"), "{e}");
    let e = errors("input u\nsignal y = integ(u, u)\nSe E = 1\nR Rl = 1\nbond E -> Rl\n");
    assert!(e.contains("parameters only"), "{e}");
}

#[test]
fn two_dimensional_tables_read_rows_per_second_breakpoint() {
    let text = "\
input w [rad/s]
input u
table map(w, u) = [0, 100, 300], [0, 1] -> [[0, 10, 5], [20, 100, 60]]
signal T = map(w, u) [N*m]
MSe ICE = T
R load = 1
bond ICE -> load
";
    let m = ok(text);
    let g = &m.graph;
    let (_, sig) = g.signals().find(|(_, s)| s.name == "T").unwrap();
    let bondcell_graph::SignalSource::Expr(e) = sig.source else {
        panic!()
    };
    let mut v = vec![0.0; g.pool().symbol_count()];
    let w = g.pool().find_symbol("w").unwrap();
    let u = g.pool().find_symbol("u").unwrap();
    // Halfway on both axes of the cell [100, 300] × [0, 1].
    v[w.index()] = 200.0;
    v[u.index()] = 0.5;
    let mid = 0.5 * (0.5 * (10.0 + 5.0) + 0.5 * (100.0 + 60.0));
    assert!((g.pool().eval(e, &v) - mid).abs() < 1e-12);
    // Held beyond the edges.
    v[w.index()] = 500.0;
    v[u.index()] = 2.0;
    assert_eq!(g.pool().eval(e, &v), 60.0);

    let bad = errors("table m(a, b) = [0, 1], [0, 1, 2] -> [[0, 1], [1, 2]]\n");
    assert!(
        bad.contains("3 breakpoints in its second argument but 2 rows"),
        "{bad}"
    );
    let bad = errors("table m(a, b) = [0, 1], [0, 1] -> [[0, 1], [1, 2, 3]]\n");
    assert!(bad.contains("row 2 of table `m` has 3 values"), "{bad}");
    let bad = errors("input w\nsignal s = m(w)\ntable m(a, b) = [0, 1], [0, 1] -> [[0, 1], [1, 2]]\nSe E = 1\nR Rl = 1\nbond E -> Rl\n");
    assert!(bad.contains("2") && bad.contains("argument"), "{bad}");
}
