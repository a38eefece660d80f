//! Vehicle models: a kinematic bicycle and a dynamic bicycle with a simplified Pacejka tyre,
//! behind one [`Dynamics`] trait, so that MPPI, the simulator and the benchmarks never care
//! which one they drive.
//!
//! State `[x, y, yaw, roll, v_x, v_y, yaw_rate]` (m, m, rad, rad, m/s, m/s, rad/s); `(x, y)` is
//! the centre of gravity in the world frame, `v_x, v_y` are body-frame velocities of the CG.
//! Control `[throttle, steering]`, each clamped to [-1, 1].

use crate::error::{check_non_negative, check_positive, Error, Result};
use crate::math;
use crate::simd::{self, f32x8, Real};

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

/// Rollouts advance in groups of this many, one array per state component (structure of
/// arrays), so that the per-step arithmetic runs on SIMD registers.
pub const LANES: usize = 8;
pub type Lanes = [f32; LANES];

const GRAVITY: f32 = 9.81;

/// Physical parameters, AutoRally-like by default (see PAPER.md, "The AutoRally platform").
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "python", pyo3::pyclass(get_all, set_all, from_py_object, module = "airl._core"))]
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

    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("mass", self.mass),
            ("iz", self.iz),
            ("lf", self.lf),
            ("lr", self.lr),
            ("wheel_radius", self.wheel_radius),
            ("track_width", self.track_width),
            ("tyre_b", self.tyre_b),
            ("tyre_c", self.tyre_c),
            ("friction", self.friction),
            ("roll_stiffness", self.roll_stiffness),
            ("roll_damping", self.roll_damping),
            ("low_speed", self.low_speed),
        ] {
            check_positive(name, v)?;
        }
        for (name, v) in [
            ("cg_height", self.cg_height),
            ("max_drive_force", self.max_drive_force),
            ("max_brake_force", self.max_brake_force),
            ("drag", self.drag),
            ("rolling_resistance", self.rolling_resistance),
        ] {
            check_non_negative(name, v)?;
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
    fn longitudinal_force_t<T: Real>(&self, throttle: T, vx: T) -> T {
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
        self.roll_rate_t(roll, lateral_accel)
    }

    #[inline(always)]
    fn roll_rate_t<T: Real>(&self, roll: T, lateral_accel: T) -> T {
        let c = T::splat;
        (c(self.mass * self.cg_height) * lateral_accel - c(self.roll_stiffness) * roll) / c(self.roll_damping)
    }
}

/// How a model integrates its derivative over one fixed step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Velocities first (explicit Euler), then the pose with the mean of the old and new
    /// velocities along the mid-step heading. One derivative evaluation per step; the default
    /// (see the accuracy tests: under 1 cm over the 1.2 s horizon at dt = 0.02).
    SemiImplicitEuler,
    /// Classical fourth-order Runge-Kutta: four evaluations per step.
    Rk4,
}

impl std::str::FromStr for Integrator {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "semi_implicit_euler" | "euler" => Ok(Integrator::SemiImplicitEuler),
            "rk4" => Ok(Integrator::Rk4),
            _ => Err(Error::config("integrator", format!("expected 'semi_implicit_euler' or 'rk4', got '{s}'"))),
        }
    }
}

/// A vehicle model. Implementors give the derivative; the trait integrates it.
pub trait Dynamics: Send + Sync {
    /// Time derivative of the state under a control.
    fn derivative(&self, s: &State, u: &Control) -> State;

    /// Re-imposes algebraic relations after a step (the kinematic model's v_y and yaw rate).
    fn constrain(&self, _s: &mut State, _u: &Control) {}

    fn integrator(&self) -> Integrator;

    /// Internal substeps per `step`, for stiff models.
    fn substeps(&self) -> u32 {
        1
    }

