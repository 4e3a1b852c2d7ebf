//! Frames per second of the paper's labeller (PSO registration + nearest-neighbour transfer), one core.
//!
//! `cargo bench -p swarmlabel-bench --bench paper`. Throughput is printed as items/s = frames/s.
//! - `paper14_synthetic`: the demo figure (the paper's 14 markers, 360 frames at 60 Hz, one full turn).
//! - `paper14_synthetic_literal`: the same with the paper's PSO settings literally (60 × 50 every frame).
//! - `real40`: HC002D25 (90° turn, 237 frames at 100 Hz) with 40 of its markers, template from the static trial.
//! - `objective_d2_14`: one D2 evaluation for 14 markers (the hot loop).

use divan::Bencher;
use divan::counter::ItemsCount;
use label::calibration::{CalibrateOptions, calibrate};
use label::paper::{PaperOptions, label};
use label::registration::objective::{Distance, Objective};
use label::synthetic::{TurningOptions, shuffle_columns, turning_figure};
use label::template::Template;

#[path = "shared/allocator.rs"]
mod allocator;

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 20, sample_size = 1)]
fn paper14_synthetic(bencher: Bencher) {
    let (raw, _) = turning_figure(&TurningOptions::default());
    let template = Template::paper14();
    let opts = PaperOptions::default();
    bencher
        .counter(ItemsCount::new(raw.frames()))
        .bench_local(|| label(&raw, &template, &opts));
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn paper14_synthetic_literal(bencher: Bencher) {
    let (raw, _) = turning_figure(&TurningOptions::default());
    let template = Template::paper14();
    let opts = PaperOptions::literal();
    bencher
        .counter(ItemsCount::new(raw.frames()))
        .bench_local(|| label(&raw, &template, &opts));
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn real40(bencher: Bencher) {
    let load = |n: &str| mocap_io::load(&fixtures::trial(n)).map(|r| r.trial);
    let (Ok(stat), Ok(turn)) = (
        load("biomechzoo-mcgill--HC002D__Static__HC002D02.c3d"),
        load("biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d"),
    ) else {
        eprintln!("real40: the HC002D trials could not be read; skipped");
        return;
    };
    let Ok(mut template) = calibrate(&stat, &CalibrateOptions::default()) else {
        eprintln!("real40: calibration failed; skipped");
        return;
    };
    template
        .markers
        .retain(|m| turn.index_of(&m.name).is_some());
    template.markers.truncate(40);
    template.segments.clear();
    template.distances.clear();
    let idx: Vec<usize> = template
        .marker_names()
        .filter_map(|n| turn.index_of(n))
        .collect();
    let (raw, _) = shuffle_columns(&turn.select(&idx), 7);
    let opts = PaperOptions::default();
    bencher
        .counter(ItemsCount::new(raw.frames()))
        .bench_local(|| label(&raw, &template, &opts));
}

#[divan::bench]
fn objective_d2_14(bencher: Bencher) {
    let model = Template::paper14().points();
    let data: Vec<_> = model
        .iter()
        .map(|p| p + trial::Vector3::new(3.0, -2.0, 1.0))
        .collect();
    let mut o = Objective::new(&model, &data, Distance::D2);
    bencher.bench_local(|| o.evaluate(divan::black_box(&[0.01, -0.02, 0.5])));
}
