//! The parser: tokens to a [`Program`], with chumsky.
//!
//! Parsing never fails. Each statement that does not parse becomes a
//! [`StmtKind::Error`] node, skipped up to the end of its line (or through its
//! block, nesting respected); conditions recover up to `THEN`. The blocks were
//! balanced beforehand ([`super::balance`]), so recovery stays local and every
//! syntax error of a file is reported in one run.

use super::ast::*;
use super::lexer::Token;
use crate::diag::{Code, Diagnostic, FileId, Span};
use chumsky::error::{EmptyErr, LabelError};
use chumsky::input::{ExactSizeInput, Input, ValueInput};
use chumsky::prelude::*;
use smol_str::SmolStr;
use std::ops::{Range, RangeFrom};

/// The parser's input: the balanced tokens with their spans, read in place.
///
/// Chumsky's own `split_token_span` over the slice would do the same through
/// a mapping function pointer that it calls for every token it reads and
/// every span it makes (the pointer is stored in the input, so the call is
/// never inlined), with a cursor twice the size of an index. The spans made
/// are the same: from the start of the range's first token to the end of the
/// token before the range's end (the end of input instead, for a range past
/// the last token or one that ends before the first).
#[derive(Clone, Copy)]
struct Tokens<'t, 's> {
    tokens: &'t [(Token<'s>, Span)],
    /// The zero-width span at the end of the text.
    eoi: Span,
}

impl<'t, 's> Tokens<'t, 's> {
    fn new(tokens: &'t [(Token<'s>, Span)], eoi: Span) -> Self {
        Tokens { tokens, eoi }
    }

    /// Where the token at `at` starts, or the end of input past the last one.
    #[inline(always)]
    fn start_at(&self, at: usize) -> u32 {
        self.tokens.get(at).map_or(self.eoi.end, |(_, s)| s.start)
    }
}

impl<'t, 's: 't> Input<'t> for Tokens<'t, 's> {
    /// The index of the next token.
    type Cursor = usize;
    type Span = Span;
    type Token = Token<'s>;
    type MaybeToken = &'t Token<'s>;
    type Cache = Self;

    #[inline]
    fn begin(self) -> (usize, Self) {
        (0, self)
    }

    #[inline]
    fn cursor_location(cursor: &usize) -> usize {
        *cursor
    }

    #[inline(always)]
    unsafe fn next_maybe(cache: &mut Self, cursor: &mut usize) -> Option<&'t Token<'s>> {
        let (token, _) = cache.tokens.get(*cursor)?;
        *cursor += 1;
        Some(token)
    }

    #[inline(always)]
    unsafe fn span(cache: &mut Self, range: Range<&usize>) -> Span {
        let eoi = cache.eoi.end;
        let Some((_, first)) = cache.tokens.get(*range.start) else {
            return Span {
                start: eoi,
                end: eoi,
            };
        };
        // The end of the token before the range's end: a range that takes
        // no token ends before it starts, as chumsky's mapped input makes it.
        let end = range
            .end
            .checked_sub(1)
            .and_then(|last| cache.tokens.get(last))
            .map_or(eoi, |(_, last)| last.end);
        Span {
            start: first.start,
            end,
        }
    }
}

impl<'t, 's: 't> ValueInput<'t> for Tokens<'t, 's> {
    #[inline(always)]
    unsafe fn next(cache: &mut Self, cursor: &mut usize) -> Option<Token<'s>> {
        // SAFETY: the same contract as `next_maybe`'s, which is safe anyway.
        unsafe { Self::next_maybe(cache, cursor) }.copied()
    }
}

impl<'t, 's: 't> ExactSizeInput<'t> for Tokens<'t, 's> {
    #[inline]
    unsafe fn span_from(cache: &mut Self, range: RangeFrom<&usize>) -> Span {
        Span {
            start: cache.start_at(*range.start),
            end: cache.eoi.end,
        }
    }
}

/// The parser works on the lexer's own spans, so the token vector is used as
/// it is, without a copy in chumsky's span type.
impl chumsky::span::Span for Span {
    type Context = ();
    type Offset = u32;

