//! wgpu host side: device creation ([`context`]), the shader source ([`shaders`]), the batch
//! of candidate states that the kernels step ([`batch`]) and the pipelines kept on disk
//! ([`pipeline_cache`]).

pub mod batch;
pub mod checks;
pub mod context;
pub mod flight;
pub mod pipeline_cache;
pub mod schedule;
pub mod shaders;

pub use batch::{BuildTimes, GpuBatch};
pub use context::{AdapterSummary, GpuContext, GpuError, Kernel, list_adapters};
pub use flight::{BatchTimes, GpuFlight};
