//! The `torpl` binary: everything is in the library's `cli` module, run on a
//! thread whose stack does not depend on the shell's `ulimit -s`: a check
//! expands a chain of 10,000 macros 10,000 calls deep.

fn main() -> std::process::ExitCode {
    let work = std::thread::Builder::new()
        .name("torpl".into())
        .stack_size(torpl::syntax::DEEP_STACK_BYTES)
        .spawn(torpl::cli::main);
    match work {
        // A panic was printed by the hook; resume it, as if on this thread.
        Ok(thread) => thread
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
        // No thread to be had: run here, on the main thread's stack.
        Err(_) => torpl::cli::main(),
    }
}
