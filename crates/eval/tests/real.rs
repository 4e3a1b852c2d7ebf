//! The robust labeller on the real trials of `../shared/data`, under the evaluation protocols: static-calibrated
//! (HC002D's static trial, labelling their walk and turn) and self-calibrated. Most trials are cut to their first few
//! hundred frames to keep the test quick; the failures fixed on whole trials (a wrong first boot, markers lost after
//! occlusions) are checked on those whole trials. All of them are measured by `swarmlabel eval` (see the README).

use label::calibration::{CalibrateOptions, calibrate};
use label::template::Template;
use swarmlabel_eval::{CorruptOptions, Method, Protocol, Rotate, evaluate};
use trial::Trial;

fn load(name: &str, frames: usize) -> Trial {
    let t = mocap_io::load(&fixtures::trial(name)).unwrap().trial;
    let n = frames.min(t.frames()) * t.markers();
    let mut cut =
        Trial::from_points(t.labels.clone(), t.rate_hz, t.points()[..n].to_vec()).unwrap();
    cut.first_frame = t.first_frame;
    cut
}

fn run(
    t: &Trial,
    template: &Template,
    protocol: Protocol,
    rotate: Rotate,
) -> swarmlabel_eval::Evaluation {
    run_with(
        t,
        template,
        CorruptOptions {
            protocol,
            rotate,
            ..Default::default()
        },
    )
}

/// As [`run`], with any corruption (its vertical taken from the template).
fn run_with(
    t: &Trial,
    template: &Template,
    options: CorruptOptions,
) -> swarmlabel_eval::Evaluation {
    let options = CorruptOptions {
        up: template.up,
        ..options
    };
    let e = evaluate(t, template, Method::Auto, &options);
    eprintln!(
        "{:?} {:?} {:?} seed {}: accuracy {:.4} F1 {:.4}",
        options.protocol,
        options.rotate,
        options.input,
        options.seed,
        e.scores.accuracy,
        e.scores.f1
    );
    e
}

/// The labelling named at least `floor` of the real-marker points right; `what` says which run, when several.
fn assert_accuracy(e: &swarmlabel_eval::Evaluation, floor: f64, what: &str) {
    assert!(
        e.scores.accuracy >= floor,
        "{what} accuracy {:.4} < {floor}",
        e.scores.accuracy
    );
}

/// The whole trial, its template calibrated from itself, labelled under `protocol` and `rotate` (seed 1).
fn self_calibrated_whole(
    name: &str,
    protocol: Protocol,
    rotate: Rotate,
) -> swarmlabel_eval::Evaluation {
    self_calibrated_whole_with(
        name,
        CorruptOptions {
            protocol,
            rotate,
            ..Default::default()
        },
    )
}

/// As [`self_calibrated_whole`], with any corruption.
fn self_calibrated_whole_with(name: &str, options: CorruptOptions) -> swarmlabel_eval::Evaluation {
    let t = load(name, usize::MAX);
    let template = calibrate(&t, &CalibrateOptions::default()).unwrap();
    run_with(&t, &template, options)
}

/// The template calibrated from the whole of trial `name`.
fn template_of(name: &str) -> Template {
    calibrate(&load(name, usize::MAX), &CalibrateOptions::default()).unwrap()
}

/// c3d.org sample `name` (in `../shared/data/c3d-samples`), labelled against the template calibrated from itself
/// under `protocol` and `rotate` with `seed`.
fn self_calibrated_sample(
    name: &str,
    protocol: Protocol,
    rotate: Rotate,
    seed: u64,
) -> swarmlabel_eval::Evaluation {
    let t = mocap_io::load(&fixtures::sample(name)).unwrap().trial;
    let template = calibrate(&t, &CalibrateOptions::default()).unwrap();
    run_with(
        &t,
        &template,
        CorruptOptions {
            protocol,
            rotate,
            seed,
            ..Default::default()
        },
    )
}

const HC002D_STATIC: &str = "biomechzoo-mcgill--HC002D__Static__HC002D02.c3d";

