//! `textDocument/completion`: what can be written at the cursor, from the
//! words before it in its statement (the statement may not parse yet).
//!
//! | after | offers |
//! |---|---|
//! | the start of a statement, `THEN`, `ELSE`, `LOOP` | statement keywords, block snippets, macros (with their parameters as a snippet) |
//! | `TO`, `FROM`, `AT`, `ON`, `VIA`, a `VIA` list's `,` | the cell's devices and positions, and `M[` |
//! | `START` | the cell's devices and `M[` |
//! | `MOVE` | `EMPTY`, `HOLDING` |
//! | `HOLDING`, `PICKUP`, `PLACE`, `PICK-AND-PLACE` | the cell's parts |
//! | `EQ`, `NE` | the states, also by the paper's quoted names |
//! | `IF`, `ELSIF`, `WHERE`, `WAIT FOR`, `AND`, `OR`, `NOT`, `(` in a condition | devices, `M[`, `HOLDING`, `EMPTY`, `NOT` |
//! | a device in a condition | `EQ`, `NE` |
//! | inside `M[...]` or a call's `(...)` | the variables in scope, `N`, `F` |
//! | `END` | the block words |
//!
//! Each device comes with its kind, tooling time and position, each position
//! with its coordinates, each part with its mass: the hover's text.

use super::scope;
use super::{Answer, Snapshot, hover};
use crate::cell::Cell;
use crate::syntax::lexer::{self, Token};
use gen_lsp_types::CompletionParams;
use serde_json::{Value, json};

/// The protocol's CompletionItemKind values used here.
mod kind {
    pub const FUNCTION: u32 = 3;
    pub const VARIABLE: u32 = 6;
    pub const CLASS: u32 = 7;
    pub const PROPERTY: u32 = 10;
    pub const VALUE: u32 = 12;
    pub const KEYWORD: u32 = 14;
    pub const SNIPPET: u32 = 15;
    pub const ENUM_MEMBER: u32 = 20;
    pub const CONSTANT: u32 = 21;
}

/// The statement keywords, and the block snippets beside them.
const STATEMENTS: &[&str] = &[
    "MOVE",
    "PICKUP",
    "PLACE",
    "PICK-AND-PLACE",
    "WAIT FOR",
    "START",
    "IF",
    "LOOP",
    "FOR",
    "SELECT",
    "HALT",
    "ELSIF",
    "ELSE",
    "END",
];
const TOP_LEVEL: &[&str] = &["PROGRAM", "CELL", "MACRO"];
const SNIPPETS: &[(&str, &str)] = &[
    ("IF ... END IF", "IF ${1:M[i] EQ READY} THEN\n\t$0\nEND IF"),
    ("LOOP ... END LOOP", "LOOP\n\t$0\nEND LOOP"),
    (
        "FOR ... END FOR",
        "FOR ${1:i} = ${2:0} TO ${3:N}\n\t$0\nEND FOR",
    ),
    (
        "SELECT ... END SELECT",
        "SELECT ${1:i} IN ${2:1}..${3:N} NEAREST WHERE ${4:M[i] EQ READY}\n\t$0\nEND SELECT",
    ),
    (
        "MACRO ... END MACRO",
        "MACRO ${1:name}(${2:k})\n\t$0\nEND MACRO",
    ),
];

/// What the cursor's context asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wants {
    Statement,
    Places,
    Devices,
    MoveKind,
    Parts,
    States,
    Condition,
    Comparison,
    Variables,
    EndWord,
    Words(&'static [&'static str]),
    Nothing,
}

