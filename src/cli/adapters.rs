//! `wingfarm adapters [--json]`: the GPU adapters wgpu finds (all backends).

use serde::Serialize;

use super::CliError;

/// Arguments of `adapters`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the list as JSON on stdout (an empty array when there is none).
    #[arg(long)]
    pub json: bool,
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

/// Every adapter of every backend wgpu was built with (honours `WGPU_BACKEND`).
pub fn list() -> Vec<AdapterSummary> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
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
    let adapters = list();
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&adapters).map_err(|e| CliError::Other(e.into()))?
        );
    } else if adapters.is_empty() {
        println!("no GPU adapter found (wgpu enumerated every backend); GPU farms are unavailable");
    } else {
        for (k, a) in adapters.iter().enumerate() {
            println!(
                "{k}: {} — backend {}, type {}, driver {} {}",
                a.name, a.backend, a.device_type, a.driver, a.driver_info
            );
        }
    }
    Ok(())
}
