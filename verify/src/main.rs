//! `photon-verify`: see the library crate for what each subcommand does.

fn main() -> std::process::ExitCode {
    photon_verify::cli::main()
}
