//! `torpl lsp`: the language server. This module is the main loop: the
//! initialisation handshake, the store of open documents, and the dispatch of
//! each message. The loop itself only reads messages and hands work out (see
//! [`worker`]): static checks to the checker thread, verification to the
//! verifier thread once a document's edits pause for [`DEBOUNCE`], requests to
//! the request pool with a snapshot of the document's last analysis.
//!
//! Only this module and its children see protocol types (`gen_lsp_types`,
//! `lsp_server`); they call the same pipeline as `torpl check` and `torpl fmt`
//! ([`crate::driver`]) and translate its results. The server runs on whatever
//! [`Connection`] it is given: standard input and output for `torpl lsp`
//! ([`transport`]), an in-memory pair in the tests and the benchmarks.
//!
//! Versions: every analysis and verification is of one version of a
//! document's text. Diagnostics are published with that version, and a result
//! that arrives after a newer version is dropped. A request on a document
//! whose newest text is not analysed yet waits for that analysis (a static
//! check: milliseconds), never for a verification.

mod analysis;
mod code_actions;
mod code_lens;
mod completion;
mod definition;
mod diagnostics;
mod folding;
mod formatting;
mod hover;
mod inlay_hints;
pub mod line_index;
mod lookup;
mod references;
mod scope;
mod semantic_tokens;
mod signature_help;
mod symbols;
pub mod transport;
mod uri;
mod worker;

use crate::diag::Files;
use analysis::{Analysis, Verified};
use crossbeam_channel::{Receiver, Sender, select, unbounded};
use line_index::{Encoding, LineIndex};
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, RequestId, Response};
use serde_json::{Value, json};
use std::collections::{BTreeSet, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use worker::{CheckJob, Event, Task, VerifyJob, Workers};

/// How long a document's text must stay unchanged before it is verified.
pub const DEBOUNCE: Duration = Duration::from_millis(75);

/// How the server ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ended {
    /// `exit` after `shutdown`: the process should exit with 0.
    Exit,
    /// `exit` without `shutdown` first: the process should exit with 1.
    ExitWithoutShutdown,
    /// The client closed the connection without `exit`.
    Disconnected,
}

/// Serves one editor on standard input and output until it sends `exit` or
/// goes away, then joins the transport's threads.
pub fn serve_stdio() -> Ended {
    let (connection, io_threads) = transport::stdio();
    // `serve` takes the connection and drops it when it returns: the writer
    // thread ends only once every sender is gone, so the join comes after.
    let ended = serve(connection);
    if let Err(e) = io_threads.join() {
        eprintln!("torpl lsp: {e}");
    }
    ended
}

/// Serves one client on `connection` until it sends `exit` or goes away.
/// Takes the connection by value: it is dropped on return, which lets the
/// transport's writer thread end (join the IO threads after this returns).
pub fn serve(connection: Connection) -> Ended {
    let client = match initialize(&connection) {
        Ok(client) => client,
        Err(ended) => return ended,
    };
    let (events_tx, events) = unbounded();
    let workers = Workers::start(client.encoding, events_tx.clone());
    let mut server = Server {
        sender: connection.sender.clone(),
        client: Arc::new(client),
        docs: HashMap::new(),
        workers,
        events,
        events_tx,
        in_flight: HashMap::new(),
        shared: Arc::new(Shared::default()),
        next_request: 0,
        shut_down: false,
        stats: Stats::default(),
    };
    let ended = server.run(&connection.receiver);
    for doc in server.docs.values() {
        doc.cancel_verification();
    }
    server.workers.join();
    ended
}

/// What the client said about itself at initialisation.
pub struct Client {
    pub encoding: Encoding,
    /// Completion items may be snippets (`${1:name}`).
    pub snippets: bool,
    /// The client takes `workspace/codeLens/refresh` and `workspace/inlayHint/refresh`.
    pub refresh_code_lens: bool,
    pub refresh_inlay_hints: bool,
    /// The `torpl` binary that a Run lens runs: `initializationOptions.torplPath`,
    /// else this process's own executable.
    pub torpl: Option<std::path::PathBuf>,
}

/// State shared with the request threads.
#[derive(Default)]
pub struct Shared {
    /// The last semantic tokens sent for each document, for deltas.
    pub tokens: Mutex<HashMap<String, (String, Vec<u32>)>>,
    /// The last run of each document, for code lenses and inlay hints.
    pub runs: Mutex<HashMap<String, Arc<code_lens::RunSummary>>>,
}

