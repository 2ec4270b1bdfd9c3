//! In-process native code without a C compiler: the interpreter's tapes
//! translated to machine code by Cranelift (feature `jit`, on by default).
//!
//! Each function of a [`NativeModule`](crate::NativeModule) is first
//! compiled to a [`Tape`] (the interpreter's own program: the same
//! negation folded into a subtraction, the same fused `a·tanh(x)`, the same
//! integer powers), then translated instruction by instruction into one
//! Cranelift function with the C kernels' prototype
//!
//! ```text
//! fn(x: *const f64, u: *const f64, w: *const f64, out: *mut f64)
//! ```
//!
//! so a [`NativeFn`](crate::NativeFn) calls it exactly as it calls a C
//! kernel. The results are the interpreter's, bit for bit, by
//! construction:
//!
//! - IEEE basic operations are Cranelift instructions (`fadd`, `fsub`,
//!   `fmul`, `fdiv`, `fneg`, `sqrt`, `fabs`, `fcmp`, `select`), each
//!   correctly rounded as the interpreter's; Cranelift never contracts a
//!   multiply and an add into an FMA unless asked, and NaN
//!   canonicalisation stays off;
//! - `x^n` for the tape's integer powers is the square-and-multiply chain
//!   of `__powidf2` (what `f64::powi` calls), as the C code writes it;
//! - everything else is a call to an `extern "C"` Rust function that
//!   does what the interpreter does, with the same code:
//!   `sin cos tan atan exp ln` (std, so the same libm), `powf`,
//!   [`math::tanh`](crate::math::tanh) and the fused `a·tanh(x)`,
//!   `f64::min`/`f64::max` (Rust's NaN rules; on x86-64 the selects they
//!   compile to, inline), and the tables' value and slope
//!   ([`bondcell_expr::Table`]).
//!
//! All the `unsafe` of the JIT (function pointers into the generated
//! code, the calls through them, the callbacks' table pointers, freeing
//! the code) sits in [`exec`].

mod exec;

use bondcell_expr::{Cmp, ExprId, ExprPool, Func, Symbol, Table};
use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::immediates::Ieee64;
use cranelift_codegen::ir::{types, AbiParam, InstBuilder, MemFlagsData, Signature, UserFuncName};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_codegen::Context;
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, FuncId, Linkage, Module};

pub(crate) use exec::Kernel;

use crate::tape::{Op, Tape};

/// `min`/`max` as instructions (selects) rather than calls: where the
/// selects are what Rust's `f64::min`/`max` compile to (x86-64, as the C
/// kernels already rely on; `tests/jit.rs` checks every pair of edge
/// values, signed zeros and NaNs included). A call keeps a kernel's live
/// values from staying in registers (every vector register is
/// caller-saved).
const INLINE_MIN_MAX: bool = cfg!(target_arch = "x86_64");

/// The extern functions a kernel may call, by the name it imports them as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Callee {
    /// `f64 → f64`: a [`Func`] other than sqrt, abs and sign (which are
    /// instructions), or tanh.
    Unary(Func),
    /// `(f64, f64) → f64`.
    Powf,
    MulTanh,
    Min,
    Max,
    /// `(*const Table, f64) → f64`.
    TableValue,
    TableSlope,
}

impl Callee {
    fn name(self) -> &'static str {
        match self {
            Callee::Unary(Func::Sin) => "bc_jit_sin",
            Callee::Unary(Func::Cos) => "bc_jit_cos",
            Callee::Unary(Func::Tan) => "bc_jit_tan",
            Callee::Unary(Func::Atan) => "bc_jit_atan",
            Callee::Unary(Func::Exp) => "bc_jit_exp",
            Callee::Unary(Func::Ln) => "bc_jit_ln",
            Callee::Unary(Func::Tanh) => "bc_jit_tanh",
            // Instructions, never called; kept total for the match.
            Callee::Unary(Func::Sqrt) => "bc_jit_sqrt",
            Callee::Unary(Func::Abs) => "bc_jit_abs",
            Callee::Unary(Func::Sign) => "bc_jit_sign",
            Callee::Powf => "bc_jit_powf",
            Callee::MulTanh => "bc_jit_mul_tanh",
            Callee::Min => "bc_jit_min",
            Callee::Max => "bc_jit_max",
            Callee::TableValue => "bc_jit_table_value",
            Callee::TableSlope => "bc_jit_table_slope",
        }
    }

    /// Takes a table pointer first.
    fn takes_table(self) -> bool {
        matches!(self, Callee::TableValue | Callee::TableSlope)
    }

    fn arity(self) -> usize {
        match self {
            Callee::Unary(_) => 1,
            _ => 2,
        }
    }
}

