//! `torpl lsp` as an editor sees it. Most tests drive the server in-process:
//! a client on one end of `lsp_server::Connection::memory()`, the server on a
//! thread at the other. The tests of `stdio` run the `torpl lsp` binary over
//! real pipes, where the transport's own behaviour (bursts, malformed JSON)
//! shows.

mod basics;
mod concurrency;
mod requests;
mod robustness;
mod stdio;

use lsp_server::{Connection, Message, Notification, Request, RequestId, ResponseError};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::thread::JoinHandle;
use std::time::Duration;
use torpl::lsp::{Ended, serve};

/// How long a test waits for one message before it fails.
pub const WAIT: Duration = Duration::from_secs(120);

pub struct Client {
    pub conn: Connection,
    server: Option<JoinHandle<Ended>>,
    next_id: i32,
    /// Notifications that arrived while waiting for something else.
    pub pending: Vec<Notification>,
}

impl Client {
    /// A server, initialised with `capabilities` as the client's.
    pub fn start_with(capabilities: Value) -> (Client, Value) {
        Client::start_with_options(capabilities, Value::Null)
    }

    pub fn start_with_options(capabilities: Value, options: Value) -> (Client, Value) {
        let (server_end, client_end) = Connection::memory();
        let server = std::thread::spawn(move || serve(server_end));
        let mut client = Client {
            conn: client_end,
            server: Some(server),
            next_id: 0,
            pending: Vec::new(),
        };
        let init = client.request(
            "initialize",
            json!({ "processId": null, "rootUri": null, "capabilities": capabilities,
                    "initializationOptions": options }),
        );
        let result = init.expect("initialize succeeds");
        client.notify("initialized", json!({}));
        (client, result)
    }

    pub fn start() -> Client {
        Client::start_with(json!({})).0
    }

    pub fn send(&self, msg: impl Into<Message>) {
        self.conn
            .sender
            .send(msg.into())
            .expect("the server is running");
    }

    pub fn notify(&self, method: &str, params: Value) {
        self.send(Notification::new(method.to_string(), params));
    }

    /// Sends a request and returns its id, without waiting.
    pub fn send_request(&mut self, method: &str, params: Value) -> RequestId {
        self.next_id += 1;
        let id = RequestId::from(self.next_id);
        self.send(Request::new(id.clone(), method.to_string(), params));
        id
    }

    /// The response to request `id`, keeping notifications for later.
    pub fn response(&mut self, id: &RequestId) -> Result<Value, ResponseError> {
        loop {
            match self.recv() {
                Message::Response(r) if r.id == *id => return r.response_result,
                Message::Response(r) => panic!("a response to another request: {r:?}"),
                Message::Notification(n) => self.pending.push(n),
                // Refresh requests (after a run): answered, nothing else.
                Message::Request(r) => {
                    self.send(lsp_server::Response::new_ok(r.id, Value::Null));
                }
            }
        }
    }

    pub fn request(&mut self, method: &str, params: Value) -> Result<Value, ResponseError> {
        let id = self.send_request(method, params);
        self.response(&id)
    }

    pub fn recv(&self) -> Message {
        self.conn
            .receiver
            .recv_timeout(WAIT)
            .expect("the server answers in time")
    }

    /// The next notification `method`, skipping others.
    pub fn notification(&mut self, method: &str) -> Value {
        if let Some(i) = self.pending.iter().position(|n| n.method == method) {
            return self.pending.remove(i).params;
        }
        loop {
            match self.recv() {
                Message::Notification(n) if n.method == method => return n.params,
                Message::Notification(_) => {}
                Message::Request(r) => {
                    self.send(lsp_server::Response::new_ok(r.id, Value::Null));
                }
                other => panic!("expected `{method}`, got {other:?}"),
            }
        }
    }

    /// The next diagnostics notification published for `uri`.
    pub fn next_published(&mut self, uri: &str) -> Value {
        loop {
            let params = self.notification("textDocument/publishDiagnostics");
            if params["uri"] == uri {
                return params;
            }
        }
    }

    /// Whether the document's last diagnostics are final (`torpl/stats`).
    pub fn settled(&mut self, uri: &str) -> bool {
        let stats = self.request("torpl/stats", Value::Null).expect("stats");
        stats["settled"][uri].as_bool().unwrap_or(true)
    }

