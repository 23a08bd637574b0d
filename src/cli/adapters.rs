//! `wingfarm adapters [--json] [--all]`: the GPU adapters wgpu finds.

use serde::Serialize;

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

/// One adapter.
#[derive(Serialize, Debug)]
pub struct AdapterSummary {
    pub name: String,
    /// Vulkan, Metal, Dx12, Gl, …
    pub backend: String,
    /// DiscreteGpu, IntegratedGpu, VirtualGpu, Cpu (a software rasterizer such as llvmpipe), Other.
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    /// PCI vendor and device ids.
    pub vendor: u32,
    pub device: u32,
}

/// The adapters of the primary backends (Vulkan, Metal, DX12, WebGPU), or of every backend when
/// `all`; `WGPU_BACKEND` narrows the set further.
pub fn list(all: bool) -> Vec<AdapterSummary> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if !all {
        desc.backends &= wgpu::Backends::PRIMARY;
    }
    let backends = desc.backends;
    let instance = wgpu::Instance::new(desc);
    pollster::block_on(instance.enumerate_adapters(backends))
        .into_iter()
        .map(|a| {
            let i = a.get_info();
            AdapterSummary {
                name: i.name,
                backend: format!("{:?}", i.backend),
                device_type: format!("{:?}", i.device_type),
                driver: i.driver,
                driver_info: i.driver_info,
                vendor: i.vendor,
                device: i.device,
            }
        })
        .collect()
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
        for (k, a) in adapters.iter().enumerate() {
            let _ = writeln!(
                o,
                "{k}: {} — backend {}, type {}, driver {} {}",
                a.name, a.backend, a.device_type, a.driver, a.driver_info
            );
        }
    }
    emit(&o)
}
