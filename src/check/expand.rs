//! Macro-like expansion of `PICK-AND-PLACE p FROM a TO b` into the four
//! statements it stands for (TORPL.md section 2): MOVE EMPTY TO a; PICKUP p AT
//! a; MOVE HOLDING p TO b; PLACE p ON b. Every statement of the expansion has
//! the span of the call, so that a diagnostic inside it points at the call.

use crate::syntax::ast::{Place, Stmt, StmtKind};

/// The statements `stmt` stands for: itself, or the four of a PICK-AND-PLACE.
pub fn expand_pick_and_place(stmt: &Stmt) -> Vec<Stmt> {
    let StmtKind::PickAndPlace { part, from, to } = &stmt.kind else {
        return vec![stmt.clone()];
    };
    let at = |kind| Stmt {
        kind,
        span: stmt.span,
    };
    let place = |p: &Place| p.clone();
    vec![
        at(StmtKind::Move {
            holding: None,
            from: None,
            to: place(from),
            via: Vec::new(),
            minimize: None,
        }),
        at(StmtKind::Pickup {
            part: part.clone(),
            at: place(from),
        }),
        at(StmtKind::Move {
            holding: Some(part.clone()),
            from: None,
            to: place(to),
            via: Vec::new(),
            minimize: None,
        }),
        at(StmtKind::Place {
            part: part.clone(),
            on: place(to),
        }),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diag::FileId;
    use crate::syntax::fmt::simple_stmt_text;
    use crate::syntax::parse;

    #[test]
    fn pick_and_place_is_the_papers_four_statements_at_the_call() {
        let text = "PICK-AND-PLACE part FROM M[i] TO \"B\"\n";
        let parsed = parse(FileId(0), text);
        let call = &parsed.program.body[0];
        let expanded = expand_pick_and_place(call);
        let lines: Vec<String> = expanded.iter().map(|s| simple_stmt_text(&s.kind)).collect();
        assert_eq!(
            lines,
            [
                "MOVE EMPTY TO M[i]",
                "PICKUP part AT M[i]",
                "MOVE HOLDING part TO \"B\"",
                "PLACE part ON \"B\""
            ]
        );
        assert!(expanded.iter().all(|s| s.span == call.span));
    }

    #[test]
    fn other_statements_stand_for_themselves() {
        let parsed = parse(FileId(0), "HALT\n");
        assert_eq!(
            expand_pick_and_place(&parsed.program.body[0]),
            parsed.program.body
        );
    }
}
