//! The model registry: [`BicycleModel`], the enum of every model, with its names.

use super::arith::{Arithmetic, Fast};
use super::integrate::GenericModel;
use super::{DynamicBicycle, Dynamics, Integrator, KinematicBicycle, Lanes, VehicleParams};
use super::state::{Control, State};
use crate::simd::WideLanes;
use crate::error::{Error, Result};

/// The most internal substeps per step a model may take.
pub const MAX_SUBSTEPS: u32 = 1000;

/// What a model file gives besides its derivative: its name, defaults and settings.
pub trait ModelKind: Dynamics + Clone + std::fmt::Debug + PartialEq {
    /// The name the bindings and the configs use.
    const NAME: &'static str;
    /// The model with its default integrator and substeps.
    fn new(params: VehicleParams) -> Self;
    fn params(&self) -> &VehicleParams;
    fn set_integrator(&mut self, integrator: Integrator);
    /// `substeps` is >= 1 here; a model that takes no substeps refuses other values.
    fn set_substeps(&mut self, substeps: u32) -> Result<()>;
}

/// The registry: the enum MPPI and the Python layer hold, with its dispatch written once.
/// Enum dispatch keeps the rollout loop free of virtual calls.
macro_rules! models {
    ($($variant:ident($model:ty)),+ $(,)?) => {
        /// Any registered model, by value.
        #[derive(Clone, Debug, PartialEq)]
        pub enum BicycleModel {
            $($variant($model)),+
        }

        impl BicycleModel {
            /// The registered models' names.
            pub const NAMES: &'static [&'static str] = &[$(<$model as ModelKind>::NAME),+];

            /// A model by name, at its defaults.
            pub fn from_name(name: &str, params: VehicleParams) -> Result<Self> {
                params.validate()?;
                $(if name == <$model as ModelKind>::NAME {
                    let model = BicycleModel::$variant(<$model as ModelKind>::new(params));
                    model.check_stable(crate::DT)?;
                    return Ok(model);
                })+
                let names: Vec<String> = Self::NAMES.iter().map(|n| format!("'{n}'")).collect();
                Err(Error::config("kind", format!("must be one of {}, got '{name}'", names.join(", "))))
            }

            pub fn params(&self) -> &VehicleParams {
                match self { $(BicycleModel::$variant(m) => m.params()),+ }
            }

            pub fn name(&self) -> &'static str {
                match self { $(BicycleModel::$variant(_) => <$model as ModelKind>::NAME),+ }
            }

            pub fn with_integrator(mut self, integrator: Integrator) -> Self {
                match &mut self { $(BicycleModel::$variant(m) => m.set_integrator(integrator)),+ }
                self
            }

            /// [`Dynamics::step`] with the arithmetic given: [`Arithmetic::Exact`] is `step`
            /// itself, [`Arithmetic::Fast`] the planners' (the rollout kernels' operations).
            pub fn step_with(&self, arithmetic: Arithmetic, s: &State, u: &Control, dt: f32) -> State {
                match (self, arithmetic) {
                    $(
                        (BicycleModel::$variant(m), Arithmetic::Exact) => m.step(s, u, dt),
                        (BicycleModel::$variant(m), Arithmetic::Fast) => m.step_t_with::<f32, Fast>(m.integrator_t(), s, u, dt),
                    )+
                }
            }

            /// [`Dynamics::rollout`] with the arithmetic given.
            pub fn rollout_with(&self, arithmetic: Arithmetic, s0: &State, controls: &[Control], dt: f32, out: &mut [State]) {
                let mut s = *s0;
                for (u, o) in controls.iter().zip(out.iter_mut()) {
                    s = self.step_with(arithmetic, &s, u, dt);
                    *o = s;
                }
            }

            pub fn with_substeps(mut self, substeps: u32) -> Result<Self> {
                if !(1..=MAX_SUBSTEPS).contains(&substeps) {
                    return Err(Error::config("substeps", format!("must be in 1..={MAX_SUBSTEPS}, got {substeps}")));
                }
                match &mut self { $(BicycleModel::$variant(m) => m.set_substeps(substeps)?),+ }
                Ok(self)
            }
        }

        impl Dynamics for BicycleModel {
            #[inline]
            fn derivative(&self, s: &State, u: &Control) -> State {
                match self { $(BicycleModel::$variant(m) => m.derivative(s, u)),+ }
            }
            #[inline]
            fn constrain(&self, s: &mut State, u: &Control) {
                match self { $(BicycleModel::$variant(m) => m.constrain(s, u)),+ }
            }
            fn integrator(&self) -> Integrator {
                match self { $(BicycleModel::$variant(m) => m.integrator()),+ }
            }
            fn substeps(&self) -> u32 {
                match self { $(BicycleModel::$variant(m) => m.substeps()),+ }
            }
            // Dispatch once per step rather than once per derivative evaluation.
            #[inline]
            fn step(&self, s: &State, u: &Control, dt: f32) -> State {
                match self { $(BicycleModel::$variant(m) => m.step(s, u, dt)),+ }
            }
            #[inline(always)]
            fn step_lanes(&self, s: &mut [Lanes; 7], u: &[Lanes; 2], dt: f32) {
                match self { $(BicycleModel::$variant(m) => m.step_lanes(s, u, dt)),+ }
            }
            #[inline(always)]
            fn step_wide(&self, s: &mut [WideLanes; 7], u: &[WideLanes; 2], dt: f32) {
                match self { $(BicycleModel::$variant(m) => m.step_wide(s, u, dt)),+ }
            }
        }
    };
}

models!(Kinematic(KinematicBicycle), Dynamic(DynamicBicycle));

impl BicycleModel {
    pub fn kinematic(params: VehicleParams) -> Result<Self> {
        Self::from_name(KinematicBicycle::NAME, params)
    }

    pub fn dynamic(params: VehicleParams) -> Result<Self> {
        Self::from_name(DynamicBicycle::NAME, params)
    }
}

impl BicycleModel {
    /// Refuses parameters (and an integrator, a step) under which the model leaves the finite
    /// numbers: three seconds of full throttle, braking and steering either way, from rest and
    /// from 20 m/s, must stay finite and below 1000 m/s.
    pub fn check_stable(&self, dt: f32) -> Result<()> {
        let steps = ((3.0 / dt).ceil() as usize).clamp(1, 3000);
        for v0 in [0.0f32, 20.0] {
            for u in [[1.0f32, 1.0], [1.0, -1.0], [-1.0, 0.5], [0.3, 0.0]] {
                let mut s: State = [0.0; 7];
                s[super::VX] = v0;
                for _ in 0..steps {
                    s = self.step(&s, &u, dt);
                    if !s.iter().all(|v| v.is_finite()) || s[super::VX].abs().max(s[super::VY].abs()) > 1000.0 {
                        return Err(Error::config(
                            "vehicle params",
                            format!("the {} model diverges with these parameters at dt = {dt} s (control {u:?} from {v0} m/s)", self.name()),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}
