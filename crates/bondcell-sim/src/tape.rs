//! A compiled evaluation program: the DAG flattened into straight-line
//! instructions over a register file, with registers reused once their
//! value is dead, so that evaluating it allocates nothing and touches little
//! memory.
//!
//! Register layout: `0..n_vars` hold the variables (the caller writes them),
//! then the constants (written once), then temporaries.
//!
//! The functions are std's, but for `tanh`, which is
//! [`math::tanh`](crate::math::tanh) (as in the native code).

use bondcell_expr::{Cmp, ExprId, ExprPool, FastMap, Func, Node, Symbol, Table};

/// One instruction. Operands and results are register indices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Op {
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Neg(u32),
    Square(u32),
    Powi(u32, i32),
    Powf(u32, u32),
    Call(Func, u32),
    /// `tanh` is [`crate::math::tanh`], not libm's.
    Tanh(u32),
    /// `a·tanh(x)`, the tanh skipped when `a` is zero and `x` finite (then
    /// `a·x` has the same bits): a friction fade times a command that is
    /// often zero.
    MulTanh(u32, u32),
    Min(u32, u32),
    Max(u32, u32),
    Compare(Cmp, u32, u32),
    Select(u32, u32, u32),
    Table(u32, u32),
    TableSlope(u32, u32),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Instr {
    pub(crate) dst: u32,
    pub(crate) op: Op,
}

/// A compiled list of outputs over a fixed list of variables.
#[derive(Clone, Debug)]
pub struct Tape {
    code: Vec<Instr>,
    constants: Vec<(u32, f64)>,
    tables: Vec<Table>,
    n_vars: usize,
    n_regs: usize,
    outputs: Vec<u32>,
}

