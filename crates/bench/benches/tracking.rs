//! Speed of the robust labeller, one core.
//!
//! `cargo bench -p swarmlabel-bench --bench tracking`. Throughput is items/s = frames/s.
//! - `label_soma_34`: walking5 (34 markers, 1103 frames at 250 Hz, self-calibrated) under the `soma` protocol
//!   as fragments: the whole robust pipeline (boots, tracking, votes, fragment checks).
//! - `label_soma_points_34`: the same as per-frame points in random order.
//! - `label_soma_42`: dataWithNaNsWithSpaces (42 markers, 427 frames at 100 Hz), the same way: a shorter trial,
//!   where the boots' fixed cost weighs more per frame.
//! - `label_soma_39`: the tennis serve (39 markers, 1092 frames), the same way: the long trial closest to the
//!   ~41-marker set of the speed target.
//! - `boot_34`, `boot_62`: one boot (global rotation search, articulation, verification) of a frame of walking5
//!   and of PronetoRun01 (62 markers), turned by an arbitrary rotation.

use divan::Bencher;
use divan::counter::ItemsCount;
use eval::InputForm;
use label::auto::assign_with_model;
use label::boot::{BodyModel, boot};
use label::calibration::{CalibrateOptions, calibrate};
use nalgebra::Rotation3;

#[path = "shared/soma.rs"]
mod soma;
use soma::{soma_input, trial};

#[path = "shared/allocator.rs"]
mod allocator;

fn main() {
    divan::main();
}

const WALKING5: &str = "opensim-core--OpenSim__Tests__shared__walking5.c3d";

fn label_soma(name: &str, form: InputForm, bencher: Bencher) {
    let (input, model) = soma_input(name, form);
    let options = soma::options(form);
    bencher
        .counter(ItemsCount::new(input.frames()))
        .bench_local(|| assign_with_model(&input, &model, &options));
}

#[divan::bench(sample_count = 40, sample_size = 1)]
fn label_soma_34(bencher: Bencher) {
    label_soma(WALKING5, InputForm::Tracklets, bencher);
}

#[divan::bench(sample_count = 40, sample_size = 1)]
fn label_soma_points_34(bencher: Bencher) {
    label_soma(WALKING5, InputForm::Points, bencher);
}

#[divan::bench(sample_count = 40, sample_size = 1)]
fn label_soma_42(bencher: Bencher) {
    label_soma(
        "opensim-core--OpenSim__Common__Test__dataWithNaNsWithSpaces.trc",
        InputForm::Tracklets,
        bencher,
    );
}

#[divan::bench(sample_count = 40, sample_size = 1)]
fn label_soma_39(bencher: Bencher) {
    label_soma(
        "kineticstoolkit--data__kinematics_tennis_serve.c3d",
        InputForm::Tracklets,
        bencher,
    );
}

fn boot_frame(name: &str, frame: usize, bencher: Bencher) {
    let t = trial(name);
    let template = calibrate(&t, &CalibrateOptions::default()).expect("calibrating");
    let model = BodyModel::new(&template);
    let r = Rotation3::from_euler_angles(0.9, -2.1, 0.4);
    let points: Vec<_> = t
        .frame(frame.min(t.frames() - 1))
        .iter()
        .flatten()
        .map(|p| r * p)
        .collect();
    bencher.bench_local(|| boot(&model, &points, &Default::default()));
}

#[divan::bench(sample_count = 20)]
fn boot_34(bencher: Bencher) {
    boot_frame(WALKING5, 500, bencher);
}

#[divan::bench(sample_count = 20)]
fn boot_62(bencher: Bencher) {
    boot_frame(
        "auto-marker-label--data__transfer_learning_data__PronetoRun01.c3d",
        900,
        bencher,
    );
}
