//! The formatter, fed well-formed programs: an `arbitrary`-derived tree
//! printed as TORPL text (byte-level inputs rarely parse), with comments
//! sprinkled between and after lines. The text must parse without error,
//! and `torpl fmt` must keep every comment, keep the program (the same tree
//! once spans are erased) and be idempotent.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use torpl::diag::FileId;
use torpl::syntax::{ast, fmt, parse};

const NAMES: &[&str] = &[
    "a",
    "lathe_B",
    "part",
    "blank",
    "\"0-position\"",
    "\"i-th position\"",
];
const VARS: &[&str] = &["i", "j", "k", "N", "F"];
const STATES: &[&str] = &[
    "FREE",
    "READY",
    "WORKING",
    "\"not work-free\"",
    "\"not work-not free\"",
];
const MAX_DEPTH: usize = 4;

#[derive(Arbitrary, Debug)]
enum Expr {
    Int(u16),
    Var(u8),
    Add(Box<Expr>, Box<Expr>),
    Sub(Box<Expr>, Box<Expr>),
    Mul(Box<Expr>, Box<Expr>),
    Neg(Box<Expr>),
    Paren(Box<Expr>),
}

#[derive(Arbitrary, Debug)]
enum Place {
    Named(u8),
    Indexed(Expr),
}

#[derive(Arbitrary, Debug)]
enum Cond {
    Is(Place, bool, u8),
    Holding,
    Empty,
    Not(Box<Cond>),
    And(Box<Cond>, Box<Cond>),
    Or(Box<Cond>, Box<Cond>),
    Paren(Box<Cond>),
}

#[derive(Arbitrary, Debug)]
enum Stmt {
    Move {
        holding: Option<u8>,
        from: Option<Place>,
        to: Place,
        via: Vec<Place>,
        minimize: Option<bool>,
    },
    Pickup(u8, Place),
    Place(u8, Place),
    Wait(Cond, Option<u16>),
    Start(Place),
    PickAndPlace(u8, Place, Place),
    If(Vec<(Cond, Vec<Stmt>)>, Option<Vec<Stmt>>),
    Loop(Vec<Stmt>),
    For(u8, Expr, Expr, Vec<Stmt>),
    Select(u8, Expr, Expr, Cond, Vec<Stmt>, Option<Vec<Stmt>>),
    Call(u8, Vec<Expr>),
    Halt,
}

#[derive(Arbitrary, Debug)]
struct Program {
    named: bool,
    macros: Vec<(u8, Vec<u8>, Vec<Stmt>)>,
    body: Vec<Stmt>,
    /// Where comments go: (line, own line or after the code).
    comments: Vec<(u16, bool)>,
}

fn pick<'a>(pool: &[&'a str], i: u8) -> &'a str {
    pool[i as usize % pool.len()]
}

fn expr(e: &Expr, depth: usize) -> String {
    if depth > MAX_DEPTH {
        return "1".into();
    }
    let d = depth + 1;
    match e {
        Expr::Int(v) => v.to_string(),
        Expr::Var(v) => pick(VARS, *v).into(),
        Expr::Add(a, b) => format!("{} + {}", expr(a, d), expr(b, d)),
        Expr::Sub(a, b) => format!("{} - {}", expr(a, d), expr(b, d)),
        Expr::Mul(a, b) => format!("{} * {}", expr(a, d), expr(b, d)),
        Expr::Neg(a) => format!("-{}", expr(a, d)),
        Expr::Paren(a) => format!("({})", expr(a, d)),
    }
}

fn place(p: &Place) -> String {
    match p {
        Place::Named(n) => pick(NAMES, *n).into(),
        Place::Indexed(e) => format!("M[{}]", expr(e, 0)),
    }
}

fn cond(c: &Cond, depth: usize) -> String {
    if depth > MAX_DEPTH {
        return "HOLDING".into();
    }
    let d = depth + 1;
    match c {
        Cond::Is(p, eq, s) => {
            let op = if *eq { "EQ" } else { "NE" };
            format!("{} {op} {}", place(p), pick(STATES, *s))
        }
        Cond::Holding => "HOLDING".into(),
        Cond::Empty => "EMPTY".into(),
        Cond::Not(a) => format!("NOT {}", cond(a, d)),
        Cond::And(a, b) => format!("{} AND {}", cond(a, d), cond(b, d)),
        Cond::Or(a, b) => format!("{} OR {}", cond(a, d), cond(b, d)),
        Cond::Paren(a) => format!("({})", cond(a, d)),
    }
}

fn block(body: &[Stmt], depth: usize, out: &mut Vec<String>) {
    for s in body.iter().take(6) {
        stmt(s, depth, out);
    }
}