pub(super) fn completion(s: &Snapshot, params: CompletionParams) -> Answer<Value> {
    let at = params.text_document_position_params;
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    let text = s.text();
    let offset = analysis.index.offset(text, at.position);
    let wants = context(text, offset);
    let cell = program.cell().map(|(c, ..)| c);
    let snippets = s.client.snippets;
    let mut items = Vec::new();
    let keyword = |word: &str| {
        let doc = lexer::keyword(word.split(' ').next().unwrap_or(word))
            .and_then(hover::keyword)
            .unwrap_or("");
        json!({ "label": word, "kind": kind::KEYWORD, "documentation": markdown(doc) })
    };
    match wants {
        Wants::Statement => {
            items.extend(STATEMENTS.iter().map(|w| keyword(w)));
            let top = offset <= first_statement(program);
            if top {
                items.extend(TOP_LEVEL.iter().map(|w| keyword(w)));
            }
            if snippets {
                for (label, body) in SNIPPETS {
                    if !top && label.starts_with("MACRO") {
                        continue;
                    }
                    items.push(json!({
                        "label": label, "kind": kind::SNIPPET,
                        "insertText": body, "insertTextFormat": 2,
                        "filterText": label.split(' ').next().unwrap_or(label),
                    }));
                }
            }
            for m in &program.parse.program.macros {
                let params: Vec<&str> = m.params.iter().map(|p| p.text.as_str()).collect();
                let insert = if snippets {
                    let args: Vec<String> = params
                        .iter()
                        .enumerate()
                        .map(|(i, p)| format!("${{{}:{p}}}", i + 1))
                        .collect();
                    format!("{}({})", m.name.text, args.join(", "))
                } else {
                    format!("{}(", m.name.text)
                };
                items.push(json!({
                    "label": m.name.text.as_str(),
                    "kind": kind::FUNCTION,
                    "detail": format!("{}({})", m.name.text, params.join(", ")),
                    "documentation": markdown(&format!("a macro of {} statement(s)", m.body.len())),
                    "insertText": insert,
                    "insertTextFormat": if snippets { 2 } else { 1 },
                }));
            }
        }
        Wants::Places | Wants::Devices | Wants::Condition => {
            if let Some(cell) = cell {
                places(
                    cell,
                    wants != Wants::Devices && wants != Wants::Condition,
                    &mut items,
                );
            }
            items.push(index_item(snippets));
            if wants == Wants::Condition {
                items.extend(["HOLDING", "EMPTY", "NOT"].iter().map(|w| keyword(w)));
            }
        }
        Wants::MoveKind => items.extend(["EMPTY", "HOLDING"].iter().map(|w| keyword(w))),
        Wants::Parts => {
            if let Some(cell) = cell {
                for p in &cell.parts {
                    items.push(json!({
                        "label": p.name, "kind": kind::VALUE,
                        "insertText": written(&p.name),
                        "detail": "part",
                        "documentation": markdown(&format!("**{}**: a part of the cell, {} kg", p.name, p.mass)),
                    }));
                }
            }
        }
        Wants::States => {
            use crate::syntax::ast::DeviceState as D;
            for st in [D::Free, D::Ready, D::Working] {
                let doc = lexer::keyword(st.keyword())
                    .and_then(hover::keyword)
                    .unwrap_or("");
                items.push(json!({ "label": st.keyword(), "kind": kind::ENUM_MEMBER, "documentation": markdown(doc) }));
                let quoted = format!("\"{}\"", st.paper_name());
                items.push(json!({
                    "label": quoted, "kind": kind::ENUM_MEMBER,
                    "detail": format!("the paper's name of {}", st.keyword()),
                    "documentation": markdown(doc),
                }));
            }
        }
        Wants::Comparison => items.extend(["EQ", "NE"].iter().map(|w| keyword(w))),
        Wants::Variables => {
            let scopes = scope::resolve(&program.parse.program);
            for b in scopes.visible_at(offset) {
                items.push(json!({ "label": b.name.as_str(), "kind": kind::VARIABLE,
                    "detail": if b.kind == scope::Kind::Parameter { "macro parameter" } else { "variable" } }));
            }
            items.push(
                json!({ "label": "N", "kind": kind::CONSTANT, "detail": "the number of machines" }),
            );
            items.push(
                json!({ "label": "F", "kind": kind::CONSTANT, "detail": "N + 1: the output" }),
            );
        }
        Wants::EndWord => items.extend(
            ["IF", "LOOP", "FOR", "SELECT", "MACRO", "PROGRAM"]
                .iter()
                .map(|w| keyword(w)),
        ),
        Wants::Words(words) => items.extend(words.iter().map(|w| keyword(w))),
        Wants::Nothing => {}
    }
    Ok(json!({ "isIncomplete": false, "items": items }))
}

fn markdown(text: &str) -> Value {
    json!({ "kind": "markdown", "value": text })
}

/// `M[i]`, as a snippet where the client takes them.
fn index_item(snippets: bool) -> Value {
    if snippets {
        json!({ "label": "M[", "kind": kind::SNIPPET, "insertText": "M[${1:i}]", "insertTextFormat": 2,
                "documentation": markdown("`M[expr]`: the device of index expr (0 the feeder, F the output)") })
    } else {
        json!({ "label": "M[", "kind": kind::KEYWORD, "insertText": "M[",
                "documentation": markdown("`M[expr]`: the device of index expr (0 the feeder, F the output)") })
    }
}

