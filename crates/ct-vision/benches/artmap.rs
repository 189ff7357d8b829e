//! Fuzzy ARTMAP train and classify times, the paper's regime: 8 classes × 3 training
//! patterns, α = 0.1, ρab = 0.95, β = 1, 3 epochs (paper §6 quotes 0.838 ms to train and
//! 0.0722 ms to classify with the BOF vector).

use criterion::{Criterion, criterion_group, criterion_main};
use ct_vision::artmap::{FuzzyArtmap, FuzzyArtmapConfig};
use ct_vision::synth::SplitMix64;

fn data(dim: usize) -> (Vec<(Vec<f32>, usize)>, Vec<f32>) {
    let mut rng = SplitMix64(42);
    let centres: Vec<Vec<f32>> = (0..8).map(|_| (0..dim).map(|_| 0.2 + 0.6 * rng.unit() as f32).collect()).collect();
    let train = (0..24)
        .map(|k| (centres[k % 8].iter().map(|&m| (m + 0.05 * rng.normal() as f32).clamp(0.0, 1.0)).collect(), k % 8))
        .collect();
    let probe = centres[3].iter().map(|&m| (m + 0.05 * rng.normal() as f32).clamp(0.0, 1.0)).collect();
    (train, probe)
}

fn artmap(c: &mut Criterion) {
    let mut group = c.benchmark_group("artmap_8x3");
    for (name, dim) in [("BOF 180", 180usize), ("BOF+SFS+Depth 531", 531)] {
        let (train, probe) = data(dim);
        group.bench_function(format!("train {name}"), |b| {
            b.iter(|| {
                let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), dim).expect("net");
                net.train(&train).expect("train");
                net
            })
        });
        let mut net = FuzzyArtmap::new(FuzzyArtmapConfig::paper(), dim).expect("net");
        net.train(&train).expect("train");
        println!("{name}: {} categories", net.categories());
        group.bench_function(format!("classify {name}"), |b| b.iter(|| net.predict(&probe).expect("predict")));
    }
    group.finish();
}

criterion_group!(benches, artmap);
criterion_main!(benches);
