//! Loading and saving the real files of ../shared/data: facts a user checks, and saves that keep what the
//! labeller does not own.

use std::path::{Path, PathBuf};

use swarmlabel_io::{Format, IoError, Recording, SaveOptions, load};
use trial::{Origin, Point3};

fn c3d_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for folder in ["trials", "c3d-samples", "edge-cases"] {
        files.extend(fixtures::files_in(folder, &["c3d"]));
    }
    files
}

fn save_and_reload(
    rec: &Recording,
    trial: &trial::Trial,
    dir: &Path,
    name: &str,
    opts: &SaveOptions,
) -> Recording {
    let out = dir.join(name);
    rec.save_as(trial, &out, opts)
        .unwrap_or_else(|e| panic!("{e}"));
    load(&out).unwrap_or_else(|e| panic!("{e}"))
}

/// Same analog values (an integer file written as float stores them as floats: same numbers, other type).
fn assert_same_analog(a: &c3d::C3d, b: &c3d::C3d, name: &str) {
    let (x, y) = (a.analog(), b.analog());
    assert_eq!(
        (x.channels(), x.samples()),
        (y.channels(), y.samples()),
        "{name}"
    );
    for s in 0..x.samples() {
        for ch in 0..x.channels() {
            assert_eq!(
                x.raw_value(s, ch),
                y.raw_value(s, ch),
                "{name}: analog sample {s} channel {ch}"
            );
            assert_eq!(
                x.scaled(s, ch),
                y.scaled(s, ch),
                "{name}: scaled analog sample {s} channel {ch}"
            );
        }
    }
}

#[test]
fn every_data_file_is_read_or_refused_with_a_reason_that_names_it() {
    let mut read = 0;
    let mut refused = Vec::new();
    for folder in ["trials", "c3d-samples", "edge-cases"] {
        for path in fixtures::files_in(folder, &["c3d", "trc", "tsv"]) {
            match load(&path) {
                Ok(_) => read += 1,
                Err(e) => {
                    let msg = e.to_string();
                    assert!(msg.contains(&*path.to_string_lossy()), "{msg}");
                    refused.push(path.file_name().unwrap().to_string_lossy().to_string());
                }
            }
        }
    }
    // Everything reads except the TRC that stops after its second line.
    assert_eq!(refused, ["BTKData--Input__TRCSamples__Truncated.trc"]);
    assert!(read >= 115, "{read}");
}

#[test]
fn every_readable_c3d_saved_as_c3d_keeps_trial_analog_events_and_model_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for path in c3d_files() {
        let Ok(rec) = load(&path) else { continue };
        let back = save_and_reload(
            &rec,
            &rec.trial,
            dir.path(),
            &format!("{checked}.c3d"),
            &SaveOptions::default(),
        );
        let name = path.display();
        let mut want = rec.trial.clone();
        // Frame numbers count from 1: the writer turns a header first frame of 0 (two c3d.org samples) into 1.
        want.first_frame = want.first_frame.max(1);
        assert_eq!(back.trial, want, "{name}");
        let (a, b) = (rec.c3d().unwrap(), back.c3d().unwrap());
        assert_same_analog(a, b, &name.to_string());
        assert_eq!(a.analog().labels, b.analog().labels, "{name}");
        assert_eq!(back.events(), rec.events(), "{name}");
        assert_eq!(back.model_outputs(), rec.model_outputs(), "{name}");
        // Every stored point comes back bit for bit: markers we did not change and model outputs alike.
        assert_eq!(a.points().frames(), b.points().frames(), "{name}");
        for f in 0..a.points().frames() {
            for (p, q) in a.points().frame(f).iter().zip(b.points().frame(f)) {
                if p.is_valid() {
                    let bits =
                        |p: &c3d::Point| [p.x, p.y, p.z, p.residual.word()].map(f32::to_bits);
                    assert_eq!(bits(p), bits(q), "{name} frame {f}");
                } else {
                    assert!(!q.is_valid(), "{name} frame {f}");
                }
            }
        }
        let groups = |c: &c3d::C3d| {
            c.parameters()
                .groups
                .iter()
                .map(|g| g.name.clone())
                .collect::<Vec<_>>()
        };
        // Every group is kept in order; the writer may add POINT (or ANALOG) where a damaged file lost them.
        let (ga, gb) = (groups(a), groups(b));
        let kept: Vec<_> = gb.iter().filter(|g| ga.contains(g)).cloned().collect();
        assert_eq!(kept, ga, "{name}");
        checked += 1;
    }
    assert!(checked >= 100, "{checked}");
}

