//! `textDocument/codeLens` and the command behind it: a lens on the
//! program's `PROGRAM` line (or its first line) that runs the saved program
//! in the background as `torpl run FILE --details 100 --format json` would,
//! and then shows the cycle time of that run. The run's move times are kept
//! for the inlay hints ([`super::inlay_hints`]).
//!
//! The run is the `torpl` binary itself (the server's own executable, or
//! `initializationOptions.torplPath`), started as a child process: the run
//! plans every move and may take seconds, and it reads the saved file, so
//! save before running.

use super::{Answer, Client, Snapshot, uri};
use gen_lsp_types::CodeLensParams;
use serde_json::{Value, json};

/// The command of the Run lens; its one argument is the document's URI.
pub const RUN_COMMAND: &str = "torpl.run";

/// How many parts the lens's run delivers.
pub const RUN_DETAILS: u32 = 100;

/// What the last run of a program found.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub program: String,
    pub cycle_time: Option<f64>,
    pub details: u64,
    pub moves: Vec<MoveTime>,
}

/// One kind of move of the run's report.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveTime {
    pub from: String,
    pub to: String,
    pub holding: bool,
    pub count: u64,
    pub duration: f64,
    pub source: String,
}

impl RunSummary {
    pub fn message(&self) -> String {
        match self.cycle_time {
            Some(c) => format!(
                "torpl run {}: cycle time {c:.1} s over {} parts",
                self.program, self.details
            ),
            None => format!(
                "torpl run {}: {} parts, no cycle time",
                self.program, self.details
            ),
        }
    }

    /// The summary of `torpl run --format json`'s output.
    pub fn from_json(v: &Value) -> Option<RunSummary> {
        let moves = v["moves"]
            .as_array()?
            .iter()
            .filter_map(|m| {
                Some(MoveTime {
                    from: m["from"].as_str()?.to_string(),
                    to: m["to"].as_str()?.to_string(),
                    holding: m["holding"].as_bool()?,
                    count: m["count"].as_u64()?,
                    duration: m["duration"].as_f64()?,
                    source: m["source"].as_str().unwrap_or("").to_string(),
                })
            })
            .collect();
        Some(RunSummary {
            program: v["program"].as_str().unwrap_or("").to_string(),
            cycle_time: v["cycle_time"].as_f64(),
            details: v["details_completed"].as_u64().unwrap_or(0),
            moves,
        })
    }
}

pub(super) fn code_lens(s: &Snapshot, _params: CodeLensParams) -> Answer<Value> {
    let analysis = &*s.analysis;
    let Some(program) = analysis.program.as_ref() else {
        return Ok(Value::Null);
    };
    // A program without a cell cannot run.
    if program.parse.program.cell.is_none() {
        return Ok(json!([]));
    }
    let span = program
        .parse
        .program
        .name
        .as_ref()
        .map_or(crate::diag::Span::new(0, 0), |n| n.span);
    let range = analysis.index.range(s.text(), span.range());
    let last = s
        .shared
        .runs
        .lock()
        .ok()
        .and_then(|r| r.get(&s.uri).cloned());
    let title = match last {
        Some(run) => match run.cycle_time {
            Some(c) => format!("cycle time {c:.1} s ({} parts) · run again", run.details),
            None => format!("{} parts, no cycle time · run again", run.details),
        },
        None => "▶ run (cycle time)".to_string(),
    };
    Ok(json!([{
        "range": range,
        "command": { "title": title, "command": RUN_COMMAND, "arguments": [s.uri] },
    }]))
}

/// Runs the saved program of `doc_uri`.
pub fn run(client: &Client, doc_uri: &str) -> Result<RunSummary, String> {
    let path = uri::to_path(doc_uri).ok_or("only a saved file can run")?;
    let exe = match &client.torpl {
        Some(p) => p.clone(),
        None => std::env::current_exe().map_err(|e| format!("no torpl to run: {e}"))?,
    };
    let output = std::process::Command::new(&exe)
        .arg("run")
        .arg(&path)
        .args(["--details", &RUN_DETAILS.to_string(), "--format", "json"])
        .stdin(std::process::Stdio::null())
        .output()
        .map_err(|e| format!("cannot run `{}`: {e}", exe.display()))?;
    let out: Value = serde_json::from_slice(&output.stdout)
        .map_err(|e| format!("`torpl run` printed no report: {e}"))?;
    if !output.status.success() {
        let first = out["diagnostics"][0]["message"]
            .as_str()
            .unwrap_or("it failed");
        return Err(format!("`torpl run` did not finish: {first}"));
    }
    RunSummary::from_json(&out).ok_or_else(|| "`torpl run` printed no moves".to_string())
}
