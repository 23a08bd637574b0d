//! `wingfarm export FORMAT SCENE -o FILE`: write a scene in another simulator's format.

use std::path::PathBuf;

use anyhow::Context;
use wingfarm::export::atomic::write_atomic;

use super::{CliError, load_scene};

/// Export formats.
#[derive(clap::Subcommand, Debug)]
pub enum Format {
    /// MuJoCo MJCF: one body per scene link, same joint names and order, full inertias, visual-only
    /// geometry (no contacts), gravity and air density in <option>.
    Mjcf(MjcfArgs),
}

/// Arguments of `export mjcf`.
#[derive(clap::Args, Debug)]
pub struct MjcfArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Output MJCF file (written atomically: it appears only when complete).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Runs `export`.
pub fn run(format: &Format) -> Result<(), CliError> {
    match format {
        Format::Mjcf(a) => {
            let model = load_scene(&a.scene)?;
            let xml = wingfarm::export::mjcf::to_mjcf(&model)
                .with_context(|| format!("cannot export {} as MJCF", a.scene.display()))?;
            write_atomic(&a.output, xml.as_bytes())?;
            eprintln!("wrote {}", a.output.display());
            Ok(())
        }
    }
}
