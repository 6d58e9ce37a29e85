//! `gains design` and `gains check`: the section-3.4 design in closed form, and every condition of a gain set
//! with both sides, for the paper's Table 1 vehicle or the one a mission's `[params]` describe.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::{ExitCode, Failure, bad_input, write_new};
use crate::control::Gains;
use crate::control::design::{self, DesignInputs};
use crate::mission::Mission;
use crate::params::PhysicalParams;

/// `gains` subcommands.
#[derive(Debug, Subcommand)]
pub enum GainsCommand {
    /// Print the gains of the section-3.4 design as TOML.
    Design {
        /// Design inputs.
        #[command(flatten)]
        inputs: DesignArgs,
        /// Also write them to this file (never overwritten).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print every section-3.4 condition for a gains file; exit 1 if a bound is violated.
    Check {
        /// Gains TOML file.
        file: PathBuf,
        /// Design inputs the bounds depend on.
        #[command(flatten)]
        inputs: DesignArgs,
    },
}

/// Inputs of the section-3.4 design.
#[derive(Debug, Clone, Args)]
pub struct DesignArgs {
    /// Thrust-to-weight ratio a (u_max = a m g); default: the vehicle's.
    #[arg(long)]
    pub a: Option<f64>,
    /// Pitch bound theta_max, degrees.
    #[arg(long, default_value_t = design::DEFAULT_THETA_MAX_DEG)]
    pub theta_max_deg: f64,
    /// Largest |zddot_d| of the reference, m/s^2.
    #[arg(long, default_value_t = DesignInputs::default().zddot_d_max)]
    pub zddot_max: f64,
    /// Largest |xddot_d| of the reference, m/s^2.
    #[arg(long, default_value_t = DesignInputs::default().xddot_d_max)]
    pub xddot_max: f64,
    /// Largest |thetaddot_d|, rad/s^2.
    #[arg(long, default_value_t = DesignInputs::default().thetaddot_d_max)]
    pub thetaddot_max: f64,
    /// Free gain Kz2 (altitude linear zone).
    #[arg(long, default_value_t = DesignInputs::default().kz2)]
    pub kz2: f64,
    /// Free gain Kt2 (pitch linear zone).
    #[arg(long, default_value_t = DesignInputs::default().kt2)]
    pub kt2: f64,
    /// Free gain Kx2 (horizontal linear zone).
    #[arg(long, default_value_t = DesignInputs::default().kx2)]
    pub kx2: f64,
    /// Design for (or check against) the vehicle of this mission's `[params]` instead of Table 1's.
    #[arg(long)]
    pub mission: Option<PathBuf>,
}

impl DesignArgs {
    /// The vehicle: the mission's parameters, or Table 1's; and its name for the output.
    pub fn vehicle(&self) -> Result<(PhysicalParams, String), Failure> {
        match &self.mission {
            Some(p) => {
                let m = Mission::load(p)?;
                Ok((m.params, format!("the vehicle of {}", p.display())))
            }
            None => Ok((
                PhysicalParams::default(),
                "the paper's Table 1 vehicle".into(),
            )),
        }
    }

    /// As [`DesignInputs`] for the vehicle `p` (whose thrust-to-weight ratio is the default `a`).
    pub fn inputs(&self, p: &PhysicalParams) -> DesignInputs {
        DesignInputs {
            a: self.a.unwrap_or(p.thrust_to_weight),
            theta_max_rad: self.theta_max_deg.to_radians(),
            zddot_d_max: self.zddot_max,
            xddot_d_max: self.xddot_max,
            thetaddot_d_max: self.thetaddot_max,
            kz2: self.kz2,
            kt2: self.kt2,
            kx2: self.kx2,
        }
    }
}

/// Runs a `gains` subcommand.
pub fn run(c: &GainsCommand) -> Result<(), Failure> {
    match c {
        GainsCommand::Design { inputs, out } => design_gains(inputs, out.as_deref()),
        GainsCommand::Check { file, inputs } => check_gains(file, inputs),
    }
}

fn design_gains(args: &DesignArgs, out: Option<&Path>) -> Result<(), Failure> {
    let (p, vehicle) = args.vehicle()?;
    let d = args.inputs(&p);
    let g = design::design(&p, &d).map_err(bad_input)?;
    let b = design::bounds(&p, &d);
    let text = format!(
        "# Gains of the section-3.4 design (pvtol-station gains design), for {vehicle}.\n\
         # Inputs: a = {}, theta_max = {} deg, |zddot_d|max = {} m/s^2, |xddot_d|max = {} m/s^2,\n\
         # |thetaddot_d|max = {} rad/s^2, Kz2 = {}, Kt2 = {}, Kx2 = {}.\n\
         # Bounds: B_z = {}, B_t = {}, B_x = {}.\n{}",
        d.a,
        args.theta_max_deg,
        d.zddot_d_max,
        d.xddot_d_max,
        d.thetaddot_d_max,
        d.kz2,
        d.kt2,
        d.kx2,
        b.b_z,
        b.b_t,
        b.b_x,
        g.to_toml()
    );
    print!("{text}");
    if let Some(path) = out {
        write_new(path, &text)?;
    }
    Ok(())
}

fn check_gains(file: &Path, args: &DesignArgs) -> Result<(), Failure> {
    let g = Gains::load(file)?;
    let (p, vehicle) = args.vehicle()?;
    let d = args.inputs(&p);
    d.validate().map_err(bad_input)?;
    let conditions = design::check(&g, &p, &d);
    println!("section-3.4 conditions for {}, {vehicle}:", file.display());
    for c in &conditions {
        println!("  {}", c.describe());
    }
    let violated: Vec<_> = conditions
        .iter()
        .filter(|c| c.is_bound() && !c.holds())
        .map(|c| c.text)
        .collect();
    if violated.is_empty() {
        println!("all bounds hold");
        Ok(())
    } else {
        Err(Failure::new(
            ExitCode::Failed,
            format!(
                "{}: bound violated: {}",
                file.display(),
                violated.join(", ")
            ),
        ))
    }
}
