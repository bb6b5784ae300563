//! Time of a full interior-point solve of the tracking optimal-control
//! problem (`tests/nlp_tracking.rs`) for growing sizes: the time per solve
//! (about 11 iterations at every size) should grow linearly.
//!
//! ```text
//! cargo bench -p vdm-runtime --bench nlp_scaling
//! ```

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use vdm_runtime::nlp::{solve_with, Settings, Status};

#[path = "../tests/nlp_tracking.rs"]
mod nlp_tracking;

fn bench_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("nlp_tracking_solve");
    group.sample_size(10);
    for n_int in [5_000usize, 10_000, 20_000, 40_000] {
        group.bench_with_input(
            BenchmarkId::from_parameter(2 * n_int + 1),
            &n_int,
            |b, &n_int| {
                b.iter(|| {
                    let mut p = nlp_tracking::Tracking::new(n_int);
                    let sol = solve_with(&mut p, &Settings::default(), None, &mut std::io::sink())
                        .expect("valid input");
                    assert_eq!(sol.status, Status::Solved);
                    sol.iterations
                })
            },
        );
    }
    group.finish();
}

criterion_group!(benches, bench_solve);
criterion_main!(benches);
