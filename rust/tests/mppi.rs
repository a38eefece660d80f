//! Closed-loop and property tests of the controller. The ring corridor here is a test
//! fixture: the controller under test only ever sees the costmap or the world map.

use std::sync::Arc;

use airl::camera::Camera;
use airl::costmap::{ImageCostmap, WorldMap};
use airl::dynamics::{BicycleModel, Control, Dynamics, Integrator, State, VehicleParams, ROLL, VX, VY, X, Y, YAW, YAW_RATE};
use airl::error::Error;
use airl::mppi::*;
use airl::simd::Simd;

pub(crate) const RING_RADIUS: f32 = 6.0;
pub(crate) const HALF_WIDTH: f32 = 1.0;

/// World map of a ring corridor: |r - R| / half width (0 centre, 1 border).
fn ring_map() -> WorldMap {
    let (res, size) = (0.1f32, 181usize);
    let origin = -9.0f32;
    let data = (0..size)
        .flat_map(|j| {
            (0..size).map(move |i| {
                let (x, y) = (origin + i as f32 * res, origin + j as f32 * res);
                ((x * x + y * y).sqrt() - RING_RADIUS).abs() / HALF_WIDTH
            })
        })
        .collect();
    WorldMap::new(data, size, size, [origin, origin], res).unwrap()
}

/// The ring corridor seen by the camera from `pose`: 1 where a pixel's ground point is off the
/// corridor.
fn ring_costmap(cam: &Camera, pose: &State) -> Vec<f32> {
    let (w, h) = (cam.width() as usize, cam.height() as usize);
    let pixels: Vec<[f64; 2]> = (0..h).flat_map(|r| (0..w).map(move |c| [c as f64 + 0.5, r as f64 + 0.5])).collect();
    let (s, c) = (pose[YAW] as f64).sin_cos();
    cam.ground_points(&pixels, pose[ROLL] as f64)
        .iter()
        .map(|(g, ok)| {
            if !ok {
                return 0.0;
            }
            let x = pose[X] as f64 + c * g[0] - s * g[1];
            let y = pose[Y] as f64 + s * g[0] + c * g[1];
            if ((x * x + y * y).sqrt() - RING_RADIUS as f64).abs() >= HALF_WIDTH as f64 {
                1.0
            } else {
                0.0
            }
        })
        .collect()
}

fn start_on_ring() -> State {
    [RING_RADIUS, 0.0, std::f32::consts::FRAC_PI_2, 0.0, 2.0, 0.0, 0.0]
}

/// The default terms with v_d = 4 m/s.
fn at_4_m_s(image: bool) -> Vec<Box<dyn CostTerm>> {
    let mut terms = cost::default_costs(image, !image);
    terms[0] = Box::new(SpeedCost { desired: 4.0, ..Default::default() });
    terms
}

fn small_config() -> MppiConfig {
    MppiConfig { num_samples: 512, ..Default::default() }
}

/// Drives the true (dynamic) vehicle with MPPI for `steps`; returns the worst radial error
/// and the mean speed over the second half.
fn drive_ring(mut mppi: Mppi, image_mode: bool, steps: usize) -> (f32, f32, f32) {
    let truth = BicycleModel::dynamic(VehicleParams::default()).unwrap();
    let mut s = start_on_ring();
    let mut worst: f32 = 0.0;
    let (mut speed, mut n) = (0.0, 0);
    let mut travelled = 0.0;
    for i in 0..steps {
        let u = if image_mode {
            let map = ring_costmap(mppi.camera().unwrap(), &s);
            let cam = mppi.camera().unwrap();
            let (w, h) = (cam.width() as usize, cam.height() as usize);
            mppi.command(&s, Some(ImageCostmap::new(&map, w, h).unwrap())).unwrap()
        } else {
            mppi.command(&s, None).unwrap()
        };
        let next = truth.step(&s, &u, 0.02);
        travelled += ((next[X] - s[X]).powi(2) + (next[Y] - s[Y]).powi(2)).sqrt();
        s = next;
        worst = worst.max(((s[X] * s[X] + s[Y] * s[Y]).sqrt() - RING_RADIUS).abs());
        if i >= steps / 2 {
            speed += s[VX];
            n += 1;
        }
    }
    (worst, speed / n as f32, travelled)
}