impl Tape {
    /// Compile `roots` as functions of `vars` (register `i` holds
    /// `vars[i]`). Every other symbol reached must have been substituted
    /// away; one left over reads as NaN.
    pub fn compile(pool: &ExprPool, vars: &[Symbol], roots: &[ExprId]) -> Tape {
        let order = pool.reachable(roots);
        let var_reg: FastMap<Symbol, u32> = vars
            .iter()
            .enumerate()
            .map(|(i, s)| (*s, i as u32))
            .collect();
        // A negation used once, by a sum, is folded into a subtraction.
        let mut uses: FastMap<ExprId, u32> = FastMap::default();
        for &id in &order {
            for &o in pool.node(id).operands().as_slice() {
                *uses.entry(o).or_insert(0) += 1;
            }
        }
        for &r in roots {
            *uses.entry(r).or_insert(0) += 1;
        }
        let folded = |e: ExprId| matches!(pool.node(e), Node::Neg(_)) && uses.get(&e) == Some(&1);
        let mut fused: FastMap<ExprId, (ExprId, ExprId)> = FastMap::default();
        for &id in &order {
            if let Node::Add(a, b) = pool.node(id) {
                if let (Node::Neg(nb), true) = (pool.node(b), folded(b)) {
                    fused.insert(id, (a, nb));
                } else if let (Node::Neg(na), true) = (pool.node(a), folded(a)) {
                    fused.insert(id, (b, na));
                }
            }
        }
        // A tanh used once, by a product, is computed inside it (and
        // skipped when the other factor is zero): `product → (factor, x)`.
        let mut scaled_tanh: FastMap<ExprId, (ExprId, ExprId)> = FastMap::default();
        for &id in &order {
            if let Node::Mul(a, b) = pool.node(id) {
                for (factor, t) in [(a, b), (b, a)] {
                    if let (Node::Call(Func::Tanh, x), Some(1)) = (pool.node(t), uses.get(&t)) {
                        if factor != t {
                            scaled_tanh.insert(id, (factor, x));
                            break;
                        }
                    }
                }
            }
        }
        // Skip exactly the negation each subtraction absorbed: in `-a + -b`
        // only one of the two is folded, the other is computed.
        let mut skip: FastMap<ExprId, ()> = FastMap::default();
        for (&product, &(factor, _)) in &scaled_tanh {
            if let Node::Mul(a, b) = pool.node(product) {
                skip.insert(if a == factor { b } else { a }, ());
            }
        }
        for (&sum, &(_, inner)) in &fused {
            if let Node::Add(a, b) = pool.node(sum) {
                for n in [a, b] {
                    if pool.node(n) == Node::Neg(inner) && folded(n) {
                        skip.insert(n, ());
                        break;
                    }
                }
            }
        }
        let effective = |id: ExprId| -> Vec<ExprId> {
            match (fused.get(&id), scaled_tanh.get(&id)) {
                (Some(&(x, y)), _) | (None, Some(&(x, y))) => vec![x, y],
                (None, None) => pool.node(id).operands().as_slice().to_vec(),
            }
        };
        // Last use of each node, to free its register after.
        let mut last_use: FastMap<ExprId, usize> = FastMap::default();
        for (i, &id) in order.iter().enumerate() {
            if skip.contains_key(&id) {
                continue;
            }
            for o in effective(id) {
                last_use.insert(o, i);
            }
        }
        for &r in roots {
            last_use.insert(r, usize::MAX);
        }
        let mut tape = Tape {
            code: Vec::with_capacity(order.len()),
            constants: Vec::new(),
            tables: Vec::new(),
            n_vars: vars.len(),
            n_regs: vars.len(),
            outputs: Vec::new(),
        };
        let mut reg: FastMap<ExprId, u32> = FastMap::default();
        let mut table_slot: FastMap<bondcell_expr::TableId, u32> = FastMap::default();
        let mut free: Vec<u32> = Vec::new();
        let mut nan_reg: Option<u32> = None;
        // Constants and variables first: they are never freed.
        for &id in &order {
            match pool.node(id) {
                Node::Const(bits) => {
                    let r = tape.n_regs as u32;
                    tape.n_regs += 1;
                    tape.constants.push((r, f64::from_bits(bits)));
                    reg.insert(id, r);
                }
                Node::Sym(s) => {
                    let r = match var_reg.get(&s) {
                        Some(&r) => r,
                        None => *nan_reg.get_or_insert_with(|| {
                            let r = tape.n_regs as u32;
                            tape.n_regs += 1;
                            tape.constants.push((r, f64::NAN));
                            r
                        }),
                    };
                    reg.insert(id, r);
                }
                _ => {}
            }
        }
        let fixed = tape.n_regs as u32;
        for (i, &id) in order.iter().enumerate() {
            let node = pool.node(id);
            if matches!(node, Node::Const(_) | Node::Sym(_)) {
                continue;
            }
            if skip.contains_key(&id) {
                continue;
            }
            let r = |e: ExprId| reg[&e];
            let op = match node {
                Node::Add(..) if fused.contains_key(&id) => {
                    let (x, y) = fused[&id];
                    Op::Sub(r(x), r(y))
                }
                Node::Add(a, b) => Op::Add(r(a), r(b)),
                Node::Mul(..) if scaled_tanh.contains_key(&id) => {
                    let (factor, x) = scaled_tanh[&id];
                    Op::MulTanh(r(factor), r(x))
                }
                Node::Mul(a, b) if a == b => Op::Square(r(a)),
                Node::Mul(a, b) => Op::Mul(r(a), r(b)),
                Node::Div(a, b) => Op::Div(r(a), r(b)),
                Node::Neg(a) => Op::Neg(r(a)),
                Node::Pow(a, b) => match pool.as_const(b) {
                    Some(2.0) => Op::Square(r(a)),
                    Some(n) if n.fract() == 0.0 && n.abs() <= 64.0 => Op::Powi(r(a), n as i32),
                    _ => Op::Powf(r(a), r(b)),
                },
                Node::Call(Func::Tanh, a) => Op::Tanh(r(a)),
                Node::Call(f, a) => Op::Call(f, r(a)),
                Node::Min(a, b) => Op::Min(r(a), r(b)),
                Node::Max(a, b) => Op::Max(r(a), r(b)),
                Node::Compare(c, a, b) => Op::Compare(c, r(a), r(b)),
                Node::If(c, a, b) => Op::Select(r(c), r(a), r(b)),
                Node::Table(t, a) | Node::TableSlope(t, a) => {
                    let slot = *table_slot.entry(t).or_insert_with(|| {
                        tape.tables.push(pool.table(t).clone());
                        tape.tables.len() as u32 - 1
                    });
                    if matches!(node, Node::Table(..)) {
                        Op::Table(slot, r(a))
                    } else {
                        Op::TableSlope(slot, r(a))
                    }
                }
                Node::Const(_) | Node::Sym(_) => continue,
            };
            // Free operands whose last use this is, then take a register.
            for o in effective(id) {
                if last_use.get(&o) == Some(&i) {
                    if let Some(&ro) = reg.get(&o) {
                        if ro >= fixed && !free.contains(&ro) {
                            free.push(ro);
                        }
                    }
                }
            }
            let dst = free.pop().unwrap_or_else(|| {
                tape.n_regs += 1;
                tape.n_regs as u32 - 1
            });
            reg.insert(id, dst);
            tape.code.push(Instr { dst, op });
        }
        tape.outputs = roots.iter().map(|r| reg[r]).collect();
        tape
    }

    /// Number of variables the tape reads.
    pub fn var_count(&self) -> usize {
        self.n_vars
    }

