//! The pieces of one MPPI rollout, each measured alone over the T = 60 horizon: the noise and
//! the image-space crash cost on one group of LANES rollouts, the models on two groups side
//! by side as MPPI steps them. Throughput is in sample-steps, comparable with the whole
//! `command` in benches/mppi.rs. These calls run the baseline path (they are not dispatched).

use airl::camera::Camera;
use airl::costmap::ImageCostmap;
use airl::dynamics::{BicycleModel, Dynamics, Lanes, VehicleParams, LANES, VX};
use airl::simd::{WideLanes, WIDE};
use airl::mppi::{ClearanceCost, CostContext, CostTerm, Footprint, ImageCrashCost, NoiseSampler, Observation, Sampler};
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const T: usize = 60;

fn bench_pieces(c: &mut Criterion) {
    let mut group = c.benchmark_group("rollout_pieces");
    group.throughput(Throughput::Elements((T * LANES) as u64));

    // The planners' noise (`noise_fill`, the name of every earlier record) and the expert's.
    let mut noise = vec![[[0.0f32; LANES]; 2]; T];
    for (name, kind) in [("noise_fill", Sampler::Fast), ("noise_fill_box_muller", Sampler::BoxMuller)] {
        let sampler = NoiseSampler::with_kind(0, [0.35, 0.3], kind);
        group.bench_function(name, |b| b.iter(|| sampler.fill_lanes(1, 0, black_box(8), &mut noise)));
    }

    let controls: Vec<[Lanes; 2]> = (0..T).map(|t| [[0.5; LANES], [((t as f32) * 0.1).sin(); LANES]]).collect();
    // The models as MPPI steps them: two groups side by side (`step_wide`), on this crate's
    // baseline path (these calls are not dispatched).
    group.throughput(Throughput::Elements((T * WIDE) as u64));
    let wide: Vec<[WideLanes; 2]> = (0..T).map(|t| [[0.5; WIDE], [((t as f32) * 0.1).sin(); WIDE]]).collect();
    for (name, model) in [
        ("kinematic_step", BicycleModel::kinematic(VehicleParams::default()).unwrap()),
        ("dynamic_step", BicycleModel::dynamic(VehicleParams::default()).unwrap()),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut s = [[0.0f32; WIDE]; 7];
                s[VX] = [5.0; WIDE];
                for u in &wide {
                    model.step_wide(&mut s, u, 0.02);
                }
                black_box(s)
            })
        });
    }
    group.throughput(Throughput::Elements((T * LANES) as u64));

    let cam = Camera::autorally(160, 128).unwrap();
    // A free costmap: the rollout never crashes, so every step is priced (a crashed rollout
    // stops being priced, which would flatter the term).
    let data = vec![0.0f32; 128 * 160];
    let ctx = CostContext { costmap: Some(ImageCostmap::new(&data, 160, 128).unwrap()), projection: Some(cam.projection(0.0)), world_map: None };
    let term = ImageCrashCost::default();
    let body = ImageCrashCost { footprint: Some(Footprint::new(1.0, 0.6, 0.055).unwrap()), ..Default::default() };
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let mut s = [[0.0f32; LANES]; 7];
    s[VX] = [5.0; LANES];
    let states: Vec<[Lanes; 7]> = controls
        .iter()
        .map(|u| {
            model.step_lanes(&mut s, u, 0.02);
            s
        })
        .collect();
    group.bench_function("image_crash_cost", |b| b.iter(|| black_box(term.rollout_cost_lanes(&ctx, black_box(&states), &controls))));
    group.bench_function("image_crash_cost_footprint", |b| b.iter(|| black_box(body.rollout_cost_lanes(&ctx, black_box(&states), &controls))));

    // The clearance term: its grid, once per command, on a 2 m corridor's costmap (cost more
    // than 1 m to either side), then its price of 8 rollouts.
    let corridor: Vec<f32> = {
        let pixels: Vec<[f64; 2]> = (0..128).flat_map(|r| (0..160).map(move |c| [c as f64 + 0.5, r as f64 + 0.5])).collect();
        cam.ground_points(&pixels, 0.0).iter().map(|(g, ok)| if *ok && g[1].abs() > 1.0 { 1.0 } else { 0.0 }).collect()
    };
    let seen = CostContext { costmap: Some(ImageCostmap::new(&corridor, 160, 128).unwrap()), ..ctx };
    let mut clearance = ClearanceCost::default();
    let state = [0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0];
    group.bench_function("clearance_observe", |b| {
        b.iter(|| clearance.observe(black_box(&Observation { context: seen, state: &state, dt: 0.02 })).unwrap())
    });
    group.bench_function("clearance_cost", |b| b.iter(|| black_box(clearance.rollout_cost_lanes(&seen, black_box(&states), &controls))));

    group.bench_function("camera_project_point", |b| b.iter(|| black_box(cam.project(black_box(&[[3.0, 0.5, 0.0]]), 0.0))));
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_secs(1));
    targets = bench_pieces
}
criterion_main!(benches);
