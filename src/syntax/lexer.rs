//! The lexer: TORPL text to tokens, with logos.
//!
//! Keywords are case-insensitive; names are case-sensitive, bare (`lathe_B`) or
//! quoted (`"0-position"`); `#` starts a comment to the end of the line; a newline
//! or `;` ends a statement. Comments are kept (the formatter needs them) and
//! filtered out before parsing. Lexing never fails: a character that starts no
//! token becomes [`Token::Error`] and a diagnostic.

use crate::diag::{Code, Diagnostic, FileId, Span};
use logos::Logos;
use std::fmt;

/// One token. Payloads borrow from the source text.
#[derive(Logos, Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[logos(skip r"[ \t\r\f]+")]
pub enum Token<'a> {
    #[token("PROGRAM", ignore(case))]
    Program,
    #[token("CELL", ignore(case))]
    Cell,
    #[token("END", ignore(case))]
    End,
    #[token("MACRO", ignore(case))]
    Macro,
    #[token("MOVE", ignore(case))]
    Move,
    #[token("EMPTY", ignore(case))]
    Empty,
    #[token("HOLDING", ignore(case))]
    Holding,
    #[token("FROM", ignore(case))]
    From,
    #[token("TO", ignore(case))]
    To,
    #[token("VIA", ignore(case))]
    Via,
    #[token("MINIMIZE", ignore(case))]
    Minimize,
    #[token("TIME", ignore(case))]
    Time,
    #[token("ENERGY", ignore(case))]
    Energy,
    #[token("PICKUP", ignore(case))]
    Pickup,
    #[token("AT", ignore(case))]
    At,
    #[token("PLACE", ignore(case))]
    Place,
    #[token("ON", ignore(case))]
    On,
    #[token("WAIT", ignore(case))]
    Wait,
    #[token("FOR", ignore(case))]
    For,
    #[token("TIMEOUT", ignore(case))]
    Timeout,
    #[token("START", ignore(case))]
    Start,
    #[token("PICK-AND-PLACE", ignore(case))]
    PickAndPlace,
    #[token("IF", ignore(case))]
    If,
    #[token("THEN", ignore(case))]
    Then,
    #[token("ELSIF", ignore(case))]
    Elsif,
    #[token("ELSE", ignore(case))]
    Else,
    #[token("LOOP", ignore(case))]
    Loop,
    #[token("SELECT", ignore(case))]
    Select,
    #[token("IN", ignore(case))]
    In,
    #[token("NEAREST", ignore(case))]
    Nearest,
    #[token("WHERE", ignore(case))]
    Where,
    #[token("HALT", ignore(case))]
    Halt,
    #[token("OR", ignore(case))]
    Or,
    #[token("AND", ignore(case))]
    And,
    #[token("NOT", ignore(case))]
    Not,
    #[token("EQ", ignore(case))]
    Eq,
    #[token("NE", ignore(case))]
    Ne,
    #[token("FREE", ignore(case))]
    Free,
    #[token("READY", ignore(case))]
    Ready,
    #[token("WORKING", ignore(case))]
    Working,

    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token("[")]
    LBracket,
    #[token("]")]
    RBracket,
    #[token(",")]
    Comma,
    #[token("=")]
    Assign,
    #[token("+")]
    Plus,
    #[token("-")]
    Minus,
    #[token("*")]
    Star,
    #[token("..")]
    DotDot,
    #[token(";")]
    Semi,
    #[token("\n")]
    Newline,

    /// A bare name.
    #[regex(r"[A-Za-z_][A-Za-z0-9_]*")]
    Ident(&'a str),
    /// An integer literal (digits only; the parser checks its range).
    #[regex(r"[0-9]+")]
    Int(&'a str),
    /// A decimal literal, e.g. a TIMEOUT in seconds.
    #[regex(r"[0-9]+\.[0-9]+")]
    Decimal(&'a str),
    /// A quoted name or string, with its quotes.
    #[regex(r#""[^"\n]*""#)]
    Str(&'a str),
    /// A quoted string without its closing quote (E0005).
    #[regex(r#""[^"\n]*"#)]
    UnterminatedStr(&'a str),
    /// A `#` comment, without the line end.
    #[regex(r"#[^\n]*", allow_greedy = true)]
    Comment(&'a str),

    /// A character that starts no token (E0004), or a NUL byte (E0003).
    Error,
    /// Inserted by the block balancer: an `END` that the file lacks. Zero width.
    MissingEnd,
}

impl Token<'_> {
    /// The text a user would recognise, for "expected ..." messages.
    pub fn describe(&self) -> String {
        match self {
            Token::Ident(s) => format!("name `{s}`"),
            Token::Int(s) | Token::Decimal(s) => format!("number `{s}`"),
            Token::Str(s) | Token::UnterminatedStr(s) => format!("string {s}"),
            Token::Comment(_) => "comment".into(),
            Token::Newline => "end of line".into(),
            Token::Error => "invalid character".into(),
            Token::MissingEnd => "missing END".into(),
            other => format!("`{other}`"),
        }
    }

    /// Whether this is a keyword (so a name spelled like it must be quoted).
    pub fn is_keyword(&self) -> bool {
        !matches!(
            self,
            Token::LParen
                | Token::RParen
                | Token::LBracket
                | Token::RBracket
                | Token::Comma
                | Token::Assign
                | Token::Plus
                | Token::Minus
                | Token::Star
                | Token::DotDot
                | Token::Semi
                | Token::Newline
                | Token::Ident(_)
                | Token::Int(_)
                | Token::Decimal(_)
                | Token::Str(_)
                | Token::UnterminatedStr(_)
                | Token::Comment(_)
                | Token::Error
                | Token::MissingEnd
        )
    }
}

impl fmt::Display for Token<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Token::Program => "PROGRAM",
            Token::Cell => "CELL",
            Token::End => "END",
            Token::Macro => "MACRO",
            Token::Move => "MOVE",
            Token::Empty => "EMPTY",
            Token::Holding => "HOLDING",
            Token::From => "FROM",
            Token::To => "TO",
            Token::Via => "VIA",
            Token::Minimize => "MINIMIZE",
            Token::Time => "TIME",
            Token::Energy => "ENERGY",
            Token::Pickup => "PICKUP",
            Token::At => "AT",
            Token::Place => "PLACE",
            Token::On => "ON",
            Token::Wait => "WAIT",
            Token::For => "FOR",
            Token::Timeout => "TIMEOUT",
            Token::Start => "START",
            Token::PickAndPlace => "PICK-AND-PLACE",
            Token::If => "IF",
            Token::Then => "THEN",
            Token::Elsif => "ELSIF",
            Token::Else => "ELSE",
            Token::Loop => "LOOP",
            Token::Select => "SELECT",
            Token::In => "IN",
            Token::Nearest => "NEAREST",
            Token::Where => "WHERE",
            Token::Halt => "HALT",
            Token::Or => "OR",
            Token::And => "AND",
            Token::Not => "NOT",
            Token::Eq => "EQ",
            Token::Ne => "NE",
            Token::Free => "FREE",
            Token::Ready => "READY",
            Token::Working => "WORKING",
            Token::LParen => "(",
            Token::RParen => ")",
            Token::LBracket => "[",
            Token::RBracket => "]",
            Token::Comma => ",",
            Token::Assign => "=",
            Token::Plus => "+",
            Token::Minus => "-",
            Token::Star => "*",
            Token::DotDot => "..",
            Token::Semi => ";",
            Token::Newline => "\\n",
            Token::Ident(s)
            | Token::Int(s)
            | Token::Decimal(s)
            | Token::Str(s)
            | Token::UnterminatedStr(s)
            | Token::Comment(s) => s,
            Token::Error => "<error>",
            Token::MissingEnd => "END",
        };
        f.write_str(s)
    }
}

/// The keyword token a bare word lexes to, if it is one (so the formatter knows
/// which names need quotes).
pub fn keyword(word: &str) -> Option<Token<'_>> {
    let mut lexer = Token::lexer(word);
    let first = lexer.next();
    let whole = lexer.span().len() == word.len();
    match (first, lexer.next()) {
        (Some(Ok(t)), None) if t.is_keyword() && whole => Some(t),
        _ => None,
    }
}

