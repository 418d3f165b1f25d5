//! Before parsing: enforce the nesting limits and balance the blocks.
//!
//! The token stream is rewritten so that the parser only ever sees blocks that
//! close, nesting at most [`MAX_DEPTH`] deep, and lines of at most
//! [`MAX_OPERATORS`] operators:
//! - a block left open (at the end of the file, or when an `END` of an enclosing
//!   block comes first) gets a zero-width `END kind` inserted, and E0102;
//! - an `END kind` with no open block of that kind is dropped, with E0102;
//! - tokens past the depth limit are dropped up to their closer, with E0202;
//! - the rest of a line past the operator limit is dropped, with E0203.
//!
//! This keeps the parser's recursion bounded and its error recovery local,
//! whatever the input.

use super::lexer::Token;
use crate::diag::{Code, Diagnostic, FileId, Span};

/// How deep blocks and parentheses may nest together.
pub const MAX_DEPTH: usize = 200;
/// How many operators one line may hold.
pub const MAX_OPERATORS: usize = 1000;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Open {
    Block(BlockKind),
    Paren,
    Bracket,
}

/// The kinds of block that an `END kind` closes.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum BlockKind {
    If,
    Loop,
    For,
    Select,
    Macro,
}

impl BlockKind {
    fn of(token: &Token<'_>) -> Option<BlockKind> {
        Some(match token {
            Token::If => BlockKind::If,
            Token::Loop => BlockKind::Loop,
            Token::For => BlockKind::For,
            Token::Select => BlockKind::Select,
            Token::Macro => BlockKind::Macro,
            _ => return None,
        })
    }

    fn token(self) -> Token<'static> {
        match self {
            BlockKind::If => Token::If,
            BlockKind::Loop => Token::Loop,
            BlockKind::For => Token::For,
            BlockKind::Select => Token::Select,
            BlockKind::Macro => Token::Macro,
        }
    }
}

fn is_operator(t: &Token<'_>) -> bool {
    matches!(
        t,
        Token::And | Token::Or | Token::Not | Token::Plus | Token::Minus | Token::Star
    )
}

/// Rewrites `tokens` (comments already removed) as described in the module docs.
pub fn balance<'a>(
    file: FileId,
    tokens: impl IntoIterator<Item = (Token<'a>, Span)>,
    diags: &mut Vec<Diagnostic>,
) -> Vec<(Token<'a>, Span)> {
    let tokens = tokens.into_iter();
    let mut out = Vec::with_capacity(tokens.size_hint().0 + 8);
    balance_into(file, tokens, &mut out, diags);
    out
}

