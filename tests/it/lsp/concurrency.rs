//! The main loop stays free while a verification runs: requests on other
//! documents are answered at once, a newer text cancels a stale verification,
//! `$/cancelRequest` is honoured, and every publish carries its version.

use super::{Client, PROGRAM, read, scratch_dir, uri};
use serde_json::{Value, json};
use std::time::{Duration, Instant};
use torpl::cell::ring::ring_cell_text;

/// The paper's loop program (the scan policy).
const PAPER: &str = include_str!("../../programs/paper_loop_on_a_ring.torpl");

/// A 10-machine ring line and the paper's program on it, whose verification
/// explores about 530,000 states (over a second). The directory lives as
/// long as the returned guard.
fn ten_machines(name: &str) -> (tempfile::TempDir, String) {
    let dir = scratch_dir(name);
    let tooling: Vec<f64> = (0..10).map(|i| 30.0 + 7.0 * i as f64).collect();
    std::fs::write(
        dir.path().join("ring.cell.toml"),
        ring_cell_text("ring", &tooling, &[]),
    )
    .expect("the cell is written");
    let uri = format!("file://{}", dir.path().join("ten.torpl").display());
    (dir, uri)
}

#[test]
fn a_hover_is_answered_while_another_document_verifies() {
    let mut client = Client::start();
    let program = uri(PROGRAM);
    client.open(&program, &read(PROGRAM));
    let (_dir, ten) = ten_machines("blocking");
    client.notify(
        "textDocument/didOpen",
        json!({ "textDocument": { "uri": ten, "languageId": "torpl", "version": 1, "text": PAPER } }),
    );
    let first = client.next_published(&ten);
    assert_eq!(first["version"], 1);
    assert_eq!(first["diagnostics"], json!([]), "the static check");
    // The debounce passes and the verification starts.
    std::thread::sleep(torpl::lsp::DEBOUNCE + Duration::from_millis(150));
    assert!(!client.settled(&ten), "the verification runs");
    let started = Instant::now();
    let hover = client.at("textDocument/hover", &program, 5, 28);
    let took = started.elapsed();
    assert!(
        hover["contents"]["value"]
            .as_str()
            .is_some_and(|v| v.contains("**I**: feeder")),
        "{hover}"
    );
    assert!(
        !client.settled(&ten),
        "still verifying when the hover came back"
    );
    // 50 ms is the aim (the bench measures it); this bound only catches a
    // hover that waits for the verification (over a second).
    assert!(took < Duration::from_millis(500), "the hover took {took:?}");
    let verified = client.next_published(&ten);
    assert_eq!(verified["version"], 1);
    assert_eq!(verified["diagnostics"], json!([]), "proved safe");
    let stats = client.request("torpl/stats", Value::Null).expect("stats");
    assert_eq!(stats["documents"][&ten]["verifications"], 1);
    client.shutdown();
}

#[test]
fn a_newer_text_cancels_the_stale_verification() {
    let mut client = Client::start();
    let (_dir, ten) = ten_machines("cancel");
    client.notify(
        "textDocument/didOpen",
        json!({ "textDocument": { "uri": ten, "languageId": "torpl", "version": 1, "text": PAPER } }),
    );
    client.next_published(&ten);
    std::thread::sleep(torpl::lsp::DEBOUNCE + Duration::from_millis(150));
    assert!(!client.settled(&ten), "the verification runs");
    // An edit that breaks the program: its verification is short.
    let broken = PAPER.replace("FROM parking", "FROM parkng");
    let started = Instant::now();
    let diags = client.change(&ten, 2, &broken);
    assert_eq!(diags[0]["code"], "E1002");
    // The stale verification stops within a few thousand states, and says so.
    let stats = loop {
        let stats = client.request("torpl/stats", Value::Null).expect("stats");
        if stats["documents"][&ten]["cancelled"] == 1 || started.elapsed() > Duration::from_secs(5)
        {
            break stats;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let doc = &stats["documents"][&ten];
    assert_eq!(doc["cancelled"], 1, "{stats:#}");
    assert_eq!(doc["verifications"], 0, "{stats:#}");
    assert!(
        started.elapsed() < Duration::from_secs(1),
        "{:?}",
        started.elapsed()
    );
    client.shutdown();
}

#[test]
fn cancel_request_answers_a_pending_request() {
    let (mut client, _) = Client::start_with_options(
        json!({}),
        json!({ "torplPath": env!("CARGO_BIN_EXE_torpl") }),
    );
    let u = uri(PROGRAM);
    client.open(&u, &read(PROGRAM));
    // A run takes seconds: cancel it.
    let id = client.send_request(
        "workspace/executeCommand",
        json!({ "command": "torpl.run", "arguments": [u] }),
    );
    client.notify("$/cancelRequest", json!({ "id": id }));
    let r = client.response(&id);
    assert_eq!(r.expect_err("canceled").code, -32800, "RequestCanceled");
    // The server goes on.
    let hover = client.at("textDocument/hover", &u, 5, 28);
    assert!(hover.is_object());
    // Cancelling what was answered already, or was never sent, is ignored.
    client.notify("$/cancelRequest", json!({ "id": 999 }));
    client.notify("$/cancelRequest", json!({ "id": id }));
    client.shutdown();
}

#[test]
fn publishes_carry_their_version_and_stale_ones_are_dropped() {
    let mut client = Client::start();
    let u = uri("programs/mill-lathe/versions.torpl");
    let good = read(PROGRAM);
    client.open(&u, &good);
    for version in 2..=30 {
        let text = if version % 2 == 0 {
            good.replace("parking", "parkng")
        } else {
            good.clone()
        };
        client.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": u, "version": version }, "contentChanges": [ { "text": text } ] }),
        );
    }
    let mut versions = Vec::new();
    loop {
        let p = client.next_published(&u);
        let v = p["version"].as_i64().expect("a version");
        versions.push(v);
        if v == 30 && client.settled(&u) {
            assert_eq!(p["diagnostics"][0]["code"], "E1002");
            break;
        }
    }
    assert!(versions.windows(2).all(|w| w[0] <= w[1]), "{versions:?}");
    assert!(
        versions.len() < 29 * 2,
        "stale checks are not published: {versions:?}"
    );
    client.shutdown();
}
