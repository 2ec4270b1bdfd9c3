//! Text → logical lines of tokens.
//!
//! A logical line ends at a newline, unless the physical line ends (before
//! any comment) with `\`, `,` or `->`, in which case it goes on with the next
//! one. `#` starts a comment that runs to the end of the line. The lexer
//! never fails: characters it does not know become [`Tok::Unknown`] and
//! malformed numbers [`Tok::Number`] without a value, for the parser to
//! report where they matter.

use bondcell_expr::Span;

/// A token.
#[derive(Clone, PartialEq, Debug)]
pub(crate) enum Tok {
    /// A name, possibly dotted (`car.I1`).
    Ident(String),
    /// A number literal: its value, or `None` if it does not read as one
    /// (`1.2.3`, `2x`, `1e`).
    Number(Option<f64>),
    /// An operator of the expression language (`+ - * / ^ < > <= >= == != && || !`).
    Op(&'static str),
    /// `=`
    Eq,
    /// `:`
    Colon,
    /// `,`
    Comma,
    /// `->`
    Arrow,
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `[`
    LBracket,
    /// `]`
    RBracket,
    /// Any other character.
    Unknown(char),
}

impl Tok {
    /// How the parser names the token in messages.
    pub(crate) fn describe(&self, text: &str) -> String {
        match self {
            Tok::Ident(n) => format!("`{n}`"),
            Tok::Number(_) => format!("number `{text}`"),
            Tok::Op(o) => format!("`{o}`"),
            Tok::Eq => "`=`".into(),
            Tok::Colon => "`:`".into(),
            Tok::Comma => "`,`".into(),
            Tok::Arrow => "`->`".into(),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::LBracket => "`[`".into(),
            Tok::RBracket => "`]`".into(),
            Tok::Unknown(c) => format!("`{}`", c.escape_debug()),
        }
    }
}

/// A token and where it is.
#[derive(Clone, PartialEq, Debug)]
pub(crate) struct Token {
    pub tok: Tok,
    pub span: Span,
}

/// The tokens of one logical line (never empty).
#[derive(Clone, Debug)]
pub(crate) struct Line {
    pub tokens: Vec<Token>,
}

/// The lexed text.
#[derive(Clone, Debug, Default)]
pub(crate) struct Lexed {
    /// Logical lines with at least one token.
    pub lines: Vec<Line>,
    /// Byte ranges of comments and continuation backslashes, in order:
    /// blanked out of expression texts so that their offsets still hold.
    pub blanks: Vec<Span>,
}

fn is_ident_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_'
}

fn is_ident_char(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// Split a text into logical lines of tokens.
pub(crate) fn lex(text: &str) -> Lexed {
    let bytes = text.as_bytes();
    let mut out = Lexed::default();
    let mut current: Vec<Token> = Vec::new();
    let mut continued = false;
    let mut i = if text.starts_with('\u{FEFF}') { 3 } else { 0 };
    let push = |tokens: &mut Vec<Token>, tok: Tok, start: usize, end: usize| {
        tokens.push(Token {
            tok,
            span: Span::new(start, end),
        })
    };
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        match c {
            b'\n' => {
                let joins = continued
                    || matches!(
                        current.last(),
                        Some(Token {
                            tok: Tok::Comma | Tok::Arrow | Tok::LBracket,
                            ..
                        })
                    );
                if !joins && !current.is_empty() {
                    out.lines.push(Line {
                        tokens: std::mem::take(&mut current),
                    });
                }
                continued = false;
                i += 1;
            }
            b' ' | b'\t' | b'\r' | 0x0b | 0x0c => i += 1,
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                out.blanks.push(Span::new(start, i));
            }
            b'\\' => {
                // A continuation if only blanks or a comment follow on this line.
                let mut j = i + 1;
                while j < bytes.len() && matches!(bytes[j], b' ' | b'\t' | b'\r') {
                    j += 1;
                }
                if j >= bytes.len() || bytes[j] == b'\n' || bytes[j] == b'#' {
                    out.blanks.push(Span::new(i, i + 1));
                    continued = true;
                } else {
                    push(&mut current, Tok::Unknown('\\'), i, i + 1);
                }
                i += 1;
            }
            _ if c.is_ascii_digit()
                || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) =>
            {
                // Greedy: a number runs over letters too, so `2x` is one bad
                // number rather than a number and a name.
                let mut mantissa = true;
                while i < bytes.len() {
                    let b = bytes[i];
                    if b.is_ascii_digit() || b == b'.' {
                        i += 1;
                    } else if (b == b'e' || b == b'E') && mantissa {
                        mantissa = false;
                        i += 1;
                        if i < bytes.len() && (bytes[i] == b'+' || bytes[i] == b'-') {
                            i += 1;
                        }
                    } else if is_ident_char(b) {
                        mantissa = false;
                        i += 1;
                    } else {
                        break;
                    }
                }
                let value = text[start..i].parse::<f64>().ok().filter(|v| v.is_finite());
                push(&mut current, Tok::Number(value), start, i);
            }
            _ if is_ident_start(c) => {
                loop {
                    while i < bytes.len() && is_ident_char(bytes[i]) {
                        i += 1;
                    }
                    if i + 1 < bytes.len() && bytes[i] == b'.' && is_ident_start(bytes[i + 1]) {
                        i += 1;
                        continue;
                    }
                    break;
                }
                push(
                    &mut current,
                    Tok::Ident(text[start..i].to_string()),
                    start,
                    i,
                );
            }
            _ => {
                let two = text.get(i..i + 2).unwrap_or("");
                let tok2 = match two {
                    "->" => Some(Tok::Arrow),
                    "<=" => Some(Tok::Op("<=")),
                    ">=" => Some(Tok::Op(">=")),
                    "==" => Some(Tok::Op("==")),
                    "!=" => Some(Tok::Op("!=")),
                    "&&" => Some(Tok::Op("&&")),
                    "||" => Some(Tok::Op("||")),
                    _ => None,
                };
                if let Some(t) = tok2 {
                    push(&mut current, t, i, i + 2);
                    i += 2;
                    continue;
                }
                let tok = match c {
                    b'=' => Tok::Eq,
                    b':' => Tok::Colon,
                    b',' => Tok::Comma,
                    b'(' => Tok::LParen,
                    b')' => Tok::RParen,
                    b'[' => Tok::LBracket,
                    b']' => Tok::RBracket,
                    b'+' => Tok::Op("+"),
                    b'-' => Tok::Op("-"),
                    b'*' => Tok::Op("*"),
                    b'/' => Tok::Op("/"),
                    b'^' => Tok::Op("^"),
                    b'<' => Tok::Op("<"),
                    b'>' => Tok::Op(">"),
                    b'!' => Tok::Op("!"),
                    _ => {
                        let ch = text[i..].chars().next().unwrap_or('\u{FFFD}');
                        push(&mut current, Tok::Unknown(ch), i, i + ch.len_utf8());
                        i += ch.len_utf8();
                        continue;
                    }
                };
                push(&mut current, tok, i, i + 1);
                i += 1;
            }
        }
    }
    if !current.is_empty() {
        out.lines.push(Line { tokens: current });
    }
    out
}

