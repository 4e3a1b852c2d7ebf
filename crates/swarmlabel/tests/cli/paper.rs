//! The paper's method from the command line: calibrate, label, experiment rotation, demo.

use super::util::{s, stderr, stdout, swarmlabel};

const STATIC: &str = "biomechzoo-mcgill--HC002D__Static__HC002D02.c3d";
const TURN: &str = "biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d";

#[test]
fn calibrate_writes_a_template_and_refuses_to_overwrite_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hc002d.toml");
    let input = fixtures::trial(STATIC);
    let o = swarmlabel(&["calibrate", s(&input), "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("static trial: grouped by proximity"),
        "{}",
        stdout(&o)
    );
    let t = label::template::Template::load(&out).unwrap();
    assert!(t.index_of("LASI").is_some() && t.index_of("HEDO").is_none());
    assert_eq!(t.up, [0.0, 0.0, 1.0]);

    let again = swarmlabel(&["calibrate", s(&input), "-o", s(&out)]);
    assert!(!again.status.success());
    assert!(
        stderr(&again).contains("already exists"),
        "{}",
        stderr(&again)
    );
    let forced = swarmlabel(&["calibrate", s(&input), "-o", s(&out), "--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
}

#[test]
fn demo_labels_fills_and_views_then_its_file_labels_with_the_paper_method() {
    let dir = tempfile::tempdir().unwrap();
    let demo = dir.path().join("demo");
    let o = swarmlabel(&["demo", "--out", s(&demo), "--frames", "240"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Measured: the paper's method names every point of the demo figure correctly.
    assert!(
        stdout(&o).contains("accuracy against the truth: 100.00%"),
        "{}",
        stdout(&o)
    );
    let out = stdout(&o);
    // Measured: the robust labeller names every point too (88.95% before anonymous points were linked into
    // fragments), and the fill is scored against the figure's true positions (2.1 mm).
    assert!(out.contains("robust labeller: 100.00% correct"), "{out}");
    let rmse: f64 = out
        .split("RMSE ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|r| r.parse().ok())
        .unwrap_or(f64::NAN);
    assert!(rmse > 0.5 && rmse < 5.0, "fill RMSE {rmse} mm");
    for step in [
        "robust labeller:",
        "paper method:",
        "gap filling:",
        "viewer:",
    ] {
        assert!(out.contains(step), "no {step} line in\n{out}");
    }
    for f in [
        "turning_truth.c3d",
        "turning_unlabelled.c3d",
        "turning_labelled_paper.c3d",
        "paper14.toml",
        "turning_labelled.c3d",
        "turning_labelled.report.json",
        "turning_labelled_filled.c3d",
        "view.html",
    ] {
        assert!(demo.join(f).exists(), "{f}");
    }
    // The filled file marks what it filled as interpolated, and the page carries the marker names.
    let filled = mocap_io::load(&demo.join("turning_labelled_filled.c3d"))
        .unwrap()
        .trial;
    let filled_points = (0..filled.frames())
        .flat_map(|f| filled.frame_origins(f).iter())
        .filter(|o| **o == trial::Origin::Filled)
        .count();
    assert!(filled_points > 0);
    let page = std::fs::read_to_string(demo.join("view.html")).unwrap();
    assert!(page.contains("CBHD") && page.contains("RANK"));

    let raw = demo.join("turning_unlabelled.c3d");
    let out = dir.path().join("labelled.trc");
    let report = dir.path().join("report.json");
    let o = swarmlabel(&[
        "label",
        s(&raw),
        "-o",
        s(&out),
        "--template",
        "builtin:paper14",
        "--method",
        "paper",
        "--report",
        s(&report),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let labelled = mocap_io::load(&out).unwrap().trial;
    let names: Vec<&str> = labelled
        .labels
        .iter()
        .map(String::as_str)
        .take(14)
        .collect();
    assert_eq!(
        names,
        label::template::Template::paper14()
            .marker_names()
            .collect::<Vec<_>>()
    );
    // The labelled CBHD is the truth's CBHD (TRC keeps a few decimals).
    let truth = mocap_io::load(&demo.join("turning_truth.c3d"))
        .unwrap()
        .trial;
    for f in [0, 120, 239] {
        let (a, b) = (labelled.get(f, 0).unwrap(), truth.get(f, 0).unwrap());
        assert!((a - b).norm() < 0.01, "frame {f}: {a} vs {b}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["frames"], 240);
    assert_eq!(json["per_frame"].as_array().unwrap().len(), 240);
}

#[test]
fn experiment_rotation_prints_json_last_and_draws_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("rotation.svg");
    let turn = fixtures::trial(TURN);
    let o = swarmlabel(&[
        "experiment",
        "rotation",
        s(&turn),
        "--angle",
        "30",
        "--runs",
        "4",
        "--distance",
        "d2",
        "--markers",
        "LBHD,LSHO,RSHO,LELB,RELB,LWRA,RWRA,CLAV,LTHI,RTHI,LKNE,RKNE,LANK,RANK",
        "--plot",
        s(&plot),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let json: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(json["angle_deg"], 30.0);
    assert_eq!(json["runs"], 4);
    assert_eq!(json["markers"], 14);
    assert!(json["success_rate"].as_f64().unwrap() >= 0.75, "{text}");
    assert!(
        json["median_iterations"].as_f64().unwrap() <= 20.0,
        "{text}"
    );
    assert!(json["label_accuracy"].as_f64().unwrap() >= 0.9, "{text}");
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(svg.contains("Convergence") && svg.contains("After registration"));
}
