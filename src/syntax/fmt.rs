//! The formatter: the canonical layout of a program (`torpl fmt`).
//!
//! Keywords upper-case, two spaces of indentation per block, one statement per
//! line, single spaces between words, `M[i+1]` without spaces inside brackets
//! and `a - 1` with spaces elsewhere. Every comment is kept: a comment on a line
//! of its own stays on a line of its own at the indentation of what follows it,
//! a comment after code stays after that line's code. One blank line is kept
//! where the source had one or more. Names keep their quotes, states their
//! spelling (`READY` or `"not work-not free"`), expressions their parentheses.
//! Formatting is idempotent. Only a file without syntax errors is formatted.

use super::ast::*;
use super::lexer::{self, Token};
use super::{Comment, Parse};
use crate::diag::FileId;
use std::fmt::Write as _;

const INDENT: &str = "  ";

/// Formats a parsed file; `None` when it has syntax errors (nothing is guessed).
pub fn format(parse: &Parse, text: &str) -> Option<String> {
    if parse.has_errors() {
        return None;
    }
    let mut ignored = Vec::new();
    let tokens = lexer::lex(FileId(0), text, &mut ignored);
    let mut else_at = Vec::new();
    let mut end_at = Vec::new();
    for (i, (t, s)) in tokens.iter().enumerate() {
        match t {
            Token::Else => else_at.push(s.start),
            Token::End => {
                let next = tokens[i + 1..]
                    .iter()
                    .find(|(t, _)| !matches!(t, Token::Comment(_)))
                    .map(|(t, _)| *t);
                end_at.push((s.start, next == Some(Token::Program)));
            }
            _ => {}
        }
    }
    let mut p = Printer {
        text,
        comments: &parse.comments,
        next_comment: 0,
        out: String::new(),
        last: None,
        else_at,
        end_at,
    };
    p.program(&parse.program);
    // A leading byte-order mark, which the lexer skips, stays.
    if text.starts_with('\u{feff}') {
        p.out.insert(0, '\u{feff}');
    }
    Some(p.out)
}

/// Formats `program` alone, with no comments or source layout (for generated
/// programs and tests).
pub fn print_program(program: &Program) -> String {
    let mut p = Printer {
        text: "",
        comments: &[],
        next_comment: 0,
        out: String::new(),
        last: None,
        else_at: Vec::new(),
        end_at: Vec::new(),
    };
    p.program(program);
    p.out
}

struct Printer<'a> {
    text: &'a str,
    comments: &'a [Comment],
    next_comment: usize,
    out: String,
    /// Source offset where the last printed line's source line ends.
    last: Option<u32>,
    else_at: Vec<u32>,
    end_at: Vec<(u32, bool)>,
}

