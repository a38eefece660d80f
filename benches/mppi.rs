//! One MPPI control step, the real path: K = 2048 samples, T = 60 steps, on a costmap of a
//! 2 m corridor seen through the AutoRally camera. The figure to compare with the target is
//! the time per `command` (1.5 ms in image mode on 2 cores) and ns per sample-step.

use std::sync::Arc;

use airl::dynamics::{Lanes, LANES, VX, X, Y};
use airl::mppi::cost::{ClearanceCost, CostContext, CostTerm, Footprint, ImageCost, ImageCrashCost, Observation, SpeedCost};
use airl::mppi::{Arithmetic, Sampler};
use airl::{BicycleModel, Camera, ImageCostmap, Mppi, MppiConfig, VehicleParams, WorldMap};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

/// 1 where a pixel's ground point lies more than 1 m to either side of the car's path.
fn corridor_costmap(cam: &Camera) -> Vec<f32> {
    let (w, h) = (cam.width() as usize, cam.height() as usize);
    let pixels: Vec<[f64; 2]> = (0..h).flat_map(|r| (0..w).map(move |c| [c as f64 + 0.5, r as f64 + 0.5])).collect();
    cam.ground_points(&pixels, 0.0).iter().map(|(g, ok)| if *ok && g[1].abs() > 1.0 { 1.0 } else { 0.0 }).collect()
}

fn corridor_map() -> WorldMap {
    let (rows, cols, res) = (41, 401, 0.1f32);
    let data = (0..rows).flat_map(|j| (0..cols).map(move |_| (j as f32 * res - 2.0).abs())).collect();
    WorldMap::new(data, rows, cols, [-5.0, -2.0], res).unwrap()
}

