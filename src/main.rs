//! The `gasvdb` command: see [`gasvdb::cli`].

fn main() -> std::process::ExitCode {
    gasvdb::cli::main()
}
