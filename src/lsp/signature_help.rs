//! `textDocument/signatureHelp`: inside the parentheses of a macro call, the
//! macro's parameters, with the one the cursor is on active. Read from the
//! words before the cursor on its line, so that a call being typed (which
//! does not parse yet) has help too.

use super::{Answer, Snapshot};
use crate::syntax::lexer::{self, Token};
use gen_lsp_types::SignatureHelpParams;
use serde_json::{Value, json};

pub(super) fn signature_help(s: &Snapshot, params: SignatureHelpParams) -> Answer<Value> {
    let at = params.text_document_position_params;
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    let text = s.text();
    let offset = analysis.index.offset(text, at.position);
    let Some((name, active)) = open_call(text, offset) else {
        return Ok(Value::Null);
    };
    let Some(m) = program
        .parse
        .program
        .macros
        .iter()
        .find(|m| m.name.text == name)
    else {
        return Ok(Value::Null);
    };
    let names: Vec<&str> = m.params.iter().map(|p| p.text.as_str()).collect();
    let label = format!("{}({})", m.name.text, names.join(", "));
    // Parameter labels as offsets into the label, in UTF-16 units (names are ASCII or not).
    let mut at_unit = (m.name.text.encode_utf16().count() + 1) as u32;
    let mut parameters = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let len = n.encode_utf16().count() as u32;
        parameters.push(json!({ "label": [at_unit, at_unit + len] }));
        at_unit += len;
        if i + 1 < names.len() {
            at_unit += 2;
        }
    }
    let doc = format!(
        "a macro of {} statement{}",
        m.body.len(),
        if m.body.len() == 1 { "" } else { "s" }
    );
    Ok(json!({
        "signatures": [{ "label": label, "documentation": doc, "parameters": parameters }],
        "activeSignature": 0,
        "activeParameter": active.min(names.len().saturating_sub(1)),
    }))
}

/// The macro name of the call whose `(` is open at `offset`, and the index
/// of the argument the cursor is in.
fn open_call(text: &str, offset: usize) -> Option<(String, usize)> {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let start = text[..offset].rfind(['\n', '\r', ';']).map_or(0, |i| i + 1);
    let mut ignored = Vec::new();
    let tokens = lexer::lex(crate::diag::FileId(0), &text[start..offset], &mut ignored);
    let mut depth = 0usize;
    let mut commas = 0usize;
    for (i, (t, _)) in tokens.iter().enumerate().rev() {
        match t {
            Token::RParen | Token::RBracket => depth += 1,
            Token::LBracket => depth = depth.checked_sub(1)?,
            Token::LParen if depth > 0 => depth -= 1,
            Token::LParen => match i.checked_sub(1).and_then(|j| tokens.get(j)) {
                Some((Token::Ident(name), _)) => return Some((name.to_string(), commas)),
                // An expression's parenthesis, open inside an argument.
                _ => commas = 0,
            },
            Token::Comma if depth == 0 => commas += 1,
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_open_call_and_its_argument() {
        let f = |t: &str| super::open_call(t, t.len());
        assert_eq!(f("serve("), Some(("serve".into(), 0)));
        assert_eq!(f("serve(i, M"), Some(("serve".into(), 1)));
        assert_eq!(f("serve((i+1)*2, (3"), Some(("serve".into(), 1)));
        assert_eq!(f("(3"), None);
        assert_eq!(f("serve(i)"), None);
        assert_eq!(f("MOVE EMPTY TO A"), None);
    }
}
