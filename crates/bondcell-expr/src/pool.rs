//! The pool that owns the DAG: interning, symbols, tables, and the smart
//! constructors that simplify as they build.

use crate::hash::{FastMap, FastSet};

use crate::node::{Cmp, ExprId, Func, MapId, Node, Symbol, SymbolKind, TableId};
use crate::ExprError;

/// A named symbol of the pool.
#[derive(Clone, Debug, PartialEq)]
pub struct SymbolInfo {
    /// Name as the user wrote it (`I1.p`, `rho`, `t`).
    pub name: String,
    /// What the symbol stands for.
    pub kind: SymbolKind,
}

/// A 1-D table: breakpoints strictly increasing, linear in between, clamped
/// outside.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Name for printing.
    pub name: String,
    /// Breakpoints, strictly increasing.
    pub x: Vec<f64>,
    /// Values at the breakpoints.
    pub y: Vec<f64>,
}

impl Table {
    /// Index `i` of the segment `[x[i], x[i+1]]` that holds `v` (clamped).
    fn segment(&self, v: f64) -> usize {
        let n = self.x.len();
        if n < 2 || v <= self.x[0] {
            return 0;
        }
        if v >= self.x[n - 1] {
            return n - 2;
        }
        // partition_point: first breakpoint greater than v.
        self.x
            .partition_point(|&b| b <= v)
            .saturating_sub(1)
            .min(n - 2)
    }

    /// Interpolated value at `v`.
    pub fn value(&self, v: f64) -> f64 {
        if self.x.len() == 1 {
            return self.y[0];
        }
        let n = self.x.len();
        if v <= self.x[0] {
            return self.y[0];
        }
        if v >= self.x[n - 1] {
            return self.y[n - 1];
        }
        let i = self.segment(v);
        let s = (v - self.x[i]) / (self.x[i + 1] - self.x[i]);
        self.y[i] + s * (self.y[i + 1] - self.y[i])
    }

    /// Slope at `v`: that of the segment holding `v`, zero outside the table.
    pub fn slope(&self, v: f64) -> f64 {
        let n = self.x.len();
        if n < 2 || v < self.x[0] || v > self.x[n - 1] {
            return 0.0;
        }
        let i = self.segment(v);
        (self.y[i + 1] - self.y[i]) / (self.x[i + 1] - self.x[i])
    }
}

/// Owner of an expression DAG. Structurally equal nodes are stored once, so
/// equal expressions have equal [`ExprId`]s and shared sub-expressions cost
/// nothing.
#[derive(Clone, Debug, Default)]
pub struct ExprPool {
    nodes: Vec<Node>,
    index: FastMap<Node, ExprId>,
    symbols: Vec<SymbolInfo>,
    symbol_nodes: Vec<ExprId>,
    symbol_index: FastMap<String, Symbol>,
    tables: Vec<Table>,
    /// 2-D tables, as 1-D tables.
    maps: Vec<Map>,
}

/// At least one point, finite numbers, strictly increasing breakpoints.
fn check_table(name: &str, x: &[f64], y: &[f64]) -> Result<(), ExprError> {
    let bad = |reason: String| ExprError::BadTable {
        name: name.to_string(),
        reason,
    };
    if x.is_empty() || x.len() != y.len() {
        return Err(bad(format!(
            "{} breakpoints but {} values",
            x.len(),
            y.len()
        )));
    }
    if let Some(i) = x.iter().chain(y).position(|v| !v.is_finite()) {
        return Err(bad(format!(
            "entry {} is not a finite number",
            i % x.len() + 1
        )));
    }
    if let Some(i) = x.windows(2).position(|w| w[1] <= w[0]) {
        return Err(bad(format!(
            "breakpoint {} is not larger than the one before it",
            i + 2
        )));
    }
    Ok(())
}

/// A 2-D table stored as 1-D ones: per row of the second argument, its
/// weight (a hat function of `y`) and its values (a table of `x`).
#[derive(Clone, Debug)]
pub(crate) struct Map {
    pub name: String,
    pub rows: Vec<(TableId, TableId)>,
}