#[test]
fn markers_analogs_has_51_markers_and_38_analog_channels() {
    let rec = load(&fixtures::trial(
        "pyomeca--tests__data__markers_analogs.c3d",
    ))
    .unwrap();
    assert_eq!(rec.format(), Format::C3d);
    assert_eq!(
        (rec.trial.markers(), rec.trial.frames(), rec.trial.rate_hz),
        (51, 580, 100.0)
    );
    assert_eq!(rec.analog_channels().len(), 38);
    assert_eq!(rec.analog_channels()[0].rate_hz, 2000.0);
    assert_eq!(
        rec.system().as_deref(),
        Some("Vicon Vicon Nexus 2.4.0.91647h")
    );
    assert_eq!(rec.processor().as_deref(), Some("Intel, float"));
}

#[test]
fn plug_in_gait_model_outputs_are_not_markers() {
    let rec = load(&fixtures::trial(
        "BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d",
    ))
    .unwrap();
    let outputs = rec.model_outputs();
    // 80 listed in POINT:ANGLES/FORCES/MOMENTS/POWERS, 19 segments × 4 Plug-in Gait "bone" points, and the
    // centre of mass with its floor projection.
    assert_eq!(outputs.len(), 158);
    assert!(outputs.iter().any(|l| l == "LKneeAngles"), "{outputs:?}");
    assert!(outputs.iter().any(|l| l == "PELO") && rec.trial.index_of("PELO").is_none());
    // The 35 markers of the data README.
    assert_eq!(rec.trial.markers(), 35);
    assert!(rec.trial.index_of("LKneeAngles").is_none());
    assert!(rec.trial.index_of("CentreOfMass").is_none());
    assert!(rec.trial.index_of("LASI").is_some());
    assert_eq!(rec.events().len(), 12);
    assert!(
        rec.events()
            .iter()
            .any(|e| e.label == "Foot Strike" && e.context == "Left")
    );
}

#[test]
fn metre_files_are_millimetres_in_the_trial_and_metres_again_in_the_file() {
    let path = fixtures::trial("kineticstoolkit--data__kinematics_tennis_serve.c3d");
    let rec = load(&path).unwrap();
    assert_eq!(rec.units(), "m");
    let raw = c3d::C3d::read_file(&path).unwrap();
    let p = raw.points().get(0, 0).unwrap();
    let want = Point3::new(
        f64::from(p.x) * 1000.0,
        f64::from(p.y) * 1000.0,
        f64::from(p.z) * 1000.0,
    );
    assert_eq!(rec.trial.get(0, 0), Some(want));
    assert!(
        want.coords.norm() > 100.0,
        "a body marker is more than 10 cm from the origin: {want}"
    );
    let dir = tempfile::tempdir().unwrap();
    let back = save_and_reload(
        &rec,
        &rec.trial,
        dir.path(),
        "m.c3d",
        &SaveOptions::default(),
    );
    assert_eq!(back.units(), "m");
    assert_eq!(back.c3d().unwrap().points().get(0, 0).unwrap().x, p.x);
}

#[test]
fn the_same_trial_reads_alike_from_intel_dec_and_mips_files() {
    let intel = load(&fixtures::sample("sample_01__Eb015pr.c3d")).unwrap();
    for other in ["sample_01__Eb015sr.c3d", "sample_01__Eb015vr.c3d"] {
        let rec = load(&fixtures::sample(other)).unwrap();
        assert_eq!(rec.trial, intel.trial, "{other}");
    }
    // Integer files hold the same trial to within half a step of POINT:SCALE (0.083 mm).
    for other in [
        "sample_01__Eb015pi.c3d",
        "sample_01__Eb015si.c3d",
        "sample_01__Eb015vi.c3d",
    ] {
        let rec = load(&fixtures::sample(other)).unwrap();
        assert_eq!(rec.trial.labels, intel.trial.labels);
        let mut worst = 0.0f64;
        for f in 0..rec.trial.frames() {
            for m in 0..rec.trial.markers() {
                match (rec.trial.get(f, m), intel.trial.get(f, m)) {
                    (Some(a), Some(b)) => worst = worst.max((a - b).amax()),
                    (a, b) => assert_eq!(a.is_some(), b.is_some(), "{other} frame {f} marker {m}"),
                }
            }
        }
        assert!(worst <= 0.5 * 0.0834, "{other}: {worst} mm");
    }
}

