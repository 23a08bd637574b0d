//! The WGSL module of the batch kernels: the generated prelude followed by one file per stage, in
//! dependency order, then the schedule generated for the model. Stage names match the reference's
//! modules.

use super::schedule::schedule_source;
use crate::farm::layout::{WORKGROUP_SIZE, wgsl_prelude};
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

/// The whole WGSL source of the batch module for `model`: prelude, stage files, generated
/// schedule; with `flight`, the flight stages too.
pub fn batch_module_source(
    model: &Model,
    flight: Option<&FlightPack>,
) -> Result<String, crate::farm::layout::LayoutError> {
    batch_module_source_with(model, flight, WORKGROUP_SIZE)
}

/// [`batch_module_source`] with another workgroup size.
pub fn batch_module_source_with(
    model: &Model,
    flight: Option<&FlightPack>,
    workgroup_size: u32,
) -> Result<String, crate::farm::layout::LayoutError> {
    let mut s = wgsl_prelude(workgroup_size);
    let (common, step) = STAGES.split_at(STAGES.len() - 1);
    let flight_stages: &[(&str, &str)] = if flight.is_some() {
        &FLIGHT_STAGES
    } else {
        &[]
    };
    for (name, src) in common.iter().chain(flight_stages).chain(step) {
        s.push_str(&format!("\n// ---- shaders/{name}.wgsl ----\n"));
        s.push_str(src);
    }
    s.push_str("\n// ---- schedule (generated) ----\n");
    s.push_str(&schedule_source(model, flight)?);
    Ok(s)
}
