//! `echelon`: run, inspect and reproduce fault-tolerant event-triggered formation scenarios.

fn main() -> std::process::ExitCode {
    echelon::cli::main()
}
