//! The `gasvdb` command: a thin layer over the `gasvdb` library (see [`cli`]).

mod cli;

/// mimalloc rather than glibc's malloc: a bake allocates a leaf per 512 voxels on every
/// worker thread, and glibc grows a thread's arena with an `mprotect` per page (a quarter of
/// a dense 256³ bake's time).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    cli::main()
}