#[test]
fn world_mode_keeps_the_car_in_a_ring_corridor_at_about_the_desired_speed() {
    let mppi = Mppi::with_costs(small_config(), BicycleModel::kinematic(VehicleParams::default()).unwrap(), None, Some(Arc::new(ring_map())), at_4_m_s(false)).unwrap();
    let (worst, speed, travelled) = drive_ring(mppi, false, 500);
    assert!(worst < HALF_WIDTH, "left the corridor: {worst} m off the centre line");
    assert!((speed - 4.0).abs() < 1.0, "mean speed {speed}");
    assert!(travelled > 30.0, "only {travelled} m");
}

#[test]
fn image_mode_keeps_the_car_in_a_ring_corridor() {
    let cam = Camera::autorally(160, 128).unwrap();
    let mppi = Mppi::with_costs(small_config(), BicycleModel::kinematic(VehicleParams::default()).unwrap(), Some(cam), None, at_4_m_s(true)).unwrap();
    let (worst, speed, travelled) = drive_ring(mppi, true, 500);
    assert!(worst < HALF_WIDTH, "left the corridor: {worst} m off the centre line");
    assert!(speed > 2.5, "mean speed {speed}");
    assert!(travelled > 25.0, "only {travelled} m");
}

/// The mean distance from the ring's centre line over the second half of `steps`.
fn mean_offset_on_ring(mut mppi: Mppi, steps: usize) -> f32 {
    let truth = BicycleModel::dynamic(VehicleParams::default()).unwrap();
    let mut s = start_on_ring();
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..steps {
        let map = ring_costmap(mppi.camera().unwrap(), &s);
        let u = mppi.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
        s = truth.step(&s, &u, 0.02);
        if i >= steps / 2 {
            sum += ((s[X] * s[X] + s[Y] * s[Y]).sqrt() - RING_RADIUS).abs();
            n += 1;
        }
    }
    sum / n as f32
}

#[test]
fn clearance_keeps_the_car_nearer_the_middle() {
    let cam = Camera::autorally(160, 128).unwrap();
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let plain = Mppi::with_costs(small_config(), model.clone(), Some(cam.clone()), None, at_4_m_s(true)).unwrap();
    let mut terms = at_4_m_s(true);
    terms.push(Box::new(cost::ClearanceCost { weight: 1.0, reach: 1.0, ..Default::default() }));
    let centred = Mppi::with_costs(small_config(), model, Some(cam), None, terms).unwrap();
    let (without, with) = (mean_offset_on_ring(plain, 400), mean_offset_on_ring(centred, 400));
    assert!(with < 0.6 * without && with < 0.3, "mean offset {with} m with the clearance term, {without} m without");
}

/// The map expert's noise and arithmetic, and the planners'.
const KINDS: [(Sampler, Arithmetic); 2] = [(Sampler::BoxMuller, Arithmetic::Exact), (Sampler::Fast, Arithmetic::Fast)];

fn commands_with_threads(threads: usize, image_mode: bool, kind: (Sampler, Arithmetic)) -> Vec<Control> {
    commands_with(threads, image_mode, None, BicycleModel::dynamic(VehicleParams::default()).unwrap(), kind)
}