/// [`balance`], appending to `out`. The tokens are taken one at a time, so they
/// can come straight from the lexer, and the caller sizes the one vector the
/// parser reads. Returns how deep the kept blocks and parentheses nest (at most
/// [`MAX_DEPTH`]).
pub fn balance_into<'a>(
    file: FileId,
    tokens: impl IntoIterator<Item = (Token<'a>, Span)>,
    out: &mut Vec<(Token<'a>, Span)>,
    diags: &mut Vec<Diagnostic>,
) -> usize {
    let mut tokens = tokens.into_iter().peekable();
    let mut stack: Vec<(Open, Span)> = Vec::new();
    // While over the depth limit: the depth to return to before keeping tokens again.
    let mut skipping_to: Option<usize> = None;
    let mut operators = 0usize;
    let mut skipping_line = false;
    // E0202 is reported once per file, at the first token past the limit.
    let mut depth_reported = false;
    // The token before this one, and the span of the last token taken.
    let mut prev: Option<Token<'a>> = None;
    let mut last: Option<Span> = None;
    let mut deepest = 0;
    // Where the current statement's tokens begin in `out` and in `stack`.
    let mut statement = (out.len(), 0);
    while let Some((token, span)) = tokens.next() {
        let before = prev.replace(token);
        last = Some(span);
        if matches!(token, Token::Newline | Token::Semi) {
            operators = 0;
            skipping_line = false;
            // (The separator itself is pushed below.)
            statement = (out.len() + 1, stack.len());
        } else if skipping_line {
            continue;
        } else if is_operator(&token) {
            operators += 1;
            if operators > MAX_OPERATORS && skipping_to.is_none() {
                diags.push(
                    Diagnostic::new(
                        Code::E0203,
                        file,
                        span,
                        format!("more than {MAX_OPERATORS} operators on one line"),
                    )
                    .note("the rest of this line is skipped"),
                );
                skipping_line = true;
                // The statement cut short would only be a knock-on error: it
                // becomes one error token, which the parser does not report
                // again, unless it opened a block that its END will close.
                let opened_block = stack[statement.1.min(stack.len())..]
                    .iter()
                    .any(|(o, _)| matches!(o, Open::Block(_)));
                if !opened_block && statement.0 <= out.len() {
                    out.truncate(statement.0);
                    stack.truncate(statement.1);
                    out.push((Token::Error, span));
                }
                continue;
            }
        }

        // What this token opens or closes.
        let opens = match token {
            Token::LParen => Some(Open::Paren),
            Token::LBracket => Some(Open::Bracket),
            // `WAIT FOR` is a condition, not a loop.
            Token::For if before == Some(Token::Wait) => None,
            t if before != Some(Token::End) => BlockKind::of(&t).map(Open::Block),
            _ => None,
        };
        if let Some(open) = opens {
            stack.push((open, span));
            if skipping_to.is_none() && stack.len() > MAX_DEPTH {
                if !depth_reported {
                    diags.push(
                        Diagnostic::new(
                            Code::E0202,
                            file,
                            span,
                            format!("nesting deeper than {MAX_DEPTH} levels"),
                        )
                        .note("this block or parenthesis and everything inside it are skipped"),
                    );
                    depth_reported = true;
                }
                skipping_to = Some(MAX_DEPTH);
            }
            if skipping_to.is_none() {
                deepest = deepest.max(stack.len());
                out.push((token, span));
            }
            continue;
        }

        match token {
            Token::RParen | Token::RBracket => {
                let want = if token == Token::RParen {
                    Open::Paren
                } else {
                    Open::Bracket
                };
                if stack.last().map(|(o, _)| *o) == Some(want) {
                    stack.pop();
                }
                // An unmatched closer is left for the parser to report.
                if skipping_to.is_none() {
                    out.push((token, span));
                } else if Some(stack.len()) == skipping_to {
                    skipping_to = None;
                }
            }
            Token::End => {
                let next = tokens.peek().copied();
                let kind = next.and_then(|(t, _)| BlockKind::of(&t));
                // Takes the token after END, which belongs to it.
                let mut take_next = || {
                    if let Some((t, s)) = tokens.next() {
                        prev = Some(t);
                        last = Some(s);
                    }
                };
                if skipping_to.is_some() {
                    if kind.is_some() {
                        pop_block(&mut stack);
                        if Some(stack.len()) == skipping_to {
                            skipping_to = None;
                        }
                        take_next();
                    }
                    continue;
                }
                match (kind, next) {
                    (Some(kind), Some((kind_token, kind_span))) => {
                        let end_span = span.cover(kind_span);
                        // Drop parentheses left open on the way (the parser reports them).
                        while matches!(stack.last(), Some((Open::Paren | Open::Bracket, _))) {
                            stack.pop();
                        }
                        if stack.iter().any(|(o, _)| *o == Open::Block(kind)) {
                            close_until(file, &mut stack, out, Some(kind), end_span, diags);
                            stack.pop();
                            out.push((token, span));
                            out.push((kind_token, kind_span));
                        } else {
                            diags.push(
                                Diagnostic::new(
                                    Code::E0102,
                                    file,
                                    end_span,
                                    format!(
                                        "`END {}` without an open `{}`",
                                        kind.token(),
                                        kind.token()
                                    ),
                                )
                                .primary("no such block is open here")
                                .note("this END is ignored"),
                            );
                        }
                        take_next();
                    }
                    (None, Some((Token::Program, _))) => {
                        close_until(file, &mut stack, out, None, span, diags);
                        out.push((token, span));
                    }
                    _ => out.push((token, span)),
                }
            }
            _ => {
                if skipping_to.is_none() {
                    out.push((token, span));
                }
            }
        }
    }
    let eof = last.map_or(Span::default(), |s| {
        Span::new(s.end as usize, s.end as usize)
    });
    // Blocks opened past the limit were never kept: only the kept ones are
    // closed, or the parser would meet every one of them unclosed (its
    // recovery over hundreds of open blocks takes seconds).
    if let Some(kept) = skipping_to {
        stack.truncate(kept);
    }
    close_until(file, &mut stack, out, None, eof, diags);
    deepest
}

fn pop_block(stack: &mut Vec<(Open, Span)>) {
    while let Some((open, _)) = stack.pop() {
        if matches!(open, Open::Block(_)) {
            break;
        }
    }
}

/// Closes every open block above the innermost `until` (all of them for `None`),
/// inserting zero-width `END kind` tokens at `at` and reporting each.
fn close_until<'a>(
    file: FileId,
    stack: &mut Vec<(Open, Span)>,
    out: &mut Vec<(Token<'a>, Span)>,
    until: Option<BlockKind>,
    at: Span,
    diags: &mut Vec<Diagnostic>,
) {
    let here = Span::new(at.start as usize, at.start as usize);
    while let Some(&(open, open_span)) = stack.last() {
        match open {
            Open::Block(kind) if Some(kind) == until => break,
            Open::Block(kind) => {
                let what = if until.is_some() {
                    "this END closes an enclosing block first"
                } else {
                    "the file ends here"
                };
                diags.push(
                    Diagnostic::new(
                        Code::E0102,
                        file,
                        open_span,
                        format!("`{}` is not closed", kind.token()),
                    )
                    .label(at, what)
                    .help(format!("add `END {}`", kind.token())),
                );
                out.push((Token::End, here));
                out.push((kind.token(), here));
            }
            Open::Paren | Open::Bracket => {}
        }
        stack.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::lexer::lex;

    fn run(text: &str) -> (String, Vec<Code>) {
        let mut d = Vec::new();
        let toks: Vec<_> = lex(FileId(0), text, &mut d)
            .into_iter()
            .filter(|(t, _)| !matches!(t, Token::Comment(_)))
            .collect();
        let out = balance(FileId(0), toks, &mut d);
        let s: Vec<String> = out.iter().map(|(t, _)| t.to_string()).collect();
        (s.join(" "), d.iter().map(|d| d.code).collect())
    }

    #[test]
    fn inserts_the_missing_end() {
        let (s, c) = run("LOOP\nIF x THEN\nEND LOOP");
        assert_eq!(s, "LOOP \\n IF x THEN \\n END IF END LOOP");
        assert_eq!(c, vec![Code::E0102]);
    }

    #[test]
    fn drops_a_stray_end_and_closes_at_eof() {
        let (s, c) = run("END IF\nFOR i = 0 TO 1\nWAIT FOR HOLDING");
        assert_eq!(s, "\\n FOR i = 0 TO 1 \\n WAIT FOR HOLDING END FOR");
        assert_eq!(c, vec![Code::E0102, Code::E0102]);
    }

    #[test]
    fn a_file_that_ends_while_skipping_closes_the_kept_blocks() {
        // Past the limit, back under it, past it again, and the file ends
        // inside the skipped blocks: the kept blocks are closed, each once.
        let text = format!(
            "{}HALT\n{}{}HALT\n{}",
            "LOOP\n".repeat(MAX_DEPTH + 1),
            "END LOOP\n".repeat(40),
            "LOOP\n".repeat(127),
            "END LOOP\n".repeat(40)
        );
        let (s, codes) = run(&text);
        assert_eq!(s.matches("LOOP").count() % 2, 0, "every kept LOOP closed");
        assert_eq!(s.matches("END").count(), s.matches("LOOP").count() / 2);
        assert_eq!(codes.iter().filter(|c| **c == Code::E0202).count(), 1);
        assert_eq!(
            codes.iter().filter(|c| **c == Code::E0102).count(),
            MAX_DEPTH
        );
    }

    #[test]
    fn deep_nesting_is_cut_at_the_limit() {
        let depth = MAX_DEPTH + 50;
        let text = "LOOP\n".repeat(depth) + &"END LOOP\n".repeat(depth);
        let (s, c) = run(&text);
        assert_eq!(c, vec![Code::E0202]);
        assert_eq!(s.matches("LOOP").count(), 2 * MAX_DEPTH);
    }

    #[test]
    fn long_lines_are_cut() {
        let text = "WAIT FOR ".to_string() + &"NOT ".repeat(MAX_OPERATORS + 5) + "HOLDING\nHALT";
        let (s, c) = run(&text);
        assert_eq!(c, vec![Code::E0203]);
        assert!(s.ends_with("\\n HALT"));
    }
}