#[test]
fn a_labelled_result_is_written_with_everything_else_untouched() {
    let path = fixtures::trial("opensim-core--OpenSim__Tests__shared__walking5.c3d");
    let rec = load(&path).unwrap();
    let mut t = rec.trial.clone();
    // What a labeller does: rename a trajectory, fill a gap, drop a ghost point.
    let m = 3;
    let old_name = t.labels[m].clone();
    t.labels[m] = "RENAMED".into();
    let (f_gap, m_gap) = (0..t.frames())
        .flat_map(|f| (0..t.markers()).map(move |m| (f, m)))
        .find(|&(f, m)| t.get(f, m).is_none() && m != 0)
        .unwrap();
    t.set_with_origin(
        f_gap,
        m_gap,
        Some(Point3::new(100.0, 200.0, 300.0)),
        Origin::Filled,
    );
    let f_drop = (0..t.frames()).find(|&f| t.get(f, 0).is_some()).unwrap();
    t.set(f_drop, 0, None);

    let dir = tempfile::tempdir().unwrap();
    let back = save_and_reload(
        &rec,
        &t,
        dir.path(),
        "labelled.c3d",
        &SaveOptions::default(),
    );
    assert_eq!(back.trial, t);
    assert_eq!(back.trial.origin(f_gap, m_gap), Origin::Filled);
    let (a, b) = (rec.c3d().unwrap(), back.c3d().unwrap());
    assert!(b.points().index_of(&old_name).is_none());
    // C3D User Guide: an interpolated point has residual 0 and camera mask 0; a missing one a negative word.
    assert_eq!(b.points().get(f_gap, m_gap).unwrap().residual.word(), 0.0);
    assert_eq!(b.points().get(f_drop, 0).unwrap().residual.word(), -1.0);
    assert_eq!(
        a.analog().raw(),
        b.analog().raw(),
        "float file: analog bit for bit"
    );
    // A measured point we did not touch keeps its coordinates bit for bit. walking5 (Vicon) stores residual 0
    // for every point, so once it holds a filled point its measured ones get the smallest measured residual
    // (word 1, camera mask 0) to stay measured on reading.
    let (f, k) = (0..t.frames())
        .flat_map(|f| (1..t.markers()).map(move |k| (f, k)))
        .find(|&(f, k)| {
            a.points().get(f, k).unwrap().is_valid() && (f, k) != (f_gap, m_gap) && k != m
        })
        .unwrap();
    let (p, q) = (a.points().get(f, k).unwrap(), b.points().get(f, k).unwrap());
    assert_eq!(
        [p.x, p.y, p.z].map(f32::to_bits),
        [q.x, q.y, q.z].map(f32::to_bits)
    );
    assert_eq!((p.residual.word(), q.residual.word()), (0.0, 1.0));
    assert_eq!(back.trial.origin(f, k), Origin::Measured);
}

#[test]
fn saving_never_overwrites_the_input_or_an_existing_file_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.c3d");
    std::fs::copy(
        fixtures::trial("pyorerun--examples__c3d__Running_0002.c3d"),
        &input,
    )
    .unwrap();
    let before = std::fs::read(&input).unwrap();
    let rec = load(&input).unwrap();
    let e = rec
        .save_as(&rec.trial, &input, &SaveOptions::default())
        .unwrap_err();
    assert!(matches!(e, IoError::WouldOverwriteInput { .. }), "{e}");
    assert_eq!(std::fs::read(&input).unwrap(), before);

    let out = dir.path().join("out.trc");
    rec.save_as(&rec.trial, &out, &SaveOptions::default())
        .unwrap();
    let e = rec
        .save_as(&rec.trial, &out, &SaveOptions::default())
        .unwrap_err();
    assert!(e.to_string().contains("the file exists"), "{e}");
    rec.save_as(
        &rec.trial,
        &out,
        &SaveOptions {
            force: true,
            ..SaveOptions::default()
        },
    )
    .unwrap();
}

