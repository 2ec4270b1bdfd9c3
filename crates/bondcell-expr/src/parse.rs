//! Expression text → syntax tree with source spans → DAG.
//!
//! The syntax tree keeps a byte span on every node so that a model file can
//! point a caret at the culprit; the DAG (which shares nodes) cannot.
//!
//! Grammar, loosest first: `||`, `&&`, comparisons (`< <= > >= == !=`, not
//! chained), `+ -`, `* /`, unary `- + !`, `^` (right-associative, binds
//! tighter than unary minus: `-x^2 = -(x^2)`), then numbers, names
//! (`rho`, `M1.f`), calls `f(a, b)` and parentheses.

use crate::node::{Cmp, ExprId, Func, MapId, SymbolKind, TableId};
use crate::pool::ExprPool;
use crate::ExprError;

/// A byte range `start..end` in the source text.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// The span `start..end`.
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }

    /// The same span moved right by `offset` bytes (for an expression that
    /// sits inside a larger text).
    pub fn shifted(self, offset: usize) -> Span {
        Span::new(self.start + offset, self.end + offset)
    }

    fn to(self, other: Span) -> Span {
        Span::new(self.start, other.end)
    }
}

/// Binary operators of the syntax tree.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
    /// A comparison.
    Compare(Cmp),
    /// `&&`
    And,
    /// `||`
    Or,
}

/// A node of the syntax tree.
#[derive(Clone, PartialEq, Debug)]
pub struct Ast {
    /// What the node is.
    pub kind: AstKind,
    /// Where it is in the source.
    pub span: Span,
    depth: u16,
}

/// The kinds of syntax tree node.
#[derive(Clone, PartialEq, Debug)]
pub enum AstKind {
    /// A number literal.
    Number(f64),
    /// A name (`rho`, `M1.f`).
    Name(String),
    /// `-a`
    Neg(Box<Ast>),
    /// `!a`
    Not(Box<Ast>),
    /// `a op b`
    Binary(BinOp, Box<Ast>, Box<Ast>),
    /// `name(args)`
    Call {
        /// The function's name.
        name: String,
        /// Span of the name alone.
        name_span: Span,
        /// The arguments.
        args: Vec<Ast>,
    },
}

impl Ast {
    /// Every name the expression mentions (not function names), with spans.
    pub fn names(&self) -> Vec<(&str, Span)> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(a) = stack.pop() {
            match &a.kind {
                AstKind::Number(_) => {}
                AstKind::Name(n) => out.push((n.as_str(), a.span)),
                AstKind::Neg(x) | AstKind::Not(x) => stack.push(x),
                AstKind::Binary(_, x, y) => {
                    stack.push(y);
                    stack.push(x);
                }
                AstKind::Call { args, .. } => stack.extend(args.iter().rev()),
            }
        }
        out
    }
}

/// Syntax trees deeper than this are refused: no real law is, and the
/// passes over the tree recurse.
pub const MAX_DEPTH: u16 = 200;

/// Parentheses, arguments and unary operators nest at most this deep: each
/// level costs the recursive descent several stack frames.
pub const MAX_NESTING: u16 = 64;

/// Parse expression text into a syntax tree.
pub fn parse(src: &str) -> Result<Ast, ExprError> {
    let tokens = lex(src)?;
    let mut p = Parser {
        tokens,
        pos: 0,
        src_len: src.len(),
        nesting: 0,
    };
    let ast = p.or()?;
    if let Some(t) = p.peek() {
        return Err(ExprError::Syntax {
            span: t.span,
            message: format!(
                "unexpected {} after the end of the expression",
                t.tok.describe()
            ),
        });
    }
    Ok(ast)
}

#[derive(Clone, PartialEq, Debug)]
enum Tok {
    Num(f64),
    Name(String),
    Op(&'static str),
    LParen,
    RParen,
    Comma,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Num(v) => format!("number `{v}`"),
            Tok::Name(n) => format!("name `{n}`"),
            Tok::Op(o) => format!("`{o}`"),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Comma => "`,`".into(),
        }
    }
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    span: Span,
}

