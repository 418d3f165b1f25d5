//! The effector's state over every control path (E2001, E2002): a dataflow
//! analysis over the program's structured control flow that needs no cell.
//!
//! At each statement the analysis knows the set of states the effector may
//! be in, EMPTY or HOLDING a part, each with where it came from: the PICKUP
//! or PLACE that made it, and the branch of the IF, SELECT or loop through
//! which it reached the join. `MOVE EMPTY` and `PICKUP` need EMPTY, `MOVE
//! HOLDING p` and `PLACE p` need HOLDING p; when some path brings another
//! state, the diagnostic shows each state with its origin and branch
//! ("HOLDING `part` on the THEN branch", "EMPTY when no branch is taken").
//!
//! The analysis follows every path, possible or not: it cannot tell that a
//! condition on the devices excludes one. With a cell, verification decides
//! which paths a run can take (`torpl check` then keeps only what
//! verification confirms, with the analysis's explanation added).

use crate::diag::{Code, Diagnostic, FileId, Span};
use crate::syntax::ast::{CondKind, Macro, Program, Stmt, StmtKind};
use std::collections::{HashMap, HashSet};

/// What the effector holds.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Hand {
    Empty,
    Holding(String),
}

impl Hand {
    fn show(&self) -> String {
        match self {
            Hand::Empty => "EMPTY".to_string(),
            Hand::Holding(p) => format!("HOLDING `{p}`"),
        }
    }
}

/// One state the effector may be in at a point, and how it got there.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct Fact {
    hand: Hand,
    /// The statement that made it (None: the program's start).
    origin: Option<Span>,
    /// The last branch it came through: the IF/SELECT/loop and which branch.
    via: Option<(Span, &'static str)>,
    /// While a macro's summary is computed: the summary this fact entered
    /// the macro's body with, so that what comes out unchanged is known.
    entry: Option<u32>,
}

/// The states the effector may be in; empty when no path reaches the point.
#[derive(Clone, Debug, Default, PartialEq)]
struct Facts(Vec<Fact>);

impl Facts {
    fn start() -> Facts {
        Facts(vec![Fact {
            hand: Hand::Empty,
            origin: None,
            via: None,
            entry: None,
        }])
    }

    fn set(hand: Hand, origin: Span) -> Facts {
        Facts(vec![Fact {
            hand,
            origin: Some(origin),
            via: None,
            entry: None,
        }])
    }

    /// Adds `other`'s states not yet here, marked as arriving by `via`.
    fn join(&mut self, other: &Facts, via: Option<(Span, &'static str)>) {
        for f in &other.0 {
            if !self.0.iter().any(|g| g.hand == f.hand) {
                let mut f = f.clone();
                if via.is_some() {
                    f.via = via;
                }
                self.0.push(f);
            }
        }
    }

    /// Only the states for which `keep` holds.
    fn filter(&self, keep: impl Fn(&Hand) -> bool) -> Facts {
        Facts(self.0.iter().filter(|f| keep(&f.hand)).cloned().collect())
    }
}

/// What a macro's body does to one state of the effector at its entry:
/// the states after it. A state marked `passes` is the entry state itself,
/// come through unchanged (its origin is the caller's); `via` is the branch
/// inside the body it last came through, if any.
#[derive(Clone, Debug)]
struct Outcome {
    hand: Hand,
    passes: bool,
    origin: Option<Span>,
    via: Option<(Span, &'static str)>,
}

struct Analysis<'a> {
    file: FileId,
    macros: HashMap<&'a str, &'a Macro>,
    /// Macros being analysed (calls cannot recurse, E1010, but stay safe).
    active: Vec<&'a str>,
    /// Each macro's effect on each entry state, computed once: a macro that
    /// calls another twice, 40 levels deep, costs 40 summaries, not 2^40
    /// passes through the innermost body.
    summaries: HashMap<(&'a str, Hand), Vec<Outcome>>,
    next_summary: u32,
    found: Vec<Diagnostic>,
    reported: HashSet<(Code, Span)>,
}

/// The effector diagnostics of `program`.
pub fn check_effector(file: FileId, program: &Program) -> Vec<Diagnostic> {
    let mut a = Analysis {
        file,
        macros: program.macros.iter().map(|m| (&*m.name.text, m)).collect(),
        active: Vec::new(),
        summaries: HashMap::new(),
        next_summary: 0,
        found: Vec::new(),
        reported: HashSet::new(),
    };
    a.block(&program.body, Facts::start());
    a.found
}

impl<'a> Analysis<'a> {
    fn block(&mut self, body: &'a [Stmt], mut facts: Facts) -> Facts {
        for s in body {
            facts = self.stmt(s, facts);
        }
        facts
    }

