//! The `editor` binary: parses the command line and hands off to the library. Errors end as
//! one line on stderr and a non-zero exit code, never a panic trace.

use std::process::ExitCode;

fn main() -> ExitCode {
    editor::cli::main()
}
