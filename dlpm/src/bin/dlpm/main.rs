//! `dlpm`: the physics of the double layer planar motor from the command line, without any
//! FMI master. SI units throughout; `--json` prints machine-readable output.

mod closed_loop;
mod controller;
mod em;
mod ilc;
mod modes;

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
    /// Per-DOF feedback design: plant gain, continuous controller, discrete SOS.
    Controller(controller::ControllerArgs),
    /// Magnet plate (plate frame), coils (stator frame), mass properties and active coils.
    Geometry {
        /// Pose x,y,z,rx,ry,rz (m, rad); default: nominal levitation at x = y = 0.
        #[arg(long, allow_hyphen_values = true)]
        pose: Option<String>,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        em: em::EmArgs,
    },
    /// Force per ampere of one coil on every magnet, and the wrench about the centre of mass.
    Force {
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Coil id 1..160.
        #[arg(long)]
        coil: usize,
        /// Use the direct (reference) model (the only one implemented here).
        #[arg(long)]
        direct: bool,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        em: em::EmArgs,
    },
    /// Coupling maps: `--rank-map` checks rank(M^r) = 6 with any coil removed over the stroke;
    /// `--build-tables [DIR]` loads or builds the coupling tables into DIR (default: the cache
    /// directory the FMUs use, `$DLPM_CACHE_DIR`, else `$XDG_CACHE_HOME/dlpm`, else
    /// `~/.cache/dlpm`).
    Coupling {
        #[arg(long)]
        rank_map: bool,
        #[arg(long, value_name = "DIR", num_args = 0..=1)]
        build_tables: Option<Option<std::path::PathBuf>>,
        /// Per flexible mode, the plate position (nominal levitation, on a grid of `--step` within
        /// ±`--half-range` of the stator centre) and the amplifier with the largest modal force
        /// per ampere among the selective ones (`--max-leak`): the experiments' disturbance coil
        /// (docs/design.md §6). Uses the nominal tables (cache directory `DLPM_CACHE_DIR`).
        #[arg(long)]
        modal_choice: bool,
        /// Selectivity bound of --modal-choice: the uncontrolled modes' response on the
        /// auxiliary beams at the driven mode's frequency, relative to its own (RMS); `inf`
        /// takes the strongest amplifier whatever it leaks.
        #[arg(long, default_value_t = 0.05)]
        max_leak: f64,
        /// n_f^c of --modal-choice's selectivity: modes above it are the uncontrolled ones.
        #[arg(long, default_value_t = 4)]
        controlled: usize,
        /// Half range of the search in x and y, m.
        #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
        half_range: f64,
        /// Grid step of the search, m.
        #[arg(long, default_value_t = 0.005)]
        step: f64,
        /// Grid points per axis in x and y (n² poses).
        #[arg(long, default_value_t = 10)]
        grid: usize,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        em: em::EmArgs,
    },
    /// Flexible modes of the magnet plate: frequencies, damping, effective masses (eq. (3)).
    Modes(modes::ModesArgs),
    /// One scenario of plant + controller in-process (no FMI), with its tracking errors.
    ClosedLoop(closed_loop::ClosedLoopArgs),
    /// Learns the motion's feedforward wrench by iterative learning control over trials of the
    /// in-process loop; --out writes a controller config file ({"learned_ff": …}).
    Ilc(ilc::IlcArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), String> = match cli.command {
        Command::Version => {
            println!("dlpm {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        Command::Controller(args) => controller::run(&args),
        Command::Geometry { pose, json, em } => {
            em::geometry(&em, pose.as_deref(), json).map(|s| println!("{s}"))
        }
        Command::Force {
            pose,
            coil,
            direct: _,
            json,
            em,
        } => em::force(&em, &pose, coil, json).map(|s| println!("{s}")),
        Command::Coupling {
            rank_map,
            build_tables,
            modal_choice,
            max_leak,
            controlled,
            half_range,
            step,
            grid,
            json,
            em,
        } => {
            if modal_choice {
                em::modal_choice(&em, half_range, step, controlled, max_leak, json)
                    .map(|s| println!("{s}"))
            } else if let Some(dir) = build_tables {
                let dir = dir.unwrap_or_else(dlpm::em::actuation::cache_dir);
                em::build_tables(&em, &dir, json).map(|s| println!("{s}"))
            } else if rank_map {
                em::rank_map(&em, grid, json).map(|s| println!("{s}"))
            } else {
                Err("coupling: expected --rank-map, --build-tables [DIR] or --modal-choice".into())
            }
        }
        Command::Modes(args) => modes::run(&args),
        Command::ClosedLoop(args) => closed_loop::closed_loop(&args).map(|s| println!("{s}")),
        Command::Ilc(args) => ilc::ilc(&args).map(|s| println!("{s}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dlpm: error: {e}");
            ExitCode::FAILURE
        }
    }
}
