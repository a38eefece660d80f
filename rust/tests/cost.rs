//! The cost terms: lanes against scalar, every SIMD path, parameters.

use airl::camera::Camera;
use airl::costmap::{ImageCostmap, WorldMap};
use airl::dynamics::{Control, Lanes, State, LANES, VX, X, Y, YAW};
use airl::mppi::cost::*;

fn at(x: f32, y: f32, vx: f32) -> State {
    [x, y, 0.0, 0.0, vx, 0.0, 0.0]
}

/// Random-ish rollouts in both layouts.
#[allow(clippy::needless_range_loop)]
fn rollouts(t: usize) -> (Vec<[Lanes; 7]>, Vec<Vec<State>>) {
    let mut lanes = vec![[[0.0f32; LANES]; 7]; t];
    for (i, s) in lanes.iter_mut().enumerate() {
        for l in 0..LANES {
            let k = (i * LANES + l) as f32;
            s[X][l] = -1.0 + 0.05 * i as f32 + 0.3 * l as f32;
            s[Y][l] = (0.37 * k).sin() * 2.0;
            s[YAW][l] = (0.23 * k).cos();
            s[VX][l] = 3.0 + (0.11 * k).cos();
        }
    }
    let aos = (0..LANES).map(|l| lanes.iter().map(|s| std::array::from_fn(|c| s[c][l])).collect()).collect();
    (lanes, aos)
}

fn body() -> Footprint {
    Footprint::new(1.0, 0.6, 0.055).unwrap()
}

/// The left half of a 160 x 128 image, do-not-care.
fn left_half_mask() -> EgoMask {
    EgoMask::new(160, 128, (0..128 * 160).map(|i| i % 160 < 80).collect()).unwrap()
}

#[test]
#[allow(clippy::needless_range_loop)]
fn lane_costs_equal_scalar_costs() {
    let cam = Camera::autorally(160, 128).unwrap();
    let data: Vec<f32> = (0..128 * 160).map(|i| ((i * 7919) % 3 == 0) as u8 as f32).collect();
    let map_data: Vec<f32> = (0..100).map(|i| (i % 7) as f32 * 0.3).collect();
    let world = WorldMap::new(map_data, 10, 10, [-2.0, -3.0], 0.5).unwrap();
    let mut remembering = ImageCrashCost { outside_cost: 0.4, footprint: Some(body()), memory: CostmapMemory::new(3), ..Default::default() };
    let projection = cam.projection(0.03);
    for _ in 0..4 {
        let full = ImageCostmap::new(&data, 160, 128).unwrap();
        let context = CostContext { costmap: Some(full), projection: Some(projection), world_map: None };
        remembering.observe(&Observation { context, state: &[0.0, 0.0, 0.0, 0.0, 4.0, 0.2, 0.5], dt: 0.02 }).unwrap();
    }
    assert_eq!(remembering.memory.len(), 3);
    let sparse: Vec<f32> = (0..128 * 160).map(|i| ((i * 7919) % 61 == 0) as u8 as f32).collect();
    let mut clear_image = ClearanceCost { weight: 0.7, reach: 1.2, stride: 1, ..Default::default() };
    let context = CostContext { costmap: Some(ImageCostmap::new(&sparse, 160, 128).unwrap()), projection: Some(projection), world_map: None };
    clear_image.observe(&Observation { context, state: &[0.0; 7], dt: 0.02 }).unwrap();
    let mut clear_world = ClearanceCost { weight: 0.7, reach: 1.2, threshold: Some(1.5), stride: 1, ..Default::default() };
    let context = CostContext { costmap: None, projection: None, world_map: Some(&world) };
    clear_world.observe(&Observation { context, state: &[0.0; 7], dt: 0.02 }).unwrap();
    // Every 4th step of the 60 (and every 7th, which does not divide them).
    let (mut clear_4, mut clear_7) = (clear_image.clone(), clear_world.clone());
    (clear_4.stride, clear_7.stride) = (4, 7);
    let terms: Vec<Box<dyn CostTerm>> = vec![
        Box::new(SpeedCost { coeff: 1.8, desired: 5.0 }),
        Box::new(ImageCrashCost { outside_cost: 0.25, ..Default::default() }),
        Box::new(ImageCrashCost { outside_cost: 0.25, sticky: false, footprint: Some(body()), ..Default::default() }),
        Box::new(ImageCrashCost { outside_cost: 0.25, footprint: Some(body()), ..Default::default() }),
        Box::new(remembering),
        Box::new(ImageCrashCost { footprint: Some(body()), ego_mask: Some(left_half_mask()), ..Default::default() }),
        Box::new(WorldMapCost { track_coeff: 0.5, sticky: false, ..Default::default() }),
        Box::new(WorldMapCost { track_coeff: 0.5, footprint: Some(body()), ..Default::default() }),
        Box::new(clear_image),
        Box::new(clear_world),
        Box::new(clear_4),
        Box::new(clear_7),
        Box::new(ImageCost { coeff: 0.7, outside_cost: 0.4, footprint: None }),
        Box::new(ImageCost { coeff: 1.3, outside_cost: 2.0, footprint: Some(body()) }),
    ];
    let ctx = CostContext {
        costmap: Some(ImageCostmap::new(&data, 160, 128).unwrap()),
        projection: Some(projection),
        world_map: Some(&world),
    };
    let (lanes, aos) = rollouts(60);
    let controls = vec![[[0.0f32; LANES]; 2]; 60];
    for term in &terms {
        let got = term.rollout_cost_lanes(&ctx, &lanes, &controls);
        for l in 0..LANES {
            let want = term.rollout_cost(&ctx, &aos[l], &[[0.0; 2]; 60]);
            assert!((got[l] - want).abs() <= 1e-5 * want.abs().max(1.0), "{term:?} lane {l}: {} vs {want}", got[l]);
        }
    }
}

