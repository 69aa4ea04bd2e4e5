//! `adcs`: the one user-facing command. Thin: parses arguments, calls the libraries in
//! `crates/`, prints. Every failure is reported once, here, with a documented exit code.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // The floating-point mode of every simulating process (the nodes set it too): see
    // `adcs_fsw::fp`.
    adcs_fsw::fp::flush_subnormals_to_zero();
    cli::main()
}