/// What the request handlers see of a document: its last analysis and, when
/// it is of the same version, its verification.
pub struct Snapshot {
    pub uri: String,
    pub client: Arc<Client>,
    pub analysis: Arc<Analysis>,
    pub verified: Option<Arc<Verified>>,
    pub shared: Arc<Shared>,
    /// Every open document's analysis (for `workspace/symbol` only, else empty).
    pub all: Vec<(String, Arc<Analysis>)>,
    /// Messages to the client that the handler wants sent with its answer.
    pub notes: Mutex<Vec<Message>>,
}

impl Snapshot {
    fn encoding(&self) -> Encoding {
        self.client.encoding
    }

    fn text(&self) -> &str {
        self.analysis.text()
    }

    fn show_message(&self, kind: gen_lsp_types::MessageType, message: String) {
        let params = gen_lsp_types::ShowMessageParams { kind, message };
        let n = Notification::new("window/showMessage".to_string(), params);
        if let Ok(mut notes) = self.notes.lock() {
            notes.push(n.into());
        }
    }
}

/// Counts of the work done, for `torpl/stats` (tests and curious users).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct DocStats {
    /// Static checks that ran.
    pub checks: u32,
    /// Verifications that ran to their end and were published.
    pub verifications: u32,
    /// Verifications cancelled by a newer text (or dropped as stale).
    pub cancelled: u32,
    /// Diagnostics notifications sent for the document.
    pub published: u32,
}

#[derive(Default)]
struct Stats {
    by_uri: HashMap<String, DocStats>,
}

/// An open document.
struct Document {
    version: i32,
    text: Arc<str>,
    /// When the text last changed.
    changed: Instant,
    /// The last analysis, of this version or an older one.
    analysis: Option<Arc<Analysis>>,
    /// The last verification and the analysis it was of.
    verified: Option<(Arc<Analysis>, Arc<Verified>)>,
    /// When verification is due, once the current version is analysed.
    verify_due: Option<Instant>,
    verify_cancel: Option<Arc<AtomicBool>>,
    /// Requests waiting for the analysis of the current version.
    waiting: Vec<Request>,
    /// The other files (the program's cell) this document's last diagnostics
    /// were published for, to be cleared when they no longer have any.
    published: BTreeSet<String>,
}

impl Document {
    fn cancel_verification(&self) {
        if let Some(c) = &self.verify_cancel {
            c.store(true, Ordering::Relaxed);
        }
    }

    /// The analysis of the current version, if there is one yet.
    fn current(&self) -> Option<&Arc<Analysis>> {
        self.analysis.as_ref().filter(|a| a.version == self.version)
    }
}

struct Server {
    sender: Sender<Message>,
    client: Arc<Client>,
    docs: HashMap<String, Document>,
    workers: Workers,
    events: Receiver<Event>,
    events_tx: Sender<Event>,
    /// Requests handed to the pool and not answered yet, with their cancellation flags.
    in_flight: HashMap<RequestId, Arc<AtomicBool>>,
    shared: Arc<Shared>,
    next_request: i32,
    shut_down: bool,
    stats: Stats,
}

/// The handshake: waits for `initialize`, answers it with the capabilities and
/// returns what the client offered, or how the server ended if the client
/// left first. Requests before it get ServerNotInitialized; notifications
/// are dropped.
fn initialize(connection: &Connection) -> Result<Client, Ended> {
    loop {
        let Ok(msg) = connection.receiver.recv() else {
            return Err(Ended::Disconnected);
        };
        match msg {
            Message::Request(req) if req.method == "initialize" => {
                if let Err(e) =
                    serde_json::from_value::<gen_lsp_types::InitializeParams>(req.params.clone())
                {
                    respond_err(connection, req.id, ErrorCode::InvalidParams, e.to_string());
                    continue;
                }
                let client = client_of(&req.params);
                let result = json!({
                    "capabilities": capabilities(client.encoding),
                    "serverInfo": { "name": "torpl", "version": env!("CARGO_PKG_VERSION") },
                });
                send(connection, Response::new_ok(req.id, result));
                return Ok(client);
            }
            Message::Request(req) => respond_err(
                connection,
                req.id,
                ErrorCode::ServerNotInitialized,
                format!("`{}` before `initialize`", req.method),
            ),
            Message::Notification(n) if n.method == "exit" => {
                return Err(Ended::ExitWithoutShutdown);
            }
            Message::Notification(_) | Message::Response(_) => {}
        }
    }
}

