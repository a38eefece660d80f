//! The vehicle's physical parameters, and the forces both models share.

use super::arith::{Arith, Exact};
use crate::error::{check_range, Error, Result};
use crate::simd::Real;

pub(crate) const GRAVITY: f32 = 9.81;

/// Physical parameters, AutoRally-like by default (see PAPER.md, "The AutoRally platform").
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleParams {
    /// Mass (kg).
    pub mass: f32,
    /// Yaw moment of inertia (kg m^2).
    pub iz: f32,
    /// CG to front axle (m).
    pub lf: f32,
    /// CG to rear axle (m).
    pub lr: f32,
    /// CG height above the ground (m); sets the roll moment.
    pub cg_height: f32,
    /// Wheel radius (m); used by the simulator for wheel speeds.
    pub wheel_radius: f32,
    /// Track width (m).
    pub track_width: f32,
    /// Front wheel angle at steering = 1 (rad). 0.38 rad = 21.8 degrees.
    pub max_steer: f32,
    /// Longitudinal force at throttle = 1 (N).
    pub max_drive_force: f32,
    /// Braking force at throttle = -1 (N); braking never drives the car backwards.
    pub max_brake_force: f32,
    /// Aerodynamic drag coefficient: force = drag * v_x |v_x| (N s^2 / m^2).
    pub drag: f32,
    /// Rolling resistance coefficient: force = c * m * g.
    pub rolling_resistance: f32,
    /// Magic-formula stiffness factor B (1/rad).
    pub tyre_b: f32,
    /// Magic-formula shape factor C.
    pub tyre_c: f32,
    /// Tyre-road friction coefficient mu; the peak lateral force is mu * F_z.
    pub friction: f32,
    /// Roll stiffness (N m / rad).
    pub roll_stiffness: f32,
    /// Roll damping (N m s / rad).
    pub roll_damping: f32,
    /// Below this forward speed (m/s) the dynamic model blends into the kinematic one, where
    /// slip angles are ill-defined and the tyre equations are stiff.
    pub low_speed: f32,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            mass: 21.8,
            iz: 1.12,
            lf: 0.34,
            lr: 0.23,
            cg_height: 0.12,
            wheel_radius: 0.095,
            track_width: 0.4,
            max_steer: 0.38,
            // 80 N gives 3.7 m/s^2 from rest; with the drag below the top speed is about 27 m/s.
            max_drive_force: 80.0,
            max_brake_force: 120.0,
            drag: 0.104,
            rolling_resistance: 0.02,
            tyre_b: 7.0,
            tyre_c: 1.5,
            friction: 0.85,
            // About 3.7 degrees of roll at 1 g, with a 0.1 s time constant.
            roll_stiffness: 400.0,
            roll_damping: 40.0,
            low_speed: 1.0,
        }
    }
}

impl VehicleParams {
    /// Wheelbase lf + lr (m).
    pub fn wheelbase(&self) -> f32 {
        self.lf + self.lr
    }

    /// Each parameter within a physical range (so that no product or ratio of them leaves
    /// f32), and the models' rollouts finite under full controls (`BicycleModel` checks that).
    pub fn validate(&self) -> Result<()> {
        for (name, v, lo, hi) in [
            ("mass", self.mass, 0.1, 1e5),
            ("iz", self.iz, 1e-3, 1e6),
            ("lf", self.lf, 0.01, 20.0),
            ("lr", self.lr, 0.01, 20.0),
            ("cg_height", self.cg_height, 0.0, 10.0),
            ("wheel_radius", self.wheel_radius, 0.01, 5.0),
            ("track_width", self.track_width, 0.01, 10.0),
            ("max_drive_force", self.max_drive_force, 0.0, 1e6),
            ("max_brake_force", self.max_brake_force, 0.0, 1e6),
            ("drag", self.drag, 0.0, 1e3),
            ("rolling_resistance", self.rolling_resistance, 0.0, 1.0),
            ("tyre_b", self.tyre_b, 0.01, 100.0),
            ("tyre_c", self.tyre_c, 0.01, 10.0),
            ("friction", self.friction, 0.01, 5.0),
            ("roll_stiffness", self.roll_stiffness, 1e-3, 1e8),
            ("roll_damping", self.roll_damping, 1e-3, 1e7),
            ("low_speed", self.low_speed, 0.01, 20.0),
        ] {
            check_range(name, v, lo, hi)?;
        }
        if !(self.max_steer > 0.0 && self.max_steer < 1.5) {
            return Err(Error::config("max_steer", format!("must be in (0, 1.5) rad, got {}", self.max_steer)));
        }
        Ok(())
    }

    /// Net longitudinal force (N): drive or brake from the throttle, minus drag and rolling
    /// resistance. Negative throttle brakes and never reverses the car.
    pub fn longitudinal_force(&self, throttle: f32, vx: f32) -> f32 {
        self.longitudinal_force_t(throttle, vx)
    }

    #[inline(always)]
    pub(crate) fn longitudinal_force_t<T: Real>(&self, throttle: T, vx: T) -> T {
        let c = T::splat;
        // A smooth sign, so braking and rolling resistance fade to zero at standstill
        // instead of chattering around it.
        let sgn = vx / (vx * vx + c(0.01)).sqrt();
        let drive = throttle * c(self.max_drive_force);
        let brake = throttle * c(self.max_brake_force) * sgn;
        let actuation = T::select(throttle.ge(c(0.0)), drive, brake);
        actuation - c(self.drag) * vx * vx.abs() - c(self.rolling_resistance * self.mass * GRAVITY) * sgn
    }

    /// Roll rate (rad/s) of a massless spring-damper driven by the lateral acceleration:
    /// c * roll' + k * roll = m * h * a_y. Positive roll is right side down, as in a left turn.
    pub fn roll_rate(&self, roll: f32, lateral_accel: f32) -> f32 {
        self.roll_rate_t::<f32, Exact>(roll, lateral_accel)
    }

    #[inline(always)]
    pub(crate) fn roll_rate_t<T: Real, A: Arith>(&self, roll: T, lateral_accel: T) -> T {
        let c = T::splat;
        A::div_const(c(self.mass * self.cg_height) * lateral_accel - c(self.roll_stiffness) * roll, self.roll_damping)
    }
}

