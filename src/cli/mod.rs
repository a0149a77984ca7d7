//! The `erodem` command line: one file per subcommand, each with a clap `Args` struct and a
//! `run(&Args) -> Result<(), CliError>`.

pub mod clump;
pub mod dem;

use clap::{Parser, Subcommand};

pub mod drag;
pub mod inspect;
pub mod locate;
pub mod run;

/// An error that ends a subcommand: printed as one line `erodem: <message>`, exit code 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct CliError(pub String);

impl CliError {
    pub fn new(msg: impl Into<String>) -> Self {
        Self(msg.into())
    }
}

#[derive(Debug, Parser)]
#[command(name = "erodem", version, about = "CFD-DEM erosion of pipe walls by non-spherical particles")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Drag coefficient of one drag law at one (Re, phi, alpha), printed as JSON.
    Drag(drag::Args),
    /// Build a multi-sphere clump and print its mass properties as JSON.
    Clump(clump::Args),
    /// Print the mesh of an OpenFOAM case as JSON: counts, total volume (m³), patches.
    Inspect(inspect::Args),
    /// Print the cell holding the point X Y Z (m), or `outside`.
    Locate(locate::Args),
    /// Run the particles of a case (DEM only: no fluid or a uniform one), writing postProcessing/dem/.
    Dem(dem::Args),
    /// Run a case's transient with the Rust fluid (and its particles), writing time folders.
    ///
    /// The Rust fluid runs as one process (threads: --threads), never decomposed: for parallel
    /// runs through OpenFOAM's decomposition use demPimpleFoam (docs/parallel.md).
    Run(run::Args),
}

/// Parses the process arguments, runs the subcommand and returns the exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match run(cli.command) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("erodem: {e}");
            1
        }
    }
}

fn run(command: Command) -> Result<(), CliError> {
    match command {
        Command::Drag(args) => drag::run(&args),
        Command::Clump(a) => clump::run(&a),
        Command::Inspect(a) => inspect::run(&a),
        Command::Locate(a) => locate::run(&a),
        Command::Dem(a) => dem::run(&a),
        Command::Run(a) => run::run(&a),
    }
}
