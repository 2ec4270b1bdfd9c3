//! The two C files of an FMU: `model.c`, the kernels written by the
//! simulator's code generator ([`bondcell_sim::NativeModule`]) over the
//! layout `x = states, u = inputs, w = [t, parameters…, tears…]`, and
//! `fmu.c`, the fmi2 functions ([`RUNTIME`]) with the model's sizes,
//! names and start values.

use std::fmt::Write;

use bondcell_sim::NativeModule;

use crate::layout::Layout;
use crate::Kind;

/// The hand-written fmi2 runtime; the FMI types go at its
/// `@@FMI2_TYPES@@` marker ([`FMI2_TYPES`]), the model data at its
/// `@@MODEL_DATA@@` marker.
pub const RUNTIME: &str = include_str!("runtime.c");

/// The FMI 2.0 types and the export attribute, shared by this runtime and
/// the cell controller's ([`crate::cell`]).
pub const FMI2_TYPES: &str = include_str!("fmi2_types.c");

/// `runtime` with the FMI types spliced in.
pub(crate) fn with_fmi2_types(runtime: &str) -> String {
    runtime.replacen("/* @@FMI2_TYPES@@ */\n", FMI2_TYPES, 1)
}

/// Value-reference ranges (value reference = model-variable index − 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Vrs {
    /// First parameter (always 0).
    pub param: usize,
    /// The co-simulation step parameter, if any.
    pub substep: Option<usize>,
    /// First input.
    pub input: usize,
    /// First state.
    pub state: usize,
    /// First state derivative.
    pub der: usize,
    /// First output or local (signals, then bond variables).
    pub out: usize,
    /// First sampled signal (a discrete output).
    pub held: usize,
    /// One past the last.
    pub end: usize,
}

impl Vrs {
    /// The ranges of `layout` exported as `kind`.
    pub fn new(layout: &Layout, kind: Kind) -> Vrs {
        let np = layout.params.len();
        let substep = kind.has_cs().then_some(np);
        let input = np + usize::from(substep.is_some());
        let state = input + layout.inputs.len();
        let der = state + layout.states.len();
        let out = der + layout.states.len();
        let held = out + layout.outputs.len();
        Vrs {
            param: 0,
            substep,
            input,
            state,
            der,
            out,
            held,
            end: held + layout.sampled.len(),
        }
    }
}

/// `model.c`: the kernels, in the order the runtime calls them: rates,
/// outputs, event indicators, calculated parameters, the Newton blocks,
/// then (with sampled signals) their periods and starts and one kernel per
/// sampled value, then (when there is one) the Jacobian, then (when there
/// are any) the signed laws of the parameters.
pub fn kernels(layout: &Layout) -> String {
    let mut m = NativeModule::new(&layout.pool, &layout.vars, layout.sizes);
    let idx = [
        m.add(&layout.rates),
        m.add(&layout.output_roots),
        m.add(&layout.switching),
        m.add(
            &layout
                .calculated
                .iter()
                .map(|&(_, e)| e)
                .collect::<Vec<_>>(),
        ),
    ];
    debug_assert_eq!(idx, [0, 1, 2, 3]);
    for b in &layout.blocks {
        m.add(&b.roots);
    }
    if !layout.sampled.is_empty() {
        m.add(&layout.sample_timing);
        for x in &layout.sampled {
            m.add(&[x.value]);
        }
    }
    if let Some(j) = &layout.jacobian {
        m.add(j);
    }
    if !layout.signed.is_empty() {
        m.add(&layout.signed.iter().map(|l| l.law).collect::<Vec<_>>());
    }
    m.source()
}

/// A C string literal.
fn c_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for b in s.bytes() {
        match b {
            b'"' => out.push_str("\\\""),
            b'\\' => out.push_str("\\\\"),
            b'?' => out.push_str("\\?"), // no trigraphs
            0x20..=0x7e => out.push(b as char),
            _ => {
                let _ = write!(out, "\\{b:03o}");
            }
        }
    }
    out.push('"');
    out
}

/// A C double literal that reads back exactly.
fn c_double(v: f64) -> String {
    if v.is_nan() {
        "NAN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "HUGE_VAL" } else { "(-HUGE_VAL)" }.into()
    } else {
        // `{:e}` is the shortest round-trip form; C reads it as a double.
        format!("{v:e}")
    }
}

fn array<T>(
    s: &mut String,
    ty: &str,
    name: &str,
    items: &[T],
    empty: &str,
    f: impl Fn(&T) -> String,
) {
    let _ = write!(s, "static const {ty} {name}[] = {{");
    if items.is_empty() {
        s.push_str(empty);
    }
    for (i, it) in items.iter().enumerate() {
        if i % 4 == 0 {
            s.push_str("\n    ");
        } else {
            s.push(' ');
        }
        let _ = write!(s, "{},", f(it));
    }
    s.push_str("\n};\n");
}

