//! The `granconv` command: arguments, progress display and exit codes over
//! the `granconv` library.

mod cli;

fn main() {
    std::process::exit(cli::main());
}