/// The whole of trial `name`, labelled against the template of the static trial `statik`.
fn static_calibrated(
    statik: &str,
    name: &str,
    protocol: Protocol,
    rotate: Rotate,
    seed: u64,
) -> swarmlabel_eval::Evaluation {
    run_with(
        &load(name, usize::MAX),
        &template_of(statik),
        CorruptOptions {
            protocol,
            rotate,
            seed,
            ..Default::default()
        },
    )
}

/// HC002D's whole straight walk, labelled against the template of their static trial.
fn static_walk(protocol: Protocol, rotate: Rotate, seed: u64) -> swarmlabel_eval::Evaluation {
    static_calibrated(
        HC002D_STATIC,
        "biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d",
        protocol,
        rotate,
        seed,
    )
}

#[test]
fn static_calibrated_walk_and_turn() {
    let template = template_of(HC002D_STATIC);
    // (trial, protocol, rotation, accuracy floor): measured values in the comments.
    for (name, protocol, rotate, floor) in [
        // Measured 1.000 and 0.896 (0.970 and 0.880 before the orientation checks undid a LASI/RASI mirror): a
        // standing template on a walking subject; limbs are the hard part. (Before the
        // foot model's segment axes and joint centres were recognised as model outputs they counted as
        // markers, easy ones, and these read 0.848 and 0.747; then 0.746 and 0.690 until the virtual copies of
        // markers, LD1M0 on LD1M, were left out and the whole-trial consistency search came.)
        (
            "biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d",
            Protocol::Clean,
            Rotate::None,
            0.99,
        ),
        (
            "biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d",
            Protocol::Soma,
            Rotate::Yaw,
            0.86,
        ),
    ] {
        let t = load(name, 200);
        let e = run(&t, &template, protocol, rotate);
        assert_accuracy(&e, floor, name);
    }
}

/// HC002D's static template groups markers by proximity, and one group holds the left thigh and shank markers
/// around the knee. Labelling the whole walk turned in SO(3) (clean, seed 2), the first labelling boots with that
/// group rigid, names none of LTHI, LKNE and LTIB3 and swaps LHFB with LTUB for the whole trial: measured 0.9253.
/// Refitted from that labelling's motion, the template splits thigh from shank, and the second labelling names
/// every point right: measured 1.0.
#[test]
fn a_standing_template_refitted_from_the_walk_names_the_knee() {
    let e = static_walk(Protocol::Clean, Rotate::So3, 2);
    assert_accuracy(&e, 0.999, "walk");
}

/// The refit's second labelling of the walk under soma (no rotation, seed 3) is right everywhere, where the first
/// has three left-hand markers named round a cycle and LELB unnamed (measured 0.9489). Judged each on the segments
/// its own names show rigid, the first scored better and was kept; judged both on the pairs either shows rigid,
/// the second is: measured 1.0.
#[test]
fn both_labellings_are_judged_on_the_same_pairs() {
    let e = static_walk(Protocol::Soma, Rotate::None, 3);
    assert_accuracy(&e, 0.999, "walk");
}

/// HC002D's pelvis (SACR, RASI, LASI) is a triangle of 168, 170 and 168 mm, whose names turned a third of a turn
/// fit every pair within it. Labelling the whole turn about the vertical (clean, seed 3) against the static's
/// template, the names ended with SACR's point named as the lab's virtual hip joint centre and LASI unnamed over
/// the whole trial (measured 0.9701); put back where the template holds them, all are right: measured 1.0.
#[test]
fn a_pelvis_whose_names_fit_it_turned_is_named_where_the_template_holds_it() {
    let e = static_calibrated(
        HC002D_STATIC,
        "biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d",
        Protocol::Clean,
        Rotate::Yaw,
        3,
    );
    assert_accuracy(&e, 0.999, "turn");
}

