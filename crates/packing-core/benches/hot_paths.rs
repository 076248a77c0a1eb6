//! Criterion benchmarks of the engines' hot paths (`cargo bench -p packing-core`).
//!
//! Whole realizations of both engines side by side are timed by `scripts/bench.sh`; these
//! benches isolate the pieces: the exact conflict query, the sieve lookup and marking, voxel
//! marking, and a reduced realization with each engine.

// criterion_group!/criterion_main! generate undocumented items.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use packing_core::block::LatticeAxes;
use packing_core::index::{BatchScratch, CellGrid, Sieve, SphereIndex, NO_BLOCK};
use packing_core::random::{stream, unit};
use packing_core::{
    run, Block, BlockShape, Case, Convention, EngineKind, ModelParams, Orientation, Powder, RunSpec, Silent, VoxelGrid,
};

fn spec(powder: &str, case: &str, fail_limit: u64, engine: EngineKind) -> RunSpec {
    RunSpec {
        params: ModelParams { fail_limit, engine, ..ModelParams::default() },
        powder: Powder::builtin(powder).unwrap(),
        case: Case::builtin(case).unwrap(),
    }
}

fn queries(c: &mut Criterion) {
    let packing = run(&spec("bimodal1", "II", 20_000, EngineKind::Fast), 1, &mut Silent).unwrap();
    let domain = packing.domain();
    let reach = packing.spec.params.conflict_distance();
    let mut grid = CellGrid::new(domain, reach);
    // The engine's sieve side for this domain (128 cells for the paper's).
    let mut sieve = Sieve::new(domain, reach, Sieve::side_for(domain.side(), reach));
    for (id, (b, centres)) in packing.blocks.iter().zip(&packing.centres).enumerate() {
        grid.insert(id as u32, centres);
        sieve.mark_block(b, 0.02);
    }
    let mut rng = stream(9);
    let probes: Vec<[f64; 3]> = (0..4096).map(|_| [unit(&mut rng), unit(&mut rng), unit(&mut rng)]).collect();
    c.bench_function("cell_grid::conflicts", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % probes.len();
            black_box(grid.conflicts(probes[k], NO_BLOCK))
        })
    });
    let lattice = |origin: [f64; 3]| {
        Block {
            class: 0,
            shape: BlockShape { n: [9, 9, 5] },
            orientation: Orientation { theta_z: 0.3, ..Default::default() },
            origin,
        }
        .sphere_centres(0.02, &domain)
    };
    let blocks: Vec<Vec<[f64; 3]>> = probes.iter().take(64).map(|&p| lattice(p)).collect();
    c.bench_function("cell_grid::any_conflict/405", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % blocks.len();
            black_box(grid.any_conflict(&blocks[k], NO_BLOCK))
        })
    });
    let mut scratch = BatchScratch::default();
    c.bench_function("cell_grid::any_conflict_batched/405", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % blocks.len();
            black_box(grid.any_conflict_batched(&blocks[k], NO_BLOCK, &mut scratch))
        })
    });
    // The same lattices checked from the foreign spheres' side (the fast engine's check).
    let orientation = Orientation { theta_z: 0.3, ..Default::default() };
    let axes = LatticeAxes::new(&orientation, 0.02);
    let origins: Vec<[f64; 3]> = probes.iter().take(64).copied().collect();
    c.bench_function("cell_grid::lattice_conflict/405", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % blocks.len();
            black_box(grid.lattice_conflict(origins[k], &axes, [9, 9, 5], &blocks[k], NO_BLOCK, &mut scratch))
        })
    });
    c.bench_function("sieve::contains", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % probes.len();
            black_box(sieve.contains(probes[k]))
        })
    });
}

fn marking(c: &mut Criterion) {
    let block =
        |n: [u32; 3], orientation: Orientation| Block { class: 0, shape: BlockShape { n }, orientation, origin: [0.3, 0.6, 0.9] };
    let tilted = Orientation { theta_x: 0.05, theta_y: -0.04, theta_z: 0.6 };
    let domain = packing_core::PeriodicBox::new(1.0);
    let reach = ModelParams::default().conflict_distance();
    for (name, b) in [
        ("large_aligned", block([9, 9, 5], Orientation::default())),
        ("large_tilted", block([9, 9, 5], tilted)),
        ("small_tilted", block([2, 2, 1], tilted)),
    ] {
        // The engine's sieve side for this domain (128 cells for the paper's).
        let mut sieve = Sieve::new(domain, reach, Sieve::side_for(domain.side(), reach));
        c.bench_function(&format!("sieve::mark_block/{name}"), |bench| bench.iter(|| sieve.mark_block(black_box(&b), 0.02)));
        let mut grid = VoxelGrid::new(256, 1.0);
        c.bench_function(&format!("voxel::add_block/{name}"), |bench| {
            bench.iter(|| grid.add_block(black_box(&b), 0.02, Convention::Touched))
        });
    }
}

fn realizations(c: &mut Criterion) {
    let mut group = c.benchmark_group("rsa::run");
    group.sample_size(10);
    for engine in [EngineKind::Fast, EngineKind::Reference] {
        let s = spec("fine", "I", 5_000, engine);
        group.bench_function(format!("fine_I_F5000/{engine:?}"), |b| b.iter(|| run(black_box(&s), 3, &mut Silent).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, queries, marking, realizations);
criterion_main!(benches);