#[test]
fn speed_cost_is_quadratic() {
    let c = SpeedCost { coeff: 1.8, desired: 5.0 };
    let ctx = CostContext { costmap: None, projection: None, world_map: None };
    let cost = c.rollout_cost(&ctx, &[at(0.0, 0.0, 4.0), at(0.0, 0.0, 7.0)], &[[0.0; 2]; 2]);
    assert!((cost - 1.8 * (1.0 + 4.0)).abs() < 1e-5);
}

/// White (cost) left half of the image: points to the left of the car.
fn left_half() -> Vec<f32> {
    (0..128 * 160).map(|i| if i % 160 < 80 { 1.0 } else { 0.0 }).collect()
}

#[test]
fn image_crash_reads_the_projected_pixel_and_sticks() {
    let cam = Camera::autorally(160, 128).unwrap();
    let data = left_half();
    let ctx = CostContext { costmap: Some(ImageCostmap::new(&data, 160, 128).unwrap()), projection: Some(cam.projection(0.0)), world_map: None };
    let term = ImageCrashCost::default();
    let right = [at(2.0, -0.5, 5.0), at(3.0, -0.5, 5.0)];
    assert_eq!(term.rollout_cost(&ctx, &right, &[[0.0; 2]; 2]), 0.0);
    // Left, then right again: sticky crash pays on both steps.
    let left_then_right = [at(2.0, 0.5, 5.0), at(3.0, -0.5, 5.0)];
    assert!((term.rollout_cost(&ctx, &left_then_right, &[[0.0; 2]; 2]) - 1.8).abs() < 1e-6);
    // Behind the camera: outside the image, free by default.
    assert_eq!(term.rollout_cost(&ctx, &[at(-2.0, 0.5, 5.0)], &[[0.0; 2]]), 0.0);
    let strict = ImageCrashCost { outside_cost: 3.0, sticky: false, ..term.clone() };
    assert!((strict.rollout_cost(&ctx, &[at(-2.0, 0.5, 5.0), at(2.0, 0.5, 5.0), at(3.0, -0.5, 5.0)], &[[0.0; 2]; 3]) - 3.9).abs() < 1e-6);
}