/// HC002D's left wrist bar and hand marker are 56, 67 and 62 mm apart walking, 59, 68 and 66 in the static: swapped,
/// the bar's names fit the static's template within the boot's tolerance (13 mm) as well as the truth. Labelling
/// the turn under soma about the vertical (seed 6) kept them swapped over the whole trial (measured 0.9690) until
/// chains of swapped names were looked for on a standing template's segments, held to the static's distances
/// within 4 mm + 3 %: measured 1.0.
#[test]
fn a_wrist_bar_whose_names_fit_swapped_is_not_swapped_over_the_turn() {
    let e = static_calibrated(
        HC002D_STATIC,
        "biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d",
        Protocol::Soma,
        Rotate::Yaw,
        6,
    );
    assert_accuracy(&e, 0.999, "turn");
}

/// Over the walk turned in SO(3) under soma (seed 1) the same wrist bar ended swapped over all its fragments: the
/// refitted template had learnt the swap from the first labelling, and the chain's checks against the static's
/// segment, 93 of them (127 of error as named, none swapped), were under the 100 a template from motion's
/// chains need (measured 0.9698). A standing segment's chains need a quarter of those: measured 1.0.
#[test]
fn a_wrist_bar_swapped_over_the_walk_is_put_back_on_few_checks() {
    let e = static_walk(Protocol::Soma, Rotate::So3, 1);
    assert_accuracy(&e, 0.999, "walk");
}

/// The standing template ties the hanging left wrist to the left hip bone (its group is topped up with its nearest
/// neighbours). Walking, the wrist swings, and the labeller stops checking that pair; the quality report says so and
/// no longer lists it as out of tolerance in all 255 frames, as it did.
#[test]
fn the_report_lists_the_standing_pairs_the_walk_shows_loose_instead_of_their_violations() {
    let template = template_of(HC002D_STATIC);
    let walk = load(
        "biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d",
        usize::MAX,
    );
    let (_, report) = label::auto::label(&walk, &template, &label::auto::AutoOptions::default());
    let wrist_hip =
        |p: &[String]| p.contains(&"LWRA".to_string()) && p.contains(&"LASI".to_string());
    assert!(
        report.loose_pairs.iter().any(|p| wrist_hip(p)),
        "{:?}",
        report.loose_pairs
    );
    for v in &report.segment_violations {
        assert!(
            !report
                .loose_pairs
                .iter()
                .any(|p| p.iter().all(|m| v.markers.contains(m))),
            "{:?} is loose and reported as a violation",
            v.markers
        );
    }
}

/// OpenSim's subject01 stands for their static trial in a T-pose (arms held out) and walks with the arms down, the
/// shoulders lower by 30-80 mm. Against that template few boots of the walk verify 60% of its markers: under
/// soma with a yaw, on seed 3, none of its 32 tries reached it and nothing was labelled (measured 0.0). With a
/// standing template the best first boot is taken when it verifies 40%: the legs, pelvis and head were then
/// named, the arms not (0.8378). The arms are now named by the distances the walk shows rigid on them
/// ([`label::pose_free`]): measured 0.9537, and 1.0 under clean + so3 (was 0.8130). The fragment refinement then
/// stopped naming fragments, by the T-pose's distances across the shoulder, as arm markers the labelling hardly
/// held and the template puts far from them: measured 1.0.
#[test]
fn a_t_pose_template_names_the_hanging_arms_of_the_walk() {
    for (protocol, rotate, seed, floor) in [
        (Protocol::Soma, Rotate::Yaw, 3, 0.99),
        (Protocol::Clean, Rotate::So3, 1, 0.999),
    ] {
        let e = static_calibrated(
            "opensim-models--Pipelines__Gait2392_Simbody__subject01_static.trc",
            "opensim-models--Pipelines__Gait2392_Simbody__subject01_walk1.trc",
            protocol,
            rotate,
            seed,
        );
        assert_accuracy(&e, floor, "walk");
    }
    // The quality report says which names came from the distances alone: the arms'.
    let mut walk = load(
        "opensim-models--Pipelines__Gait2392_Simbody__subject01_walk1.trc",
        usize::MAX,
    );
    walk.labels = (0..walk.markers()).map(|k| format!("*{k}")).collect();
    let template = template_of("opensim-models--Pipelines__Gait2392_Simbody__subject01_static.trc");
    let (_, report) = label::auto::label(&walk, &template, &label::auto::AutoOptions::default());
    for arm in ["R.Elbow", "L.Elbow", "R.Wrist.Med", "L.Wrist.Lat"] {
        assert!(
            report.named_by_distances.iter().any(|m| m == arm),
            "{:?}",
            report.named_by_distances
        );
    }
    assert!(
        report.named_by_distances.iter().all(|m| m.contains("Elbow")
            || m.contains("Wrist")
            || m.contains("Bicep")
            || m.contains("Acromium")),
        "{:?}",
        report.named_by_distances
    );
    assert!(report.summary().contains("rigid distances alone"));
}

