//! Adapter discovery and device creation.

use wgpu::{Adapter, AdapterInfo, Backends, DeviceType};

/// What `wingfarm adapters` shows of an adapter; `index` is what `--adapter INDEX` selects.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterSummary {
    pub index: usize,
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

impl AdapterSummary {
    /// Whether this is a software adapter (device type `Cpu`, e.g. llvmpipe).
    pub fn is_software(&self) -> bool {
        self.device_type == format!("{:?}", DeviceType::Cpu)
    }
}

/// Why no device could be had.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no wgpu adapter found (install a Vulkan driver, e.g. mesa-vulkan-drivers for the lavapipe software adapter)"
    )]
    NoAdapter,
    #[error("no adapter matches '{0}'; `wingfarm adapters` lists them")]
    NoMatch(String),
    #[error("could not create a device on '{adapter}': {reason}")]
    Device { adapter: String, reason: String },
    #[error("{0}")]
    Layout(#[from] crate::farm::layout::LayoutError),
    #[error(
        "the adapter completed only {done} of {asked} steps of candidate {candidate} in one run (it cuts long invocations short); use fewer steps per dispatch"
    )]
    Truncated {
        candidate: usize,
        done: u32,
        asked: u32,
    },
    #[error(
        "candidate {candidate} ran out of the adapter's loop budget in a dispatch of {steps_per_dispatch} steps (its loops were cut short: results discarded); use fewer steps per dispatch"
    )]
    LoopBudget {
        candidate: usize,
        steps_per_dispatch: u32,
    },
    #[error("not supported on the GPU backend: {0}")]
    Unsupported(String),
    #[error("GPU readback failed: {0}")]
    Readback(String),
}

/// The adapters of the primary backends (Vulkan, Metal, DX12, WebGPU), or of every backend when
/// `all` (OpenGL too, which the farm does not use); `WGPU_BACKEND` narrows the set further.
fn adapters(all: bool) -> Vec<Adapter> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if !all {
        desc.backends &= Backends::PRIMARY;
    }
    let backends = desc.backends;
    pollster::block_on(wgpu::Instance::new(desc).enumerate_adapters(backends))
}

fn summary(index: usize, info: &AdapterInfo) -> AdapterSummary {
    AdapterSummary {
        index,
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: info.driver.clone(),
        driver_info: info.driver_info.clone(),
        vendor: info.vendor,
        device: info.device,
    }
}

/// Every adapter wgpu finds (see [`adapters`]), in its enumeration order.
pub fn list_adapters(all: bool) -> Vec<AdapterSummary> {
    adapters(all)
        .iter()
        .enumerate()
        .map(|(i, a)| summary(i, &a.get_info()))
        .collect()
}

/// Rank of a device type: discrete GPUs first, software adapters last.
fn capability_rank(t: DeviceType) -> u32 {
    match t {
        DeviceType::DiscreteGpu => 4,
        DeviceType::IntegratedGpu => 3,
        DeviceType::VirtualGpu => 2,
        DeviceType::Cpu => 1,
        DeviceType::Other => 0,
    }
}

/// How a flight batch's kernel maps candidates onto the adapter's invocations (skeleton batches,
/// which have no feathers to split, always use [`Kernel::Invocations`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kernel {
    /// One candidate per invocation (`step_batch`): what a software adapter runs fastest, its
    /// SIMD lanes over candidates.
    Invocations,
    /// One candidate per workgroup (`step_batch_lanes`, shaders/lanes.wgsl): the feathers'
    /// aerodynamics split over the workgroup's lanes, for hardware adapters.
    Lanes,
}

impl Kernel {
    /// The kernel for an adapter: [`Kernel::Lanes`] on hardware, [`Kernel::Invocations`] on a
    /// software adapter.
    pub fn for_adapter(adapter: &AdapterSummary) -> Self {
        if adapter.is_software() {
            Kernel::Invocations
        } else {
            Kernel::Lanes
        }
    }

    /// The kernel `WINGFARM_KERNEL` names (`invocations` or `lanes`), if it is set.
    pub fn from_env() -> Result<Option<Self>, GpuError> {
        use clap::ValueEnum;
        match std::env::var("WINGFARM_KERNEL") {
            Ok(v) => Kernel::from_str(&v, true).map(Some).map_err(|_| {
                GpuError::Unsupported(format!(
                    "WINGFARM_KERNEL={v}: expected invocations or lanes"
                ))
            }),
            Err(_) => Ok(None),
        }
    }
}

