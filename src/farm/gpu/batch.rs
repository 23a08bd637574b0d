//! A batch of candidate states on the device, stepped by the `step_batch` kernel.
//!
//! Pipelines, the bind group and the staging buffers are built once per batch object and reused
//! for every run; state stays on the device between dispatches.

use bytemuck::Zeroable;
use wgpu::util::DeviceExt;

use super::context::{GpuContext, GpuError};
use super::shaders::batch_module_source;
use crate::farm::layout::{MAX_BODIES, MAX_NQ, MAX_NV, StepParams, WORKGROUP_SIZE, pack_model};
use crate::model::Model;
use crate::reference::{Integrator, State};

/// Floats per candidate written by the `probe_dynamics` kernel: q̈ (MAX_NV), then per body the
/// world position (3) and world rotation (9, column-major).
pub const PROBE_STRIDE: usize = MAX_NV + MAX_BODIES * 12;

/// Steps of the calibration dispatch (also the cap of steps per dispatch).
pub const CALIBRATION_STEPS: u32 = 256;

/// One candidate's probe: the dynamics stage's q̈ and the kinematics stage's world poses.
#[derive(Clone, Debug)]
pub struct Probe {
    pub qdd: Vec<f32>,
    pub world_pos: Vec<[f32; 3]>,
    /// Column-major body → world rotation.
    pub world_rot: Vec<[f32; 9]>,
}

/// Candidate states on the device with the pipelines that step them.
pub struct GpuBatch {
    device: wgpu::Device,
    queue: wgpu::Queue,
    capacity: usize,
    nq: usize,
    nv: usize,
    n_bodies: usize,
    params: wgpu::Buffer,
    q: wgpu::Buffer,
    v: wgpu::Buffer,
    status: wgpu::Buffer,
    tau: wgpu::Buffer,
    probe: wgpu::Buffer,
    progress: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// Most steps one dispatch may ask of an invocation on this adapter, per integrator
    /// (Euler, RK4), found by calibration.
    max_steps: [u32; 2],
    bind_group: wgpu::BindGroup,
    step_pipeline: wgpu::ComputePipeline,
    probe_pipeline: wgpu::ComputePipeline,
}

fn storage(device: &wgpu::Device, label: &str, bytes: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16) as u64,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