fn lex(src: &str) -> Result<Vec<Token>, ExprError> {
    let bytes = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if c.is_ascii_digit() || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let mut j = i + 1;
                if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                    j += 1;
                }
                if j < bytes.len() && bytes[j].is_ascii_digit() {
                    i = j;
                    while i < bytes.len() && bytes[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let text = &src[start..i];
            let v: f64 = text.parse().map_err(|_| ExprError::Syntax {
                span: Span::new(start, i),
                message: format!("`{text}` is not a number"),
            })?;
            out.push(Token {
                tok: Tok::Num(v),
                span: Span::new(start, i),
            });
            continue;
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            loop {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                // `M1.f`: a dot followed by a name continues the name.
                if i + 1 < bytes.len()
                    && bytes[i] == b'.'
                    && (bytes[i + 1].is_ascii_alphabetic() || bytes[i + 1] == b'_')
                {
                    i += 1;
                    continue;
                }
                break;
            }
            out.push(Token {
                tok: Tok::Name(src[start..i].to_string()),
                span: Span::new(start, i),
            });
            continue;
        }
        let two = src.get(i..i + 2).unwrap_or("");
        let op2 = ["<=", ">=", "==", "!=", "&&", "||"]
            .into_iter()
            .find(|o| *o == two);
        if let Some(o) = op2 {
            i += 2;
            out.push(Token {
                tok: Tok::Op(o),
                span: Span::new(start, i),
            });
            continue;
        }
        let tok = match c {
            b'+' => Tok::Op("+"),
            b'-' => Tok::Op("-"),
            b'*' => Tok::Op("*"),
            b'/' => Tok::Op("/"),
            b'^' => Tok::Op("^"),
            b'<' => Tok::Op("<"),
            b'>' => Tok::Op(">"),
            b'!' => Tok::Op("!"),
            b'(' => Tok::LParen,
            b')' => Tok::RParen,
            b',' => Tok::Comma,
            _ => {
                let ch = src[i..].chars().next().unwrap_or('?');
                return Err(ExprError::Syntax {
                    span: Span::new(i, i + ch.len_utf8()),
                    message: format!("unexpected character `{ch}`"),
                });
            }
        };
        i += 1;
        out.push(Token {
            tok,
            span: Span::new(start, i),
        });
    }
    Ok(out)
}

