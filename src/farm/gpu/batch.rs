//! A batch of candidate states on the device, stepped by the `step_batch` kernel (or, for a flight
//! batch with [`Kernel::Lanes`], `step_batch_lanes`: one candidate per workgroup).
//!
//! Pipelines, the bind group and the staging buffers are built once per batch object and reused
//! for every run; state stays on the device between dispatches.

use bytemuck::Zeroable;
use wgpu::util::DeviceExt;

use super::context::{GpuContext, GpuError, Kernel};
use super::pipeline_cache::DiskPipelineCache;
use super::shaders::batch_module_source_with;
use crate::farm::layout::{
    BEAT_STRIDE, FeatherGpu, LOOP_PROBE, MAX_AERO_WORDS, MAX_BODIES, MAX_FEATHERS, MAX_NQ, MAX_NV,
    MAX_TIMELINES, OBJECTIVE_STRIDE, STATUS_LOOP_BUDGET, STATUS_OK, StepParams, TIMELINE_STRIDE,
    TIMELINE_WINDOW_STEPS, TIMELINE_WINDOW_WORDS, pack_model,
};
use crate::farm::pack_flight::FlightPack;
use crate::model::Model;
use crate::reference::{Integrator, State};

/// Floats per candidate written by the `probe_dynamics` kernel: q̈ (MAX_NV), the joint forces τ
/// after the force stage (MAX_NV), then per body the world position (3), world rotation (9,
/// column-major) and the external force (3) and torque (3) about its centre of mass (world).
pub const PROBE_STRIDE: usize = 2 * MAX_NV + MAX_BODIES * 18;

/// Steps of the calibration dispatch (also the cap of steps per dispatch).
pub const CALIBRATION_STEPS: u32 = 256;

/// One candidate's probe: the dynamics stage's q̈, the force stage's joint forces and body
/// forces, and the kinematics stage's world poses.
#[derive(Clone, Debug)]
pub struct Probe {
    pub qdd: Vec<f32>,
    /// Joint forces after the force stage (damping, PD, outside forces), N·m or N.
    pub tau: Vec<f32>,
    pub world_pos: Vec<[f32; 3]>,
    /// Column-major body → world rotation.
    pub world_rot: Vec<[f32; 9]>,
    /// External force and torque per body (world, about the centre of mass), N and N·m.
    pub fext: Vec<[f32; 6]>,
}

/// The device buffers of a flight batch.
struct FlightBuffers {
    /// The windows of the timelines a dispatch reads ([`MAX_TIMELINES`] windows).
    timeline: wgpu::Buffer,
    /// The whole timelines of the current batch, host side.
    timeline_host: std::sync::Mutex<Vec<Vec<f32>>>,
    beats: wgpu::Buffer,
    feather_state: wgpu::Buffer,
    objective: wgpu::Buffer,
    /// Half steps a timeline holds.
    timeline_entries: usize,
    n_segments: usize,
    n_feathers: usize,
}

/// Where the build of a batch's kernels went, s (measured once per batch object).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct BuildTimes {
    /// Generating the WGSL source for the model.
    pub source: f64,
    /// `create_shader_module`: naga parses and validates the WGSL.
    pub module: f64,
    /// `create_compute_pipeline` of `step_batch`: naga writes SPIR-V, the driver compiles it
    /// (on lavapipe: SPIR-V → NIR passes → LLVM, the LLVM part served by Mesa's disk cache when
    /// it has seen the shader).
    pub pipeline: f64,
    /// Buffers, bind group and the calibration dispatches (on lavapipe also the LLVM compile,
    /// done at the first dispatch).
    pub buffers_and_calibration: f64,
    /// Bytes of pipeline-cache data loaded from disk and handed back by the driver after the
    /// build (0 and 0 where the adapter has no pipeline cache; see
    /// [`super::pipeline_cache`]).
    pub cache_loaded: usize,
    pub cache_saved: usize,
    /// The proof that the kernel needs none of naga's run-time checks ([`super::checks`]): naga
    /// parses the source once more, then the analysis.
    pub proof: f64,
    /// Whether the kernel was built without naga's index checks and division guards (proven
    /// unneeded).
    pub checks_proven: bool,
    /// Whether it was built without naga's loop bounding too (every loop proven to end).
    pub loops_proven: bool,
}

