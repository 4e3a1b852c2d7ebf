//! C3D read and write throughput on the largest files of the corpus (bytes/s via divan counters).
//!
//! `cargo bench -p swarmlabel-bench --bench c3d_io`; compare with `scripts/ezc3d_read.py` on the same files.

use c3d::{C3d, WriteOptions};
use divan::counter::BytesCount;

/// 4.0 MB: 63 points x 4007 frames, float (ART), and 2.7 MB: 10 points + 128 analog channels x 4038 frames.
const FILES: &[&str] = &[
    "sample_00__Advanced_Realtime_Tracking_GmbH__arthuman-sample.c3d",
    "sample_17__128analogchannels.c3d",
];

#[path = "shared/allocator.rs"]
mod allocator;

fn main() {
    divan::main();
}

fn bytes_of(name: &str) -> Vec<u8> {
    std::fs::read(fixtures::sample(name)).expect("the c3d-samples corpus (see crates/fixtures)")
}

#[divan::bench(args = FILES)]
fn read(bencher: divan::Bencher, name: &str) {
    let bytes = bytes_of(name);
    bencher
        .counter(BytesCount::new(bytes.len()))
        .bench(|| C3d::from_bytes(divan::black_box(&bytes)).expect("readable"));
}

#[divan::bench(args = FILES)]
fn write_intel_float(bencher: divan::Bencher, name: &str) {
    let c3d = C3d::from_bytes(&bytes_of(name)).expect("readable");
    let size = c3d
        .to_bytes(&WriteOptions::default())
        .expect("writable")
        .len();
    bencher.counter(BytesCount::new(size)).bench(|| {
        divan::black_box(&c3d)
            .to_bytes(&WriteOptions::default())
            .expect("writable")
    });
}