    /// Advances the state by `dt` seconds.
    #[inline]
    fn step(&self, s: &State, u: &Control, dt: f32) -> State {
        let n = self.substeps().max(1);
        let h = dt / n as f32;
        let mut x = *s;
        for _ in 0..n {
            x = match self.integrator() {
                Integrator::SemiImplicitEuler => {
                    semi_implicit_euler(|q: &State| self.derivative(q, u), |q: &mut State| self.constrain(q, u), &x, h)
                }
                Integrator::Rk4 => rk4(|q: &State| self.derivative(q, u), &x, h),
            };
            self.constrain(&mut x, u);
        }
        x
    }

    /// Advances [`LANES`] states at once: `s[i][l]` is component i of rollout l. The same
    /// arithmetic as [`Dynamics::step`] lane by lane (bit for bit), in a loop the compiler can
    /// vectorise when `step` is branch-free.
    #[inline]
    fn step_lanes(&self, s: &mut [Lanes; 7], u: &[Lanes; 2], dt: f32) {
        for l in 0..LANES {
            let st: State = std::array::from_fn(|i| s[i][l]);
            let n = self.step(&st, &[u[0][l], u[1][l]], dt);
            for i in 0..7 {
                s[i][l] = n[i];
            }
        }
    }

    /// Rolls `controls` out from `s0`; `out[t]` is the state after `t + 1` steps.
    fn rollout(&self, s0: &State, controls: &[Control], dt: f32, out: &mut [State]) {
        let mut s = *s0;
        for (u, o) in controls.iter().zip(out.iter_mut()) {
            s = self.step(&s, u, dt);
            *o = s;
        }
    }
}

/// The built-in models, written once for one lane (`f32`) or eight (`f32x8`).
trait GenericModel {
    fn derivative_t<T: Real>(&self, s: &[T; 7], u: &[T; 2]) -> [T; 7];
    /// Re-imposes algebraic relations (the kinematic model's v_y and yaw rate).
    fn constrain_t<T: Real>(&self, _s: &mut [T; 7], _u: &[T; 2]) {}
    fn integrator_t(&self) -> Integrator;
    fn substeps_t(&self) -> u32;

    #[inline(always)]
    fn step_t<T: Real>(&self, s: &[T; 7], u: &[T; 2], dt: f32) -> [T; 7] {
        let u = clamp_control(u);
        let n = self.substeps_t().max(1);
        let h = dt / n as f32;
        let mut x = *s;
        for _ in 0..n {
            x = match self.integrator_t() {
                Integrator::SemiImplicitEuler => self.euler_t(&x, &u, h),
                Integrator::Rk4 => rk4(|q: &[T; 7]| self.derivative_t(q, &u), &x, h),
            };
            self.constrain_t(&mut x, &u);
        }
        x
    }

    #[inline(always)]
    fn euler_t<T: Real>(&self, s: &[T; 7], u: &[T; 2], h: f32) -> [T; 7] {
        semi_implicit_euler(|q: &[T; 7]| self.derivative_t(q, u), |q: &mut [T; 7]| self.constrain_t(q, u), s, h)
    }

    /// Eight rollouts at once through the same generic step.
    #[inline(always)]
    fn step_lanes_t(&self, s: &mut [Lanes; 7], u: &[Lanes; 2], dt: f32) {
        let sv: [f32x8; 7] = std::array::from_fn(|i| simd::load(&s[i]));
        let uv = [simd::load(&u[0]), simd::load(&u[1])];
        let n = self.step_t(&sv, &uv, dt);
        for i in 0..7 {
            s[i] = simd::store(n[i]);
        }
    }
}