#[test]
fn c3d_to_trc_and_csv_keeps_names_points_and_missing_cells() {
    let rec = load(&fixtures::trial(
        "kineticstoolkit--data__kinematics_tennis_serve_nan.c3d",
    ))
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    for ext in ["trc", "csv"] {
        let back = save_and_reload(
            &rec,
            &rec.trial,
            dir.path(),
            &format!("serve.{ext}"),
            &SaveOptions::default(),
        );
        assert_eq!(back.trial.labels, rec.trial.labels, "{ext}");
        assert_eq!(back.trial.rate_hz, 50.0, "{ext}");
        for f in 0..rec.trial.frames() {
            for m in 0..rec.trial.markers() {
                match (rec.trial.get(f, m), back.trial.get(f, m)) {
                    // Written as the shortest decimal of the stored float: within half a float step of it.
                    (Some(a), Some(b)) => {
                        assert!(
                            (a - b).amax() <= 6e-8 * a.coords.amax() + 1e-9,
                            "{ext} frame {f}: {a} vs {b}"
                        )
                    }
                    (a, b) => assert_eq!(a, b, "{ext} frame {f} marker {m}"),
                }
            }
        }
    }
    let csv = std::fs::read_to_string(dir.path().join("serve.csv")).unwrap();
    assert!(csv.starts_with("Frame,Time,Derrick:"), "{}", &csv[..60]);
}

#[test]
fn integer_dec_files_can_be_written_in_their_own_format() {
    let rec = load(&fixtures::sample("sample_02__dec_int.c3d")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = SaveOptions {
        c3d_like_input: true,
        ..SaveOptions::default()
    };
    let back = save_and_reload(&rec, &rec.trial, dir.path(), "dec.c3d", &opts);
    assert_eq!(back.processor(), rec.processor());
    assert_eq!(
        back.processor().as_deref(),
        Some("DEC, integer (scale 0.28118187)")
    );
    assert_eq!(back.trial, rec.trial);
    let default = save_and_reload(
        &rec,
        &rec.trial,
        dir.path(),
        "intel.c3d",
        &SaveOptions::default(),
    );
    assert_eq!(default.processor().as_deref(), Some("Intel, float"));
    assert_eq!(default.trial, rec.trial);
}

#[test]
fn a_trajectory_added_by_the_labeller_goes_before_the_kept_model_outputs() {
    let rec = load(&fixtures::trial(
        "BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d",
    ))
    .unwrap();
    let mut t = rec.trial.clone();
    let new = t.add_trajectory("NEW1".into());
    t.set(5, new, Some(Point3::new(1.0, 2.0, 3.0)));
    let dir = tempfile::tempdir().unwrap();
    let back = save_and_reload(&rec, &t, dir.path(), "added.c3d", &SaveOptions::default());
    assert_eq!(back.trial, t);
    assert_eq!(back.model_outputs(), rec.model_outputs());
    let (a, b) = (rec.c3d().unwrap(), back.c3d().unwrap());
    assert_eq!(b.points().count(), a.points().count() + 1);
    assert_eq!(b.points().labels[t.markers() - 1], "NEW1");
    // Model outputs keep their data bit for bit, now after the markers.
    let knee = a.points().index_of("LKneeAngles").unwrap();
    let knee_back = b.points().index_of("LKneeAngles").unwrap();
    assert_eq!(
        knee_back,
        t.markers()
            + rec
                .model_outputs()
                .iter()
                .position(|l| l == "LKneeAngles")
                .unwrap()
    );
    for f in 0..a.points().frames() {
        assert_eq!(
            a.points().get(f, knee),
            b.points().get(f, knee_back),
            "frame {f}"
        );
    }
}

#[test]
fn a_qualisys_tsv_becomes_a_trc_with_its_own_times_and_the_new_file_name() {
    let rec = load(&fixtures::trial(
        "hand_embodiment-dfki--test__data__recording.tsv",
    ))
    .unwrap();
    assert_eq!(rec.format(), Format::Tsv);
    let dir = tempfile::tempdir().unwrap();
    let back = save_and_reload(
        &rec,
        &rec.trial,
        dir.path(),
        "hand.trc",
        &SaveOptions::default(),
    );
    assert_eq!(back.trial, rec.trial);
    assert_eq!(
        back.system().as_deref(),
        Some("TRC (PathFileType 4, hand.trc)")
    );
    let text = std::fs::read_to_string(dir.path().join("hand.trc")).unwrap();
    assert!(
        text.lines()
            .nth(6)
            .unwrap()
            .starts_with("1\t0\t110.406\t135.075\t460.584\t")
    );
    assert!(text.lines().last().unwrap().starts_with("6000\t59.99\t"));
}

#[test]
fn the_hole_trial_has_35_plug_in_gait_markers_and_66_ghosts() {
    let rec = load(&fixtures::trial(
        "BTKData--Input__C3DSamples__PiG__PiG_Calibration-FlatFoot-Hole.c3d",
    ))
    .unwrap();
    assert_eq!(rec.trial.markers(), 101);
    let ghosts = rec
        .trial
        .labels
        .iter()
        .filter(|l| l.starts_with('*'))
        .count();
    assert_eq!(ghosts, 66, "{:?}", rec.trial.labels);
    for m in ["LASI", "RASI", "LPSI", "RPSI", "LKNE", "RTOE", "C7", "CLAV"] {
        assert!(rec.trial.index_of(m).is_some(), "{m}");
    }
}

/// The 1 KB file of fuzz/REGRESSIONS.md case 3: POINT:LABELS as a char parameter of 10 dimensions (0, then
/// 255 nine times) and no data, whose element count overflows.
fn labels_with_overflowing_dimensions() -> Vec<u8> {
    let mut b = vec![0u8; 1024];
    b[0] = 2;
    b[1] = 0x50;
    b[6] = 1;
    b[512 + 2] = 1;
    b[512 + 3] = 84;
    b[516..526].copy_from_slice(&[5, 0xff, b'P', b'O', b'I', b'N', b'T', 3, 0, 0]);
    let mut param = vec![
        6u8, 1, b'L', b'A', b'B', b'E', b'L', b'S', 0, 0, 0xff, 10, 0,
    ];
    param.extend([255u8; 9]);
    param.push(0);
    b[526..526 + param.len()].copy_from_slice(&param);
    b
}

#[test]
fn a_hostile_c3d_gives_a_reading_or_an_error_naming_the_file_never_a_crash() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hostile.c3d");
    std::fs::write(&path, labels_with_overflowing_dimensions()).unwrap();
    match load(&path) {
        Ok(rec) => assert_eq!(rec.trial.markers(), 0),
        Err(e) => assert!(e.to_string().contains("hostile.c3d"), "{e}"),
    }
}

