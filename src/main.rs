//! `hcr-explorer`: see `hcr-explorer --help` and the README.

use std::process::ExitCode;

fn main() -> ExitCode {
    hcr_explorer::units::return_freed_memory();
    match hcr_explorer::io::cli::run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