/// Semi-implicit Euler: velocities first (explicit Euler), then the pose with the mean of the
/// old and new velocities along the mid-step heading. `constrain` re-imposes algebraic
/// relations (the kinematic yaw rate follows the steering at once, so it is applied to the
/// start of the step too).
#[inline(always)]
fn semi_implicit_euler<T: Real>(f: impl Fn(&[T; 7]) -> [T; 7], constrain: impl Fn(&mut [T; 7]), s: &[T; 7], h: f32) -> [T; 7] {
    let mut s = *s;
    constrain(&mut s);
    let d = f(&s);
    let ht = T::splat(h);
    let mut n = s;
    for i in [ROLL, VX, VY, YAW_RATE] {
        n[i] = s[i] + ht * d[i];
    }
    constrain(&mut n);
    let half = T::splat(0.5);
    let r = half * (s[YAW_RATE] + n[YAW_RATE]);
    let (vx, vy) = (half * (s[VX] + n[VX]), half * (s[VY] + n[VY]));
    let (sy, cy) = math::sin_cos(s[YAW] + half * ht * r);
    n[X] = s[X] + ht * (vx * cy - vy * sy);
    n[Y] = s[Y] + ht * (vx * sy + vy * cy);
    n[YAW] = s[YAW] + ht * r;
    n
}

/// Classical RK4 of `f` over one step `h`.
#[inline(always)]
fn rk4<T: Real, const N: usize>(f: impl Fn(&[T; N]) -> [T; N], s: &[T; N], h: f32) -> [T; N] {
    let add = |a: &[T; N], k: &[T; N], c: f32| -> [T; N] { std::array::from_fn(|i| a[i] + T::splat(c) * k[i]) };
    let k1 = f(s);
    let k2 = f(&add(s, &k1, 0.5 * h));
    let k3 = f(&add(s, &k2, 0.5 * h));
    let k4 = f(&add(s, &k3, h));
    let (two, sixth) = (T::splat(2.0), T::splat(h / 6.0));
    std::array::from_fn(|i| s[i] + sixth * (k1[i] + two * k2[i] + two * k3[i] + k4[i]))
}

#[inline(always)]
fn clamp_control<T: Real>(u: &[T; 2]) -> [T; 2] {
    let (lo, hi) = (T::splat(-1.0), T::splat(1.0));
    [u[THROTTLE].max(lo).min(hi), u[STEERING].max(lo).min(hi)]
}

/// World-frame velocity of the CG from body-frame velocities.
#[inline(always)]
fn pose_rates<T: Real>(s: &[T; 7]) -> (T, T) {
    let (sy, cy) = math::sin_cos(s[YAW]);
    (s[VX] * cy - s[VY] * sy, s[VX] * sy + s[VY] * cy)
}

/// Kinematic bicycle: no tyre slip. Yaw rate v_x tan(delta) / L and v_y = lr * yaw rate
/// (the CG's velocity for a rear axle that rolls without side slip), so the rear axle follows
/// a circle of radius L / tan(delta) at constant steering.
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicBicycle {
    pub params: VehicleParams,
    pub integrator: Integrator,
}

impl KinematicBicycle {
    #[inline(always)]
    fn curvature<T: Real>(&self, steer: T) -> T {
        math::tan(steer * T::splat(self.params.max_steer)) / T::splat(self.params.wheelbase())
    }
}

impl GenericModel for KinematicBicycle {
    #[inline(always)]
    fn derivative_t<T: Real>(&self, s: &[T; 7], u: &[T; 2]) -> [T; 7] {
        let p = &self.params;
        let kappa = self.curvature(u[STEERING]);
        let ax = p.longitudinal_force_t(u[THROTTLE], s[VX]) / T::splat(p.mass);
        let r = s[VX] * kappa;
        let vy = T::splat(p.lr) * r;
        let (sy, cy) = math::sin_cos(s[YAW]);
        [
            s[VX] * cy - vy * sy,
            s[VX] * sy + vy * cy,
            r,
            p.roll_rate_t(s[ROLL], s[VX] * r),
            ax,
            T::splat(p.lr) * kappa * ax,
            kappa * ax,
        ]
    }

    #[inline(always)]
    fn constrain_t<T: Real>(&self, s: &mut [T; 7], u: &[T; 2]) {
        s[YAW_RATE] = s[VX] * self.curvature(u[STEERING]);
        s[VY] = T::splat(self.params.lr) * s[YAW_RATE];
    }