struct Parser {
    tokens: Vec<Token>,
    pos: usize,
    src_len: usize,
    /// Current nesting of the descent (parentheses, arguments, unary
    /// operators), bounded so that hostile input cannot exhaust the stack.
    nesting: u16,
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos)
    }

    fn eat_op(&mut self, ops: &[&'static str]) -> Option<(&'static str, Span)> {
        match self.peek() {
            Some(Token {
                tok: Tok::Op(o),
                span,
            }) if ops.contains(o) => {
                let r = (*o, *span);
                self.pos += 1;
                Some(r)
            }
            _ => None,
        }
    }

    fn end_span(&self) -> Span {
        Span::new(self.src_len, self.src_len)
    }

    fn node(kind: AstKind, span: Span, depth: u16) -> Result<Ast, ExprError> {
        if depth > MAX_DEPTH {
            return Err(ExprError::Syntax {
                span,
                message: format!("expression nested deeper than {MAX_DEPTH} levels"),
            });
        }
        Ok(Ast { kind, span, depth })
    }

    fn binary(op: BinOp, a: Ast, b: Ast) -> Result<Ast, ExprError> {
        let span = a.span.to(b.span);
        let depth = a.depth.max(b.depth) + 1;
        Self::node(AstKind::Binary(op, Box::new(a), Box::new(b)), span, depth)
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            let span = self.peek().map_or(self.end_span(), |t| t.span);
            return Err(ExprError::Syntax {
                span,
                message: format!(
                    "parentheses and operators nested deeper than {MAX_NESTING} levels"
                ),
            });
        }
        Ok(())
    }

    fn or(&mut self) -> Result<Ast, ExprError> {
        self.enter()?;
        let r = self.or_inner();
        self.nesting -= 1;
        r
    }

    fn or_inner(&mut self) -> Result<Ast, ExprError> {
        let mut a = self.and()?;
        while self.eat_op(&["||"]).is_some() {
            let b = self.and()?;
            a = Self::binary(BinOp::Or, a, b)?;
        }
        Ok(a)
    }

    fn and(&mut self) -> Result<Ast, ExprError> {
        let mut a = self.comparison()?;
        while self.eat_op(&["&&"]).is_some() {
            let b = self.comparison()?;
            a = Self::binary(BinOp::And, a, b)?;
        }
        Ok(a)
    }

    fn comparison(&mut self) -> Result<Ast, ExprError> {
        let a = self.sum()?;
        if let Some((o, span)) = self.eat_op(&["<", "<=", ">", ">=", "==", "!="]) {
            let op = match o {
                "<" => Cmp::Lt,
                "<=" => Cmp::Le,
                ">" => Cmp::Gt,
                ">=" => Cmp::Ge,
                "==" => Cmp::Eq,
                _ => Cmp::Ne,
            };
            let b = self.sum()?;
            if let Some((o2, span2)) = self.eat_op(&["<", "<=", ">", ">=", "==", "!="]) {
                return Err(ExprError::Syntax {
                    span: span.to(span2),
                    message: format!("comparisons do not chain: write `a {o} b && b {o2} c`"),
                });
            }
            return Self::binary(BinOp::Compare(op), a, b);
        }
        Ok(a)
    }

    fn sum(&mut self) -> Result<Ast, ExprError> {
        let mut a = self.product()?;
        while let Some((o, _)) = self.eat_op(&["+", "-"]) {
            let b = self.product()?;
            a = Self::binary(if o == "+" { BinOp::Add } else { BinOp::Sub }, a, b)?;
        }
        Ok(a)
    }

    fn product(&mut self) -> Result<Ast, ExprError> {
        let mut a = self.unary()?;
        while let Some((o, _)) = self.eat_op(&["*", "/"]) {
            let b = self.unary()?;
            a = Self::binary(if o == "*" { BinOp::Mul } else { BinOp::Div }, a, b)?;
        }
        Ok(a)
    }

    fn unary(&mut self) -> Result<Ast, ExprError> {
        if let Some((o, span)) = self.eat_op(&["-", "+", "!"]) {
            self.enter()?;
            let a = self.unary();
            self.nesting -= 1;
            let a = a?;
            let full = span.to(a.span);
            let depth = a.depth + 1;
            return match o {
                "-" => Self::node(AstKind::Neg(Box::new(a)), full, depth),
                "!" => Self::node(AstKind::Not(Box::new(a)), full, depth),
                _ => Ok(a),
            };
        }
        self.power()
    }

    fn power(&mut self) -> Result<Ast, ExprError> {
        let base = self.atom()?;
        if self.eat_op(&["^"]).is_some() {
            // `x^x^…` recurses through the exponent: count it as nesting.
            self.enter()?;
            let exp = self.unary();
            self.nesting -= 1;
            let exp = exp?;
            return Self::binary(BinOp::Pow, base, exp);
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Ast, ExprError> {
        let Some(t) = self.peek().cloned() else {
            return Err(ExprError::Syntax {
                span: self.end_span(),
                message: "expression ends where a value was expected".into(),
            });
        };
        self.pos += 1;
        match t.tok {
            Tok::Num(v) => Self::node(AstKind::Number(v), t.span, 1),
            Tok::Name(name) => {
                if matches!(
                    self.peek(),
                    Some(Token {
                        tok: Tok::LParen,
                        ..
                    })
                ) {
                    self.pos += 1;
                    let mut args = Vec::new();
                    let close;
                    if let Some(Token {
                        tok: Tok::RParen,
                        span,
                    }) = self.peek()
                    {
                        close = *span;
                        self.pos += 1;
                    } else {
                        loop {
                            args.push(self.or()?);
                            match self.peek().cloned() {
                                Some(Token { tok: Tok::Comma, .. }) => self.pos += 1,
                                Some(Token { tok: Tok::RParen, span }) => {
                                    close = span;
                                    self.pos += 1;
                                    break;
                                }
                                Some(other) => {
                                    return Err(ExprError::Syntax {
                                        span: other.span,
                                        message: format!("expected `,` or `)` in the arguments of `{name}`, found {}", other.tok.describe()),
                                    })
                                }
                                None => {
                                    return Err(ExprError::Syntax {
                                        span: t.span,
                                        message: format!("the call of `{name}` is not closed with `)`"),
                                    })
                                }
                            }
                        }
                    }
                    let depth = args.iter().map(|a| a.depth).max().unwrap_or(0) + 1;
                    Self::node(
                        AstKind::Call {
                            name,
                            name_span: t.span,
                            args,
                        },
                        t.span.to(close),
                        depth,
                    )
                } else {
                    Self::node(AstKind::Name(name), t.span, 1)
                }
            }
            Tok::LParen => {
                let inner = self.or()?;
                match self.peek() {
                    Some(Token {
                        tok: Tok::RParen,
                        span,
                    }) => {
                        let span = t.span.to(*span);
                        self.pos += 1;
                        let depth = inner.depth + 1;
                        Self::node(inner.kind, span, depth)
                    }
                    _ => Err(ExprError::Syntax {
                        span: t.span,
                        message: "this `(` is not closed".into(),
                    }),
                }
            }
            other => Err(ExprError::Syntax {
                span: t.span,
                message: format!("expected a value, found {}", other.describe()),
            }),
        }
    }
}

/// What names and table calls mean while lowering a syntax tree.
pub trait Scope {
    /// The expression a name stands for.
    fn name(&mut self, pool: &mut ExprPool, name: &str, span: Span) -> Result<ExprId, ExprError>;

    /// A table the expression may call as `name(x)`.
    fn table(&mut self, _name: &str) -> Option<TableId> {
        None
    }

    /// A 2-D table the expression may call as `name(x, y)`.
    fn map(&mut self, _name: &str) -> Option<MapId> {
        None
    }
}

/// A scope in which every name is a symbol of one kind, created on first use
/// (handy for tests and for parameter expressions).
pub struct AutoSymbols(pub SymbolKind);

impl Scope for AutoSymbols {
    fn name(&mut self, pool: &mut ExprPool, name: &str, _span: Span) -> Result<ExprId, ExprError> {
        Ok(pool.var(name, self.0))
    }
}

impl ExprPool {
    /// Parse `src` and lower it with `scope`.
    pub fn parse_in(&mut self, src: &str, scope: &mut dyn Scope) -> Result<ExprId, ExprError> {
        let ast = parse(src)?;
        self.lower(&ast, scope)
    }

    /// Lower a syntax tree into the DAG.
    pub fn lower(&mut self, ast: &Ast, scope: &mut dyn Scope) -> Result<ExprId, ExprError> {
        Ok(match &ast.kind {
            AstKind::Number(v) => self.num(*v),
            AstKind::Name(n) => scope.name(self, n, ast.span)?,
            AstKind::Neg(a) => {
                let x = self.lower(a, scope)?;
                self.neg(x)
            }
            AstKind::Not(a) => {
                let x = self.lower(a, scope)?;
                let zero = self.num(0.0);
                self.compare(Cmp::Eq, x, zero)
            }
            AstKind::Binary(op, a, b) => {
                let x = self.lower(a, scope)?;
                let y = self.lower(b, scope)?;
                match op {
                    BinOp::Add => self.add(x, y),
                    BinOp::Sub => self.sub(x, y),
                    BinOp::Mul => self.mul(x, y),
                    BinOp::Div => self.div(x, y),
                    BinOp::Pow => self.pow(x, y),
                    BinOp::Compare(c) => self.compare(*c, x, y),
                    BinOp::And => {
                        let zero = self.num(0.0);
                        let yb = self.compare(Cmp::Ne, y, zero);
                        self.if_then_else(x, yb, zero)
                    }
                    BinOp::Or => {
                        let zero = self.num(0.0);
                        let one = self.num(1.0);
                        let yb = self.compare(Cmp::Ne, y, zero);
                        self.if_then_else(x, one, yb)
                    }
                }
            }
            AstKind::Call {
                name,
                name_span,
                args,
            } => self.lower_call(name, *name_span, args, scope)?,
        })
    }

    fn lower_call(
        &mut self,
        name: &str,
        span: Span,
        args: &[Ast],
        scope: &mut dyn Scope,
    ) -> Result<ExprId, ExprError> {
        let arity = |expected: usize| -> Result<(), ExprError> {
            if args.len() == expected {
                Ok(())
            } else {
                Err(ExprError::Arity {
                    span,
                    name: name.to_string(),
                    expected,
                    found: args.len(),
                })
            }
        };
        if let Some(f) = Func::from_name(name) {
            arity(1)?;
            let x = self.lower(&args[0], scope)?;
            return Ok(self.call(f, x));
        }
        match name {
            "min" | "max" => {
                if args.len() < 2 {
                    return Err(ExprError::Arity {
                        span,
                        name: name.to_string(),
                        expected: 2,
                        found: args.len(),
                    });
                }
                let mut acc = self.lower(&args[0], scope)?;
                for a in &args[1..] {
                    let x = self.lower(a, scope)?;
                    acc = if name == "min" {
                        self.min(acc, x)
                    } else {
                        self.max(acc, x)
                    };
                }
                Ok(acc)
            }
            "pow" => {
                arity(2)?;
                let x = self.lower(&args[0], scope)?;
                let y = self.lower(&args[1], scope)?;
                Ok(self.pow(x, y))
            }
            "if" => {
                arity(3)?;
                let c = self.lower(&args[0], scope)?;
                let x = self.lower(&args[1], scope)?;
                let y = self.lower(&args[2], scope)?;
                Ok(self.if_then_else(c, x, y))
            }
            "sat" | "clamp" => {
                arity(3)?;
                let x = self.lower(&args[0], scope)?;
                let lo = self.lower(&args[1], scope)?;
                let hi = self.lower(&args[2], scope)?;
                let m = self.max(x, lo);
                Ok(self.min(m, hi))
            }
            // Integration makes a state and sampling a held value, which
            // only a signal can be.
            "integ" | "sample" => Err(ExprError::NotAllowed {
                span,
                name: name.to_string(),
                reason: format!("`{name}(…)` must be the whole definition of a signal: declare `signal y = {name}(...)` and use `y`"),
            }),
            _ => match (scope.table(name), scope.map(name)) {
                (Some(t), _) => {
                    arity(1)?;
                    let x = self.lower(&args[0], scope)?;
                    Ok(self.table_lookup(t, x))
                }
                (None, Some(m)) => {
                    arity(2)?;
                    let x = self.lower(&args[0], scope)?;
                    let y = self.lower(&args[1], scope)?;
                    Ok(self.map_lookup(m, x, y))
                }
                (None, None) => Err(ExprError::UnknownFunction {
                    span,
                    name: name.to_string(),
                }),
            },
        }
    }
}
