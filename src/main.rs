//! The `castl` command.

fn main() -> std::process::ExitCode {
    castl::cli::main()
}
