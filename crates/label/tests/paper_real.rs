//! The paper's method on real trials of one subject (biomechzoo, HC002D): calibrate on the static trial, label
//! the straight walk and the 90° turn with their labels hidden, and rerun the paper's rotation experiment.
//!
//! Accuracy levels asserted here were measured (release and debug give the same numbers: everything is
//! seeded) and sit a little below the measurement:
//!
//! | trial | markers | objective | accuracy measured |
//! |---|---|---|---|
//! | HC002D25 turn | 14 (the paper's set, Plug-in Gait names) | D2 | 100.0 % |
//! | HC002D25 turn | 14 | D1 | 100.0 % |
//! | HC002D06 walk | 14 | D2 | 79.1 % (one confusion in frame 0 is carried along) |
//!
//! With all 99 markers of these trials the paper's method fails (1–7 %): the rigid whole-body rotation
//! cannot follow 40 foot markers a centimetre apart that move 1–2 cm per frame. That is reported, not
//! asserted (see the issue note).
#![allow(clippy::unwrap_used)]

use swarmlabel_label::calibration::{
    CalibrateOptions, SegmentSource, calibrate, calibrate_with_report,
};
use swarmlabel_label::experiment::{Pair, RotationExperiment, run};
use swarmlabel_label::paper::{PaperOptions, label};
use swarmlabel_label::registration::objective::Distance;
use swarmlabel_label::synthetic::shuffle_columns;
use swarmlabel_label::template::Template;
use trial::Trial;

const STATIC: &str = "biomechzoo-mcgill--HC002D__Static__HC002D02.c3d";
const WALK: &str = "biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d";
const TURN: &str = "biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d";

/// The paper's 14 markers (CBHD, LSHO, …) under their Plug-in Gait names: back of head, shoulders, elbows,
/// wrists, clavicle, thighs, knees, ankles.
const PAPER14_PIG: [&str; 14] = [
    "LBHD", "LSHO", "RSHO", "LELB", "RELB", "LWRA", "RWRA", "CLAV", "LTHI", "RTHI", "LKNE", "RKNE",
    "LANK", "RANK",
];

fn load(name: &str) -> Trial {
    mocap_io::load(&fixtures::trial(name)).unwrap().trial
}

fn static_template() -> Template {
    calibrate(&load(STATIC), &CalibrateOptions::default()).unwrap()
}

/// The template restricted to `names`, and the trial's trajectories of those names with labels hidden.
fn prepare(
    template: &Template,
    trial: &Trial,
    names: &[&str],
) -> (Template, Trial, swarmlabel_label::synthetic::Truth) {
    let mut t = template.clone();
    t.markers.retain(|m| names.contains(&m.name.as_str()));
    t.segments.clear();
    t.distances.clear();
    let idx: Vec<usize> = t
        .marker_names()
        .map(|n| trial.index_of(n).unwrap())
        .collect();
    let (raw, truth) = shuffle_columns(&trial.select(&idx), 7);
    (t, raw, truth)
}

#[test]
fn calibration_on_the_static_trial_keeps_the_markers_and_finds_z_up() {
    let c = calibrate_with_report(&load(STATIC), &CalibrateOptions::default()).unwrap();
    let t = &c.template;
    // The data README counts 118 points (Plug-in Gait + foot model); 84 markers remain once the foot model's
    // segment axes (LFOF0..3, ...), the joint centres, the virtual copies of markers (LD1M0 on LD1M, LHE1 on
    // LHEE, ...) and the other virtual points are left out.
    assert!((80..=90).contains(&t.markers.len()), "{}", t.markers.len());
    for m in PAPER14_PIG
        .iter()
        .chain(&["LASI", "RASI", "LHEE", "RTOE", "C7"])
    {
        assert!(t.index_of(m).is_some(), "{m} missing");
    }
    for virtual_point in [
        "HEDO",
        "LFEP",
        "PELA",
        "CentreOfMass",
        "LViconLegLength",
        "LFOF0",
        "LHJC",
    ] {
        assert!(t.index_of(virtual_point).is_none(), "{virtual_point} kept");
    }
    assert_eq!(t.up, [0.0, 0.0, 1.0]);
    assert_eq!(c.segments_from, SegmentSource::Proximity);
    assert!(
        c.placed_by_fit.is_empty(),
        "static trial: every marker visible in the reference frame"
    );
    // The head markers form one proximity group.
    let head = &t.segment_of("LFHD").unwrap().markers;
    for m in ["LBHD", "RFHD", "RBHD"] {
        assert!(head.iter().any(|h| h == m), "{head:?}");
    }
}

