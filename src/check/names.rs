//! Name resolution and index bounds (E1xxx): every device, position, part,
//! macro and variable a program names must exist, every call must match its
//! macro's arity, and every `M[expr]` must stay inside the line.
//!
//! Index bounds are exact, never a guess: the checker enumerates the values that
//! the `FOR`, `SELECT` and macro variables in scope take together (up to
//! [`MAX_ASSIGNMENTS`] combinations, past which it stays silent), so `M[j-i]`
//! inside `FOR j = i TO N` is judged by the values `j - i` really takes.

use super::LineNames;
use crate::diag::{Code, Diagnostic, FileId, Span, did_you_mean};
use crate::syntax::ast::*;
use std::collections::{HashMap, HashSet};

/// How many joint values of the variables in scope are enumerated.
pub const MAX_ASSIGNMENTS: usize = 10_000;
/// How many macro expansions the bounds check follows in one program.
pub const MAX_EXPANSIONS: usize = 10_000;

/// The variables in scope and the values they can take together.
#[derive(Clone, Debug)]
struct Scope<'a> {
    vars: Vec<&'a str>,
    /// Each row gives one value per variable; `None` when unknown or too many.
    rows: Option<Rows>,
}

/// Rows of `width` values, one after the other in one vector: a FOR binds
/// its variable for every row of the scope around it, and a vector per row
/// would be an allocation per row and per block.
#[derive(Clone, Debug)]
struct Rows {
    width: usize,
    count: usize,
    values: Vec<i64>,
}

impl Rows {
    /// One row of no values: the scope of no variables.
    fn one_empty() -> Rows {
        Rows {
            width: 0,
            count: 1,
            values: Vec::new(),
        }
    }

    fn iter(&self) -> impl Iterator<Item = &[i64]> {
        (0..self.count).map(|k| &self.values[k * self.width..(k + 1) * self.width])
    }
}

impl<'a> Scope<'a> {
    fn empty() -> Scope<'a> {
        Scope {
            vars: Vec::new(),
            rows: Some(Rows::one_empty()),
        }
    }

    fn has(&self, name: &str) -> bool {
        self.vars.contains(&name)
    }
}

/// A device index: an `M[expr]`, or a variable in scope used as a position.
#[derive(Clone, Copy)]
enum Index<'e> {
    Expr(&'e Expr),
    Var(&'e str),
}

struct Checker<'a> {
    file: FileId,
    names: Option<&'a LineNames>,
    macros: HashMap<&'a str, &'a Macro>,
    recursive: HashSet<&'a str>,
    diags: Vec<Diagnostic>,
    reported: HashSet<(Code, Span)>,
    expansions: usize,
}

/// Checks names, arity and index bounds of `program`; `names` is the cell's line,
/// without which device, position and part names and the upper bounds of
/// indices cannot be checked.
pub fn check_names(file: FileId, program: &Program, names: Option<&LineNames>) -> Vec<Diagnostic> {
    let mut c = Checker {
        file,
        names,
        macros: HashMap::new(),
        recursive: HashSet::new(),
        diags: Vec::new(),
        reported: HashSet::new(),
        expansions: 0,
    };
    for m in &program.macros {
        if let Some(first) = c.macros.get(m.name.text.as_str()) {
            let first_span = first.name.span;
            c.push(
                Diagnostic::new(
                    Code::E1008,
                    file,
                    m.name.span,
                    format!("macro `{}` is defined twice", m.name.text),
                )
                .label(first_span, "first defined here"),
            );
            continue;
        }
        c.macros.insert(&m.name.text, m);
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for p in &m.params {
            if let Some(&first) = seen.get(p.text.as_str()) {
                c.push(
                    Diagnostic::new(
                        Code::E1009,
                        file,
                        p.span,
                        format!("parameter `{}` is listed twice", p.text),
                    )
                    .label(first, "first listed here"),
                );
            }
            seen.insert(&p.text, p.span);
        }
    }
    c.find_recursion(program);
    for m in &program.macros {
        let scope = Scope {
            vars: m.params.iter().map(|p| p.text.as_str()).collect(),
            rows: None,
        };
        c.block(&m.body, &scope, true, None);
    }
    c.block(&program.body, &Scope::empty(), true, None);
    c.diags
}

impl<'a> Checker<'a> {
    fn push(&mut self, d: Diagnostic) {
        if self.reported.insert((d.code, d.loc.span)) {
            self.diags.push(d);
        }
    }