fn stmt(s: &Stmt, depth: usize, out: &mut Vec<String>) {
    if depth > MAX_DEPTH {
        return;
    }
    let d = depth + 1;
    let part = |p: u8| pick(NAMES, p);
    match s {
        Stmt::Move {
            holding,
            from,
            to,
            via,
            minimize,
        } => {
            let mut line = match holding {
                None => "MOVE EMPTY".to_string(),
                Some(p) => format!("MOVE HOLDING {}", part(*p)),
            };
            if let Some(f) = from {
                line.push_str(&format!(" FROM {}", place(f)));
            }
            line.push_str(&format!(" TO {}", place(to)));
            let via: Vec<String> = via.iter().take(3).map(place).collect();
            if !via.is_empty() {
                line.push_str(&format!(" VIA {}", via.join(", ")));
            }
            match minimize {
                Some(true) => line.push_str(" MINIMIZE TIME"),
                Some(false) => line.push_str(" MINIMIZE ENERGY"),
                None => {}
            }
            out.push(line);
        }
        Stmt::Pickup(p, at) => out.push(format!("PICKUP {} AT {}", part(*p), place(at))),
        Stmt::Place(p, on) => out.push(format!("PLACE {} ON {}", part(*p), place(on))),
        Stmt::Wait(c, t) => out.push(match t {
            None => format!("WAIT FOR {}", cond(c, 0)),
            Some(t) => format!("WAIT FOR {} TIMEOUT {t}", cond(c, 0)),
        }),
        Stmt::Start(p) => out.push(format!("START {}", place(p))),
        Stmt::PickAndPlace(p, a, b) => out.push(format!(
            "PICK-AND-PLACE {} FROM {} TO {}",
            part(*p),
            place(a),
            place(b)
        )),
        Stmt::If(arms, otherwise) => {
            let mut arms = arms.iter().take(3);
            let Some((c, body)) = arms.next() else {
                return;
            };
            out.push(format!("IF {} THEN", cond(c, 0)));
            block(body, d, out);
            for (c, body) in arms {
                out.push(format!("ELSIF {} THEN", cond(c, 0)));
                block(body, d, out);
            }
            if let Some(body) = otherwise {
                out.push("ELSE".into());
                block(body, d, out);
            }
            out.push("END IF".into());
        }
        Stmt::Loop(body) => {
            out.push("LOOP".into());
            block(body, d, out);
            out.push("END LOOP".into());
        }
        Stmt::For(v, a, b, body) => {
            out.push(format!(
                "FOR {} = {} TO {}",
                pick(VARS, *v % 3),
                expr(a, 0),
                expr(b, 0)
            ));
            block(body, d, out);
            out.push("END FOR".into());
        }
        Stmt::Select(v, a, b, c, body, otherwise) => {
            out.push(format!(
                "SELECT {} IN {}..{} NEAREST WHERE {}",
                pick(VARS, *v % 3),
                expr(a, 0),
                expr(b, 0),
                cond(c, 0)
            ));
            block(body, d, out);
            if let Some(body) = otherwise {
                out.push("ELSE".into());
                block(body, d, out);
            }
            out.push("END SELECT".into());
        }
        Stmt::Call(m, args) => {
            let args: Vec<String> = args.iter().take(3).map(|a| expr(a, 0)).collect();
            out.push(format!("m{}({})", m % 3, args.join(", ")));
        }
        Stmt::Halt => out.push("HALT".into()),
    }
}

/// The program's text, and how many comments it holds.
fn text(p: &Program) -> (String, usize) {
    let mut lines = Vec::new();
    if p.named {
        lines.push("PROGRAM fuzzed".to_string());
    }
    for (i, (_, params, body)) in p.macros.iter().take(3).enumerate() {
        let params: Vec<&str> = params
            .iter()
            .take(3)
            .map(|v| pick(&VARS[..3], *v))
            .collect();
        let mut unique = params.clone();
        unique.dedup();
        if unique.len() != params.len() {
            continue;
        }
        lines.push(format!("MACRO m{i}({})", params.join(", ")));
        block(body, 1, &mut lines);
        lines.push("END MACRO".into());
    }
    block(&p.body, 0, &mut lines);
    let mut comments = 0;
    for &(at, own) in p.comments.iter().take(8) {
        if lines.is_empty() {
            break;
        }
        let i = at as usize % lines.len();
        if own {
            lines.insert(i, "# a comment".into());
        } else if lines[i].contains('#') {
            // After a comment, more text is the same comment.
            continue;
        } else {
            lines[i].push_str("  # after");
        }
        comments += 1;
    }
    (lines.join("\n") + "\n", comments)
}

fn tree(text: &str) -> ast::Program {
    let mut p = parse(FileId(0), text).program;
    ast::erase_spans(&mut p);
    p
}

fuzz_target!(|p: Program| {
    let (text, comments) = text(&p);
    let first = parse(FileId(0), &text);
    assert!(
        !first.has_errors(),
        "a printed program does not parse:\n{text}\n{:?}",
        first.diagnostics
    );
    let once = fmt::format(&first, &text).expect("no syntax errors");
    let second = parse(FileId(0), &once);
    assert!(
        !second.has_errors(),
        "formatted text does not parse:\n{once}"
    );
    assert_eq!(
        second.comments.len(),
        comments,
        "comments lost:\n{text}\n->\n{once}"
    );
    assert_eq!(
        tree(&once),
        tree(&text),
        "the program changed:\n{text}\n->\n{once}"
    );
    let twice = fmt::format(&second, &once).expect("no syntax errors");
    assert_eq!(once, twice, "not idempotent:\n{text}");
});