/// What the client offers: UTF-8 positions if it offers them (no conversion
/// for us), else the default UTF-16; snippets; refresh requests.
fn client_of(params: &Value) -> Client {
    let caps = &params["capabilities"];
    let utf8 = caps["general"]["positionEncodings"]
        .as_array()
        .is_some_and(|kinds| kinds.iter().any(|k| k == "utf-8"));
    let flag = |v: &Value| v.as_bool().unwrap_or(false);
    Client {
        encoding: if utf8 {
            Encoding::Utf8
        } else {
            Encoding::Utf16
        },
        snippets: flag(&caps["textDocument"]["completion"]["completionItem"]["snippetSupport"]),
        refresh_code_lens: flag(&caps["workspace"]["codeLens"]["refreshSupport"]),
        refresh_inlay_hints: flag(&caps["workspace"]["inlayHint"]["refreshSupport"]),
        torpl: params["initializationOptions"]["torplPath"]
            .as_str()
            .map(std::path::PathBuf::from),
    }
}

/// What the server does.
fn capabilities(encoding: Encoding) -> Value {
    json!({
        "positionEncoding": match encoding {
            Encoding::Utf8 => "utf-8",
            Encoding::Utf16 => "utf-16",
        },
        // Full text on each change; a program's cell is read from disk, so
        // saving any file re-checks.
        "textDocumentSync": { "openClose": true, "change": 1, "save": true },
        "hoverProvider": true,
        "definitionProvider": true,
        "referencesProvider": true,
        "documentFormattingProvider": true,
        "documentSymbolProvider": true,
        "workspaceSymbolProvider": true,
        "renameProvider": { "prepareProvider": true },
        "foldingRangeProvider": true,
        "completionProvider": { "triggerCharacters": [" ", "["] },
        "signatureHelpProvider": { "triggerCharacters": ["(", ","] },
        "codeActionProvider": { "codeActionKinds": ["quickfix"] },
        "codeLensProvider": {},
        "inlayHintProvider": true,
        "executeCommandProvider": { "commands": [code_lens::RUN_COMMAND] },
        "semanticTokensProvider": {
            "legend": semantic_tokens::legend(),
            "full": { "delta": true },
        },
    })
}

/// Sends a message. A failure means the client has gone; the next receive
/// sees that and ends the server, so it is not an error here.
fn send(connection: &Connection, msg: impl Into<Message>) {
    let _ = connection.sender.send(msg.into());
}

fn respond_err(connection: &Connection, id: RequestId, code: ErrorCode, message: String) {
    send(connection, Response::new_err(id, code as i32, message));
}

/// The methods answered from a document's analysis.
const DOCUMENT_METHODS: &[&str] = &[
    "textDocument/hover",
    "textDocument/definition",
    "textDocument/references",
    "textDocument/formatting",
    "textDocument/completion",
    "textDocument/documentSymbol",
    "textDocument/prepareRename",
    "textDocument/rename",
    "textDocument/semanticTokens/full",
    "textDocument/semanticTokens/full/delta",
    "textDocument/foldingRange",
    "textDocument/signatureHelp",
    "textDocument/codeAction",
    "textDocument/codeLens",
    "textDocument/inlayHint",
];

impl Server {
    fn run(&mut self, receiver: &Receiver<Message>) -> Ended {
        loop {
            let deadline = self.docs.values().filter_map(|d| d.verify_due).min();
            let timer = match deadline {
                Some(at) => crossbeam_channel::at(at),
                None => crossbeam_channel::never(),
            };
            select! {
                recv(receiver) -> msg => {
                    let Ok(msg) = msg else { return Ended::Disconnected };
                    if let Some(ended) = self.on_message(msg) {
                        return ended;
                    }
                }
                recv(self.events) -> event => {
                    // The server holds a sender itself: the channel stays open.
                    if let Ok(event) = event {
                        self.on_event(event);
                    }
                }
                recv(timer) -> _ => self.start_due_verifications(),
            }
        }
    }

    fn send(&self, msg: impl Into<Message>) {
        let _ = self.sender.send(msg.into());
    }

    fn respond_err(&self, id: RequestId, code: ErrorCode, message: String) {
        self.send(Response::new_err(id, code as i32, message));
    }

