//! The `castl` command.

// mimalloc: grounding a large task makes millions of small allocations, which glibc's malloc
// serves (and frees) about twice as slowly. Built with `override`, it also serves the C and
// C++ allocations of CaDiCaL (and Z3): see ARCHITECTURE.md.
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    castl::cli::main()
}