/// What a flight batch reads back per candidate.
#[derive(Clone, Debug)]
pub struct FlightReadback {
    pub state: State<f32>,
    pub status: u32,
    /// Steps completed.
    pub steps: u32,
    /// The objective accumulator (src/farm/layout.rs OBJECTIVE_STRIDE).
    pub objective: [f32; OBJECTIVE_STRIDE],
    /// Feather bend per vane segment and twist per feather, rad.
    pub bend: Vec<f32>,
    pub twist: Vec<f32>,
}

/// Per-segment bend and per-feather twist values (rad) of one candidate.
pub type BendTwist = (Vec<f32>, Vec<f32>);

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
    flight: Option<FlightBuffers>,
    /// Invocations per workgroup of the invocations kernel (the lanes kernel's workgroup is one
    /// candidate: `shaders::lanes_for` lanes).
    workgroup_size: u32,
    /// The kernel this batch runs (always [`Kernel::Invocations`] for a skeleton batch); with
    /// [`Kernel::Lanes`] a workgroup is one candidate.
    kernel: Kernel,
    /// Most steps one dispatch may ask of an invocation on this adapter, per integrator
    /// (Euler, RK4), found by calibration.
    max_steps: [u32; 2],
    bind_group: wgpu::BindGroup,
    step_pipeline: wgpu::ComputePipeline,
    /// Built on the first probe (compiling a kernel is slow on software adapters).
    probe_pipeline: std::sync::OnceLock<wgpu::ComputePipeline>,
    module: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    /// Where the build went.
    pub build_times: BuildTimes,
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

fn compute_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
    cache: Option<&wgpu::PipelineCache>,
) -> wgpu::ComputePipeline {
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache,
    })
}

/// The step and probe entry points of `kernel` (shaders/step.wgsl's, shaders/lanes.wgsl's).
fn entry_points(kernel: Kernel) -> (&'static str, &'static str) {
    match kernel {
        Kernel::Invocations => ("step_batch", "probe_dynamics"),
        Kernel::Lanes => ("step_batch_lanes", "probe_dynamics_lanes"),
    }
}

impl GpuBatch {
    /// Packs `model` and allocates room for `capacity` candidates (skeleton batches: forces are
    /// the uploaded joint forces minus damping).
    pub fn new(ctx: &GpuContext, model: &Model, capacity: usize) -> Result<Self, GpuError> {
        Self::build(ctx, model, None, capacity)
    }

    /// A flight batch: the skeleton with the feathers, aerodynamics, wingbeat control and objective
    /// stages of `pack` (its feather decay set for the time step), with a timeline of up to
    /// `max_steps` steps.
    pub fn new_flight(
        ctx: &GpuContext,
        model: &Model,
        pack: &FlightPack,
        capacity: usize,
        max_steps: usize,
    ) -> Result<Self, GpuError> {
        Self::build(ctx, model, Some((pack, max_steps)), capacity)
    }

