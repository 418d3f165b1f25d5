fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let p = torpl::syntax::parse(torpl::diag::FileId(0), &text);
    match torpl::syntax::fmt::format(&p, &text) {
        Some(s) => print!("{s}"),
        None => println!("ERRORS {:?}", p.diagnostics),
    }
}