/// A T-pose template's arm pairs, rigid in the walk at other distances than standing, do not judge which of the
/// two labellings is kept: subject01's walk under soma + so3 (seed 10) kept the first (measured 0.9607), whose arms
/// are partly unnamed, because naming them right disagreed with the T-pose; the refitted one is kept now:
/// measured 1.0.
#[test]
fn a_t_pose_templates_arm_pairs_do_not_judge_the_refit() {
    let e = static_calibrated(
        "opensim-models--Pipelines__Gait2392_Simbody__subject01_static.trc",
        "opensim-models--Pipelines__Gait2392_Simbody__subject01_walk1.trc",
        Protocol::Soma,
        Rotate::So3,
        10,
    );
    assert_accuracy(&e, 0.995, "walk");
}

/// A template from a static trial has markers taken off before the motion trials (HC002D's static has 15 the turn
/// lacks: medial malleoli, knee-axis wands, virtual points). Ghosts near where they would be used to get their
/// names for a few frames, each a name with no right answer in the turn, so a class with an F1 of 0: the turn's F1
/// under soma + yaw was 0.9651 at 0.9930 accuracy (seed 1). Names held only by a few short fragments over the
/// whole trial are now withdrawn: measured F1 0.9788, accuracy unchanged. (LD1M0, the turn's name for the static's
/// LD1M, is read as LD1M, as `eval --rename` does.)
#[test]
fn a_static_templates_markers_the_motion_trial_lacks_are_not_given_to_ghosts() {
    let template = template_of(HC002D_STATIC);
    let mut turn = load("biomechzoo-mcgill--HC002D__Turn__HC002D25.c3d", usize::MAX);
    for l in turn.labels.iter_mut() {
        if let Some(side) = l.strip_suffix("D1M0") {
            *l = format!("{side}D1M");
        }
    }
    let e = run(&turn, &template, Protocol::Soma, Rotate::Yaw);
    assert_accuracy(&e, 0.99, "turn");
    assert!(e.scores.f1 >= 0.975, "F1 {:.4}", e.scores.f1);
}

#[test]
fn self_calibrated_trials() {
    for (name, frames, protocol, rotate, floor) in [
        // Measured 1.0, 1.0, 0.997 (PiG soma + yaw with seed 1 was 0.944 before the boot cross-check and the
        // consistency search).
        (
            "opensim-core--OpenSim__Tests__shared__walking5.c3d",
            300,
            Protocol::Clean,
            Rotate::None,
            0.999,
        ),
        (
            "BTKData--Input__TRCSamples__MOTEK__ballet_reduced.trc",
            100,
            Protocol::Soma,
            Rotate::So3,
            0.995,
        ),
        (
            "BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d",
            315,
            Protocol::Soma,
            Rotate::Yaw,
            0.99,
        ),
    ] {
        let t = load(name, frames);
        let template = calibrate(&t, &CalibrateOptions::default()).unwrap();
        let e = run(&t, &template, protocol, rotate);
        assert_accuracy(&e, floor, name);
    }
}