/// The compiled functions of one module, in the order given.
pub(crate) struct JitLibrary {
    pub(crate) kernels: Vec<Kernel>,
}

/// Compile every function of `functions` (roots over `vars`, read from
/// the three slices of `sizes`) into one block of machine code.
pub(crate) fn build(
    pool: &ExprPool,
    vars: &[Symbol],
    sizes: [usize; 3],
    functions: &[Vec<ExprId>],
) -> Result<JitLibrary, String> {
    let tapes: Vec<Tape> = functions
        .iter()
        .map(|roots| Tape::compile(pool, vars, roots))
        .collect();
    // Every table of every tape in one boxed slice: the kernels embed the
    // address of each (a heap block that moving the box does not move).
    let mut tables: Vec<Table> = Vec::new();
    let mut table_base = Vec::with_capacity(tapes.len());
    for t in &tapes {
        table_base.push(tables.len());
        tables.extend(t.tables().iter().cloned());
    }
    let tables: Box<[Table]> = tables.into_boxed_slice();

    let mut flags = settings::builder();
    let set = |f: &mut settings::Builder, k: &str, v: &str| {
        f.set(k, v)
            .map_err(|e| format!("cranelift setting {k}={v}: {e}"))
    };
    set(&mut flags, "opt_level", "speed")?;
    set(&mut flags, "use_colocated_libcalls", "false")?;
    set(&mut flags, "is_pic", "false")?;
    // NaN payloads pass through as the interpreter's do.
    set(&mut flags, "enable_nan_canonicalization", "false")?;
    let isa = cranelift_native::builder()
        .map_err(|e| format!("this host is not supported by cranelift: {e}"))?
        .finish(settings::Flags::new(flags))
        .map_err(|e| format!("cranelift target: {e}"))?;
    let mut builder = JITBuilder::with_isa(isa, default_libcall_names());
    builder.symbols(exec::callbacks());
    let mut module = JITModule::new(builder);

    let ptr = module.target_config().pointer_type();
    let call_conv = module.target_config().default_call_conv;
    let mut kernel_sig = Signature::new(call_conv);
    for _ in 0..4 {
        kernel_sig.params.push(AbiParam::new(ptr));
    }

    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    let mut ids: Vec<FuncId> = Vec::with_capacity(tapes.len());
    let mut imported: Vec<(Callee, FuncId)> = Vec::new();
    for (k, tape) in tapes.iter().enumerate() {
        let name = format!("bc_f{k}");
        let id = module
            .declare_function(&name, Linkage::Local, &kernel_sig)
            .map_err(|e| format!("declare {name}: {e}"))?;
        ctx.func.signature = kernel_sig.clone();
        ctx.func.name = UserFuncName::user(0, k as u32);
        translate(
            &mut module,
            &mut ctx,
            &mut fctx,
            &mut imported,
            tape,
            sizes,
            &tables[table_base[k]..],
        )?;
        module
            .define_function(id, &mut ctx)
            .map_err(|e| format!("compile {name}: {e:?}"))?;
        module.clear_context(&mut ctx);
        ids.push(id);
    }
    module
        .finalize_definitions()
        .map_err(|e| format!("finalize: {e}"))?;
    let code = exec::Code::new(module, tables);
    let kernels = ids
        .iter()
        .zip(&tapes)
        .map(|(&id, tape)| Kernel::new(&code, id, sizes, tape.output_count()))
        .collect();
    Ok(JitLibrary { kernels })
}

