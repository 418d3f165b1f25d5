//! The server's standard input and output: the protocol's framing
//! (`Content-Length` headers) over them, as two threads and two unbounded
//! channels.
//!
//! `lsp_server::Connection::stdio()` is not used, for two reasons. Its reader
//! ends the connection on the first message that is not JSON (the server then
//! exits), where the protocol asks for an error reply (`ParseError`, id
//! `null`) and for the server to go on. And its channels have no capacity, so
//! that `is_empty()` is always true and the server cannot tell that a burst of
//! messages is waiting. Here a body that is not JSON gets `ParseError`, a JSON
//! value that is no message gets `InvalidRequest` (with its id when it has
//! one), a header block without `Content-Length` is skipped, and reading goes
//! on with the next message.

use crossbeam_channel::{Receiver, Sender, unbounded};
use lsp_server::{Connection, Message};
use std::io::{self, BufRead, Read, Write};
use std::thread::JoinHandle;

/// The largest message body read; a larger one is skipped with an error
/// reply. Documents are at most 16 MiB (E0201), JSON escapes can double that.
const MAX_BODY: usize = 64 * 1024 * 1024;

/// The transport's two threads.
pub struct IoThreads {
    reader: JoinHandle<()>,
    writer: JoinHandle<io::Result<()>>,
}

impl IoThreads {
    /// Waits for both threads: the writer ends once every sender of the
    /// connection is dropped, the reader at the end of its input or `exit`.
    pub fn join(self) -> io::Result<()> {
        let written = self.writer.join();
        // The reader may still block on standard input after `exit` if the
        // client keeps it open; it holds nothing, so it is left to the
        // process's end rather than waited for.
        drop(self.reader);
        written.unwrap_or_else(|_| Err(io::Error::other("the writer thread panicked")))
    }
}

/// A connection over standard input and output.
pub fn stdio() -> (Connection, IoThreads) {
    let (to_server, from_client) = unbounded::<Message>();
    let (to_client, from_server) = unbounded::<Message>();
    let errors = to_client.clone();
    let reader = std::thread::Builder::new()
        .name("torpl-lsp-reader".into())
        .spawn(move || {
            let stdin = io::stdin();
            read_messages(&mut stdin.lock(), &to_server, &errors);
        });
    let writer = std::thread::Builder::new()
        .name("torpl-lsp-writer".into())
        .spawn(move || write_messages(&mut io::stdout().lock(), &from_server));
    // Without these two threads there is no server; the process cannot go
    // on, so failing to start them is the one panic here.
    let reader = reader.expect("the reader thread starts");
    let writer = writer.expect("the writer thread starts");
    let connection = Connection {
        sender: to_client,
        receiver: from_client,
    };
    (connection, IoThreads { reader, writer })
}

/// Writes each message with its header until every sender is dropped. A
/// response whose id is the empty string is an error reply to a message that
/// had no usable id: it is written with the id `null`, as JSON-RPC asks.
pub fn write_messages(out: &mut impl Write, messages: &Receiver<Message>) -> io::Result<()> {
    let no_id = lsp_server::RequestId::from(String::new());
    for msg in messages {
        match &msg {
            Message::Response(r) if r.id == no_id => {
                let mut value = serde_json::to_value(r).map_err(io::Error::other)?;
                value["id"] = serde_json::Value::Null;
                value["jsonrpc"] = "2.0".into();
                let text = value.to_string();
                write!(out, "Content-Length: {}\r\n\r\n{text}", text.len())?;
                out.flush()?;
            }
            _ => msg.write(out)?,
        }
    }
    Ok(())
}

/// What one framed message turned out to be.
#[derive(Debug)]
pub enum Frame {
    Message(Message),
    /// An error reply to send for a body that was no message.
    Invalid(Message),
    /// A header block without a usable `Content-Length`: skipped.
    Skipped(String),
}