    fn on_message(&mut self, msg: Message) -> Option<Ended> {
        match msg {
            Message::Request(req) => self.on_request(req),
            Message::Notification(n) if n.method == "exit" => {
                return Some(if self.shut_down {
                    Ended::Exit
                } else {
                    Ended::ExitWithoutShutdown
                });
            }
            Message::Notification(n) => self.on_notification(n),
            // Answers to the refresh requests the server sends: nothing to do.
            Message::Response(_) => {}
        }
        None
    }

    fn on_request(&mut self, req: Request) {
        let method = req.method.as_str();
        if method == "shutdown" {
            self.shut_down = true;
            return self.send(Response::new_ok(req.id, ()));
        }
        if self.shut_down {
            let message = format!("`{method}` after `shutdown`");
            return self.respond_err(req.id, ErrorCode::InvalidRequest, message);
        }
        match method {
            "initialize" => {
                let message = "`initialize` twice".to_string();
                self.respond_err(req.id, ErrorCode::InvalidRequest, message);
            }
            "torpl/stats" => {
                // Settled: the newest text is analysed and, if it is to be,
                // verified; its last diagnostics are final.
                let settled: HashMap<&String, bool> = self
                    .docs
                    .iter()
                    .map(|(uri, d)| {
                        let done = d.current().is_some()
                            && d.verify_due.is_none()
                            && d.verify_cancel.is_none();
                        (uri, done)
                    })
                    .collect();
                let result = json!({
                    "documents": self.stats.by_uri,
                    "settled": settled,
                    "open": self.docs.len(),
                });
                self.send(Response::new_ok(req.id, result));
            }
            "workspace/symbol" => {
                let all = self
                    .docs
                    .iter()
                    .filter_map(|(uri, d)| Some((uri.clone(), d.analysis.clone()?)))
                    .collect();
                let Some(analysis) = self.docs.values().find_map(|d| d.analysis.clone()) else {
                    return self.send(Response::new_ok(req.id, Vec::<Value>::new()));
                };
                let mut snapshot = self.snapshot(String::new(), analysis, None);
                snapshot.all = all;
                self.spawn(req, snapshot);
            }
            "workspace/executeCommand" => self.execute_command(req),
            m if DOCUMENT_METHODS.contains(&m) => {
                let Some(uri) = req.params["textDocument"]["uri"]
                    .as_str()
                    .map(str::to_string)
                else {
                    let message = format!("invalid parameters of `{m}`: no textDocument.uri");
                    return self.respond_err(req.id, ErrorCode::InvalidParams, message);
                };
                match self.docs.get_mut(&uri) {
                    // Not open: there is nothing to say about it.
                    None => self.send(Response::new_ok(req.id, Value::Null)),
                    Some(doc) => match doc.current().cloned() {
                        Some(analysis) => {
                            let verified = verified_of(doc, &analysis);
                            let snapshot = self.snapshot(uri, analysis, verified);
                            self.spawn(req, snapshot);
                        }
                        None => doc.waiting.push(req),
                    },
                }
            }
            _ => {
                let message = format!("torpl lsp does not handle `{method}`");
                self.respond_err(req.id, ErrorCode::MethodNotFound, message);
            }
        }
    }

    fn snapshot(
        &self,
        uri: String,
        analysis: Arc<Analysis>,
        verified: Option<Arc<Verified>>,
    ) -> Snapshot {
        Snapshot {
            uri,
            client: self.client.clone(),
            analysis,
            verified,
            shared: self.shared.clone(),
            all: Vec::new(),
            notes: Mutex::new(Vec::new()),
        }
    }

    /// Hands a request to the pool.
    fn spawn(&mut self, req: Request, snapshot: Snapshot) {
        let cancel = Arc::new(AtomicBool::new(false));
        self.in_flight.insert(req.id.clone(), cancel.clone());
        let id = req.id.clone();
        let sender = self.sender.clone();
        let run = Box::new(move || {
            let response = dispatch(&snapshot, req);
            if let Ok(mut notes) = snapshot.notes.lock() {
                for n in notes.drain(..) {
                    let _ = sender.send(n);
                }
            }
            response
        });
        let task = Task { id, cancel, run };
        if let Err(e) = self.workers.tasks.send(task) {
            let task = e.into_inner();
            self.in_flight.remove(&task.id);
            let message = "the request threads are gone".to_string();
            self.respond_err(task.id, ErrorCode::InternalError, message);
        }
    }

