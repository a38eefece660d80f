//! The kinematic bicycle.

use super::arith::Arith;
use super::integrate::{clamp_control, dynamics_via_generic, GenericModel, Integrator, Steering};
use super::params::VehicleParams;
use super::state::*;
use super::{Dynamics, ModelKind};
use crate::error::{Error, Result};
use crate::math;
use crate::simd::Real;

/// Kinematic bicycle: no tyre slip. Yaw rate v_x tan(delta) / L and v_y = lr * yaw rate
/// (the CG's velocity for a rear axle that rolls without side slip), so the rear axle follows
/// a circle of radius L / tan(delta) at constant steering.
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicBicycle {
    pub params: VehicleParams,
    pub integrator: Integrator,
}

impl GenericModel for KinematicBicycle {
    fn params_t(&self) -> &VehicleParams {
        &self.params
    }

    #[inline(always)]
    fn derivative_t<T: Real, A: Arith>(&self, s: &[T; 7], u: &[T; 2], steer: &Steering<T>) -> [T; 7] {
        let p = &self.params;
        let kappa = steer.curvature;
        let ax = A::div_const(p.longitudinal_force_t(u[THROTTLE], s[VX]), p.mass);
        let r = s[VX] * kappa;
        let vy = T::splat(p.lr) * r;
        let (sy, cy) = math::sin_cos(s[YAW]);
        [
            s[VX] * cy - vy * sy,
            s[VX] * sy + vy * cy,
            r,
            p.roll_rate_t::<T, A>(s[ROLL], s[VX] * r),
            ax,
            T::splat(p.lr) * kappa * ax,
            kappa * ax,
        ]
    }

    #[inline(always)]
    fn constrain_t<T: Real>(&self, s: &mut [T; 7], steer: &Steering<T>) {
        s[YAW_RATE] = s[VX] * steer.curvature;
        s[VY] = T::splat(self.params.lr) * s[YAW_RATE];
    }

    fn integrator_t(&self) -> Integrator {
        self.integrator
    }

    fn substeps_t(&self) -> u32 {
        1
    }

    /// The semi-implicit Euler step written out, so that the hot loop computes the heading's
    /// sine and cosine once: the same scheme as [`GenericModel::euler_t`], its result
    /// constrained (v_y and the yaw rate from the new v_x).
    #[inline(always)]
    fn euler_t<T: Real, A: Arith>(&self, s: &[T; 7], u: &[T; 2], steer: &Steering<T>, dt: f32) -> [T; 7] {
        let p = &self.params;
        let (h, half) = (T::splat(dt), T::splat(0.5));
        let kappa = steer.curvature;
        let vx0 = s[VX];
        let r0 = vx0 * kappa;
        let vx1 = vx0 + h * A::div_const(p.longitudinal_force_t(u[THROTTLE], vx0), p.mass);
        let r1 = vx1 * kappa;
        let r = half * (r0 + r1);
        let vx = half * (vx0 + vx1);
        let vy = T::splat(p.lr) * r;
        let (sy, cy) = math::sin_cos(s[YAW] + half * h * r);
        [
            s[X] + h * (vx * cy - vy * sy),
            s[Y] + h * (vx * sy + vy * cy),
            s[YAW] + h * r,
            s[ROLL] + h * p.roll_rate_t::<T, A>(s[ROLL], vx0 * r0),
            vx1,
            T::splat(p.lr) * r1,
            r1,
        ]
    }
}


impl ModelKind for KinematicBicycle {
    const NAME: &'static str = "kinematic";

    fn new(params: VehicleParams) -> Self {
        KinematicBicycle { params, integrator: Integrator::SemiImplicitEuler }
    }
    fn params(&self) -> &VehicleParams {
        &self.params
    }
    fn set_integrator(&mut self, integrator: Integrator) {
        self.integrator = integrator;
    }
    fn set_substeps(&mut self, substeps: u32) -> Result<()> {
        if substeps != 1 {
            return Err(Error::config("substeps", "the kinematic model is not stiff; use 1"));
        }
        Ok(())
    }
}

dynamics_via_generic!(KinematicBicycle);