/// (measured, filled) points of a trial.
fn origins(t: &trial::Trial) -> (usize, usize) {
    let mut n = (0, 0);
    for f in 0..t.frames() {
        for m in 0..t.markers() {
            if t.get(f, m).is_some() {
                match t.origin(f, m) {
                    Origin::Measured => n.0 += 1,
                    Origin::Filled => n.1 += 1,
                }
            }
        }
    }
    n
}

#[test]
fn a_vicon_file_without_residuals_is_measured_and_keeps_what_fill_adds_apart() {
    let path = fixtures::trial("biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d");
    let rec = load(&path).unwrap();
    let c = rec.c3d().unwrap();
    // Nexus stores residual word 0 (camera mask 0) for every point of this file ...
    let p = c.points();
    assert!((0..p.frames()).all(|f| {
        p.frame(f)
            .iter()
            .all(|q| !q.is_valid() || q.residual.word() == 0.0)
    }));
    // ... which the trial reads as measured, not as a trial that was all interpolated.
    let (measured, filled) = origins(&rec.trial);
    assert!(measured > 10_000, "{measured}");
    assert_eq!(filled, 0);

    // Labelling only (a rename): every stored point comes back bit for bit.
    let mut t = rec.trial.clone();
    t.labels[0] = "RENAMED".into();
    let dir = tempfile::tempdir().unwrap();
    let back = save_and_reload(&rec, &t, dir.path(), "renamed.c3d", &SaveOptions::default());
    let (a, b) = (c.points(), back.c3d().unwrap().points());
    for f in 0..a.frames() {
        let bits = |p: &c3d::Point| [p.x, p.y, p.z, p.residual.word()].map(f32::to_bits);
        assert!(
            a.frame(f)
                .iter()
                .zip(b.frame(f))
                .all(|(p, q)| bits(p) == bits(q)),
            "frame {f}"
        );
    }
    assert_eq!(origins(&back.trial), (measured, 0));

    // A filled gap stays filled after a save and reload, and the measured points stay measured.
    let mut t = rec.trial.clone();
    let (fg, mg) = (0..t.frames())
        .flat_map(|f| (0..t.markers()).map(move |m| (f, m)))
        .find(|&(f, m)| t.get(f, m).is_none())
        .unwrap();
    t.set_with_origin(fg, mg, Some(Point3::new(1.0, 2.0, 3.0)), Origin::Filled);
    let back = save_and_reload(&rec, &t, dir.path(), "filled.c3d", &SaveOptions::default());
    assert_eq!(back.trial.origin(fg, mg), Origin::Filled);
    assert_eq!(origins(&back.trial), (measured, 1));
    assert_eq!(back.trial, t);
}

