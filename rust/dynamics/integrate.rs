//! Integration: the integrators, the public [`Dynamics`] trait that steps any model, and the
//! generic code the built-in models share between one lane (`f32`) and eight (`f32x8`).

use super::arith::{Arith, Exact};
use super::params::VehicleParams;
use super::state::*;
use crate::math;
use crate::simd::{F32s, Lanes, Real, WideLanes, LANES, WIDE};

/// How a model integrates its derivative over one fixed step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Velocities first (explicit Euler), then the pose with the mean of the old and new
    /// velocities along the mid-step heading. One derivative evaluation per step; the default
    /// (see the accuracy tests: under 1 cm over the 1.2 s horizon at dt = 0.02).
    SemiImplicitEuler,
    /// Classical fourth-order Runge-Kutta: four evaluations per step.
    Rk4,
    /// The explicit midpoint rule (second-order Runge-Kutta): two evaluations per step, for
    /// a planner that needs the dynamic model's second order at half RK4's cost.
    Midpoint,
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
                Integrator::Midpoint => midpoint(|q: &State| self.derivative(q, u), &x, h),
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

    /// Advances [`WIDE`] states at once, as [`Dynamics::step_lanes`] does for [`LANES`]: two
    /// groups side by side, so that their steps interleave. The default steps each group.
    #[inline]
    fn step_wide(&self, s: &mut [WideLanes; 7], u: &[WideLanes; 2], dt: f32) {
        for half in 0..WIDE / LANES {
            let part = |x: &WideLanes| -> Lanes { std::array::from_fn(|l| x[half * LANES + l]) };
            let mut sh: [Lanes; 7] = std::array::from_fn(|i| part(&s[i]));
            self.step_lanes(&mut sh, &[part(&u[0]), part(&u[1])], dt);
            for i in 0..7 {
                s[i][half * LANES..(half + 1) * LANES].copy_from_slice(&sh[i]);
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

/// What a step's control fixes for every derivative evaluation within it: the front wheel
/// angle, its sine and cosine, and the no-slip curvature tan(delta) / L. Computed once per
/// step rather than once per evaluation (RK4 makes four), with the same operations, so the
/// same bits.
#[derive(Clone, Copy)]
pub(crate) struct Steering<T> {
    pub delta: T,
    pub sin: T,
    pub cos: T,
    pub curvature: T,
}

impl<T: Real> Steering<T> {
    /// For a clamped steering command in [-1, 1], with the arithmetic `A`.
    #[inline(always)]
    pub fn new<A: Arith>(p: &VehicleParams, steer: T) -> Self {
        let delta = steer * T::splat(p.max_steer);
        let (sin, cos) = A::steer_sin_cos(delta, p.max_steer);
        Self { delta, sin, cos, curvature: A::curvature(sin, cos, p.wheelbase()) }
    }
}

/// The built-in models, written once for one lane (`f32`) or eight (`f32x8`).
pub(crate) trait GenericModel {
    fn params_t(&self) -> &VehicleParams;
    /// The derivative under the clamped control `u`, whose steering terms are `steer`, with
    /// the arithmetic `A`.
    fn derivative_t<T: Real, A: Arith>(&self, s: &[T; 7], u: &[T; 2], steer: &Steering<T>) -> [T; 7];
    /// Re-imposes algebraic relations (the kinematic model's v_y and yaw rate).
    fn constrain_t<T: Real>(&self, _s: &mut [T; 7], _steer: &Steering<T>) {}
    fn integrator_t(&self) -> Integrator;
    fn substeps_t(&self) -> u32;

    #[inline(always)]
    fn step_t<T: Real>(&self, s: &[T; 7], u: &[T; 2], dt: f32) -> [T; 7] {
        self.step_t_with::<T, Exact>(self.integrator_t(), s, u, dt)
    }

    /// [`GenericModel::step_t`] with the integrator given: the rollout kernels pass it as a
    /// constant, so that each (model, integrator) pair compiles to a kernel of its own, with
    /// the same operations.
    #[inline(always)]
    fn step_t_with<T: Real, A: Arith>(&self, integrator: Integrator, s: &[T; 7], u: &[T; 2], dt: f32) -> [T; 7] {
        let u = clamp_control(u);
        let steer = Steering::new::<A>(self.params_t(), u[STEERING]);
        let n = self.substeps_t().max(1);
        let h = dt / n as f32;
        let mut x = *s;
        for _ in 0..n {
            x = match integrator {
                // The semi-implicit step leaves the state constrained.
                Integrator::SemiImplicitEuler => self.euler_t::<T, A>(&x, &u, &steer, h),
                Integrator::Rk4 => {
                    let mut x = rk4(#[inline(always)] |q: &[T; 7]| self.derivative_t::<T, A>(q, &u, &steer), &x, h);
                    self.constrain_t(&mut x, &steer);
                    x
                }
                Integrator::Midpoint => {
                    let mut x = midpoint(#[inline(always)] |q: &[T; 7]| self.derivative_t::<T, A>(q, &u, &steer), &x, h);
                    self.constrain_t(&mut x, &steer);
                    x
                }
            };
        }
        x
    }

    #[inline(always)]
    fn euler_t<T: Real, A: Arith>(&self, s: &[T; 7], u: &[T; 2], steer: &Steering<T>, h: f32) -> [T; 7] {
        semi_implicit_euler(
            #[inline(always)]
            |q: &[T; 7]| self.derivative_t::<T, A>(q, u, steer),
            #[inline(always)]
            |q: &mut [T; 7]| self.constrain_t(q, steer),
            s,
            h,
        )
    }

    /// `N` rollouts at once through the same generic step: eight (`step_lanes`) or sixteen
    /// (`step_wide`).
    #[inline(always)]
    fn step_simd_t<const N: usize>(&self, s: &mut [[f32; N]; 7], u: &[[f32; N]; 2], dt: f32) {
        self.step_simd_with::<Exact, N>(self.integrator_t(), s, u, dt)
    }

    /// [`GenericModel::step_simd_t`] with the integrator and the arithmetic given (see
    /// `step_t_with`).
    #[inline(always)]
    fn step_simd_with<A: Arith, const N: usize>(&self, integrator: Integrator, s: &mut [[f32; N]; 7], u: &[[f32; N]; 2], dt: f32) {
        // Written out: `[ZERO; 7]` and a loop would be two more loops in every kernel.
        let sv = [F32s::from(s[0]), F32s::from(s[1]), F32s::from(s[2]), F32s::from(s[3]), F32s::from(s[4]), F32s::from(s[5]), F32s::from(s[6])];
        let n = self.step_t_with::<F32s<N>, A>(integrator, &sv, &[F32s::from(u[0]), F32s::from(u[1])], dt);
        for i in 0..7 {
            s[i] = n[i].to_array();
        }
    }
}

/// Semi-implicit Euler: velocities first (explicit Euler), then the pose with the mean of the
/// old and new velocities along the mid-step heading. `constrain` re-imposes algebraic
/// relations (the kinematic yaw rate follows the steering at once, so it is applied to the
/// start of the step too).
#[inline(always)]
pub(crate) fn semi_implicit_euler<T: Real>(f: impl Fn(&[T; 7]) -> [T; 7], constrain: impl Fn(&mut [T; 7]), s: &[T; 7], h: f32) -> [T; 7] {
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

/// `a + c k`, lane by lane. A loop, not `array::from_fn`: a closure the compiler leaves out
/// of line would run on the baseline SIMD path.
#[inline(always)]
fn add_scaled<T: Real, const N: usize>(a: &[T; N], k: &[T; N], c: f32) -> [T; N] {
    let mut out = *a;
    for i in 0..N {
        out[i] = a[i] + T::splat(c) * k[i];
    }
    out
}

/// Classical RK4 of `f` over one step `h`.
#[inline(always)]
pub(crate) fn rk4<T: Real, const N: usize>(f: impl Fn(&[T; N]) -> [T; N], s: &[T; N], h: f32) -> [T; N] {
    let k1 = f(s);
    let k2 = f(&add_scaled(s, &k1, 0.5 * h));
    let k3 = f(&add_scaled(s, &k2, 0.5 * h));
    let k4 = f(&add_scaled(s, &k3, h));
    let (two, sixth) = (T::splat(2.0), T::splat(h / 6.0));
    let mut out = *s;
    for i in 0..N {
        out[i] = s[i] + sixth * (k1[i] + two * k2[i] + two * k3[i] + k4[i]);
    }
    out
}

/// The explicit midpoint rule of `f` over one step `h`: the slope at the half step, reached
/// with the slope at the start.
#[inline(always)]
pub(crate) fn midpoint<T: Real, const N: usize>(f: impl Fn(&[T; N]) -> [T; N], s: &[T; N], h: f32) -> [T; N] {
    let k2 = f(&add_scaled(s, &f(s), 0.5 * h));
    add_scaled(s, &k2, h)
}

#[inline(always)]
pub(crate) fn clamp_control<T: Real>(u: &[T; 2]) -> [T; 2] {
    let (lo, hi) = (T::splat(-1.0), T::splat(1.0));
    [u[THROTTLE].max(lo).min(hi), u[STEERING].max(lo).min(hi)]
}

/// World-frame velocity of the CG from body-frame velocities.
#[inline(always)]
pub(crate) fn pose_rates<T: Real>(s: &[T; 7]) -> (T, T) {
    let (sy, cy) = math::sin_cos(s[YAW]);
    (s[VX] * cy - s[VY] * sy, s[VX] * sy + s[VY] * cy)
}

/// Implements the public trait for a built-in model through its generic code.
macro_rules! dynamics_via_generic {
    ($model:ty) => {
        impl Dynamics for $model {
            #[inline]
            fn derivative(&self, s: &State, u: &Control) -> State {
                let u = clamp_control(u);
                self.derivative_t::<f32, $crate::dynamics::arith::Exact>(s, &u, &Steering::new::<$crate::dynamics::arith::Exact>(self.params_t(), u[STEERING]))
            }
            #[inline]
            fn constrain(&self, s: &mut State, u: &Control) {
                self.constrain_t(s, &Steering::new::<$crate::dynamics::arith::Exact>(self.params_t(), clamp_control(u)[STEERING]))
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
            fn step_lanes(&self, s: &mut [$crate::simd::Lanes; 7], u: &[$crate::simd::Lanes; 2], dt: f32) {
                self.step_simd_t(s, u, dt)
            }
            #[inline(always)]
            fn step_wide(&self, s: &mut [$crate::simd::WideLanes; 7], u: &[$crate::simd::WideLanes; 2], dt: f32) {
                self.step_simd_t(s, u, dt)
            }
        }

        impl $model {
            /// [`Dynamics::step_lanes`] with the arithmetic given, as the rollout kernels step
            /// (for the tests; inlined, so compiled only where it is called).
            #[doc(hidden)]
            #[inline]
            pub fn step_lanes_with(&self, arithmetic: $crate::dynamics::Arithmetic, s: &mut [$crate::simd::Lanes; 7], u: &[$crate::simd::Lanes; 2], dt: f32) {
                use $crate::dynamics::arith::{Exact, Fast};
                match arithmetic {
                    $crate::dynamics::Arithmetic::Exact => self.step_simd_with::<Exact, { $crate::simd::LANES }>(self.integrator_t(), s, u, dt),
                    $crate::dynamics::Arithmetic::Fast => self.step_simd_with::<Fast, { $crate::simd::LANES }>(self.integrator_t(), s, u, dt),
                }
            }
        }
    };
}

pub(crate) use dynamics_via_generic;
