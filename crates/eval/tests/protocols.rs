//! The corruption protocols and the scores, on a synthetic trial with exact truth: each kind of corruption alone,
//! then all together, with the accuracy the robust labeller reached when these tests were written.

use label::synthetic::{TurningOptions, labelled_turning_figure};
use label::template::Template;
use swarmlabel_eval::{
    CorruptOptions, InputForm, Method, Protocol, Rotate, corrupt, evaluate, score,
};

fn figure() -> (trial::Trial, Template) {
    let opts = TurningOptions {
        frames: 300,
        occlusion: 0.0,
        ..Default::default()
    };
    (labelled_turning_figure(&opts), opts.template)
}

fn soma(occluded: usize, ghosts: usize, breaks: usize) -> CorruptOptions {
    CorruptOptions {
        protocol: Protocol::Soma,
        max_occluded: occluded,
        max_ghosts: ghosts,
        breaks,
        ..Default::default()
    }
}

#[test]
fn clean_hides_every_name_and_keeps_every_point() {
    let (t, template) = figure();
    let names: Vec<String> = template.marker_names().map(String::from).collect();
    let c = corrupt(&t, &names, &CorruptOptions::default());
    let present: usize = (0..t.markers())
        .map(|m| t.trajectory(m).flatten().count())
        .sum();
    assert_eq!(c.input.points().iter().flatten().count(), present);
    assert_eq!(c.ghost_observations, 0);
    // The truth names every point; a perfect prediction scores 1.
    let s = score(&c, &c.truth, names.len());
    assert_eq!((s.accuracy, s.f1, s.tracklet_accuracy), (1.0, 1.0, 1.0));
}

#[test]
fn soma_occludes_at_most_five_and_adds_at_most_three_ghosts_per_frame() {
    let (t, template) = figure();
    let names: Vec<String> = template.marker_names().map(String::from).collect();
    let c = corrupt(&t, &names, &soma(5, 3, 50));
    for f in 0..c.input.frames() {
        let cols = c.input.markers();
        let real = (0..cols)
            .filter(|&k| c.truth[f * cols + k].is_some())
            .count();
        let ghosts = (0..cols).filter(|&k| c.ghost[f * cols + k]).count();
        assert!(real >= names.len() - 5, "frame {f}: {real} markers");
        assert!(ghosts <= 3, "frame {f}: {ghosts} ghosts");
    }
    assert!(c.occluded_observations > 300 && c.ghost_observations > 100);
    // A ghost given a name counts against F1 but not against accuracy.
    let mut p = c.truth.clone();
    let g = c.ghost.iter().position(|&g| g).unwrap();
    p[g] = Some(0);
    let s = score(&c, &p, names.len());
    assert_eq!(s.accuracy, 1.0);
    assert!(s.f1 < 1.0);
}

#[test]
fn each_corruption_alone_and_all_together() {
    let (t, template) = figure();
    // (what, options, accuracy floor)
    let cases = [
        // Measured: 1.0, 0.997, 1.0, 1.0, 0.951, 0.944, 0.974, 0.998, 1.0 (0.964, 0.949 and 0.949 for all
        // corruptions, turned, and seed 3 before the pair checks were graded on the calibration's spread;
        // 0.980, 0.954, 0.945, 0.921 and 0.977 for the occluded cases before markers alone in view were
        // carried across occlusions by both sides' velocities; 0.926 for occlusion, 0.936 turned and 0.908 on
        // seed 3 before the consistency search graded its pair checks; when first written, before the
        // whole-trial consistency search and the linking of points: 0.896, 0.889, 0.874, 0.818, 0.860, and 0.993
        // for points). Five of the figure's 14 markers occluded per frame is a third of the body: occlusion is
        // what costs accuracy here.
        ("clean", CorruptOptions::default(), 0.999),
        ("occlusion", soma(5, 0, 0), 0.99),
        ("ghosts", soma(0, 3, 0), 0.999),
        ("breaks", soma(0, 0, 50), 0.999),
        ("all", soma(5, 3, 50), 0.945),
        (
            "all, turned in SO(3)",
            CorruptOptions {
                rotate: Rotate::So3,
                seed: 3,
                ..soma(5, 3, 50)
            },
            0.94,
        ),
        (
            "all, seed 3",
            CorruptOptions {
                seed: 3,
                ..soma(5, 3, 50)
            },
            0.94,
        ),
        (
            "all, so3 seed 1",
            CorruptOptions {
                rotate: Rotate::So3,
                ..soma(5, 3, 50)
            },
            0.99,
        ),
        (
            "points",
            CorruptOptions {
                input: InputForm::Points,
                ..CorruptOptions::default()
            },
            0.999,
        ),
    ];
    for (what, options, floor) in cases {
        let e = evaluate(&t, &template, Method::Auto, &options);
        eprintln!(
            "{what}: accuracy {:.4} F1 {:.4} ghosts named {}/{}",
            e.scores.accuracy, e.scores.f1, e.scores.ghosts_named, e.scores.ghosts
        );
        assert!(
            e.scores.accuracy >= floor,
            "{what}: accuracy {:.4} < {floor}",
            e.scores.accuracy
        );
        // At most 12 % of the ghost points get a name (measured: at most 11.0 %, all corruptions together).
        assert!(
            e.scores.ghosts_named * 100 <= 12 * e.scores.ghosts.max(1),
            "{what}: {} ghosts named",
            e.scores.ghosts_named
        );
    }
}

#[test]
fn the_paper_method_is_scored_on_the_same_input() {
    let opts = TurningOptions {
        frames: 60,
        occlusion: 0.0,
        ..Default::default()
    };
    let t = labelled_turning_figure(&opts);
    let e = evaluate(
        &t,
        &opts.template,
        Method::Paper,
        &CorruptOptions {
            input: InputForm::Points,
            ..Default::default()
        },
    );
    assert_eq!(e.frames, 60);
    // The paper's method, seeded with the template's pose, follows the figure's slow turn.
    assert!(
        e.scores.accuracy > 0.5,
        "paper accuracy {}",
        e.scores.accuracy
    );
}

#[test]
fn points_the_truth_leaves_anonymous_are_not_scored() {
    let (mut t, template) = figure();
    let names: Vec<String> = template.marker_names().map(String::from).collect();
    // The lab left one trajectory unnamed: what it is, the truth does not say.
    t.labels[3] = "*7".into();
    let c = corrupt(&t, &names, &CorruptOptions::default());
    let anonymous: usize = t.trajectory(3).flatten().count();
    assert_eq!(c.unknown.iter().filter(|&&u| u).count(), anonymous);
    // A labelling that names those points (here all as marker 0) is neither right nor wrong on them.
    let mut p = c.truth.clone();
    for (k, &u) in c.unknown.iter().enumerate() {
        if u {
            p[k] = Some(0);
        }
    }
    let s = score(&c, &p, names.len());
    assert_eq!(s.unscored, anonymous);
    assert_eq!((s.accuracy, s.f1), (1.0, 1.0));
}