    fn integrator_t(&self) -> Integrator {
        self.integrator
    }

    fn substeps_t(&self) -> u32 {
        1
    }

    /// The semi-implicit Euler step written out, so that the hot loop computes the curvature
    /// and the heading's sine and cosine once: the same scheme as [`GenericModel::euler_t`].
    #[inline(always)]
    fn euler_t<T: Real>(&self, s: &[T; 7], u: &[T; 2], dt: f32) -> [T; 7] {
        let p = &self.params;
        let (h, half) = (T::splat(dt), T::splat(0.5));
        let kappa = self.curvature(u[STEERING]);
        let vx0 = s[VX];
        let r0 = vx0 * kappa;
        let vx1 = vx0 + h * (p.longitudinal_force_t(u[THROTTLE], vx0) / T::splat(p.mass));
        let r1 = vx1 * kappa;
        let r = half * (r0 + r1);
        let vx = half * (vx0 + vx1);
        let vy = T::splat(p.lr) * r;
        let (sy, cy) = math::sin_cos(s[YAW] + half * h * r);
        [
            s[X] + h * (vx * cy - vy * sy),
            s[Y] + h * (vx * sy + vy * cy),
            s[YAW] + h * r,
            s[ROLL] + h * p.roll_rate_t(s[ROLL], vx0 * r0),
            vx1,
            T::splat(p.lr) * r1,
            r1,
        ]
    }
}

/// Dynamic bicycle with a simplified magic-formula tyre, F_y = mu F_z sin(C atan(B alpha)),
/// static axle loads, and the drive force at the CG. Below `low_speed` it blends into the
/// kinematic model, so it starts from rest without the slip-angle singularity.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicBicycle {
    pub params: VehicleParams,
    pub integrator: Integrator,
    /// Internal substeps per step, for semi-implicit Euler on the stiff tyre dynamics.
    pub substeps: u32,
}

/// Relaxation time (s) of v_y and yaw rate towards their kinematic values at low speed.
const KINEMATIC_RELAXATION: f32 = 0.05;

impl GenericModel for DynamicBicycle {
    #[inline(always)]
    fn derivative_t<T: Real>(&self, s: &[T; 7], u: &[T; 2]) -> [T; 7] {
        let p = &self.params;
        let c = T::splat;
        let delta = u[STEERING] * c(p.max_steer);
        let (sd, cd) = math::sin_cos(delta);
        let fx = p.longitudinal_force_t(u[THROTTLE], s[VX]);
        let (vx, vy, r) = (s[VX], s[VY], s[YAW_RATE]);

        let vx_safe = vx.max(c(p.low_speed));
        let alpha_f = delta - math::atan((vy + c(p.lf) * r) / vx_safe);
        let alpha_r = -math::atan((vy - c(p.lr) * r) / vx_safe);
        let l = p.wheelbase();
        let tyre = |alpha: T, fz: f32| c(p.friction * fz) * math::sin_cos(c(p.tyre_c) * math::atan(c(p.tyre_b) * alpha)).0;
        let fy_f = tyre(alpha_f, p.mass * GRAVITY * p.lr / l);
        let fy_r = tyre(alpha_r, p.mass * GRAVITY * p.lf / l);

        let inv_m = c(1.0 / p.mass);
        let ay_dyn = (fy_r + fy_f * cd) * inv_m;
        let dvx_dyn = (fx - fy_f * sd) * inv_m + vy * r;
        let dvy_dyn = ay_dyn - vx * r;
        let dr_dyn = (c(p.lf) * fy_f * cd - c(p.lr) * fy_r) / c(p.iz);

        // Kinematic limit: v_y and yaw rate relax towards the no-slip values.
        let kappa = sd / cd / c(l);
        let dvx_kin = fx * inv_m;
        let inv_tau = c(1.0 / KINEMATIC_RELAXATION);
        let dvy_kin = (c(p.lr) * kappa * vx - vy) * inv_tau;
        let dr_kin = (kappa * vx - r) * inv_tau;
        let ay_kin = vx * vx * kappa;

        let half_low = c(0.5 * p.low_speed);
        let w = ((vx - half_low) / half_low).max(c(0.0)).min(c(1.0));
        let mix = |dyn_: T, kin: T| kin + w * (dyn_ - kin);
        let (dx, dy) = pose_rates(s);
        [
            dx,
            dy,
            r,
            p.roll_rate_t(s[ROLL], mix(ay_dyn, ay_kin)),
            mix(dvx_dyn, dvx_kin),
            mix(dvy_dyn, dvy_kin),
            mix(dr_dyn, dr_kin),
        ]
    }