/// The cell's devices, and with `positions` its extra positions.
fn places(cell: &Cell, positions: bool, items: &mut Vec<Value>) {
    for (i, d) in cell.devices.iter().enumerate() {
        items.push(json!({
            "label": d.name, "kind": kind::CLASS,
            "insertText": written(&d.name),
            "detail": format!("{} M[{i}]", d.kind.as_str()),
            "documentation": markdown(&hover::device(cell, i).unwrap_or_default()),
            "sortText": format!("0{i:04}"),
        }));
    }
    if positions {
        for (i, p) in cell.positions.iter().enumerate() {
            items.push(json!({
                "label": p.name, "kind": kind::PROPERTY,
                "insertText": written(&p.name),
                "detail": "position",
                "documentation": markdown(&hover::position(cell, i).unwrap_or_default()),
                "sortText": format!("1{i:04}"),
            }));
        }
    }
}

/// A name as a program writes it: bare if it can be, else quoted.
pub fn written(name: &str) -> String {
    let bare = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && lexer::keyword(name).is_none();
    if bare {
        name.to_string()
    } else {
        format!("\"{name}\"")
    }
}

/// Where the program's statements start (before it, PROGRAM, CELL and MACRO
/// can be written too).
fn first_statement(program: &super::analysis::ProgramAnalysis) -> usize {
    program
        .parse
        .program
        .body
        .first()
        .map_or(usize::MAX, |s| s.span.start as usize)
}

/// What the words of the statement before `offset` ask for.
fn context(text: &str, offset: usize) -> Wants {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let line_start = text[..offset].rfind(['\n', '\r']).map_or(0, |i| i + 1);
    let line = &text[line_start..offset];
    // A comment or an unclosed string: nothing to complete.
    let mut ignored = Vec::new();
    let tokens = lexer::lex(crate::diag::FileId(0), line, &mut ignored);
    if tokens
        .iter()
        .any(|(t, _)| matches!(t, Token::Comment(_) | Token::UnterminatedStr(_)))
    {
        return Wants::Nothing;
    }
    // The word being typed is not context.
    let mut tokens: Vec<Token<'_>> = tokens.into_iter().map(|(t, _)| t).collect();
    let typing = line
        .chars()
        .last()
        .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if typing {
        tokens.pop();
    }
    // The current statement: after the last `;`.
    if let Some(i) = tokens.iter().rposition(|t| *t == Token::Semi) {
        tokens.drain(..=i);
    }
    wants(&tokens)
}