/// The body of one kernel: loads of the variables, the constants, the
/// tape's instructions in order, stores of the outputs.
fn translate(
    module: &mut JITModule,
    ctx: &mut Context,
    fctx: &mut FunctionBuilderContext,
    imported: &mut Vec<(Callee, FuncId)>,
    tape: &Tape,
    sizes: [usize; 3],
    tables: &[Table],
) -> Result<(), String> {
    let ptr = module.target_config().pointer_type();
    let call_conv = module.target_config().default_call_conv;
    let mut b = FunctionBuilder::new(&mut ctx.func, fctx);
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    b.seal_block(entry);
    let params = b.block_params(entry).to_vec();
    let (args, out) = (&params[..3], params[3]);
    // The kernels read and write only what their slices hold (the caller
    // checks the lengths), aligned, never trapping.
    let mem = MemFlagsData::trusted();
    let f64c = |b: &mut FunctionBuilder, v: f64| b.ins().f64const(Ieee64::with_bits(v.to_bits()));

    // The tape's register file as SSA values: a register holds the value
    // of its last write (the code is straight-line, so no phi is needed).
    let n_regs = tape
        .code()
        .iter()
        .map(|i| i.dst as usize + 1)
        .chain(tape.constants().iter().map(|&(r, _)| r as usize + 1))
        .max()
        .unwrap_or(0)
        .max(tape.var_count());
    let mut regs: Vec<Option<cranelift_codegen::ir::Value>> = vec![None; n_regs];
    // Variables, loaded where the tape reads them.
    let mut used = vec![false; n_regs];
    for ins in tape.code() {
        for r in operands(ins.op) {
            used[r as usize] = true;
        }
    }
    for &r in tape.output_registers() {
        used[r as usize] = true;
    }
    let mut start = 0;
    for (seg, &n) in sizes.iter().enumerate() {
        for i in 0..n {
            let r = start + i;
            if r < n_regs && used[r] {
                let off = i32::try_from(i * 8).map_err(|_| "a kernel argument is too long")?;
                regs[r] = Some(b.ins().load(types::F64, mem, args[seg], off));
            }
        }
        start += n;
    }
    for &(r, v) in tape.constants() {
        if used[r as usize] {
            regs[r as usize] = Some(f64c(&mut b, v));
        }
    }
    // Each callee imported into this function once.
    let mut refs: Vec<(Callee, cranelift_codegen::ir::FuncRef)> = Vec::new();
    let mut callee = |b: &mut FunctionBuilder,
                      module: &mut JITModule,
                      c: Callee|
     -> Result<cranelift_codegen::ir::FuncRef, String> {
        if let Some(&(_, r)) = refs.iter().find(|(k, _)| *k == c) {
            return Ok(r);
        }
        let id = match imported.iter().find(|(k, _)| *k == c) {
            Some(&(_, id)) => id,
            None => {
                let mut sig = Signature::new(call_conv);
                if c.takes_table() {
                    sig.params.push(AbiParam::new(ptr));
                    sig.params.push(AbiParam::new(types::F64));
                } else {
                    for _ in 0..c.arity() {
                        sig.params.push(AbiParam::new(types::F64));
                    }
                }
                sig.returns.push(AbiParam::new(types::F64));
                let id = module
                    .declare_function(c.name(), Linkage::Import, &sig)
                    .map_err(|e| format!("declare {}: {e}", c.name()))?;
                imported.push((c, id));
                id
            }
        };
        let r = module.declare_func_in_func(id, b.func);
        refs.push((c, r));
        Ok(r)
    };
    let call = |b: &mut FunctionBuilder, f, args: &[cranelift_codegen::ir::Value]| {
        let inst = b.ins().call(f, args);
        b.inst_results(inst)[0]
    };
    for ins in tape.code() {
        let v = |r: u32| regs[r as usize].expect("the tape reads a register it has written");
        let x = match ins.op {
            Op::Add(a, c) => b.ins().fadd(v(a), v(c)),
            Op::Sub(a, c) => b.ins().fsub(v(a), v(c)),
            Op::Mul(a, c) => b.ins().fmul(v(a), v(c)),
            Op::Div(a, c) => b.ins().fdiv(v(a), v(c)),
            Op::Neg(a) => b.ins().fneg(v(a)),
            Op::Square(a) => b.ins().fmul(v(a), v(a)),
            Op::Powi(a, n) => powi(&mut b, v(a), n),
            Op::Powf(a, c) => {
                let f = callee(&mut b, module, Callee::Powf)?;
                call(&mut b, f, &[v(a), v(c)])
            }
            Op::Call(Func::Sqrt, a) => b.ins().sqrt(v(a)),
            Op::Call(Func::Abs, a) => b.ins().fabs(v(a)),
            Op::Call(Func::Sign, a) => {
                // x > 0 ? 1 : (x < 0 ? -1 : 0): NaN gives 0, as Func::apply.
                let zero = f64c(&mut b, 0.0);
                let one = f64c(&mut b, 1.0);
                let minus = f64c(&mut b, -1.0);
                let gt = b.ins().fcmp(FloatCC::GreaterThan, v(a), zero);
                let lt = b.ins().fcmp(FloatCC::LessThan, v(a), zero);
                let neg = b.ins().select(lt, minus, zero);
                b.ins().select(gt, one, neg)
            }
            Op::Call(f, a) => {
                let f = callee(&mut b, module, Callee::Unary(f))?;
                call(&mut b, f, &[v(a)])
            }
            Op::Tanh(a) => {
                let f = callee(&mut b, module, Callee::Unary(Func::Tanh))?;
                call(&mut b, f, &[v(a)])
            }
            Op::MulTanh(a, c) => {
                let f = callee(&mut b, module, Callee::MulTanh)?;
                call(&mut b, f, &[v(a), v(c)])
            }
            // `f64::min`/`max` as LLVM lowers them on x86-64 (and the C
            // kernels' `bc_min`/`bc_max`): `isnan(a) ? b : (b < a ? b : a)`,
            // so a NaN operand yields the other and equal operands (±0) the
            // first. Elsewhere, the call of the interpreter's own code.
            Op::Min(a, c) | Op::Max(a, c) if INLINE_MIN_MAX => {
                let cc = if matches!(ins.op, Op::Min(..)) {
                    FloatCC::LessThan
                } else {
                    FloatCC::GreaterThan
                };
                let (a, c) = (v(a), v(c));
                let better = b.ins().fcmp(cc, c, a);
                let m = b.ins().select(better, c, a);
                let nan = b.ins().fcmp(FloatCC::Unordered, a, a);
                b.ins().select(nan, c, m)
            }
            Op::Min(a, c) => {
                let f = callee(&mut b, module, Callee::Min)?;
                call(&mut b, f, &[v(a), v(c)])
            }
            Op::Max(a, c) => {
                let f = callee(&mut b, module, Callee::Max)?;
                call(&mut b, f, &[v(a), v(c)])
            }
            Op::Compare(cmp, a, c) => {
                let cc = match cmp {
                    Cmp::Lt => FloatCC::LessThan,
                    Cmp::Le => FloatCC::LessThanOrEqual,
                    Cmp::Gt => FloatCC::GreaterThan,
                    Cmp::Ge => FloatCC::GreaterThanOrEqual,
                    Cmp::Eq => FloatCC::Equal,
                    // Rust's `!=`: true when unordered.
                    Cmp::Ne => FloatCC::NotEqual,
                };
                let holds = b.ins().fcmp(cc, v(a), v(c));
                let one = f64c(&mut b, 1.0);
                let zero = f64c(&mut b, 0.0);
                b.ins().select(holds, one, zero)
            }
            Op::Select(c, a, e) => {
                // `c != 0.0`: a NaN condition selects `a`, as the tape.
                let zero = f64c(&mut b, 0.0);
                let cond = b.ins().fcmp(FloatCC::NotEqual, v(c), zero);
                b.ins().select(cond, v(a), v(e))
            }
            Op::Table(t, a) | Op::TableSlope(t, a) => {
                let which = if matches!(ins.op, Op::Table(..)) {
                    Callee::TableValue
                } else {
                    Callee::TableSlope
                };
                let f = callee(&mut b, module, which)?;
                let addr = exec::table_address(&tables[t as usize]);
                let p = b.ins().iconst(ptr, addr);
                call(&mut b, f, &[p, v(a)])
            }
        };
        regs[ins.dst as usize] = Some(x);
    }
    for (k, &r) in tape.output_registers().iter().enumerate() {
        let off = i32::try_from(k * 8).map_err(|_| "too many outputs")?;
        let value = regs[r as usize].expect("an output register is written");
        b.ins().store(mem, value, out, off);
    }
    b.ins().return_(&[]);
    b.finalize(module.target_config());
    Ok(())
}