    /// Number of outputs.
    pub fn output_count(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (for reports).
    pub fn len(&self) -> usize {
        self.code.len()
    }

    /// True for a tape with no instruction.
    pub fn is_empty(&self) -> bool {
        self.code.is_empty()
    }

    /// A register file for this tape, constants loaded.
    pub fn registers(&self) -> Vec<f64> {
        let mut regs = vec![0.0; self.n_regs];
        for &(r, v) in &self.constants {
            regs[r as usize] = v;
        }
        regs
    }

    /// Run the tape: `regs[..var_count]` must hold the variables. Results
    /// are read with [`Tape::output`].
    #[inline]
    pub fn run(&self, regs: &mut [f64]) {
        for ins in &self.code {
            let v = |i: u32| regs[i as usize];
            let x = match ins.op {
                Op::Add(a, b) => v(a) + v(b),
                Op::Sub(a, b) => v(a) - v(b),
                Op::Mul(a, b) => v(a) * v(b),
                Op::Div(a, b) => v(a) / v(b),
                Op::Neg(a) => -v(a),
                Op::Square(a) => v(a) * v(a),
                Op::Powi(a, n) => v(a).powi(n),
                Op::Powf(a, b) => v(a).powf(v(b)),
                Op::Call(f, a) => f.apply(v(a)),
                Op::Tanh(a) => crate::math::tanh(v(a)),
                Op::MulTanh(a, x) => {
                    let (a, x) = (v(a), v(x));
                    if a == 0.0 && x.is_finite() {
                        a * x
                    } else {
                        a * crate::math::tanh(x)
                    }
                }
                Op::Min(a, b) => v(a).min(v(b)),
                Op::Max(a, b) => v(a).max(v(b)),
                Op::Compare(c, a, b) => f64::from(u8::from(c.holds(v(a), v(b)))),
                Op::Select(c, a, b) => {
                    if v(c) != 0.0 {
                        v(a)
                    } else {
                        v(b)
                    }
                }
                Op::Table(t, a) => self.tables[t as usize].value(v(a)),
                Op::TableSlope(t, a) => self.tables[t as usize].slope(v(a)),
            };
            regs[ins.dst as usize] = x;
        }
    }

    /// A register file of `L` lanes, constants loaded in every lane.
    pub(crate) fn lane_registers<const L: usize>(&self) -> Vec<[f64; L]> {
        let mut regs = vec![[0.0; L]; self.n_regs];
        for &(r, v) in &self.constants {
            regs[r as usize] = [v; L];
        }
        regs
    }

    /// [`Tape::run`] on `L` lanes at once (`regs[r][l]` is register `r`
    /// of lane `l`): one dispatch per instruction for all lanes, and each
    /// lane sees exactly the operations of [`Tape::run`], so the same bits.
    #[inline]
    pub(crate) fn run_lanes<const L: usize>(&self, regs: &mut [[f64; L]]) {
        use std::array::from_fn;
        for ins in &self.code {
            let v = |i: u32| regs[i as usize];
            let x: [f64; L] = match ins.op {
                Op::Add(a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| a[l] + b[l])
                }
                Op::Sub(a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| a[l] - b[l])
                }
                Op::Mul(a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| a[l] * b[l])
                }
                Op::Div(a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| a[l] / b[l])
                }
                Op::Neg(a) => v(a).map(|a| -a),
                Op::Square(a) => v(a).map(|a| a * a),
                Op::Powi(a, n) => v(a).map(|a| a.powi(n)),
                Op::Powf(a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| a[l].powf(b[l]))
                }
                Op::Call(f, a) => v(a).map(|a| f.apply(a)),
                Op::Tanh(a) => v(a).map(crate::math::tanh),
                Op::MulTanh(a, x) => {
                    let (a, x) = (v(a), v(x));
                    from_fn(|l| {
                        if a[l] == 0.0 && x[l].is_finite() {
                            a[l] * x[l]
                        } else {
                            a[l] * crate::math::tanh(x[l])
                        }
                    })
                }
                Op::Min(a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| a[l].min(b[l]))
                }
                Op::Max(a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| a[l].max(b[l]))
                }
                Op::Compare(c, a, b) => {
                    let (a, b) = (v(a), v(b));
                    from_fn(|l| f64::from(u8::from(c.holds(a[l], b[l]))))
                }
                Op::Select(c, a, b) => {
                    let (c, a, b) = (v(c), v(a), v(b));
                    from_fn(|l| if c[l] != 0.0 { a[l] } else { b[l] })
                }
                Op::Table(t, a) => v(a).map(|a| self.tables[t as usize].value(a)),
                Op::TableSlope(t, a) => v(a).map(|a| self.tables[t as usize].slope(a)),
            };
            regs[ins.dst as usize] = x;
        }
    }

    /// The instructions, in order (the JIT translates them one by one).
    #[cfg(feature = "jit")]
    pub(crate) fn code(&self) -> &[Instr] {
        &self.code
    }

    /// The constant registers and their values.
    #[cfg(feature = "jit")]
    pub(crate) fn constants(&self) -> &[(u32, f64)] {
        &self.constants
    }

    /// The tables, by the slot of [`Op::Table`] and [`Op::TableSlope`].
    #[cfg(feature = "jit")]
    pub(crate) fn tables(&self) -> &[Table] {
        &self.tables
    }

    /// The register of every output, in order.
    #[cfg(feature = "jit")]
    pub(crate) fn output_registers(&self) -> &[u32] {
        &self.outputs
    }

    /// The register of output `k`.
    pub(crate) fn output_register(&self, k: usize) -> usize {
        self.outputs[k] as usize
    }

    /// Output `k` after [`Tape::run`].
    #[inline]
    pub fn output(&self, regs: &[f64], k: usize) -> f64 {
        regs[self.outputs[k] as usize]
    }

    /// Copy every output into `out`.
    #[inline]
    pub fn outputs_into(&self, regs: &[f64], out: &mut [f64]) {
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = regs[r as usize];
        }
    }
}
