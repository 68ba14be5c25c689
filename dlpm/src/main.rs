//! `dlpm`: the physics of the double layer planar motor from the command line, without any
//! FMI master. SI units throughout; `--json` prints machine-readable output.

mod cli_modes;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "dlpm",
    version,
    about = "Double layer planar motor: geometry, forces, modes, coupling, controller"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the version of the physics library.
    Version,
    /// Flexible modes of the magnet plate: frequencies, damping, effective masses (eq. (3)).
    Modes(cli_modes::ModesArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), String> = match cli.command {
        Command::Version => {
            println!("dlpm {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        Command::Modes(args) => cli_modes::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dlpm: error: {e}");
            ExitCode::FAILURE
        }
    }
}
