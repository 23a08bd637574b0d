//! What each of naga's run-time checks costs in a bird's kernel build (issue 12, kernel build):
//! the flight kernel's `step_batch` pipeline created with all checks (what wingfarm does with
//! `WINGFARM_SHADER_CHECKS=on`, or where src/farm/gpu/checks.rs cannot prove them unneeded), and
//! with the index bounds checks, the forced loop bounding or the integer-division guards off, and
//! with all off (what wingfarm builds once the proof holds, on Vulkan); the wall time of `create_shader_module` + `create_compute_pipeline` each (on
//! lavapipe: naga's SPIR-V, then the driver's NIR passes; LLVM runs at a first dispatch, which
//! this never makes).
//!
//! `cargo run --release --example kernel_checks -- scenes/birds/eagle.toml [ROUNDS]` (default 2
//! rounds of every variant, in turn, on the first adapter). Given a `.wgsl` file instead of a
//! bird (e.g. the `kernel.wgsl` that `examples/kernel_spirv` writes, edited by hand to see what a
//! part of the kernel costs the build), it builds that.

use std::path::PathBuf;
use std::time::Instant;
use wingfarm::farm::gpu::GpuContext;
use wingfarm::farm::gpu::shaders::batch_module_source_with;
use wingfarm::farm::pack_flight::pack_flyer;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let bird = PathBuf::from(
        args.next()
            .ok_or("usage: kernel_checks BIRD.toml [ROUNDS]")?,
    );
    let rounds: usize = args.next().map(|r| r.parse()).transpose()?.unwrap_or(2);
    let ctx = GpuContext::new(None)?;
    let source = if bird.extension().is_some_and(|e| e == "wgsl") {
        std::fs::read_to_string(&bird)?
    } else {
        let flyer = wingfarm::scene::load_flyer(&bird)?;
        let pack = pack_flyer(&flyer)?;
        // The kernel `GpuBatch` builds on this adapter (its workgroup size included).
        batch_module_source_with(
            &flyer.model,
            Some(&pack),
            ctx.workgroup_size(),
            wingfarm::farm::gpu::Kernel::Invocations,
        )?
    };
    println!("{} on {}", bird.display(), ctx.adapter.name);
    let checked = wgpu::ShaderRuntimeChecks::checked();
    let variants = [
        ("checked", checked),
        (
            "index checks off",
            wgpu::ShaderRuntimeChecks {
                bounds_checks: false,
                ..checked
            },
        ),
        (
            "loop bounding off",
            wgpu::ShaderRuntimeChecks {
                force_loop_bounding: false,
                ..checked
            },
        ),
        (
            "int. division checks off",
            wgpu::ShaderRuntimeChecks {
                int_div_checks: false,
                ..checked
            },
        ),
        ("all off", wgpu::ShaderRuntimeChecks::unchecked()),
    ];
    for round in 1..=rounds {
        for (name, checks) in variants {
            let clock = Instant::now();
            let desc = wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(source.as_str().into()),
            };
            // SAFETY: the module is compiled and never dispatched, so the checks it lacks can
            // guard nothing: no shader code of it runs.
            let module = unsafe { ctx.device.create_shader_module_trusted(desc, checks) };
            let _pipeline = ctx
                .device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(name),
                    layout: None,
                    module: &module,
                    entry_point: Some("step_batch"),
                    compilation_options: Default::default(),
                    cache: None,
                });
            println!(
                "round {round}, {name:>24}: {:6.2} s",
                clock.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}
