//! The `torpl lsp` binary over real pipes, as an editor runs it: a burst of
//! changes written at once, and bytes that are no message.

use super::{PROGRAM, WAIT, read, uri};
use serde_json::{Value, json};
use std::io::Write;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};

struct Process {
    child: Child,
    stdin: ChildStdin,
    from_server: Receiver<Value>,
    next_id: i32,
}

fn frame(v: &Value) -> Vec<u8> {
    let body = v.to_string();
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}

impl Process {
    fn start() -> Process {
        let mut child = Command::new(env!("CARGO_BIN_EXE_torpl"))
            .arg("lsp")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("torpl lsp starts");
        let stdin = child.stdin.take().expect("a pipe");
        let stdout = child.stdout.take().expect("a pipe");
        let (tx, from_server) = channel();
        std::thread::spawn(move || {
            let mut input = std::io::BufReader::new(stdout);
            // Raw JSON: a reply with the id `null` is no `lsp_server::Message`.
            while let Ok(Some(Ok(body))) = torpl::lsp::transport::read_body(&mut input) {
                let v: Value = serde_json::from_slice(&body).expect("the server writes JSON");
                if tx.send(v).is_err() {
                    break;
                }
            }
        });
        let mut p = Process {
            child,
            stdin,
            from_server,
            next_id: 0,
        };
        let r = p.request("initialize", json!({ "capabilities": {} }));
        assert!(r["result"]["capabilities"].is_object(), "{r}");
        p.write(&frame(
            &json!({ "jsonrpc": "2.0", "method": "initialized", "params": {} }),
        ));
        p
    }

    fn write(&mut self, bytes: &[u8]) {
        self.stdin.write_all(bytes).expect("the server reads");
        self.stdin.flush().expect("the server reads");
    }

    fn recv(&self) -> Value {
        self.from_server
            .recv_timeout(WAIT)
            .expect("the server answers")
    }

    /// Sends a request; returns its raw response (notifications skipped).
    fn request(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        self.write(&frame(
            &json!({ "jsonrpc": "2.0", "id": id, "method": method, "params": params }),
        ));
        loop {
            let v = self.recv();
            if v["id"] == id {
                return v;
            }
        }
    }

    fn notification_frame(method: &str, params: Value) -> Vec<u8> {
        frame(&json!({ "jsonrpc": "2.0", "method": method, "params": params }))
    }

    /// The document's counts once it is settled: a stats request comes
    /// after every message written before it, so a settled document's newest
    /// text is analysed and verified.
    fn settled(&mut self, uri: &str) -> Value {
        loop {
            let stats = self.request("torpl/stats", Value::Null);
            if stats["result"]["settled"][uri] == true {
                return stats["result"]["documents"][uri].clone();
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }

    fn stop(mut self) {
        let r = self.request("shutdown", Value::Null);
        assert!(r.get("error").is_none(), "{r}");
        self.write(&Self::notification_frame("exit", Value::Null));
        let status = self.child.wait().expect("the server exits");
        assert!(status.success(), "{status:?}");
    }
}

#[test]
fn a_burst_of_twenty_changes_is_checked_a_few_times_not_twenty() {
    let mut p = Process::start();
    let u = uri(PROGRAM);
    let text = read(PROGRAM);
    p.write(&Process::notification_frame(
        "textDocument/didOpen",
        json!({ "textDocument": { "uri": u, "languageId": "torpl", "version": 1, "text": text } }),
    ));
    let before = p.settled(&u);
    assert_eq!(before["checks"], 1, "{before}");
    assert_eq!(before["verifications"], 1, "{before}");
    // Twenty keystrokes in one write.
    let mut burst = Vec::new();
    for version in 2..=21 {
        let edited = format!("{text}#{}\n", "x".repeat(version));
        burst.extend(Process::notification_frame(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": u, "version": version }, "contentChanges": [ { "text": edited } ] }),
        ));
    }
    p.write(&burst);
    let after = p.settled(&u);
    let checks = after["checks"].as_u64().expect("checks") - 1;
    let verifications = after["verifications"].as_u64().expect("verifications") - 1;
    eprintln!("20 changes in one write: {checks} static checks, {verifications} verification");
    // The first change is checked at once and the rest merged: one or two
    // checks. On a loaded machine the server's reader can stop for longer
    // than the checker's QUIET (5 ms) in the middle of the burst, which
    // splits it once more (seen once in CI with the test suite running).
    assert!(
        (1..=3).contains(&checks),
        "{checks} checks for 20 changes: {after}"
    );
    assert_eq!(verifications, 1, "{after}");
    p.stop();
}

#[test]
fn malformed_json_is_answered_and_the_server_goes_on() {
    let mut p = Process::start();
    // Not JSON: ParseError, id null.
    p.write(b"Content-Length: 9\r\n\r\n{\"id\": 1,");
    let r = p.recv();
    assert_eq!(r["error"]["code"], -32700, "{r}");
    assert_eq!(r["id"], Value::Null, "{r}");
    // JSON, but no message: InvalidRequest, with the id it had.
    p.write(&frame(&json!({ "id": 7, "jsonrpc": "2.0" })));
    let r = p.recv();
    assert_eq!(r["error"]["code"], -32600, "{r}");
    assert_eq!(r["id"], 7, "{r}");
    p.write(&frame(&json!([1, 2, 3])));
    let r = p.recv();
    assert_eq!(r["error"]["code"], -32600, "{r}");
    // A header block without Content-Length is skipped.
    p.write(b"Content-Type: nothing\r\n\r\n");
    // An unknown method, and a request on a document never opened.
    let r = p.request("torpl/unknown", json!({}));
    assert_eq!(r["error"]["code"], -32601, "{r}");
    let r = p.request(
        "textDocument/hover",
        json!({ "textDocument": { "uri": "file:///nowhere.torpl" }, "position": { "line": 0, "character": 0 } }),
    );
    assert_eq!(r["result"], Value::Null, "{r}");
    p.stop();
}