    fn new((): (), range: std::ops::Range<u32>) -> Span {
        Span {
            start: range.start,
            end: range.end,
        }
    }

    fn context(&self) {}

    fn start(&self) -> u32 {
        self.start
    }

    fn end(&self) -> u32 {
        self.end
    }
}

/// The error types the parser runs with: [`EmptyErr`] for the fast first pass,
/// which costs nothing when an alternative fails, and [`Rich`] for the second
/// pass that a file with errors gets, to build the diagnostics.
trait ParseError<'t, 's: 't>:
    chumsky::error::Error<'t, Tokens<'t, 's>> + LabelError<'t, Tokens<'t, 's>, &'static str> + 't
{
    /// A custom error carrying its code (see [`coded`]).
    fn coded(code: Code, span: Span, message: String) -> Self;

    /// Whether this is the first pass's error type, which only tells whether a
    /// file parses: that pass may pick a statement's parser by its first token,
    /// where the second tries each in turn so that the expected tokens of all
    /// are reported.
    const FAST: bool = false;
}

impl<'t, 's: 't> ParseError<'t, 's> for Rich<'t, Token<'s>, Span> {
    fn coded(code: Code, span: Span, message: String) -> Self {
        Rich::custom(span, format!("{}: {message}", code.as_str()))
    }
}

impl<'t, 's: 't> ParseError<'t, 's> for EmptyErr {
    fn coded(_: Code, _: Span, _: String) -> Self {
        EmptyErr::default()
    }

    const FAST: bool = true;
}

/// A custom error carrying its code as a `E0000: ` prefix of the message
/// (decoded in [`to_diagnostic`]).
fn coded<'t, 's: 't, E: ParseError<'t, 's>>(
    code: Code,
    span: Span,
    message: impl std::fmt::Display,
) -> E {
    E::coded(code, span, message.to_string())
}

/// What the top level of a file consists of, before it is assembled into a [`Program`].
#[derive(Clone, Debug)]
enum Item {
    Stmt(Stmt),
    Macro(Macro),
    Program(Name, Span),
    Cell(String, Span, Span),
    EndProgram(Span),
}

fn name_parser<'t, 's: 't, E: ParseError<'t, 's>>()
-> impl Parser<'t, Tokens<'t, 's>, Name, extra::Err<E>> + Clone {
    select! {
        Token::Ident(s) => (SmolStr::new(s), false),
        Token::Str(s) => (SmolStr::new(&s[1..s.len() - 1]), true),
    }
    .map_with(|(text, quoted), e| Name {
        text,
        quoted,
        span: e.span(),
    })
    .labelled("name")
}

/// A number or a variable, as the expression parser reads them.
#[derive(Clone, Copy)]
enum Leaf<'s> {
    Int(&'s str),
    Var(&'s str),
}

fn expr_parser<'t, 's: 't, E: ParseError<'t, 's>>()
-> impl Parser<'t, Tokens<'t, 's>, Expr, extra::Err<E>> + Clone {
    recursive(|expr| {
        // Numbers and variables in one token test (a failure at the atom's start
        // is reported as "expression" whichever alternative failed).
        let leaf = select! {
            Token::Int(s) => Leaf::Int(s),
            Token::Ident(s) => Leaf::Var(s),
        }
        .validate(|leaf, e, emitter| match leaf {
            Leaf::Int(s) => match s.parse::<i64>() {
                Ok(v) => ExprKind::Int(v),
                Err(_) => {
                    emitter.emit(coded(
                        Code::E0006,
                        e.span(),
                        format!("integer `{s}` does not fit in 64 bits"),
                    ));
                    ExprKind::Error
                }
            },
            Leaf::Var(s) => ExprKind::Var(SmolStr::new(s)),
        });
        let atom = choice((
            leaf,
            expr.delimited_by(just(Token::LParen), just(Token::RParen))
                .map(|e| ExprKind::Paren(Box::new(e))),
        ))
        .map_with(|kind, e| Expr {
            kind,
            span: e.span(),
        })
        .labelled("expression");
        let unary = just(Token::Minus)
            .map_with(|_, e| e.span())
            .repeated()
            .foldr(atom, |minus: Span, e| Expr {
                span: minus.cover(e.span),
                kind: ExprKind::Neg(Box::new(e)),
            });
        let product =
            unary
                .clone()
                .foldl(just(Token::Star).ignore_then(unary).repeated(), |a, b| {
                    Expr {
                        span: a.span.cover(b.span),
                        kind: ExprKind::Binary(BinOp::Mul, Box::new((a, b))),
                    }
                });
        // One token test for both operators; the expected tokens are the same.
        let op = one_of([Token::Plus, Token::Minus]).map(|t| {
            if t == Token::Plus {
                BinOp::Add
            } else {
                BinOp::Sub
            }
        });
        product
            .clone()
            .foldl(op.then(product).repeated(), |a, (op, b)| Expr {
                span: a.span.cover(b.span),
                kind: ExprKind::Binary(op, Box::new((a, b))),
            })
    })
    .boxed()
}

