//! Property tests of the front end: printed trees re-parse to themselves, the
//! formatter is idempotent and keeps every comment, and no input makes the
//! lexer or parser panic.

use proptest::prelude::*;
use torpl::diag::{FileId, Span};
use torpl::syntax::ast::*;
use torpl::syntax::fmt::{format, print_program};
use torpl::syntax::parse;

fn z() -> Span {
    Span::default()
}

fn name() -> impl Strategy<Value = Name> {
    prop_oneof![
        prop::sample::select(vec!["part", "A", "lathe_B", "parking", "x1"]).prop_map(|s| Name {
            text: s.into(),
            quoted: false,
            span: z()
        }),
        prop::sample::select(vec!["0-position", "not a keyword", "i-th position", "FREE"])
            .prop_map(|s| Name {
                text: s.into(),
                quoted: true,
                span: z()
            }),
    ]
}

fn var() -> impl Strategy<Value = Name> {
    prop::sample::select(vec!["i", "j", "k"]).prop_map(|s| Name {
        text: s.into(),
        quoted: false,
        span: z(),
    })
}

fn e(kind: ExprKind) -> Expr {
    Expr { kind, span: z() }
}

/// Precedence of an expression as printed: 0 sum, 1 product, 2 unary, 3 atom.
fn expr_prec(x: &Expr) -> u8 {
    match &x.kind {
        ExprKind::Binary(BinOp::Add | BinOp::Sub, ..) => 0,
        ExprKind::Binary(BinOp::Mul, ..) => 1,
        ExprKind::Neg(_) => 2,
        _ => 3,
    }
}

fn paren_if(x: Expr, needed: bool) -> Box<Expr> {
    Box::new(if needed {
        e(ExprKind::Paren(Box::new(x)))
    } else {
        x
    })
}

fn expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        (0i64..1000).prop_map(|v| e(ExprKind::Int(v))),
        prop::sample::select(vec!["i", "N", "F"]).prop_map(|s| e(ExprKind::Var(s.into()))),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| {
                let needs = expr_prec(&a) < 2;
                e(ExprKind::Neg(paren_if(a, needs)))
            }),
            inner.clone().prop_map(|a| e(ExprKind::Paren(Box::new(a)))),
            (
                prop::sample::select(vec![BinOp::Add, BinOp::Sub, BinOp::Mul]),
                inner.clone(),
                inner
            )
                .prop_map(|(op, a, b)| {
                    let p = if op == BinOp::Mul { 1 } else { 0 };
                    let (na, nb) = (expr_prec(&a) < p, expr_prec(&b) <= p);
                    e(ExprKind::Binary(
                        op,
                        Box::new((*paren_if(a, na), *paren_if(b, nb))),
                    ))
                }),
        ]
    })
}

fn place() -> impl Strategy<Value = Place> {
    prop_oneof![
        name().prop_map(Place::Named),
        expr().prop_map(|index| Place::Indexed { index, span: z() }),
    ]
}

fn c(kind: CondKind) -> Cond {
    Cond { kind, span: z() }
}

fn cond_prec(x: &Cond) -> u8 {
    match &x.kind {
        CondKind::Or(..) => 0,
        CondKind::And(..) => 1,
        CondKind::Not(_) => 2,
        _ => 3,
    }
}

fn cparen_if(x: Cond, needed: bool) -> Box<Cond> {
    Box::new(if needed {
        c(CondKind::Paren(Box::new(x)))
    } else {
        x
    })
}

fn cond() -> impl Strategy<Value = Cond> {
    let state = prop::sample::select(vec![
        DeviceState::Free,
        DeviceState::Ready,
        DeviceState::Working,
    ]);
    let leaf = prop_oneof![
        Just(c(CondKind::Holding)),
        Just(c(CondKind::Empty)),
        (place(), any::<bool>(), state, any::<bool>()).prop_map(
            |(device, equal, state, quoted)| c(CondKind::Is {
                device,
                equal,
                state,
                quoted
            })
        ),
    ];
    leaf.prop_recursive(3, 12, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| {
                let needs = cond_prec(&a) < 2;
                c(CondKind::Not(cparen_if(a, needs)))
            }),
            inner.clone().prop_map(|a| c(CondKind::Paren(Box::new(a)))),
            (any::<bool>(), inner.clone(), inner).prop_map(|(or, a, b)| {
                let p = if or { 0 } else { 1 };
                let (na, nb) = (cond_prec(&a) < p, cond_prec(&b) <= p);
                let ab = Box::new((*cparen_if(a, na), *cparen_if(b, nb)));
                c(if or {
                    CondKind::Or(ab)
                } else {
                    CondKind::And(ab)
                })
            }),
        ]
    })
}

fn st(kind: StmtKind) -> Stmt {
    Stmt { kind, span: z() }
}

fn simple_stmt() -> impl Strategy<Value = Stmt> {
    let criterion = prop::option::of(prop::sample::select(vec![
        Criterion::Time,
        Criterion::Energy,
    ]));
    prop_oneof![
        (
            prop::option::of(name()),
            prop::option::of(place()),
            place(),
            prop::collection::vec(place(), 0..3),
            criterion
        )
            .prop_map(|(holding, from, to, via, minimize)| st(StmtKind::Move {
                holding,
                from: from.map(Box::new),
                to,
                via,
                minimize
            })),
        (name(), place()).prop_map(|(part, at)| st(StmtKind::Pickup { part, at })),
        (name(), place()).prop_map(|(part, on)| st(StmtKind::Place { part, on })),
        (
            cond(),
            prop::option::of(prop::sample::select(vec![1.0, 2.5, 30.0]))
        )
            .prop_map(|(cond, t)| st(StmtKind::Wait {
                cond,
                timeout: t.map(|t| (t, z()))
            })),
        place().prop_map(|device| st(StmtKind::Start { device })),
        (name(), place(), place()).prop_map(|(part, from, to)| st(StmtKind::PickAndPlace {
            part,
            from,
            to
        })),
        (name(), prop::collection::vec(expr(), 0..3))
            .prop_map(|(name, args)| st(StmtKind::Call { name, args })),
        Just(st(StmtKind::Halt)),
    ]
}