/// Room for the tokens of `bytes` bytes of text: code has about four bytes a
/// token, three in dense code (the front-end bench's program 3.07), so room
/// for three is one allocation, whose untouched end costs nothing, where a
/// quarter would grow (and copy) the vector once.
pub fn token_capacity(bytes: usize) -> usize {
    bytes / 3 + 16
}

/// Lexes `text` into tokens with their spans, comments included. Problems are
/// pushed to `diags`; the token stream is complete either way.
pub fn lex<'a>(file: FileId, text: &'a str, diags: &mut Vec<Diagnostic>) -> Vec<(Token<'a>, Span)> {
    let mut tokens = Vec::with_capacity(token_capacity(text.len()));
    tokens.extend(Lexer::new(file, text, diags));
    tokens
}

/// The tokens of a text with their spans, one at a time: [`lex`] without the
/// vector, for the parser's pipeline to consume as it goes.
pub struct Lexer<'a, 'd> {
    file: FileId,
    inner: logos::Lexer<'a, Token<'a>>,
    diags: &'d mut Vec<Diagnostic>,
}

impl<'a, 'd> Lexer<'a, 'd> {
    /// Lexes `text`; problems are pushed to `diags` as the tokens are taken.
    /// A leading byte-order mark (U+FEFF, which some editors write at the
    /// start of a UTF-8 file) is skipped: spans still count from the file's
    /// first byte.
    pub fn new(file: FileId, text: &'a str, diags: &'d mut Vec<Diagnostic>) -> Self {
        let mut inner = Token::lexer(text);
        if text.starts_with('\u{feff}') {
            inner.bump('\u{feff}'.len_utf8());
        }
        Lexer { file, inner, diags }
    }
}

