//! Front-end throughput: lexing, parsing and `torpl check` on a generated
//! 100,000-line program (about 3 MB) built from the example's statements.
//!
//! - `lex`: the tokens, comments included;
//! - `parse`: lexing, balancing and parsing into the tree;
//! - `check_without_cell`: what `torpl check` does with a file that names no
//!   cell, reading aside: parse, then names, lints and the effector's dataflow
//!   ([`torpl::verify::check_file`] without a cell, which verifies nothing);
//! - `check_with_cell`: the same with the example cell (`programs/mill-lathe/`),
//!   everything but verification, which is separate (`benches/verify.rs`):
//!   parse, names and index bounds against the line, the lints that need the
//!   cell, the effector's dataflow. The cell is loaded once, as `torpl check`
//!   loads it once for all its files: its cost does not grow with the program.
//!
//! Times are the benchmark thread's time on a CPU ([`CpuTime`]), not the wall
//! clock: the project's machine is shared, and a figure taken while another
//! build runs would otherwise measure the other build.

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Instant;
use torpl::check::LineNames;
use torpl::diag::{Code, Diagnostic, FileId, Files};

/// The paper's loop body repeated inside macros and loops until the program has
/// `lines` lines.
fn generated_program(lines: usize) -> String {
    let mut s = String::from("PROGRAM generated\nMOVE EMPTY FROM parking TO M[0]\n");
    let body = "  FOR i = 0 TO N\n    IF M[i] EQ READY AND M[i+1] EQ FREE THEN  # serve device i\n      MOVE EMPTY TO M[i]\n      PICKUP part AT M[i]\n      MOVE HOLDING part TO M[i+1]\n      PLACE part ON M[i+1]\n      START M[i+1]\n    END IF\n  END FOR\n  SELECT j IN 0..N NEAREST WHERE M[j] EQ READY AND M[j+1] EQ FREE\n    PICK-AND-PLACE part FROM M[j] TO M[j+1]\n  END SELECT\n  WAIT FOR M[1] EQ \"not work-free\" TIMEOUT 30\n";
    let per_block = body.lines().count() + 2;
    for _ in 0..lines / per_block {
        s.push_str("LOOP\n");
        s.push_str(body);
        s.push_str("END LOOP\n");
    }
    s
}

/// The calling thread's time on a CPU in nanoseconds, user and system
/// together (the first field of Linux's `/proc/thread-self/schedstat`, which
/// advances in scheduler ticks of a few milliseconds: a sample of 10 to 20
/// runs of the program is off by 1 % at most), or the wall clock where that
/// file cannot be read.
struct CpuTime;

fn thread_cpu_ns() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    stat.split_whitespace().next()?.parse().ok()
}

impl Measurement for CpuTime {
    type Intermediate = (Option<u64>, Instant);
    type Value = u64;

    fn start(&self) -> Self::Intermediate {
        (thread_cpu_ns(), Instant::now())
    }

    fn end(&self, (cpu, wall): Self::Intermediate) -> u64 {
        match (cpu, thread_cpu_ns()) {
            (Some(start), Some(end)) => end.saturating_sub(start),
            _ => wall.elapsed().as_nanos() as u64,
        }
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }

    /// Nanoseconds, shown as the wall clock's are.
    fn formatter(&self) -> &dyn ValueFormatter {
        static WALL: WallTime = WallTime;
        WALL.formatter()
    }
}

fn frontend(c: &mut Criterion<CpuTime>) {
    let text = generated_program(100_000);
    let mut group = c.benchmark_group("frontend_100k_lines");
    // In MB/s (10^6 bytes), the unit of the targets (issue 19).
    group.throughput(Throughput::BytesDecimal(text.len() as u64));
    group.sample_size(10);
    group.bench_function("lex", |b| {
        b.iter(|| {
            let mut d = Vec::new();
            black_box(torpl::syntax::lexer::lex(FileId(0), black_box(&text), &mut d).len())
        })
    });
    group.bench_function("parse", |b| {
        b.iter(|| black_box(torpl::syntax::parse(FileId(0), black_box(&text))))
    });
    group.bench_function("check_without_cell", |b| {
        b.iter(|| {
            let parsed = torpl::syntax::parse(FileId(0), black_box(&text));
            let diags = torpl::verify::check_file(
                FileId(0),
                &text,
                &parsed,
                None,
                torpl::verify::Budget::default(),
            );
            assert!(parsed.diagnostics.is_empty());
            assert_only_unreachable_loops(&diags);
            black_box(diags)
        })
    });
    let mut files = Files::new();
    let cell_path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/programs/mill-lathe/mill-lathe.cell.toml"
    );
    let (cell, _) = torpl::driver::input::load_cell(&mut files, cell_path)
        .unwrap_or_else(|e| panic!("the example cell loads: {e:?}"));
    group.bench_function("check_with_cell", |b| {
        b.iter(|| {
            let parsed = torpl::syntax::parse(FileId(0), black_box(&text));
            let program = &parsed.program;
            let names = LineNames::from(&cell);
            let mut diags = torpl::check::check(FileId(0), program, Some(&names));
            diags.extend(torpl::check::lints::lint(FileId(0), program, Some(&cell)));
            diags.extend(torpl::check::effector::check_effector(FileId(0), program));
            assert!(parsed.diagnostics.is_empty());
            assert_only_unreachable_loops(&diags);
            black_box(diags)
        })
    });
    group.finish();
}

/// The program's one finding, with or without the cell: every LOOP after the
/// first is unreachable (W0003, once for the whole run of them). Anything else
/// would mean the bench measures a different check.
fn assert_only_unreachable_loops(diags: &[Diagnostic]) {
    let codes: Vec<Code> = diags.iter().map(|d| d.code).collect();
    assert_eq!(codes, [Code::W0003], "{diags:?}");
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = frontend
}
criterion_main!(benches);