fn stmt() -> impl Strategy<Value = Stmt> {
    simple_stmt().prop_recursive(3, 24, 4, |inner| {
        let block = prop::collection::vec(inner, 0..4);
        prop_oneof![
            (
                prop::collection::vec((cond(), block.clone()), 1..3),
                prop::option::of(block.clone())
            )
                .prop_map(|(arms, otherwise)| st(StmtKind::If { arms, otherwise })),
            block.clone().prop_map(|body| st(StmtKind::Loop { body })),
            (var(), expr(), expr(), block.clone()).prop_map(|(var, from, to, body)| st(
                StmtKind::For {
                    var,
                    from: Box::new(from),
                    to: Box::new(to),
                    body
                }
            )),
            (
                var(),
                expr(),
                expr(),
                cond(),
                block.clone(),
                prop::option::of(block)
            )
                .prop_map(|(var, from, to, cond, body, otherwise)| st(
                    StmtKind::Select {
                        var,
                        from: Box::new(from),
                        to: Box::new(to),
                        cond: Box::new(cond),
                        body,
                        otherwise
                    }
                )),
        ]
    })
}

fn program() -> impl Strategy<Value = Program> {
    let mac = (
        name(),
        prop::collection::vec(var(), 0..3),
        prop::collection::vec(stmt(), 0..3),
    )
        .prop_map(|(name, params, body)| Macro {
            name,
            params,
            body,
            span: z(),
        });
    (
        prop::option::of(name()),
        prop::option::of(Just(("mill-lathe.cell.toml".to_string(), z()))),
        prop::collection::vec(mac, 0..2),
        prop::collection::vec(stmt(), 0..6),
        any::<bool>(),
    )
        .prop_map(|(name, cell, macros, body, end_program)| Program {
            name,
            cell,
            macros,
            body,
            end_program,
        })
}

fn reparse(text: &str) -> Program {
    let parsed = parse(FileId(0), text);
    assert!(
        parsed.diagnostics.is_empty(),
        "{text}\n{:?}",
        parsed.diagnostics
    );
    let mut p = parsed.program;
    erase_spans(&mut p);
    p
}

/// Adds comments and blank lines to printed text, keyed by `seed` bits per line.
fn decorate(text: &str, seed: &[u8]) -> (String, usize) {
    let mut out = String::new();
    let mut comments = 0;
    for (i, line) in text.lines().enumerate() {
        let bits = seed.get(i % seed.len().max(1)).copied().unwrap_or(0);
        if bits & 1 != 0 {
            out.push_str("# own line\n");
            comments += 1;
        }
        if bits & 2 != 0 {
            out.push('\n');
        }
        out.push_str(line);
        if bits & 4 != 0 {
            out.push_str("   # trailing");
            comments += 1;
        }
        out.push('\n');
    }
    (out, comments)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn printed_trees_reparse_to_themselves(p in program()) {
        let text = print_program(&p);
        prop_assert_eq!(reparse(&text), p);
    }

    #[test]
    fn fmt_is_idempotent_and_keeps_comments(p in program(), seed in prop::collection::vec(any::<u8>(), 1..16)) {
        let (text, comments) = decorate(&print_program(&p), &seed);
        let first = parse(FileId(0), &text);
        let once = format(&first, &text).expect("no syntax errors");
        let second = parse(FileId(0), &once);
        prop_assert_eq!(second.comments.len(), comments);
        let twice = format(&second, &once).expect("no syntax errors");
        prop_assert_eq!(&once, &twice);
        prop_assert_eq!(reparse(&once), p);
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC*") {
        let _ = parse(FileId(0), &text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        if let Ok(text) = torpl::syntax::source_text(FileId(0), &bytes) {
            let _ = parse(FileId(0), text);
        }
    }

    #[test]
    fn token_soups_never_panic(words in prop::collection::vec(prop::sample::select(vec![
        "MOVE", "EMPTY", "HOLDING", "TO", "FROM", "IF", "THEN", "ELSE", "ELSIF", "END", "LOOP", "FOR",
        "SELECT", "IN", "NEAREST", "WHERE", "MACRO", "PROGRAM", "CELL", "WAIT", "TIMEOUT", "PICKUP",
        "AT", "PLACE", "ON", "START", "PICK-AND-PLACE", "HALT", "AND", "OR", "NOT", "EQ", "NE", "FREE",
        "M", "[", "]", "(", ")", "i", "N", "1", "2.5", "..", "=", "+", "-", "*", ",", ";", "\n",
        "\"A\"", "\"open", "#c\n", "$",
    ]), 0..80)) {
        let text = words.join(" ");
        let parsed = parse(FileId(0), &text);
        // Whatever the input, a well-formed file without errors formats to itself twice.
        if !parsed.has_errors() {
            let once = format(&parsed, &text).expect("no syntax errors");
            let again = parse(FileId(0), &once);
            prop_assert!(!again.has_errors(), "{}", once);
            prop_assert_eq!(format(&again, &once).expect("no syntax errors"), once);
        }
    }
}
