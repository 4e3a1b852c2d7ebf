//! Labels one shared trial once under the `soma` protocol, as the `label_soma_*` benches do, for instruction
//! counts that do not move with the machine's load (wall-clock runs here move 10–30 %):
//!
//! `valgrind --tool=callgrind --toggle-collect='*assign_with_model*' target/release/examples/label_once 39`
//!
//! The argument names the bench: 34, points_34, 39 or 42; a second, a number of repeats to time. Calibrating and corrupting the trial are outside
//! `assign_with_model`, so `--toggle-collect` counts the labelling alone. It prints a digest of the labels, so
//! that a speed change which moves a result shows here too.

use eval::InputForm;
use label::auto::assign_with_model;
use std::io::Write;
use std::process::ExitCode;

#[path = "../benches/shared/soma.rs"]
mod soma;

#[path = "../benches/shared/allocator.rs"]
mod allocator;

fn main() -> ExitCode {
    let which = std::env::args().nth(1).unwrap_or_else(|| "39".into());
    let (name, form) = match which.as_str() {
        "34" => (
            "opensim-core--OpenSim__Tests__shared__walking5.c3d",
            InputForm::Tracklets,
        ),
        "points_34" => (
            "opensim-core--OpenSim__Tests__shared__walking5.c3d",
            InputForm::Points,
        ),
        "39" => (
            "kineticstoolkit--data__kinematics_tennis_serve.c3d",
            InputForm::Tracklets,
        ),
        "42" => (
            "opensim-core--OpenSim__Common__Test__dataWithNaNsWithSpaces.trc",
            InputForm::Tracklets,
        ),
        other => {
            eprintln!("unknown bench {other}: 34, points_34, 39 or 42");
            return ExitCode::FAILURE;
        }
    };
    let (input, model) = soma::soma_input(name, form);
    let auto = soma::options(form);
    let labels = assign_with_model(&input, &model, &auto);
    // An optional repeat count: the fastest of that many labellings, in frames per second (the least disturbed
    // by whatever else the machine runs).
    if let Some(times) = std::env::args()
        .nth(2)
        .and_then(|a| a.parse::<usize>().ok())
    {
        let fastest = (0..times)
            .map(|_| {
                let started = std::time::Instant::now();
                std::hint::black_box(assign_with_model(&input, &model, &auto));
                started.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);
        // Written rather than printed, so that a reader closing the pipe early (`| head -1`) ends the run
        // quietly instead of with a panic.
        let _ = writeln!(
            std::io::stdout(),
            "fastest of {times}: {:.2} ms, {:.0} frames/s",
            fastest * 1e3,
            input.frames() as f64 / fastest
        );
    }
    // Everything but the time taken, as one digest.
    let mut labels = labels;
    labels.seconds = 0.0;
    let mut digest = std::hash::DefaultHasher::new();
    std::hash::Hash::hash(&format!("{labels:?}"), &mut digest);
    let _ = writeln!(
        std::io::stdout(),
        "labels {:016x}: {} named, {} fragments",
        std::hash::Hasher::finish(&digest),
        labels.names.iter().flatten().count(),
        labels.fragments
    );
    ExitCode::SUCCESS
}
