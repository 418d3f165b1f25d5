//! The `torpl` command line: argument parsing with clap and one function per subcommand.