    /// Requires the effector to be `want` at `s`; reports the other states.
    fn require(&mut self, s: &Stmt, facts: &Facts, want: &Hand, what: &str) {
        let wrong: Vec<&Fact> = facts.0.iter().filter(|f| f.hand != *want).collect();
        if wrong.is_empty() || !self.reported.insert((code_for(want), s.span)) {
            return;
        }
        let may = wrong
            .iter()
            .map(|f| f.hand.show().to_lowercase())
            .collect::<Vec<_>>()
            .join(" or ");
        let mut d = Diagnostic::new(
            code_for(want),
            self.file,
            s.span,
            format!(
                "{what} needs the robot {}, but it may be {may} here",
                want.show()
            ),
        );
        for f in &facts.0 {
            let state = f.hand.show();
            if let Some((span, branch)) = f.via {
                d = d.label(span, format!("{state} {branch}"));
            }
            match f.origin {
                Some(origin) if origin != s.span => {
                    let made = match f.hand {
                        Hand::Empty => "the robot is EMPTY after this".to_string(),
                        Hand::Holding(_) => format!("{state} after this"),
                    };
                    d = d.label(origin, made);
                }
                None if f.via.is_none() => {
                    d = d.note(format!("{state} from the start of the program"));
                }
                _ => {}
            }
        }
        self.found.push(d);
    }

    fn stmt(&mut self, s: &'a Stmt, facts: Facts) -> Facts {
        if facts.0.is_empty() {
            return facts;
        }
        match &s.kind {
            StmtKind::Move { holding: None, .. } => {
                self.require(s, &facts, &Hand::Empty, "MOVE EMPTY");
                facts
                    .filter(|h| *h == Hand::Empty)
                    .or_else(Hand::Empty, s.span)
            }
            StmtKind::Move {
                holding: Some(p), ..
            } => {
                let want = Hand::Holding(p.text.to_string());
                self.require(s, &facts, &want, "MOVE HOLDING");
                facts.filter(|h| *h == want).or_else(want.clone(), s.span)
            }
            StmtKind::Pickup { part, .. } => {
                self.require(s, &facts, &Hand::Empty, "PICKUP");
                Facts::set(Hand::Holding(part.text.to_string()), s.span)
            }
            StmtKind::Place { part, .. } => {
                let want = Hand::Holding(part.text.to_string());
                self.require(s, &facts, &want, "PLACE");
                Facts::set(Hand::Empty, s.span)
            }
            StmtKind::PickAndPlace { .. } => {
                self.require(s, &facts, &Hand::Empty, "PICK-AND-PLACE");
                Facts::set(Hand::Empty, s.span)
            }
            StmtKind::Wait { .. } | StmtKind::Start { .. } | StmtKind::Error => facts,
            StmtKind::Halt => Facts::default(),
            StmtKind::If { arms, otherwise } => {
                let mut out = Facts::default();
                let mut rest = facts;
                for (i, (cond, body)) in arms.iter().enumerate() {
                    let (taken, skipped) = refine(&cond.kind, &rest);
                    let branch = if i == 0 {
                        "on the THEN branch"
                    } else {
                        "on an ELSIF branch"
                    };
                    let after = self.block(body, taken);
                    out.join(&after, Some((cond.span, branch)));
                    rest = skipped;
                }
                // Labels point at a branch's condition, or its first statement.
                let last = arms.last().map_or(s.span, |(c, _)| c.span);
                match otherwise {
                    Some(body) => {
                        let at = body.first().map_or(last, |b| b.span);
                        let after = self.block(body, rest);
                        out.join(&after, Some((at, "on the ELSE branch")));
                    }
                    None => out.join(&rest, Some((last, "when no branch is taken"))),
                }
                out
            }
            StmtKind::Loop { body } => {
                // Passes until nothing new arrives at the loop's head; the loop
                // never ends, so nothing follows it.
                let mut head = facts;
                loop {
                    let after = self.block(body, head.clone());
                    let before = head.0.len();
                    let at = body.last().map_or(s.span, |b| b.span);
                    head.join(&after, Some((at, "after a pass of the LOOP")));
                    if head.0.len() == before {
                        break;
                    }
                }
                Facts::default()
            }
            StmtKind::For { body, .. } => {
                let mut head = facts;
                loop {
                    let after = self.block(body, head.clone());
                    let before = head.0.len();
                    let at = body.last().map_or(s.span, |b| b.span);
                    head.join(&after, Some((at, "after a pass of the FOR")));
                    if head.0.len() == before {
                        break;
                    }
                }
                head
            }
            StmtKind::Select {
                body, otherwise, ..
            } => {
                let mut out = self.block(body, facts.clone());
                for f in &mut out.0 {
                    f.via = f.via.or(Some((s.span, "after the SELECT's body")));
                }
                if let Some(other) = otherwise {
                    let after = self.block(other, facts);
                    out.join(&after, Some((s.span, "on the SELECT's ELSE branch")));
                }
                out
            }
            StmtKind::Call { name, .. } => {
                let Some(&m) = self.macros.get(&*name.text) else {
                    return facts;
                };
                if self.active.contains(&&*m.name.text) {
                    return facts;
                }
                let mut out = Facts::default();
                for f in &facts.0 {
                    let after = self.call(m, f);
                    out.join(&after, None);
                }
                out
            }
        }
    }

