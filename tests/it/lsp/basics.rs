//! The server's first capabilities, in-process: diagnostics, formatting,
//! hover and definition, protocol errors, shutdown.

use super::{CELL, Client, PROGRAM, range, read, repo, uri};
use serde_json::{Value, json};
use std::path::Path;
use torpl::lsp::Ended;

/// The 0-based line of `name = "<name>"` in the mill-lathe cell, and the
/// column of its value.
fn cell_name_line(name: &str) -> (u64, u64) {
    let needle = format!("name = \"{name}\"");
    let text = read(CELL);
    let line = text
        .lines()
        .position(|l| l.starts_with(&needle))
        .expect("the name in the cell");
    (line as u64, "name = ".len() as u64)
}

#[test]
fn initialize_announces_formatting_hover_and_definition() {
    let (client, result) = Client::start_with(json!({}));
    let caps = &result["capabilities"];
    assert_eq!(caps["documentFormattingProvider"], true, "{result}");
    assert_eq!(caps["hoverProvider"], true);
    assert_eq!(caps["definitionProvider"], true);
    assert_eq!(caps["textDocumentSync"]["openClose"], true);
    assert_eq!(caps["textDocumentSync"]["change"], 1, "full sync");
    assert_eq!(caps["positionEncoding"], "utf-16");
    assert!(caps.get("capabilities").is_none(), "not wrapped twice");
    assert_eq!(result["serverInfo"]["name"], "torpl");
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn utf8_positions_when_the_client_offers_them() {
    let (mut client, result) =
        Client::start_with(json!({ "general": { "positionEncodings": ["utf-16", "utf-8"] } }));
    assert_eq!(result["capabilities"]["positionEncoding"], "utf-8");
    let uri = uri("programs/mill-lathe/utf8.torpl");
    let text = "CELL \"mill-lathe.cell.toml\"\nMOVE EMPTY FROM \"Fräse🤖\" TO parkng\n";
    let diags = client.open(&uri, text);
    let last = diags.last().expect("a diagnostic");
    // Bytes: `MOVE EMPTY FROM ` 16, the quoted name 12, ` TO ` 4.
    assert_eq!(range(last), (1, 32, 1, 38), "{last}");
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn diagnostics_follow_open_and_change_with_utf16_columns() {
    let mut client = Client::start();
    let uri = uri("programs/mill-lathe/scratch.torpl");
    let good = read(PROGRAM);
    let bad = good.replace(
        "MOVE EMPTY FROM parking TO M[0]",
        "MOVE EMPTY FROM \"Fräse🤖\" TO parkng",
    );
    assert_ne!(good, bad);
    let line = bad
        .lines()
        .position(|l| l.contains("parkng"))
        .expect("the changed line") as u64;
    let diags = client.open(&uri, &bad);
    assert_eq!(diags.len(), 2, "{diags:#?}");
    for d in &diags {
        assert_eq!(d["code"], "E1002", "{d}");
        assert_eq!(d["severity"], 1);
        assert_eq!(d["source"], "torpl");
    }
    // `"Fräse🤖"`: 9 UTF-16 units (the robot is two), 12 bytes, 8 characters.
    assert_eq!(range(&diags[0]), (line, 16, line, 25), "{}", diags[0]);
    assert_eq!(range(&diags[1]), (line, 29, line, 35), "{}", diags[1]);
    let message = diags[1]["message"].as_str().expect("a message");
    assert!(
        message.starts_with("unknown position `parkng`"),
        "{message}"
    );
    assert!(
        message.contains("help: did you mean `parking`?"),
        "{message}"
    );

    client.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": uri, "version": 2 }, "contentChanges": [ { "text": good } ] }),
    );
    assert_eq!(client.diagnostics(&uri), Vec::<Value>::new());

    client.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": uri, "version": 3 }, "contentChanges": [ { "text": bad } ] }),
    );
    assert_eq!(client.diagnostics(&uri).len(), 2);
    // A client that sends ranges (in UTF-16) gets them applied.
    client.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": uri, "version": 4 }, "contentChanges": [
            { "range": { "start": { "line": line, "character": 16 }, "end": { "line": line, "character": 35 } },
              "text": "parking TO M[0]" } ] }),
    );
    assert_eq!(client.diagnostics(&uri), Vec::<Value>::new());
    client.notify(
        "textDocument/didClose",
        json!({ "textDocument": { "uri": uri } }),
    );
    assert_eq!(client.diagnostics(&uri), Vec::<Value>::new());
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn secondary_labels_become_related_information() {
    let mut client = Client::start();
    // The paper's printed program: PLACE on the wrong device (E2003, from
    // verification against the cell), and a START whose label points at the
    // statement before it.
    let rel = "programs/errors/E2003-papers-printed-typo.torpl";
    let file = uri(rel);
    let diags = client.open(&file, &read(rel));
    assert!(diags.iter().any(|d| d["code"] == "E2003"), "{diags:#?}");
    let d = diags
        .iter()
        .find(|d| d["relatedInformation"].is_array())
        .unwrap_or_else(|| panic!("related information in {diags:#?}"));
    assert_eq!(range(d).0, 12, "{d}");
    let related = &d["relatedInformation"][0];
    assert_eq!(related["message"], "the statement before it");
    assert_eq!(related["location"]["uri"], file.as_str());
    assert_eq!(
        related["location"]["range"]["start"],
        json!({ "line": 11, "character": 6 })
    );
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn a_cells_problems_are_published_for_the_cell_file() {
    let mut client = Client::start();
    let program = uri("tests/cells/uses-unknown-keys.torpl");
    let diags = client.open(
        &program,
        "CELL \"e0802-unknown-keys.cell.toml\"\nMOVE EMPTY TO I\n",
    );
    assert_eq!(diags, Vec::<Value>::new(), "the program itself is fine");
    let cell = uri("tests/cells/e0802-unknown-keys.cell.toml");
    let diags = client.diagnostics(&cell);
    assert!(!diags.is_empty());
    assert!(diags.iter().all(|d| d["code"] == "E0802"), "{diags:#?}");
    // `nme = "minimal"` on the cell's second line.
    assert_eq!(range(&diags[0]).0, 1);

    // The cell file opened itself is validated from the editor's text.
    let text = read("tests/cells/e0802-unknown-keys.cell.toml").replacen("nme =", "name =", 1);
    let own = client.open(&cell, &text);
    assert!(
        !own.is_empty() && own.iter().all(|d| d["code"] == "E0802"),
        "{own:#?}"
    );
    assert_eq!(own.len() + 1, diags.len(), "one problem fewer");

    // A cell that cannot be read is shown on the CELL line.
    let program = uri("programs/mill-lathe/missing-cell.torpl");
    let diags = client.open(&program, "CELL \"nowhere.cell.toml\"\nMOVE EMPTY TO I\n");
    assert_eq!(diags.len(), 1, "{diags:#?}");
    assert_eq!(diags[0]["code"], "E0001");
    assert_eq!(range(&diags[0]), (0, 5, 0, 24));
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn an_open_cell_file_shows_its_scene_problems() {
    let mut client = Client::start();
    // The example cell with the lathe moved into the pillar: the file is
    // valid, its scene cannot be built.
    let cell = uri("tests/cells/e4008-lathe-in-the-pillar.cell.toml");
    let own = client.open(
        &cell,
        &read("tests/cells/e4008-lathe-in-the-pillar.cell.toml"),
    );
    let codes: Vec<&Value> = own.iter().map(|d| &d["code"]).collect();
    assert_eq!(codes, ["E4008"], "{own:#?}");
    // The example cell itself has none.
    let example = uri("programs/mill-lathe/mill-lathe.cell.toml");
    let own = client.open(&example, &read("programs/mill-lathe/mill-lathe.cell.toml"));
    assert_eq!(own, Vec::<Value>::new());
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn formatting_returns_the_formatted_program() {
    let mut client = Client::start();
    let uri = uri("programs/mill-lathe/unformatted.torpl");
    let formatted = read(PROGRAM);
    let messy = formatted
        .replace("MOVE EMPTY TO M[i]", "move   empty to M[ i ]")
        .replace("  FOR i", "FOR i");
    assert_ne!(messy, formatted);
    client.open(&uri, &messy);
    let r = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": uri }, "options": { "tabSize": 4, "insertSpaces": true } }),
    );
    let edits = r.expect("formatting succeeds");
    let edits = edits.as_array().expect("a list of edits");
    assert_eq!(edits.len(), 1);
    assert_eq!(edits[0]["newText"], formatted.as_str());
    let lines = messy.lines().count() as u64;
    assert_eq!(range(&edits[0]), (0, 0, lines, 0), "the whole document");

    // Formatted already: no edit.
    let done = repo().join(PROGRAM);
    let done = format!("file://{}", done.display());
    client.open(&done, &formatted);
    let r = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": done }, "options": { "tabSize": 2, "insertSpaces": true } }),
    );
    assert_eq!(r.ok(), Some(json!([])));

    // Syntax errors: no edit, and the user is told why.
    let broken = uri.replace("unformatted", "broken");
    let diags = client.open(&broken, "MOVE EMPTY TO (\n");
    assert!(
        diags
            .iter()
            .any(|d| d["code"].as_str().is_some_and(|c| c.starts_with("E01")))
    );
    let r = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": broken }, "options": { "tabSize": 2, "insertSpaces": true } }),
    );
    assert_eq!(r.ok(), Some(Value::Null));
    let shown = client.notification("window/showMessage");
    assert!(
        shown["message"]
            .as_str()
            .is_some_and(|m| m.contains("syntax errors"))
    );
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn hover_and_definition_on_devices_of_the_mill_lathe_programs() {
    let mut client = Client::start();
    let uri_program = uri(PROGRAM);
    let text = read(PROGRAM);
    assert_eq!(client.open(&uri_program, &text), Vec::<Value>::new());
    let line = text
        .lines()
        .position(|l| l == "MOVE EMPTY FROM parking TO M[0]")
        .expect("the first move") as u32;

    // `M[0]` is the feeder I.
    let hover = client.at("textDocument/hover", &uri_program, line, 28);
    let value = hover["contents"]["value"].as_str().expect("markdown");
    assert_eq!(hover["contents"]["kind"], "markdown");
    assert!(value.contains("**I**: feeder `M[0]`"), "{value}");
    assert!(value.contains("(-0.156, -0.886, 0.8) m"), "{value}");
    assert_eq!(
        (
            hover["range"]["start"]["character"].as_u64(),
            hover["range"]["end"]["character"].as_u64()
        ),
        (Some(27), Some(31))
    );
    let def = client.at("textDocument/definition", &uri_program, line, 28);
    assert_eq!(def["uri"], uri(CELL).as_str());
    let (cell_line, col) = cell_name_line("I");
    assert_eq!(range(&def), (cell_line, col, cell_line, col + 3), "{def}");

    // `parking` is an extra position, where the robot starts.
    let hover = client.at("textDocument/hover", &uri_program, line, 18);
    let value = hover["contents"]["value"].as_str().expect("markdown");
    assert!(value.contains("**parking**: a position"), "{value}");
    assert!(value.contains("(-0.45, 0, 1.2) m"), "{value}");
    assert!(value.contains("the robot starts here"), "{value}");
    let def = client.at("textDocument/definition", &uri_program, line, 18);
    assert_eq!(range(&def).0, cell_name_line("parking").0);

    // `M[i]` inside the FOR: the line by index.
    let line_i = text
        .lines()
        .position(|l| l.trim() == "MOVE EMPTY TO M[i]")
        .expect("the move in the loop") as u32;
    let hover = client.at("textDocument/hover", &uri_program, line_i, 21);
    let value = hover["contents"]["value"].as_str().expect("markdown");
    assert!(
        value.contains("`M[1]` **A**: machine, tooling time 620 s"),
        "{value}"
    );
    assert_eq!(
        client.at("textDocument/definition", &uri_program, line_i, 21),
        Value::Null
    );

    // A keyword.
    let hover = client.at("textDocument/hover", &uri_program, line_i, 7);
    let value = hover["contents"]["value"].as_str().expect("markdown");
    assert!(value.starts_with("`MOVE EMPTY|HOLDING"), "{value}");

    // A device by name, and the part, in a program beside the cell.
    let named = uri("programs/mill-lathe/named.torpl");
    let text = "CELL \"mill-lathe.cell.toml\"\nMOVE EMPTY FROM parking TO I\nPICKUP part AT I\nMOVE HOLDING part TO A\nPLACE part ON A\n";
    client.open(&named, text);
    let hover = client.at("textDocument/hover", &named, 3, 21);
    let value = hover["contents"]["value"].as_str().expect("markdown");
    assert!(
        value.contains("**A**: machine `M[1]` of the line `mill-lathe`"),
        "{value}"
    );
    assert!(
        value.contains("tooling time: 620 s, from the PLACE"),
        "{value}"
    );
    assert!(value.contains("pickup 2 s, place 2 s"), "{value}");
    let def = client.at("textDocument/definition", &named, 3, 21);
    let (cell_line, col) = cell_name_line("A");
    assert_eq!(range(&def), (cell_line, col, cell_line, col + 3), "{def}");
    let hover = client.at("textDocument/hover", &named, 2, 8);
    let value = hover["contents"]["value"].as_str().expect("markdown");
    assert!(value.contains("mass: 1.5 kg"), "{value}");
    let def = client.at("textDocument/definition", &named, 2, 8);
    assert_eq!(range(&def).0, cell_name_line("part").0);
    // The CELL line leads to the cell file.
    let def = client.at("textDocument/definition", &named, 0, 10);
    assert_eq!(def["uri"], uri(CELL).as_str());
    assert_eq!(range(&def), (0, 0, 0, 0));
    // Nothing on a comment or empty space.
    assert_eq!(client.at("textDocument/hover", &named, 9, 0), Value::Null);
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn unknown_methods_and_bad_params_are_errors_not_crashes() {
    let mut client = Client::start();
    let r = client.request("textDocument/typeDefinition", json!({}));
    assert_eq!(r.expect_err("an error").code, -32601, "MethodNotFound");
    let r = client.request("$/torpl/nothing", json!({}));
    assert_eq!(r.expect_err("an error").code, -32601, "MethodNotFound");
    let r = client.request("textDocument/hover", json!({ "textDocument": 7 }));
    assert_eq!(r.expect_err("an error").code, -32602, "InvalidParams");
    let r = client.request("textDocument/hover", Value::Null);
    assert_eq!(r.expect_err("an error").code, -32602, "InvalidParams");
    // Malformed notifications and unknown documents are ignored.
    client.notify("textDocument/didOpen", json!({ "textDocument": "x" }));
    client.notify(
        "textDocument/didChange",
        json!({ "textDocument": { "uri": "file:///nowhere.torpl", "version": 2 }, "contentChanges": [ { "text": "" } ] }),
    );
    let hover = client.at("textDocument/hover", "file:///nowhere.torpl", 0, 0);
    assert_eq!(hover, Value::Null);
    // Positions far outside the text clamp; any bytes parse or fail as diagnostics.
    let odd = "untitled:odd";
    let diags = client.open(odd, "MOVE \u{0} EMPTY \"\n\r\nEND END END ))) [[[ ");
    assert!(!diags.is_empty());
    client.at("textDocument/hover", odd, 4_000_000, 4_000_000);
    client.at("textDocument/definition", odd, 0, 2);
    assert_eq!(client.shutdown(), Ended::Exit);
}

#[test]
fn exit_without_shutdown_ends_the_server_too() {
    let client = Client::start();
    client.notify("exit", Value::Null);
    assert_eq!(client.join(), Ended::ExitWithoutShutdown);

    // Requests after shutdown are refused; exit still ends it.
    let mut client = Client::start();
    let r = client.request("shutdown", Value::Null);
    assert_eq!(r.ok(), Some(Value::Null));
    let r = client.request("textDocument/hover", json!({}));
    assert_eq!(r.expect_err("an error").code, -32600, "InvalidRequest");
    client.notify("exit", Value::Null);
    assert_eq!(client.join(), Ended::Exit);
}

#[test]
fn the_uris_are_file_uris_of_the_repository() {
    // The tests above build URIs by hand; this is what they rely on.
    let u = uri(CELL);
    assert!(u.starts_with("file:///"), "{u}");
    assert!(Path::new(&u["file://".len()..]).exists(), "{u}");
    assert!(!u.contains(' ') && !u.contains('%'), "{u}: needs escaping");
}