    fn build(
        ctx: &GpuContext,
        model: &Model,
        flight: Option<(&FlightPack, usize)>,
        capacity: usize,
    ) -> Result<Self, GpuError> {
        let device = ctx.device.clone();
        let (header, bodies) = pack_model(model)?;
        let kernel = if flight.is_some() {
            ctx.kernel
        } else {
            Kernel::Invocations
        };
        let workgroup_size = ctx.workgroup_size();
        let mut times = BuildTimes::default();
        let clock = std::time::Instant::now();
        let source = batch_module_source_with(model, flight.map(|f| f.0), workgroup_size, kernel)?;
        times.source = clock.elapsed().as_secs_f64();
        let disk_cache = DiskPipelineCache::open(ctx, &source);
        times.cache_loaded = disk_cache.loaded;
        let clock = std::time::Instant::now();
        let proof = if ctx.prove_checks {
            super::checks::prove_source(&source).ok()
        } else {
            None
        };
        let proven = proof.is_some();
        let loops_proven = proof.is_some_and(|p| p.unbounded_loops == 0);
        times.proof = clock.elapsed().as_secs_f64();
        times.checks_proven = proven;
        times.loops_proven = loops_proven;
        let clock = std::time::Instant::now();
        let desc = wgpu::ShaderModuleDescriptor {
            label: Some("wingfarm batch"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        };
        let module = if proven {
            // SAFETY: `prove_source` showed every private, function and workgroup index in
            // range and every integer divisor non-zero, for every entry point of this source,
            // and, where the loop bounding goes too, every loop that can run a counted loop,
            // which ends; `prove_checks` holds only on Vulkan, whose required robust buffer
            // access keeps buffer accesses inside their bindings (src/farm/gpu/checks.rs).
            unsafe {
                device.create_shader_module_trusted(
                    desc,
                    wgpu::ShaderRuntimeChecks {
                        bounds_checks: false,
                        int_div_checks: false,
                        force_loop_bounding: !loops_proven,
                        ..wgpu::ShaderRuntimeChecks::checked()
                    },
                )
            }
        } else {
            device.create_shader_module(desc)
        };
        times.module = clock.elapsed().as_secs_f64();
        let clock = std::time::Instant::now();
        let header_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("model header"),
            contents: bytemuck::bytes_of(&header),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let init = |label: &str, contents: &[u8]| {
            let mut c = contents.to_vec();
            c.resize(c.len().max(16), 0);
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &c,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        let bodies_buf = init("bodies", bytemuck::cast_slice(&bodies));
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
        // Uniform buffers of their full declared size, zero-padded.
        let uniform = |label: &str, contents: &[u8], size: usize| {
            let mut c = contents.to_vec();
            c.resize(size, 0);
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &c,
                usage: wgpu::BufferUsages::UNIFORM,
            })
        };
        let table_bytes = MAX_FEATHERS * std::mem::size_of::<FeatherGpu>();
        let (feathers_buf, words_buf) = match flight {
            Some((pack, _)) => (
                uniform(
                    "feather table",
                    bytemuck::cast_slice(&pack.feathers),
                    table_bytes,
                ),
                uniform(
                    "aero words",
                    bytemuck::cast_slice(&pack.aero_words),
                    MAX_AERO_WORDS * 4,
                ),
            ),
            None => (
                uniform("feather table", &[], table_bytes),
                uniform("aero words", &[], MAX_AERO_WORDS * 4),
            ),
        };
        let fb = flight.map(|(pack, max_steps)| {
            let entries = 2 * max_steps.max(CALIBRATION_STEPS as usize) + 1;
            let (ns, nf) = (pack.n_segments, pack.n_feathers());
            FlightBuffers {
                timeline: storage(
                    &device,
                    "timeline windows",
                    MAX_TIMELINES * TIMELINE_WINDOW_WORDS * f,
                ),
                timeline_host: std::sync::Mutex::new(Vec::new()),
                beats: storage(&device, "beats", capacity * BEAT_STRIDE * f),
                feather_state: storage(&device, "feather state", capacity * 2 * (ns + nf) * f),
                objective: storage(&device, "objective", capacity * OBJECTIVE_STRIDE * f),
                timeline_entries: entries,
                n_segments: ns,
                n_feathers: nf,
            }
        });
        let per_candidate = [
            MAX_NQ,
            PROBE_STRIDE,
            fb.as_ref().map_or(0, |b| 2 * (b.n_segments + b.n_feathers)),
        ];
        let staging_bytes = (capacity * per_candidate.iter().max().unwrap() * f).max(16);
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: staging_bytes as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        use wgpu::BufferBindingType::{Storage, Uniform};
        let read_only = |b| layout_entry(b, Storage { read_only: true });
        let read_write = |b| layout_entry(b, Storage { read_only: false });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("batch"),
            entries: &[
                layout_entry(0, Uniform),
                read_only(1),
                layout_entry(2, Uniform),
                read_write(3),
                read_write(4),
                read_write(5),
                read_only(6),
                read_write(7),
                read_write(8),
                layout_entry(9, Uniform),
                layout_entry(10, Uniform),
                read_only(11),
                read_only(12),
                read_write(13),
                read_write(14),
            ],
        });
        let dummy = [
            storage(&device, "no timeline", 16),
            storage(&device, "no beats", 16),
            storage(&device, "no feather state", 16),
            storage(&device, "no objective", 16),
        ];
        let flight_bufs = match &fb {
            Some(b) => [&b.timeline, &b.beats, &b.feather_state, &b.objective],
            None => [&dummy[0], &dummy[1], &dummy[2], &dummy[3]],
        };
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
            &feathers_buf,
            &words_buf,
            flight_bufs[0],
            flight_bufs[1],
            flight_bufs[2],
            flight_bufs[3],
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
        let buffers = clock.elapsed().as_secs_f64();
        let clock = std::time::Instant::now();
        let step_pipeline = compute_pipeline(
            &device,
            &pipeline_layout,
            &module,
            entry_points(kernel).0,
            disk_cache.cache.as_ref(),
        );
        times.pipeline = clock.elapsed().as_secs_f64();
        times.cache_saved = disk_cache.save();
        let clock = std::time::Instant::now();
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
            flight: fb,
            workgroup_size,
            kernel,
            max_steps: [CALIBRATION_STEPS; 2],
            bind_group,
            step_pipeline,
            probe_pipeline: std::sync::OnceLock::new(),
            module,
            pipeline_layout,
            device,
            build_times: times,
        };
        batch.calibrate(model)?;
        batch.build_times.buffers_and_calibration = buffers + clock.elapsed().as_secs_f64();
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
            if let Some(fb) = &self.flight {
                // A neutral wingbeat (all parameters 0.5 of a 0.2–0.5 s beat) in still air.
                use crate::farm::layout as l;
                let mut beat = vec![0.5f32; BEAT_STRIDE];
                beat[l::BEAT_DURATION] = 0.35;
                beat[l::BEAT_BLEND] = 0.0;
                beat[l::BEAT_STEPS] = CALIBRATION_STEPS as f32;
                beat[l::BEAT_WIND..l::BEAT_WIND + 3].fill(0.0);
                beat[l::BEAT_CLOCK0] = 0.0;
                beat[l::BEAT_TIMELINE] = 0.0;
                beat[l::BEAT_HAS_PREV] = 0.0;
                beat[l::BEAT_INTEGRATOR] = integrator as u32 as f32;
                let timeline = vec![0f32; fb.timeline_entries * TIMELINE_STRIDE];
                self.upload_flight(&beat, vec![timeline]);
            }
            self.upload(std::slice::from_ref(&rest), None);
            self.reset_flight(1, None);
            let asked = if self.flight.is_some() {
                TIMELINE_WINDOW_STEPS as u32
            } else {
                CALIBRATION_STEPS
            };
            self.dispatch_steps(1, asked, 0, 1e-7, 0.0, integrator);
            let done = self.read_u32(&self.progress, 1)?[0];
            let cut = self.read_u32(&self.status, 1)?[0] == STATUS_LOOP_BUDGET;
            // Cut by the loop budget, the last step counted may itself have been cut short (the
            // outer loop ends with the inner ones): half of what it completed. Not cut, all it
            // was asked. A batch whose candidates take more loop iterations per step than this
            // one at rest (lanes of one SIMD group that branch apart run both branches) is still
            // caught by its own probe, and `run_until` then asks for fewer steps.
            self.max_steps[k] = if cut || done < asked {
                (done / 2).max(1)
            } else {
                asked
            };
        }
        Ok(())
    }

    /// Most steps per dispatch on this adapter for `integrator` (see [`GpuBatch::run`]); a
    /// flight batch also at most the timeline window.
    pub fn max_steps_per_dispatch(&self, integrator: Integrator) -> u32 {
        let window = if self.flight.is_some() {
            TIMELINE_WINDOW_STEPS as u32
        } else {
            u32::MAX
        };
        // Rk2 has no kernel (refused by `run_until`): it gets no steps.
        self.max_steps
            .get(integrator as usize)
            .copied()
            .unwrap_or(0)
            .min(window)
    }

    /// Sets the steps per dispatch for `integrator` (at least 1), overriding the calibration:
    /// for tests of the loop-budget guard. A run that then overruns the adapter's loop budget
    /// fails with [`GpuError::LoopBudget`] rather than return what the cut loops left.
    pub fn set_max_steps_per_dispatch(&mut self, integrator: Integrator, steps: u32) {
        if let Some(m) = self.max_steps.get_mut(integrator as usize) {
            *m = steps.max(1);
        }
    }

    /// Halves the steps per dispatch for `integrator` after a run failed with
    /// [`GpuError::LoopBudget`]; false if it is 1 already (nothing smaller to try).
    pub fn halve_steps_per_dispatch(&mut self, integrator: Integrator) -> bool {
        // Half of what a dispatch asked (the timeline window may cap the calibrated figure).
        let used = self.max_steps_per_dispatch(integrator);
        if used <= 1 {
            return false;
        }
        self.set_max_steps_per_dispatch(integrator, used / 2);
        true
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

    /// The (x, y) workgroups of a dispatch over `n` candidates: one per `workgroup_size`
    /// candidates, or with [`Kernel::Lanes`] one per candidate, in rows of at most 32 768 (a
    /// dimension holds at most 65 535; shaders/lanes.wgsl numbers them x + y · nx).
    fn workgroups(&self, n: u32) -> (u32, u32) {
        match self.kernel {
            Kernel::Invocations => (n.div_ceil(self.workgroup_size), 1),
            Kernel::Lanes => {
                let x = n.clamp(1, 32_768);
                (x, n.div_ceil(x))
            }
        }
    }

    /// The kernel this batch runs.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    fn dispatch(&self, pipeline: &wgpu::ComputePipeline, params: StepParams) {
        self.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let mut enc = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            let (x, y) = self.workgroups(params.n_candidates);
            pass.dispatch_workgroups(x, y, 1);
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
        if let Some(fb) = &self.flight {
            // This dispatch's window of each timeline: entries 2·step0 ..= 2·(step0 + steps),
            // timeline k's at k·TIMELINE_WINDOW_WORDS.
            let host = fb.timeline_host.lock().expect("not poisoned");
            let from = 2 * step0 as usize * TIMELINE_STRIDE;
            let to = (2 * (step0 + steps) as usize + 1) * TIMELINE_STRIDE;
            let mut windows = vec![0f32; host.len() * TIMELINE_WINDOW_WORDS];
            for (k, timeline) in host.iter().enumerate() {
                let part = &timeline[from.min(timeline.len())..to.min(timeline.len())];
                windows[k * TIMELINE_WINDOW_WORDS..][..part.len()].copy_from_slice(part);
            }
            if !windows.is_empty() {
                self.queue
                    .write_buffer(&fb.timeline, 0, bytemuck::cast_slice(&windows));
            }
        }
        self.dispatch(
            &self.step_pipeline,
            StepParams {
                n_candidates: n as u32,
                steps,
                step0,
                integrator: integrator as u32,
                dt,
                t0,
                capacity: self.capacity as u32,
                loop_probe: LOOP_PROBE,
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
        self.run_until(n, steps, dt, t0, integrator, steps_per_dispatch, &|_| steps)
            .map(|_| ())
    }

    /// [`GpuBatch::run`] where candidate c must complete `expected(c)` steps (a flight batch's
    /// candidates stop at their own wingbeat's end). A flight batch's candidates integrate with
    /// their own schemes ([`BEAT_INTEGRATOR`](crate::farm::layout::BEAT_INTEGRATOR)):
    /// `integrator` is then the costliest of them, which sizes the dispatches. Returns the number
    /// of dispatches.
    pub fn run_until(
        &self,
        n: usize,
        steps: u32,
        dt: f32,
        t0: f32,
        integrator: Integrator,
        steps_per_dispatch: u32,
        expected: &dyn Fn(usize) -> u32,
    ) -> Result<u32, GpuError> {
        if integrator == Integrator::Rk2 {
            return Err(GpuError::Unsupported(
                "integrator Rk2: the GPU kernels have euler and rk4 only".into(),
            ));
        }
        let per = steps_per_dispatch
            .max(1)
            .min(self.max_steps_per_dispatch(integrator));
        let mut done = 0;
        let mut dispatches = 0;
        while done < steps {
            let k = per.min(steps - done);
            self.dispatch_steps(n, k, done, dt, t0, integrator);
            done += k;
            dispatches += 1;
        }
        let progress = self.read_u32(&self.progress, n)?;
        let status = self.read_u32(&self.status, n)?;
        if let Some(c) = status.iter().position(|&s| s == STATUS_LOOP_BUDGET) {
            return Err(GpuError::LoopBudget {
                candidate: c,
                steps_per_dispatch: per,
            });
        }
        for c in 0..n {
            let asked = expected(c).min(steps);
            if status[c] == STATUS_OK && progress[c] != asked {
                return Err(GpuError::Truncated {
                    candidate: c,
                    done: progress[c],
                    asked,
                });
            }
        }
        Ok(dispatches)
    }

    /// Half steps the flight timeline holds (0 for a skeleton batch).
    pub fn timeline_entries(&self) -> usize {
        self.flight.as_ref().map_or(0, |f| f.timeline_entries)
    }

    /// Uploads a flight batch's per-candidate beats (`BEAT_STRIDE` words each, naming their
    /// timeline) and its timelines (at most [`MAX_TIMELINES`], each `TIMELINE_STRIDE` words per
    /// half step, at most [`GpuBatch::timeline_entries`]).
    pub fn upload_flight(&self, beats: &[f32], timelines: Vec<Vec<f32>>) {
        let fb = self.flight.as_ref().expect("a flight batch");
        assert!(beats.len() <= self.capacity * BEAT_STRIDE);
        assert!(timelines.len() <= MAX_TIMELINES);
        assert!(
            timelines
                .iter()
                .all(|t| t.len() <= fb.timeline_entries * TIMELINE_STRIDE)
        );
        self.queue
            .write_buffer(&fb.beats, 0, bytemuck::cast_slice(beats));
        *fb.timeline_host.lock().expect("not poisoned") = timelines;
    }

    /// Sets the first `n` candidates' feathers to `start` (bend per segment, twist per feather;
    /// `None`: unbent) and clears their objective accumulators. No-op for a skeleton batch.
    pub fn reset_flight(&self, n: usize, start: Option<(&[f32], &[f32])>) {
        self.reset_flight_each(n, &|_| start);
    }

    /// [`GpuBatch::reset_flight`] with candidate c's own feathers `start(c)`.
    pub fn reset_flight_each<'s>(
        &self,
        n: usize,
        start: &dyn Fn(usize) -> Option<(&'s [f32], &'s [f32])>,
    ) {
        let Some(fb) = &self.flight else { return };
        let (ns, nf, cap) = (fb.n_segments, fb.n_feathers, self.capacity);
        // Feature-major: value k of candidate c at k·capacity + c.
        let mut words = vec![0f32; 2 * (ns + nf) * cap];
        for c in 0..n {
            if let Some((bend, twist)) = start(c) {
                for k in 0..ns {
                    words[k * cap + c] = bend[k];
                }
                for j in 0..nf {
                    words[(ns + j) * cap + c] = twist[j];
                }
            }
        }
        self.queue
            .write_buffer(&fb.feather_state, 0, bytemuck::cast_slice(&words));
        self.queue.write_buffer(
            &fb.objective,
            0,
            bytemuck::cast_slice(&vec![0f32; n * OBJECTIVE_STRIDE]),
        );
    }

    /// The first `n` candidates of a flight batch after a run: state (time `t` as given), status,
    /// steps done, objective accumulator and feathers.
    pub fn download_flight(&self, n: usize, t: f32) -> Result<Vec<FlightReadback>, GpuError> {
        let fb = self.flight.as_ref().expect("a flight batch");
        let (states, status) = self.download(n, t)?;
        let progress = self.read_u32(&self.progress, n)?;
        let obj: Vec<f32> =
            bytemuck::cast_slice(&self.read(&fb.objective, n * OBJECTIVE_STRIDE * 4)?).to_vec();
        let (ns, nf, cap) = (fb.n_segments, fb.n_feathers, self.capacity);
        let fs: Vec<f32> =
            bytemuck::cast_slice(&self.read(&fb.feather_state, (ns + nf) * cap * 4)?).to_vec();
        Ok(states
            .into_iter()
            .enumerate()
            .map(|(c, state)| FlightReadback {
                state,
                status: status[c],
                steps: progress[c],
                objective: obj[c * OBJECTIVE_STRIDE..(c + 1) * OBJECTIVE_STRIDE]
                    .try_into()
                    .expect("stride"),
                bend: (0..ns).map(|k| fs[k * cap + c]).collect(),
                twist: (0..nf).map(|j| fs[(ns + j) * cap + c]).collect(),
            })
            .collect())
    }

    /// The feathers' bend and twist equilibria of candidate `c` from the latest force evaluation
    /// (after [`GpuBatch::probe`]: at the probed state).
    pub fn feather_equilibria(&self, n: usize) -> Result<Vec<BendTwist>, GpuError> {
        let fb = self.flight.as_ref().expect("a flight batch");
        let (ns, nf, cap) = (fb.n_segments, fb.n_feathers, self.capacity);
        let fs: Vec<f32> =
            bytemuck::cast_slice(&self.read(&fb.feather_state, 2 * (ns + nf) * cap * 4)?).to_vec();
        let base = ns + nf;
        Ok((0..n)
            .map(|c| {
                (
                    (0..ns).map(|k| fs[(base + k) * cap + c]).collect(),
                    (0..nf).map(|j| fs[(base + ns + j) * cap + c]).collect(),
                )
            })
            .collect())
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

    /// Runs the kinematics, force and dynamics stages once at the uploaded states and time `t`
    /// (flight batches: each candidate's timeline entry 0, with or without the previous wingbeat
    /// as its beat words say).
    pub fn probe(&self, n: usize, t: f32) -> Result<Vec<Probe>, GpuError> {
        self.dispatch(
            self.probe_pipeline.get_or_init(|| {
                compute_pipeline(
                    &self.device,
                    &self.pipeline_layout,
                    &self.module,
                    entry_points(self.kernel).1,
                    None,
                )
            }),
            StepParams {
                n_candidates: n as u32,
                t0: t,
                capacity: self.capacity as u32,
                ..StepParams::zeroed()
            },
        );
        let raw: Vec<f32> =
            bytemuck::cast_slice(&self.read(&self.probe, n * PROBE_STRIDE * 4)?).to_vec();
        Ok((0..n)
            .map(|c| {
                let p = &raw[c * PROBE_STRIDE..(c + 1) * PROBE_STRIDE];
                let body = |i: usize| &p[2 * MAX_NV + i * 18..2 * MAX_NV + (i + 1) * 18];
                Probe {
                    qdd: p[..self.nv].to_vec(),
                    tau: p[MAX_NV..MAX_NV + self.nv].to_vec(),
                    world_pos: (0..self.n_bodies)
                        .map(|i| body(i)[..3].try_into().unwrap())
                        .collect(),
                    world_rot: (0..self.n_bodies)
                        .map(|i| body(i)[3..12].try_into().unwrap())
                        .collect(),
                    fext: (0..self.n_bodies)
                        .map(|i| body(i)[12..18].try_into().unwrap())
                        .collect(),
                }
            })
            .collect())
    }
}
