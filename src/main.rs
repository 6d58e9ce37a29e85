//! The `pvtol-station` binary.

use clap::Parser as _;

fn main() {
    let cli = pvtol_station::cli::Cli::parse();
    std::process::exit(pvtol_station::cli::main_with(cli));
}
