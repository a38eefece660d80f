//! The state and control vectors, and the names of their components.

pub type State = [f32; 7];
pub type Control = [f32; 2];

pub const X: usize = 0;
pub const Y: usize = 1;
pub const YAW: usize = 2;
pub const ROLL: usize = 3;
pub const VX: usize = 4;
pub const VY: usize = 5;
pub const YAW_RATE: usize = 6;
pub const THROTTLE: usize = 0;
pub const STEERING: usize = 1;

