//! A standing template refitted from the trial it has just labelled.
//!
//! A template calibrated on a static trial knows one pose. Every distance in it looked constant, so its
//! segments are groups of nearby markers (see [`crate::calibration`]), and a group around the knee holds thigh
//! and shank markers alike. When the subject then walks, the boot and the checks treat that group as rigid
//! where it bends, and on a hard start (a trial turned upside down) the boot may leave the whole group unnamed
//! or swap two of its markers. Once such a template has labelled the trial, the trial itself shows which named
//! markers move together: [`refit`] calibrates on the labelled trial as on any trial with motion, keeps the
//! standing template's markers, names and reference pose, and takes the segments and the pair statistics the
//! motion shows. The labeller then labels the trial a second time with it ([`crate::auto`]).
//!
//! A wrong name in the first labelling shows as a pair distance that jumps; the calibration's bounds leave out
//! the extreme 1 % of each pair's distances and its rigidity test is on the standard deviation, so a few wrong
//! frames neither set a bound nor split a segment. A name wrong for long is learnt, though, and can come back
//! longer in the second labelling: [`agreement`] is what decides which of the two labellings is kept.

use std::collections::HashMap;

use trial::Trial;

use crate::calibration::{CalibrateOptions, SegmentSource, calibrate_with_report};
use crate::template::{PairDistance, Segment, Template};

/// Options of [`refit`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RefitOptions {
    /// How the labelled trial is calibrated.
    pub calibrate: CalibrateOptions,
}

/// `standing` with the segments and pair statistics of `labelled` (a trial named with the standing template's
/// names; other trajectories are ignored), or `None` when `labelled` shows no motion (it is itself standing, or
/// too little of it is named to calibrate on).
///
/// Markers and their reference positions, the up axis and the name stay the standing template's. A pair the
/// labelled trial never shows together keeps the standing statistics; a marker it shows too rarely to calibrate
/// on is in no segment.
pub fn refit(standing: &Template, labelled: &Trial, opts: &RefitOptions) -> Option<Template> {
    let known: Vec<usize> = (0..labelled.markers())
        .filter(|&t| standing.index_of(&labelled.labels[t]).is_some())
        .collect();
    if known.len() < 3 {
        return None;
    }
    let mut named = labelled.select(&known);
    named.labels = known.iter().map(|&t| labelled.labels[t].clone()).collect();
    let moving = calibrate_with_report(&named, &opts.calibrate).ok()?;
    if moving.segments_from != SegmentSource::Motion {
        return None;
    }
    let segments: Vec<Segment> = moving.template.segments;
    let key = |a: &str, b: &str| {
        if a <= b {
            (a.to_owned(), b.to_owned())
        } else {
            (b.to_owned(), a.to_owned())
        }
    };
    let mut from_motion: HashMap<(String, String), PairDistance> = moving
        .template
        .distances
        .into_iter()
        .map(|d| (key(&d.a, &d.b), d))
        .collect();
    let mut distances: Vec<PairDistance> = standing
        .distances
        .iter()
        .map(|d| {
            from_motion
                .remove(&key(&d.a, &d.b))
                .unwrap_or_else(|| d.clone())
        })
        .collect();
    // Pairs the standing template had no statistics for, in a fixed order.
    let mut rest: Vec<PairDistance> = from_motion.into_values().collect();
    rest.sort_by(|x, y| (&x.a, &x.b).cmp(&(&y.a, &y.b)));
    distances.extend(rest);
    Some(Template {
        segments,
        distances,
        ..standing.clone()
    })
}

/// How far (in standing tolerances) a refit's mean distance of a pair may be from the standing one for the pair
/// to count in [`agreement`]. OpenSim's subject01 stands in a T-pose and walks with its arms down: its arm pairs are
/// rigid in the walk at other distances, so a labelling naming the arms right scored worse than one leaving them
/// unnamed, and the refitted labelling (100% on five soma runs) was dropped for the first (96.07–98.81%). Two: of
/// `standing_runs.sh 1-10` six runs went up and one down (HC002D25 soma seed 9, 98.47 → 96.18%), mean 99.59 →
/// 99.66%; of `one_frame_statics.py 1-10` three down (PiG soma + yaw seed 1, 100 → 97.71%), mean 98.28 → 98.27%.
/// One tolerance lost more of both.
pub const POSE_DEPENDENT: f64 = 2.0;