impl<'a> Iterator for Lexer<'a, '_> {
    type Item = (Token<'a>, Span);

    fn next(&mut self) -> Option<Self::Item> {
        let result = self.inner.next()?;
        let range = self.inner.span();
        let span = Span::from(range.clone());
        let file = self.file;
        let token = match result {
            Ok(Token::UnterminatedStr(s)) => {
                self.diags.push(
                    Diagnostic::new(Code::E0005, file, span, "unterminated string")
                        .label(
                            Span::new(range.end, range.end),
                            "the closing `\"` is missing here",
                        )
                        .help("quoted names end on the line they start"),
                );
                Token::UnterminatedStr(s)
            }
            Ok(t) => t,
            Err(()) => {
                let slice = self.inner.slice();
                if slice.starts_with('\0') {
                    self.diags.push(Diagnostic::new(
                        Code::E0003,
                        file,
                        span,
                        format!("NUL byte at byte offset {}", range.start),
                    ));
                } else {
                    let shown = slice
                        .chars()
                        .next()
                        .map_or(String::new(), |c| c.escape_debug().to_string());
                    self.diags.push(Diagnostic::new(
                        Code::E0004,
                        file,
                        span,
                        format!("invalid character `{shown}`"),
                    ));
                }
                Token::Error
            }
        };
        Some((token, span))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<Token<'_>> {
        let mut d = Vec::new();
        lex(FileId(0), text, &mut d)
            .into_iter()
            .map(|(t, _)| t)
            .collect()
    }

    #[test]
    fn keywords_ignore_case_and_names_do_not() {
        assert_eq!(
            kinds("move Move MOVE lathe_B"),
            vec![
                Token::Move,
                Token::Move,
                Token::Move,
                Token::Ident("lathe_B")
            ]
        );
    }

    #[test]
    fn ranges_comments_and_hyphenated_keyword() {
        assert_eq!(
            kinds("pick-and-place 0..N # note\n1.5"),
            vec![
                Token::PickAndPlace,
                Token::Int("0"),
                Token::DotDot,
                Token::Ident("N"),
                Token::Comment("# note"),
                Token::Newline,
                Token::Decimal("1.5")
            ]
        );
    }

    #[test]
    fn bad_characters_and_strings_are_diagnostics() {
        let mut d = Vec::new();
        let t = lex(FileId(0), "a $ \"open\n\0", &mut d);
        assert_eq!(t.len(), 5);
        let codes: Vec<_> = d.iter().map(|d| d.code).collect();
        assert_eq!(codes, vec![Code::E0004, Code::E0005, Code::E0003]);
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped_and_spans_count_from_the_file_start() {
        let mut d = Vec::new();
        let t = lex(FileId(0), "\u{feff}HALT \u{feff}", &mut d);
        assert_eq!(t[0], (Token::Halt, Span::new(3, 7)));
        // Anywhere else it is no whitespace.
        let codes: Vec<_> = d.iter().map(|d| d.code).collect();
        assert_eq!(codes, vec![Code::E0004]);
    }

    #[test]
    fn keyword_lookup() {
        assert_eq!(keyword("free"), Some(Token::Free));
        assert_eq!(keyword("freedom"), None);
        assert_eq!(keyword("M"), None);
    }
}
