//! The `gasvdb` command: a thin layer over the `gasvdb` library (see [`cli`]).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
