//! The models' tests: accuracy, lanes against scalar, parameters.

use airl::dynamics::*;

use airl::error::Error;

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
        let euler2 = dynm.clone().with_integrator(Integrator::SemiImplicitEuler).with_substeps(2).unwrap();
        let e = horizon_error(euler2, s0, &weaving_controls());
        assert!(e > 0.01 && e < 0.06, "dynamic semi-implicit Euler error {e} m");
        // The midpoint rule, as many evaluations as Euler's two substeps: a third of its error,
        // under a third of a costmap pixel 6 m ahead (6 cm).
        let mid = horizon_error(dynm.with_integrator(Integrator::Midpoint), s0, &weaving_controls());
        assert!(mid < 0.02 && mid < e / 2.0, "dynamic midpoint error {mid} m against Euler's {e} m");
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

    /// One model's lanes against its scalar steps. Each call site builds its model from a
    /// literal, in a function of its own, so the compiler knows the integrator and compiles
    /// one integrator's arithmetic there (through `BicycleModel`, every model and integrator
    /// would be inlined into one function, which LLVM takes minutes over on one core).
    fn lanes_equal_scalar(m: &impl Dynamics, name: &str) {
        let (mut lanes, u) = lane_inputs();
        let before = lanes;
        m.step_lanes(&mut lanes, &u, 0.02);
        for l in 0..LANES {
            let s: State = std::array::from_fn(|i| before[i][l]);
            let n = m.step(&s, &[u[0][l], u[1][l]], 0.02);
            for i in 0..7 {
                assert_eq!(n[i].to_bits(), lanes[i][l].to_bits(), "{name} lane {l} component {i}");
            }
        }
    }

    macro_rules! lane_tests {
        ($($test:ident: $model:expr;)+) => {$(
            #[test]
            fn $test() {
                lanes_equal_scalar(&$model, stringify!($test));
            }
        )+};
    }

    lane_tests! {
        kinematic_euler_lanes_equal_scalar_steps_bit_for_bit: KinematicBicycle { params: VehicleParams::default(), integrator: Integrator::SemiImplicitEuler };
        kinematic_rk4_lanes_equal_scalar_steps_bit_for_bit: KinematicBicycle { params: VehicleParams::default(), integrator: Integrator::Rk4 };
        dynamic_rk4_lanes_equal_scalar_steps_bit_for_bit: DynamicBicycle { params: VehicleParams::default(), integrator: Integrator::Rk4, substeps: 1 };
        dynamic_euler_2_lanes_equal_scalar_steps_bit_for_bit: DynamicBicycle { params: VehicleParams::default(), integrator: Integrator::SemiImplicitEuler, substeps: 2 };
        dynamic_midpoint_lanes_equal_scalar_steps_bit_for_bit: DynamicBicycle { params: VehicleParams::default(), integrator: Integrator::Midpoint, substeps: 1 };
    }

    #[test]
    fn invalid_params_are_rejected() {
        let bad = VehicleParams { mass: -1.0, ..Default::default() };
        assert!(matches!(BicycleModel::kinematic(bad), Err(Error::Config { .. })));
        let bad = VehicleParams { max_steer: f32::NAN, ..Default::default() };
        assert!(BicycleModel::dynamic(bad).is_err());
        assert!(BicycleModel::dynamic(VehicleParams::default()).unwrap().with_substeps(0).is_err());
    }

#[test]
fn the_registry_names_every_model_and_builds_it_by_name() {
    assert_eq!(BicycleModel::NAMES, &["kinematic", "dynamic"]);
    for &name in BicycleModel::NAMES {
        let m = BicycleModel::from_name(name, VehicleParams::default()).unwrap();
        assert_eq!(m.name(), name);
    }
    assert_eq!(BicycleModel::dynamic(VehicleParams::default()).unwrap().integrator(), Integrator::Rk4);
    let e = BicycleModel::from_name("unicycle", VehicleParams::default()).unwrap_err().to_string();
    assert!(e.contains("'kinematic', 'dynamic'") && e.contains("unicycle"), "{e}");
}

/// Eight states and controls that span the models' range: speeds from rest to 4.9 m/s,
/// headings over two turns, full brake to full throttle, full lock both ways.
fn lane_inputs() -> ([Lanes; 7], [Lanes; 2]) {
    let mut lanes = [[0.0f32; LANES]; 7];
    let mut u = [[0.0f32; LANES]; 2];
    for l in 0..LANES {
        lanes[VX][l] = 0.7 * l as f32;
        lanes[YAW][l] = -3.0 + l as f32;
        lanes[YAW_RATE][l] = 0.1 * l as f32;
        u[0][l] = -1.0 + 0.3 * l as f32;
        u[1][l] = 1.0 - 0.27 * l as f32;
    }
    (lanes, u)
}

