//! `torpl lsp` as an editor feels it, through the server's own message loop
//! (in-process, over `Connection::memory()`):
//!
//! - a keystroke in the mill-lathe program (the paper's loop) to its static
//!   diagnostics (syntax, names, lints), and to its verified diagnostics
//!   (after the 75 ms debounce);
//! - on a 5,000-line program of the mill-lathe cell: a one-character edit to
//!   its static diagnostics, a completion after `MOVE EMPTY TO `, the static
//!   check alone, its whole parse against the incremental reparse of that
//!   edit, and its verification alone;
//! - a hover on one document while another (the paper's loop on a 10-machine
//!   line, over a second) verifies;
//! - the memory of a `torpl lsp` process holding 50 open documents (printed,
//!   not timed).

use criterion::{Criterion, criterion_group, criterion_main};
use lsp_server::{Connection, Message, Notification, Request, RequestId};
use serde_json::{Value, json};
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use torpl::cell::ring::ring_cell_text;

const PROGRAM: &str = "programs/mill-lathe/line_service.torpl";

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The paper's loop body repeated in LOOP blocks until the program has
/// `lines` lines, with the mill-lathe cell.
fn generated_program(lines: usize) -> String {
    let mut s = String::from(
        "PROGRAM generated\nCELL \"mill-lathe.cell.toml\"\nMOVE EMPTY FROM parking TO M[0]\n",
    );
    let body = "  FOR i = 0 TO N\n    IF M[i] EQ READY AND M[i+1] EQ FREE THEN  # serve device i\n      MOVE EMPTY TO M[i]\n      PICKUP part AT M[i]\n      MOVE HOLDING part TO M[i+1]\n      PLACE part ON M[i+1]\n      START M[i+1]\n    END IF\n  END FOR\n  SELECT j IN 0..N NEAREST WHERE M[j] EQ READY AND M[j+1] EQ FREE\n    PICK-AND-PLACE part FROM M[j] TO M[j+1]\n  END SELECT\n";
    while s.lines().count() + body.lines().count() + 2 <= lines {
        s.push_str("LOOP\n");
        s.push_str(body);
        s.push_str("END LOOP\n");
    }
    s
}

struct Client {
    conn: Connection,
    next_id: i32,
}

impl Client {
    fn start() -> (Client, std::thread::JoinHandle<torpl::lsp::Ended>) {
        let (server_end, conn) = Connection::memory();
        let server = std::thread::spawn(move || torpl::lsp::serve(server_end));
        let mut c = Client { conn, next_id: 0 };
        c.request("initialize", json!({ "capabilities": {} }));
        c.notify("initialized", json!({}));
        (c, server)
    }

    fn recv(&self) -> Message {
        self.conn
            .receiver
            .recv_timeout(Duration::from_secs(120))
            .expect("the server answers")
    }

    fn notify(&self, method: &str, params: Value) {
        self.conn
            .sender
            .send(Notification::new(method.to_string(), params).into())
            .expect("the server runs");
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = RequestId::from(self.next_id);
        self.conn
            .sender
            .send(Request::new(id.clone(), method.to_string(), params).into())
            .expect("the server runs");
        loop {
            if let Message::Response(r) = self.recv()
                && r.id == id
            {
                return r.response_result.unwrap_or_default();
            }
        }
    }

    /// The next diagnostics of `uri`: their codes.
    fn published(&self, uri: &str) -> Vec<String> {
        loop {
            if let Message::Notification(n) = self.recv()
                && n.method == "textDocument/publishDiagnostics"
                && n.params["uri"] == uri
            {
                let list = n.params["diagnostics"]
                    .as_array()
                    .cloned()
                    .unwrap_or_default();
                return list
                    .iter()
                    .map(|d| d["code"].as_str().unwrap_or("").to_string())
                    .collect();
            }
        }
    }

    fn settled(&mut self, uri: &str) -> bool {
        self.request("torpl/stats", Value::Null)["settled"][uri] == true
    }

