//! `flexjoint`: load, generate, evaluate and study elastic-joint robots.

use clap::Parser;
use flexjoint_cli::CliError;
use flexjoint_cli::args::Cli;
use flexjoint_cli::console::{self, note};
use flexjoint_cli::output;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to stdout, usage errors to stderr; neither may panic, and
            // the values clap echoes are the user's text (escaped like every message).
            let text = e.render().to_string();
            if e.use_stderr() {
                note(text.trim_end());
            } else if console::print(&text).is_err() {
                return ExitCode::from(141);
            }
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    output::install_interrupt_cleanup();
    let result = cli.command.run();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::BrokenPipe) => ExitCode::from(141),
        Err(e) => {
            console::error(&e);
            ExitCode::FAILURE
        }
    }
}