/// `text[span]` with comments and continuation backslashes replaced by
/// spaces, so that byte offsets inside it still match the source.
pub(crate) fn blanked(text: &str, blanks: &[Span], span: Span) -> String {
    let mut bytes = text.as_bytes()[span.start..span.end].to_vec();
    let first = blanks.partition_point(|b| b.end <= span.start);
    for b in &blanks[first..] {
        if b.start >= span.end {
            break;
        }
        let (s, e) = (b.start.max(span.start), b.end.min(span.end));
        for x in &mut bytes[s - span.start..e - span.start] {
            *x = b' ';
        }
    }
    // Whole comments were replaced, byte by byte, with ASCII spaces, so the
    // result is still UTF-8; the lossy path is never taken.
    String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(text: &str) -> Vec<Vec<Tok>> {
        lex(text)
            .lines
            .into_iter()
            .map(|l| l.tokens.into_iter().map(|t| t.tok).collect())
            .collect()
    }

    #[test]
    fn lines_comments_continuations() {
        let t = toks("param M = 1300 [kg] # mass\n\n# only a comment\nbond a -> b,\n   c\nx = 1 \\ # more\n + 2\n");
        assert_eq!(t.len(), 3);
        assert_eq!(t[0][0], Tok::Ident("param".into()));
        assert_eq!(t[0][3], Tok::Number(Some(1300.0)));
        assert_eq!(t[0][4], Tok::LBracket);
        assert_eq!(t[1].len(), 6);
        assert_eq!(t[2].len(), 5);
    }

    #[test]
    fn numbers() {
        let t = toks("1.5e-3 2x 1.2.3 .5 1e 7");
        assert_eq!(
            t[0],
            vec![
                Tok::Number(Some(1.5e-3)),
                Tok::Number(None),
                Tok::Number(None),
                Tok::Number(Some(0.5)),
                Tok::Number(None),
                Tok::Number(Some(7.0))
            ]
        );
    }

    #[test]
    fn dotted_names_and_unknown_characters() {
        let t = toks("bond x -> car.shaft @ ρ");
        assert_eq!(t[0][3], Tok::Ident("car.shaft".into()));
        assert_eq!(t[0][4], Tok::Unknown('@'));
        assert_eq!(t[0][5], Tok::Unknown('ρ'));
    }

    #[test]
    fn blanking_keeps_offsets() {
        let text = "R R2 : e = a \\ # ω\n  * f";
        let lx = lex(text);
        let span = Span::new(11, text.len());
        let b = blanked(text, &lx.blanks, span);
        assert_eq!(b.len(), span.end - span.start);
        assert!(bondcell_expr::parse(&b).is_ok(), "{b:?}");
    }
}
