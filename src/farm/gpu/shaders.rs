//! The WGSL module of the batch kernels: the generated prelude followed by one file per stage, in
//! dependency order, then the schedule generated for the model. Stage names match the reference's
//! modules.

use super::context::Kernel;
use super::schedule::schedule_source;
use crate::farm::layout::{MAX_FEATHERS, WORKGROUP_SIZE, wgsl_prelude};
use crate::farm::pack_flight::FlightPack;
use crate::model::Model;

/// The stage files, in the order they are concatenated.
pub const STAGES: [(&str, &str); 6] = [
    ("layout", include_str!("../../../shaders/layout.wgsl")),
    ("spatial", include_str!("../../../shaders/spatial.wgsl")),
    (
        "kinematics",
        include_str!("../../../shaders/kinematics.wgsl"),
    ),
    ("dynamics", include_str!("../../../shaders/dynamics.wgsl")),
    ("integrate", include_str!("../../../shaders/integrate.wgsl")),
    ("step", include_str!("../../../shaders/step.wgsl")),
];

/// The stage files a flight batch adds (after the common ones, before `step`).
pub const FLIGHT_STAGES: [(&str, &str); 4] = [
    ("aero", include_str!("../../../shaders/aero.wgsl")),
    ("feathers", include_str!("../../../shaders/feathers.wgsl")),
    ("control", include_str!("../../../shaders/control.wgsl")),
    ("objective", include_str!("../../../shaders/objective.wgsl")),
];

/// The workgroup kernel's file (after `step`; flight batches with [`Kernel::Lanes`] only).
pub const LANES_STAGE: (&str, &str) = ("lanes", include_str!("../../../shaders/lanes.wgsl"));

/// Lanes per workgroup of the workgroup kernel for a flyer of `n_feathers`: the power of two that
/// gives every feather its own lane (at most [`MAX_FEATHERS`], the most a flight batch has).
pub fn lanes_for(n_feathers: usize) -> u32 {
    n_feathers.clamp(1, MAX_FEATHERS).next_power_of_two() as u32
}

/// The whole WGSL source of the batch module for `model`: prelude, stage files, generated
/// schedule; with `flight`, the flight stages too.
pub fn batch_module_source(
    model: &Model,
    flight: Option<&FlightPack>,
) -> Result<String, crate::farm::layout::LayoutError> {
    batch_module_source_with(model, flight, WORKGROUP_SIZE, Kernel::Invocations)
}

/// [`batch_module_source`] with another workgroup size (of the invocations kernel) and, for a
/// flight batch, [`Kernel::Lanes`]'s entry points `step_batch_lanes` and `probe_dynamics_lanes`
/// too, the feather aerodynamics then split over lanes (the invocations kernel's entry points
/// are not built from such a module).
pub fn batch_module_source_with(
    model: &Model,
    flight: Option<&FlightPack>,
    workgroup_size: u32,
    kernel: Kernel,
) -> Result<String, crate::farm::layout::LayoutError> {
    let lanes = kernel == Kernel::Lanes && flight.is_some();
    let mut s = wgsl_prelude(workgroup_size);
    if let Some(pack) = flight.filter(|_| lanes) {
        s.push_str(&format!(
            "const LANES: u32 = {}u;\n",
            lanes_for(pack.n_feathers())
        ));
    }
    let (common, step) = STAGES.split_at(STAGES.len() - 1);
    let flight_stages: &[(&str, &str)] = if flight.is_some() {
        &FLIGHT_STAGES
    } else {
        &[]
    };
    let lanes_stage: &[(&str, &str)] = if lanes { &[LANES_STAGE] } else { &[] };
    for (name, src) in common
        .iter()
        .chain(flight_stages)
        .chain(step)
        .chain(lanes_stage)
    {
        s.push_str(&format!("\n// ---- shaders/{name}.wgsl ----\n"));
        s.push_str(src);
    }
    s.push_str("\n// ---- schedule (generated) ----\n");
    s.push_str(&schedule_source(model, flight, lanes)?);
    Ok(s)
}