/// Reads messages and sends them to the server until the input ends, the
/// server goes away, or `exit` is read. Bad messages are answered on
/// `errors` (the writer's channel) and reading goes on.
pub fn read_messages(input: &mut impl BufRead, server: &Sender<Message>, errors: &Sender<Message>) {
    loop {
        let frame = match read_frame(input) {
            Ok(Some(f)) => f,
            Ok(None) | Err(_) => return,
        };
        match frame {
            Frame::Message(msg) => {
                let exit = matches!(&msg, Message::Notification(n) if n.method == "exit");
                if server.send(msg).is_err() || exit {
                    return;
                }
            }
            Frame::Invalid(reply) => {
                let _ = errors.send(reply);
            }
            Frame::Skipped(why) => eprintln!("torpl lsp: {why}"),
        }
    }
}

/// Reads one header block and its body. `Ok(None)` at the end of the input;
/// `Err` only when the input itself fails.
pub fn read_frame(input: &mut impl BufRead) -> io::Result<Option<Frame>> {
    Ok(match read_body(input)? {
        None => None,
        Some(Ok(body)) => Some(parse_body(&body)),
        Some(Err(frame)) => Some(frame),
    })
}

/// Reads one header block and the bytes of its body, or what to do instead
/// (skip a header block, answer a body too large).
pub fn read_body(input: &mut impl BufRead) -> io::Result<Option<Result<Vec<u8>, Frame>>> {
    let mut length: Option<usize> = None;
    let mut bad_header = None;
    let mut line = String::new();
    let mut any = false;
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            return Ok(None);
        }
        let header = line.trim_end_matches(['\r', '\n']);
        if header.is_empty() {
            if any {
                break;
            }
            // Blank lines between messages.
            continue;
        }
        any = true;
        match header.split_once(':') {
            Some((name, value)) if name.trim().eq_ignore_ascii_case("Content-Length") => {
                match value.trim().parse::<usize>() {
                    Ok(n) => length = Some(n),
                    Err(_) => bad_header = Some(header.to_string()),
                }
            }
            Some(_) => {}
            None => bad_header = Some(header.to_string()),
        }
    }
    let Some(length) = length else {
        let why = bad_header.unwrap_or_else(|| "a header without Content-Length".to_string());
        return Ok(Some(Err(Frame::Skipped(format!(
            "skipped a message: {why}"
        )))));
    };
    if length > MAX_BODY {
        io::copy(&mut input.take(length as u64), &mut io::sink())?;
        return Ok(Some(Err(Frame::Invalid(error_reply(
            serde_json::Value::Null,
            lsp_server::ErrorCode::InvalidRequest,
            format!("a message of {length} bytes: at most {MAX_BODY} are read"),
        )))));
    }
    let mut body = vec![0; length];
    input.read_exact(&mut body)?;
    Ok(Some(Ok(body)))
}

/// A body as a message, or the error reply it deserves.
fn parse_body(body: &[u8]) -> Frame {
    let value: serde_json::Value = match serde_json::from_slice(body) {
        Ok(v) => v,
        Err(e) => {
            return Frame::Invalid(error_reply(
                serde_json::Value::Null,
                lsp_server::ErrorCode::ParseError,
                format!("the message is not JSON: {e}"),
            ));
        }
    };
    let id = value.get("id").cloned().unwrap_or_default();
    match serde_json::from_value::<Message>(value) {
        Ok(msg) => Frame::Message(msg),
        Err(e) => Frame::Invalid(error_reply(
            id,
            lsp_server::ErrorCode::InvalidRequest,
            format!("the message is no JSON-RPC request, notification or response: {e}"),
        )),
    }
}

/// A JSON-RPC error response to a message whose id is `id`. An id that is
/// neither a number nor a string (or none) is answered with the id `null`,
/// which `lsp_server::Response` cannot carry: the reply gets the empty string
/// id, and [`write_messages`] writes `null` for it.
fn error_reply(id: serde_json::Value, code: lsp_server::ErrorCode, message: String) -> Message {
    let id = serde_json::from_value::<lsp_server::RequestId>(id)
        .unwrap_or_else(|_| lsp_server::RequestId::from(String::new()));
    Message::Response(lsp_server::Response::new_err(id, code as i32, message))
}