    /// The states after macro `m`'s body entered with `f`: its summary for
    /// `f`'s hand, computed the first time (with `f` itself, so that the
    /// body's diagnostics show where `f` came from) and applied to `f`.
    fn call(&mut self, m: &'a Macro, f: &Fact) -> Facts {
        let key = (&*m.name.text, f.hand.clone());
        if !self.summaries.contains_key(&key) {
            let id = self.next_summary;
            self.next_summary += 1;
            let mut entry = f.clone();
            entry.entry = Some(id);
            self.active.push(&*m.name.text);
            let after = self.block(&m.body, Facts(vec![entry]));
            self.active.pop();
            let outcomes = after
                .0
                .into_iter()
                .map(|r| {
                    let passes = r.entry == Some(id);
                    Outcome {
                        via: if passes && r.via == f.via {
                            None
                        } else {
                            r.via
                        },
                        hand: r.hand,
                        passes,
                        origin: r.origin,
                    }
                })
                .collect();
            self.summaries.insert(key.clone(), outcomes);
        }
        let outcomes = &self.summaries[&key];
        Facts(
            outcomes
                .iter()
                .map(|o| {
                    if o.passes {
                        let mut g = f.clone();
                        g.via = o.via.or(f.via);
                        g
                    } else {
                        Fact {
                            hand: o.hand.clone(),
                            origin: o.origin,
                            via: o.via,
                            entry: None,
                        }
                    }
                })
                .collect(),
        )
    }
}

impl Facts {
    /// After a statement that requires `hand`: the states that had it, or,
    /// if none did, `hand` itself (reported already), so that one mistake is
    /// reported once.
    fn or_else(self, hand: Hand, at: Span) -> Facts {
        if self.0.is_empty() {
            Facts::set(hand, at)
        } else {
            self
        }
    }
}

fn code_for(want: &Hand) -> Code {
    match want {
        Hand::Empty => Code::E2001,
        Hand::Holding(_) => Code::E2002,
    }
}

/// The states with which a branch guarded by `cond` is taken, and those with
/// which it is skipped: only `HOLDING` and `EMPTY` (and their negations) tell.
fn refine(cond: &CondKind, facts: &Facts) -> (Facts, Facts) {
    let holding = |h: &Hand| matches!(h, Hand::Holding(_));
    match cond {
        CondKind::Holding => (facts.filter(holding), facts.filter(|h| !holding(h))),
        CondKind::Empty => (facts.filter(|h| !holding(h)), facts.filter(holding)),
        CondKind::Not(c) | CondKind::Paren(c) => {
            let (taken, skipped) = refine(&c.kind, facts);
            if matches!(cond, CondKind::Not(_)) {
                (skipped, taken)
            } else {
                (taken, skipped)
            }
        }
        _ => (facts.clone(), facts.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn codes(text: &str) -> Vec<(Code, String)> {
        let parsed = crate::syntax::parse(FileId(0), text);
        assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
        check_effector(FileId(0), &parsed.program)
            .into_iter()
            .map(|d| (d.code, d.message))
            .collect()
    }

    #[test]
    fn a_pickup_on_one_branch_only_makes_the_join_ambiguous() {
        let found = codes(
            "IF A EQ READY THEN\n  MOVE EMPTY TO A\n  PICKUP part AT A\nEND IF\nMOVE EMPTY TO B\n",
        );
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].0, Code::E2001);
        assert!(
            found[0].1.contains("may be holding `part`"),
            "{}",
            found[0].1
        );
    }

    #[test]
    fn the_papers_loop_is_consistent_on_every_path() {
        let text = "MOVE EMPTY TO M[0]\nLOOP\n  FOR i = 0 TO N\n    IF M[i] EQ READY AND M[i+1] EQ FREE THEN\n      MOVE EMPTY TO M[i]\n      PICKUP part AT M[i]\n      MOVE HOLDING part TO M[i+1]\n      PLACE part ON M[i+1]\n      START M[i+1]\n    END IF\n  END FOR\nEND LOOP\n";
        assert!(codes(text).is_empty());
    }

    #[test]
    fn a_loop_that_forgets_to_place_holds_on_its_second_pass() {
        let found = codes(
            "LOOP\n  MOVE EMPTY TO I\n  PICKUP part AT I\n  MOVE HOLDING part TO A\nEND LOOP\n",
        );
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].0, Code::E2001);
    }