#[test]
fn calibration_on_the_turn_learns_segments_from_motion() {
    let c = calibrate_with_report(&load(TURN), &CalibrateOptions::default()).unwrap();
    assert_eq!(c.segments_from, SegmentSource::Motion);
    let t = &c.template;
    let head = &t.segment_of("LFHD").unwrap().markers;
    assert_eq!(head, &["LFHD", "LBHD", "RFHD", "RBHD"]);
    // Forearm and hand move together; the two arms never share a segment.
    let left_arm = &t.segment_of("LWRA").unwrap().markers;
    assert!(
        left_arm.iter().any(|m| m == "LWRB") && left_arm.iter().all(|m| !m.starts_with('R')),
        "{left_arm:?}"
    );
    // The head is rigid: its pair distances barely vary.
    assert!(t.distance("LFHD", "RBHD").unwrap().sd_mm < 3.0);
}

#[test]
fn the_turn_is_labelled_fully_with_the_papers_fourteen_markers() {
    let template = static_template();
    let (t, raw, truth) = prepare(&template, &load(TURN), &PAPER14_PIG);
    for distance in [Distance::D2, Distance::D1] {
        let out = label(
            &raw,
            &t,
            &PaperOptions {
                distance,
                ..PaperOptions::default()
            },
        );
        let acc = out.accuracy(&truth);
        assert!(acc >= 0.99, "{distance}: {acc}");
        assert_eq!(out.report.frames_with_duplicates, 0);
        assert_eq!(
            out.trial.labels[..14],
            t.marker_names().collect::<Vec<_>>()[..]
        );
    }
}

#[test]
fn the_walk_is_mostly_labelled_and_its_error_is_a_carried_swap() {
    let template = static_template();
    let (t, raw, truth) = prepare(&template, &load(WALK), &PAPER14_PIG);
    let out = label(&raw, &t, &PaperOptions::default());
    let acc = out.accuracy(&truth);
    assert!(acc >= 0.75, "{acc}");
    // Frame 0 (against the static pose, mid-stride): 12 of the 13 points present are right.
    let first = (0..raw.markers())
        .filter(|&c| truth.marker_of(0, c).is_some() && out.assigned(0, c) == truth.marker_of(0, c))
        .count();
    assert!(first >= 12, "{first}");
}

#[test]
fn the_rotation_experiment_reproduces_the_papers_convergence_on_the_turn() {
    let trial = load(TURN);
    let idx: Vec<usize> = PAPER14_PIG
        .iter()
        .map(|n| trial.index_of(n).unwrap())
        .collect();
    let t = trial.select(&idx);
    // Measured with 20 runs: 30° 100 % / 9 iterations, 70° 100 % / 12 (paper: about 15 and 35).
    for (angle, max_median) in [(30.0, 15.0), (70.0, 20.0)] {
        let exp = RotationExperiment {
            angle_deg: angle,
            runs: 10,
            pair: Pair::Trial,
            ..Default::default()
        };
        let out = run(&t, &exp).unwrap();
        assert!(
            (out.heading_diff_deg - angle).abs() < 1.0,
            "{}",
            out.heading_diff_deg
        );
        assert!(out.success_rate >= 0.9, "{angle}°: {}", out.success_rate);
        let median = out.median_iterations.unwrap();
        assert!(median <= max_median, "{angle}°: {median}");
        assert!(
            out.label_accuracy >= 0.9,
            "{angle}°: {}",
            out.label_accuracy
        );
    }
}
