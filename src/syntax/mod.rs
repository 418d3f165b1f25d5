//! TORPL syntax: lexer, parser, AST and formatter. Knows nothing of cells or
//! simulation.
//!
//! [`parse`] always returns a [`Program`], with every diagnostic found; the
//! pipeline is [`source_text`] (size and encoding), [`lexer::lex`],
//! [`balance::balance`] (nesting limits, unclosed blocks), [`parser`].

pub mod ast;
pub mod balance;
pub mod fmt;
pub mod lexer;
pub mod parser;
pub mod reparse;

use crate::diag::{Code, Diagnostic, FileId, Span};
pub use ast::Program;
use lexer::Token;

/// The largest file torpl reads (E0201).
pub const MAX_FILE_BYTES: usize = 16 * 1024 * 1024;

/// A `#` comment: its span and text (with the `#`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Comment {
    pub span: Span,
    pub text: String,
}

/// The result of parsing one file.
#[derive(Clone, Debug)]
pub struct Parse {
    pub program: Program,
    pub comments: Vec<Comment>,
    pub diagnostics: Vec<Diagnostic>,
}

impl Parse {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
}

/// Checks a file's bytes before lexing: its size (E0201) and encoding (E0002).
/// On success the text is the bytes as UTF-8.
pub fn source_text(file: FileId, bytes: &[u8]) -> Result<&str, Box<Diagnostic>> {
    if bytes.len() > MAX_FILE_BYTES {
        return Err(Box::new(too_large(file, bytes.len() as u64)));
    }
    std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        Box::new(Diagnostic::new(
            Code::E0002,
            file,
            Span::new(at, at),
            format!("invalid UTF-8 at byte offset {at}"),
        ))
    })
}

/// E0201 for a file of `size` bytes (its real size, where a reader stopped
/// at the limit).
pub fn too_large(file: FileId, size: u64) -> Diagnostic {
    Diagnostic::new(
        Code::E0201,
        file,
        Span::default(),
        format!("the file has {size} bytes; torpl reads at most {MAX_FILE_BYTES} (16 MiB)"),
    )
}

/// The stack of every thread that walks a syntax tree: the parser when a file
/// nests deeper than [`INLINE_DEPTH`], and the CLI's and the language server's
/// threads, whose checks expand macro calls as deep as they are chained (a
/// chain of 10,000 macros takes 4 to 8 MiB in an optimised build).
/// Nesting is bounded ([`balance::MAX_DEPTH`]), but one level of the combinator
/// parser takes about 70 KiB of stack in an unoptimised build (14 MiB at the
/// limit), more than a test thread's 2 MiB allow, and more than the 64 KiB red
/// zone within which chumsky's `stacker` feature grows the stack. The memory is
/// reserved, and only touched as deep as a file nests.
pub const DEEP_STACK_BYTES: usize = 256 * 1024 * 1024;

/// Up to this depth the parser runs on the caller's thread: under 1 MiB of
/// stack unoptimised, about 5 KiB a level optimised. A thread of its own costs
/// little to start, but the tree it builds then comes from another malloc arena,
/// which a large file pays for in page faults (on the 100,000-line bench
/// program, 15 ms of system time a run against 4 ms on the caller's thread).
const INLINE_DEPTH: usize = 10;

/// Parses a whole file. Never fails: what did not parse is an error node and a diagnostic.
pub fn parse(file: FileId, text: &str) -> Parse {
    let mut diagnostics = Vec::new();
    if text.len() > MAX_FILE_BYTES {
        diagnostics.extend(source_text(file, text.as_bytes()).err().map(|d| *d));
        return Parse {
            program: Program::default(),
            comments: Vec::new(),
            diagnostics,
        };
    }
    // Lexing, setting comments aside and balancing are one pass over the
    // tokens, into the one vector the parser reads.
    let mut comments = Vec::new();
    let mut balance_diags = Vec::new();
    let code_tokens =
        lexer::Lexer::new(file, text, &mut diagnostics).filter(|&(token, span)| match token {
            Token::Comment(text) => {
                comments.push(Comment {
                    span,
                    text: text.to_string(),
                });
                false
            }
            _ => true,
        });
    let mut balanced = Vec::with_capacity(lexer::token_capacity(text.len()));
    let depth = balance::balance_into(file, code_tokens, &mut balanced, &mut balance_diags);
    // The lexer's diagnostics come first, as when the passes ran one after the other.
    diagnostics.append(&mut balance_diags);
    let program = if depth <= INLINE_DEPTH {
        parser::parse_tokens(file, &balanced, text.len(), &mut diagnostics)
    } else {
        parse_on_own_stack(file, &balanced, text.len(), &mut diagnostics)
    };
    diagnostics.sort_by_key(|d| (d.loc.span.start, d.loc.span.end));
    Parse {
        program,
        comments,
        diagnostics,
    }
}

/// [`parser::parse_tokens`] on a thread with a [`DEEP_STACK_BYTES`] stack.
fn parse_on_own_stack(
    file: FileId,
    tokens: &[(Token<'_>, Span)],
    text_len: usize,
    diagnostics: &mut Vec<Diagnostic>,
) -> Program {
    std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .name("torpl-parser".into())
            .stack_size(DEEP_STACK_BYTES)
            .spawn_scoped(scope, || {
                let mut diags = Vec::new();
                let program = parser::parse_tokens(file, tokens, text_len, &mut diags);
                (program, diags)
            });
        match worker {
            Ok(handle) => {
                let (program, mut diags) = handle
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
                diagnostics.append(&mut diags);
                program
            }
            // No thread to be had: parse on this one (its stack suffices in release builds).
            Err(_) => parser::parse_tokens(file, tokens, text_len, diagnostics),
        }
    })
}