    fn integrator_t(&self) -> Integrator {
        self.integrator
    }

    fn substeps_t(&self) -> u32 {
        self.substeps
    }
}

/// Implements the public trait for a built-in model through its generic code.
macro_rules! dynamics_via_generic {
    ($model:ty) => {
        impl Dynamics for $model {
            #[inline]
            fn derivative(&self, s: &State, u: &Control) -> State {
                self.derivative_t(s, &clamp_control(u))
            }
            #[inline]
            fn constrain(&self, s: &mut State, u: &Control) {
                self.constrain_t(s, &clamp_control(u))
            }
            fn integrator(&self) -> Integrator {
                self.integrator_t()
            }
            fn substeps(&self) -> u32 {
                self.substeps_t()
            }
            #[inline]
            fn step(&self, s: &State, u: &Control, dt: f32) -> State {
                self.step_t(s, u, dt)
            }
            #[inline(always)]
            fn step_lanes(&self, s: &mut [Lanes; 7], u: &[Lanes; 2], dt: f32) {
                self.step_lanes_t(s, u, dt)
            }
        }
    };
}
dynamics_via_generic!(KinematicBicycle);
dynamics_via_generic!(DynamicBicycle);

/// Either model, by value: what MPPI and the Python layer hold. Enum dispatch keeps the
/// rollout loop free of virtual calls.
#[derive(Clone, Debug, PartialEq)]
pub enum BicycleModel {
    Kinematic(KinematicBicycle),
    Dynamic(DynamicBicycle),
}

impl BicycleModel {
    pub fn kinematic(params: VehicleParams) -> Result<Self> {
        params.validate()?;
        Ok(BicycleModel::Kinematic(KinematicBicycle { params, integrator: Integrator::SemiImplicitEuler }))
    }

    pub fn dynamic(params: VehicleParams) -> Result<Self> {
        params.validate()?;
        // RK4 in one step: 0.2 mm over the horizon where semi-implicit Euler with two substeps
        // (the same cost) is off by 4 cm, and stable at dt = 0.02 down to standstill.
        Ok(BicycleModel::Dynamic(DynamicBicycle { params, integrator: Integrator::Rk4, substeps: 1 }))
    }

    pub fn with_integrator(mut self, integrator: Integrator) -> Self {
        match &mut self {
            BicycleModel::Kinematic(m) => m.integrator = integrator,
            BicycleModel::Dynamic(m) => m.integrator = integrator,
        }
        self
    }

    pub fn with_substeps(mut self, substeps: u32) -> Result<Self> {
        if substeps == 0 {
            return Err(Error::config("substeps", "must be >= 1"));
        }
        match &mut self {
            BicycleModel::Kinematic(_) if substeps != 1 => {
                return Err(Error::config("substeps", "the kinematic model is not stiff; use 1"))
            }
            BicycleModel::Kinematic(_) => {}
            BicycleModel::Dynamic(m) => m.substeps = substeps,
        }
        Ok(self)
    }

    pub fn params(&self) -> &VehicleParams {
        match self {
            BicycleModel::Kinematic(m) => &m.params,
            BicycleModel::Dynamic(m) => &m.params,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            BicycleModel::Kinematic(_) => "kinematic",
            BicycleModel::Dynamic(_) => "dynamic",
        }
    }
}

