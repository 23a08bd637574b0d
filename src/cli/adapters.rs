//! `wingfarm adapters [--json] [--all]`: the GPU adapters wgpu finds.

use super::{CliError, emit};

/// Arguments of `adapters`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the list as JSON on stdout (an empty array when there is none).
    #[arg(long)]
    pub json: bool,
    /// Also probe the secondary backends (OpenGL), which the GPU farm does not use.
    #[arg(long)]
    pub all: bool,
}

/// The adapters of the primary backends, or of every backend when `all`.
pub fn list(all: bool) -> Vec<wingfarm::farm::gpu::AdapterSummary> {
    wingfarm::farm::gpu::list_adapters(all)
}

/// Runs `adapters`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let adapters = list(args.all);
    use std::fmt::Write as _;
    let mut o = String::new();
    if args.json {
        let json =
            serde_json::to_string_pretty(&adapters).map_err(|e| CliError::Other(e.into()))?;
        let _ = writeln!(o, "{json}");
    } else if adapters.is_empty() {
        let _ = writeln!(
            o,
            "no GPU adapter found (backends probed: {}); GPU farms are unavailable",
            if args.all {
                "all"
            } else {
                "primary: Vulkan, Metal, DX12, WebGPU"
            }
        );
    } else {
        for a in &adapters {
            let _ = writeln!(
                o,
                "{}: {} — backend {}, type {}, driver {} {}",
                a.index, a.name, a.backend, a.device_type, a.driver, a.driver_info
            );
        }
    }
    emit(&o)
}
