//! The labelling benches' input, shared by `benches/tracking.rs` and `examples/label_once.rs` (included by
//! `#[path]`, so that the instruction counts of the one measure exactly what the other times).

use eval::{CorruptOptions, InputForm, Protocol, corrupt};
use label::auto::{AutoOptions, InputKind};
use label::boot::BodyModel;
use label::calibration::{CalibrateOptions, calibrate};

/// A shared trial.
pub fn trial(name: &str) -> trial::Trial {
    mocap_io::load(&fixtures::trial(name))
        .expect("reading a shared trial")
        .trial
}

/// The shared trial `name`, its template calibrated from itself, corrupted by the `soma` protocol (seed 1) into
/// `form`, with the model of that template.
pub fn soma_input(name: &str, form: InputForm) -> (trial::Trial, BodyModel) {
    let t = trial(name);
    let template = calibrate(&t, &CalibrateOptions::default()).expect("calibrating a shared trial");
    let names: Vec<String> = template.marker_names().map(String::from).collect();
    let options = CorruptOptions {
        protocol: Protocol::Soma,
        input: form,
        up: template.up,
        ..Default::default()
    };
    (
        corrupt(&t, &names, &options).input,
        BodyModel::new(&template),
    )
}

/// The labeller's default options, told what `form` the input has.
pub fn options(form: InputForm) -> AutoOptions {
    AutoOptions {
        input: match form {
            InputForm::Points => InputKind::Points,
            _ => InputKind::Tracklets,
        },
        ..Default::default()
    }
}