#[test]
fn the_footprint_crashes_where_the_centre_does_not() {
    let cam = Camera::autorally(160, 128).unwrap();
    let data = left_half();
    let ctx = CostContext { costmap: Some(ImageCostmap::new(&data, 160, 128).unwrap()), projection: Some(cam.projection(0.0)), world_map: None };
    // The centre 0.2 m right of the cost boundary (y = 0 at the image's middle column, about).
    let near = [at(3.0, -0.2, 5.0)];
    let point = ImageCrashCost::default();
    let body = ImageCrashCost { footprint: Some(body()), ..Default::default() };
    assert_eq!(point.rollout_cost(&ctx, &near, &[[0.0; 2]]), 0.0);
    assert!((body.rollout_cost(&ctx, &near, &[[0.0; 2]]) - 0.9).abs() < 1e-6);
    // Far enough right, the whole body is clear.
    assert_eq!(body.rollout_cost(&ctx, &[at(3.0, -0.6, 5.0)], &[[0.0; 2]]), 0.0);
    // Rotated by 90 degrees the body's 1 m length lies across: it reaches the boundary from
    // 0.45 m away.
    let mut turned = at(3.0, -0.45, 5.0);
    turned[YAW] = std::f32::consts::FRAC_PI_2;
    assert!(body.rollout_cost(&ctx, &[turned], &[[0.0; 2]]) > 0.0);
    // Out of view: each unseen point pays its share of outside_cost.
    let strict = ImageCrashCost { outside_cost: 0.8, ..body.clone() };
    assert!((strict.rollout_cost(&ctx, &[at(-3.0, 0.0, 5.0)], &[[0.0; 2]]) - 0.8).abs() < 1e-6);
    let partly = strict.rollout_cost(&ctx, &[at(1.0, -1.2, 5.0)], &[[0.0; 2]]);
    assert!(partly > 0.0 && partly < 0.8, "{partly}");
}

#[test]
fn world_footprint_checks_the_outline() {
    // value = |y|: the border (1) lies 1 m to either side of the x axis.
    let (rows, cols, res) = (41, 41, 0.1f32);
    let data = (0..rows).flat_map(|j| (0..cols).map(move |_| (j as f32 * res - 2.0).abs())).collect();
    let world = WorldMap::new(data, rows, cols, [-2.0, -2.0], res).unwrap();
    let ctx = CostContext { costmap: None, projection: None, world_map: Some(&world) };
    let s = [at(0.0, 0.8, 1.0)];
    assert_eq!(WorldMapCost::default().rollout_cost(&ctx, &s, &[[0.0; 2]]), 0.0);
    let body = WorldMapCost { footprint: Some(body()), ..Default::default() };
    assert!((body.rollout_cost(&ctx, &s, &[[0.0; 2]]) - 0.9).abs() < 1e-6);
    assert_eq!(body.rollout_cost(&ctx, &[at(0.0, 0.6, 1.0)], &[[0.0; 2]]), 0.0);
}

#[test]
fn memory_prices_points_the_camera_no_longer_sees() {
    let cam = Camera::autorally(160, 128).unwrap();
    let projection = cam.projection(0.0);
    let pixels: Vec<[f64; 2]> = (0..128).flat_map(|r| (0..160).map(move |c| [c as f64 + 0.5, r as f64 + 0.5])).collect();
    let ground = cam.ground_points(&pixels, 0.0);
    // A cost stripe on the ground 2.0-2.5 m ahead of the start, seen after driving `d` m.
    let stripe = |d: f64| -> Vec<f32> { ground.iter().map(|(g, ok)| (*ok && (2.0..2.5).contains(&(g[0] + d))) as u8 as f32).collect() };
    fn observe<'a>(term: &mut ImageCrashCost, data: &'a [f32], projection: airl::camera::Projection) -> CostContext<'a> {
        let moving = [0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0];
        let context = CostContext { costmap: Some(ImageCostmap::new(data, 160, 128).unwrap()), projection: Some(projection), world_map: None };
        term.observe(&Observation { context, state: &moving, dt: 0.02 }).unwrap();
        context
    }
    let mut long = ImageCrashCost { memory: CostmapMemory::new(20), ..Default::default() };
    let mut short = ImageCrashCost { memory: CostmapMemory::new(3), ..Default::default() };
    let none = ImageCrashCost::default();
    // 0.1 m per step at 5 m/s: after 18 steps the stripe lies 0.2-0.7 m ahead, in the blind zone.
    let frames: Vec<Vec<f32>> = (0..=18).map(|k| stripe(0.1 * k as f64)).collect();
    let mut ctx = None;
    for f in &frames {
        observe(&mut short, f, projection);
        ctx = Some(observe(&mut long, f, projection));
    }
    let ctx = ctx.unwrap();
    assert_eq!(long.memory.len(), 18);
    assert_eq!(short.memory.len(), 3);
    let ahead = [at(0.3, 0.0, 5.0)];
    assert!(projection.ground_pixel(0.3, 0.0).is_none());
    assert!((long.rollout_cost(&ctx, &ahead, &[[0.0; 2]]) - 0.9).abs() < 1e-6);
    assert_eq!(none.rollout_cost(&ctx, &ahead, &[[0.0; 2]]), 0.0);
    // The last three costmaps see the ground from 0.72 m ahead of their own poses, at best
    // 0.42 m ahead of this one: too short a memory for the point.
    assert_eq!(short.rollout_cost(&ctx, &ahead, &[[0.0; 2]]), 0.0);
    // A free point just behind the stripe stays free.
    assert_eq!(long.rollout_cost(&ctx, &[at(0.1, 0.0, 5.0)], &[[0.0; 2]]), 0.0);
    long.reset();
    assert_eq!(long.memory.len(), 0);
}

