//! Every request beyond the basics, in-process, on a program of the
//! mill-lathe cell with a macro, a loop variable and comments.

use super::{Client, PROGRAM, apply_edits, range, read, uri};
use crate::lsp_snapshot;
use serde_json::{Value, json};

/// The paper's loop with its body in a macro.
const EDITING: &str = "PROGRAM editing
CELL \"mill-lathe.cell.toml\"
# Serve device k: take its part to the next one.
# The paper's loop body, as a macro.
MACRO serve(k)
  MOVE EMPTY TO M[k]
  PICKUP part AT M[k]
  MOVE HOLDING part TO M[k+1]
  PLACE part ON M[k+1]
  START M[k+1]
END MACRO
MOVE EMPTY FROM parking TO I
WAIT FOR M[0] EQ READY
LOOP
  FOR i = 0 TO N
    IF M[i] EQ READY AND M[i+1] EQ FREE THEN
      serve(i)
    END IF
  END FOR
END LOOP
";

fn editing(client: &mut Client, name: &str) -> String {
    let u = uri(&format!("programs/mill-lathe/{name}.torpl"));
    let diags = client.open(&u, EDITING);
    assert_eq!(diags, Vec::<Value>::new(), "the program is clean");
    u
}

/// (line, column) of the `nth` occurrence of `needle` in `text`.
fn find(text: &str, needle: &str, nth: usize) -> (u32, u32) {
    let at = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("{needle} #{nth}"))
        .0;
    let line = text[..at].matches('\n').count() as u32;
    let col = (at - text[..at].rfind('\n').map_or(0, |i| i + 1)) as u32;
    (line, col)
}

/// The labels, kinds and insert texts of a completion list.
fn items(list: &Value) -> Value {
    let items = list["items"].as_array().expect("a completion list");
    Value::Array(
        items
            .iter()
            .map(|i| json!([i["label"], i["kind"], i["insertText"]]))
            .collect(),
    )
}

fn complete(client: &mut Client, u: &str, line: u32, character: u32) -> Value {
    client.at("textDocument/completion", u, line, character)
}

#[test]
fn completion_in_context() {
    let (mut client, _) = Client::start_with(
        json!({ "textDocument": { "completion": { "completionItem": { "snippetSupport": true } } } }),
    );
    let u = uri("programs/mill-lathe/completing.torpl");
    let text = format!("{EDITING}MOVE EMPTY TO \nPICKUP \nWAIT FOR A EQ \n\n");
    client.open(&u, &text);
    let last = text.lines().count() as u32;
    let places = complete(&mut client, &u, last - 4, 14);
    lsp_snapshot!("completion-after-to", items(&places));
    let a = places["items"]
        .as_array()
        .and_then(|l| l.iter().find(|i| i["label"] == "A"))
        .expect("the machine A");
    let doc = a["documentation"]["value"].as_str().expect("markdown");
    assert!(doc.contains("tooling time: 620 s"), "{doc}");
    assert!(doc.contains("position: ("), "{doc}");
    lsp_snapshot!(
        "completion-after-pickup",
        items(&complete(&mut client, &u, last - 3, 7))
    );
    lsp_snapshot!(
        "completion-after-eq",
        items(&complete(&mut client, &u, last - 2, 14))
    );
    let start = complete(&mut client, &u, last - 1, 0);
    let serve = start["items"]
        .as_array()
        .and_then(|l| l.iter().find(|i| i["label"] == "serve"))
        .expect("the macro");
    assert_eq!(serve["insertText"], "serve(${1:k})");
    assert_eq!(serve["insertTextFormat"], 2);
    let labels: Vec<&str> = start["items"]
        .as_array()
        .expect("items")
        .iter()
        .filter_map(|i| i["label"].as_str())
        .collect();
    for kw in [
        "MOVE",
        "PICKUP",
        "IF",
        "LOOP",
        "SELECT",
        "WAIT FOR",
        "IF ... END IF",
    ] {
        assert!(labels.contains(&kw), "{kw} in {labels:?}");
    }
    // Inside M[...]: the variables in scope.
    let (line, col) = find(&text, "M[k+1]", 0);
    let vars = complete(&mut client, &u, line, col + 2);
    let labels: Vec<&str> = vars["items"]
        .as_array()
        .expect("items")
        .iter()
        .filter_map(|i| i["label"].as_str())
        .collect();
    assert_eq!(labels, ["k", "N", "F"]);
    client.shutdown();
}

