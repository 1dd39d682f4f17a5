//! The `walkmimic` command line (see `walkmimic --help`).
fn main() -> std::process::ExitCode {
    walkmimic::cli::main()
}
