//! Vehicle models: a kinematic bicycle and a dynamic bicycle with a simplified Pacejka tyre,
//! behind one [`Dynamics`] trait, so that MPPI, the simulator and the benchmarks never care
//! which one they drive.
//!
//! State `[x, y, yaw, roll, v_x, v_y, yaw_rate]` (m, m, rad, rad, m/s, m/s, rad/s); `(x, y)` is
//! the centre of gravity in the world frame, `v_x, v_y` are body-frame velocities of the CG.
//! Control `[throttle, steering]`, each clamped to [-1, 1].
//!
//! A new model is one file (a struct with `GenericModel` for its derivative and
//! [`ModelKind`] for its name and settings, then `dynamics_via_generic!`) and one line in the
//! `models!` list of `model.rs`: [`BicycleModel`], which MPPI holds, and the bindings (by
//! name) then know it.

pub(crate) mod arith;
mod dynamic;
mod integrate;
mod kinematic;
mod model;
mod params;
mod state;

pub use arith::Arithmetic;
pub use dynamic::DynamicBicycle;
pub use integrate::{Dynamics, Integrator};
pub(crate) use integrate::GenericModel;
pub use kinematic::KinematicBicycle;
pub use model::{BicycleModel, ModelKind};
pub use params::VehicleParams;
pub use state::*;
// Where the rollouts' lanes have always been imported from.
pub use crate::simd::{Lanes, LANES};