#[test]
fn bad_footprints_and_memories_are_errors() {
    assert!(Footprint::new(0.0, 0.6, 0.0).is_err());
    assert!(Footprint::new(1.0, f32::NAN, 0.0).is_err());
    assert!(Footprint::new(1.0, 0.6, f32::INFINITY).is_err());
    assert!(ImageCrashCost { memory: CostmapMemory::new(51), ..Default::default() }.validate().is_err());
}

/// A term that only has the scalar path: the default lane path must hand it the controls.
#[derive(Debug)]
struct Effort;

impl CostTerm for Effort {
    fn name(&self) -> &'static str {
        "Effort"
    }
    fn rollout_cost(&self, _: &CostContext<'_>, _: &[State], controls: &[Control]) -> f32 {
        controls.iter().map(|u| u[0] * u[0] + u[1] * u[1]).sum()
    }
}

#[test]
fn the_default_lane_path_reads_the_controls() {
    let ctx = CostContext { costmap: None, projection: None, world_map: None };
    let (lanes, _) = rollouts(5);
    let controls: Vec<[Lanes; 2]> = (0..5).map(|t| [std::array::from_fn(|l| 0.1 * l as f32), [0.2 * t as f32; LANES]]).collect();
    let got = Effort.rollout_cost_lanes(&ctx, &lanes, &controls);
    for (l, g) in got.iter().enumerate() {
        let want: f32 = (0..5).map(|t| (0.1 * l as f32).powi(2) + (0.2 * t as f32).powi(2)).sum();
        assert!((g - want).abs() < 1e-5, "lane {l}: {g} vs {want}");
    }
}

#[test]
fn the_outline_is_the_rotated_body() {
    let f = body();
    let yaw = 0.7f32;
    let (s, c) = airl::math::sin_cos(yaw);
    let pts = f.outline([1.0f32, 2.0], [c, s], [-s, c]);
    // Every point lies on the rectangle's boundary in the body frame, centred 0.055 m ahead.
    for p in pts {
        let (dx, dy) = (p[0] - 1.0, p[1] - 2.0);
        let (bx, by) = (c * dx + s * dy - 0.055, -s * dx + c * dy);
        assert!((bx.abs() - 0.5).abs() < 1e-5 || (by.abs() - 0.3).abs() < 1e-5, "{bx} {by}");
        assert!(bx.abs() <= 0.5 + 1e-5 && by.abs() <= 0.3 + 1e-5);
    }
}


#[test]
fn the_ego_mask_frees_its_pixels_and_must_match_the_costmap() {
    let cam = Camera::autorally(160, 128).unwrap();
    let ones = vec![1.0f32; 128 * 160];
    let projection = cam.projection(0.0);
    let ctx = CostContext { costmap: Some(ImageCostmap::new(&ones, 160, 128).unwrap()), projection: Some(projection), world_map: None };
    let states: Vec<State> = (0..30).map(|t| at(1.0 + 0.1 * t as f32, 0.0, 5.0)).collect();
    let plain = ImageCrashCost::default();
    let everything = ImageCrashCost { ego_mask: Some(EgoMask::new(160, 128, vec![true; 128 * 160]).unwrap()), ..Default::default() };
    assert!(plain.rollout_cost(&ctx, &states, &[[0.0; 2]; 30]) > 0.0, "all cost: a crash");
    assert_eq!(everything.rollout_cost(&ctx, &states, &[[0.0; 2]; 30]), 0.0, "all masked: free");
    let mut wrong = ImageCrashCost { ego_mask: Some(EgoMask::new(80, 64, vec![true; 80 * 64]).unwrap()), ..Default::default() };
    assert!(wrong.observe(&Observation { context: ctx, state: &at(0.0, 0.0, 5.0), dt: 0.02 }).is_err());
    assert!(EgoMask::new(160, 128, vec![true; 10]).is_err());
    assert!(EgoMask::new(0, 128, vec![]).is_err());
}