/// Five steps of commands, plans, sample sizes and cost sums, on a SIMD path (None: the
/// process's) with `model` and the sampler and arithmetic `kind`.
fn commands_with(threads: usize, image_mode: bool, simd: Option<airl::simd::Simd>, model: BicycleModel, kind: (Sampler, Arithmetic)) -> Vec<Control> {
    let (sampler, arithmetic) = kind;
    let config = MppiConfig { num_threads: threads, seed: 42, iterations: 2, target_ess: 300.0, delay_steps: 1, sampler, arithmetic, ..Default::default() };
    let cam = Camera::autorally(160, 128).unwrap();
    let (camera, map) = if image_mode { (Some(cam.clone()), None) } else { (None, Some(Arc::new(ring_map()))) };
    let body = Some(cost::Footprint::new(1.0, 0.6, 0.055).unwrap());
    let costs: Vec<Box<dyn CostTerm>> = if image_mode {
        vec![Box::new(SpeedCost::default()), Box::new(ImageCrashCost { footprint: body, memory: cost::CostmapMemory::new(5), outside_cost: 1.0, ..Default::default() })]
    } else {
        vec![Box::new(SpeedCost::default()), Box::new(WorldMapCost { footprint: body, track_coeff: 1.0, ..Default::default() })]
    };
    let mut mppi = Mppi::with_costs(config, model.clone(), camera, map, costs).unwrap();
    mppi.set_simd(simd).unwrap();
    let mut s = start_on_ring();
    let mut out = Vec::new();
    for _ in 0..5 {
        let costmap = ring_costmap(&cam, &s);
        let u = if image_mode {
            mppi.command(&s, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap()
        } else {
            mppi.command(&s, None).unwrap()
        };
        out.push(u);
        out.extend_from_slice(mppi.plan());
        out.push([mppi.effective_sample_size(), mppi.sample_costs().iter().sum()]);
        s = model.step(&s, &u, 0.02);
    }
    out
}

#[test]
fn same_seed_gives_bit_identical_commands_with_1_or_2_threads() {
    let bits = |v: &[Control]| v.iter().flat_map(|c| [c[0].to_bits(), c[1].to_bits()]).collect::<Vec<_>>();
    for kind in KINDS {
        for image_mode in [false, true] {
            let one = commands_with_threads(1, image_mode, kind);
            let two = commands_with_threads(2, image_mode, kind);
            assert_eq!(bits(&one), bits(&two));
            assert_eq!(bits(&one), bits(&commands_with_threads(1, image_mode, kind)));
        }
    }
    // The two samplers draw other noise, and the two arithmetics round otherwise, so other
    // commands.
    let planners = bits(&commands_with_threads(1, true, (Sampler::Fast, Arithmetic::Fast)));
    assert_ne!(bits(&commands_with_threads(1, true, (Sampler::BoxMuller, Arithmetic::Fast))), planners);
    assert_ne!(bits(&commands_with_threads(1, true, (Sampler::Fast, Arithmetic::Exact))), planners);
}

/// Every SIMD path this CPU has gives the baseline's bits: no operation is fused, so the
/// tolerance is zero. Both models (the dynamic one with RK4 and the midpoint rule), both
/// modes, the expert's and the planners' sampler and arithmetic, the footprint and the costmap memory.
#[test]
fn every_simd_path_gives_the_baseline_bits() {
    use airl::simd::Simd;
    let bits = |v: &[Control]| v.iter().flat_map(|c| [c[0].to_bits(), c[1].to_bits()]).collect::<Vec<_>>();
    assert!(airl::simd::supported().contains(&Simd::Baseline));
    for image_mode in [false, true] {
        let dynamic = BicycleModel::dynamic(VehicleParams::default()).unwrap();
        for model in [BicycleModel::kinematic(VehicleParams::default()).unwrap(), dynamic.clone().with_integrator(Integrator::Midpoint), dynamic] {
            for kind in KINDS {
                let baseline = bits(&commands_with(2, image_mode, Some(Simd::Baseline), model.clone(), kind));
                for simd in airl::simd::supported() {
                    let name = format!("{} {:?} {kind:?}", model.name(), model.integrator());
                    assert_eq!(bits(&commands_with(2, image_mode, Some(simd), model.clone(), kind)), baseline, "{simd:?}, image {image_mode}, {name}");
                }
            }
        }
    }
}

#[test]
fn an_unknown_or_unsupported_simd_path_is_refused_naming_the_supported_ones() {
    use airl::simd::Simd;
    let err = Simd::parse("sse9").unwrap_err().to_string();
    assert!(err.contains("unknown") && err.contains("baseline"), "{err}");
    assert_eq!(Simd::parse(" AVX2 ").ok(), Simd::Avx2.is_supported().then_some(Simd::Avx2));
    let (mut mppi, _) = image_mppi(small_config());
    for simd in Simd::ALL {
        assert_eq!(mppi.set_simd(Some(simd)).is_ok(), simd.is_supported(), "{simd:?}");
        if !simd.is_supported() {
            assert!(Simd::parse(simd.name()).unwrap_err().to_string().contains("not supported"));
        }
    }
    mppi.set_simd(None).unwrap();
    assert_eq!(mppi.simd(), airl::simd::active());
}

#[test]
fn reset_restores_the_initial_behaviour() {
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let mut mppi = Mppi::new(small_config(), model, None, Some(Arc::new(ring_map()))).unwrap();
    let s = start_on_ring();
    let first = mppi.command(&s, None).unwrap();
    mppi.command(&s, None).unwrap();
    mppi.reset();
    assert_eq!(mppi.command(&s, None).unwrap(), first);
}

#[test]
fn diagnostics_have_the_right_sizes_and_ranges() {
    let cam = Camera::autorally(160, 128).unwrap();
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let mut mppi = Mppi::new(small_config(), model, Some(cam.clone()), None).unwrap();
    let s = start_on_ring();
    let map = ring_costmap(&cam, &s);
    let u = mppi.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
    assert!(u.iter().all(|v| (-1.0..=1.0).contains(v)));
    assert_eq!(mppi.nominal_trajectory().len(), 60);
    assert_eq!(mppi.nominal_pixels().len(), 60);
    assert_eq!(mppi.sample_costs().len(), 512);
    let ess = mppi.effective_sample_size();
    assert!((1.0..=512.0).contains(&ess), "{ess}");
    // The image-mode nominal starts at the camera pose, not at the world pose.
    assert!(mppi.nominal_trajectory()[0][X].abs() < 0.2);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let cam = Camera::autorally(160, 128).unwrap();
    assert!(Mppi::new(MppiConfig { num_samples: 0, ..Default::default() }, model.clone(), None, None).is_err());
    assert!(Mppi::new(MppiConfig { horizon: 0, ..Default::default() }, model.clone(), None, None).is_err());
    assert!(Mppi::new(MppiConfig { dt: -0.02, ..Default::default() }, model.clone(), None, None).is_err());
    assert!(Mppi::new(MppiConfig::default(), model.clone(), Some(cam.clone()), Some(Arc::new(ring_map()))).is_err());
    let mut mppi = Mppi::new(small_config(), model, Some(cam), None).unwrap();
    let mut s = start_on_ring();
    assert!(matches!(mppi.command(&s, None), Err(Error::Usage(_))));
    let small = vec![0.0; 80 * 64];
    assert!(matches!(mppi.command(&s, Some(ImageCostmap::new(&small, 80, 64).unwrap())), Err(Error::Shape { .. })));
    s[VX] = f32::NAN;
    let full = vec![0.0; 160 * 128];
    assert!(matches!(mppi.command(&s, Some(ImageCostmap::new(&full, 160, 128).unwrap())), Err(Error::NonFinite { .. })));
}

#[test]
fn smoothing_keeps_constants_and_uses_the_executed_controls() {
    let plan = vec![[0.5, -0.2]; 10];
    let mut out = vec![[0.0; 2]; 10];
    smooth(&plan, &[[0.5, -0.2]; 2], &mut out);
    for u in &out {
        assert!((u[0] - 0.5).abs() < 1e-6 && (u[1] + 0.2).abs() < 1e-6);
    }
    smooth(&plan, &[[0.0, 0.0]; 2], &mut out);
    // First element: (-3*0 + 12*0 + 17 + 12 - 3) * 0.5 / 35.
    assert!((out[0][0] - 0.5 * 26.0 / 35.0).abs() < 1e-6);
}

fn image_mppi(config: MppiConfig) -> (Mppi, Camera) {
    let cam = Camera::autorally(160, 128).unwrap();
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    (Mppi::new(config, model, Some(cam.clone()), None).unwrap(), cam)
}

#[test]
fn target_ess_adapts_the_temperature_to_the_sample_size() {
    for target in [20.0f32, 200.0] {
        let (mut mppi, cam) = image_mppi(MppiConfig { target_ess: target, ..small_config() });
        let mut s = start_on_ring();
        s[VX] = 0.0; // from rest, where a fixed temperature collapses the weights
        let map = ring_costmap(&cam, &s);
        mppi.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
        let ess = mppi.effective_sample_size();
        assert!((ess / target - 1.0).abs() < 0.02, "target {target}, got {ess}");
        assert_ne!(mppi.temperature(), 1.0);
    }
    // 0 keeps the configured temperature.
    let (mut mppi, cam) = image_mppi(MppiConfig { temperature: 3.0, ..small_config() });
    let s = start_on_ring();
    let map = ring_costmap(&cam, &s);
    mppi.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
    assert_eq!(mppi.temperature(), 3.0);
}

#[test]
fn with_a_delay_the_plan_starts_where_the_pending_command_takes_the_car() {
    let (mut mppi, cam) = image_mppi(MppiConfig { delay_steps: 1, ..small_config() });
    let model = mppi.model().clone();
    let s = start_on_ring();
    let map = ring_costmap(&cam, &s);
    let first = mppi.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
    let second = mppi.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
    // Image mode plans from the image pose: the pending `first` moves the car from there.
    let measured = [0.0, 0.0, 0.0, s[ROLL], s[VX], s[VY], s[YAW_RATE]];
    // The prediction steps with the planner's arithmetic.
    let a = mppi.config().arithmetic;
    let want = model.step_with(a, &model.step_with(a, &measured, &first, 0.02), &second, 0.02);
    assert_eq!(mppi.nominal_trajectory()[0], want);
    assert!(want[X] > 0.03, "the delay moved the start: {want:?}");
    // Without the delay the plan starts at the image pose.
    let (mut now, _) = image_mppi(small_config());
    now.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
    let u = now.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
    assert_eq!(now.nominal_trajectory()[0], model.step(&measured, &u, 0.02));
}

#[test]
fn a_second_iteration_samples_around_the_improved_plan() {
    let s = {
        let mut s = start_on_ring();
        s[YAW] += 0.4; // heading for the outer border
        s
    };
    let mean_cost = |iterations: usize| {
        let (mut mppi, cam) = image_mppi(MppiConfig { iterations, seed: 3, ..small_config() });
        let map = ring_costmap(&cam, &s);
        mppi.command(&s, Some(ImageCostmap::new(&map, 160, 128).unwrap())).unwrap();
        let c = mppi.sample_costs();
        c.iter().sum::<f32>() / c.len() as f32
    };
    let (one, two) = (mean_cost(1), mean_cost(2));
    assert!(two < one, "mean rollout cost: {one} with one iteration, {two} with two");
}

#[test]
fn terms_of_the_wrong_mode_are_refused() {
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let cam = Camera::autorally(160, 128).unwrap();
    let image_term: Vec<Box<dyn CostTerm>> = vec![Box::new(ImageCrashCost::default())];
    let err = Mppi::with_costs(small_config(), model.clone(), None, Some(Arc::new(ring_map())), image_term).err().unwrap();
    assert!(err.to_string().contains("ImageCrashCost") && err.to_string().contains("camera"), "{err}");
    let world_term: Vec<Box<dyn CostTerm>> = vec![Box::new(WorldMapCost::default())];
    assert!(Mppi::with_costs(small_config(), model.clone(), Some(cam), None, world_term).is_err());
    let mut speed_only = Mppi::new(small_config(), model, None, None).unwrap();
    assert!(speed_only.add_cost(Box::new(WorldMapCost::default())).is_err());
    assert!(speed_only.add_cost(Box::new(SpeedCost::default())).is_ok());
}

#[test]
fn sampled_rollouts_are_the_trajectories_behind_the_sample_costs() {
    // Speed only: a rollout's cost is C_speed * sum (v_d - v_x)^2 over its states, so the
    // re-rolled trajectories must reproduce every sample cost.
    let speed = SpeedCost::default();
    for lag in [0.0, 0.15] {
        let config = MppiConfig { actuator_lag: lag, ..small_config() };
        let mut mppi = Mppi::with_costs(config, BicycleModel::kinematic(VehicleParams::default()).unwrap(), None, None, vec![Box::new(speed.clone())]).unwrap();
        assert!(mppi.sampled_rollouts(&[0]).is_err(), "no command yet");
        let state = [0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0];
        for _ in 0..3 {
            mppi.command(&state, None).unwrap();
        }
        let k = mppi.config().num_samples;
        let indices: Vec<usize> = (0..k).step_by(7).chain([k - 1]).collect();
        let rollouts = mppi.sampled_rollouts(&indices).unwrap();
        for (&i, states) in indices.iter().zip(&rollouts) {
            assert_eq!(states.len(), mppi.config().horizon);
            let cost: f32 = speed.coeff * states.iter().map(|s| (speed.desired - s[VX]).powi(2)).sum::<f32>();
            let want = mppi.sample_costs()[i];
            assert!((cost - want).abs() <= 1e-4 * want.abs().max(1.0), "lag {lag}, rollout {i}: {cost} against {want}");
        }
        assert!(mppi.sampled_rollouts(&[k]).is_err());
    }
}

#[test]
fn the_actuator_lag_slows_the_planned_response() {
    // The first command from rest (the actuators at 0): through a lag of 0.3 s the planned
    // trajectory gains speed more slowly than the same optimisation without one.
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let nominal_speed = |lag: f32| {
        let config = MppiConfig { actuator_lag: lag, iterations: 10, ..small_config() };
        let mut mppi = Mppi::with_costs(config, model.clone(), None, None, vec![Box::new(SpeedCost { desired: 8.0, ..Default::default() })]).unwrap();
        mppi.command(&[0.0; 7], None).unwrap();
        mppi.nominal_trajectory()[10][VX]
    };
    let (v_fast, v_slow) = (nominal_speed(0.0), nominal_speed(0.3));
    assert!(v_fast > 0.5, "the plan presses the throttle: {v_fast} m/s after 10 steps");
    assert!(v_slow < 0.8 * v_fast, "lagged {v_slow} m/s against {v_fast}");
    assert!(MppiConfig { actuator_lag: -0.1, ..Default::default() }.validate().is_err());
    assert!(MppiConfig { actuator_lag: f32::NAN, ..Default::default() }.validate().is_err());
}

#[cfg(target_arch = "x86_64")]
#[test]
fn the_avx2_ess_estimate_is_within_its_bound() {
    if !Simd::Avx2.is_supported() {
        return;
    }
    let mut s = 0x1234_5678u64;
    let mut worst = 0.0f64;
    for trial in 0..2000 {
        let k = 1 + trial % 300;
        let spread = [1e-3, 1.0, 30.0, 800.0][trial % 4];
        let excess: Vec<f64> = (0..k).map(|i| if i == 0 { 0.0 } else { spread * airl::rng::uniform(&mut s) }).collect();
        let lambda = 0.01 + 10.0 * airl::rng::uniform_f32(&mut s);
        // SAFETY: AVX2 and FMA were found just above.
        let got = unsafe { ess_estimate_avx2(&excess, 1.0 / lambda as f64) };
        let want = ess_at(&excess, lambda);
        worst = worst.max((got / want - 1.0).abs());
    }
    assert!(worst < 1e-12, "relative error {worst:e}");
}

/// The temperature has the bits of the bisection on libm's exp (the baseline path's, the
/// computation before the estimate) on the AVX2 path: for costs of every spread, with crashed
/// rollouts at f32::MAX, ties, and targets from 1 to K.
#[test]
fn the_target_ess_temperature_has_the_exact_bisections_bits() {
    let mut s = 99u64;
    let mut cases = 0;
    for trial in 0..400 {
        let k = [1usize, 2, 7, 64, 2048][trial % 5];
        let spread = [1e-3f32, 1.0, 50.0, 1e4][(trial / 5) % 4];
        let mut costs: Vec<f32> = (0..k).map(|_| 3.0 + spread * airl::rng::uniform_f32(&mut s)).collect();
        if trial % 3 == 0 {
            for c in costs.iter_mut().step_by(4) {
                *c = f32::MAX;
            }
        }
        if trial % 7 == 0 {
            let first = costs[0];
            costs.iter_mut().step_by(2).for_each(|c| *c = first);
        }
        let min = costs.iter().copied().fold(f32::INFINITY, f32::min);
        for target in [1.0f32, 1.5, 10.0, 100.0, 400.0, k as f32 * 0.9, k as f32] {
            let (got, want) = (temperature_for_ess(&costs, min, target, Simd::Avx2), temperature_for_ess(&costs, min, target, Simd::Baseline));
            assert_eq!(got.to_bits(), want.to_bits(), "K {k}, spread {spread}, target {target}");
            cases += 1;
        }
    }
    // A target the exact ESS of some bisection point sits within the band of: the fallback.
    let costs: Vec<f32> = (0..256).map(|i| i as f32 * 0.01).collect();
    let excess: Vec<f64> = costs.iter().map(|c| *c as f64).collect();
    let exact = ess_at(&excess, 1.0);
    for simd in Simd::ALL {
        assert_eq!(ess_for_decision(&excess, 1.0, exact, simd).to_bits(), exact.to_bits());
    }
    assert!(cases > 2000);
}

/// A controller whose only term is the image cost, on a costmap of values in [0, 1], with its
/// rollouts kept; one command from the ring's start.
fn image_cost_mppi(threads: usize, footprint: Option<cost::Footprint>) -> (Mppi, Vec<f32>, ImageCost) {
    let config = MppiConfig { num_samples: 300, num_threads: threads, seed: 3, temperature: 2.0, ..Default::default() };
    let cam = Camera::autorally(160, 128).unwrap();
    let term = ImageCost { coeff: 1.5, outside_cost: 0.7, footprint };
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let mut mppi = Mppi::with_costs(config, model, Some(cam.clone()), None, vec![Box::new(term.clone())]).unwrap();
    let costmap: Vec<f32> = (0..128 * 160).map(|i| ((i * 7919) % 97) as f32 / 96.0).collect();
    mppi.keep_rollouts(true);
    let s = [0.0, 0.0, 0.0, 0.02, 4.0, 0.1, 0.3];
    mppi.command(&s, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap();
    (mppi, costmap, term)
}

/// The image cost is linear in the costmap, and the visitation is its gradient: the weighted
/// mean rollout cost is coeff * (sum over pixels of value * visits + outside_cost * outside).
#[test]
fn the_visitation_is_the_gradient_of_the_image_cost() {
    for footprint in [None, Some(cost::Footprint::new(1.0, 0.6, 0.055).unwrap())] {
        let (mppi, costmap, term) = image_cost_mppi(1, footprint);
        let v = mppi.visitation(footprint.as_ref(), 0.0).unwrap();
        let costs = mppi.sample_costs();
        let min = costs.iter().copied().fold(f32::INFINITY, f32::min);
        let w: Vec<f64> = costs.iter().map(|c| (-(c - min) as f64 / mppi.temperature() as f64).exp()).collect();
        let norm: f64 = w.iter().sum();
        let expected: f64 = w.iter().zip(costs).map(|(w, c)| w * *c as f64).sum::<f64>() / norm;
        let linear = term.coeff as f64
            * (v.map.iter().zip(&costmap).map(|(m, c)| *m as f64 * *c as f64).sum::<f64>() + term.outside_cost as f64 * v.outside as f64);
        assert!((expected - linear).abs() < 1e-4 * expected.abs(), "{expected} vs {linear}");
        // Every step of every rollout lands somewhere: the visits sum to the horizon.
        let total: f64 = v.map.iter().map(|m| *m as f64).sum::<f64>() + v.outside as f64;
        assert!((total - 60.0).abs() < 1e-3, "{total}");
        assert_eq!(v.skipped, 0.0);
        assert!(v.map.iter().all(|m| *m >= 0.0));
    }
}

#[test]
fn the_visitation_has_the_same_bits_for_any_thread_count_and_skips_light_rollouts() {
    let bits = |v: &visitation::Visitation| v.map.iter().map(|m| m.to_bits()).chain([v.outside.to_bits(), v.skipped.to_bits()]).collect::<Vec<_>>();
    let body = Some(cost::Footprint::new(1.0, 0.6, 0.055).unwrap());
    let (one, _, _) = image_cost_mppi(1, body);
    let (two, _, _) = image_cost_mppi(2, body);
    // The mean weight: some rollouts weigh less.
    let (a, b) = (one.visitation(body.as_ref(), 1.0 / 300.0).unwrap(), two.visitation(body.as_ref(), 1.0 / 300.0).unwrap());
    assert_eq!(bits(&a), bits(&b));
    // The light rollouts' weight is reported, and the rest still sums to the horizon.
    assert!(a.skipped > 0.0 && a.skipped < 1.0, "{}", a.skipped);
    let total: f32 = a.map.iter().sum::<f32>() + a.outside;
    assert!((total - 60.0 * (1.0 - a.skipped)).abs() < 1e-2, "{total}");
    assert!(one.visitation(None, -1.0).is_err());
}

#[test]
fn the_visitation_needs_kept_rollouts_and_an_image_mode_command() {
    let (mut mppi, costmap, _) = image_cost_mppi(1, None);
    mppi.keep_rollouts(false);
    assert!(matches!(mppi.visitation(None, 0.0), Err(Error::Usage(_))));
    mppi.keep_rollouts(true);
    assert!(matches!(mppi.visitation(None, 0.0), Err(Error::Usage(_))));
    mppi.command(&[0.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0], Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap();
    assert!(mppi.visitation(None, 0.0).is_ok());
    let mut world = Mppi::new(small_config(), BicycleModel::kinematic(VehicleParams::default()).unwrap(), None, Some(Arc::new(ring_map()))).unwrap();
    world.keep_rollouts(true);
    world.command(&start_on_ring(), None).unwrap();
    assert!(matches!(world.visitation(None, 0.0), Err(Error::Usage(_))));
}

/// Keeping the rollouts changes no command.
#[test]
fn keeping_the_rollouts_changes_no_bits() {
    let (kept, _, _) = image_cost_mppi(1, None);
    let config = MppiConfig { num_samples: 300, num_threads: 1, seed: 3, temperature: 2.0, ..Default::default() };
    let cam = Camera::autorally(160, 128).unwrap();
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let mut plain = Mppi::with_costs(config, model, Some(cam), None, vec![Box::new(ImageCost { coeff: 1.5, outside_cost: 0.7, footprint: None })]).unwrap();
    let costmap: Vec<f32> = (0..128 * 160).map(|i| ((i * 7919) % 97) as f32 / 96.0).collect();
    plain.command(&[0.0, 0.0, 0.0, 0.02, 4.0, 0.1, 0.3], Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap();
    let bits = |m: &Mppi| m.plan().iter().flat_map(|u| [u[0].to_bits(), u[1].to_bits()]).collect::<Vec<_>>();
    assert_eq!(bits(&kept), bits(&plain));
}


#[test]
fn set_costs_keeps_the_plan_and_the_new_terms_take_effect() {
    let s = start_on_ring();
    let speed_at = |v: f32| -> Vec<Box<dyn CostTerm>> { vec![Box::new(SpeedCost { desired: v, ..Default::default() })] };
    let run = |swap: Option<f32>| {
        let mut mppi = Mppi::with_costs(small_config(), BicycleModel::kinematic(VehicleParams::default()).unwrap(), None, None, speed_at(4.0)).unwrap();
        let mut out = Vec::new();
        for i in 0..6 {
            if i == 3 {
                if let Some(v) = swap {
                    mppi.set_costs(speed_at(v)).unwrap();
                }
            }
            out.push(mppi.command(&s, None).unwrap());
        }
        out
    };
    let plain = run(None);
    // The same terms again: the warm start is kept, so not a bit changes.
    assert_eq!(plain, run(Some(4.0)));
    // A desired speed below the car's: less throttle from the swap on, the same before it.
    let slower = run(Some(0.5));
    assert_eq!(plain[..3], slower[..3]);
    assert!(slower[3][0] < plain[3][0] - 0.1, "throttle {} after the swap against {}", slower[3][0], plain[3][0]);
    let mut speed_only = Mppi::new(small_config(), BicycleModel::kinematic(VehicleParams::default()).unwrap(), None, None).unwrap();
    let err = speed_only.set_costs(vec![Box::new(ImageCost::default())]).err().unwrap();
    assert!(err.to_string().contains("ImageCost") && err.to_string().contains("camera"), "{err}");
}
