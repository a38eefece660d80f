//! airl: the control core of Approximate Inverse Reinforcement Learning (Lee et al., ICRA 2021).
//!
//! Pure Rust, with no knowledge of Python: the pyo3 bindings are a crate of their own
//! (`rust/python/`, `airl-python`, built by maturin as `airl._core`), so `cargo test` and
//! `cargo bench` need no libpython, and a change to the bindings recompiles only them.
//!
//! The pipeline's control half:
//! - [`dynamics`]: the kinematic and dynamic bicycle behind one [`dynamics::Dynamics`] trait;
//! - [`camera`]: pinhole or any 3x4 camera, world/vehicle points to pixels and pixels to ground;
//! - [`costmap`]: the image-space costmap and the metric world map that MPPI reads;
//! - [`mppi`]: the sampler, cost terms ("critics") and the controller.
//!
//! Conventions: SI units; vehicle frame x forward, y left, z up; yaw counter-clockwise;
//! pixels (col, row) from the top-left. State `[x, y, yaw, roll, v_x, v_y, yaw_rate]`,
//! control `[throttle, steering]`, both in f32.

pub mod camera;
pub mod costmap;
pub mod dynamics;
pub mod error;
pub mod math;
pub mod mppi;
pub mod rng;
pub mod simd;
pub mod world;

/// The control period (s): the car's 50 Hz loop, the simulator's step and MPPI's default `dt`.
/// Python gets the f64 (`airl.DT == 0.02`); the core computes in f32.
pub const DT_F64: f64 = 0.02;
pub const DT: f32 = DT_F64 as f32;

pub use camera::{Camera, IMAGE_HEIGHT, IMAGE_WIDTH};
pub use costmap::{ImageCostmap, WorldMap};
pub use dynamics::{BicycleModel, Control, Dynamics, Integrator, State, VehicleParams};
pub use error::{Error, Result};
pub use mppi::{Mppi, MppiConfig};