    fn constant(&self, name: &str) -> Option<Option<i64>> {
        let n = self.names.map(|l| l.devices.len() as i64 - 2);
        match name {
            "N" => Some(n),
            "F" => Some(n.map(|n| n + 1)),
            _ => None,
        }
    }

    /// Marks every macro that can reach itself through calls (E1010): the
    /// macros of a strongly connected component of the call graph with more
    /// than one macro, or with a call to itself. Tarjan's algorithm, without
    /// recursion (a chain of 10,000 macros must not overflow the stack):
    /// linear in macros and calls.
    fn find_recursion(&mut self, program: &'a Program) {
        // A call means the first definition of its name, as in the
        // expansion ([`Self::call`]; a second one is E1008): a cycle through
        // it must be found here, or the expansion would recurse 10,000 deep.
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, m) in program.macros.iter().enumerate() {
            index.entry(m.name.text.as_str()).or_insert(i);
        }
        let graph: Vec<Vec<usize>> = program
            .macros
            .iter()
            .map(|m| {
                let mut out = Vec::new();
                walk(&m.body, &mut |s| {
                    if let StmtKind::Call { name, .. } = &s.kind
                        && let Some(&j) = index.get(name.text.as_str())
                    {
                        out.push(j);
                    }
                });
                out
            })
            .collect();
        let cyclic = on_a_cycle(&graph);
        for (i, m) in program.macros.iter().enumerate() {
            if cyclic[i] {
                let start = m.name.text.as_str();
                self.recursive.insert(start);
                self.push(
                    Diagnostic::new(
                        Code::E1010,
                        self.file,
                        m.name.span,
                        format!("macro `{start}` calls itself"),
                    )
                    .note("macros are expanded in place, so this one would never finish expanding"),
                );
            }
        }
    }

    /// `report` says whether names are reported (false while re-walking a macro
    /// body at a call, for bounds only); `call` is the call being expanded.
    fn block(&mut self, body: &'a [Stmt], scope: &Scope<'a>, report: bool, call: Option<Span>) {
        for s in body {
            self.stmt(s, scope, report, call);
        }
    }

    fn stmt(&mut self, s: &'a Stmt, scope: &Scope<'a>, report: bool, call: Option<Span>) {
        match &s.kind {
            StmtKind::Move {
                holding,
                from,
                to,
                via,
                ..
            } => {
                if let Some(part) = holding {
                    self.part(part, report);
                }
                for p in from
                    .as_deref()
                    .into_iter()
                    .chain(std::iter::once(to))
                    .chain(via)
                {
                    self.place(p, scope, report, call, false);
                }
            }
            StmtKind::Pickup { part, at: p } | StmtKind::Place { part, on: p } => {
                self.part(part, report);
                self.place(p, scope, report, call, false);
            }
            StmtKind::PickAndPlace { part, from, to } => {
                self.part(part, report);
                self.place(from, scope, report, call, false);
                self.place(to, scope, report, call, false);
            }
            StmtKind::Wait { cond, .. } => self.cond(cond, scope, report, call),
            StmtKind::Start { device } => self.place(device, scope, report, call, true),
            StmtKind::If { arms, otherwise } => {
                for (cond, body) in arms {
                    self.cond(cond, scope, report, call);
                    self.block(body, scope, report, call);
                }
                if let Some(body) = otherwise {
                    self.block(body, scope, report, call);
                }
            }
            StmtKind::Loop { body } => self.block(body, scope, report, call),
            StmtKind::For {
                var,
                from,
                to,
                body,
            } => {
                self.expr(from, scope, report);
                self.expr(to, scope, report);
                let inner = self.bind(scope, var, from, to);
                self.block(body, &inner, report, call);
            }
            StmtKind::Select {
                var,
                from,
                to,
                cond,
                body,
                otherwise,
            } => {
                self.expr(from, scope, report);
                self.expr(to, scope, report);
                let inner = self.bind(scope, var, from, to);
                self.cond(cond, &inner, report, call);
                self.block(body, &inner, report, call);
                if let Some(body) = otherwise {
                    self.block(body, scope, report, call);
                }
            }
            StmtKind::Call { name, args } => self.call(s.span, name, args, scope, report),
            StmtKind::Halt | StmtKind::Error => {}
        }
    }

    /// The scope inside `FOR var = from TO to` (or a SELECT over `from..to`).
    fn bind(&self, scope: &Scope<'a>, var: &'a Name, from: &Expr, to: &Expr) -> Scope<'a> {
        let mut vars = Vec::with_capacity(scope.vars.len() + 1);
        vars.extend_from_slice(&scope.vars);
        vars.push(var.text.as_str());
        let rows = scope.rows.as_ref().and_then(|rows| {
            let mut out = Rows {
                width: rows.width + 1,
                count: 0,
                values: Vec::new(),
            };
            for row in rows.iter() {
                let (a, b) = (
                    self.eval(from, &scope.vars, row)?,
                    self.eval(to, &scope.vars, row)?,
                );
                let count = if b >= a {
                    (b - a).checked_add(1)? as usize
                } else {
                    0
                };
                if out.count + count > MAX_ASSIGNMENTS {
                    return None;
                }
                out.values.reserve(count * out.width);
                for v in a..=b {
                    out.values.extend_from_slice(row);
                    out.values.push(v);
                }
                out.count += count;
            }
            Some(out)
        });
        Scope { vars, rows }
    }

    fn eval(&self, e: &Expr, vars: &[&str], row: &[i64]) -> Option<i64> {
        e.eval(&|name| self.eval_var(name, vars, row))
    }

    fn eval_var(&self, name: &str, vars: &[&str], row: &[i64]) -> Option<i64> {
        match vars.iter().rposition(|v| *v == name) {
            Some(i) => row.get(i).copied(),
            None => self.constant(name).flatten(),
        }
    }

    /// Reports unknown variables in `e`.
    fn expr(&mut self, e: &Expr, scope: &Scope, report: bool) {
        if !report {
            return;
        }
        match &e.kind {
            ExprKind::Var(name) => {
                if !scope.has(name) && self.constant(name).is_none() {
                    let mut d = Diagnostic::new(
                        Code::E1007,
                        self.file,
                        e.span,
                        format!("unknown variable `{name}`"),
                    );
                    let candidates: Vec<&str> =
                        scope.vars.iter().copied().chain(["N", "F"]).collect();
                    if let Some(s) = did_you_mean(name, candidates) {
                        d = d.help(format!("did you mean `{s}`?"));
                    }
                    self.push(d.note("expressions use FOR, SELECT and macro variables, N (the number of machines) and F (= N+1)"));
                }
            }
            ExprKind::Paren(a) => self.expr(a, scope, report),
            ExprKind::Neg(a) => {
                self.expr(a, scope, report);
                self.overflow(e, scope);
            }
            ExprKind::Binary(_, ab) => {
                self.expr(&ab.0, scope, report);
                self.expr(&ab.1, scope, report);
                self.overflow(e, scope);
            }
            ExprKind::Int(_) | ExprKind::Error => {}
        }
    }

    /// E1012 when the arithmetic of `e` itself (not of its operands, which
    /// report their own) leaves 64 bits for some value of the variables in
    /// scope: a property of the expression, found with or without a cell
    /// (N and F need one).
    fn overflow(&mut self, e: &Expr, scope: &Scope) {
        let single = Rows::one_empty();
        let rows = scope.rows.as_ref().unwrap_or(&single);
        // The operands are evaluated once, and the expression's own operation
        // applied to them, as [`Expr::eval`] would after evaluating them.
        let overflows_at = |row: &[i64]| match &e.kind {
            ExprKind::Neg(a) => self
                .eval(a, &scope.vars, row)
                .is_some_and(|a| a.checked_neg().is_none()),
            ExprKind::Binary(op, ab) => {
                match (
                    self.eval(&ab.0, &scope.vars, row),
                    self.eval(&ab.1, &scope.vars, row),
                ) {
                    (Some(a), Some(b)) => op.apply(a, b).is_none(),
                    _ => false,
                }
            }
            _ => false,
        };
        let overflows = rows.iter().any(overflows_at);
        if overflows {
            self.push(Diagnostic::new(
                Code::E1012,
                self.file,
                e.span,
                "this expression's value does not fit in 64 bits".to_string(),
            ));
        }
    }

    fn part(&mut self, part: &Name, report: bool) {
        let Some(names) = self.names.filter(|_| report) else {
            return;
        };
        if names.parts.iter().any(|p| *p == part.text) {
            return;
        }
        let mut d = Diagnostic::new(
            Code::E1003,
            self.file,
            part.span,
            format!("unknown part `{}`", part.text),
        );
        if let Some(s) = did_you_mean(&part.text, names.parts.iter().map(String::as_str)) {
            d = d.help(format!("did you mean `{s}`?"));
        }
        self.push(d.note(format!("the cell's parts: {}", names.parts.join(", "))));
    }

    /// A position (or, with `device`, a device) reference.
    fn place(
        &mut self,
        place: &Place,
        scope: &Scope,
        report: bool,
        call: Option<Span>,
        device: bool,
    ) {
        match place {
            Place::Indexed { index, span } => {
                self.expr(index, scope, report);
                self.bounds(Index::Expr(index), *span, scope, call);
            }
            // A variable in scope names the device of that index (`MOVE EMPTY TO k` is `M[k]`).
            Place::Named(n) if !n.quoted && scope.has(&n.text) => {
                self.bounds(Index::Var(&n.text), n.span, scope, call);
            }
            Place::Named(n) => {
                let Some(names) = self.names.filter(|_| report) else {
                    return;
                };
                let is_device = names.devices.iter().any(|d| *d == n.text);
                let is_position = names.positions.iter().any(|p| *p == n.text);
                if is_device || (is_position && !device) {
                    return;
                }
                let d = if is_position {
                    Diagnostic::new(
                        Code::E1011,
                        self.file,
                        n.span,
                        format!("`{}` is a position, not a device", n.text),
                    )
                    .note("only devices have a state and a start signal")
                } else if device {
                    let mut d = Diagnostic::new(
                        Code::E1001,
                        self.file,
                        n.span,
                        format!("unknown device `{}`", n.text),
                    );
                    if let Some(s) = did_you_mean(&n.text, names.devices.iter().map(String::as_str))
                    {
                        d = d.help(format!("did you mean `{s}`?"));
                    }
                    d.note(format!("the line's devices: {}", names.devices.join(", ")))
                } else {
                    let all = names
                        .devices
                        .iter()
                        .chain(&names.positions)
                        .map(String::as_str);
                    let mut d = Diagnostic::new(
                        Code::E1002,
                        self.file,
                        n.span,
                        format!("unknown position `{}`", n.text),
                    );
                    if let Some(s) = did_you_mean(&n.text, all) {
                        d = d.help(format!("did you mean `{s}`?"));
                    }
                    let all: Vec<&str> = names
                        .devices
                        .iter()
                        .chain(&names.positions)
                        .map(String::as_str)
                        .collect();
                    d.note(format!("the cell's positions: {}", all.join(", ")))
                };
                self.push(d);
            }
        }
    }

    /// E1006 when `index` can leave `0..=F` for some value of the variables.
    fn bounds(&mut self, index: Index<'_>, span: Span, scope: &Scope, call: Option<Span>) {
        let Some(rows) = &scope.rows else { return };
        let f = self.constant("F").flatten();
        let mut bad: Option<i64> = None;
        let mut lo = i64::MAX;
        let mut hi = i64::MIN;
        for row in rows.iter() {
            let value = match index {
                Index::Expr(e) => self.eval(e, &scope.vars, row),
                Index::Var(name) => self.eval_var(name, &scope.vars, row),
            };
            let Some(v) = value else {
                return;
            };
            lo = lo.min(v);
            hi = hi.max(v);
            if bad.is_none() && (v < 0 || f.is_some_and(|f| v > f)) {
                bad = Some(v);
            }
        }
        let Some(v) = bad else { return };
        let line = match f {
            Some(f) => {
                format!("the line's devices are M[0] (the feeder) to M[{f}] (the output, F)")
            }
            None => "device indices start at M[0], the feeder".to_string(),
        };
        let message = if lo == hi {
            format!("device index {v} is outside the line")
        } else {
            format!("device index ranges over {lo}..{hi}, and {v} is outside the line")
        };
        let mut d = Diagnostic::new(Code::E1006, self.file, span, message).note(line);
        if let Some(call) = call {
            d = d.label(call, "in the expansion of this call");
        }
        self.push(d);
    }

    fn cond(&mut self, c: &Cond, scope: &Scope, report: bool, call: Option<Span>) {
        match &c.kind {
            CondKind::Or(ab) | CondKind::And(ab) => {
                self.cond(&ab.0, scope, report, call);
                self.cond(&ab.1, scope, report, call);
            }
            CondKind::Not(a) | CondKind::Paren(a) => self.cond(a, scope, report, call),
            CondKind::Is { device, .. } => self.place(device, scope, report, call, true),
            CondKind::Holding | CondKind::Empty | CondKind::Error => {}
        }
    }

    fn call(&mut self, span: Span, name: &Name, args: &[Expr], scope: &Scope, report: bool) {
        for a in args {
            self.expr(a, scope, report);
        }
        let Some(&m) = self.macros.get(name.text.as_str()) else {
            if report {
                let mut d = Diagnostic::new(
                    Code::E1004,
                    self.file,
                    name.span,
                    format!("unknown macro `{}`", name.text),
                );
                if let Some(s) = did_you_mean(&name.text, self.macros.keys().copied()) {
                    d = d.help(format!("did you mean `{s}`?"));
                }
                self.push(d);
            }
            return;
        };
        if m.params.len() != args.len() {
            if report {
                let plural = |n: usize| if n == 1 { "" } else { "s" };
                self.push(
                    Diagnostic::new(
                        Code::E1005,
                        self.file,
                        span,
                        format!(
                            "macro `{}` takes {} argument{}, but {} {} given",
                            name.text,
                            m.params.len(),
                            plural(m.params.len()),
                            args.len(),
                            if args.len() == 1 { "is" } else { "are" }
                        ),
                    )
                    .label(m.name.span, "defined here"),
                );
            }
            return;
        }
        if self.recursive.contains(name.text.as_str()) || self.expansions >= MAX_EXPANSIONS {
            return;
        }
        self.expansions += 1;
        // The macro body sees its parameters only, bound to the arguments' values.
        let rows = scope.rows.as_ref().and_then(|rows| {
            let mut out: Vec<Vec<i64>> = Vec::with_capacity(rows.count);
            for row in rows.iter() {
                let values: Option<Vec<i64>> = args
                    .iter()
                    .map(|a| self.eval(a, &scope.vars, row))
                    .collect();
                out.push(values?);
            }
            out.sort_unstable();
            out.dedup();
            Some(Rows {
                width: args.len(),
                count: out.len(),
                values: out.concat(),
            })
        });
        let inner = Scope {
            vars: m.params.iter().map(|p| p.text.as_str()).collect(),
            rows,
        };
        self.block(&m.body, &inner, false, Some(span));
    }
}