fn layout_entry(binding: u32, ty: wgpu::BufferBindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl GpuBatch {
    /// Packs `model` and allocates room for `capacity` candidates.
    pub fn new(ctx: &GpuContext, model: &Model, capacity: usize) -> Result<Self, GpuError> {
        let device = ctx.device.clone();
        let (header, bodies) = pack_model(model)?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("wingfarm batch"),
            source: wgpu::ShaderSource::Wgsl(batch_module_source(model)?.into()),
        });
        let header_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("model header"),
            contents: bytemuck::bytes_of(&header),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bodies_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bodies"),
            contents: bytemuck::cast_slice(&bodies),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("step params"),
            size: std::mem::size_of::<StepParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let f = 4;
        let q = storage(&device, "q", capacity * MAX_NQ * f);
        let v = storage(&device, "v", capacity * MAX_NV * f);
        let status = storage(&device, "status", capacity * 4);
        let tau = storage(&device, "tau_in", capacity * MAX_NV * f);
        let probe = storage(&device, "probe", capacity * PROBE_STRIDE * f);
        let progress = storage(&device, "progress", capacity.max(1) * 4);
        let staging_bytes = (capacity * MAX_NQ.max(PROBE_STRIDE) * f).max(16);
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: staging_bytes as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        use wgpu::BufferBindingType::{Storage, Uniform};
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("batch"),
            entries: &[
                layout_entry(0, Uniform),
                layout_entry(1, Storage { read_only: true }),
                layout_entry(2, Uniform),
                layout_entry(3, Storage { read_only: false }),
                layout_entry(4, Storage { read_only: false }),
                layout_entry(5, Storage { read_only: false }),
                layout_entry(6, Storage { read_only: true }),
                layout_entry(7, Storage { read_only: false }),
                layout_entry(8, Storage { read_only: false }),
            ],
        });
        let buffers = [
            &header_buf,
            &bodies_buf,
            &params,
            &q,
            &v,
            &status,
            &tau,
            &probe,
            &progress,
        ];
        let entries: Vec<wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("batch"),
            layout: &bgl,
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("batch"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let step_pipeline = pipeline("step_batch");
        let probe_pipeline = pipeline("probe_dynamics");
        let mut batch = Self {
            queue: ctx.queue.clone(),
            capacity,
            nq: model.nq,
            nv: model.nv,
            n_bodies: model.bodies.len(),
            params,
            q,
            v,
            status,
            tau,
            probe,
            progress,
            staging,
            max_steps: [CALIBRATION_STEPS; 2],
            bind_group,
            step_pipeline,
            probe_pipeline,
            device,
        };
        batch.calibrate(model)?;
        Ok(batch)
    }

    /// Finds how many steps one invocation completes in a single dispatch on this adapter: one
    /// candidate at rest runs [`CALIBRATION_STEPS`] tiny steps; if it completes fewer, dispatches
    /// are limited to half of what it completed.
    fn calibrate(&mut self, model: &Model) -> Result<(), GpuError> {
        let rest = State {
            t: 0.0,
            q: model.neutral_q().iter().map(|&x| x as f32).collect(),
            v: vec![0.0; model.nv],
        };
        for (k, integrator) in [Integrator::Euler, Integrator::Rk4].into_iter().enumerate() {
            self.upload(std::slice::from_ref(&rest), None);
            self.dispatch_steps(1, CALIBRATION_STEPS, 0, 1e-7, 0.0, integrator);
            let done = self.read_u32(&self.progress, 1)?[0];
            self.max_steps[k] = if done >= CALIBRATION_STEPS {
                CALIBRATION_STEPS
            } else {
                (done / 2).max(1)
            };
        }
        Ok(())
    }

    /// Most steps per dispatch on this adapter for `integrator` (see [`GpuBatch::run`]).
    pub fn max_steps_per_dispatch(&self, integrator: Integrator) -> u32 {
        self.max_steps[integrator as usize]
    }

    /// Candidates the batch holds.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Uploads states (and constant joint forces, zero when `tau` is `None`) and marks every
    /// candidate ok.
    pub fn upload(&self, states: &[State<f32>], tau: Option<&[Vec<f32>]>) {
        assert!(
            states.len() <= self.capacity,
            "batch holds {} candidates",
            self.capacity
        );
        let n = states.len();
        let mut qs = vec![0f32; n * MAX_NQ];
        let mut vs = vec![0f32; n * MAX_NV];
        let mut ts = vec![0f32; n * MAX_NV];
        for (c, s) in states.iter().enumerate() {
            qs[c * MAX_NQ..c * MAX_NQ + self.nq].copy_from_slice(&s.q);
            vs[c * MAX_NV..c * MAX_NV + self.nv].copy_from_slice(&s.v);
            if let Some(t) = tau {
                ts[c * MAX_NV..c * MAX_NV + self.nv].copy_from_slice(&t[c]);
            }
        }
        self.queue
            .write_buffer(&self.q, 0, bytemuck::cast_slice(&qs));
        self.queue
            .write_buffer(&self.v, 0, bytemuck::cast_slice(&vs));
        self.queue
            .write_buffer(&self.tau, 0, bytemuck::cast_slice(&ts));
        self.queue
            .write_buffer(&self.status, 0, bytemuck::cast_slice(&vec![0u32; n]));
        self.queue
            .write_buffer(&self.progress, 0, bytemuck::cast_slice(&vec![0u32; n]));
    }

    fn dispatch(&self, pipeline: &wgpu::ComputePipeline, params: StepParams) {
        self.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let mut enc = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(params.n_candidates.div_ceil(WORKGROUP_SIZE), 1, 1);
        }
        self.queue.submit([enc.finish()]);
    }

    fn dispatch_steps(
        &self,
        n: usize,
        steps: u32,
        step0: u32,
        dt: f32,
        t0: f32,
        integrator: Integrator,
    ) {
        self.dispatch(
            &self.step_pipeline,
            StepParams {
                n_candidates: n as u32,
                steps,
                step0,
                integrator: integrator as u32,
                dt,
                t0,
                ..StepParams::zeroed()
            },
        );
    }

    /// Advances the first `n` candidates by `steps` steps of `dt` from time `t0`, in dispatches of
    /// at most `steps_per_dispatch` steps (and never more than the adapter completes in one
    /// invocation). Fails if any candidate that did not diverge completed fewer steps.
    pub fn run(
        &self,
        n: usize,
        steps: u32,
        dt: f32,
        t0: f32,
        integrator: Integrator,
        steps_per_dispatch: u32,
    ) -> Result<(), GpuError> {
        let per = steps_per_dispatch
            .max(1)
            .min(self.max_steps_per_dispatch(integrator));
        let mut done = 0;
        while done < steps {
            let k = per.min(steps - done);
            self.dispatch_steps(n, k, done, dt, t0, integrator);
            done += k;
        }
        let progress = self.read_u32(&self.progress, n)?;
        let status = self.read_u32(&self.status, n)?;
        for c in 0..n {
            if status[c] == crate::farm::layout::STATUS_OK && progress[c] != steps {
                return Err(GpuError::Truncated {
                    candidate: c,
                    done: progress[c],
                    asked: steps,
                });
            }
        }
        Ok(())
    }

    fn read_u32(&self, src: &wgpu::Buffer, n: usize) -> Result<Vec<u32>, GpuError> {
        Ok(bytemuck::cast_slice(&self.read(src, n * 4)?).to_vec())
    }

    fn read(&self, src: &wgpu::Buffer, bytes: usize) -> Result<Vec<u8>, GpuError> {
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, &self.staging, 0, bytes as u64);
        self.queue.submit([enc.finish()]);
        let slice = self.staging.slice(..bytes as u64);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let out = slice
            .get_mapped_range()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .to_vec();
        self.staging.unmap();
        Ok(out)
    }

    /// The first `n` candidates' states (time not tracked on the device: `t` is set to `t`) and
    /// status codes.
    pub fn download(&self, n: usize, t: f32) -> Result<(Vec<State<f32>>, Vec<u32>), GpuError> {
        let qs: Vec<f32> = bytemuck::cast_slice(&self.read(&self.q, n * MAX_NQ * 4)?).to_vec();
        let vs: Vec<f32> = bytemuck::cast_slice(&self.read(&self.v, n * MAX_NV * 4)?).to_vec();
        let st = self.read_u32(&self.status, n)?;
        let states = (0..n)
            .map(|c| State {
                t,
                q: qs[c * MAX_NQ..c * MAX_NQ + self.nq].to_vec(),
                v: vs[c * MAX_NV..c * MAX_NV + self.nv].to_vec(),
            })
            .collect();
        Ok((states, st))
    }

    /// Runs the kinematics and dynamics stages once at the uploaded states and time `t`.
    pub fn probe(&self, n: usize, t: f32) -> Result<Vec<Probe>, GpuError> {
        self.dispatch(
            &self.probe_pipeline,
            StepParams {
                n_candidates: n as u32,
                t0: t,
                ..StepParams::zeroed()
            },
        );
        let raw: Vec<f32> =
            bytemuck::cast_slice(&self.read(&self.probe, n * PROBE_STRIDE * 4)?).to_vec();
        Ok((0..n)
            .map(|c| {
                let p = &raw[c * PROBE_STRIDE..(c + 1) * PROBE_STRIDE];
                let body = |i: usize| &p[MAX_NV + i * 12..MAX_NV + (i + 1) * 12];
                Probe {
                    qdd: p[..self.nv].to_vec(),
                    world_pos: (0..self.n_bodies)
                        .map(|i| body(i)[..3].try_into().unwrap())
                        .collect(),
                    world_rot: (0..self.n_bodies)
                        .map(|i| body(i)[3..12].try_into().unwrap())
                        .collect(),
                }
            })
            .collect())
    }
}
