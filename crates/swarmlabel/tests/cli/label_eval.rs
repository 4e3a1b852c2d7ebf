//! `swarmlabel label` (the robust labeller) and `eval` as a user runs them.

use super::util::{last_json_line, s, stderr, stdout, swarmlabel};

const BALLET: &str = "BTKData--Input__TRCSamples__MOTEK__ballet_reduced.trc";

#[test]
fn label_auto_names_the_demo_figure_and_writes_its_report() {
    let dir = tempfile::tempdir().unwrap();
    let demo = dir.path().join("demo");
    assert!(
        swarmlabel(&["demo", "--out", s(&demo), "--frames", "120"])
            .status
            .success()
    );
    let out = dir.path().join("labelled.c3d");
    let report = dir.path().join("report.json");
    let raw = demo.join("turning_unlabelled.c3d");
    let o = swarmlabel(&[
        "label",
        s(&raw),
        "-o",
        s(&out),
        "--template",
        "builtin:paper14",
        "--report",
        s(&report),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("labelled"), "{}", stderr(&o));
    let labelled = mocap_io::load(&out).unwrap().trial;
    // The template's markers come first, in its order, each written once.
    assert_eq!(&labelled.labels[..3], ["CBHD", "LSHO", "RSHO"]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(json["suspected_swaps"].is_array() && json["reboots"].is_array());
    assert_eq!(json["frames"], 120);
    // The input is never overwritten.
    let again = swarmlabel(&[
        "label",
        s(&raw),
        "-o",
        s(&raw),
        "--template",
        "builtin:paper14",
    ]);
    assert!(!again.status.success());
}

#[test]
fn eval_of_a_self_calibrated_trial_prints_a_table_and_json() {
    let o = swarmlabel(&[
        "eval",
        s(&fixtures::trial(BALLET)),
        "--protocol",
        "clean",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("| "), "no table:\n{}", stdout(&o));
    let json = last_json_line(&o);
    // Measured: the robust labeller names every ballet observation correctly once its names are hidden.
    let accuracy = json["accuracy"].as_f64().unwrap();
    assert!(accuracy >= 0.999, "{json}");
    assert_eq!(json["frames"], 100);
    assert!(json["f1"].as_f64().unwrap() >= 0.99, "{json}");
}

#[test]
fn eval_wide_prints_one_row_per_trial_and_summary_rows() {
    let o = swarmlabel(&[
        "eval",
        s(&fixtures::trial(BALLET)),
        "--protocol",
        "clean,soma",
        "--wide",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.starts_with("| trial | markers | frames | auto clean | auto soma |"),
        "{out}"
    );
    let row = out
        .lines()
        .find(|l| l.starts_with("| ballet_reduced.trc | 41 | 100 |"));
    assert!(row.is_some(), "{out}");
    assert!(out.contains("| **mean accuracy %** |") && out.contains("| **lowest accuracy %** |"));
}

#[test]
fn label_and_eval_refuse_bad_input_in_one_line() {
    let o = swarmlabel(&["eval", "no-such-trial.c3d"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no-such-trial.c3d"), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "format = 1\nname = \"x\"\nup = [0.0, 0.0, 1.0]\nmarkers = []\ncolour = 3\n",
    )
    .unwrap();
    let o = swarmlabel(&[
        "label",
        s(&fixtures::trial(BALLET)),
        "-o",
        s(&dir.path().join("out.trc")),
        "--template",
        s(&bad),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("colour"), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
    // A trial given as the template is told apart from a broken template, with the command that makes one.
    let o = swarmlabel(&[
        "label",
        s(&fixtures::trial(BALLET)),
        "-o",
        s(&dir.path().join("out.trc")),
        "--template",
        s(&fixtures::trial(
            "BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d",
        )),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("swarmlabel calibrate"),
        "{}",
        stderr(&o)
    );
    assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
}

#[test]
fn eval_sweep_draws_accuracy_against_occlusion() {
    let dir = tempfile::tempdir().unwrap();
    let figure = dir.path().join("sweep.svg");
    let o = swarmlabel(&[
        "eval",
        s(&fixtures::trial(BALLET)),
        "--sweep",
        "occluded",
        "--plot",
        s(&figure),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = last_json_line(&o);
    let auto = json["curves"]["auto"].as_array().unwrap();
    // One point per level 0, 1, 2, 3, 5, 8; with nothing occluded the ballet is labelled perfectly (measured).
    assert_eq!(auto.len(), 6);
    assert_eq!(auto[0][0], 0.0);
    assert!(auto[0][1].as_f64().unwrap() >= 0.999, "{json}");
    let svg = std::fs::read_to_string(&figure).unwrap();
    assert!(svg.contains("<svg") && svg.contains("markers occluded per frame"));
}

/// `eval` of the ballet under the soma protocol with the paper's method, whose accuracy moves with the seed
/// (measured: seed 1 34.43%, seed 2 36.34%), so a mean over seeds can be told from either seed alone.
fn eval_ballet_paper_soma(seed: &str) -> std::process::Output {
    swarmlabel(&[
        "eval",
        s(&fixtures::trial(BALLET)),
        "--protocol",
        "soma",
        "--method",
        "paper",
        "--seed",
        seed,
        "--json",
    ])
}

#[test]
fn eval_over_two_seeds_prints_a_row_per_seed_and_their_mean_and_spread() {
    let both = eval_ballet_paper_soma("1,2");
    assert!(both.status.success(), "{}", stderr(&both));
    let out = stdout(&both);
    assert!(
        out.starts_with("| trial | protocol | method | seed | markers |"),
        "{out}"
    );
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("| ballet_reduced.trc | soma | paper |"))
        .collect();
    assert_eq!(rows.len(), 2, "{out}");
    assert!(rows[0].starts_with("| ballet_reduced.trc | soma | paper | 1 | 41 | 100 |"));
    assert!(rows[1].starts_with("| ballet_reduced.trc | soma | paper | 2 | 41 | 100 |"));

    let single: Vec<f64> = ["1", "2"]
        .iter()
        .map(|seed| {
            let o = eval_ballet_paper_soma(seed);
            assert!(o.status.success(), "{}", stderr(&o));
            last_json_line(&o)["accuracy"].as_f64().unwrap()
        })
        .collect();
    assert!((single[0] - single[1]).abs() > 0.005, "{single:?}");
    let json = last_json_line(&both);
    let accuracy = json["accuracy"].as_f64().unwrap();
    assert!(
        (accuracy - (single[0] + single[1]) / 2.0).abs() < 1e-12,
        "{json}"
    );
    assert_eq!(json["seeds"], serde_json::json!([1, 2]));
    let by_seed: Vec<f64> = json["accuracy_by_seed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(by_seed, single);
    // The sample standard deviation of two values is their distance over the square root of two.
    let spread = json["accuracy_sd_over_seeds"].as_f64().unwrap();
    let expected = (single[0] - single[1]).abs() / 2f64.sqrt();
    assert!((spread - expected).abs() < 1e-12, "{json}");
    assert_eq!(json["frames"], 200);
    assert_eq!(json["runs"].as_array().unwrap().len(), 2);
}

#[test]
fn eval_wide_over_seeds_averages_cells_and_adds_the_spread_rows() {
    let o = swarmlabel(&[
        "eval",
        s(&fixtures::trial(BALLET)),
        "--protocol",
        "soma",
        "--method",
        "paper",
        "--seed",
        "1-2",
        "--wide",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let json = last_json_line(&o);
    let accuracy = json["accuracy"].as_f64().unwrap();
    let lowest = json["min_accuracy"].as_f64().unwrap();
    let spread = json["accuracy_sd_over_seeds"].as_f64().unwrap();
    // Same table shape as with one seed: one row for the trial, its cell the mean over the two seeds.
    let trial_rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("| ballet_reduced.trc |"))
        .collect();
    assert_eq!(
        trial_rows,
        [format!(
            "| ballet_reduced.trc | 41 | 100 | {:.2} |",
            100.0 * accuracy
        )]
    );
    assert!(
        out.contains(&format!(
            "| **sd over seeds %** | | | {:.2} |",
            100.0 * spread
        )),
        "{out}"
    );
    assert!(
        out.contains(&format!(
            "| **lowest trial (any seed) %** | | | {:.2} |",
            100.0 * lowest
        )),
        "{out}"
    );
}

#[test]
fn eval_refuses_a_bad_seed_list_as_a_usage_error() {
    for (seeds, reason) in [
        ("3-1", "the range `3-1` runs backwards"),
        ("x", "`x` is not a seed"),
        ("1,,2", "empty item"),
        ("2,1-3", "seed 2 is given twice"),
    ] {
        let o = swarmlabel(&["eval", s(&fixtures::trial(BALLET)), "--seed", seeds]);
        // Exit code 2 is clap's usage error: nothing was run.
        assert_eq!(o.status.code(), Some(2), "{seeds}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("invalid value '{seeds}' for '--seed <SEEDS>'"))
                && stderr(&o).contains(reason),
            "{seeds}: {}",
            stderr(&o)
        );
        assert!(stdout(&o).is_empty(), "{seeds}: {}", stdout(&o));
    }
}

/// A template that fits no frame of a labelled trial (another subject's: BTK's PiG calibration is a taller person
/// than its motion trial) leaves the trial's own labels as they were, and says why. Before, the repair passes
/// trusted the template anyway and changed 20 of the lab's right labels.
#[test]
fn a_template_that_fits_no_frame_keeps_the_input_labels() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("other.toml");
    let calibration =
        fixtures::trial("BTKData--Input__C3DSamples__PiG__PiG_Calibration-FlatFoot-Hole.c3d");
    let motion = fixtures::trial("BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d");
    assert!(
        swarmlabel(&["calibrate", s(&calibration), "-o", s(&template)])
            .status
            .success()
    );
    let out = dir.path().join("out.c3d");
    let o = swarmlabel(&[
        "label",
        s(&motion),
        "-o",
        s(&out),
        "--template",
        s(&template),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the template does not fit this trial"),
        "{}",
        stderr(&o)
    );
    let before = mocap_io::load(&motion).unwrap().trial;
    let after = mocap_io::load(&out).unwrap().trial;
    for (t, name) in before.labels.iter().enumerate() {
        let u = after.labels.iter().position(|l| l == name).unwrap();
        for f in 0..before.frames() {
            assert_eq!(before.get(f, t), after.get(f, u), "{name} at frame {f}");
        }
    }
}

/// HC002D's lab named the first metatarsal head's marker LD1M in the static trial and LD1M0 in the walk (the same
/// marker: 36–37 mm from LP1M in both). Labelled against the static template, the walk's LD1M0 is rightly named
/// LD1M, which the plain truth scores as a wrong name; `--rename LD1M0=LD1M` reads the truth the template's way.
#[test]
fn eval_rename_reads_a_truth_name_as_the_templates() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("static.toml");
    let statik = fixtures::trial("biomechzoo-mcgill--HC002D__Static__HC002D02.c3d");
    let walk = fixtures::trial("biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d");
    assert!(
        swarmlabel(&["calibrate", s(&statik), "-o", s(&template)])
            .status
            .success()
    );
    let eval = |extra: &[&str]| {
        let mut args = vec!["eval", s(&walk), "--template", s(&template), "--json"];
        args.extend_from_slice(extra);
        swarmlabel(&args)
    };
    let plain = eval(&[]);
    assert!(plain.status.success(), "{}", stderr(&plain));
    let renamed = eval(&["--rename", "LD1M0=LD1M,RD1M0=RD1M"]);
    assert!(renamed.status.success(), "{}", stderr(&renamed));
    let (plain, renamed) = (last_json_line(&plain), last_json_line(&renamed));
    let number = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    // The two markers' 255 frames each now count as real observations, all named right.
    assert_eq!(
        number(&renamed, "observations") - number(&plain, "observations"),
        510.0
    );
    assert_eq!(number(&renamed, "accuracy"), 1.0);
    assert!(number(&plain, "f1") < 0.97, "{plain}");
    assert_eq!(number(&renamed, "f1"), 1.0, "{renamed}");
    // Typos are refused in one line, not run as if nothing were renamed.
    for (rename, says) in [
        ("LD1M9=LD1M", "no trial has a marker named LD1M9"),
        ("LD1M0=LD1X", "the template has no marker named LD1X"),
        ("LD1M0", "is not a rename"),
    ] {
        let o = eval(&["--rename", rename]);
        assert!(!o.status.success(), "{rename}");
        assert!(stderr(&o).contains(says), "{rename}: {}", stderr(&o));
    }
}