/// A device and its queue on one adapter.
pub struct GpuContext {
    pub adapter: AdapterSummary,
    /// The flight batches' kernel: [`Kernel::from_env`], else [`Kernel::for_adapter`]; it may be
    /// set otherwise before a batch is built.
    pub kernel: Kernel,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Whether the device has `Features::PIPELINE_CACHE` (requested whenever the adapter has it;
    /// see [`super::pipeline_cache`]).
    pub pipeline_cache: bool,
    /// Whether kernels are built without naga's run-time checks where [`super::checks`] proves
    /// them unneeded: on Vulkan adapters (whose required robust buffer access keeps buffer
    /// accesses inside their bindings) unless `WINGFARM_SHADER_CHECKS=on`; see
    /// [`shader_checks_from_env`].
    pub prove_checks: bool,
}

/// `WINGFARM_SHADER_CHECKS`: `on` keeps naga's run-time checks in every kernel, `proven` (the
/// default) drops them from kernels proven not to need them; `Ok(true)` for the latter.
pub fn shader_checks_from_env() -> Result<bool, GpuError> {
    match std::env::var("WINGFARM_SHADER_CHECKS").as_deref() {
        Err(_) | Ok("proven") => Ok(true),
        Ok("on") => Ok(false),
        Ok(v) => Err(GpuError::Unsupported(format!(
            "WINGFARM_SHADER_CHECKS={v}: expected on or proven"
        ))),
    }
}

impl GpuContext {
    /// Invocations per workgroup of the batch kernels on this adapter: fewer on a software
    /// adapter (see [`WORKGROUP_SIZE_CPU`](crate::farm::layout::WORKGROUP_SIZE_CPU)).
    pub fn workgroup_size(&self) -> u32 {
        if self.adapter.is_software() {
            crate::farm::layout::WORKGROUP_SIZE_CPU
        } else {
            crate::farm::layout::WORKGROUP_SIZE
        }
    }

    /// Opens the adapter chosen by `selector` — its index in `list_adapters(false)` or a
    /// case-insensitive part of its name — or, without one, the most capable adapter.
    pub fn new(selector: Option<&str>) -> Result<Self, GpuError> {
        let chosen_kernel = Kernel::from_env()?;
        let prove_checks = shader_checks_from_env()?;
        let all = adapters(false);
        if all.is_empty() {
            return Err(GpuError::NoAdapter);
        }
        let index = match selector {
            Some(s) => match s.parse::<usize>() {
                Ok(i) if i < all.len() => i,
                _ => {
                    let needle = s.to_lowercase();
                    all.iter()
                        .position(|a| a.get_info().name.to_lowercase().contains(&needle))
                        .ok_or_else(|| GpuError::NoMatch(s.to_string()))?
                }
            },
            None => (0..all.len())
                .max_by_key(|&i| {
                    (
                        capability_rank(all[i].get_info().device_type),
                        std::cmp::Reverse(i),
                    )
                })
                .expect("non-empty"),
        };
        let adapter = &all[index];
        let info = adapter.get_info();
        let limits = adapter.limits();
        let features = adapter.features() & wgpu::Features::PIPELINE_CACHE;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("wingfarm"),
            required_features: features,
            required_limits: wgpu::Limits {
                max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
                max_buffer_size: limits.max_buffer_size,
                max_uniform_buffer_binding_size: limits.max_uniform_buffer_binding_size,
                max_storage_buffers_per_shader_stage:
                    limits.max_storage_buffers_per_shader_stage.min(16),
                max_compute_workgroups_per_dimension: limits.max_compute_workgroups_per_dimension,
                ..wgpu::Limits::downlevel_defaults()
            },
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device {
            adapter: info.name.clone(),
            reason: e.to_string(),
        })?;
        let vulkan = info.backend == wgpu::Backend::Vulkan;
        let adapter = summary(index, &info);
        Ok(Self {
            prove_checks: prove_checks && vulkan,
            kernel: chosen_kernel.unwrap_or_else(|| Kernel::for_adapter(&adapter)),
            adapter,
            device,
            queue,
            pipeline_cache: features.contains(wgpu::Features::PIPELINE_CACHE),
        })
    }
}