    fn on_notification(&mut self, n: Notification) {
        match n.method.as_str() {
            "textDocument/didOpen" => self.notified(n, Server::did_open),
            "textDocument/didChange" => self.notified(n, Server::did_change),
            "textDocument/didClose" => self.notified(n, Server::did_close),
            // Whatever was saved may be a cell that open programs use.
            "textDocument/didSave" => {
                let uris: Vec<String> = self.docs.keys().cloned().collect();
                for uri in uris {
                    self.recheck(&uri, false);
                }
            }
            "$/cancelRequest" => self.cancel(&n.params["id"]),
            // Everything else (`initialized`, `$/setTrace`, ...) needs nothing.
            _ => {}
        }
    }

    /// `$/cancelRequest`: a request not answered yet is answered with
    /// RequestCanceled now, and its late result dropped.
    fn cancel(&mut self, id: &Value) {
        let Ok(id) = serde_json::from_value::<RequestId>(id.clone()) else {
            return;
        };
        let canceled = |server: &Server, id: RequestId| {
            let message = "canceled".to_string();
            server.respond_err(id, ErrorCode::RequestCanceled, message);
        };
        if let Some(flag) = self.in_flight.remove(&id) {
            flag.store(true, Ordering::Relaxed);
            return canceled(self, id);
        }
        for doc in self.docs.values_mut() {
            if let Some(i) = doc.waiting.iter().position(|r| r.id == id) {
                doc.waiting.remove(i);
                return canceled(self, id);
            }
        }
    }

    /// Decodes a notification's parameters and runs its handler. There is no
    /// one to answer a notification with bad parameters: it is logged.
    fn notified<P: serde::de::DeserializeOwned>(
        &mut self,
        n: Notification,
        handler: fn(&mut Server, P),
    ) {
        match serde_json::from_value::<P>(n.params) {
            Ok(params) => handler(self, params),
            Err(e) => eprintln!("torpl lsp: invalid parameters of `{}`: {e}", n.method),
        }
    }

    fn did_open(&mut self, params: gen_lsp_types::DidOpenTextDocumentParams) {
        let doc = params.text_document;
        let uri = doc.uri.0;
        let (published, waiting) = match self.docs.remove(&uri) {
            Some(old) => {
                old.cancel_verification();
                (old.published, old.waiting)
            }
            None => Default::default(),
        };
        self.docs.insert(
            uri.clone(),
            Document {
                version: doc.version,
                text: Arc::from(doc.text),
                changed: Instant::now(),
                analysis: None,
                verified: None,
                verify_due: None,
                verify_cancel: None,
                waiting,
                published,
            },
        );
        self.recheck(&uri, true);
    }

    fn did_change(&mut self, params: gen_lsp_types::DidChangeTextDocumentParams) {
        use gen_lsp_types::TextDocumentContentChangeEvent as Change;
        let uri = params.text_document.text_document_identifier.uri.0;
        let encoding = self.client.encoding;
        let Some(doc) = self.docs.get_mut(&uri) else {
            return;
        };
        let mut text = String::from(&*doc.text);
        for change in params.content_changes {
            match change {
                Change::TextDocumentContentChangeWholeDocument(c) => text = c.text,
                // The server asks for full documents; a client that sends
                // ranges anyway gets them applied.
                Change::TextDocumentContentChangePartial(c) => {
                    let index = LineIndex::new(&text, encoding);
                    let start = index.offset(&text, c.range.start);
                    let end = index.offset(&text, c.range.end).max(start);
                    text.replace_range(start..end, &c.text);
                }
            }
        }
        doc.text = Arc::from(text);
        doc.version = params.text_document.version;
        self.recheck(&uri, true);
    }

    fn did_close(&mut self, params: gen_lsp_types::DidCloseTextDocumentParams) {
        let uri = params.text_document.uri.0;
        if let Some(doc) = self.docs.remove(&uri) {
            doc.cancel_verification();
            for req in doc.waiting {
                self.send(Response::new_ok(req.id, Value::Null));
            }
            for other in doc.published {
                if self.unclaimed(&other) {
                    self.publish(other, None, Vec::new());
                }
            }
        }
        self.publish(uri, None, Vec::new());
    }