fn place_parser<'t, 's: 't, E: ParseError<'t, 's>>(
    expr: impl Parser<'t, Tokens<'t, 's>, Expr, extra::Err<E>> + Clone,
) -> impl Parser<'t, Tokens<'t, 's>, Place, extra::Err<E>> + Clone {
    let indexed = select! { Token::Ident("M") => () }
        .ignore_then(expr.delimited_by(just(Token::LBracket), just(Token::RBracket)))
        .map_with(|index, e| Place::Indexed {
            index,
            span: e.span(),
        });
    indexed
        .or(name_parser().map(Place::Named))
        .labelled("position")
}

fn cond_parser<'t, 's: 't, E: ParseError<'t, 's>>(
    place: impl Parser<'t, Tokens<'t, 's>, Place, extra::Err<E>> + Clone + 't,
) -> impl Parser<'t, Tokens<'t, 's>, Cond, extra::Err<E>> + Clone {
    let state = select! {
        Token::Free => Ok((DeviceState::Free, false)),
        Token::Ready => Ok((DeviceState::Ready, false)),
        Token::Working => Ok((DeviceState::Working, false)),
        Token::Str(s) => DeviceState::from_paper_name(&s[1..s.len() - 1])
            .map(|d| (d, true))
            .ok_or(s),
        Token::Ident(w) => Err(w),
    }
    .validate(|state, e, emitter| match state {
        Ok(state) => Some(state),
        Err(word) => {
            let quoted = [DeviceState::Free, DeviceState::Ready, DeviceState::Working]
                .map(|d| format!("\"{}\"", d.paper_name()))
                .join(", ");
            emitter.emit(coded(
                Code::E0103,
                e.span(),
                format!(
                    "unknown device state `{word}`: the states are FREE, READY and WORKING, or the paper's {quoted}"
                ),
            ));
            None
        }
    })
    .labelled("device state");
    recursive(|cond| {
        let is = place
            .then(one_of([Token::Eq, Token::Ne]).map(|t| t == Token::Eq))
            .then(state)
            .map(|((device, equal), state)| match state {
                Some((state, quoted)) => CondKind::Is {
                    device,
                    equal,
                    state,
                    quoted,
                },
                None => CondKind::Error,
            });
        let paren = cond
            .delimited_by(just(Token::LParen), just(Token::RParen))
            .map(|c| CondKind::Paren(Box::new(c)));
        let holding = just(Token::Holding).to(CondKind::Holding);
        let empty = just(Token::Empty).to(CondKind::Empty);
        // The alternatives start with different tokens, so their order decides
        // nothing but the work: the first pass tries the common `dev EQ state`
        // first; the second keeps the order its expected tokens are merged in.
        let atom = if E::FAST {
            choice((is, paren, holding, empty)).boxed()
        } else {
            choice((paren, holding, empty, is)).boxed()
        };
        let atom = atom
            .map_with(|kind, e| Cond {
                kind,
                span: e.span(),
            })
            .labelled("condition");
        let not =
            just(Token::Not)
                .map_with(|_, e| e.span())
                .repeated()
                .foldr(atom, |not: Span, c| Cond {
                    span: not.cover(c.span),
                    kind: CondKind::Not(Box::new(c)),
                });
        let and = not
            .clone()
            .foldl(just(Token::And).ignore_then(not).repeated(), |a, b| Cond {
                span: a.span.cover(b.span),
                kind: CondKind::And(Box::new((a, b))),
            });
        and.clone()
            .foldl(just(Token::Or).ignore_then(and).repeated(), |a, b| Cond {
                span: a.span.cover(b.span),
                kind: CondKind::Or(Box::new((a, b))),
            })
    })
    .boxed()
}