/// The planners' arithmetic (`Arithmetic::Fast`), lane by lane against one state at a time,
/// and within a bound of the simulator's (`Exact`) over the MPPI horizon.
mod arithmetic {
    use airl::dynamics::*;

    fn start() -> State {
        [0.3, -0.2, 0.4, 0.0, 5.0, 0.0, 0.0]
    }

    fn weaving(t: usize) -> Control {
        [0.6, (t as f32 * 0.15).sin()]
    }

    /// Fast lanes equal fast scalar steps bit for bit, and Exact lanes the model's own step.
    fn lanes_equal_scalar(lanes_step: impl Fn(Arithmetic, &mut [Lanes; 7], &[Lanes; 2]), model: &BicycleModel, name: &str) {
        for arithmetic in [Arithmetic::Exact, Arithmetic::Fast] {
            let (mut lanes, u) = super::lane_inputs();
            let before = lanes;
            lanes_step(arithmetic, &mut lanes, &u);
            for l in 0..LANES {
                let s: State = std::array::from_fn(|i| before[i][l]);
                let n = model.step_with(arithmetic, &s, &[u[0][l], u[1][l]], 0.02);
                if arithmetic == Arithmetic::Exact {
                    assert_eq!(n, model.step(&s, &[u[0][l], u[1][l]], 0.02), "{name}: Exact is the model's step");
                }
                for i in 0..7 {
                    assert_eq!(n[i].to_bits(), lanes[i][l].to_bits(), "{name} {arithmetic:?} lane {l} component {i}");
                }
            }
        }
    }

    /// The largest difference of position (m) and heading (rad) between the two arithmetics
    /// over 60 steps of weaving controls.
    fn horizon_difference(model: &BicycleModel) -> (f32, f32) {
        let (mut a, mut b) = (start(), start());
        let (mut dp, mut dyaw): (f32, f32) = (0.0, 0.0);
        for t in 0..60 {
            a = model.step_with(Arithmetic::Exact, &a, &weaving(t), 0.02);
            b = model.step_with(Arithmetic::Fast, &b, &weaving(t), 0.02);
            dp = dp.max(((a[X] - b[X]).powi(2) + (a[Y] - b[Y]).powi(2)).sqrt());
            dyaw = dyaw.max((a[YAW] - b[YAW]).abs());
        }
        (dp, dyaw)
    }

    macro_rules! arithmetic_tests {
        ($($test:ident: $model:expr, $variant:ident;)+) => {$(
            #[test]
            fn $test() {
                let m = $model;
                let model = BicycleModel::$variant(m.clone());
                lanes_equal_scalar(|a, s, u| m.step_lanes_with(a, s, u, 0.02), &model, stringify!($test));
                // A few f32 roundings a step: far below a millimetre over the 6 m horizon.
                let (dp, dyaw) = horizon_difference(&model);
                assert!(dp < 1e-4 && dyaw < 1e-5, "{}: fast against exact, {dp} m and {dyaw} rad", stringify!($test));
            }
        )+};
    }

    arithmetic_tests! {
        kinematic_euler_fast_arithmetic: KinematicBicycle { params: VehicleParams::default(), integrator: Integrator::SemiImplicitEuler }, Kinematic;
        kinematic_rk4_fast_arithmetic: KinematicBicycle { params: VehicleParams::default(), integrator: Integrator::Rk4 }, Kinematic;
        dynamic_rk4_fast_arithmetic: DynamicBicycle { params: VehicleParams::default(), integrator: Integrator::Rk4, substeps: 1 }, Dynamic;
        dynamic_midpoint_fast_arithmetic: DynamicBicycle { params: VehicleParams::default(), integrator: Integrator::Midpoint, substeps: 1 }, Dynamic;
    }

    #[test]
    fn fast_and_exact_differ_and_a_wide_steering_range_keeps_the_reduction() {
        let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
        let (dp, _) = horizon_difference(&model);
        assert!(dp > 0.0, "the fast arithmetic is other operations");
        // max_steer beyond pi/4 takes the reduced sine and cosine: still within the bound.
        let wide = BicycleModel::kinematic(VehicleParams { max_steer: 1.2, ..Default::default() }).unwrap();
        let (dp, dyaw) = horizon_difference(&wide);
        assert!(dp < 1e-4 && dyaw < 1e-5, "max_steer 1.2: {dp} m, {dyaw} rad");
    }
}
