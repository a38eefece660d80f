//! First-person frames of the track presets at 160x128 (target: 2000 frames/s on 2 cores).

use airl::camera::Camera;
use airl::world::{preset, Appearance, Renderer};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn bench_render(c: &mut Criterion) {
    let mut group = c.benchmark_group("render_160x128");
    group.throughput(Throughput::Elements(1));
    for name in ["A", "C", "E"] {
        let track = preset(name).unwrap();
        let renderer = Renderer::new(&track, Appearance::preset(name).unwrap(), Camera::autorally(160, 128).unwrap()).unwrap();
        let (p, h) = (track.centre()[100], track.headings()[100]);
        let mut rgb = vec![0u8; 160 * 128 * 3];
        let mut labels = vec![0u8; 160 * 128];
        let mut frame = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                frame += 1;
                renderer.render([p[0], p[1], h], 0.02, frame, &mut rgb, Some(&mut labels)).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_render
}
criterion_main!(benches);
