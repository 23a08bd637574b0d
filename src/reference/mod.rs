//! The reference: reduced-coordinate articulated-body dynamics in a scalar type `T` (f64 is the
//! definition of wingfarm's physics; f32 mirrors what the GPU kernels compute).
//!
//! One step is the ordered list of stages (each its own module, same names as the shaders):
//! `kinematics` (joint transforms, body velocities, world poses) → forces (actuators, damping,
//! external) → `dynamics` (ABA / hybrid ABA) → `integrate`. RNEA and CRBA in [`dynamics`] check
//! the forward dynamics and serve inverse dynamics.
//!
//! Algorithms follow Featherstone, *Rigid Body Dynamics Algorithms* (2008): spatial vectors in
//! body coordinates, angular part first.

pub mod dynamics;
pub mod forces;
pub mod integrate;
pub mod invariants;
pub mod kinematics;
pub mod mechanism;
pub mod random;
pub mod scheme;
pub mod spatial;

pub use dynamics::{
    BodyForce, Workspace, forward_dynamics, hybrid_dynamics, inverse_dynamics, mass_matrix,
};
pub use forces::{ForceInput, ForceOutput, Forces, NoForces, StepMeanForce, forces_at};
pub use integrate::{Integrator, Simulator, State};
pub use kinematics::{Kinematics, kinematics};
pub use mechanism::Mechanism;
pub use random::random_state;
pub use scheme::Scheme;

use crate::model::Model;

/// Scalar type of the reference: f64 (the definition) or f32 (GPU parity).
pub trait Real: nalgebra::RealField + Copy {}
impl<T: nalgebra::RealField + Copy> Real for T {}

/// Joint-space mass matrix M(q) of a model in f64 (convenience over [`mass_matrix`]).
pub fn crba(model: &Model, q: &[f64]) -> nalgebra::DMatrix<f64> {
    let mech = Mechanism::<f64>::new(model);
    let mut ws = Workspace::new(&mech);
    mass_matrix(&mech, &mut ws, q)
}