impl Printer<'_> {
    /// Where the source line holding `offset` ends.
    fn line_end(&self, offset: u32) -> u32 {
        let from = (offset as usize).min(self.text.len());
        self.text[from..]
            .find('\n')
            .map_or(self.text.len(), |i| from + i) as u32
    }

    /// Whether the source has a blank line between the last printed line and `offset`.
    fn blank_before(&self, offset: u32) -> bool {
        let Some(last) = self.last else { return false };
        let (a, b) = (last as usize, offset as usize);
        if a >= b || b > self.text.len() {
            return false;
        }
        let between = &self.text[a..b];
        let mut lines = between.split('\n');
        lines.next();
        let rest: Vec<&str> = lines.collect();
        // The last piece is the start of the line holding `offset`.
        rest.len() > 1 && rest[..rest.len() - 1].iter().any(|l| l.trim().is_empty())
    }

    fn write_line(&mut self, indent: usize, anchor: u32, content: &str) {
        if self.blank_before(anchor) && !self.out.is_empty() {
            self.out.push('\n');
        }
        for _ in 0..indent {
            self.out.push_str(INDENT);
        }
        self.out.push_str(content);
        self.last = Some(self.line_end(anchor));
    }

    /// Prints the comments that stand before `anchor` on lines of their own.
    fn comments_before(&mut self, anchor: u32, indent: usize) {
        while let Some(c) = self.comments.get(self.next_comment) {
            if c.span.start >= anchor {
                break;
            }
            self.next_comment += 1;
            self.write_line(indent, c.span.start, c.text.trim_end());
            self.out.push('\n');
        }
    }

    /// Prints one line of code at `anchor`, with its own-line comments before it
    /// and its trailing comment after it.
    fn line(&mut self, indent: usize, anchor: u32, content: &str) {
        self.comments_before(anchor, indent);
        self.write_line(indent, anchor, content);
        if let Some(c) = self.comments.get(self.next_comment) {
            let (a, b) = (anchor as usize, c.span.start as usize);
            if a <= b && b <= self.text.len() && !self.text[a..b].contains('\n') {
                self.next_comment += 1;
                self.out.push_str("  ");
                self.out.push_str(c.text.trim_end());
            }
        }
        self.out.push('\n');
    }

    fn first_after(list: &[u32], offset: u32) -> u32 {
        let i = list.partition_point(|&o| o < offset);
        list.get(i).copied().unwrap_or(offset)
    }

    fn else_anchor(&self, after: u32) -> u32 {
        Self::first_after(&self.else_at, after)
    }

    fn end_anchor(&self, after: u32) -> u32 {
        let i = self.end_at.partition_point(|&(o, _)| o < after);
        self.end_at.get(i).map_or(after, |&(o, _)| o)
    }

    fn program(&mut self, program: &Program) {
        if let Some(name) = &program.name {
            self.line(0, name.span.start, &format!("PROGRAM {}", name_text(name)));
        }
        if let Some((path, span)) = &program.cell {
            self.line(0, span.start, &format!("CELL \"{path}\""));
        }
        for m in &program.macros {
            let params: Vec<String> = m.params.iter().map(name_text).collect();
            self.line(
                0,
                m.span.start,
                &format!("MACRO {}({})", name_text(&m.name), params.join(", ")),
            );
            let after = self.block(&m.body, 1, m.name.span.end);
            self.close(0, after, "END MACRO");
        }
        let last = self.block(&program.body, 0, 0);
        if program.end_program {
            let anchor = self
                .end_at
                .iter()
                .rev()
                .find(|(_, p)| *p)
                .map_or(last, |&(o, _)| o);
            self.line(0, anchor, "END PROGRAM");
        }
        let rest = u32::MAX;
        self.comments_before(rest, 0);
    }

    /// Prints statements; returns the source offset of the token that closes the
    /// block (its END, ELSE or ELSIF), searched from the end of the last statement.
    fn block(&mut self, body: &[Stmt], indent: usize, header_end: u32) -> u32 {
        let mut after = header_end;
        for s in body {
            self.stmt(s, indent);
            after = s.span.end;
        }
        after
    }

    fn close(&mut self, indent: usize, after: u32, text: &str) {
        let anchor = self.end_anchor(after);
        self.comments_before(anchor, indent + 1);
        self.line(indent, anchor, text);
    }

    fn stmt(&mut self, s: &Stmt, indent: usize) {
        let at = s.span.start;
        match &s.kind {
            StmtKind::If { arms, otherwise } => {
                let mut after = at;
                for (i, (cond, body)) in arms.iter().enumerate() {
                    let kw = if i == 0 { "IF" } else { "ELSIF" };
                    let anchor = if i == 0 { at } else { cond.span.start };
                    if i > 0 {
                        self.comments_before(anchor, indent + 1);
                    }
                    self.line(indent, anchor, &format!("{kw} {} THEN", cond_text(cond)));
                    after = self.block(body, indent + 1, cond.span.end);
                }
                if let Some(body) = otherwise {
                    let anchor = self.else_anchor(after);
                    self.comments_before(anchor, indent + 1);
                    self.line(indent, anchor, "ELSE");
                    after = self.block(body, indent + 1, anchor);
                }
                self.close(indent, after, "END IF");
            }
            StmtKind::Loop { body } => {
                self.line(indent, at, "LOOP");
                let after = self.block(body, indent + 1, at);
                self.close(indent, after, "END LOOP");
            }
            StmtKind::For {
                var,
                from,
                to,
                body,
            } => {
                let header = format!(
                    "FOR {} = {} TO {}",
                    name_text(var),
                    expr_text(from, false),
                    expr_text(to, false)
                );
                self.line(indent, at, &header);
                let after = self.block(body, indent + 1, to.span.end);
                self.close(indent, after, "END FOR");
            }
            StmtKind::Select {
                var,
                from,
                to,
                cond,
                body,
                otherwise,
            } => {
                let header = format!(
                    "SELECT {} IN {}..{} NEAREST WHERE {}",
                    name_text(var),
                    expr_text(from, true),
                    expr_text(to, true),
                    cond_text(cond)
                );
                self.line(indent, at, &header);
                let mut after = self.block(body, indent + 1, cond.span.end);
                if let Some(body) = otherwise {
                    let anchor = self.else_anchor(after);
                    self.comments_before(anchor, indent + 1);
                    self.line(indent, anchor, "ELSE");
                    after = self.block(body, indent + 1, anchor);
                }
                self.close(indent, after, "END SELECT");
            }
            simple => {
                let text = simple_stmt_text(simple);
                self.line(indent, at, &text);
            }
        }
    }
}