/// Tokens that open a block (`FOR` after `WAIT` is handled before this is asked).
fn opener<'t, 's: 't, E: ParseError<'t, 's>>()
-> impl Parser<'t, Tokens<'t, 's>, (), extra::Err<E>> + Clone {
    one_of([
        Token::If,
        Token::Loop,
        Token::For,
        Token::Select,
        Token::Macro,
    ])
    .ignored()
}

/// Skips one statement's worth of tokens, through whole blocks: the recovery of
/// a statement that does not parse. Terminates because blocks are balanced.
fn skip_statement<'t, 's: 't, E: ParseError<'t, 's>>()
-> impl Parser<'t, Tokens<'t, 's>, (), extra::Err<E>> + Clone {
    let balanced = recursive(|balanced| {
        let inner = choice((
            balanced,
            one_of([Token::Newline, Token::Semi, Token::Else, Token::Elsif]).ignored(),
        ));
        choice((
            just(Token::Wait).then(just(Token::For)).ignored(),
            opener()
                .ignore_then(inner.repeated())
                .then_ignore(just(Token::End).then(any()))
                .ignored(),
            none_of([
                Token::End,
                Token::Else,
                Token::Elsif,
                Token::Newline,
                Token::Semi,
                Token::If,
                Token::Loop,
                Token::For,
                Token::Select,
                Token::Macro,
            ])
            .ignored(),
        ))
    });
    balanced.repeated().at_least(1)
}