/// How well a labelled trial (columns named with the templates' names; others ignored) agrees with the standing
/// template where the motion shows markers rigid: over every pair of markers that share a segment of one of the
/// `refitted` templates (each pair once) and every frame that names both, 1 − 2·min(1, |d − m| / tol) summed,
/// with m the standing mean and tol the standing tolerance ([`crate::boot::pair_tolerance`]: 8 mm + 6 % + 3 sd):
/// 1 for a distance right on the standing one, −1 for one at or beyond the tolerance. Graded, not counted: the two
/// markers of a wrist bar, swapped, stay within the tolerance of each other's distances.
///
/// A segment the motion shows rigid keeps the distances it had standing, so a right name adds agreeing pairs
/// and a wrong one disagreeing pairs, whichever template made the labelling. [`crate::auto`] scores both its
/// labellings on the segments of both their refits, the same checks for each, and keeps the second only when it
/// agrees better (the refit learns from the first labelling's names, and where those are wrong for long, two
/// markers of a wrist bar swapped for a third of the trial, say, it can make them wrong for longer).
///
/// A pair whose mean in a refit is over [`POSE_DEPENDENT`] tolerances from the standing one is left out.
pub fn agreement<'a>(standing: &'a Template, refitted: &[&'a Template], labelled: &Trial) -> f64 {
    let column = |name: &str| labelled.labels.iter().position(|l| l == name);
    // Each template's pairs by their two names, as [`Template::distance`] finds them (the first listed, in either
    // order), looked up here for every pair of every segment: a search of the list for each took 14% of
    // labelling HC002D's walk against its static (268M of 1.87G instructions).
    let key = |a: &'a str, b: &'a str| if a <= b { (a, b) } else { (b, a) };
    let by_names = |t: &'a Template| {
        let mut m: HashMap<(&str, &str), &PairDistance> = HashMap::with_capacity(t.distances.len());
        for d in &t.distances {
            m.entry(key(&d.a, &d.b)).or_insert(d);
        }
        m
    };
    let standing_pairs = by_names(standing);
    let refitted_pairs: Vec<_> = refitted.iter().map(|t| by_names(t)).collect();
    let mut checks: Vec<(usize, usize, f64, f64)> = Vec::new();
    for t in refitted {
        for s in &t.segments {
            for (i, a) in s.markers.iter().enumerate() {
                for b in &s.markers[i + 1..] {
                    if let (Some(ca), Some(cb), Some(d)) = (
                        column(a),
                        column(b),
                        standing_pairs.get(&key(a, b)).copied(),
                    ) {
                        let tol = crate::boot::pair_tolerance(d.mean_mm, d.sd_mm);
                        // A pair the motion holds rigid at another distance than the static's is the pose's
                        // (a T-pose's shoulder to upper arm, the arm hanging in the walk): a right name there
                        // disagrees.
                        let posed = refitted_pairs.iter().any(|r| {
                            r.get(&key(a, b)).is_some_and(|e| {
                                (e.mean_mm - d.mean_mm).abs() > POSE_DEPENDENT * tol
                            })
                        });
                        if posed {
                            continue;
                        }
                        checks.push((ca.min(cb), ca.max(cb), d.mean_mm, tol));
                    }
                }
            }
        }
    }
    // A pair rigid in several of the templates is checked once.
    checks.sort_by_key(|c| (c.0, c.1));
    checks.dedup_by_key(|c| (c.0, c.1));
    let mut score = 0.0;
    for f in 0..labelled.frames() {
        for &(ca, cb, mean, tol) in &checks {
            if let (Some(p), Some(q)) = (labelled.get(f, ca), labelled.get(f, cb)) {
                score += 1.0 - 2.0 * (((p - q).norm() - mean).abs() / tol).min(1.0);
            }
        }
    }
    score
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::calibrate;
    use crate::synthetic::{TurningOptions, labelled_turning_figure};

    fn standing() -> Trial {
        labelled_turning_figure(&TurningOptions::standing(50))
    }

    #[test]
    fn a_walk_splits_the_standing_groups_that_bend() {
        let t = calibrate(&standing(), &CalibrateOptions::default()).expect("standing template");
        let walking = labelled_turning_figure(&TurningOptions::default());
        let r = refit(&t, &walking, &RefitOptions::default()).expect("a walk shows motion");
        assert_eq!(r.markers, t.markers);
        assert_eq!(r.up, t.up);
        // Some standing group holds markers whose distance the swing changes; no refitted segment does.
        let swings = |t: &Template, a: &str, b: &str| {
            r.distance(a, b).expect("pair statistics").sd_mm > 5.0
                && t.segment_of(a) == t.segment_of(b)
        };
        let bent = |t: &Template| {
            t.segments.iter().any(|s| {
                s.markers
                    .iter()
                    .any(|a| s.markers.iter().any(|b| a != b && swings(t, a, b)))
            })
        };
        assert!(bent(&t), "{:?}", t.segments);
        assert!(!bent(&r), "{:?}", r.segments);
    }

    #[test]
    fn two_names_swapped_agree_worse_with_the_standing_shape() {
        let t = calibrate(&standing(), &CalibrateOptions::default()).expect("standing template");
        let walking = labelled_turning_figure(&TurningOptions::default());
        let r = refit(&t, &walking, &RefitOptions::default()).expect("a walk shows motion");
        let right = agreement(&t, &[&r], &walking);
        // Every frame's points are where the right names put them, so nearly every check agrees.
        let checks: usize = r
            .segments
            .iter()
            .map(|s| s.markers.len() * (s.markers.len() - 1) / 2)
            .sum();
        assert!(
            right > 0.5 * (checks * walking.frames()) as f64,
            "{right} of {checks} checks"
        );
        // Two markers of one segment, their names swapped from the middle of the trial on.
        let s = r
            .segments
            .iter()
            .find(|s| s.markers.len() >= 3)
            .expect("a segment of three");
        let (a, b) = (
            walking
                .labels
                .iter()
                .position(|l| *l == s.markers[0])
                .expect("column"),
            walking
                .labels
                .iter()
                .position(|l| *l == s.markers[1])
                .expect("column"),
        );
        let mut swapped = walking.clone();
        for f in walking.frames() / 2..walking.frames() {
            swapped.set(f, a, walking.get(f, b));
            swapped.set(f, b, walking.get(f, a));
        }
        let wrong = agreement(&t, &[&r], &swapped);
        assert!(wrong < right, "{wrong} ≥ {right}");
    }

    #[test]
    fn the_report_says_whether_a_standing_template_was_refitted() {
        let standing_template =
            calibrate(&standing(), &CalibrateOptions::default()).expect("standing template");
        let (walking, _) = crate::synthetic::turning_figure(&TurningOptions::default());
        let options = crate::auto::AutoOptions::default();
        let (_, report) = crate::auto::label(&walking, &standing_template, &options);
        let r = report.refit.expect("a standing template is refitted");
        // The figure's limbs are rigid: the first labelling is already right, and agrees as well as the second.
        assert!(!r.kept, "{r:?}");
        assert!(report.summary().contains("standing template"));
        assert!(
            serde_json::to_string(&report)
                .expect("json")
                .contains("\"refit\"")
        );
        // Labelled once, the report leaves the field out.
        let once = crate::auto::AutoOptions {
            refit: None,
            ..options
        };
        let (_, report) = crate::auto::label(&walking, &standing_template, &once);
        assert_eq!(report.refit, None);
        assert!(!report.summary().contains("standing template"));
        assert!(
            !serde_json::to_string(&report)
                .expect("json")
                .contains("\"refit\"")
        );
    }

    #[test]
    fn a_standing_trial_gives_nothing_to_refit() {
        let t = calibrate(&standing(), &CalibrateOptions::default()).expect("standing template");
        assert_eq!(refit(&t, &standing(), &RefitOptions::default()), None);
    }
}
