//! The only `unsafe` of the JIT backend: function pointers into the code
//! Cranelift generated, the calls through them, the table pointers the
//! callbacks receive, and freeing the code.
//!
//! Soundness rests on four facts:
//!
//! 1. the code lives in a [`Code`], which frees it (once) only on drop,
//!    and every [`Kernel`] holds an `Arc<Code>`, so no function pointer
//!    outlives the memory it points into;
//! 2. a kernel is a function [`super::translate`] generated with exactly
//!    the [`KernelFn`] signature (four pointer arguments, no result, the
//!    platform's C calling convention), finalised (executable) before its
//!    pointer is taken;
//! 3. that function reads exactly `sizes[k]` doubles from argument `k` and
//!    writes exactly `n_out` doubles to the output (its loads and stores
//!    are at offsets below those counts, written by `translate` from the
//!    same sizes), keeps no pointer and touches no other memory but the
//!    tables: [`Kernel::call`] checks the slice lengths before every call;
//! 4. the only pointers the generated code passes to the callbacks are
//!    addresses of [`Table`]s inside `Code::_tables`, a boxed slice that
//!    lives (unmoved: a box's heap block stays where it is) as long as the
//!    code.

use std::sync::{Arc, Mutex};

use bondcell_expr::Table;
use cranelift_jit::JITModule;
use cranelift_module::FuncId;

/// Prototype of every generated kernel, as the C ones.
type KernelFn = unsafe extern "C" fn(*const f64, *const f64, *const f64, *mut f64);

/// Generated code and the tables it reads; freed on drop.
pub(crate) struct Code {
    /// `Mutex` for `Sync` (a `JITModule` is `Send` only): it is locked
    /// only to look a function up while building, and to free the code.
    module: Mutex<Option<JITModule>>,
    /// Read by the generated code only, through the addresses it embeds.
    _tables: Box<[Table]>,
}

impl Code {
    /// Take ownership of finalised code and of the tables whose addresses
    /// it embeds ([`table_address`] of elements of `tables`).
    pub(crate) fn new(module: JITModule, tables: Box<[Table]>) -> Arc<Code> {
        Arc::new(Code {
            module: Mutex::new(Some(module)),
            _tables: tables,
        })
    }
}

impl Drop for Code {
    fn drop(&mut self) {
        let module = self.module.get_mut().unwrap_or_else(|e| e.into_inner());
        if let Some(m) = module.take() {
            // SAFETY: this is the last owner of the code: every `Kernel`
            // holds an `Arc<Code>`, so none is left to call into it, and no
            // call is running (a call borrows its kernel).
            unsafe { m.free_memory() };
        }
    }
}

/// The address of a table, as the generated code passes it to the table
/// callbacks; `t` must be an element of the slice given to [`Code::new`].
pub(crate) fn table_address(t: &Table) -> i64 {
    t as *const Table as usize as i64
}

/// One generated function, with the lengths it reads and writes.
#[derive(Clone)]
pub(crate) struct Kernel {
    f: KernelFn,
    sizes: [usize; 3],
    n_out: usize,
    _code: Arc<Code>,
}

impl Kernel {
    /// The finalised function `id` of `code`, which `translate` generated
    /// for this layout (fact 2 and 3 of the module notes).
    pub(crate) fn new(code: &Arc<Code>, id: FuncId, sizes: [usize; 3], n_out: usize) -> Kernel {
        let guard = code.module.lock().unwrap_or_else(|e| e.into_inner());
        let module = guard
            .as_ref()
            .expect("the code is alive while a kernel is made");
        let p = module.get_finalized_function(id);
        // SAFETY: `p` is the entry of a finalised function Cranelift
        // compiled with exactly the `KernelFn` signature (fact 2); it stays
        // valid while `code` lives, which the kernel's `Arc` ensures.
        let f = unsafe { std::mem::transmute::<*const u8, KernelFn>(p) };
        drop(guard);
        Kernel {
            f,
            sizes,
            n_out,
            _code: Arc::clone(code),
        }
    }

    /// Evaluate: `out = f(a, b, c)`.
    ///
    /// # Panics
    /// If a slice length differs from the layout the kernel was generated
    /// for.
    #[inline]
    pub(crate) fn call(&self, a: &[f64], b: &[f64], c: &[f64], out: &mut [f64]) {
        let ok = (a.len() == self.sizes[0])
            & (b.len() == self.sizes[1])
            & (c.len() == self.sizes[2])
            & (out.len() == self.n_out);
        if !ok {
            self.wrong_lengths(a.len(), b.len(), c.len(), out.len());
        }
        // SAFETY: the lengths were just checked against what the kernel
        // reads (`sizes`) and writes (`n_out`) (fact 3); `out` is a unique
        // borrow, so no input aliases it; the code is alive as `self._code`
        // holds it (fact 1).
        unsafe { (self.f)(a.as_ptr(), b.as_ptr(), c.as_ptr(), out.as_mut_ptr()) }
    }

