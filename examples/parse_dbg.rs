fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let p = torpl::syntax::parse(torpl::diag::FileId(0), &text);
    println!("{:#?}", p.program);
    let mut files = torpl::diag::Files::new();
    files.add(path, text);
    print!("{}", torpl::diag::render::human(&files, &p.diagnostics, false));
}
