//! The `torpl` binary: everything is in the library's `cli` module.

fn main() -> std::process::ExitCode {
    torpl::cli::main()
}