#[test]
fn clearance_prices_nearness_to_seen_cost_in_metres() {
    let cam = Camera::autorally(160, 128).unwrap();
    let data = left_half();
    let context = CostContext { costmap: Some(ImageCostmap::new(&data, 160, 128).unwrap()), projection: Some(cam.projection(0.0)), world_map: None };
    let mut term = ClearanceCost { weight: 2.0, reach: 1.0, stride: 1, ..Default::default() };
    // Before any costmap was seen there is nothing to be near.
    assert_eq!(term.rollout_cost(&context, &[at(3.0, 0.0, 5.0)], &[[0.0; 2]]), 0.0);
    term.observe(&Observation { context, state: &[0.0; 7], dt: 0.02 }).unwrap();
    let cost = |y: f32| term.rollout_cost(&context, &[at(3.0, y, 5.0)], &[[0.0; 2]]);
    // The left half of the image is the ground left of the car's axis (y > 0).
    assert_eq!(cost(0.5), 2.0);
    assert!(cost(-0.2) > cost(-0.5) && cost(-0.5) > cost(-0.8), "{} {} {}", cost(-0.2), cost(-0.5), cost(-0.8));
    assert!((cost(-0.5) - 2.0 * 0.5f32.powi(2)).abs() < 0.2, "0.5 m off: {}", cost(-0.5));
    assert_eq!(cost(-1.2), 0.0);
    // Summed over the steps, and 0 off the grid.
    assert_eq!(term.rollout_cost(&context, &[at(3.0, 0.5, 5.0), at(3.0, 0.5, 5.0), at(50.0, 0.0, 5.0)], &[[0.0; 2]; 3]), 4.0);
    // With stride 2 only steps 1, 3, ... are read, each counted twice.
    let strided = ClearanceCost { stride: 2, ..term.clone() };
    let (near, far) = (at(3.0, 0.5, 5.0), at(3.0, -1.5, 5.0));
    assert_eq!(strided.rollout_cost(&context, &[far, near, far, near, far], &[[0.0; 2]; 5]), 8.0);
    assert_eq!(strided.rollout_cost(&context, &[near, far, near, far, near], &[[0.0; 2]; 5]), 0.0);
    term.reset();
    assert_eq!(term.rollout_cost(&context, &[at(3.0, 0.5, 5.0)], &[[0.0; 2]]), 0.0);
}