impl Dynamics for BicycleModel {
    #[inline]
    fn derivative(&self, s: &State, u: &Control) -> State {
        match self {
            BicycleModel::Kinematic(m) => m.derivative(s, u),
            BicycleModel::Dynamic(m) => m.derivative(s, u),
        }
    }
    #[inline]
    fn constrain(&self, s: &mut State, u: &Control) {
        match self {
            BicycleModel::Kinematic(m) => m.constrain(s, u),
            BicycleModel::Dynamic(m) => m.constrain(s, u),
        }
    }
    fn integrator(&self) -> Integrator {
        match self {
            BicycleModel::Kinematic(m) => m.integrator,
            BicycleModel::Dynamic(m) => m.integrator,
        }
    }
    fn substeps(&self) -> u32 {
        match self {
            BicycleModel::Kinematic(_) => 1,
            BicycleModel::Dynamic(m) => m.substeps,
        }
    }
    // Dispatch once per step rather than once per derivative evaluation.
    #[inline]
    fn step(&self, s: &State, u: &Control, dt: f32) -> State {
        match self {
            BicycleModel::Kinematic(m) => m.step(s, u, dt),
            BicycleModel::Dynamic(m) => m.step(s, u, dt),
        }
    }
    #[inline(always)]
    fn step_lanes(&self, s: &mut [Lanes; 7], u: &[Lanes; 2], dt: f32) {
        match self {
            BicycleModel::Kinematic(m) => m.step_lanes(s, u, dt),
            BicycleModel::Dynamic(m) => m.step_lanes(s, u, dt),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frictionless() -> VehicleParams {
        VehicleParams { drag: 0.0, rolling_resistance: 0.0, ..Default::default() }
    }

    fn drive(m: &impl Dynamics, s0: State, u: Control, dt: f32, steps: usize) -> Vec<State> {
        let mut out = vec![[0.0; 7]; steps];
        m.rollout(&s0, &vec![u; steps], dt, &mut out);
        out
    }

    #[test]
    fn kinematic_constant_steering_draws_circle_of_radius_l_over_tan_delta() {
        for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
            for steer in [0.3f32, -0.7, 1.0] {
                let m = BicycleModel::kinematic(frictionless()).unwrap().with_integrator(integrator);
                let p = m.params().clone();
                let delta = steer * p.max_steer;
                let radius = p.wheelbase() / delta.tan();
                let v = 3.0;
                let mut s0 = [0.0; 7];
                s0[VX] = v;
                m.constrain(&mut s0, &[0.0, steer]);
                // Two full circles of the rear axle.
                let steps = (2.0 * 2.0 * std::f32::consts::PI * radius.abs() / v / 0.02) as usize;
                let traj = drive(&m, s0, [0.0, steer], 0.02, steps);
                // The circle's centre is `radius` to the left of the rear axle at the start.
                let (cx, cy) = (-p.lr, radius);
                for s in &traj {
                    let rx = s[X] - p.lr * s[YAW].cos();
                    let ry = s[Y] - p.lr * s[YAW].sin();
                    let d = ((rx - cx).powi(2) + (ry - cy).powi(2)).sqrt();
                    assert!((d - radius.abs()).abs() < 2e-3, "{integrator:?} steer {steer}: {d} vs {radius}");
                    assert!((s[VX] - v).abs() < 1e-4);
                }
            }
        }
    }

    /// Max position error of a rollout with `integrator` at dt = 0.02 against RK4 at dt/20,
    /// over the MPPI horizon (60 steps, 1.2 s).
    fn horizon_error(model: BicycleModel, s0: State, controls: &[Control]) -> f32 {
        let coarse = model.clone();
        let mut a = vec![[0.0; 7]; controls.len()];
        coarse.rollout(&s0, controls, 0.02, &mut a);
        let fine = model.with_integrator(Integrator::Rk4);
        let mut s = s0;
        let mut err: f32 = 0.0;
        for (t, u) in controls.iter().enumerate() {
            for _ in 0..20 {
                s = fine.step(&s, u, 0.001);
            }
            err = err.max(((s[X] - a[t][X]).powi(2) + (s[Y] - a[t][Y]).powi(2)).sqrt());
        }
        err
    }

    fn weaving_controls() -> Vec<Control> {
        (0..60).map(|t| [0.6, (t as f32 * 0.15).sin()]).collect()
    }

    #[test]
    fn default_integrators_are_accurate_at_dt_0_02_over_the_horizon() {
        let mut s0 = [0.0; 7];
        s0[VX] = 5.0;
        // Kinematic: semi-implicit Euler is within 1 cm over 6 m, far below a costmap pixel.
        let kin = BicycleModel::kinematic(VehicleParams::default()).unwrap();
        assert_eq!(kin.integrator(), Integrator::SemiImplicitEuler);
        let e = horizon_error(kin, s0, &weaving_controls());
        assert!(e < 0.01, "kinematic horizon error {e} m");
        // Dynamic: the tyre dynamics make semi-implicit Euler first order (4 cm even with two
        // substeps), so the default is RK4, within a millimetre.
        let dynm = BicycleModel::dynamic(VehicleParams::default()).unwrap();
        assert_eq!(dynm.integrator(), Integrator::Rk4);
        let e = horizon_error(dynm.clone(), s0, &weaving_controls());
        assert!(e < 1e-3, "dynamic horizon error {e} m");
        let euler2 = dynm.with_integrator(Integrator::SemiImplicitEuler).with_substeps(2).unwrap();
        let e = horizon_error(euler2, s0, &weaving_controls());
        assert!(e > 0.01 && e < 0.06, "dynamic semi-implicit Euler error {e} m");
    }

    #[test]
    fn dynamic_model_is_stable_from_rest_to_speed_at_full_lock() {
        let m = BicycleModel::dynamic(VehicleParams::default()).unwrap();
        for steer in [-1.0f32, 0.0, 0.5, 1.0] {
            for throttle in [1.0f32, 0.3, -1.0] {
                let traj = drive(&m, [0.0; 7], [throttle, steer], 0.02, 1500);
                for s in &traj {
                    assert!(s.iter().all(|v| v.is_finite()));
                    assert!(s[VX] > -0.05 && s[VX] < 30.0, "vx {}", s[VX]);
                    assert!(s[VY].abs() < 10.0 && s[YAW_RATE].abs() < 15.0, "{s:?}");
                    assert!(s[ROLL].abs() < 0.3);
                }
            }
        }
        // At rest with the wheels turned nothing moves.
        let traj = drive(&m, [0.0; 7], [0.0, 1.0], 0.02, 100);
        assert!(traj.last().unwrap().iter().all(|v| v.abs() < 1e-6));
    }

    #[test]
    fn dynamic_model_matches_kinematic_in_a_gentle_turn() {
        // Large radius, low lateral acceleration: tyre slip is small, so both agree on the
        // steady yaw rate to a few percent (the understeer of the tyre model).
        let p = VehicleParams::default();
        let m = BicycleModel::dynamic(p.clone()).unwrap();
        let mut s0 = [0.0; 7];
        s0[VX] = 3.0;
        let steer = 0.1;
        let traj = drive(&m, s0, [0.02, steer], 0.02, 200);
        let s = traj.last().unwrap();
        let kappa = (steer * p.max_steer).tan() / p.wheelbase();
        let r_kin = s[VX] * kappa;
        assert!((s[YAW_RATE] - r_kin).abs() / r_kin < 0.08, "dyn {} vs kin {}", s[YAW_RATE], r_kin);
    }

    #[test]
    fn throttle_accelerates_brake_stops_and_never_reverses() {
        for m in [BicycleModel::kinematic(VehicleParams::default()).unwrap(), BicycleModel::dynamic(VehicleParams::default()).unwrap()] {
            let traj = drive(&m, [0.0; 7], [1.0, 0.0], 0.02, 100);
            let v = traj.last().unwrap()[VX];
            // 80 N on 21.8 kg is 3.7 m/s^2 less drag: about 6.8 m/s after 2 s.
            assert!(v > 6.0 && v < 7.4, "{} after 2 s full throttle: {v}", m.name());
            let mut s = *traj.last().unwrap();
            for _ in 0..200 {
                s = m.step(&s, &[-1.0, 0.0], 0.02);
                assert!(s[VX] > -0.05);
            }
            assert!(s[VX].abs() < 0.05, "{} did not stop: {}", m.name(), s[VX]);
        }
    }

    #[test]
    fn top_speed_is_about_27_m_s() {
        let p = VehicleParams::default();
        // Force balance: the drive force equals drag plus rolling resistance at top speed.
        let mut v = 20.0f32;
        for _ in 0..50 {
            v -= p.longitudinal_force(1.0, v) / (-2.0 * p.drag * v);
        }
        assert!((v - 27.0).abs() < 1.0, "top speed {v}");
    }

    #[test]
    fn roll_follows_lateral_acceleration_outwards() {
        let m = BicycleModel::kinematic(VehicleParams::default()).unwrap();
        let mut s0 = [0.0; 7];
        s0[VX] = 4.0;
        // A left turn (positive steering) rolls the body right side down: positive roll.
        let traj = drive(&m, s0, [0.3, 0.5], 0.02, 100);
        let s = traj.last().unwrap();
        let p = m.params();
        let ay = s[VX] * s[YAW_RATE];
        let expected = p.mass * p.cg_height * ay / p.roll_stiffness;
        assert!(s[ROLL] > 0.0 && (s[ROLL] - expected).abs() < 0.1 * expected, "{} vs {}", s[ROLL], expected);
    }

    #[test]
    fn lane_steps_equal_scalar_steps_bit_for_bit() {
        let models = [
            BicycleModel::kinematic(VehicleParams::default()).unwrap(),
            BicycleModel::kinematic(VehicleParams::default()).unwrap().with_integrator(Integrator::Rk4),
            BicycleModel::dynamic(VehicleParams::default()).unwrap(),
            BicycleModel::dynamic(VehicleParams::default()).unwrap().with_integrator(Integrator::SemiImplicitEuler).with_substeps(2).unwrap(),
        ];
        for m in models {
            let mut lanes = [[0.0f32; LANES]; 7];
            let mut u = [[0.0f32; LANES]; 2];
            for l in 0..LANES {
                lanes[VX][l] = 0.7 * l as f32;
                lanes[YAW][l] = -3.0 + l as f32;
                lanes[YAW_RATE][l] = 0.1 * l as f32;
                u[0][l] = -1.0 + 0.3 * l as f32;
                u[1][l] = 1.0 - 0.27 * l as f32;
            }
            let before = lanes;
            m.step_lanes(&mut lanes, &u, 0.02);
            for l in 0..LANES {
                let s: State = std::array::from_fn(|i| before[i][l]);
                let n = m.step(&s, &[u[0][l], u[1][l]], 0.02);
                for i in 0..7 {
                    assert_eq!(n[i].to_bits(), lanes[i][l].to_bits(), "{} lane {l} component {i}", m.name());
                }
            }
        }
    }

    #[test]
    fn invalid_params_are_rejected() {
        let bad = VehicleParams { mass: -1.0, ..Default::default() };
        assert!(matches!(BicycleModel::kinematic(bad), Err(Error::Config { .. })));
        let bad = VehicleParams { max_steer: f32::NAN, ..Default::default() };
        assert!(BicycleModel::dynamic(bad).is_err());
        assert!(BicycleModel::dynamic(VehicleParams::default()).unwrap().with_substeps(0).is_err());
    }
}
