//! The nodes of the expression DAG and the handles that name them.

/// Handle of an expression node inside an [`ExprPool`](crate::ExprPool).
///
/// Nodes are interned bottom-up, so a node's operands always have smaller
/// ids than the node itself. Every pass over the DAG relies on that order to
/// run as a forward sweep instead of a recursion (graphs of 10⁵ elements make
/// expressions far deeper than any call stack).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
#[repr(transparent)]
pub struct ExprId(pub(crate) u32);

impl ExprId {
    /// Position of the node in its pool.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Handle of a named symbol (parameter, state, input, time, unknown).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
#[repr(transparent)]
pub struct Symbol(pub(crate) u32);

impl Symbol {
    /// Position of the symbol in its pool: also its slot in the value slice
    /// given to [`ExprPool::eval`](crate::ExprPool::eval).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a symbol stands for. Evaluation treats all kinds alike (a value per
/// symbol); the kinds tell passes what may be differentiated or substituted.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum SymbolKind {
    /// A model parameter, constant during a run.
    Parameter,
    /// A state variable (momentum of an I, displacement of a C, or a
    /// controller state).
    State,
    /// The time derivative of a state, used while solving implicit systems.
    StateRate,
    /// An input from outside the graph (a controller output, a cycle speed).
    Input,
    /// Simulation time in seconds.
    Time,
    /// An intermediate unknown: a bond's effort or flow, a signal.
    Variable,
}

/// Functions of one argument.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Func {
    /// Square root.
    Sqrt,
    /// Sine (radians).
    Sin,
    /// Cosine (radians).
    Cos,
    /// Tangent (radians).
    Tan,
    /// Arc tangent.
    Atan,
    /// Hyperbolic tangent.
    Tanh,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Ln,
    /// Absolute value.
    Abs,
    /// Sign: −1, 0 or +1.
    Sign,
}

impl Func {
    /// Name as written in expression text.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sqrt => "sqrt",
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Atan => "atan",
            Func::Tanh => "tanh",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
            Func::Sign => "sign",
        }
    }

    /// Look a function up by the name used in expression text.
    pub fn from_name(name: &str) -> Option<Func> {
        Some(match name {
            "sqrt" => Func::Sqrt,
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "atan" => Func::Atan,
            "tanh" => Func::Tanh,
            "exp" => Func::Exp,
            "ln" | "log" => Func::Ln,
            "abs" => Func::Abs,
            "sign" => Func::Sign,
            _ => return None,
        })
    }

    /// Apply the function to a number.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sqrt => x.sqrt(),
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Atan => x.atan(),
            Func::Tanh => bondcell_math::tanh(x),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Abs => x.abs(),
            Func::Sign => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// Comparison operators; a comparison evaluates to 1.0 (true) or 0.0.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
}

impl Cmp {
    /// Operator as written in expression text.
    pub fn symbol(self) -> &'static str {
        match self {
            Cmp::Lt => "<",
            Cmp::Le => "<=",
            Cmp::Gt => ">",
            Cmp::Ge => ">=",
            Cmp::Eq => "==",
            Cmp::Ne => "!=",
        }
    }

    /// Compare two numbers.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Gt => a > b,
            Cmp::Ge => a >= b,
            Cmp::Eq => a == b,
            Cmp::Ne => a != b,
        }
    }
}

/// Handle of a 2-D look-up table stored in the pool (as 1-D tables).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
#[repr(transparent)]
pub struct MapId(pub(crate) u32);

/// Handle of a 1-D look-up table stored in the pool.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
#[repr(transparent)]
pub struct TableId(pub(crate) u32);

/// One node of the DAG. Constants are stored by their bit pattern so that
/// nodes can be hashed; `-0.0` is folded to `0.0` when interned.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A number.
    Const(u64),
    /// A named symbol.
    Sym(Symbol),
    /// Sum of two terms (operands sorted, so `a+b` and `b+a` are one node).
    Add(ExprId, ExprId),
    /// Product of two factors (operands sorted).
    Mul(ExprId, ExprId),
    /// Negation.
    Neg(ExprId),
    /// Quotient.
    Div(ExprId, ExprId),
    /// Power `base ^ exponent`.
    Pow(ExprId, ExprId),
    /// A function of one argument.
    Call(Func, ExprId),
    /// Smaller of two values.
    Min(ExprId, ExprId),
    /// Larger of two values.
    Max(ExprId, ExprId),
    /// Comparison, 1.0 when it holds, else 0.0.
    Compare(Cmp, ExprId, ExprId),
    /// `if cond != 0 then a else b`.
    If(ExprId, ExprId, ExprId),
    /// Linear interpolation in a 1-D table, clamped at its ends.
    Table(TableId, ExprId),
    /// Slope of a 1-D table (its derivative), piecewise constant.
    TableSlope(TableId, ExprId),
}

impl Node {
    /// The operands of the node, in order.
    pub fn operands(&self) -> Operands {
        let mut ops = Operands {
            ids: [ExprId(0); 3],
            len: 0,
        };
        let mut push = |id: ExprId| {
            ops.ids[ops.len] = id;
            ops.len += 1;
        };
        match *self {
            Node::Const(_) | Node::Sym(_) => {}
            Node::Neg(a) | Node::Call(_, a) | Node::Table(_, a) | Node::TableSlope(_, a) => push(a),
            Node::Add(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Min(a, b)
            | Node::Max(a, b)
            | Node::Compare(_, a, b) => {
                push(a);
                push(b)
            }
            Node::If(c, a, b) => {
                push(c);
                push(a);
                push(b)
            }
        }
        ops
    }
}

/// Up to three operands of a node, without allocation.
#[derive(Clone, Copy, Debug)]
pub struct Operands {
    ids: [ExprId; 3],
    len: usize,
}

impl Operands {
    /// The operands as a slice.
    pub fn as_slice(&self) -> &[ExprId] {
        &self.ids[..self.len]
    }
}
