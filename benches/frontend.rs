//! Front-end throughput: lexing, parsing and `torpl check` without a cell on a
//! generated 100,000-line program built from the example's statements.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use torpl::diag::FileId;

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

fn frontend(c: &mut Criterion) {
    let text = generated_program(100_000);
    let mut group = c.benchmark_group("frontend_100k_lines");
    group.throughput(Throughput::Bytes(text.len() as u64));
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
            let diags = torpl::check::check(FileId(0), &parsed.program, None);
            assert!(parsed.diagnostics.is_empty() && diags.is_empty());
            black_box(diags)
        })
    });
    group.finish();
}

criterion_group!(benches, frontend);
criterion_main!(benches);
