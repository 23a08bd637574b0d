//! The size of a bird's flight kernel as SPIR-V under naga's run-time checks (issue 12, kernel
//! build): the generated WGSL translated by naga's SPIR-V backend with the options wgpu's Vulkan
//! backend uses (private arrays, vectors and matrices: `Restrict`, i.e. a `UMin` clamp per
//! dynamic index; storage buffers unchecked, as on adapters with robust buffer access 2; loops
//! bounded), with the index checks off, and with the loop bounding off too. The kernel is the
//! hardware adapters' (workgroups of `WORKGROUP_SIZE`); a software adapter's differs only in its
//! `@workgroup_size` literal.
//!
//! `cargo run --release --example kernel_spirv -- scenes/birds/eagle.toml [OUT_DIR]` prints the
//! word counts and, with `OUT_DIR`, writes `kernel.wgsl` and one `.spv` per variant there (for
//! `spirv-dis`, or for timing a driver on each). Given a `.wgsl` file instead of a bird (e.g. an
//! edited `kernel.wgsl`), it translates that.

use naga::back::spv;
use naga::proc::{BoundsCheckPolicies, BoundsCheckPolicy};
use std::path::PathBuf;
use wingfarm::farm::gpu::shaders::batch_module_source;
use wingfarm::farm::pack_flight::pack_flyer;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let bird = PathBuf::from(
        args.next()
            .ok_or("usage: kernel_spirv BIRD.toml [OUT_DIR]")?,
    );
    let out = args.next().map(PathBuf::from);
    let source = if bird.extension().is_some_and(|e| e == "wgsl") {
        std::fs::read_to_string(&bird)?
    } else {
        let flyer = wingfarm::scene::load_flyer(&bird)?;
        let pack = pack_flyer(&flyer)?;
        batch_module_source(&flyer.model, Some(&pack))?
    };
    let module = naga::front::wgsl::parse_str(&source)?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)?;
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("kernel.wgsl"), &source)?;
    }
    println!("{}: WGSL {} lines", bird.display(), source.lines().count());
    let variants = [
        ("checked", BoundsCheckPolicy::Restrict, true),
        ("index-unchecked", BoundsCheckPolicy::Unchecked, true),
        ("unchecked", BoundsCheckPolicy::Unchecked, false),
    ];
    for (name, index, force_loop_bounding) in variants {
        let options = spv::Options {
            bounds_check_policies: BoundsCheckPolicies {
                index,
                buffer: BoundsCheckPolicy::Unchecked,
                image_load: BoundsCheckPolicy::Unchecked,
                binding_array: BoundsCheckPolicy::Unchecked,
            },
            force_loop_bounding,
            ..spv::Options::default()
        };
        let words = spv::write_vec(&module, &info, &options, None)?;
        println!(
            "{name:>16}: {} SPIR-V words, {} UMin (index checks {}, loop bounding {})",
            words.len(),
            count_umin(&words),
            if index == BoundsCheckPolicy::Restrict {
                "on"
            } else {
                "off"
            },
            if force_loop_bounding { "on" } else { "off" },
        );
        if let Some(dir) = &out {
            let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
            std::fs::write(dir.join(format!("kernel_{name}.spv")), bytes)?;
        }
    }
    Ok(())
}

/// `OpExtInst … GLSL.std.450 UMin` instructions in a module (the clamps of `Restrict` and the
/// shader's own `min` on u32). An instruction's first word is its word count << 16 | opcode;
/// OpExtInst (opcode 12) holds result type, result, set, instruction number (UMin = 38).
fn count_umin(words: &[u32]) -> usize {
    let mut at = 5; // past the header
    let mut n = 0;
    while at < words.len() {
        let (count, opcode) = ((words[at] >> 16) as usize, words[at] & 0xffff);
        if opcode == 12 && words.get(at + 4) == Some(&38) {
            n += 1;
        }
        at += count.max(1);
    }
    n
}