    fn open(&self, uri: &str, text: &str) {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": uri, "languageId": "torpl", "version": 1, "text": text } }),
        );
    }

    fn change(&self, uri: &str, version: i32, text: &str) {
        self.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": uri, "version": version }, "contentChanges": [ { "text": text } ] }),
        );
    }

    /// Waits until `uri`'s diagnostics are final.
    fn wait_settled(&mut self, uri: &str) {
        while !self.settled(uri) {
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn stop(mut self, server: std::thread::JoinHandle<torpl::lsp::Ended>) {
        self.request("shutdown", Value::Null);
        self.notify("exit", Value::Null);
        server.join().expect("the server ends");
    }
}

fn keystrokes(c: &mut Criterion) {
    let path = repo().join(PROGRAM);
    let uri = format!("file://{}", path.display());
    let text = std::fs::read_to_string(&path).expect("the mill-lathe program");
    let (mut client, server) = Client::start();
    client.open(&uri, &text);
    client.wait_settled(&uri);
    let mut version = 1;
    c.bench_function("lsp/didChange to static diagnostics (mill-lathe)", |b| {
        b.iter(|| {
            version += 1;
            let edited = format!("{text}#{}\n", "x".repeat(version as usize % 16));
            client.change(&uri, version, &edited);
            assert!(client.published(&uri).is_empty());
        })
    });
    client.wait_settled(&uri);
    let mut group = c.benchmark_group("lsp");
    group.sample_size(20);
    group.bench_function(
        "didChange to verified diagnostics (mill-lathe, 75 ms debounce included)",
        |b| {
            b.iter(|| {
                version += 1;
                let edited = format!("{text}#{}\n", "x".repeat(version as usize % 16));
                client.change(&uri, version, &edited);
                // The static diagnostics, then the verified ones.
                client.published(&uri);
                client.published(&uri);
            })
        },
    );
    group.finish();
    client.stop(server);
}

fn five_thousand_lines(c: &mut Criterion) {
    let text = generated_program(5_000);
    let lines = text.lines().count();
    let uri = format!(
        "file://{}",
        repo()
            .join("programs/mill-lathe/bench_5000.torpl")
            .display()
    );
    let (mut client, server) = Client::start();
    client.open(&uri, &text);
    client.wait_settled(&uri);
    let mut group = c.benchmark_group(format!("lsp/{lines}-line program"));
    group.sample_size(30);
    let mut version = 1;
    // One character typed at the end, then taken back.
    group.bench_function("one-character edit to static diagnostics", |b| {
        b.iter(|| {
            version += 1;
            let edited = if version % 2 == 0 {
                format!("{text}#")
            } else {
                text.clone()
            };
            client.change(&uri, version, &edited);
            let codes = client.published(&uri);
            assert!(codes.iter().all(|c| c == "W0003"), "{codes:?}");
        })
    });
    // Completion after `MOVE EMPTY TO ` on a last line.
    version += 1;
    let typing = format!("{text}MOVE EMPTY TO ");
    client.change(&uri, version, &typing);
    client.wait_settled(&uri);
    let position = json!({ "line": typing.lines().count() - 1, "character": 14 });
    group.bench_function("completion after MOVE EMPTY TO", |b| {
        b.iter(|| {
            let r = client.request(
                "textDocument/completion",
                json!({ "textDocument": { "uri": uri }, "position": position }),
            );
            assert!(r["items"].as_array().is_some_and(|i| i.len() > 4));
        })
    });
    client.stop(server);
    // The static check alone, as the checker thread runs it (without the
    // server's 2 ms wait for a newer text and its conversion to the protocol).
    let path = repo().join("programs/mill-lathe/bench_5000.torpl");
    group.bench_function("static check alone (parse, names, lints)", |b| {
        b.iter(|| {
            let mut files = torpl::diag::Files::new();
            let mut cells = torpl::driver::input::Cells::default();
            let loaded =
                torpl::driver::input::load_text(&mut files, path.display().to_string(), &text);
            torpl::driver::check::check_program_static(&mut files, &mut cells, &path, &loaded)
                .diagnostics
                .len()
        })
    });
    // The parse alone: the whole file, and the incremental reparse of the
    // one-character edit above (torpl::syntax::reparse).
    let file = torpl::diag::FileId(0);
    let parsed = torpl::syntax::parse(file, &text);
    let edited = format!("{text}#");
    assert!(torpl::syntax::reparse::is_incremental(
        file, &text, &parsed, &edited
    ));
    group.bench_function("parse of the whole file", |b| {
        b.iter(|| torpl::syntax::parse(file, &edited).program.body.len())
    });
    group.bench_function("incremental reparse of a one-character edit", |b| {
        b.iter(|| {
            torpl::syntax::reparse::reparse(file, &text, &parsed, &edited)
                .program
                .body
                .len()
        })
    });
    // Verification alone, as the verifier thread runs it.
    let cell_path = repo().join("programs/mill-lathe/mill-lathe.cell.toml");
    let cell = torpl::cell::parse(
        torpl::diag::FileId(1),
        &std::fs::read_to_string(cell_path).expect("the cell"),
    )
    .expect("a valid cell");
    let parse = torpl::syntax::parse(torpl::diag::FileId(0), &text);
    let started = Instant::now();
    let diags = torpl::driver::check::verify_program(
        torpl::diag::FileId(0),
        &text,
        &parse,
        &cell,
        torpl::verify::Budget::default(),
    );
    println!(
        "{lines}-line program: verified in {:.1} ms ({} diagnostics)",
        started.elapsed().as_secs_f64() * 1e3,
        diags.len()
    );
    group.bench_function("verification", |b| {
        b.iter(|| {
            torpl::driver::check::verify_program(
                torpl::diag::FileId(0),
                &text,
                &parse,
                &cell,
                torpl::verify::Budget::default(),
            )
        })
    });
    group.finish();
}

/// The paper's loop program on a ring line (scan policy).
const PAPER: &str = include_str!("../tests/programs/paper_loop_on_a_ring.torpl");

fn hover_during_verification(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("torpl-bench-lsp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let tooling: Vec<f64> = (0..10).map(|i| 30.0 + 7.0 * i as f64).collect();
    std::fs::write(
        dir.join("ring.cell.toml"),
        ring_cell_text("ring", &tooling, &[]),
    )
    .expect("the cell");
    let ring = format!("file://{}", dir.join("ten.torpl").display());
    let program = format!("file://{}", repo().join(PROGRAM).display());
    let (mut client, server) = Client::start();
    client.open(
        &program,
        &std::fs::read_to_string(repo().join(PROGRAM)).expect("text"),
    );
    client.wait_settled(&program);
    client.open(&ring, PAPER);
    client.wait_settled(&ring);
    let mut version = 1;
    let hover =
        json!({ "textDocument": { "uri": program }, "position": { "line": 5, "character": 28 } });
    let mut group = c.benchmark_group("lsp");
    group.sample_size(20);
    group.bench_function("hover while a 10-machine line verifies", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if client.settled(&ring) {
                    // Start another verification: a new text, the debounce.
                    version += 1;
                    client.change(&ring, version, &format!("{PAPER}#{version}\n"));
                    std::thread::sleep(torpl::lsp::DEBOUNCE + Duration::from_millis(30));
                }
                let started = Instant::now();
                let r = client.request("textDocument/hover", hover.clone());
                total += started.elapsed();
                assert!(r["contents"].is_object());
            }
            total
        })
    });
    group.finish();
    client.stop(server);
}