    /// Sends the document's newest text to the checker, and cancels its
    /// verification: the text changed (`changed`), or a file it may read
    /// was saved.
    fn recheck(&mut self, uri: &str, changed: bool) {
        let Some(doc) = self.docs.get_mut(uri) else {
            return;
        };
        doc.cancel_verification();
        doc.verify_cancel = None;
        doc.verify_due = None;
        if changed {
            doc.changed = Instant::now();
        } else {
            // Saved: the same version is checked again from scratch.
            doc.analysis = None;
        }
        let job = CheckJob {
            uri: uri.to_string(),
            version: doc.version,
            text: doc.text.clone(),
            previous: doc.analysis.clone(),
        };
        if self.workers.check.send(job).is_err() {
            eprintln!("torpl lsp: the checker thread is gone");
        }
    }

    fn on_event(&mut self, event: Event) {
        match event {
            Event::Analyzed {
                uri,
                version,
                analysis,
            } => self.analyzed(uri, version, analysis),
            Event::Verified {
                uri,
                version,
                result,
                cancel,
            } => self.verified(uri, version, result, &cancel),
            Event::Answered { id, response } => {
                if self.in_flight.remove(&id).is_some() {
                    self.send(response);
                }
            }
        }
    }

    fn analyzed(&mut self, uri: String, version: i32, analysis: Option<Arc<Analysis>>) {
        self.stats.by_uri.entry(uri.clone()).or_default().checks += 1;
        let Some(doc) = self.docs.get_mut(&uri) else {
            return;
        };
        if version != doc.version {
            // Stale: the checker has the newer text already.
            return;
        }
        let waiting = std::mem::take(&mut doc.waiting);
        let Some(analysis) = analysis else {
            // The check failed (a bug): the waiting requests get nothing.
            for req in waiting {
                self.send(Response::new_ok(req.id, Value::Null));
            }
            return;
        };
        // The analysis replaced is freed once the diagnostics are out: a
        // large program's tree takes a while to free.
        let replaced = doc.analysis.replace(analysis.clone());
        if analysis.verify {
            doc.verify_due = Some(doc.changed + DEBOUNCE);
        }
        // Until the new text is verified, the last verification's findings
        // stay, moved with the text around them. (The checker converted the
        // static diagnostics; only these few are converted here.)
        let mut shown = analysis.lsp.clone();
        if analysis.verify
            && let Some((base, verified)) = &doc.verified
        {
            let carried = analysis::carry_over(
                verified,
                &base.diagnostics,
                base.text(),
                analysis.text(),
                analysis.file,
            );
            let encoding = self.client.encoding;
            for (u, mut list) in diagnostics::to_lsp(&uri, &analysis, &carried, encoding) {
                shown.entry(u).or_default().append(&mut list);
            }
        }
        self.publish_analysis(&uri, analysis.version, shown);
        drop(replaced);
        for req in waiting {
            self.on_request(req);
        }
    }

    fn verified(
        &mut self,
        uri: String,
        version: i32,
        result: Option<Arc<Verified>>,
        cancel: &Arc<AtomicBool>,
    ) {
        let stats = self.stats.by_uri.entry(uri.clone()).or_default();
        let Some(doc) = self.docs.get_mut(&uri) else {
            return;
        };
        // The document's current job, or an older one that was cancelled.
        let current_job = doc
            .verify_cancel
            .as_ref()
            .is_some_and(|c| Arc::ptr_eq(c, cancel));
        if !current_job || version != doc.version {
            stats.cancelled += 1;
            return;
        }
        doc.verify_cancel = None;
        let (Some(verified), Some(analysis)) = (result, doc.current().cloned()) else {
            // Failed (a bug, on standard error): the static check stands.
            return;
        };
        stats.verifications += 1;
        doc.verified = Some((analysis.clone(), verified.clone()));
        self.publish_analysis(&uri, analysis.version, verified.lsp.clone());
    }

    /// Starts the verifications whose debounce has passed.
    fn start_due_verifications(&mut self) {
        let now = Instant::now();
        for (uri, doc) in &mut self.docs {
            if doc.verify_due.is_none_or(|at| at > now) {
                continue;
            }
            doc.verify_due = None;
            let Some(analysis) = doc.current().cloned() else {
                continue;
            };
            let cancel = Arc::new(AtomicBool::new(false));
            doc.verify_cancel = Some(cancel.clone());
            let job = VerifyJob {
                uri: uri.clone(),
                analysis,
                cancel,
            };
            if self.workers.verify.send(job).is_err() {
                eprintln!("torpl lsp: the verifier thread is gone");
            }
        }
    }

