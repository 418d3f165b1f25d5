//! The layers of the crate depend one way (book chapter "Architecture"):
//! syntax, then semantics, then simulation and planning, then the IDE and
//! the CLI. This test reads the sources and fails on a `use` or path that
//! goes the wrong way, and on protocol types outside `src/lsp`.

use std::path::{Path, PathBuf};

/// Each module and the crate modules it must not name (outside comments).
const FORBIDDEN: &[(&str, &[&str])] = &[
    // The front end knows nothing of the line, the planner or the tools.
    (
        "syntax",
        &[
            "cell", "check", "devs", "line", "interp", "plan", "verify", "synth", "report", "lsp",
            "cli", "explore",
        ],
    ),
    // The DEVS kernel is generic: no robots, no TORPL, no cell.
    (
        "devs",
        &[
            "syntax", "cell", "check", "line", "interp", "plan", "verify", "synth", "report",
            "driver", "lsp", "cli", "explore",
        ],
    ),
    // The planners know nothing of TORPL programs.
    (
        "plan",
        &[
            "syntax", "check", "devs", "line", "interp", "verify", "synth", "report", "driver",
            "lsp", "cli", "explore",
        ],
    ),
    (
        "diag",
        &[
            "syntax", "cell", "check", "devs", "line", "interp", "plan", "verify", "synth",
            "report", "driver", "lsp", "cli", "explore",
        ],
    ),
    (
        "cell",
        &[
            "syntax", "check", "devs", "line", "interp", "plan", "verify", "synth", "report",
            "driver", "lsp", "cli", "explore",
        ],
    ),
    (
        "line",
        &[
            "syntax", "check", "interp", "plan", "verify", "synth", "report", "driver", "lsp",
            "cli", "explore",
        ],
    ),
    (
        "check",
        &[
            "interp", "plan", "synth", "report", "driver", "lsp", "cli", "explore",
        ],
    ),
    (
        "interp",
        &["synth", "report", "driver", "lsp", "cli", "explore"],
    ),
    ("report", &["synth", "driver", "lsp", "cli", "explore"]),
    ("synth", &["driver", "lsp", "cli", "explore"]),
    ("verify", &["driver", "lsp", "cli", "explore"]),
    // The pipeline both front doors share sits below both of them.
    ("driver", &["lsp", "cli", "explore"]),
    // Experiments run variants through the pipeline, below the command line.
    ("explore", &["lsp", "cli"]),
    // The language server and the command line are siblings.
    ("lsp", &["cli"]),
];

/// Crates whose types are the editor protocol's.
const PROTOCOL: &[&str] = &["lsp_server::", "gen_lsp_types::", "lsp_types::"];

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The file's code with `//` comments (doc comments included) removed.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn layers_depend_one_way() {
    let mut wrong = Vec::new();
    for (module, forbidden) in FORBIDDEN {
        let mut files = Vec::new();
        sources(&Path::new("src").join(module), &mut files);
        assert!(!files.is_empty(), "src/{module} has no sources");
        for file in files {
            let code = code(&file);
            for other in *forbidden {
                let path = format!("crate::{other}");
                let hit = code.match_indices(&path).any(|(i, _)| {
                    // `crate::cli` but not `crate::client`.
                    !code[i + path.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_')
                });
                if hit {
                    wrong.push(format!("{} names {path}", file.display()));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "layers used the wrong way:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn only_the_lsp_module_sees_protocol_types() {
    let mut files = Vec::new();
    sources(Path::new("src"), &mut files);
    let wrong: Vec<String> = files
        .iter()
        .filter(|f| !f.starts_with("src/lsp"))
        .filter(|f| {
            let code = code(f);
            PROTOCOL.iter().any(|p| code.contains(p))
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        wrong.is_empty(),
        "protocol types outside src/lsp: {wrong:?}"
    );
}

#[test]
fn main_is_thin() {
    let main = code(Path::new("src/main.rs"));
    let lines = main.lines().filter(|l| !l.trim().is_empty()).count();
    assert!(
        lines <= 30,
        "src/main.rs has {lines} lines of code; the CLI lives in src/cli"
    );
}
