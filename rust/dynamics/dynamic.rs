//! The dynamic bicycle.

use super::arith::Arith;
use super::integrate::{clamp_control, dynamics_via_generic, pose_rates, GenericModel, Integrator, Steering};
use super::params::{VehicleParams, GRAVITY};
use super::state::*;
use super::{Dynamics, ModelKind};
use crate::error::Result;
use crate::math;
use crate::simd::Real;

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
    fn params_t(&self) -> &VehicleParams {
        &self.params
    }

    #[inline(always)]
    fn derivative_t<T: Real, A: Arith>(&self, s: &[T; 7], u: &[T; 2], steer: &Steering<T>) -> [T; 7] {
        let p = &self.params;
        let c = T::splat;
        let (delta, sd, cd) = (steer.delta, steer.sin, steer.cos);
        let fx = p.longitudinal_force_t(u[THROTTLE], s[VX]);
        let (vx, vy, r) = (s[VX], s[VY], s[YAW_RATE]);

        let vx_safe = vx.max(c(p.low_speed));
        let (tan_f, tan_r) = A::div_pair(vy + c(p.lf) * r, vy - c(p.lr) * r, vx_safe);
        let alpha_f = delta - math::atan(tan_f);
        let alpha_r = -math::atan(tan_r);
        let l = p.wheelbase();
        // Local functions, not closures: a closure the compiler leaves out of line runs on the
        // baseline SIMD path.
        #[inline(always)]
        fn tyre<T: Real>(p: &VehicleParams, alpha: T, fz: f32) -> T {
            T::splat(p.friction * fz) * math::sin_cos(T::splat(p.tyre_c) * math::atan(T::splat(p.tyre_b) * alpha)).0
        }
        let fy_f = tyre(p, alpha_f, p.mass * GRAVITY * p.lr / l);
        let fy_r = tyre(p, alpha_r, p.mass * GRAVITY * p.lf / l);

        let inv_m = c(1.0 / p.mass);
        let ay_dyn = (fy_r + fy_f * cd) * inv_m;
        let dvx_dyn = (fx - fy_f * sd) * inv_m + vy * r;
        let dvy_dyn = ay_dyn - vx * r;
        let dr_dyn = A::div_const(c(p.lf) * fy_f * cd - c(p.lr) * fy_r, p.iz);

        // Kinematic limit: v_y and yaw rate relax towards the no-slip values.
        let kappa = steer.curvature;
        let dvx_kin = fx * inv_m;
        let inv_tau = c(1.0 / KINEMATIC_RELAXATION);
        let dvy_kin = (c(p.lr) * kappa * vx - vy) * inv_tau;
        let dr_kin = (kappa * vx - r) * inv_tau;
        let ay_kin = vx * vx * kappa;

        let half_low = c(0.5 * p.low_speed);
        let w = A::div_const(vx - half_low, 0.5 * p.low_speed).max(c(0.0)).min(c(1.0));
        #[inline(always)]
        fn blend<T: Real>(w: T, dyn_: T, kin: T) -> T {
            kin + w * (dyn_ - kin)
        }
        let (dx, dy) = pose_rates(s);
        [
            dx,
            dy,
            r,
            p.roll_rate_t::<T, A>(s[ROLL], blend(w, ay_dyn, ay_kin)),
            blend(w, dvx_dyn, dvx_kin),
            blend(w, dvy_dyn, dvy_kin),
            blend(w, dr_dyn, dr_kin),
        ]
    }

    fn integrator_t(&self) -> Integrator {
        self.integrator
    }

    fn substeps_t(&self) -> u32 {
        self.substeps
    }
}


impl ModelKind for DynamicBicycle {
    const NAME: &'static str = "dynamic";

    fn new(params: VehicleParams) -> Self {
        // RK4 in one step: 0.2 mm over the horizon where semi-implicit Euler with two substeps
        // (the same cost) is off by 4 cm, and stable at dt = 0.02 down to standstill.
        DynamicBicycle { params, integrator: Integrator::Rk4, substeps: 1 }
    }
    fn params(&self) -> &VehicleParams {
        &self.params
    }
    fn set_integrator(&mut self, integrator: Integrator) {
        self.integrator = integrator;
    }
    fn set_substeps(&mut self, substeps: u32) -> Result<()> {
        self.substeps = substeps;
        Ok(())
    }
}

dynamics_via_generic!(DynamicBicycle);