    /// Publishes the diagnostics of one version of a document (`by_uri`: by
    /// the file they are in) for the document and for the other files, and
    /// clears the other files that no longer have any.
    fn publish_analysis(
        &mut self,
        uri: &str,
        version: i32,
        mut by_uri: std::collections::BTreeMap<String, Vec<gen_lsp_types::Diagnostic>>,
    ) {
        let own = by_uri.remove(uri).unwrap_or_default();
        let others: BTreeSet<String> = by_uri.keys().cloned().collect();
        let Some(doc) = self.docs.get_mut(uri) else {
            return;
        };
        let cleared: Vec<String> = doc.published.difference(&others).cloned().collect();
        doc.published = others;
        self.publish(uri.to_string(), Some(version), own);
        for (other, diags) in by_uri {
            // An open document's own diagnostics win over another's view of it.
            if !self.docs.contains_key(&other) {
                self.publish(other, None, diags);
            }
        }
        for other in cleared {
            if self.unclaimed(&other) {
                self.publish(other, None, Vec::new());
            }
        }
    }

    fn publish(
        &mut self,
        uri: String,
        version: Option<i32>,
        diags: Vec<gen_lsp_types::Diagnostic>,
    ) {
        if self.docs.contains_key(&uri) {
            self.stats.by_uri.entry(uri.clone()).or_default().published += 1;
        }
        let params = gen_lsp_types::PublishDiagnosticsParams {
            uri: gen_lsp_types::Uri(uri),
            version,
            diagnostics: diags,
        };
        let method = "textDocument/publishDiagnostics".to_string();
        self.send(Notification::new(method, params));
    }

    /// Whether no open document has `uri`'s diagnostics: it is not open
    /// itself, and no open program published any for it.
    fn unclaimed(&self, uri: &str) -> bool {
        !self.docs.contains_key(uri) && !self.docs.values().any(|d| d.published.contains(uri))
    }

    /// `workspace/executeCommand`: the Run lens's command.
    fn execute_command(&mut self, req: Request) {
        let params: gen_lsp_types::ExecuteCommandParams =
            match serde_json::from_value(req.params.clone()) {
                Ok(p) => p,
                Err(e) => {
                    let message = format!("invalid parameters of `workspace/executeCommand`: {e}");
                    return self.respond_err(req.id, ErrorCode::InvalidParams, message);
                }
            };
        if params.command != code_lens::RUN_COMMAND {
            let message = format!("torpl lsp has no command `{}`", params.command);
            return self.respond_err(req.id, ErrorCode::InvalidParams, message);
        }
        let uri = params
            .arguments
            .as_ref()
            .and_then(|a| a.first())
            .and_then(Value::as_str)
            .map(str::to_string);
        let Some(uri) = uri else {
            let message = format!("`{}` takes the document's URI", code_lens::RUN_COMMAND);
            return self.respond_err(req.id, ErrorCode::InvalidParams, message);
        };
        let shared = self.shared.clone();
        let client = self.client.clone();
        let sender = self.sender.clone();
        let id = req.id.clone();
        let cancel = Arc::new(AtomicBool::new(false));
        self.in_flight.insert(id.clone(), cancel.clone());
        self.next_request += 1;
        let refresh_id = self.next_request;
        let run = Box::new(move || {
            let result = code_lens::run(&client, &uri);
            let response = match result {
                Ok(summary) => {
                    let shown = summary.message();
                    if let Ok(mut runs) = shared.runs.lock() {
                        runs.insert(uri.clone(), Arc::new(summary));
                    }
                    let kind = gen_lsp_types::MessageType::Info;
                    let params = gen_lsp_types::ShowMessageParams {
                        kind,
                        message: shown.clone(),
                    };
                    let _ = sender
                        .send(Notification::new("window/showMessage".to_string(), params).into());
                    Response::new_ok(id.clone(), json!({ "message": shown }))
                }
                Err(message) => {
                    Response::new_err(id.clone(), ErrorCode::RequestFailed as i32, message)
                }
            };
            for (ok, method) in [
                (client.refresh_code_lens, "workspace/codeLens/refresh"),
                (client.refresh_inlay_hints, "workspace/inlayHint/refresh"),
            ] {
                if ok {
                    let id = RequestId::from(format!("torpl-refresh-{refresh_id}-{method}"));
                    let _ = sender.send(Request::new(id, method.to_string(), Value::Null).into());
                }
            }
            response
        });
        // A run plans every move and can take seconds: it gets a thread of
        // its own rather than one of the pool's.
        let events = self.events_tx.clone();
        let task_id = req.id;
        let spawned = std::thread::Builder::new()
            .name("torpl-lsp-run".into())
            .spawn(move || {
                if !cancel.load(Ordering::Relaxed) {
                    let response = run();
                    let _ = events.send(Event::Answered {
                        id: task_id,
                        response,
                    });
                }
            });
        if let Err(e) = spawned {
            eprintln!("torpl lsp: cannot start a run: {e}");
        }
    }
}