/// `fmu.c`: the runtime with the model data of `layout`.
pub fn fmu_c(layout: &Layout, kind: Kind, guid: &str, model_name: &str, substep: f64) -> String {
    let v = Vrs::new(layout, kind);
    let mut d = String::new();
    d.push_str("/* ----- model data (generated by bondcell-fmu) ----- */\n");
    sizes(&mut d, layout, kind, &v);
    identity(&mut d, guid, model_name, substep);
    starts_and_names(&mut d, layout);
    newton_blocks(&mut d, layout);
    let sample_kernels = sample_and_optional_kernels(&mut d, layout);
    signed_laws(&mut d, layout);
    sampled_signals(&mut d, layout, &sample_kernels);
    d.push_str("/* ----- end of model data ----- */\n");
    let header = format!(
        "/* fmi2 functions of the bondcell model {}: generated by bondcell-fmu, do not edit.\n * Build: cc -std=c99 -O2 -fPIC -shared -fno-math-errno -ffp-contract=off \\\n *          -o MODEL.so model.c fmu.c -lm\n */\n",
        model_name.replace("*/", "* /")
    );
    format!(
        "{header}{}",
        with_fmi2_types(RUNTIME).replacen("/* @@MODEL_DATA@@ */\n", &d, 1)
    )
}

/// Index of the first Newton block's kernel in `model.c` (after rates,
/// outputs, event indicators and calculated parameters; see [`kernels`]).
const FIRST_BLOCK_KERNEL: usize = 4;

/// The prototype of kernel `k` of `model.c`.
fn declare_kernel(d: &mut String, k: usize) {
    let _ = writeln!(
        d,
        "void bc_f{k}(const double *restrict, const double *restrict, const double *restrict, double *restrict);"
    );
}

/// The sizes, the interfaces and the value-reference ranges, as macros
/// (the runtime sizes its arrays and `#if`s its parts by them).
fn sizes(d: &mut String, layout: &Layout, kind: Kind, v: &Vrs) {
    let rj = layout
        .blocks
        .iter()
        .map(|b| b.len + b.len * b.len)
        .max()
        .unwrap_or(0);
    for (name, value) in [
        ("BC_NX", layout.states.len()),
        ("BC_NU", layout.inputs.len() + layout.sampled.len()),
        ("BC_NUI", layout.inputs.len()),
        ("BC_NS", layout.sampled.len()),
        ("BC_NSIG", layout.n_signals),
        ("BC_HAS_JAC", usize::from(layout.jacobian.is_some())),
        ("BC_NP", layout.params.len()),
        ("BC_NT", layout.n_tears),
        ("BC_NY", layout.outputs.len()),
        ("BC_NZ", layout.switching.len()),
        ("BC_NC", layout.calculated.len()),
        ("BC_NB", layout.blocks.len()),
        ("BC_RJ", rj),
        ("BC_ME", usize::from(kind.has_me())),
        ("BC_CS", usize::from(kind.has_cs())),
        ("BC_HAS_SUBSTEP", usize::from(v.substep.is_some())),
        ("BC_VR_PARAM", v.param),
        ("BC_VR_INPUT", v.input),
        ("BC_VR_STATE", v.state),
        ("BC_VR_DER", v.der),
        ("BC_VR_OUT", v.out),
        ("BC_VR_HELD", v.held),
        ("BC_VR_END", v.end),
    ] {
        let _ = writeln!(d, "#define {name} {value}");
    }
    let _ = writeln!(
        d,
        "#define BC_VR_SUBSTEP {}u",
        v.substep.map_or(u32::MAX as usize, |k| k)
    );
}

/// The GUID and name the runtime checks and reports, and the default
/// co-simulation substep.
fn identity(d: &mut String, guid: &str, model_name: &str, substep: f64) {
    let _ = writeln!(d, "static const char bc_guid[] = {};", c_string(guid));
    let _ = writeln!(
        d,
        "static const char bc_model_name[] = {};",
        c_string(model_name)
    );
    let _ = writeln!(
        d,
        "static const double bc_substep0 = {};",
        c_double(substep)
    );
}

/// Start values of the states and parameters, the parameters' and
/// states' names (for messages), and which parameters are calculated.
fn starts_and_names(d: &mut String, layout: &Layout) {
    array(d, "double", "bc_x0", &layout.states, "0.0", |s| {
        c_double(s.start)
    });
    array(d, "double", "bc_p0", &layout.params, "0.0", |p| {
        c_double(p.value)
    });
    array(
        d,
        "unsigned char",
        "bc_p_calculated",
        &layout.params,
        "0",
        |p| u8::from(p.calculated).to_string(),
    );
    array(
        d,
        "char *const",
        "bc_param_names",
        &layout.params,
        "0",
        |p| c_string(&p.var.name),
    );
    array(
        d,
        "char *const",
        "bc_state_names",
        &layout.states,
        "0",
        |s| c_string(&s.name),
    );
    array(
        d,
        "unsigned",
        "bc_calc_index",
        &layout.calculated,
        "0",
        |(i, _)| i.to_string(),
    );
}