/// A wrong first boot is not carried for the whole trial: in Kinetics Toolkit's tennis serve the first accepted
/// boot swaps LANK/LHEE and names LTOE as LTIB, and tracking kept those names on the whole fragments (accuracy
/// 0.8835 on the clean protocol, 7 of 39 fragments wrong). Independent boots spread over the trial, whose names are
/// taken where they fit the template's pair distances better over the whole trial, repair it.
#[test]
fn tennis_serve_clean_is_not_stuck_with_its_first_boot() {
    let e = self_calibrated_whole(
        "kineticstoolkit--data__kinematics_tennis_serve.c3d",
        Protocol::Clean,
        Rotate::None,
    );
    // Measured 0.9999 (was 0.8835 with 3863 wrong and 1097 unnamed).
    assert_accuracy(&e, 0.999, "");
    assert!(e.scores.wrong_name <= 20, "{} wrong", e.scores.wrong_name);
}

/// PiG Motion under the soma protocol turned about the vertical (seed 1): tracking kept RWRA and RWRB swapped for
/// the whole trial (accuracy 0.9441). The pair distances barely tell the two wrist-bar markers apart, but most of
/// the independent boots ask for the same swap.
#[test]
fn pig_motion_soma_yaw_wrist_bar_is_not_swapped() {
    let e = self_calibrated_whole(
        "BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d",
        Protocol::Soma,
        Rotate::Yaw,
    );
    // Measured 0.9996 (0.9922 before the whole-trial consistency search).
    assert_accuracy(&e, 0.99, "");
}

/// Markers re-appearing after an occlusion are named again: the whole of BTK's Gait.trc under the soma protocol
/// (occlusion bursts, ghosts, extra fragment breaks), turned about the vertical. Before fragments left unnamed by
/// tracking were linked to the name they continue, 302 of its 7807 marker points stayed unnamed (accuracy 0.961).
#[test]
fn gait_trc_under_soma_is_named_almost_completely() {
    let e = self_calibrated_whole(
        "BTKData--Input__TRCSamples__Gait.trc",
        Protocol::Soma,
        Rotate::Yaw,
    );
    eprintln!(
        "accuracy {:.4} unnamed {} wrong {} ghosts named {}/{}",
        e.scores.accuracy,
        e.scores.unnamed,
        e.scores.wrong_name,
        e.scores.ghosts_named,
        e.scores.ghosts
    );
    // Measured 0.9994: 5 wrong, none unnamed, 20 of 1043 ghosts named.
    assert_accuracy(&e, 0.995, "");
    assert!(e.scores.unnamed <= 20, "{} unnamed", e.scores.unnamed);
    assert!(
        e.scores.ghosts_named * 100 <= 3 * e.scores.ghosts,
        "{} ghosts named",
        e.scores.ghosts_named
    );
}

/// Knots of wrong names are undone over the whole trial: in the tennis serve with NaNs under soma + yaw (seed 1),
/// the first boot put the pelvis names on a hand hanging beside the hip, and tracking carried RASI, LASI and RPSI
/// onto each other's fragments for hundreds of frames, each wrong fragment blocking the right one (accuracy
/// 0.9215: 1915 points wrongly named, 1110 unnamed). The local search on the pair distances of the whole trial
/// ([`label::consistency`]) repairs most of it.
#[test]
fn tennis_serve_wrong_names_blocking_right_ones_are_repaired() {
    let e = self_calibrated_whole(
        "kineticstoolkit--data__kinematics_tennis_serve_nan.c3d",
        Protocol::Soma,
        Rotate::Yaw,
    );
    // Measured 0.9801 (0.9749 before the orientation checks).
    assert_accuracy(&e, 0.97, "");
    assert!(e.scores.wrong_name <= 1200, "{} wrong", e.scores.wrong_name);
}