/// The verification of `analysis`'s version, if the document has one.
fn verified_of(doc: &Document, analysis: &Analysis) -> Option<Arc<Verified>> {
    doc.verified
        .as_ref()
        .filter(|(_, v)| v.version == analysis.version)
        .map(|(_, v)| v.clone())
}

/// Answers a request on a request thread: decodes its parameters
/// (InvalidParams if they do not fit) and runs its handler.
fn dispatch(s: &Snapshot, req: Request) -> Response {
    use gen_lsp_types as l;
    let Request { id, method, params } = req;
    macro_rules! handlers {
        ($($name:literal => $params:ty => $handler:path),* $(,)?) => {
            match method.as_str() {
                $($name => answer::<$params, _>(s, id, &method, params, $handler),)*
                _ => Response::new_err(
                    id,
                    ErrorCode::MethodNotFound as i32,
                    format!("torpl lsp does not handle `{method}`"),
                ),
            }
        };
    }
    handlers! {
        "textDocument/hover" => l::HoverParams => hover::hover,
        "textDocument/definition" => l::DefinitionParams => definition::definition,
        "textDocument/references" => l::ReferenceParams => references::references,
        "textDocument/formatting" => l::DocumentFormattingParams => formatting::formatting,
        "textDocument/completion" => l::CompletionParams => completion::completion,
        "textDocument/documentSymbol" => l::DocumentSymbolParams => symbols::document_symbols,
        "workspace/symbol" => l::WorkspaceSymbolParams => symbols::workspace_symbols,
        "textDocument/prepareRename" => l::PrepareRenameParams => references::prepare_rename,
        "textDocument/rename" => l::RenameParams => references::rename,
        "textDocument/semanticTokens/full" => l::SemanticTokensParams => semantic_tokens::full,
        "textDocument/semanticTokens/full/delta" => l::SemanticTokensDeltaParams => semantic_tokens::delta,
        "textDocument/foldingRange" => l::FoldingRangeParams => folding::folding_ranges,
        "textDocument/signatureHelp" => l::SignatureHelpParams => signature_help::signature_help,
        "textDocument/codeAction" => l::CodeActionParams => code_actions::code_actions,
        "textDocument/codeLens" => l::CodeLensParams => code_lens::code_lens,
        "textDocument/inlayHint" => l::InlayHintParams => inlay_hints::inlay_hints,
    }
}

/// What a handler may fail with: RequestFailed and its message.
pub type Answer<T> = Result<T, String>;

fn answer<P: serde::de::DeserializeOwned, R: serde::Serialize>(
    s: &Snapshot,
    id: RequestId,
    method: &str,
    params: Value,
    handler: fn(&Snapshot, P) -> Answer<R>,
) -> Response {
    match serde_json::from_value::<P>(params) {
        Ok(params) => match handler(s, params) {
            Ok(result) => Response::new_ok(id, result),
            Err(message) => Response::new_err(id, ErrorCode::RequestFailed as i32, message),
        },
        Err(e) => Response::new_err(
            id,
            ErrorCode::InvalidParams as i32,
            format!("invalid parameters of `{method}`: {e}"),
        ),
    }
}

/// The files of an analysis and the line index of each, built on demand.
struct Indexed<'a> {
    files: &'a Files,
    encoding: Encoding,
    indexes: HashMap<crate::diag::FileId, LineIndex>,
}

impl<'a> Indexed<'a> {
    fn new(files: &'a Files, encoding: Encoding) -> Indexed<'a> {
        Indexed {
            files,
            encoding,
            indexes: HashMap::new(),
        }
    }

    /// The range of a span of a file.
    fn range(&mut self, loc: crate::diag::Loc) -> gen_lsp_types::Range {
        let text = &self.files.get(loc.file).text;
        let encoding = self.encoding;
        self.indexes
            .entry(loc.file)
            .or_insert_with(|| LineIndex::new(text, encoding))
            .range(text, loc.span.range())
    }
}
