//! `wingfarm params FLIGHT --default`: print a valid wingbeat parameter file to start from
//! ([`wingfarm::flight::default_params`]); without `--default`, the flight's own `params` file
//! (validated).

use std::path::PathBuf;

use wingfarm::flight::default_params;

use super::CliError;

/// Arguments of `params`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Flight scene (TOML).
    pub flight: PathBuf,
    /// Print the default parameters for the flight's bird (see README § `wingfarm params`).
    #[arg(long)]
    pub default: bool,
}

/// Runs `params`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let flight = super::evaluate::load(&args.flight)?;
    if flight.flyer.wingbeat.is_none() {
        return Err(CliError::Input(format!(
            "{}: the bird {} has no [wingbeat] section (prescribed kinematics): it takes no \
             wingbeat parameters",
            args.flight.display(),
            flight.bird_file.display()
        )));
    }
    let (p, origin) = if args.default {
        (
            default_params(&flight.flyer),
            format!(
                "default wingbeat parameters for {}",
                flight.flyer.model.name
            ),
        )
    } else {
        match (flight.params, &flight.params_file) {
            (Some(p), Some(f)) => (p, format!("from {}", f.display())),
            _ => {
                return Err(CliError::Input(format!(
                    "{}: the flight names no `params` file; use --default",
                    args.flight.display()
                )));
            }
        }
    };
    let text = format!(
        "# Wingbeat parameters (27 values in [0, 1]; Wu & Popovic 2003 Table 1), {origin}.\n\
         # Use with: wingfarm evaluate {} --params THIS_FILE.toml\n{}",
        args.flight.display(),
        p.to_toml_string()
    );
    super::emit(&text)
}