fn wants(tokens: &[Token<'_>]) -> Wants {
    use Token as T;
    // Inside an unclosed `[` or `(`: an index or call argument.
    let mut depth = 0i32;
    for t in tokens.iter().rev() {
        match t {
            T::RBracket | T::RParen => depth += 1,
            T::LBracket if depth == 0 => return Wants::Variables,
            T::LParen if depth == 0 => {
                return if in_condition(tokens) {
                    Wants::Condition
                } else {
                    Wants::Variables
                };
            }
            T::LBracket | T::LParen => depth -= 1,
            _ => {}
        }
    }
    let Some(last) = tokens.last() else {
        return Wants::Statement;
    };
    let first = tokens.first().copied();
    match last {
        T::Then | T::Else | T::Loop => Wants::Statement,
        T::To if first == Some(T::For) => Wants::Variables,
        T::Assign | T::In | T::DotDot | T::Plus | T::Minus | T::Star => Wants::Variables,
        T::To | T::From | T::At | T::On | T::Via => Wants::Places,
        T::Comma if tokens.contains(&T::Via) => Wants::Places,
        T::Start => Wants::Devices,
        T::Move => Wants::MoveKind,
        T::Holding if first == Some(T::Move) && tokens.len() == 2 => Wants::Parts,
        T::Pickup | T::Place | T::PickAndPlace => Wants::Parts,
        T::Eq | T::Ne => Wants::States,
        T::If | T::Elsif | T::Where | T::And | T::Or | T::Not => Wants::Condition,
        T::For if first == Some(T::Wait) => Wants::Condition,
        T::Wait => Wants::Words(&["FOR"]),
        T::Minimize => Wants::Words(&["TIME", "ENERGY"]),
        T::End => Wants::EndWord,
        T::Nearest => Wants::Words(&["WHERE"]),
        T::Ident(_) | T::Str(_) | T::RBracket if in_condition(tokens) => Wants::Comparison,
        T::Ident(_) | T::Str(_) | T::RBracket | T::Empty => after_operand(tokens),
        T::Free | T::Ready | T::Working => {
            if first == Some(T::If) || first == Some(T::Elsif) {
                Wants::Words(&["AND", "OR", "THEN"])
            } else {
                Wants::Words(&["AND", "OR"])
            }
        }
        _ => Wants::Nothing,
    }
}

/// Whether the last word is in a condition still open (after IF, ELSIF,
/// WHERE or WAIT FOR, and no comparison after it yet).
fn in_condition(tokens: &[Token<'_>]) -> bool {
    use Token as T;
    let Some(start) = tokens
        .iter()
        .rposition(|t| matches!(t, T::If | T::Elsif | T::Where | T::And | T::Or | T::Not))
        .or_else(|| {
            (tokens.first() == Some(&T::Wait) && tokens.get(1) == Some(&T::For)).then_some(1)
        })
    else {
        return false;
    };
    !tokens[start..]
        .iter()
        .any(|t| matches!(t, T::Eq | T::Ne | T::Then))
}

/// The words that can follow a complete operand (a name, `M[...]`).
fn after_operand(tokens: &[Token<'_>]) -> Wants {
    use Token as T;
    let has = |t: Token<'_>| tokens.contains(&t);
    match tokens.first() {
        Some(T::Move) if has(T::To) => Wants::Words(&["VIA", "MINIMIZE"]),
        Some(T::Move) if has(T::From) => Wants::Words(&["TO"]),
        Some(T::Move) => Wants::Words(&["FROM", "TO"]),
        Some(T::Pickup) if !has(T::At) => Wants::Words(&["AT"]),
        Some(T::Place) if !has(T::On) => Wants::Words(&["ON"]),
        Some(T::PickAndPlace) if has(T::From) && !has(T::To) => Wants::Words(&["TO"]),
        Some(T::PickAndPlace) if !has(T::From) => Wants::Words(&["FROM"]),
        Some(T::For) if !has(T::Assign) => Wants::Words(&["="]),
        Some(T::For) if !has(T::To) => Wants::Words(&["TO"]),
        Some(T::Select) if !has(T::In) => Wants::Words(&["IN"]),
        Some(T::Select) if has(T::DotDot) && !has(T::Nearest) => Wants::Words(&["NEAREST"]),
        _ => Wants::Nothing,
    }
}

#[cfg(test)]
mod tests {
    use super::{Wants, context};

    fn at_end(text: &str) -> Wants {
        context(text, text.len())
    }

    #[test]
    fn contexts_of_the_words_before_the_cursor() {
        assert_eq!(at_end(""), Wants::Statement);
        assert_eq!(at_end("  MO"), Wants::Statement);
        assert_eq!(at_end("MOVE EMPTY TO "), Wants::Places);
        assert_eq!(at_end("MOVE EMPTY TO par"), Wants::Places);
        assert_eq!(at_end("MOVE "), Wants::MoveKind);
        assert_eq!(at_end("MOVE HOLDING "), Wants::Parts);
        assert_eq!(at_end("PICKUP "), Wants::Parts);
        assert_eq!(at_end("START "), Wants::Devices);
        assert_eq!(at_end("IF M[i] EQ "), Wants::States);
        assert_eq!(at_end("IF "), Wants::Condition);
        assert_eq!(at_end("IF A "), Wants::Comparison);
        assert_eq!(at_end("IF M[i] "), Wants::Comparison);
        assert_eq!(at_end("WAIT FOR "), Wants::Condition);
        assert_eq!(at_end("MOVE EMPTY TO M["), Wants::Variables);
        assert_eq!(at_end("MOVE EMPTY TO M[i+"), Wants::Variables);
        assert_eq!(at_end("IF (M[1] EQ READY) AND ("), Wants::Condition);
        assert_eq!(at_end("END "), Wants::EndWord);
        assert_eq!(at_end("MOVE EMPTY "), Wants::Words(&["FROM", "TO"]));
        assert_eq!(at_end("PICKUP part "), Wants::Words(&["AT"]));
        assert_eq!(at_end("MOVE EMPTY TO A VIA B, "), Wants::Places);
        assert_eq!(at_end("MOVE EMPTY TO A; "), Wants::Statement);
        assert_eq!(at_end("MOVE # TO "), Wants::Nothing);
        assert_eq!(at_end("MOVE EMPTY TO A\nMOVE EMPTY FROM "), Wants::Places);
    }
}