fn item_parser<'t, 's: 't, E: ParseError<'t, 's>>()
-> impl Parser<'t, Tokens<'t, 's>, Vec<Item>, extra::Err<E>> {
    let sep = one_of([Token::Newline, Token::Semi]).ignored();
    let seps = sep.repeated();
    let name = name_parser();
    let expr = expr_parser();
    let place = place_parser(expr.clone()).boxed();
    let cond = cond_parser(place.clone());
    // A condition that does not parse is skipped up to its THEN or line end.
    // The first pass recovers from nothing: any error sends the file to the
    // second, so its recovery would only be work.
    let cond_recovering = if E::FAST {
        cond.clone().boxed()
    } else {
        cond.clone()
            .recover_with(via_parser(
                none_of([Token::Then, Token::Newline, Token::Semi, Token::Timeout])
                    .repeated()
                    .map_with(|_, e| Cond {
                        kind: CondKind::Error,
                        span: e.span(),
                    }),
            ))
            .boxed()
    };
    let end_of_stmt = choice((
        sep.repeated().at_least(1).ignored(),
        one_of([Token::End, Token::Else, Token::Elsif])
            .rewind()
            .ignored(),
        end(),
    ))
    .labelled("end of statement");

    let item = recursive(|item| {
        // A block body: statements, each ended by a separator or the block's END.
        // Each item is checked as it is parsed, so the body is collected
        // straight into statements.
        let block = seps
            .ignore_then(
                none_of([Token::End, Token::Else, Token::Elsif])
                    .rewind()
                    .ignore_then(item.clone())
                    .validate(|item, _, emitter| match item {
                        Item::Stmt(s) => s,
                        other => {
                            let (what, span) = match &other {
                                Item::Macro(m) => {
                                    ("a MACRO is defined at the top level only", m.span)
                                }
                                Item::Program(_, s) => ("PROGRAM comes first in a file", *s),
                                Item::Cell(_, s, _) => {
                                    ("CELL comes before the first statement", *s)
                                }
                                Item::EndProgram(s) => {
                                    ("END PROGRAM ends the file, outside every block", *s)
                                }
                                Item::Stmt(_) => unreachable!("matched above"),
                            };
                            emitter.emit(coded(Code::E0104, span, what));
                            Stmt {
                                kind: StmtKind::Error,
                                span,
                            }
                        }
                    })
                    .repeated()
                    .collect::<Vec<Stmt>>(),
            )
            .boxed();
        let end_kw = |kind: Token<'s>| just(Token::End).ignore_then(just(kind));

        let holding_part = choice((
            just(Token::Empty).to(None),
            just(Token::Holding).ignore_then(name.clone()).map(Some),
        ));
        let criterion = choice((
            just(Token::Time).to(Criterion::Time),
            just(Token::Energy).to(Criterion::Energy),
        ));
        let mv = just(Token::Move)
            .ignore_then(holding_part)
            .then(
                just(Token::From)
                    .ignore_then(place.clone().map(Box::new))
                    .or_not(),
            )
            .then(just(Token::To).ignore_then(place.clone()))
            .then(
                just(Token::Via)
                    .ignore_then(
                        place
                            .clone()
                            .separated_by(just(Token::Comma))
                            .at_least(1)
                            .collect::<Vec<_>>(),
                    )
                    .or_not(),
            )
            .then(just(Token::Minimize).ignore_then(criterion).or_not())
            .map(|((((holding, from), to), via), minimize)| StmtKind::Move {
                holding,
                from,
                to,
                via: via.unwrap_or_default(),
                minimize,
            });
        let pickup = just(Token::Pickup)
            .ignore_then(name.clone())
            .then_ignore(just(Token::At))
            .then(place.clone())
            .map(|(part, at)| StmtKind::Pickup { part, at });
        let place_stmt = just(Token::Place)
            .ignore_then(name.clone())
            .then_ignore(just(Token::On))
            .then(place.clone())
            .map(|(part, on)| StmtKind::Place { part, on });
        let number = select! { Token::Int(s) => s, Token::Decimal(s) => s }
            .validate(|s: &str, e, emitter| {
                let value = s.parse::<f64>().ok().filter(|v| v.is_finite());
                value.unwrap_or_else(|| {
                    emitter.emit(coded(
                        Code::E0006,
                        e.span(),
                        format!("`{s}` is not a number of seconds"),
                    ));
                    0.0
                })
            })
            .map_with(|v, e| (v, e.span()))
            .labelled("number of seconds");
        let wait = just(Token::Wait)
            .ignore_then(just(Token::For))
            .ignore_then(cond_recovering.clone())
            .then(just(Token::Timeout).ignore_then(number).or_not())
            .map(|(cond, timeout)| StmtKind::Wait { cond, timeout });
        let start = just(Token::Start)
            .ignore_then(place.clone())
            .map(|device| StmtKind::Start { device });
        let pnp = just(Token::PickAndPlace)
            .ignore_then(name.clone())
            .then_ignore(just(Token::From))
            .then(place.clone())
            .then_ignore(just(Token::To))
            .then(place.clone())
            .map(|((part, from), to)| StmtKind::PickAndPlace { part, from, to });
        let arm = cond_recovering
            .clone()
            .then_ignore(just(Token::Then))
            .then(block.clone());
        let if_stmt = just(Token::If)
            .ignore_then(arm.clone())
            .then(
                just(Token::Elsif)
                    .ignore_then(arm)
                    .repeated()
                    .collect::<Vec<_>>(),
            )
            .then(just(Token::Else).ignore_then(block.clone()).or_not())
            .then_ignore(end_kw(Token::If))
            .map(|((first, mut rest), otherwise)| {
                rest.insert(0, first);
                StmtKind::If {
                    arms: rest,
                    otherwise,
                }
            });
        let loop_stmt = just(Token::Loop)
            .ignore_then(block.clone())
            .then_ignore(end_kw(Token::Loop))
            .map(|body| StmtKind::Loop { body });
        let for_stmt = just(Token::For)
            .ignore_then(name.clone())
            .then_ignore(just(Token::Assign))
            .then(expr.clone())
            .then_ignore(just(Token::To))
            .then(expr.clone())
            .then(block.clone())
            .then_ignore(end_kw(Token::For))
            .map(|(((var, from), to), body)| StmtKind::For {
                var,
                from: Box::new(from),
                to: Box::new(to),
                body,
            });
        let select_stmt = just(Token::Select)
            .ignore_then(name.clone())
            .then_ignore(just(Token::In))
            .then(expr.clone())
            .then_ignore(just(Token::DotDot))
            .then(expr.clone())
            .then_ignore(just(Token::Nearest).then(just(Token::Where)))
            .then(cond_recovering.clone())
            .then(block.clone())
            .then(just(Token::Else).ignore_then(block.clone()).or_not())
            .then_ignore(end_kw(Token::Select))
            .map(
                |(((((var, from), to), cond), body), otherwise)| StmtKind::Select {
                    var,
                    from: Box::new(from),
                    to: Box::new(to),
                    cond: Box::new(cond),
                    body,
                    otherwise,
                },
            );
        let call = name
            .clone()
            .then(
                expr.clone()
                    .separated_by(just(Token::Comma))
                    .collect::<Vec<_>>()
                    .delimited_by(just(Token::LParen), just(Token::RParen)),
            )
            .map(|(name, args)| StmtKind::Call { name, args });
        let halt = just(Token::Halt).to(StmtKind::Halt);

        // Each statement starts with its own token (a call with a name), so at
        // most one alternative gets past the first token: choosing it by that
        // token gives the same tree as trying them in turn, without the failed
        // attempts. Only the first pass does; the second reports what each
        // alternative expected.
        let kinds = if E::FAST {
            custom(move |inp| match inp.peek() {
                Some(Token::Move) => inp.parse(&mv),
                Some(Token::Pickup) => inp.parse(&pickup),
                Some(Token::Place) => inp.parse(&place_stmt),
                Some(Token::Wait) => inp.parse(&wait),
                Some(Token::Start) => inp.parse(&start),
                Some(Token::PickAndPlace) => inp.parse(&pnp),
                Some(Token::If) => inp.parse(&if_stmt),
                Some(Token::Loop) => inp.parse(&loop_stmt),
                Some(Token::For) => inp.parse(&for_stmt),
                Some(Token::Select) => inp.parse(&select_stmt),
                Some(Token::Halt) => inp.parse(&halt),
                Some(Token::Ident(_) | Token::Str(_)) => inp.parse(&call),
                _ => Err(E::coded(Code::E0101, Span::default(), String::new())),
            })
            .boxed()
        } else {
            choice((
                mv,
                pickup,
                place_stmt,
                wait,
                start,
                pnp,
                if_stmt,
                loop_stmt,
                for_stmt,
                select_stmt,
                halt,
                call,
            ))
            .boxed()
        };
        let stmt = kinds.map_with(|kind, e| Stmt {
            kind,
            span: e.span(),
        });
        // Labels name what was expected in the second pass's messages; the
        // first builds none.
        let stmt = if E::FAST {
            stmt.boxed()
        } else {
            stmt.labelled("statement").boxed()
        };

        let macro_def = just(Token::Macro)
            .ignore_then(name.clone())
            .then(
                name.clone()
                    .separated_by(just(Token::Comma))
                    .collect::<Vec<_>>()
                    .delimited_by(just(Token::LParen), just(Token::RParen)),
            )
            .then(block.clone())
            .then_ignore(end_kw(Token::Macro))
            .map_with(|((name, params), body), e| {
                Item::Macro(Macro {
                    name,
                    params,
                    body,
                    span: e.span(),
                })
            });
        let program = just(Token::Program)
            .ignore_then(name.clone())
            .map_with(|n, e| Item::Program(n, e.span()));
        let cell = just(Token::Cell)
            .ignore_then(
                select! { Token::Str(s) => s }
                    .map_with(|s, e| (s, e.span()))
                    .labelled("file name in quotes"),
            )
            .map_with(|(s, str_span), e| {
                Item::Cell(s[1..s.len() - 1].to_string(), e.span(), str_span)
            });
        let end_program = just(Token::End)
            .then(just(Token::Program))
            .map_with(|_, e| Item::EndProgram(e.span()));

        let item = choice((stmt.map(Item::Stmt), macro_def, program, cell, end_program))
            .then_ignore(end_of_stmt);
        if E::FAST {
            item.boxed()
        } else {
            item.recover_with(via_parser(
                skip_statement()
                    .map_with(|_, e| {
                        Item::Stmt(Stmt {
                            kind: StmtKind::Error,
                            span: e.span(),
                        })
                    })
                    .then_ignore(end_of_stmt),
            ))
            .boxed()
        }
    });
    // At the top level, a token that starts no item (a stray ELSE, an END of
    // nothing) is reported and its line skipped.
    let stray = any()
        .validate(|t: Token<'s>, e, emitter| {
            emitter.emit(coded(
                Code::E0101,
                e.span(),
                format!("unexpected {}", t.describe()),
            ));
        })
        .then(skip_statement().or_not())
        .then_ignore(end_of_stmt)
        .map_with(|_, e| {
            Item::Stmt(Stmt {
                kind: StmtKind::Error,
                span: e.span(),
            })
        });
    item.or(stray)
        .repeated()
        .collect::<Vec<Item>>()
        .delimited_by(seps, end())
}

