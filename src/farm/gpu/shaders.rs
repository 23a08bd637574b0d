//! The WGSL module of the batch kernels: the generated prelude followed by one file per stage, in
//! dependency order, then the schedule generated for the model. Stage names match the reference's
//! modules.

use super::schedule::schedule_source;
use crate::farm::layout::wgsl_prelude;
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

/// The whole WGSL source of the batch module for `model`: prelude, stage files, generated schedule.
pub fn batch_module_source(model: &Model) -> Result<String, crate::farm::layout::LayoutError> {
    let mut s = wgsl_prelude();
    for (name, src) in STAGES {
        s.push_str(&format!("\n// ---- shaders/{name}.wgsl ----\n"));
        s.push_str(src);
    }
    s.push_str("\n// ---- schedule (generated) ----\n");
    s.push_str(&schedule_source(model)?);
    Ok(s)
}
