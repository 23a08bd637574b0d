//! Without a GPU: the batch shaders parse and validate with naga, and every struct shared between
//! Rust and WGSL has the same size and field offsets on both sides.

use std::mem::{offset_of, size_of};

use wingfarm::farm::gpu::Kernel;
use wingfarm::farm::gpu::shaders::{batch_module_source, batch_module_source_with, lanes_for};
use wingfarm::farm::layout::{BodyGpu, FeatherGpu, ModelHeader, StepParams};
use wingfarm::farm::pack_flight::{FlightPack, pack_flyer};

fn module() -> naga::Module {
    module_for(
        &wingfarm::scene::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenes/birds/eagle.toml"
        )))
        .unwrap(),
    )
}

fn module_for(model: &wingfarm::model::Model) -> naga::Module {
    flight_module_for(model, None)
}

fn flight_module_for(model: &wingfarm::model::Model, pack: Option<&FlightPack>) -> naga::Module {
    validated(&batch_module_source(model, pack).unwrap())
}

fn validated(src: &str) -> naga::Module {
    let module =
        naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("shader validation: {}", e.emit_to_string(src)));
    module
}

/// (size, [(field, offset)]) of a WGSL struct.
fn wgsl_struct(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    for (_, ty) in module.types.iter() {
        if let (Some(n), naga::TypeInner::Struct { members, span }) =
            (ty.name.as_deref(), &ty.inner)
            && n == name
        {
            return (
                *span,
                members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect(),
            );
        }
    }
    panic!("struct {name} not found in the WGSL module");
}

fn check(module: &naga::Module, name: &str, size: usize, offsets: &[(&str, usize)]) {
    let (wsize, wfields) = wgsl_struct(module, name);
    assert_eq!(
        wsize as usize, size,
        "{name}: WGSL size {wsize} vs Rust size {size}"
    );
    assert_eq!(
        wfields.len(),
        offsets.len(),
        "{name}: field count WGSL {} vs Rust {}",
        wfields.len(),
        offsets.len()
    );
    for ((wname, woff), (rname, roff)) in wfields.iter().zip(offsets) {
        assert_eq!(wname, rname, "{name}: field order differs");
        assert_eq!(
            *woff as usize, *roff,
            "{name}.{rname}: WGSL offset {woff} vs Rust offset {roff}"
        );
    }
}

macro_rules! offsets {
    ($t:ty; $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
}

#[test]
fn shaders_validate_and_shared_structs_match() {
    let m = module();
    check(
        &m,
        "Body",
        size_of::<BodyGpu>(),
        offsets!(BodyGpu; origin_rot, origin_pos, mass, axis0, damping, axis1, kp, com, kd, inertia_o, h, torque_limit, ids, drive, motion),
    );
    check(
        &m,
        "ModelHeader",
        size_of::<ModelHeader>(),
        offsets!(ModelHeader; gravity, n_bodies, nq, nv, _pad),
    );
    check(
        &m,
        "StepParams",
        size_of::<StepParams>(),
        offsets!(StepParams; n_candidates, steps, step0, integrator, dt, t0, capacity, loop_probe),
    );
    let (flyer, pack) = eagle_flight();
    let m = flight_module_for(&flyer.model, Some(&pack));
    check(
        &m,
        "Feather",
        size_of::<FeatherGpu>(),
        offsets!(FeatherGpu; root, length, plane_normal, seg_area, dir0, vane_offset, perp0, side, fan_folded, fan_delta, twist_folded, twist_delta, decay, twist_open, twist_closed, _pad, seg_compliance, polar, ids),
    );
}

fn eagle_flight() -> (wingfarm::scene::Flyer, FlightPack) {
    let flyer = wingfarm::scene::load_flyer(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/birds/eagle.toml"
    )))
    .unwrap();
    let pack = pack_flyer(&flyer).unwrap();
    (flyer, pack)
}

/// The flight module (feathers, aero, control and objective stages) validates for every bird with
/// wingbeats, for both kernels; the prescribed-kinematics ibis is refused with a reason.
#[test]
fn every_flight_module_validates() {
    for bird in ["eagle", "raven", "sparrow"] {
        let path = format!("{}/scenes/birds/{bird}.toml", env!("CARGO_MANIFEST_DIR"));
        let flyer = wingfarm::scene::load_flyer(std::path::Path::new(&path)).unwrap();
        let pack = pack_flyer(&flyer).unwrap();
        assert!(pack.n_feathers() > 0 && pack.groups.len() > 1, "{bird}");
        flight_module_for(&flyer.model, Some(&pack));
        // The workgroup kernel's module: its entry points run one workgroup of a lane per feather.
        let lanes = validated(
            &batch_module_source_with(&flyer.model, Some(&pack), 8, Kernel::Lanes).unwrap(),
        );
        for name in ["step_batch_lanes", "probe_dynamics_lanes"] {
            let e = lanes.entry_points.iter().find(|e| e.name == name);
            let size = e
                .unwrap_or_else(|| panic!("{bird}: no entry point {name}"))
                .workgroup_size;
            assert_eq!(size, [lanes_for(pack.n_feathers()), 1, 1], "{bird} {name}");
            assert!(
                size[0] as usize >= pack.n_feathers(),
                "{bird}: a lane per feather"
            );
        }
    }
    let path = format!("{}/scenes/birds/bald_ibis.toml", env!("CARGO_MANIFEST_DIR"));
    let ibis = wingfarm::scene::load_flyer(std::path::Path::new(&path)).unwrap();
    let err = pack_flyer(&ibis).unwrap_err().to_string();
    assert!(err.contains("[wingbeat]"), "{err}");
}

#[test]
fn entry_points_exist() {
    let m = module();
    let names: Vec<_> = m.entry_points.iter().map(|e| e.name.as_str()).collect();
    for e in ["step_batch", "probe_dynamics"] {
        assert!(
            names.contains(&e),
            "entry point {e} missing; have {names:?}"
        );
    }
}

/// The generated schedule validates for every preset (each gets its own module).
#[test]
fn every_preset_module_validates() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/birds")).unwrap() {
        let path = entry.unwrap().path();
        let model = wingfarm::scene::load(&path).unwrap();
        module_for(&model);
    }
}