/// Parses balanced tokens (comments removed) into a program.
pub fn parse_tokens(
    file: FileId,
    tokens: &[(Token<'_>, Span)],
    text_len: usize,
    diags: &mut Vec<Diagnostic>,
) -> Program {
    let eoi = Span::new(text_len, text_len);
    // Most files have no syntax error: parse them without building errors first.
    let fast = item_parser::<EmptyErr>().parse(Tokens::new(tokens, eoi));
    if !fast.has_errors()
        && let Some(items) = fast.into_output()
    {
        return assemble(file, items, diags);
    }
    let input = Tokens::new(tokens, eoi);
    let (items, errors) = item_parser::<Rich<'_, Token<'_>, Span>>()
        .parse(input)
        .into_output_errors();
    for error in errors {
        // A bad character or string was reported by the lexer already.
        if matches!(
            error.found(),
            Some(Token::Error | Token::UnterminatedStr(_))
        ) {
            continue;
        }
        let mut d = to_diagnostic(file, &error);
        if error.found() == Some(&Token::LBracket) && lower_m_before(tokens, *error.span()) {
            d = d.help("device indices are written `M[...]`, with a capital M");
        }
        diags.push(d);
    }
    assemble(file, items.unwrap_or_default(), diags)
}

/// The top-level statements of a run of whole lines that the incremental
/// reparse ([`super::reparse`]) took out of a file, and whether they end with
/// `END PROGRAM`; `None` unless the run parses without error into statements
/// alone (with `END PROGRAM` only last), since only then is it certain to be
/// what parsing the whole file would make of those lines. Only the fast
/// pass runs: a run with an error is left to the whole file's parse, which
/// reports it.
pub(super) fn parse_statements(
    tokens: &[(Token<'_>, Span)],
    end: usize,
) -> Option<(Vec<Stmt>, bool)> {
    let eoi = Span::new(end, end);
    let fast = item_parser::<EmptyErr>().parse(Tokens::new(tokens, eoi));
    if fast.has_errors() {
        return None;
    }
    let mut stmts = Vec::new();
    let mut end_program = false;
    for item in fast.into_output()? {
        match item {
            Item::Stmt(s) if !end_program => stmts.push(s),
            Item::EndProgram(_) if !end_program => end_program = true,
            _ => return None,
        }
    }
    Some((stmts, end_program))
}

/// Whether the token before the one at `at` is a lower-case `m` right
/// against it (`m[i]`, for `M[i]`: names are case-sensitive).
fn lower_m_before(tokens: &[(Token<'_>, Span)], at: Span) -> bool {
    let i = tokens.partition_point(|(_, s)| s.start < at.start);
    i > 0 && matches!(tokens[i - 1], (Token::Ident("m"), s) if s.end == at.start)
}

/// Builds the program from its top-level items, reporting items out of place (E0104).
fn assemble(file: FileId, items: Vec<Item>, diags: &mut Vec<Diagnostic>) -> Program {
    let mut program = Program::default();
    let mut seen_stmt = false;
    let mut seen_header = false;
    let mut misplaced =
        |span: Span, message: &str| diags.push(Diagnostic::new(Code::E0104, file, span, message));
    for item in items {
        if program.end_program {
            let span = match &item {
                Item::Stmt(s) => s.span,
                Item::Macro(m) => m.span,
                Item::Program(_, s) | Item::Cell(_, s, _) | Item::EndProgram(s) => *s,
            };
            misplaced(span, "nothing may follow END PROGRAM");
            continue;
        }
        match item {
            Item::Stmt(s) => {
                // A statement that did not parse (it was reported) does not
                // make the header lines after it misplaced as well.
                seen_stmt |= s.kind != StmtKind::Error;
                program.body.push(s);
            }
            Item::Macro(m) => {
                if seen_stmt {
                    misplaced(m.span, "macros are defined before the first statement");
                }
                program.macros.push(m);
            }
            Item::Program(name, span) => {
                if program.name.is_some() {
                    misplaced(span, "PROGRAM is given twice");
                } else if seen_header || seen_stmt || !program.macros.is_empty() {
                    misplaced(span, "PROGRAM comes first in a file");
                } else {
                    program.name = Some(name);
                }
                seen_header = true;
            }
            Item::Cell(path, span, str_span) => {
                if program.cell.is_some() {
                    misplaced(span, "CELL is given twice");
                } else if seen_stmt || !program.macros.is_empty() {
                    misplaced(span, "CELL comes before macros and statements");
                } else {
                    program.cell = Some((path, str_span));
                }
                seen_header = true;
            }
            Item::EndProgram(_) => program.end_program = true,
        }
    }
    program
}

fn to_diagnostic(file: FileId, error: &Rich<'_, Token<'_>, Span>) -> Diagnostic {
    let span = *error.span();
    if let chumsky::error::RichReason::Custom(message) = error.reason() {
        let code = Code::ALL
            .iter()
            .copied()
            .find(|c| message.starts_with(&format!("{}: ", c.as_str())));
        return match code {
            Some(code) => Diagnostic::new(code, file, span, &message[code.as_str().len() + 2..]),
            None => Diagnostic::new(Code::E0101, file, span, message.clone()),
        };
    }
    let found = error
        .found()
        .map_or("end of input".to_string(), Token::describe);
    let mut expected: Vec<String> = error
        .expected()
        .map(|p| match p {
            chumsky::error::RichPattern::Token(t) => t.describe(),
            chumsky::error::RichPattern::Label(l) => l.to_string(),
            chumsky::error::RichPattern::EndOfInput => "end of input".to_string(),
            other => other.to_string(),
        })
        .collect();
    expected.sort();
    expected.dedup();
    // Name the construct rather than every token that could start it.
    if expected.iter().any(|e| e == "statement") {
        expected.retain(|e| e == "statement" || e == "end of input");
    }
    if expected.iter().any(|e| e == "expression") {
        expected.retain(|e| e != "`-`" && e != "`(`");
    }
    let message = match expected.len() {
        0 => format!("unexpected {found}"),
        1 => format!("expected {}, found {found}", expected[0]),
        n => format!(
            "expected {} or {}, found {found}",
            expected[..n - 1].join(", "),
            expected[n - 1]
        ),
    };
    Diagnostic::new(Code::E0101, file, span, message)
}