    /// The final diagnostics of `uri`: the last ones published once the
    /// document is analysed and verified.
    pub fn diagnostics(&mut self, uri: &str) -> Vec<Value> {
        let mut last = self.next_published(uri);
        loop {
            if self.settled(uri) {
                // Anything published before the stats' answer came with it.
                while let Some(i) = self.pending.iter().position(|n| {
                    n.method == "textDocument/publishDiagnostics" && n.params["uri"] == uri
                }) {
                    last = self.pending.remove(i).params;
                }
                return last["diagnostics"].as_array().cloned().unwrap_or_default();
            }
            last = self.next_published(uri);
        }
    }

    pub fn open(&mut self, uri: &str, text: &str) -> Vec<Value> {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": uri, "languageId": "torpl", "version": 1, "text": text } }),
        );
        self.diagnostics(uri)
    }

    pub fn change(&mut self, uri: &str, version: i32, text: &str) -> Vec<Value> {
        self.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": uri, "version": version }, "contentChanges": [ { "text": text } ] }),
        );
        self.diagnostics(uri)
    }

    pub fn at(&mut self, method: &str, uri: &str, line: u32, character: u32) -> Value {
        let r = self.request(
            method,
            json!({ "textDocument": { "uri": uri }, "position": { "line": line, "character": character } }),
        );
        r.expect("the request succeeds")
    }

    /// Shuts the server down and returns how its thread ended.
    pub fn shutdown(mut self) -> Ended {
        let r = self.request("shutdown", Value::Null);
        assert!(r.is_ok(), "{r:?}");
        self.notify("exit", Value::Null);
        self.join()
    }

    pub fn join(mut self) -> Ended {
        let server = self.server.take().expect("joined once");
        server.join().expect("the server thread does not panic")
    }
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The `file:` URI of a path under the repository (which has no characters
/// that need escaping).
pub fn uri(rel: &str) -> String {
    format!("file://{}", repo().join(rel).display())
}

pub fn read(rel: &str) -> String {
    std::fs::read_to_string(repo().join(rel)).expect("a readable file")
}

/// `v` as pretty JSON with the repository's URI and path shown as `<repo>`,
/// for snapshots that hold on any checkout.
pub fn redacted(v: &Value) -> String {
    let text = serde_json::to_string_pretty(v).expect("JSON");
    text.replace(&format!("file://{}", repo().display()), "file://<repo>")
        .replace(&repo().display().to_string(), "<repo>")
}

/// A snapshot in `tests/snapshots/lsp/`.
#[macro_export]
macro_rules! lsp_snapshot {
    ($name:expr, $value:expr) => {
        insta::with_settings!({ snapshot_path => "../../snapshots/lsp", prepend_module_to_snapshot => false, omit_expression => true }, {
            insta::assert_snapshot!($name, $crate::lsp::redacted(&$value));
        })
    };
}

pub const CELL: &str = "programs/mill-lathe/mill-lathe.cell.toml";
pub const PROGRAM: &str = "programs/mill-lathe/line_service.torpl";

pub fn range(v: &Value) -> (u64, u64, u64, u64) {
    let p = |k: &str, f: &str| v["range"][k][f].as_u64().expect("a position");
    (
        p("start", "line"),
        p("start", "character"),
        p("end", "line"),
        p("end", "character"),
    )
}

/// Applies LSP text edits (UTF-16 positions, ASCII and LF texts only, as the
/// tests' programs are) to `text`.
pub fn apply_edits(text: &str, edits: &[Value]) -> String {
    let offset = |p: &Value| -> usize {
        let line = p["line"].as_u64().expect("line") as usize;
        let character = p["character"].as_u64().expect("character") as usize;
        let start: usize = text.split_inclusive('\n').take(line).map(str::len).sum();
        (start + character).min(text.len())
    };
    let mut spans: Vec<(usize, usize, String)> = edits
        .iter()
        .map(|e| {
            (
                offset(&e["range"]["start"]),
                offset(&e["range"]["end"]),
                e["newText"].as_str().expect("newText").to_string(),
            )
        })
        .collect();
    spans.sort_by_key(|(s, _, _)| std::cmp::Reverse(*s));
    let mut out = text.to_string();
    for (s, e, new) in spans {
        out.replace_range(s..e, &new);
    }
    out
}

/// A directory of its own under the system's temporary directory, removed
/// when the returned guard is dropped (the test's end, or its panic).
pub fn scratch_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("torpl-lsp-{name}-"))
        .tempdir()
        .expect("a scratch directory")
}