/// Two foot markers swapped for 200 frames are put back by the one neighbour rigidly tied to one of them: in
/// OpenSim's dataWithNaNs under soma (seed 8) LTOE and LMT5 carried each other's names over frames 218–426
/// (measured 0.9777). The heel marker is 237 ± 1 mm from LTOE and 217 ± 11 from LMT5, which the swap of two names
/// took as telling nothing (under two of the larger deviation apart): measured 1.0.
#[test]
fn two_toe_markers_swapped_are_told_apart_by_the_heel_rigidly_tied_to_one() {
    let e = self_calibrated_whole_with(
        "opensim-core--OpenSim__Common__Test__dataWithNaNsWithSpaces.trc",
        CorruptOptions {
            protocol: Protocol::Soma,
            rotate: Rotate::None,
            seed: 8,
            ..Default::default()
        },
    );
    assert_accuracy(&e, 0.995, "");
}

/// A forearm plate, two wrist markers and a hand marker named shifted round one another are put back as one
/// cluster of seven: PronetoRun01 under soma + so3 (seed 7) carried RFADA as RFADP, RULN as RRAD and so on over
/// frames 896–1246 of the run (measured 0.9797 with clusters of at most five); measured 0.9913.
#[test]
fn a_forearm_plate_with_its_wrist_named_round_itself_gets_its_names_back() {
    let e = self_calibrated_whole_with(
        "auto-marker-label--data__transfer_learning_data__PronetoRun01.c3d",
        CorruptOptions {
            protocol: Protocol::Soma,
            rotate: Rotate::So3,
            seed: 7,
            ..Default::default()
        },
    );
    assert_accuracy(&e, 0.988, "");
}

/// Anonymous per-frame points are linked into fragments where they leave no doubt, so a fast-swinging limb is
/// not lost between two frames: PiG Motion under soma + yaw with every frame's points shuffled (seed 1) was named
/// 90.20% before the linking, as fragments it is named like tracklets input.
#[test]
fn pig_motion_points_input_is_named_like_fragments() {
    let e = self_calibrated_whole_with(
        "BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d",
        CorruptOptions {
            protocol: Protocol::Soma,
            rotate: Rotate::Yaw,
            input: swarmlabel_eval::InputForm::Points,
            ..Default::default()
        },
    );
    // Measured 0.9999.
    assert_accuracy(&e, 0.99, "");
}

/// A flat, left/right-symmetric cluster labelled as its mirror image is turned back as a whole: pyomeca's
/// markers_analogs under soma + yaw with seed 3, whose first boot named the 8-marker cluster (gauche/droite,
/// avant/arriere) mirrored for the whole trial (accuracy 0.8445). Pair distances are the same either way; the
/// orientation checks against far markers and the mirror move of the consistency search repair it.
#[test]
fn a_mirrored_symmetric_cluster_is_turned_back() {
    let e = self_calibrated_whole_with(
        "pyomeca--tests__data__markers_analogs.c3d",
        CorruptOptions {
            protocol: Protocol::Soma,
            rotate: Rotate::Yaw,
            seed: 3,
            ..Default::default()
        },
    );
    // Measured 1.0000 (0 wrong, 1 unnamed).
    assert_accuracy(&e, 0.995, "");
}

/// A marker nearly alone in view keeps its name: walking5 enters the volume with 2–5 markers in view for its first
/// 300 frames, and the soma protocol occludes them in bursts of up to 20 frames. Before names were carried across
/// such gaps by both sides' velocities and re-boots on a handful of points were refused, 464 of its 17956 marker
/// points lost their names there (seed 1, turned about the vertical: accuracy 0.9742).
#[test]
fn walking5_markers_alone_at_the_edge_of_the_volume_keep_their_names() {
    let e = self_calibrated_whole(
        "opensim-core--OpenSim__Tests__shared__walking5.c3d",
        Protocol::Soma,
        Rotate::Yaw,
    );
    // Measured 0.9957.
    assert_accuracy(&e, 0.99, "");
}