fn bench_command(c: &mut Criterion) {
    let cam = Camera::autorally(160, 128).unwrap();
    let costmap = corridor_costmap(&cam);
    let state = [0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0];
    let config = MppiConfig::default();
    let mut group = c.benchmark_group("mppi_command");
    group.throughput(Throughput::Elements((config.num_samples * config.horizon) as u64));
    for (name, model) in [
        ("kinematic", BicycleModel::kinematic(VehicleParams::default()).unwrap()),
        ("dynamic", BicycleModel::dynamic(VehicleParams::default()).unwrap()),
    ] {
        let mut mppi = Mppi::new(config.clone(), model.clone(), Some(cam.clone()), None).unwrap();
        group.bench_function(BenchmarkId::new("image_K2048_T60", name), |b| {
            b.iter(|| mppi.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
        });
        let mut mppi = Mppi::new(config.clone(), model, None, Some(Arc::new(corridor_map()))).unwrap();
        group.bench_function(BenchmarkId::new("world_K2048_T60", name), |b| b.iter(|| mppi.command(&state, None).unwrap()));
    }
    // The noise the map expert draws (the default before the sampler was a setting), beside
    // the planners' default above: the sampler's share of a command.
    let expert_noise = MppiConfig { sampler: Sampler::BoxMuller, ..config.clone() };
    let mut mppi = Mppi::new(expert_noise, BicycleModel::kinematic(VehicleParams::default()).unwrap(), Some(cam.clone()), None).unwrap();
    group.bench_function(BenchmarkId::new("image_K2048_T60_box_muller", "kinematic"), |b| {
        b.iter(|| mppi.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
    });
    // The simulator's arithmetic (the map expert's), beside the planners' default above: what
    // the fast arithmetic saves, for either model.
    let exact = MppiConfig { arithmetic: Arithmetic::Exact, ..config.clone() };
    for (name, model) in [
        ("kinematic", BicycleModel::kinematic(VehicleParams::default()).unwrap()),
        ("dynamic", BicycleModel::dynamic(VehicleParams::default()).unwrap()),
    ] {
        let mut mppi = Mppi::new(exact.clone(), model, Some(cam.clone()), None).unwrap();
        group.bench_function(BenchmarkId::new("image_K2048_T60_exact", name), |b| {
            b.iter(|| mppi.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
        });
    }
    // The image-space methods' crash term: the simulator's 1.0 x 0.6 m body (8 outline points).
    let body = Footprint::new(1.0, 0.6, 0.055).unwrap();
    let costs: Vec<Box<dyn CostTerm>> = vec![Box::new(SpeedCost::default()), Box::new(ImageCrashCost { footprint: Some(body), ..Default::default() })];
    let kinematic = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let mut mppi = Mppi::with_costs(config.clone(), kinematic.clone(), Some(cam.clone()), None, costs).unwrap();
    group.bench_function(BenchmarkId::new("image_K2048_T60_footprint", "kinematic"), |b| {
        b.iter(|| mppi.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
    });
    // The same with the clearance term (its default stride): its grid and distance transform
    // once per command, one lookup per `stride` sample-steps.
    let costs: Vec<Box<dyn CostTerm>> = vec![
        Box::new(SpeedCost::default()),
        Box::new(ImageCrashCost { footprint: Some(body), ..Default::default() }),
        Box::new(ClearanceCost::default()),
    ];
    let mut mppi = Mppi::with_costs(config.clone(), kinematic, Some(cam.clone()), None, costs).unwrap();
    group.bench_function(BenchmarkId::new("image_K2048_T60_footprint_clearance", "kinematic"), |b| {
        b.iter(|| mppi.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
    });
    // The plain command with the clearance term read at every step, and at every 2nd and 4th
    // (each lookup counted so many times): what the term adds, beside the plain command above
    // in the same run.
    for stride in [1, 2, 4] {
        let costs: Vec<Box<dyn CostTerm>> =
            vec![Box::new(SpeedCost::default()), Box::new(ImageCrashCost::default()), Box::new(ClearanceCost { stride, ..Default::default() })];
        let kinematic = BicycleModel::kinematic(VehicleParams::default()).unwrap();
        let mut mppi = Mppi::with_costs(config.clone(), kinematic, Some(cam.clone()), None, costs).unwrap();
        group.bench_function(BenchmarkId::new(format!("image_K2048_T60_clearance_stride{stride}"), "kinematic"), |b| {
            b.iter(|| mppi.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
        });
    }
    // One thread: the per-core cost, comparable with Nav2's single-threaded figure.
    let single = MppiConfig { num_threads: 1, ..config };
    let mut mppi = Mppi::new(single, BicycleModel::kinematic(VehicleParams::default()).unwrap(), Some(cam), None).unwrap();
    group.bench_function(BenchmarkId::new("image_K2048_T60_1thread", "kinematic"), |b| {
        b.iter(|| mppi.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
    });
    group.finish();
}

/// The clearance term alone (its default stride), as a command runs it: its grid and distance
/// transform from the costmap, then its lookups into K = 2048 rollouts of T = 60 steps, all on
/// one thread (a command splits the lookups over its threads). What the term adds to a command,
/// without the rest of the command's noise. A command's cost terms read each group's states
/// from its scratch, just written and in cache; so the groups here cycle through
/// `DISTINCT` stored rollouts (215 kB, in L2) rather than 3.4 MB that would make the bench
/// measure the memory instead of the term.
fn bench_clearance(c: &mut Criterion) {
    let cam = Camera::autorally(160, 128).unwrap();
    let costmap = corridor_costmap(&cam);
    let config = MppiConfig::default();
    let (k, t) = (config.num_samples, config.horizon);
    let state = [0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0];
    // Rollouts at 5 m/s fanning out over +-1.2 m by the horizon's end: some reach the cost.
    const DISTINCT: usize = 16;
    let groups = k / LANES;
    let rollouts: Vec<Vec<[Lanes; 7]>> = (0..DISTINCT)
        .map(|d| {
            (0..t)
                .map(|s| {
                    let mut st = [[0.0f32; LANES]; 7];
                    for l in 0..LANES {
                        let spread = (d * LANES + l) as f32 / (DISTINCT * LANES) as f32 * 2.0 - 1.0;
                        let along = (s + 1) as f32 / t as f32;
                        (st[X][l], st[Y][l], st[VX][l]) = (6.0 * along, 1.2 * spread * along, 5.0);
                    }
                    st
                })
                .collect()
        })
        .collect();
    let controls = vec![[[0.0f32; LANES]; 2]; t];
    let simd = airl::simd::active();
    let mut term = ClearanceCost::default();
    // The command checks the costmap (ImageCostmap::new) whether the term is there or not.
    let context = CostContext { costmap: Some(ImageCostmap::new(&costmap, 160, 128).unwrap()), projection: Some(cam.projection(0.0)), world_map: None };
    let mut group = c.benchmark_group("clearance_term");
    group.bench_function("K2048_T60", |b| {
        b.iter(|| {
            term.observe(&Observation { context, state: &state, dt: config.dt }).unwrap();
            (0..groups).map(|g| term.rollout_cost_lanes_on(simd, &context, &rollouts[g % DISTINCT], &controls)[0]).sum::<f32>()
        })
    });
    // Its once-per-command part alone: the grid and the distance transform.
    group.bench_function("observe", |b| {
        b.iter(|| term.observe(&Observation { context, state: &state, dt: config.dt }).unwrap())
    });
    group.finish();
}

/// The visitation (MaxEnt IRL's planner term) beside the command it follows, in the same
/// run: the default command with the speed and image cost terms, its rollouts kept, then
/// `visitation` of the reference point and of the footprint's outline (default min_weight).
fn bench_visitation(c: &mut Criterion) {
    let cam = Camera::autorally(160, 128).unwrap();
    let costmap = corridor_costmap(&cam);
    let state = [0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0];
    let model = BicycleModel::kinematic(VehicleParams::default()).unwrap();
    let body = Footprint::new(1.0, 0.6, 0.055).unwrap();
    let mut group = c.benchmark_group("visitation");
    for (name, footprint) in [("point", None), ("footprint", Some(body))] {
        let costs: Vec<Box<dyn CostTerm>> = vec![Box::new(SpeedCost::default()), Box::new(ImageCost { footprint, ..Default::default() })];
        let mut plain = Mppi::with_costs(MppiConfig::default(), model.clone(), Some(cam.clone()), None, costs).unwrap();
        group.bench_function(BenchmarkId::new("command_K2048_T60", name), |b| {
            b.iter(|| plain.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
        });
        let costs: Vec<Box<dyn CostTerm>> = vec![Box::new(SpeedCost::default()), Box::new(ImageCost { footprint, ..Default::default() })];
        let mut kept = Mppi::with_costs(MppiConfig::default(), model.clone(), Some(cam.clone()), None, costs).unwrap();
        kept.keep_rollouts(true);
        group.bench_function(BenchmarkId::new("command_kept_K2048_T60", name), |b| {
            b.iter(|| kept.command(&state, Some(ImageCostmap::new(&costmap, 160, 128).unwrap())).unwrap())
        });
        group.bench_function(BenchmarkId::new("visitation_K2048_T60", name), |b| {
            b.iter(|| kept.visitation(footprint.as_ref(), airl::mppi::visitation::MIN_WEIGHT).unwrap())
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(4));
    targets = bench_command, bench_clearance, bench_visitation
}
criterion_main!(benches);
