//! The robust labeller on synthetic trials with exact truth: the paper's turning figure, as per-frame points in
//! any order, turned to any orientation, and partly labelled with a swap.

use label::auto::{AutoOptions, InputKind, assign, label};
use label::synthetic::{TurningOptions, labelled_turning_figure, shuffle_columns, turning_figure};
use label::template::Template;
use nalgebra::{Rotation3, Vector3};
use swarmlabel_label as label;
use trial::Trial;

fn accuracy(l: &label::auto::Labelling, truth: &label::synthetic::Truth, frames: usize) -> f64 {
    let (mut ok, mut n) = (0, 0);
    for f in 0..frames {
        for c in 0..truth.columns() {
            if let Some(k) = truth.marker_of(f, c) {
                n += 1;
                ok += usize::from(l.name_of(f, c) == Some(k as u32));
            }
        }
    }
    ok as f64 / n as f64
}

fn rotated(t: &Trial, r: &Rotation3<f64>, offset: Vector3<f64>) -> Trial {
    let mut out = t.clone();
    for f in 0..t.frames() {
        for m in 0..t.markers() {
            out.set(f, m, t.get(f, m).map(|p| r * p + offset));
        }
    }
    out
}

#[test]
fn shuffled_points_of_a_turning_figure_are_all_named() {
    let opts = TurningOptions {
        frames: 240,
        ..Default::default()
    };
    let (trial, truth) = turning_figure(&opts);
    let l = assign(&trial, &opts.template, &AutoOptions::default());
    assert_eq!(
        l.input,
        InputKind::Points,
        "shuffled columns carry no identity"
    );
    let acc = accuracy(&l, &truth, trial.frames());
    // Measured 0.891: a marker lost with its whole segment in per-frame points (no fragments to vote with) is
    // not always found again; see the report of issue 4.
    assert!(acc >= 0.88, "accuracy {acc}");
}

#[test]
fn any_orientation_boots_lying_and_upside_down() {
    let opts = TurningOptions {
        frames: 60,
        occlusion: 0.0,
        ..Default::default()
    };
    let (trial, truth) = turning_figure(&opts);
    for (name, r) in [
        (
            "lying",
            Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        ),
        (
            "upside down",
            Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI),
        ),
        ("tilted", Rotation3::from_euler_angles(0.7, -1.1, 2.5)),
    ] {
        let moved = rotated(&trial, &r, Vector3::new(3000.0, -1500.0, 400.0));
        let l = assign(&moved, &opts.template, &AutoOptions::default());
        let acc = accuracy(&l, &truth, moved.frames());
        // Measured: lying 0.969, upside down 0.929 (one of 14 markers lost after the boot), tilted ≥ 0.93.
        assert!(acc >= 0.92, "{name}: accuracy {acc}");
    }
}

#[test]
fn good_labels_are_kept_and_a_swapped_stretch_is_reported() {
    let opts = TurningOptions {
        frames: 120,
        occlusion: 0.0,
        ..Default::default()
    };
    let labelled = labelled_turning_figure(&opts);
    // LWA and LELB trade places for frames 40..80: the input carries the wrong names there.
    let (a, b) = (
        labelled.index_of("LWA").unwrap(),
        labelled.index_of("LELB").unwrap(),
    );
    let mut input = labelled.clone();
    for f in 40..80 {
        input.set(f, a, labelled.get(f, b));
        input.set(f, b, labelled.get(f, a));
    }
    let (out, report) = label(&input, &opts.template, &AutoOptions::default());
    for f in [10, 50, 100] {
        assert_eq!(
            out.get(f, out.index_of("LWA").unwrap()),
            labelled.get(f, a),
            "LWA in frame {f}"
        );
        assert_eq!(
            out.get(f, out.index_of("LELB").unwrap()),
            labelled.get(f, b),
            "LELB in frame {f}"
        );
    }
    assert!(
        report
            .suspected_swaps
            .iter()
            .any(|s| s.start_frame == 40 && s.markers.contains(&"LWA".to_string())),
        "swaps: {:?}",
        report.suspected_swaps
    );
    assert!(!report.relabelled.is_empty());
}

#[test]
fn report_json_has_the_fields_the_viewer_reads() {
    let opts = TurningOptions {
        frames: 30,
        ..Default::default()
    };
    let (trial, _) = turning_figure(&opts);
    let (out, report) = label(&trial, &Template::paper14(), &AutoOptions::default());
    assert_eq!(
        &out.labels[..14],
        &Template::paper14()
            .marker_names()
            .map(String::from)
            .collect::<Vec<_>>()[..]
    );
    let json: serde_json::Value = serde_json::to_value(&report).unwrap();
    assert!(json["suspected_swaps"].is_array());
    assert!(json["reboots"].is_array());
    assert_eq!(json["confidence"].as_array().unwrap().len(), 30);
    assert!(report.summary().contains("labelled"));
}

#[test]
fn ghosts_near_the_figure_stay_unlabelled() {
    let opts = TurningOptions {
        frames: 100,
        occlusion: 0.0,
        ..Default::default()
    };
    let labelled = labelled_turning_figure(&opts);
    let mut with_ghost = labelled.clone();
    let g = with_ghost.add_trajectory("*ghost".into());
    let chest = labelled.index_of("CLAD").unwrap();
    for f in 0..100 {
        // A reflection 150 mm in front of the chest.
        with_ghost.set(
            f,
            g,
            labelled
                .get(f, chest)
                .map(|p| p + Vector3::new(150.0, 0.0, -60.0)),
        );
    }
    let (shuffled, truth) = shuffle_columns(&with_ghost, 7);
    let l = assign(&shuffled, &opts.template, &AutoOptions::default());
    for f in 0..100 {
        for c in 0..truth.columns() {
            if truth.marker_of(f, c) == Some(g) {
                assert_eq!(l.name_of(f, c), None, "the ghost got a name in frame {f}");
            }
        }
    }
}

/// A marker the input itself names in only a few frames keeps its name: the pass that withdraws names held so
/// briefly (ghosts given a static template's missing markers) leaves alone what the lab labelled.
#[test]
fn a_rarely_seen_marker_the_input_names_keeps_its_name() {
    let opts = TurningOptions {
        frames: 200,
        occlusion: 0.0,
        ..Default::default()
    };
    let mut input = labelled_turning_figure(&opts);
    let wrist = input.index_of("LWA").unwrap();
    // Seen in frames 10–15 only: 3 % of the trial, in one 6-frame fragment.
    for f in (0..200).filter(|f| !(10..16).contains(f)) {
        input.set(f, wrist, None);
    }
    let (out, _) = label(&input, &opts.template, &AutoOptions::default());
    let named = out.index_of("LWA").unwrap();
    for f in 10..16 {
        assert_eq!(out.get(f, named), input.get(f, wrist), "LWA in frame {f}");
    }
}
