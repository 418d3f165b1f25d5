//! The language server over a real byte stream: an `initialize` request,
//! then the fuzzer's bytes as what the editor sends (headers, bodies, any
//! JSON or none), through the same framing and the same server as
//! `torpl lsp` on standard input. The stream's end is the editor going away;
//! the server must answer or skip every frame and end, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use lsp_server::{Connection, Message};
use std::io::Cursor;
use torpl::lsp::transport::{read_messages, write_messages};

// A Run lens runs `torplPath` (else this process, the fuzzer itself): the
// harness gives it a program that does nothing.
const INITIALIZE: &str = r#"{"jsonrpc":"2.0","id":1,"method":"initialize","params":{"capabilities":{},"initializationOptions":{"torplPath":"/bin/false"}}}"#;
const INITIALIZED: &str = r#"{"jsonrpc":"2.0","method":"initialized","params":{}}"#;

fn framed(body: &str) -> Vec<u8> {
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}

fuzz_target!(|bytes: &[u8]| {
    let mut stream = framed(INITIALIZE);
    stream.extend(framed(INITIALIZED));
    stream.extend_from_slice(bytes);
    let (to_server, from_client) = crossbeam_channel::unbounded::<Message>();
    let (to_client, from_server) = crossbeam_channel::unbounded::<Message>();
    // The whole stream is read before the server starts: the reader's
    // channel is unbounded, and its end (the sender dropped) is the
    // editor's disconnection.
    read_messages(&mut Cursor::new(stream), &to_server, &to_client);
    drop(to_server);
    let writer = std::thread::spawn(move || {
        let mut sink = Vec::new();
        write_messages(&mut sink, &from_server).map(|()| sink.len())
    });
    torpl::lsp::serve(Connection {
        sender: to_client,
        receiver: from_client,
    });
    // Every sender is gone once `serve` returns: the writer ends.
    let written = writer.join().expect("the writer does not panic");
    assert!(written.is_ok());
});