    #[cold]
    #[inline(never)]
    fn wrong_lengths(&self, a: usize, b: usize, c: usize, out: usize) -> ! {
        panic!(
            "JIT kernel called with slices of {a}, {b}, {c} values and {out} outputs; \
             it was generated for {:?} values and {} outputs",
            self.sizes, self.n_out
        );
    }
}

// ----- the callbacks: the interpreter's own operations ------------------

extern "C" fn bc_jit_sin(x: f64) -> f64 {
    bondcell_expr::Func::Sin.apply(x)
}
extern "C" fn bc_jit_cos(x: f64) -> f64 {
    bondcell_expr::Func::Cos.apply(x)
}
extern "C" fn bc_jit_tan(x: f64) -> f64 {
    bondcell_expr::Func::Tan.apply(x)
}
extern "C" fn bc_jit_atan(x: f64) -> f64 {
    bondcell_expr::Func::Atan.apply(x)
}
extern "C" fn bc_jit_exp(x: f64) -> f64 {
    bondcell_expr::Func::Exp.apply(x)
}
extern "C" fn bc_jit_ln(x: f64) -> f64 {
    bondcell_expr::Func::Ln.apply(x)
}
/// The tape's `Op::Tanh`.
extern "C" fn bc_jit_tanh(x: f64) -> f64 {
    crate::math::tanh(x)
}
/// Instructions in the generated code; defined so that every callee name
/// resolves.
extern "C" fn bc_jit_sqrt(x: f64) -> f64 {
    bondcell_expr::Func::Sqrt.apply(x)
}
extern "C" fn bc_jit_abs(x: f64) -> f64 {
    bondcell_expr::Func::Abs.apply(x)
}
extern "C" fn bc_jit_sign(x: f64) -> f64 {
    bondcell_expr::Func::Sign.apply(x)
}
/// The tape's `Op::Powf`.
extern "C" fn bc_jit_powf(a: f64, b: f64) -> f64 {
    a.powf(b)
}
/// The tape's `Op::MulTanh`, statement for statement.
extern "C" fn bc_jit_mul_tanh(a: f64, x: f64) -> f64 {
    if a == 0.0 && x.is_finite() {
        a * x
    } else {
        a * crate::math::tanh(x)
    }
}
/// The tape's `Op::Min`: Rust's `f64::min` (a NaN operand yields the other).
extern "C" fn bc_jit_min(a: f64, b: f64) -> f64 {
    a.min(b)
}
/// The tape's `Op::Max`.
extern "C" fn bc_jit_max(a: f64, b: f64) -> f64 {
    a.max(b)
}
/// The tape's `Op::Table`.
extern "C" fn bc_jit_table_value(t: *const Table, v: f64) -> f64 {
    // SAFETY: the generated code passes only addresses of tables that the
    // running kernel's `Code` owns (fact 4), alive and never mutated.
    unsafe { &*t }.value(v)
}
/// The tape's `Op::TableSlope`.
extern "C" fn bc_jit_table_slope(t: *const Table, v: f64) -> f64 {
    // SAFETY: as for `bc_jit_table_value`.
    unsafe { &*t }.slope(v)
}

/// Every callback by the name the generated code imports it as.
pub(crate) fn callbacks() -> Vec<(&'static str, *const u8)> {
    type U = extern "C" fn(f64) -> f64;
    type B = extern "C" fn(f64, f64) -> f64;
    type T = extern "C" fn(*const Table, f64) -> f64;
    vec![
        ("bc_jit_sin", bc_jit_sin as U as *const u8),
        ("bc_jit_cos", bc_jit_cos as U as *const u8),
        ("bc_jit_tan", bc_jit_tan as U as *const u8),
        ("bc_jit_atan", bc_jit_atan as U as *const u8),
        ("bc_jit_exp", bc_jit_exp as U as *const u8),
        ("bc_jit_ln", bc_jit_ln as U as *const u8),
        ("bc_jit_tanh", bc_jit_tanh as U as *const u8),
        ("bc_jit_sqrt", bc_jit_sqrt as U as *const u8),
        ("bc_jit_abs", bc_jit_abs as U as *const u8),
        ("bc_jit_sign", bc_jit_sign as U as *const u8),
        ("bc_jit_powf", bc_jit_powf as B as *const u8),
        ("bc_jit_mul_tanh", bc_jit_mul_tanh as B as *const u8),
        ("bc_jit_min", bc_jit_min as B as *const u8),
        ("bc_jit_max", bc_jit_max as B as *const u8),
        ("bc_jit_table_value", bc_jit_table_value as T as *const u8),
        ("bc_jit_table_slope", bc_jit_table_slope as T as *const u8),
    ]
}