    #[test]
    fn holding_and_empty_conditions_refine_the_state() {
        let text = "IF A EQ READY THEN\n  PICKUP part AT A\nEND IF\nIF HOLDING THEN\n  PLACE part ON B\nEND IF\nMOVE EMPTY TO I\n";
        assert!(codes(text).is_empty());
    }

    #[test]
    fn a_macro_is_summarised_once_per_entry_state_however_deep_the_calls() {
        // m_k calls m_{k-1} twice, 40 levels deep: inlining would walk the
        // innermost body 2^40 times.
        let mut text =
            String::from("MACRO m0()\n  PICKUP part AT I\n  PLACE part ON A\nEND MACRO\n");
        for k in 1..=40 {
            text.push_str(&format!(
                "MACRO m{k}()\n  m{}()\n  m{}()\nEND MACRO\n",
                k - 1,
                k - 1
            ));
        }
        text.push_str("m40()\nPLACE part ON B\n");
        let found = codes(&text);
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].0, Code::E2002);
    }

    #[test]
    fn a_summary_keeps_the_callers_origin_for_a_state_that_passes_through() {
        // `noop` leaves the hand as it is. Its summary for HOLDING `part` is
        // made at the first call; at the second, the E2001 must point at the
        // PICKUP before that call, not at the first caller's.
        let text = "MACRO noop()\n  START A\nEND MACRO\nPICKUP part AT I\nnoop()\nPLACE part ON A\nPICKUP part AT A\nnoop()\nMOVE EMPTY TO B\n";
        let parsed = crate::syntax::parse(FileId(0), text);
        let found = check_effector(FileId(0), &parsed.program);
        assert_eq!(found.len(), 1, "{found:?}");
        let second = text.find("PICKUP part AT A").expect("in the text") as u32;
        let starts: Vec<u32> = found[0].labels.iter().map(|l| l.loc.span.start).collect();
        assert_eq!(starts, [second]);
    }

    #[test]
    fn placing_another_part_is_reported() {
        let found = codes("PICKUP part AT I\nPLACE blank ON A\n");
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].0, Code::E2002);
    }
}