/// `VmRSS` and `VmHWM` of a process, in MiB.
fn memory_of(pid: u32) -> (f64, f64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map_or(f64::NAN, |kb| kb / 1024.0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn frame(v: &Value) -> Vec<u8> {
    let body = v.to_string();
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}

/// The memory of `torpl lsp` with 50 open documents of `text` (printed).
fn memory_with_fifty(name: &str, text: &str) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_torpl"))
        .arg("lsp")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("torpl lsp starts");
    let mut stdin = child.stdin.take().expect("a pipe");
    let stdout = child.stdout.take().expect("a pipe");
    let (tx, rx) = std::sync::mpsc::channel::<Value>();
    std::thread::spawn(move || {
        let mut input = std::io::BufReader::new(stdout);
        while let Ok(Some(Ok(body))) = torpl::lsp::transport::read_body(&mut input) {
            if let Ok(v) = serde_json::from_slice(&body)
                && tx.send(v).is_err()
            {
                break;
            }
        }
    });
    let mut id = 0;
    let mut request = |stdin: &mut std::process::ChildStdin, method: &str, params: Value| {
        id += 1;
        stdin
            .write_all(&frame(
                &json!({ "jsonrpc": "2.0", "id": id, "method": method, "params": params }),
            ))
            .expect("the server reads");
        loop {
            let v = rx
                .recv_timeout(Duration::from_secs(120))
                .expect("an answer");
            if v["id"] == id {
                return v;
            }
        }
    };
    request(&mut stdin, "initialize", json!({ "capabilities": {} }));
    let (idle, _) = memory_of(child.id());
    let uris: Vec<String> = (0..50)
        .map(|i| {
            format!(
                "file://{}",
                repo()
                    .join(format!("programs/mill-lathe/open_{i}.torpl"))
                    .display()
            )
        })
        .collect();
    for u in &uris {
        let open = json!({ "jsonrpc": "2.0", "method": "textDocument/didOpen",
            "params": { "textDocument": { "uri": u, "languageId": "torpl", "version": 1, "text": text } } });
        stdin.write_all(&frame(&open)).expect("the server reads");
    }
    loop {
        let stats = request(&mut stdin, "torpl/stats", Value::Null);
        if uris.iter().all(|u| stats["result"]["settled"][u] == true) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let (rss, peak) = memory_of(child.id());
    println!(
        "memory of torpl lsp: {idle:.1} MiB after initialize; 50 open documents ({name}, {} bytes each): {rss:.1} MiB resident, peak {peak:.1} MiB",
        text.len()
    );
    request(&mut stdin, "shutdown", Value::Null);
    let _ = stdin.write_all(&frame(&json!({ "jsonrpc": "2.0", "method": "exit" })));
    let _ = child.wait();
}

fn memory(_c: &mut Criterion) {
    let mill_lathe = std::fs::read_to_string(repo().join(PROGRAM)).expect("the program");
    memory_with_fifty("the mill-lathe program", &mill_lathe);
    memory_with_fifty("the 5,000-line program", &generated_program(5_000));
}

criterion_group!(
    benches,
    keystrokes,
    five_thousand_lines,
    hover_during_verification,
    memory
);
criterion_main!(benches);