#[test]
fn in_a_file_with_residuals_a_residual_of_zero_is_still_interpolated() {
    // sample_02 (pc_real) stores residuals for 2973 of its 2976 valid points; the 3 with word 0 are
    // interpolated (C3D User Guide).
    let rec = load(&fixtures::sample("sample_02__pc_real.c3d")).unwrap();
    let p = rec.c3d().unwrap().points();
    let zero: Vec<(usize, usize)> = (0..p.frames())
        .flat_map(|f| (0..p.count()).map(move |i| (f, i)))
        .filter(|&(f, i)| {
            p.get(f, i)
                .is_some_and(|q| q.is_valid() && q.residual.word() == 0.0)
        })
        .collect();
    assert_eq!(zero.len(), 3);
    let (measured, filled) = origins(&rec.trial);
    assert_eq!(filled, 3);
    assert!(measured > 2900, "{measured}");
    // The trial's columns are the file's points here (no model outputs).
    assert_eq!(rec.trial.markers(), p.count());
    for (f, i) in zero {
        assert_eq!(
            rec.trial.origin(f, i),
            Origin::Filled,
            "frame {f} point {i}"
        );
    }
}

#[test]
fn segment_axes_and_joint_centres_of_a_foot_model_are_not_markers() {
    let rec = load(&fixtures::trial(
        "biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d",
    ))
    .unwrap();
    // LFOF0..LFOF3: a foot segment's origin and three axis points 50 mm from it, listed in no POINT parameter
    // and found by their geometry; LHJC: a hip joint centre.
    for output in ["LFOF0", "LFOF3", "RHDF1", "LHLX2", "LHJC", "RAJC"] {
        assert!(
            rec.trial.index_of(output).is_none(),
            "{output} read as a marker"
        );
        assert!(rec.model_outputs().iter().any(|l| l == output), "{output}");
    }
    // The markers of the same foot stay: LTOE, LHLX and the tibia markers LTIB (and LTIB1..3, which are not axes).
    for marker in ["LTOE", "LHLX", "LTIB", "LTIB1", "LHEE", "LASI"] {
        assert!(rec.trial.index_of(marker).is_some(), "{marker} missing");
    }
    assert_eq!(rec.trial.markers(), 71);
}

#[test]
fn virtual_copies_of_markers_are_not_markers() {
    // The foot model places LHE1 on LHEE (within 1.5 mm in every frame): one marker, not two. The copy is kept
    // aside with the model outputs and the real marker stays.
    let rec = load(&fixtures::trial(
        "biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d",
    ))
    .unwrap();
    for (copy, marker) in [("LHE1", "LHEE"), ("RHE1", "RHEE")] {
        assert!(
            rec.trial.index_of(copy).is_none(),
            "{copy} read as a marker"
        );
        assert!(rec.model_outputs().iter().any(|l| l == copy), "{copy}");
        assert!(rec.trial.index_of(marker).is_some(), "{marker} missing");
    }
    // In the static trial LD1M0 is an exact copy of LD1M.
    let rec = load(&fixtures::trial(
        "biomechzoo-mcgill--HC002D__Static__HC002D02.c3d",
    ))
    .unwrap();
    assert!(rec.trial.index_of("LD1M0").is_none());
    assert!(rec.trial.index_of("LD1M").is_some());
}

#[test]
fn segment_points_of_integer_files_and_of_vicons_own_order_are_not_markers() {
    // Sample 03's gait-pig.c3d writes each Plug-in Gait segment origin, proximal, anterior, lateral (PELO PELP
    // PELA PELL); sample 11's 2198928.c3d stores its trunk axes (o_Trunk, x_Trunk, …) as integers in steps of
    // 0.104 mm, which round their lengths and right angles beyond a float file's precision. Read as markers,
    // they were ghosts beside the markers of every frame.
    let rec = load(&fixtures::sample("sample_03__gait-pig.c3d")).unwrap();
    for output in ["A22:PELO", "A22:PELP", "A22:LFEA", "A22:RTOL"] {
        assert!(
            rec.trial.index_of(output).is_none(),
            "{output} read as a marker"
        );
    }
    assert_eq!(rec.trial.markers(), 13, "{:?}", rec.trial.labels);
    let rec = load(&fixtures::sample("sample_11__2198928.c3d")).unwrap();
    for output in ["o_Trunk", "x_Trunk", "y_Trunk", "z_Trunk"] {
        assert!(
            rec.trial.index_of(output).is_none(),
            "{output} read as a marker"
        );
    }
    for marker in ["LASI", "RKNE", "C7", "LSC", "SACR"] {
        assert!(rec.trial.index_of(marker).is_some(), "{marker} missing");
    }
}