/// A segment's names shifted round its markers are put back: in PronetoRun01 under soma (seed 3) the first boot
/// named the right forearm cluster one marker along (RFAPA as RFADA, RFADP as RULN, …) and tracking carried it
/// over the whole trial (accuracy 0.9020). The cross-check boots that got the forearm right got other segments
/// wrong, so none was taken whole; their forearm names alone improve the whole-trial fit.
#[test]
fn prone_to_run_forearm_names_shifted_at_the_boot_are_put_back() {
    let e = self_calibrated_whole_with(
        "auto-marker-label--data__transfer_learning_data__PronetoRun01.c3d",
        CorruptOptions {
            protocol: Protocol::Soma,
            seed: 3,
            ..Default::default()
        },
    );
    // Measured 0.9733.
    assert_accuracy(&e, 0.96, "");
}

/// Neighbouring fingertips keep their own names: in the DFKI hand recording under soma + yaw (seed 3) the middle
/// and ring fingertips, 20–34 mm apart, were swapped on fragment after fragment (accuracy 0.9635: 3558 points
/// wrongly named). Each tip's distance to its own finger's middle marker is 66 ± 1.5 mm and 60 ± 1.5 mm, to the
/// other finger's 70 and 72 mm: all inside the pair bounds, told apart only by the calibration's spread (where the
/// trial as named bears it out).
#[test]
fn hand_recording_fingertips_are_not_swapped() {
    let e = self_calibrated_whole_with(
        "hand_embodiment-dfki--test__data__recording.tsv",
        CorruptOptions {
            protocol: Protocol::Soma,
            rotate: Rotate::Yaw,
            seed: 3,
            ..Default::default()
        },
    );
    // Measured 0.9834 (0.9929 when every pair's spread was trusted, which put the head names of S09 on its back).
    assert_accuracy(&e, 0.975, "");
}

/// In the tennis serve under soma + so3 (seed 5) the left heel and toe came back from an occlusion with each other's
/// names, and kept them over several fragments of each, cut at different frames: 0.9718, with LHEE and LTOE
/// swapped over frames 578–812 and 899–1052. Swapping the two names along the whole chain of their fragments puts
/// them back: measured 0.9905.
#[test]
fn tennis_serve_heel_and_toe_swapped_across_fragments_are_put_back() {
    let e = self_calibrated_whole_with(
        "kineticstoolkit--data__kinematics_tennis_serve.c3d",
        CorruptOptions {
            protocol: Protocol::Soma,
            rotate: Rotate::So3,
            seed: 5,
            ..Default::default()
        },
    );
    assert_accuracy(&e, 0.985, "");
}

/// In the tennis serve under soma + yaw (seed 7) both right wrist bar markers (RWRA, RWRB, 100 mm apart) were lost
/// together at frame 58 and came back with each other's names, kept over frames 59–333 (0.9724). Swapped, every
/// distance is inside the widened bounds the chain's checks use; the distances to the forearm and hand markers
/// are 3–4 of their deviations from the swapped names' means, which puts the chain back: measured 0.9993.
#[test]
fn tennis_serve_wrist_bar_swapped_inside_every_bound_is_put_back() {
    let e = self_calibrated_whole_with(
        "kineticstoolkit--data__kinematics_tennis_serve.c3d",
        CorruptOptions {
            protocol: Protocol::Soma,
            rotate: Rotate::Yaw,
            seed: 7,
            ..Default::default()
        },
    );
    assert_accuracy(&e, 0.995, "");
}

/// c3d.org's Basketball (sample 34, 64 markers, a player running and dribbling): under soma + yaw (seed 1) the
/// first boot named the right foot and shank with the left's names (a flat foot fits its twin turned over), and
/// tracking kept them swapped for the whole trial (measured 0.6256). The boot's distances from the foot to the knee
/// above tell the twins apart: measured 1.0 (0.9839 swapping the twins' names alone, without the mirrored ones).
#[test]
fn a_basketball_players_feet_named_as_each_other_by_the_boot_are_put_right() {
    let e = self_calibrated_sample("sample_34__Basketball.c3d", Protocol::Soma, Rotate::Yaw, 1);
    assert_accuracy(&e, 0.995, "");
}

