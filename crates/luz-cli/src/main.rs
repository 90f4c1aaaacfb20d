//! `luz`: renders Mitsuba 3 XML scenes to EXR (the commands live in the `luz_cli` library).

use std::process::ExitCode;

fn main() -> ExitCode {
    if let Err(e) = luz_cli::check_cpu() {
        luz_cli::tell!("error: {e}");
        return ExitCode::from(1);
    }
    match luz_cli::parse_args(std::env::args_os()) {
        Ok(command) => luz_cli::run(&command),
        Err(e) => e.exit(),
    }
}
