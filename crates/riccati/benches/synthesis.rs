//! `cargo bench -p riccati --bench synthesis`: the paper's synthesis on its integrator
//! (`rho = 0.5`): Lemma 1 at a fixed level, and one Algorithm 2 design (budget `eps = 0.1`) with
//! state feedback, state prediction and output feedback.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

#[path = "../tests/common/mod.rs"]
mod common;

fn bench_synthesis(c: &mut Criterion) {
    let sf = common::integrator_sf(0.5);
    let sp = common::integrator_sp(0.5);
    let of = common::integrator_of(0.5, true);
    let mut group = c.benchmark_group("synthesis");
    group.bench_function("lemma1/gamma=10", |b| b.iter(|| riccati::lemma1(black_box(&sf), 10.0)));
    for (name, plant) in [
        ("state_feedback", &sf),
        ("state_prediction", &sp),
        ("output_feedback", &of),
    ] {
        group.bench_function(format!("algorithm2/{name}/eps=0.1"), |b| {
            b.iter(|| riccati::robust_controller(black_box(plant), 0.1, 1e-6));
        });
    }
    group.finish();
}

criterion_group!(benches, bench_synthesis);
criterion_main!(benches);