/// c3d.org's Dance1 (sample 13, 40 markers): four markers 42–82 mm apart were named with two pairs exchanged (the
/// plate turned over) for the whole trial under clean + yaw (measured 0.9000 on seeds 1–3); every distance of the
/// plate fits its bounds either way, but 125–128 (82 ± 11 mm) and 126–127 (57 ± 4 mm) tell in their deviations:
/// measured 1.0.
#[test]
fn a_dancers_marker_plate_named_turned_over_gets_its_names_back() {
    let e = self_calibrated_sample("sample_13__Dance1.c3d", Protocol::Clean, Rotate::Yaw, 1);
    assert_accuracy(&e, 0.999, "");
}

/// c3d.org's Walking_Hybrid_1_3 (sample 26): the left shank plate's diagonally opposite markers L_SHANK_2 and
/// L_SHANK_4 were named as each other under clean + yaw (measured 0.9332 on seeds 1–3). No marker off the plate
/// tells the two apart by two deviations, which is what the swap of two names looks for; the plate's own pairs to
/// the other two do: measured 1.0.
#[test]
fn a_walkers_shank_plate_with_two_corners_exchanged_gets_its_names_back() {
    let e = self_calibrated_sample(
        "sample_26__Walking_Hybrid_1_3.c3d",
        Protocol::Clean,
        Rotate::Yaw,
        1,
    );
    assert_accuracy(&e, 0.999, "");
}

/// The same shank plate under soma + yaw (seed 1): its corners were exchanged on part of the trial only, in a chain
/// of fragments that runs through it (measured 0.9485 renaming whole chains only). Renaming the fragments whose
/// own checks fit the exchange: measured 0.9947.
#[test]
fn a_walkers_shank_plate_exchanged_partway_through_gets_its_names_back_there() {
    let e = self_calibrated_sample(
        "sample_26__Walking_Hybrid_1_3.c3d",
        Protocol::Soma,
        Rotate::Yaw,
        1,
    );
    assert_accuracy(&e, 0.99, "");
}

/// The same plate under soma + yaw seed 2: its corners exchanged on two fragments of a chain of 57, and every part
/// of the chain tried above also renamed right fragments, which made the checks worse (measured 0.9728). Each of
/// the fragments that fit the exchange best tried alone, with what its renaming closes over: measured 0.9959.
#[test]
fn a_walkers_shank_plate_exchanged_on_two_fragments_of_a_long_chain_gets_its_names_back() {
    let e = self_calibrated_sample(
        "sample_26__Walking_Hybrid_1_3.c3d",
        Protocol::Soma,
        Rotate::Yaw,
        2,
    );
    assert_accuracy(&e, 0.99, "");
}

/// The golf swing under soma + yaw (seed 2) boots only within a few frames of the pose its template was taken in,
/// and none of the 32 frames the first boot tried was there: nothing was named (measured 0.00). Frames at even steps
/// over the trial find one: measured 0.6839. (The rest is the swing's ring of markers named round itself.)
#[test]
fn a_golf_swing_that_boots_only_near_its_own_pose_is_still_booted() {
    let e = self_calibrated_sample("sample_13__golfswing.c3d", Protocol::Soma, Rotate::Yaw, 2);
    assert!(
        e.boots_accepted > 0,
        "no boot accepted in {} attempts",
        e.boot_attempts
    );
    assert_accuracy(&e, 0.6, "");
}

/// c3d.org's golf swing (sample 13) has two markers on the club 602 ± 4 and 546 ± 10 mm from the club's markers
/// at the hands, with no other marker within 400 mm: no pair under 450 mm checked them, and they went unnamed
/// for the whole trial under clean + yaw (measured 0.9310). The calibration saw those pairs rigid, which is check
/// enough at any length: measured 1.0.
#[test]
fn a_golf_clubs_far_markers_are_named_by_their_rigid_pairs() {
    let e = self_calibrated_sample("sample_13__golfswing.c3d", Protocol::Clean, Rotate::Yaw, 1);
    assert_accuracy(&e, 0.999, "");
}