#[test]
fn document_and_workspace_symbols() {
    let mut client = Client::start();
    let u = editing(&mut client, "symbols");
    let symbols = client
        .request(
            "textDocument/documentSymbol",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("symbols");
    lsp_snapshot!("document-symbols", symbols);
    client.open(&uri(PROGRAM), &read(PROGRAM));
    let found = client
        .request("workspace/symbol", json!({ "query": "SERVE" }))
        .expect("workspace symbols");
    let names: Vec<&str> = found
        .as_array()
        .expect("a list")
        .iter()
        .filter_map(|s| s["name"].as_str())
        .collect();
    assert_eq!(names, ["serve"]);
    let all = client
        .request("workspace/symbol", json!({ "query": "" }))
        .expect("workspace symbols");
    let names: Vec<&str> = all
        .as_array()
        .expect("a list")
        .iter()
        .filter_map(|s| s["name"].as_str())
        .collect();
    assert_eq!(names, ["line_service", "editing", "serve"]);
    client.shutdown();
}

fn references(client: &mut Client, u: &str, (line, character): (u32, u32)) -> Vec<(u64, u64)> {
    let r = client
        .request(
            "textDocument/references",
            json!({ "textDocument": { "uri": u }, "position": { "line": line, "character": character },
                    "context": { "includeDeclaration": true } }),
        )
        .expect("references");
    r.as_array()
        .expect("a list")
        .iter()
        .filter(|l| l["uri"] == u)
        .map(|l| {
            let (a, b, _, _) = range(l);
            (a, b)
        })
        .collect()
}

#[test]
fn references_and_rename_of_macros_parameters_and_variables() {
    let mut client = Client::start();
    let u = editing(&mut client, "renaming");
    let at = |needle, nth| find(EDITING, needle, nth);
    // The macro: its definition and its call.
    let serve = references(&mut client, &u, at("serve(i)", 0));
    assert_eq!(serve, [(4, 6), (16, 6)]);
    // The parameter: its binding and its five uses.
    let k = references(&mut client, &u, at("k]", 0));
    assert_eq!(k.len(), 6, "{k:?}");
    assert_eq!(k[0], (4, 12));
    // The FOR variable: its binding, M[i], M[i+1] and the call's argument.
    let i = references(&mut client, &u, at("i = 0", 0));
    assert_eq!(i, [(14, 6), (15, 9), (15, 27), (16, 12)]);
    // The feeder by name and by its index; and its declaration in the cell.
    let r = client
        .request(
            "textDocument/references",
            json!({ "textDocument": { "uri": u }, "position": { "line": 11, "character": 27 },
                    "context": { "includeDeclaration": true } }),
        )
        .expect("references");
    let list = r.as_array().expect("a list");
    assert_eq!(list.len(), 3, "{r:#}");
    assert_eq!(list[0]["uri"], uri(super::CELL).as_str());
    let here: Vec<(u64, u64)> = list[1..].iter().map(|l| (range(l).0, range(l).1)).collect();
    assert_eq!(here, [(11, 27), (12, 9)]);

    // Rename: every use, in one edit list.
    let prepare = client.at("textDocument/prepareRename", &u, 16, 7);
    assert_eq!(prepare["placeholder"], "serve");
    let edit = client
        .request(
            "textDocument/rename",
            json!({ "textDocument": { "uri": u }, "position": { "line": 16, "character": 7 }, "newName": "tend" }),
        )
        .expect("a rename");
    let edits = edit["changes"][&u].as_array().expect("edits").clone();
    let renamed = apply_edits(EDITING, &edits);
    assert!(renamed.contains("MACRO tend(k)") && renamed.contains("      tend(i)\n"));
    assert!(!renamed.contains("serve"));
    let (line, col) = at("k)", 0);
    let edit = client
        .request(
            "textDocument/rename",
            json!({ "textDocument": { "uri": u }, "position": { "line": line, "character": col }, "newName": "dev" }),
        )
        .expect("a rename");
    let renamed = apply_edits(EDITING, edit["changes"][&u].as_array().expect("edits"));
    assert!(renamed.contains("MACRO serve(dev)") && renamed.contains("PLACE part ON M[dev+1]"));
    assert_eq!(renamed.matches("[dev").count(), 5);
    assert!(!renamed.contains("[k"));
    // Refused: keywords, N, names that are no bare names, devices.
    for bad in ["MOVE", "N", "two words", "9lives"] {
        let r = client.request(
            "textDocument/rename",
            json!({ "textDocument": { "uri": u }, "position": { "line": 14, "character": 6 }, "newName": bad }),
        );
        let e = r.expect_err("refused");
        assert_eq!(e.code, -32803, "RequestFailed: {}", e.message);
    }
    let r = client.request(
        "textDocument/prepareRename",
        json!({ "textDocument": { "uri": u }, "position": { "line": 11, "character": 27 } }),
    );
    assert!(r.is_err(), "a device is named by the cell");
    client.shutdown();
}

/// Semantic tokens decoded to (line, column, length, type).
fn decode(data: &[u64], legend: &[Value]) -> Vec<(u64, u64, u64, String)> {
    let (mut line, mut col) = (0, 0);
    data.chunks(5)
        .map(|t| {
            if t[0] > 0 {
                col = 0;
            }
            line += t[0];
            col += t[1];
            (
                line,
                col,
                t[2],
                legend[t[3] as usize].as_str().unwrap_or("").to_string(),
            )
        })
        .collect()
}

fn numbers(v: &Value) -> Vec<u64> {
    v.as_array()
        .expect("numbers")
        .iter()
        .filter_map(Value::as_u64)
        .collect()
}

#[test]
fn semantic_tokens_full_and_delta() {
    let (mut client, init) = Client::start_with(json!({}));
    let legend = init["capabilities"]["semanticTokensProvider"]["legend"]["tokenTypes"]
        .as_array()
        .expect("a legend")
        .clone();
    let u = editing(&mut client, "tokens");
    let full = client
        .request(
            "textDocument/semanticTokens/full",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("tokens");
    let old = numbers(&full["data"]);
    let shown: Vec<String> = decode(&old, &legend)
        .into_iter()
        .map(|(l, c, n, t)| {
            format!(
                "{l}:{c} {t} {}",
                &EDITING.lines().nth(l as usize).unwrap_or("")[c as usize..(c + n) as usize]
            )
        })
        .collect();
    lsp_snapshot!("semantic-tokens", json!(shown));

    let edited = EDITING.replace(
        "WAIT FOR M[0] EQ READY",
        "WAIT FOR M[0] EQ \"not work-not free\"\nSTART A",
    );
    client.change(&u, 2, &edited);
    let delta = client
        .request(
            "textDocument/semanticTokens/full/delta",
            json!({ "textDocument": { "uri": u }, "previousResultId": full["resultId"] }),
        )
        .expect("a delta");
    let edits = delta["edits"].as_array().expect("edits, not a full result");
    assert_eq!(edits.len(), 1);
    let mut patched = old.clone();
    let start = edits[0]["start"].as_u64().expect("start") as usize;
    let count = edits[0]["deleteCount"].as_u64().expect("count") as usize;
    patched.splice(start..start + count, numbers(&edits[0]["data"]));
    let fresh = client
        .request(
            "textDocument/semanticTokens/full",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("tokens");
    assert_eq!(
        patched,
        numbers(&fresh["data"]),
        "the delta gives the new tokens"
    );
    // An unknown previous result: the full tokens.
    let again = client
        .request(
            "textDocument/semanticTokens/full/delta",
            json!({ "textDocument": { "uri": u }, "previousResultId": "nope" }),
        )
        .expect("tokens");
    assert_eq!(numbers(&again["data"]), numbers(&fresh["data"]));
    client.shutdown();
}

#[test]
fn folding_ranges_and_signature_help() {
    let mut client = Client::start();
    let u = editing(&mut client, "folding");
    let folds = client
        .request(
            "textDocument/foldingRange",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("folds");
    lsp_snapshot!("folding-ranges", folds);

    let typing = format!("{EDITING}serve(");
    let u2 = uri("programs/mill-lathe/typing.torpl");
    client.open(&u2, &typing);
    let last = typing.lines().count() as u32 - 1;
    let help = client.at("textDocument/signatureHelp", &u2, last, 6);
    assert_eq!(help["signatures"][0]["label"], "serve(k)");
    assert_eq!(
        help["signatures"][0]["parameters"][0]["label"],
        json!([6, 7])
    );
    assert_eq!(help["activeParameter"], 0);
    assert_eq!(
        client.at("textDocument/signatureHelp", &u2, 1, 3),
        Value::Null,
        "no call there"
    );
    client.shutdown();
}

/// The code actions over the whole document.
fn actions(client: &mut Client, u: &str) -> Vec<Value> {
    let r = client
        .request(
            "textDocument/codeAction",
            json!({ "textDocument": { "uri": u },
                    "range": { "start": { "line": 0, "character": 0 }, "end": { "line": 999, "character": 0 } },
                    "context": { "diagnostics": [] } }),
        )
        .expect("actions");
    r.as_array().expect("a list").clone()
}

fn edits_of<'a>(action: &'a Value, u: &str) -> &'a [Value] {
    action["edit"]["changes"][u].as_array().expect("edits")
}

#[test]
fn code_actions_did_you_mean_unused_macro_and_the_missing_guard() {
    let mut client = Client::start();
    // Did you mean: an unknown position.
    let u = uri("programs/mill-lathe/misspelt.torpl");
    let text = read(PROGRAM).replace("FROM parking", "FROM parkng");
    let diags = client.open(&u, &text);
    assert_eq!(diags[0]["code"], "E1002");
    let list = actions(&mut client, &u);
    assert_eq!(list.len(), 1, "{list:#?}");
    assert_eq!(list[0]["title"], "replace with `parking`");
    assert_eq!(list[0]["kind"], "quickfix");
    assert_eq!(list[0]["diagnostics"][0]["code"], "E1002");
    assert_eq!(apply_edits(&text, edits_of(&list[0], &u)), read(PROGRAM));

    // An unused macro: removed with its lines.
    let u = uri("programs/errors/unused.torpl");
    let text = read("programs/errors/W0001-unused-macro.torpl");
    let diags = client.open(&u, &text);
    assert!(diags.iter().any(|d| d["code"] == "W0001"), "{diags:#?}");
    let list = actions(&mut client, &u);
    let remove = list
        .iter()
        .find(|a| a["title"] == "remove the unused macro")
        .expect("the action");
    let fixed = apply_edits(&text, edits_of(remove, &u));
    assert!(!fixed.contains("MACRO"), "{fixed}");
    assert!(
        client
            .change(&u, 2, &fixed)
            .iter()
            .all(|d| d["code"] != "W0001")
    );

    // The paper's loop without `AND M[i+1] EQ FREE`: a PLACE on a busy machine.
    let u = uri("programs/mill-lathe/unguarded_place.torpl");
    let text = read(PROGRAM).replace(" AND M[i+1] EQ FREE", "");
    let diags = client.open(&u, &text);
    assert!(diags.iter().any(|d| d["code"] == "E3001"), "{diags:#?}");
    let list = actions(&mut client, &u);
    let guard = list
        .iter()
        .find(|a| a["title"] == "add the guard `M[i+1] EQ FREE`")
        .unwrap_or_else(|| panic!("the guard in {list:#?}"));
    let fixed = apply_edits(&text, edits_of(guard, &u));
    assert_eq!(fixed, read(PROGRAM), "the paper's program");
    assert_eq!(client.change(&u, 2, &fixed), Vec::<Value>::new());

    // No IF around the PLACE: no guard is offered.
    let u = uri("programs/errors/unguarded.torpl");
    let text = read("programs/errors/E3002-unguarded-paper-loop.torpl");
    client.open(&u, &text);
    let list = actions(&mut client, &u);
    assert!(
        list.iter()
            .all(|a| !a["title"].as_str().unwrap_or("").contains("guard")),
        "{list:#?}"
    );
    client.shutdown();
}

#[test]
fn run_lens_cycle_time_and_inlay_hints_of_move_times() {
    let (mut client, _) = Client::start_with_options(
        json!({ "workspace": { "codeLens": { "refreshSupport": true } } }),
        json!({ "torplPath": env!("CARGO_BIN_EXE_torpl") }),
    );
    let u = uri(PROGRAM);
    let text = read(PROGRAM);
    client.open(&u, &text);
    let whole =
        json!({ "start": { "line": 0, "character": 0 }, "end": { "line": 99, "character": 0 } });
    let hints = client
        .request(
            "textDocument/inlayHint",
            json!({ "textDocument": { "uri": u }, "range": whole }),
        )
        .expect("hints");
    assert_eq!(hints, json!([]), "nothing is planned before a run");
    let lens = client
        .request(
            "textDocument/codeLens",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("lenses");
    assert_eq!(lens[0]["command"]["command"], "torpl.run");
    assert_eq!(lens[0]["command"]["title"], "▶ run (cycle time)");
    assert_eq!(lens[0]["range"]["start"]["line"], 3, "on PROGRAM");

    let ran = client
        .request(
            "workspace/executeCommand",
            json!({ "command": "torpl.run", "arguments": [u] }),
        )
        .expect("the run");
    let message = ran["message"].as_str().expect("a message");
    assert!(
        message.contains("cycle time") && message.contains("100 parts"),
        "{message}"
    );
    let shown = client.notification("window/showMessage");
    assert_eq!(shown["message"], message);
    let lens = client
        .request(
            "textDocument/codeLens",
            json!({ "textDocument": { "uri": u } }),
        )
        .expect("lenses");
    let title = lens[0]["command"]["title"].as_str().expect("a title");
    assert!(
        title.starts_with("cycle time ") && title.ends_with("(100 parts) · run again"),
        "{title}"
    );

    let hints = client
        .request(
            "textDocument/inlayHint",
            json!({ "textDocument": { "uri": u }, "range": whole }),
        )
        .expect("hints");
    let hints = hints.as_array().expect("hints");
    // One per MOVE: the first, from parking to the feeder, and the loop's two.
    assert_eq!(hints.len(), 3, "{hints:#?}");
    let first = &hints[0];
    assert_eq!(first["position"]["line"], 5);
    let label = first["label"].as_str().expect("a label");
    assert!(label.starts_with('⟨') && label.ends_with(" s⟩"), "{label}");
    assert!(
        first["tooltip"]
            .as_str()
            .is_some_and(|t| t.starts_with("parking → I (empty)"))
    );
    // The loop's MOVE EMPTY TO M[i] makes moves of several durations.
    assert!(
        hints[1]["label"].as_str().is_some_and(|l| l.contains('–')),
        "{hints:#?}"
    );
    client.shutdown();
}