fn bits(v: f64) -> u64 {
    // Fold -0.0 into 0.0 so that both intern as one node.
    if v == 0.0 {
        0.0f64.to_bits()
    } else {
        v.to_bits()
    }
}

// Guards like `if x == 0.0` read as the algebra they implement; float
// literal patterns would hide that -0.0 matches too.
#[allow(clippy::redundant_guards)]
impl ExprPool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes interned so far.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when no node has been interned.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind an id.
    pub fn node(&self, id: ExprId) -> Node {
        self.nodes[id.index()]
    }

    fn intern(&mut self, node: Node) -> ExprId {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(node);
        self.index.insert(node, id);
        id
    }

    // ----- symbols -------------------------------------------------------

    /// The symbol of this name, created with `kind` if new.
    ///
    /// A name is one symbol: asking again with another kind returns the
    /// existing symbol unchanged (use [`ExprPool::symbol_info`] to check).
    pub fn symbol(&mut self, name: &str, kind: SymbolKind) -> Symbol {
        if let Some(&s) = self.symbol_index.get(name) {
            return s;
        }
        let s = Symbol(self.symbols.len() as u32);
        self.symbols.push(SymbolInfo {
            name: name.to_string(),
            kind,
        });
        self.symbol_index.insert(name.to_string(), s);
        let node = self.intern(Node::Sym(s));
        self.symbol_nodes.push(node);
        s
    }

    /// Look a symbol up by name.
    pub fn find_symbol(&self, name: &str) -> Option<Symbol> {
        self.symbol_index.get(name).copied()
    }

    /// Name and kind of a symbol.
    pub fn symbol_info(&self, s: Symbol) -> &SymbolInfo {
        &self.symbols[s.index()]
    }

    /// Name of a symbol.
    pub fn symbol_name(&self, s: Symbol) -> &str {
        &self.symbols[s.index()].name
    }

    /// Number of symbols: the length of the value slice that
    /// [`ExprPool::eval`] expects.
    pub fn symbol_count(&self) -> usize {
        self.symbols.len()
    }

    /// All symbols, in creation order.
    pub fn symbols(&self) -> impl Iterator<Item = (Symbol, &SymbolInfo)> {
        self.symbols
            .iter()
            .enumerate()
            .map(|(i, info)| (Symbol(i as u32), info))
    }

    /// The expression that is just the symbol.
    pub fn sym(&self, s: Symbol) -> ExprId {
        self.symbol_nodes[s.index()]
    }

    /// Shorthand: the expression of a symbol, created if new.
    pub fn var(&mut self, name: &str, kind: SymbolKind) -> ExprId {
        let s = self.symbol(name, kind);
        self.sym(s)
    }

    /// The symbol an expression is, if it is a bare symbol.
    pub fn as_symbol(&self, id: ExprId) -> Option<Symbol> {
        match self.node(id) {
            Node::Sym(s) => Some(s),
            _ => None,
        }
    }

    // ----- tables --------------------------------------------------------

    /// Store a 1-D table. Breakpoints must be finite and strictly increasing,
    /// values finite, and there must be at least one point.
    pub fn add_table(
        &mut self,
        name: &str,
        x: Vec<f64>,
        y: Vec<f64>,
    ) -> Result<TableId, ExprError> {
        check_table(name, &x, &y)?;
        let id = TableId(self.tables.len() as u32);
        self.tables.push(Table {
            name: name.to_string(),
            x,
            y,
        });
        Ok(id)
    }

    /// A stored table.
    pub fn table(&self, id: TableId) -> &Table {
        &self.tables[id.0 as usize]
    }

    /// Store a 2-D table `z[j][i]` over breakpoints `x[i]` (first argument)
    /// and `y[j]` (second), interpolated bilinearly and held beyond the
    /// edges.
    ///
    /// It is stored as 1-D tables, which every pass already knows: one per
    /// row, `z[j](x)`, and one weight per row, the hat function of `y[j]`
    /// (1 at `y[j]`, 0 at the other breakpoints). Then
    /// `z(x, y) = Σⱼ wⱼ(y)·zⱼ(x)` is exactly the bilinear interpolation,
    /// clamped at the edges because the hats of the outer rows are held at
    /// 1 beyond them; derivatives, native code and FMUs follow for free.
    /// An evaluation costs two 1-D look-ups per row: fine for the maps of a
    /// powertrain (10-20 rows).
    pub fn add_map(
        &mut self,
        name: &str,
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<Vec<f64>>,
    ) -> Result<MapId, ExprError> {
        let bad = |reason: String| ExprError::BadTable {
            name: name.to_string(),
            reason,
        };
        if z.len() != y.len() {
            return Err(bad(format!(
                "{} breakpoints of the second argument but {} rows",
                y.len(),
                z.len()
            )));
        }
        if let Some(j) = z.iter().position(|row| row.len() != x.len()) {
            return Err(bad(format!(
                "row {} has {} values for {} breakpoints of the first argument",
                j + 1,
                z[j].len(),
                x.len()
            )));
        }
        check_table(name, &y, &vec![0.0; y.len()])?;
        let mut rows = Vec::with_capacity(y.len());
        for (j, row) in z.into_iter().enumerate() {
            let hat: Vec<f64> = (0..y.len()).map(|k| f64::from(u8::from(k == j))).collect();
            let weight = self.add_table(&format!("{name}.w{j}"), y.clone(), hat)?;
            let values = self.add_table(&format!("{name}.z{j}"), x.clone(), row)?;
            rows.push((weight, values));
        }
        let id = MapId(self.maps.len() as u32);
        self.maps.push(Map {
            name: name.to_string(),
            rows,
        });
        Ok(id)
    }

    /// The 2-D tables stored.
    pub(crate) fn maps(&self) -> &[Map] {
        &self.maps
    }

    /// `z(x, y)` of a 2-D table: `Σⱼ wⱼ(y)·zⱼ(x)`.
    pub fn map_lookup(&mut self, m: MapId, x: ExprId, y: ExprId) -> ExprId {
        let rows = self.maps[m.0 as usize].rows.clone();
        let terms: Vec<ExprId> = rows
            .into_iter()
            .map(|(weight, values)| {
                let w = self.table_lookup(weight, y);
                let z = self.table_lookup(values, x);
                self.mul(w, z)
            })
            .collect();
        self.sum(terms)
    }

    // ----- constructors that simplify ------------------------------------

    /// A constant.
    pub fn num(&mut self, v: f64) -> ExprId {
        self.intern(Node::Const(bits(v)))
    }

    /// The value of an expression if it is a constant.
    pub fn as_const(&self, id: ExprId) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    /// `a + b`, folding constants and zeros.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.num(x + y),
            (Some(x), None) if x == 0.0 => return b,
            (None, Some(y)) if y == 0.0 => return a,
            _ => {}
        }
        // a + (-a) = 0
        if self.node(b) == Node::Neg(a) || self.node(a) == Node::Neg(b) {
            return self.num(0.0);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// `a - b`.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if a == b {
            return self.num(0.0);
        }
        let nb = self.neg(b);
        self.add(a, nb)
    }

    /// Sum of many terms (zero when empty).
    pub fn sum(&mut self, terms: impl IntoIterator<Item = ExprId>) -> ExprId {
        let mut acc: Option<ExprId> = None;
        for t in terms {
            acc = Some(match acc {
                None => t,
                Some(a) => self.add(a, t),
            });
        }
        match acc {
            Some(a) => a,
            None => self.num(0.0),
        }
    }

    /// `-a`.
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        match self.node(a) {
            Node::Const(b) => self.num(-f64::from_bits(b)),
            Node::Neg(x) => x,
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `a * b`, folding constants, zeros, ones and signs.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.num(x * y),
            (Some(x), _) if x == 0.0 => return a,
            (_, Some(y)) if y == 0.0 => return b,
            (Some(x), _) if x == 1.0 => return b,
            (_, Some(y)) if y == 1.0 => return a,
            (Some(x), _) if x == -1.0 => return self.neg(b),
            (_, Some(y)) if y == -1.0 => return self.neg(a),
            _ => {}
        }
        // Pull signs out so that -a*b and a*-b are one node.
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), Node::Neg(y)) => return self.mul(x, y),
            (Node::Neg(x), _) => {
                let m = self.mul(x, b);
                return self.neg(m);
            }
            (_, Node::Neg(y)) => {
                let m = self.mul(a, y);
                return self.neg(m);
            }
            _ => {}
        }
        // a·(1/b) = a/b; (a/b)·b = a (b ≠ 0, as everywhere here)
        for (x, y) in [(a, b), (b, a)] {
            if let Node::Div(n, d) = self.node(y) {
                if self.as_const(n) == Some(1.0) {
                    return self.div(x, d);
                }
                if d == x {
                    return n;
                }
            }
        }
        // c1 * (c2 * x) = (c1*c2) * x
        if let Some(c1) = self.as_const(a).or(self.as_const(b)) {
            let other = if self.as_const(a).is_some() { b } else { a };
            if let Node::Mul(p, q) = self.node(other) {
                if let Some(c2) = self.as_const(p) {
                    let c = self.num(c1 * c2);
                    return self.mul(c, q);
                }
                if let Some(c2) = self.as_const(q) {
                    let c = self.num(c1 * c2);
                    return self.mul(c, p);
                }
            }
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    /// Product of many factors (one when empty).
    pub fn product(&mut self, factors: impl IntoIterator<Item = ExprId>) -> ExprId {
        let mut acc = self.num(1.0);
        for f in factors {
            acc = self.mul(acc, f);
        }
        acc
    }

    /// `a / b`. Division by a constant zero is kept as a node (it evaluates
    /// to an infinity or NaN, which the simulator reports).
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) if y != 0.0 => return self.num(x / y),
            (_, Some(y)) if y == 1.0 => return a,
            (_, Some(y)) if y == -1.0 => return self.neg(a),
            (Some(x), _) if x == 0.0 => return a,
            _ => {}
        }
        if a == b && self.as_const(a).is_none() {
            // x/x = 1 assumes x ≠ 0, as every symbolic system does; the
            // parameters this divides by (masses, capacities) are not zero.
            return self.num(1.0);
        }
        // a/(1/b) = a·b; (x·b)/b = x
        if let Node::Div(n, d) = self.node(b) {
            if self.as_const(n) == Some(1.0) {
                return self.mul(a, d);
            }
        }
        if let Node::Mul(x, y) = self.node(a) {
            if y == b {
                return x;
            }
            if x == b {
                return y;
            }
        }
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), Node::Neg(y)) => return self.div(x, y),
            (Node::Neg(x), _) => {
                let d = self.div(x, b);
                return self.neg(d);
            }
            (_, Node::Neg(y)) => {
                let d = self.div(a, y);
                return self.neg(d);
            }
            _ => {}
        }
        self.intern(Node::Div(a, b))
    }

    /// `1 / a`.
    pub fn recip(&mut self, a: ExprId) -> ExprId {
        let one = self.num(1.0);
        self.div(one, a)
    }

    /// `base ^ exponent`.
    pub fn pow(&mut self, base: ExprId, exponent: ExprId) -> ExprId {
        match (self.as_const(base), self.as_const(exponent)) {
            (Some(x), Some(y)) => return self.num(x.powf(y)),
            (_, Some(y)) if y == 0.0 => return self.num(1.0),
            (_, Some(y)) if y == 1.0 => return base,
            _ => {}
        }
        self.intern(Node::Pow(base, exponent))
    }

    /// A function of one argument, folded when the argument is constant.
    pub fn call(&mut self, f: Func, a: ExprId) -> ExprId {
        if let Some(x) = self.as_const(a) {
            return self.num(f.apply(x));
        }
        match (f, self.node(a)) {
            (Func::Abs, Node::Neg(x)) => return self.call(Func::Abs, x),
            (Func::Abs, Node::Call(Func::Abs, _)) => return a,
            _ => {}
        }
        self.intern(Node::Call(f, a))
    }

    /// `min(a, b)`.
    pub fn min(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.num(x.min(y));
        }
        if a == b {
            return a;
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Min(a, b))
    }

    /// `max(a, b)`.
    pub fn max(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.num(x.max(y));
        }
        if a == b {
            return a;
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Max(a, b))
    }

    /// A comparison: 1.0 when it holds, else 0.0.
    pub fn compare(&mut self, op: Cmp, a: ExprId, b: ExprId) -> ExprId {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.num(if op.holds(x, y) { 1.0 } else { 0.0 });
        }
        self.intern(Node::Compare(op, a, b))
    }

    /// `if cond != 0 then a else b`.
    pub fn if_then_else(&mut self, cond: ExprId, a: ExprId, b: ExprId) -> ExprId {
        if let Some(c) = self.as_const(cond) {
            return if c != 0.0 { a } else { b };
        }
        if a == b {
            return a;
        }
        self.intern(Node::If(cond, a, b))
    }

    /// Table look-up of `x`.
    pub fn table_lookup(&mut self, t: TableId, x: ExprId) -> ExprId {
        if let Some(v) = self.as_const(x) {
            let y = self.table(t).value(v);
            return self.num(y);
        }
        self.intern(Node::Table(t, x))
    }

    /// Slope of a table at `x`.
    pub fn table_slope(&mut self, t: TableId, x: ExprId) -> ExprId {
        if let Some(v) = self.as_const(x) {
            let y = self.table(t).slope(v);
            return self.num(y);
        }
        self.intern(Node::TableSlope(t, x))
    }

    /// Rebuild a node with new operands through the simplifying
    /// constructors (used by substitution and differentiation).
    pub(crate) fn rebuild(&mut self, node: Node, ops: &[ExprId]) -> ExprId {
        match node {
            Node::Const(_) | Node::Sym(_) => self.intern(node),
            Node::Add(..) => self.add(ops[0], ops[1]),
            Node::Mul(..) => self.mul(ops[0], ops[1]),
            Node::Neg(_) => self.neg(ops[0]),
            Node::Div(..) => self.div(ops[0], ops[1]),
            Node::Pow(..) => self.pow(ops[0], ops[1]),
            Node::Call(f, _) => self.call(f, ops[0]),
            Node::Min(..) => self.min(ops[0], ops[1]),
            Node::Max(..) => self.max(ops[0], ops[1]),
            Node::Compare(op, ..) => self.compare(op, ops[0], ops[1]),
            Node::If(..) => self.if_then_else(ops[0], ops[1], ops[2]),
            Node::Table(t, _) => self.table_lookup(t, ops[0]),
            Node::TableSlope(t, _) => self.table_slope(t, ops[0]),
        }
    }

    /// Every node reachable from `roots`, in ascending id order (operands
    /// before users). Iterative, so depth is no limit.
    pub fn reachable(&self, roots: &[ExprId]) -> Vec<ExprId> {
        // A set, not a bitmap over the whole pool: most calls look at a
        // small law inside a large pool.
        let mut seen: FastSet<ExprId> = FastSet::default();
        let mut stack: Vec<ExprId> = roots.to_vec();
        let mut out = Vec::new();
        while let Some(id) = stack.pop() {
            if !seen.insert(id) {
                continue;
            }
            out.push(id);
            stack.extend_from_slice(self.node(id).operands().as_slice());
        }
        out.sort_unstable();
        out
    }

    /// The symbols an expression depends on, sorted.
    pub fn symbols_in(&self, id: ExprId) -> Vec<Symbol> {
        let mut syms: Vec<Symbol> = self
            .reachable(&[id])
            .into_iter()
            .filter_map(|n| self.as_symbol(n))
            .collect();
        syms.sort_unstable();
        syms
    }

    /// True when the expression mentions the symbol.
    pub fn depends_on(&self, id: ExprId, s: Symbol) -> bool {
        let target = self.sym(s);
        if target > id {
            return false; // operands are always older than their users
        }
        self.reachable(&[id]).binary_search(&target).is_ok()
    }
}