/// The registers an instruction reads.
fn operands(op: Op) -> Vec<u32> {
    match op {
        Op::Add(a, b)
        | Op::Sub(a, b)
        | Op::Mul(a, b)
        | Op::Div(a, b)
        | Op::Powf(a, b)
        | Op::MulTanh(a, b)
        | Op::Min(a, b)
        | Op::Max(a, b)
        | Op::Compare(_, a, b) => vec![a, b],
        Op::Neg(a) | Op::Square(a) | Op::Powi(a, _) | Op::Call(_, a) | Op::Tanh(a) => vec![a],
        Op::Select(c, a, b) => vec![c, a, b],
        Op::Table(_, a) | Op::TableSlope(_, a) => vec![a],
    }
}

/// `x^n` as `__powidf2` computes it (what `f64::powi` calls): `y = x` or
/// 1 by the lowest bit, then for each higher bit `x = x·x` and, when set,
/// `y = y·x`; `1/y` for negative `n`. `1·x` is exactly `x`, so the first
/// factor is taken as it is, as in the C code.
fn powi(
    b: &mut FunctionBuilder,
    base: cranelift_codegen::ir::Value,
    n: i32,
) -> cranelift_codegen::ir::Value {
    let mut m = n.unsigned_abs();
    let mut x = base;
    let mut y = (m & 1 == 1).then_some(x);
    loop {
        m >>= 1;
        if m == 0 {
            break;
        }
        x = b.ins().fmul(x, x);
        if m & 1 == 1 {
            y = Some(match y {
                None => x,
                Some(prev) => b.ins().fmul(prev, x),
            });
        }
    }
    let y = y.unwrap_or_else(|| b.ins().f64const(Ieee64::with_bits(1f64.to_bits())));
    if n < 0 {
        let one = b.ins().f64const(Ieee64::with_bits(1f64.to_bits()));
        b.ins().fdiv(one, y)
    } else {
        y
    }
}