/// A statement without a body, on one line.
pub fn simple_stmt_text(kind: &StmtKind) -> String {
    let mut s = String::new();
    match kind {
        StmtKind::Move {
            holding,
            from,
            to,
            via,
            minimize,
        } => {
            s.push_str("MOVE ");
            match holding {
                None => s.push_str("EMPTY"),
                Some(part) => {
                    let _ = write!(s, "HOLDING {}", name_text(part));
                }
            }
            if let Some(from) = from {
                let _ = write!(s, " FROM {}", place_text(from));
            }
            let _ = write!(s, " TO {}", place_text(to));
            if !via.is_empty() {
                let via: Vec<String> = via.iter().map(place_text).collect();
                let _ = write!(s, " VIA {}", via.join(", "));
            }
            match minimize {
                Some(Criterion::Time) => s.push_str(" MINIMIZE TIME"),
                Some(Criterion::Energy) => s.push_str(" MINIMIZE ENERGY"),
                None => {}
            }
        }
        StmtKind::Pickup { part, at } => {
            let _ = write!(s, "PICKUP {} AT {}", name_text(part), place_text(at));
        }
        StmtKind::Place { part, on } => {
            let _ = write!(s, "PLACE {} ON {}", name_text(part), place_text(on));
        }
        StmtKind::Wait { cond, timeout } => {
            let _ = write!(s, "WAIT FOR {}", cond_text(cond));
            if let Some((t, _)) = timeout {
                let _ = write!(s, " TIMEOUT {t}");
            }
        }
        StmtKind::Start { device } => {
            let _ = write!(s, "START {}", place_text(device));
        }
        StmtKind::PickAndPlace { part, from, to } => {
            let _ = write!(
                s,
                "PICK-AND-PLACE {} FROM {} TO {}",
                name_text(part),
                place_text(from),
                place_text(to)
            );
        }
        StmtKind::Call { name, args } => {
            let args: Vec<String> = args.iter().map(|a| expr_text(a, false)).collect();
            let _ = write!(s, "{}({})", name_text(name), args.join(", "));
        }
        StmtKind::Halt => s.push_str("HALT"),
        // Blocks are printed by the printer; error nodes never reach it.
        StmtKind::If { .. }
        | StmtKind::Loop { .. }
        | StmtKind::For { .. }
        | StmtKind::Select { .. }
        | StmtKind::Error => s.push_str("<block>"),
    }
    s
}

/// Whether `text` can be written as a bare name.
pub fn is_bare_name(text: &str) -> bool {
    let mut chars = text.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && lexer::keyword(text).is_none()
}

pub fn name_text(name: &Name) -> String {
    if name.quoted || !is_bare_name(&name.text) {
        format!("\"{}\"", name.text)
    } else {
        name.text.to_string()
    }
}

pub fn place_text(place: &Place) -> String {
    match place {
        Place::Named(n) => name_text(n),
        Place::Indexed { index, .. } => format!("M[{}]", expr_text(index, true)),
    }
}

pub fn expr_text(e: &Expr, compact: bool) -> String {
    match &e.kind {
        ExprKind::Int(v) => v.to_string(),
        ExprKind::Var(v) => v.to_string(),
        ExprKind::Neg(a) => format!("-{}", expr_text(a, compact)),
        ExprKind::Paren(a) => format!("({})", expr_text(a, compact)),
        ExprKind::Binary(op, ab) => {
            let (a, b) = &**ab;
            let op = match op {
                BinOp::Add => "+",
                BinOp::Sub => "-",
                BinOp::Mul => "*",
            };
            let gap = if compact { "" } else { " " };
            format!(
                "{}{gap}{op}{gap}{}",
                expr_text(a, compact),
                expr_text(b, compact)
            )
        }
        ExprKind::Error => "<error>".into(),
    }
}

pub fn cond_text(c: &Cond) -> String {
    match &c.kind {
        CondKind::Or(ab) => format!("{} OR {}", cond_text(&ab.0), cond_text(&ab.1)),
        CondKind::And(ab) => format!("{} AND {}", cond_text(&ab.0), cond_text(&ab.1)),
        CondKind::Not(a) => format!("NOT {}", cond_text(a)),
        CondKind::Paren(a) => format!("({})", cond_text(a)),
        CondKind::Is {
            device,
            equal,
            state,
            quoted,
        } => {
            let op = if *equal { "EQ" } else { "NE" };
            let state = if *quoted {
                format!("\"{}\"", state.paper_name())
            } else {
                state.keyword().to_string()
            };
            format!("{} {op} {state}", place_text(device))
        }
        CondKind::Holding => "HOLDING".into(),
        CondKind::Empty => "EMPTY".into(),
        CondKind::Error => "<error>".into(),
    }
}