/// The Newton blocks: sizes, first tears, names, and their kernels.
fn newton_blocks(d: &mut String, layout: &Layout) {
    let nb = layout.blocks.len();
    array(d, "int", "bc_block_len", &layout.blocks, "0", |b| {
        b.len.to_string()
    });
    array(d, "int", "bc_block_first", &layout.blocks, "0", |b| {
        b.first.to_string()
    });
    array(
        d,
        "char *const",
        "bc_block_names",
        &layout.blocks,
        "0",
        |b| c_string(&b.names),
    );
    for k in 0..nb {
        declare_kernel(d, FIRST_BLOCK_KERNEL + k);
    }
    let kernels: Vec<usize> = (0..nb).map(|k| FIRST_BLOCK_KERNEL + k).collect();
    array(d, "bc_kernel", "bc_block_kernel", &kernels, "0", |k| {
        format!("bc_f{k}")
    });
}

/// The kernels after the Newton blocks, in [`kernels`]' order: with
/// sampled signals the timing kernel then one per value, then the
/// Jacobian and the signed laws when there are any. Returns the sampled
/// signals' kernels (timing first).
fn sample_and_optional_kernels(d: &mut String, layout: &Layout) -> Vec<usize> {
    let ns = layout.sampled.len();
    let first = FIRST_BLOCK_KERNEL + layout.blocks.len();
    let sample_kernels: Vec<usize> = if ns > 0 {
        (first..=first + ns).collect()
    } else {
        Vec::new()
    };
    for &k in &sample_kernels {
        declare_kernel(d, k);
    }
    if ns > 0 {
        let _ = writeln!(d, "#define BC_SAMPLE_TIMING bc_f{first}");
    }
    let mut next = first + if ns > 0 { ns + 1 } else { 0 };
    for (name, present) in [
        ("BC_JACOBIAN", layout.jacobian.is_some()),
        ("BC_LAWS", !layout.signed.is_empty()),
    ] {
        if present {
            declare_kernel(d, next);
            let _ = writeln!(d, "#define {name} bc_f{next}");
            next += 1;
        }
    }
    sample_kernels
}

/// The signed laws: the message's start, the reason, whether zero is
/// admitted, whether the law is one parameter, and the parameters it
/// reads (bc_law_use[bc_law_use_first[i]..bc_law_use_first[i + 1]]).
fn signed_laws(d: &mut String, layout: &Layout) {
    let signed = &layout.signed;
    let _ = writeln!(d, "#define BC_NL {}", signed.len());
    // (Only with laws: the runtime reads them under `#if BC_NL > 0`.)
    if signed.is_empty() {
        return;
    }
    array(d, "char *const", "bc_law_text", signed, "0", |l| {
        c_string(&l.text)
    });
    array(d, "char *const", "bc_law_reason", signed, "0", |l| {
        c_string(l.reason)
    });
    array(d, "unsigned char", "bc_law_zero_ok", signed, "0", |l| {
        u8::from(l.zero_ok).to_string()
    });
    array(d, "unsigned char", "bc_law_bare", signed, "0", |l| {
        u8::from(l.bare).to_string()
    });
    let mut use_first = vec![0usize];
    for l in signed {
        use_first.push(use_first[use_first.len() - 1] + l.uses.len());
    }
    array(
        d,
        "int",
        "bc_law_use_first",
        &use_first,
        "0",
        usize::to_string,
    );
    let uses: Vec<usize> = signed.iter().flat_map(|l| l.uses.iter().copied()).collect();
    array(d, "int", "bc_law_use", &uses, "0", usize::to_string);
}

/// The kernel of each sampled value (`sample_kernels` but the timing
/// one) and the sampled signals' names.
fn sampled_signals(d: &mut String, layout: &Layout, sample_kernels: &[usize]) {
    array(
        d,
        "bc_kernel",
        "bc_sample_kernel",
        sample_kernels.get(1..).unwrap_or(&[]),
        "0",
        |k| format!("bc_f{k}"),
    );
    array(
        d,
        "char *const",
        "bc_sample_names",
        &layout.sampled,
        "0",
        |x| c_string(&x.var.name),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_literals() {
        assert_eq!(c_string("a\"b\\c?\n"), "\"a\\\"b\\\\c\\?\\012\"");
        assert_eq!(c_double(0.1), "1e-1");
        assert_eq!(c_double(1300.0), "1.3e3");
        assert_eq!(c_double(-0.0), "-0e0");
        assert_eq!("1.3e3".parse::<f64>().unwrap(), 1300.0);
    }

    #[test]
    fn the_runtime_has_its_marker() {
        assert_eq!(RUNTIME.matches("/* @@MODEL_DATA@@ */\n").count(), 1);
        assert_eq!(RUNTIME.matches("/* @@FMI2_TYPES@@ */\n").count(), 1);
        assert_eq!(
            crate::cell::CELL_RUNTIME
                .matches("/* @@FMI2_TYPES@@ */\n")
                .count(),
            1
        );
    }
}
