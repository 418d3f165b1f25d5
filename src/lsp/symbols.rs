//! `textDocument/documentSymbol` and `workspace/symbol`.
//!
//! A document's symbols are a tree: the program (named by its `PROGRAM`
//! line, else by its file), its macros with their parameters, and its loops
//! (`LOOP`, `FOR i`, `SELECT i`) nested as they are written. The workspace's
//! symbols are the programs and macros of every open document whose name
//! contains the query (ignoring case).

use super::analysis::Analysis;
use super::{Answer, Snapshot};
use crate::diag::Span;
use crate::syntax::ast::{Stmt, StmtKind};
use gen_lsp_types::{DocumentSymbolParams, WorkspaceSymbolParams};
use serde_json::{Value, json};

/// The protocol's SymbolKind values used here.
mod kind {
    pub const MODULE: u32 = 2;
    pub const FUNCTION: u32 = 12;
    pub const VARIABLE: u32 = 13;
    pub const OPERATOR: u32 = 25;
}

pub(super) fn document_symbols(s: &Snapshot, _params: DocumentSymbolParams) -> Answer<Value> {
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    let p = &program.parse.program;
    let text = s.text();
    let range = |span: Span| analysis.index.range(text, span.range());
    let whole = Span::new(0, text.len());
    let mut children = Vec::new();
    for m in &p.macros {
        let params: Vec<Value> = m
            .params
            .iter()
            .map(|n| {
                json!({ "name": n.text.as_str(), "kind": kind::VARIABLE, "detail": "parameter",
                        "range": range(n.span), "selectionRange": range(n.span) })
            })
            .collect();
        let mut inner = params;
        inner.extend(loops(&m.body, &range));
        let names: Vec<&str> = m.params.iter().map(|n| n.text.as_str()).collect();
        children.push(json!({
            "name": m.name.text.as_str(), "kind": kind::FUNCTION,
            "detail": format!("MACRO {}({})", m.name.text, names.join(", ")),
            "range": range(m.span), "selectionRange": range(m.name.span),
            "children": inner,
        }));
    }
    children.extend(loops(&p.body, &range));
    let (name, selection) = match &p.name {
        Some(n) => (n.text.to_string(), n.span),
        None => (file_name(&s.uri), Span::new(0, 0)),
    };
    Ok(json!([{
        "name": name, "kind": kind::MODULE, "detail": "PROGRAM",
        "range": range(whole), "selectionRange": range(selection),
        "children": children,
    }]))
}

/// The loops of a block, each with the loops inside it.
fn loops(body: &[Stmt], range: &dyn Fn(Span) -> gen_lsp_types::Range) -> Vec<Value> {
    let mut out = Vec::new();
    for s in body {
        let inner: Vec<Value> = s
            .blocks()
            .into_iter()
            .flat_map(|b| loops(b, range))
            .collect();
        let (name, detail, selection) = match &s.kind {
            StmtKind::Loop { .. } => ("LOOP".to_string(), "LOOP", s.span),
            StmtKind::For { var, .. } => (format!("FOR {}", var.text), "FOR", var.span),
            StmtKind::Select { var, .. } => (format!("SELECT {}", var.text), "SELECT", var.span),
            _ => {
                out.extend(inner);
                continue;
            }
        };
        let selection = Span::new(selection.start as usize, selection.start as usize);
        out.push(json!({
            "name": name, "kind": kind::OPERATOR, "detail": detail,
            "range": range(s.span), "selectionRange": range(selection),
            "children": inner,
        }));
    }
    out
}

fn file_name(uri: &str) -> String {
    uri.rsplit('/').next().unwrap_or(uri).to_string()
}

pub(super) fn workspace_symbols(s: &Snapshot, params: WorkspaceSymbolParams) -> Answer<Value> {
    let query = params.query.to_lowercase();
    let mut out = Vec::new();
    let mut docs: Vec<&(String, std::sync::Arc<Analysis>)> = s.all.iter().collect();
    docs.sort_by(|a, b| a.0.cmp(&b.0));
    for (uri, analysis) in docs {
        let Some(program) = analysis.program.as_ref() else {
            continue;
        };
        let p = &program.parse.program;
        let text = analysis.text();
        let mut add = |name: &str, kind: u32, span: Span| {
            if name.to_lowercase().contains(&query) {
                out.push(json!({
                    "name": name, "kind": kind,
                    "location": { "uri": uri, "range": analysis.index.range(text, span.range()) },
                    "containerName": file_name(uri),
                }));
            }
        };
        if let Some(n) = &p.name {
            add(&n.text, kind::MODULE, n.span);
        }
        for m in &p.macros {
            add(&m.name.text, kind::FUNCTION, m.name.span);
        }
    }
    Ok(Value::Array(out))
}