/// For each node of `graph` (its successors by index), whether it lies on a
/// cycle: Tarjan's strongly connected components, iteratively.
fn on_a_cycle(graph: &[Vec<usize>]) -> Vec<bool> {
    const NONE: usize = usize::MAX;
    let n = graph.len();
    let mut order = vec![NONE; n];
    let mut low = vec![0; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut cyclic = vec![false; n];
    let mut next = 0;
    // The depth-first path: (node, how many of its successors are done).
    let mut path: Vec<(usize, usize)> = Vec::new();
    for root in 0..n {
        if order[root] != NONE {
            continue;
        }
        path.push((root, 0));
        while let Some(&(v, done)) = path.last() {
            if done == 0 {
                order[v] = next;
                low[v] = next;
                next += 1;
                stack.push(v);
                on_stack[v] = true;
            }
            if let Some(&w) = graph[v].get(done) {
                if let Some(top) = path.last_mut() {
                    top.1 += 1;
                }
                if w == v {
                    cyclic[v] = true;
                }
                if order[w] == NONE {
                    path.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(order[w]);
                }
                continue;
            }
            path.pop();
            if let Some(&(parent, _)) = path.last() {
                low[parent] = low[parent].min(low[v]);
            }
            if low[v] == order[v] {
                let mut component = Vec::new();
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    component.push(w);
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    for w in component {
                        cyclic[w] = true;
                    }
                }
            }
        }
    }
    cyclic
}

#[cfg(test)]
mod tests {
    use super::on_a_cycle;

    #[test]
    fn only_the_macros_of_a_cycle_are_on_one() {
        // 0 -> 1 -> 2 -> 1 (a cycle of two), 2 -> 3, 4 -> 4 (itself), 5 alone.
        let graph = vec![vec![1], vec![2], vec![1, 3], vec![], vec![4], vec![]];
        assert_eq!(on_a_cycle(&graph), [false, true, true, false, true, false]);
    }

    #[test]
    fn a_long_chain_has_no_cycle_and_a_closed_one_is_all_cycle() {
        let n = 100_000;
        let mut graph: Vec<Vec<usize>> = (0..n).map(|i| vec![i + 1]).collect();
        graph[n - 1].clear();
        assert!(on_a_cycle(&graph).iter().all(|c| !c));
        graph[n - 1].push(0);
        assert!(on_a_cycle(&graph).iter().all(|c| *c));
    }
}