#[test]
fn bad_clearances_are_errors() {
    for bad in [
        ClearanceCost { weight: -1.0, ..Default::default() },
        ClearanceCost { reach: 0.0, ..Default::default() },
        ClearanceCost { resolution: f32::NAN, ..Default::default() },
        ClearanceCost { extent: 1e6, ..Default::default() },
        ClearanceCost { threshold: Some(f32::INFINITY), ..Default::default() },
        ClearanceCost { stride: 0, ..Default::default() },
        ClearanceCost { stride: airl::mppi::cost::MAX_STRIDE + 1, ..Default::default() },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
    assert!(ClearanceCost::default().validate().is_ok());
}

/// The squared distance to the nearest cost cell, by looking at every cell.
fn brute_squared_distance(cells: &[bool], w: usize, h: usize) -> Vec<f32> {
    (0..w * h)
        .map(|k| {
            let (i, j) = ((k % w) as f32, (k / w) as f32);
            cells.iter().enumerate().filter(|(_, c)| **c).map(|(m, _)| {
                let (a, b) = ((m % w) as f32 - i, (m / w) as f32 - j);
                a * a + b * b
            }).fold(f32::INFINITY, f32::min)
        })
        .collect()
}

#[test]
fn the_clearance_transform_is_exact_within_reach() {
    let mut rng = 12345u64;
    for (w, h) in [(1, 1), (7, 3), (13, 17), (40, 9), (3, 40)] {
        for density in [1u64, 5, 30] {
            for reach in [1, 4, 10, MAX_REACH_CELLS] {
                let cells: Vec<bool> = (0..w * h).map(|_| {
                    rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    (rng >> 33) % 100 < density
                }).collect();
                let got = squared_distance_within(|i, j| cells[j * w + i], w, h, reach);
                let (limit, cap) = ((reach * reach) as f32, ((reach + 1) * (reach + 1)) as f32);
                for (k, (got, want)) in got.iter().map(|d| *d as f32).zip(brute_squared_distance(&cells, w, h)).enumerate() {
                    if want <= limit {
                        assert_eq!(got, want, "{w}x{h}, density {density}, reach {reach}, cell {k}");
                    } else {
                        assert!(got > limit && got <= cap, "{w}x{h}, density {density}, reach {reach}, cell {k}: {got} for {want}");
                    }
                }
            }
        }
    }
}

#[test]
fn world_clearance_falls_from_the_border_to_the_middle() {
    // A world map of a 4 m wide strip along x: |y| over 1.5, so the border (1) is 1.5 m off the axis.
    let (rows, cols, res) = (81, 201, 0.05f32);
    let data = (0..rows).flat_map(|j| (0..cols).map(move |_| (j as f32 * res - 2.0).abs() / 1.5)).collect();
    let map = WorldMap::new(data, rows, cols, [-5.0, -2.0], res).unwrap();
    let mut term = ClearanceCost { weight: 1.0, reach: 1.0, stride: 1, ..Default::default() };
    let context = CostContext { costmap: None, projection: None, world_map: Some(&map) };
    term.observe(&Observation { context, state: &[0.0; 7], dt: 0.02 }).unwrap();
    let at = |y: f32| term.rollout_cost(&context, &[at(0.0, y, 5.0)], &[[0.0; 2]]);
    assert_eq!(at(0.0), 0.0);
    assert!(at(0.6) > 0.0 && at(0.6) < at(1.0) && at(1.0) < at(1.4), "{} {} {}", at(0.6), at(1.0), at(1.4));
    assert!((at(1.0) - 0.25).abs() < 0.03, "0.5 m from the border: {}", at(1.0));
    assert_eq!(at(-1.0), at(1.0));
    assert_eq!(at(1.6), 1.0);
    // A reach of more than 256 of the map's cells is refused when the map is seen.
    let mut wide = ClearanceCost { reach: 20.0, ..Default::default() };
    assert!(wide.observe(&Observation { context, state: &[0.0; 7], dt: 0.02 }).is_err());
}

#[test]
fn image_cost_reads_the_value_under_the_car_and_outside_cost_out_of_view() {
    let cam = Camera::autorally(160, 128).unwrap();
    let data: Vec<f32> = (0..128 * 160).map(|i| if i % 160 < 80 { 0.8 } else { 0.2 }).collect();
    let ctx = CostContext { costmap: Some(ImageCostmap::new(&data, 160, 128).unwrap()), projection: Some(cam.projection(0.0)), world_map: None };
    let term = ImageCost { coeff: 2.0, outside_cost: 5.0, footprint: None };
    // Left (0.8), right (0.2), behind the camera (5.0): summed, times coeff.
    let states = [at(2.0, 0.5, 5.0), at(3.0, -0.5, 5.0), at(-2.0, 0.0, 5.0)];
    let cost = term.rollout_cost(&ctx, &states, &[[0.0; 2]; 3]);
    assert!((cost - 2.0 * (0.8 + 0.2 + 5.0)).abs() < 1e-5, "{cost}");
    // The outline's mean: well right of the boundary every point reads 0.2.
    let body_term = ImageCost { footprint: Some(body()), ..term.clone() };
    let cost = body_term.rollout_cost(&ctx, &[at(3.0, -0.8, 5.0)], &[[0.0; 2]]);
    assert!((cost - 2.0 * 0.2).abs() < 1e-5, "{cost}");
    // Straddling the boundary it is between the two values.
    let cost = body_term.rollout_cost(&ctx, &[at(3.0, -0.1, 5.0)], &[[0.0; 2]]);
    assert!(cost > 2.0 * 0.2 + 1e-3 && cost < 2.0 * 0.8 - 1e-3, "{cost}");
    assert!(ImageCost { coeff: -1.0, ..term.clone() }.validate().is_err());
    assert!(ImageCost { outside_cost: f32::NAN, ..term }.validate().is_err());
}
