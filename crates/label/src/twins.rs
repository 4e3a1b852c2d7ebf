//! Left and right limb parts named as each other in a boot.
//!
//! A foot's markers (heel, first and fifth metatarsal heads, toe) lie nearly in a plane that is nearly symmetric
//! about the foot's long axis, so the left foot's names fit the right foot's points with every pair distance of the
//! foot kept; a shank's two malleoli and tibial tuberosity, a forearm's styloids, a hand's cluster do the same. A
//! boot checks each marker against its group (its segment), so a boot that gives a whole limb part its twin's names
//! passes every check, and with a runner's feet apart it can even score better than the right one (Basketball of the
//! c3d.org samples, soma + yaw seed 2: 17 of 20 boots spread over the trial named a shank, a foot, a forearm or a
//! hand as the other side's). Tracking then carries the swap through the trial.
//!
//! What tells the two apart is the rest of the body: the left knee stays 586 ± 15 mm from the left heel, and the
//! right heel is anywhere 730 ± 175 mm from it. For each *unit* (a segment whose markers all have a twin, named as
//! the same marker on the other side, with the twins' names) the boot's distances from the unit's markers to the
//! markers outside it are measured, in standard deviations of the calibration, against the names as given and
//! against the twins' names; the unit's names are swapped with their twins' when the twins fit clearly better (the
//! telling test, [`crate::telling`], per unit). Units are also tried joined, up to three next to each other: a shank and a foot swapped together agree with each other, and only the knee above tells. A flat
//! foot's names put on the other foot by a rigid fit land turned over, so a unit with a segment that is its own
//! mirror image is also tried with the mirrored twins' names, and the one whose orientation checks flip least is
//! taken.
//!
//! Only for a template from motion: a standing template's deviations are one pose's, near zero, and any step or
//! swing of the trial would look like a swap. Not for a standing template refitted from its first labelling
//! either ([`BodyModel::far_rigid_pairs`] off): its deviations are that labelling's, mistakes included (subject01's
//! T-pose walk, soma + yaw seed 4, went from 87.83 to 73.88% with them).

use crate::boot::BodyModel;
use crate::telling::{clearly_better, deviation, spread, tells, trusts_deviations};
use nalgebra::Point3;

/// A swap must lower the squared deviation by this much per check, and to at most half.
const GAIN: f64 = 2.0;
/// Checks a swap needs at least. With 4, three boots of Capture0003 (18 markers, c3d.org sample 26) swapped a
/// knee or a foot that was right on 4–9 checks (soma + yaw seed 1, 99.31 -> 94.65%); Basketball's swaps had 12–66.
const MIN_CHECKS: usize = 10;
/// Units next to each other: some pair of their markers is at most this far apart on average, millimetres.
const NEXT_TO_MM: f64 = 450.0;
/// Units joined into one, at most: a thigh, a shank and a foot. With 4 (a whole arm from the shoulder), the c3d.org
/// sweep (seeds 1-3) was the same run by run and a labelling took 2.5% more instructions; with 2, one run lost 0.4%.
const JOINED: usize = 3;
/// Units (joined or not) tried, at most.
const MOST_UNITS: usize = 400;

/// The name of a marker's twin on the other side of the body, when the template names it the usual ways: Left /
/// Right anywhere in the name (`pLeftHeelFoot`), or a leading or trailing L / R set off from the rest (`LASI`,
/// `L_HEE`, `HEE_L`). Candidates in that order; the caller keeps the first the template has.
fn twin_names(name: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (a, b) in [("Left", "Right"), ("left", "right"), ("LEFT", "RIGHT")] {
        if name.contains(a) {
            out.push(name.replacen(a, b, 1));
        }
        if name.contains(b) {
            out.push(name.replacen(b, a, 1));
        }
    }
    let bytes = name.as_bytes();
    let swap = |c: u8| match c {
        b'L' => Some(b'R'),
        b'R' => Some(b'L'),
        b'l' => Some(b'r'),
        b'r' => Some(b'l'),
        _ => None,
    };
    // A leading L or R followed by a capital, a digit or a separator: LASI, L_HEE, R3 (not Lateral, Rib).
    if bytes.len() >= 2 {
        if let Some(t) = swap(bytes[0]) {
            let next = bytes[1];
            let set_off = next.is_ascii_digit()
                || next.is_ascii_uppercase()
                || matches!(next, b'_' | b'.' | b'-' | b' ');
            if set_off {
                let mut s = bytes.to_vec();
                s[0] = t;
                out.extend(String::from_utf8(s).ok());
            }
        }
        // A trailing L or R after a separator: HEE_L, Knee.R.
        let last = bytes.len() - 1;
        if let Some(t) = swap(bytes[last])
            && matches!(bytes[last - 1], b'_' | b'.' | b'-' | b' ')
        {
            let mut s = bytes.to_vec();
            s[last] = t;
            out.extend(String::from_utf8(s).ok());
        }
    }
    out.retain(|s| s != name);
    out
}

/// Each marker's twin in the model, when it has one (see [`twin_names`]); twins are mutual.
fn twins_of(model: &BodyModel) -> Vec<Option<usize>> {
    let index = |s: &str| model.names.iter().position(|m| m == s);
    let one_way: Vec<Option<usize>> = model
        .names
        .iter()
        .enumerate()
        .map(|(i, m)| {
            twin_names(m)
                .iter()
                .filter_map(|t| index(t))
                .find(|&j| j != i)
        })
        .collect();
    (0..model.len())
        .map(|i| one_way[i].filter(|&j| one_way[j] == Some(i)))
        .collect()
}

/// A relabelling of one unit: each of its markers `x` with the name `to` its point takes instead, a bijection of
/// the unit's markers.
type Relabel = Vec<(usize, usize)>;

/// The units whose names a boot may swap with their twins', each with the ways to swap it: the twins' names, and,
/// when a segment of the unit is its own mirror image ([`crate::consistency::mirror_images`]), the twins' names
/// mirrored as well. A left foot's names put on the right foot by a turn (the only way a rigid fit maps a flat
/// foot onto its mirror image) turn it upside down: the left first metatarsal's name lands on the right fifth
/// metatarsal, so its points need the twins of the mirrored names.
#[derive(Debug, Clone, PartialEq)]
pub struct Twins {
    units: Vec<Vec<Way>>,
    /// Every check of every way, each once: the joined units' checks are their parts', and a way is judged by
    /// the sums of its checks' deviations, so each check's deviations are worked out once per frame.
    checks: Vec<Check>,
}

/// One way to relabel a unit: the relabelling, and the indices into [`Twins`]' checks of those that judge it.
#[derive(Debug, Clone, PartialEq)]
struct Way {
    relabel: Relabel,
    checks: Vec<u32>,
}

/// A check of a way: its marker `x` taking name `t`, against a marker `k` whose distance tells the two names
/// apart (outside the unit, or in x's segment: see [`WayMaker::way`]), with the calibration's mean and deviation
/// (floored) of x–k (`own`) and of t and the name k takes (`moved`).
#[derive(Debug, Clone, PartialEq)]
struct Check {
    x: usize,
    k: usize,
    own: (f64, f64),
    moved: (f64, f64),
}

/// Makes the ways of [`Twins::new`], each check once in `checks`: per (marker, name it would take), the markers
/// whose distance tells the two names apart, with their checks' indices, found the first time a way asks.
struct WayMaker<'a> {
    model: &'a BodyModel,
    checks: Vec<Check>,
    telling: std::collections::HashMap<(usize, usize), Vec<(usize, u32)>>,
    /// Per (x, t, k, name k takes) within a segment, the check's index when it tells.
    within: std::collections::HashMap<(usize, usize, usize, usize), Option<u32>>,
    in_unit: Vec<bool>,
}

impl WayMaker<'_> {
    /// The way of a relabelling, with its checks: those that tell ([`crate::telling`]).
    fn way(&mut self, relabel: Relabel) -> Way {
        let model = self.model;
        let n = model.len();
        let spread = |i: usize, k: usize| spread(model, i, k);
        self.in_unit.iter_mut().for_each(|b| *b = false);
        for &(x, _) in &relabel {
            self.in_unit[x] = true;
        }
        let mut checks = Vec::new();
        for &(x, t) in &relabel {
            let all = &mut self.checks;
            let telling = self.telling.entry((x, t)).or_insert_with(|| {
                (0..n)
                    .filter(|&k| k != x && k != t)
                    .filter_map(|k| {
                        let (own, moved) = (spread(x, k)?, spread(t, k)?);
                        tells(own, moved).then(|| {
                            all.push(Check { x, k, own, moved });
                            (k, all.len() as u32 - 1)
                        })
                    })
                    .collect()
            });
            checks.extend(
                telling
                    .iter()
                    .filter(|&&(k, _)| !self.in_unit[k])
                    .map(|&(_, e)| e),
            );
            // The unit's own pairs within a segment: x–k as named, and the names both take (a foot's heel to its
            // first and its fifth metatarsal, which the mirrored twins exchange). Pairs across the unit's segments
            // keep their distances under a twin's names.
            for &(k, tk) in &relabel {
                if k == x
                    || model.segment_of[k].is_none()
                    || model.segment_of[k] != model.segment_of[x]
                {
                    continue;
                }
                let all = &mut self.checks;
                let e = *self.within.entry((x, t, k, tk)).or_insert_with(|| {
                    let (own, moved) = (spread(x, k)?, spread(t, tk)?);
                    tells(own, moved).then(|| {
                        all.push(Check { x, k, own, moved });
                        all.len() as u32 - 1
                    })
                });
                checks.extend(e);
            }
        }
        Way { relabel, checks }
    }
}

impl Twins {
    /// The model's units: each segment whose markers all have twins outside it, with those twins, and connected
    /// sets of such units (see below). Empty for a standing template, refitted or not (see the module
    /// docs).
    pub fn new(model: &BodyModel) -> Twins {
        if !trusts_deviations(model) {
            return Twins {
                units: Vec::new(),
                checks: Vec::new(),
            };
        }
        let twin = twins_of(model);
        let n = model.len();
        let mut mirror: Vec<usize> = (0..n).collect();
        for swaps in crate::consistency::mirror_images(model)
            .into_iter()
            .flatten()
        {
            for (k, j) in swaps {
                mirror[k] = j;
            }
        }
        // Each unit as its (marker, twin) pairs, each pair once, sorted.
        let mut singles: Vec<Vec<(usize, usize)>> = Vec::new();
        for seg in &model.segments {
            let Some(mut pairs) = seg
                .iter()
                .map(|&i| {
                    twin[i]
                        .filter(|j| !seg.contains(j))
                        .map(|j| (i.min(j), i.max(j)))
                })
                .collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            pairs.sort_unstable();
            pairs.dedup();
            if !singles.contains(&pairs) {
                singles.push(pairs);
            }
        }
        let markers = |u: &[(usize, usize)]| -> Vec<usize> {
            u.iter().flat_map(|&(a, b)| [a, b]).collect::<Vec<_>>()
        };
        let next_to = |u: &[(usize, usize)], v: &[(usize, usize)]| {
            let (mu, mv) = (markers(u), markers(v));
            mu.iter().any(|&i| {
                mv.iter().any(|&k| {
                    let (mean, _) = model.spread[i * n + k];
                    i != k && mean.is_finite() && mean <= NEXT_TO_MM
                })
            })
        };
        // Units next to each other join: a shank and a foot swapped together agree with each other, and only
        // the knee above tells. Every connected set of up to [`JOINED`] of them (a whole arm from the shoulder
        // down is four), at most [`MOST_UNITS`] sets in all, fewest units first.
        let adjacent: Vec<Vec<usize>> = (0..singles.len())
            .map(|x| {
                (0..singles.len())
                    .filter(|&y| {
                        y != x
                            && !singles[x].iter().any(|p| singles[y].contains(p))
                            && next_to(&singles[x], &singles[y])
                    })
                    .collect()
            })
            .collect();
        let mut sets: Vec<Vec<usize>> = (0..singles.len()).map(|x| vec![x]).collect();
        let mut level = sets.clone();
        for _ in 1..JOINED {
            let mut next: Vec<Vec<usize>> = Vec::new();
            for set in &level {
                for &x in set {
                    for &y in &adjacent[x] {
                        if set.contains(&y)
                            || set
                                .iter()
                                .any(|&z| singles[z].iter().any(|p| singles[y].contains(p)))
                        {
                            continue;
                        }
                        let mut grown = set.clone();
                        grown.push(y);
                        grown.sort_unstable();
                        if !next.contains(&grown) && !sets.contains(&grown) {
                            next.push(grown);
                        }
                    }
                }
            }
            if sets.len() + next.len() > MOST_UNITS {
                break;
            }
            sets.extend(next.iter().cloned());
            level = next;
        }
        let mut maker = WayMaker {
            model,
            checks: Vec::new(),
            telling: std::collections::HashMap::new(),
            within: std::collections::HashMap::new(),
            in_unit: vec![false; n],
        };
        let units: Vec<Vec<Way>> = sets
            .iter()
            .map(|set| {
                let mut pairs: Vec<(usize, usize)> = set
                    .iter()
                    .flat_map(|&x| singles[x].iter().copied())
                    .collect();
                pairs.sort_unstable();
                pairs.dedup();
                let members = markers(&pairs);
                let plain: Relabel = pairs.iter().flat_map(|&(a, b)| [(a, b), (b, a)]).collect();
                // The mirror stays within a segment, and a segment lies wholly inside the unit or outside it: the
                // mirrored twins are a bijection of the unit's markers too (checked).
                let mirrored: Relabel = members
                    .iter()
                    .map(|&x| (x, twin[mirror[x]].unwrap_or(mirror[x])))
                    .collect();
                let bijective = members
                    .iter()
                    .all(|&m| mirrored.iter().filter(|&&(_, t)| t == m).count() == 1);
                let mut ways = vec![maker.way(plain)];
                if bijective && members.iter().any(|&x| mirror[x] != x) {
                    ways.push(maker.way(mirrored));
                }
                ways
            })
            .collect();
        Twins {
            units,
            checks: maker.checks,
        }
    }

    /// Whether there is any unit to try.
    pub fn is_empty(&self) -> bool {
        self.units.is_empty()
    }

    /// Swaps, in a labelled frame (`assignment`: each marker's point of `points`, or none), the names of each unit
    /// whose twins' names fit the rest of the body clearly better (see the module docs), best first, until none
    /// does; of a unit's ways to swap that do, the one whose orientation checks
    /// ([`crate::consistency::orientation_of`]) flip least, then the one fitting best. Returns the number of units
    /// swapped.
    pub fn repair(
        &self,
        model: &BodyModel,
        points: &[Point3<f64>],
        assignment: &mut [Option<usize>],
    ) -> usize {
        let mut swapped = 0;
        // Each unit is swapped at most once, so the loop ends.
        let mut done = vec![false; self.units.len()];
        let relabelled = |assignment: &[Option<usize>], way: &Way| {
            let mut out = assignment.to_vec();
            for &(x, to) in &way.relabel {
                out[to] = assignment[x];
            }
            out
        };
        let flipped = |assignment: &[Option<usize>]| {
            let at: Vec<Option<Point3<f64>>> =
                assignment.iter().map(|a| a.map(|j| points[j])).collect();
            crate::consistency::orientation_of(model, &at).1
        };
        let mut deviations = Vec::with_capacity(self.checks.len());
        loop {
            self.deviations(points, assignment, &mut deviations);
            let mut best: Option<(f64, usize)> = None;
            for (u, ways) in self.units.iter().enumerate() {
                if done[u] {
                    continue;
                }
                for way in ways {
                    if let Some(gain) = swap_gain(&deviations, way)
                        && best.is_none_or(|(g, _)| gain > g)
                    {
                        best = Some((gain, u));
                    }
                }
            }
            let Some((_, u)) = best else {
                return swapped;
            };
            let chosen = self.units[u]
                .iter()
                .filter_map(|way| {
                    let gain = swap_gain(&deviations, way)?;
                    let after = relabelled(assignment, way);
                    Some((flipped(&after), -gain, after))
                })
                .min_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            if let Some((_, _, after)) = chosen {
                assignment.copy_from_slice(&after);
            }
            done[u] = true;
            swapped += 1;
        }
    }
}

impl Twins {
    /// Each check's squared deviations (capped) under the names as they are and as the check's way would give
    /// them, in a labelled frame, and 1; all three 0 for a check whose markers are not both placed (so that a way's
    /// sums, and its count of checks made, are plain sums over its checks).
    fn deviations(
        &self,
        points: &[Point3<f64>],
        assignment: &[Option<usize>],
        out: &mut Vec<[f64; 3]>,
    ) {
        out.clear();
        out.extend(
            self.checks
                .iter()
                .map(|c| match (assignment[c.x], assignment[c.k]) {
                    (Some(x), Some(k)) => {
                        let d = (points[x] - points[k]).norm();
                        [deviation(d, c.own), deviation(d, c.moved), 1.0]
                    }
                    _ => [0.0; 3],
                }),
        );
    }
}

/// How much relabelling a unit (`way`) lowers the frame's squared deviations from the calibration (`deviations`,
/// per check: see [`Twins::deviations`]), over the way's checks between placed markers, when it does so clearly
/// (to at most half, by [`GAIN`] per check, over [`MIN_CHECKS`] checks at least); `None` otherwise.
fn swap_gain(deviations: &[[f64; 3]], way: &Way) -> Option<f64> {
    let [own, moved, checks] = way.checks.iter().fold([0.0; 3], |s, &c| {
        let d = deviations[c as usize];
        [s[0] + d[0], s[1] + d[1], s[2] + d[2]]
    });
    clearly_better(own, moved, checks, MIN_CHECKS, GAIN).then_some(own - moved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{CalibrateOptions, calibrate};
    use crate::synthetic::{TurningOptions, labelled_turning_figure};
    use crate::template::Template;

    /// The paper's figure swinging its limbs 45°, in the frame where its ankles are farthest apart, labelled right
    /// (`right[i]` is marker i's point) and with its two shanks' names (LSHN, LANK and RSHN, RANK) exchanged, which
    /// keeps every distance within a shank; the model, called one from motion.
    #[test]
    fn a_shank_named_as_the_other_shank_gets_its_own_names_back() {
        let trial = labelled_turning_figure(&TurningOptions {
            occlusion: 0.0,
            swing_deg: 45.0,
            ..TurningOptions::default()
        });
        let mut template = calibrate(&trial, &CalibrateOptions::default()).expect("calibrates");
        // The figure's own segments (each shank, each arm): the calibration joins each swinging leg into one.
        template.segments = Template::paper14().segments;
        let mut model = BodyModel::new(&template);
        // Most of the figure's pairs are on its rigid trunk and head, so the median-range rule does not call the
        // template one from motion; its deviations are still the swinging limbs'.
        model.dynamic = true;
        model.far_rigid_pairs = true;
        let twins = Twins::new(&model);
        assert!(!twins.is_empty());
        let id = |m: &str| model.names.iter().position(|x| x == m).expect("a marker");
        let col = |i: usize| trial.index_of(&model.names[i]).expect("a column");
        let apart = |f: usize| {
            let (l, r) = (trial.get(f, col(id("LANK"))), trial.get(f, col(id("RANK"))));
            l.zip(r).map_or(0.0, |(l, r)| (l - r).norm())
        };
        let f = (0..trial.frames())
            .max_by(|&a, &b| apart(a).total_cmp(&apart(b)))
            .expect("frames");
        let points: Vec<Point3<f64>> = (0..model.len())
            .map(|i| trial.get(f, col(i)).expect("no occlusion"))
            .collect();
        let right: Vec<Option<usize>> = (0..model.len()).map(Some).collect();
        let mut named = right.clone();
        named.swap(id("LSHN"), id("RSHN"));
        named.swap(id("LANK"), id("RANK"));
        assert_eq!(twins.repair(&model, &points, &mut named), 1);
        assert_eq!(named, right);
        // Named right, nothing moves.
        assert_eq!(twins.repair(&model, &points, &mut named), 0);
        assert_eq!(named, right);
        // A standing template has no twins to try: its deviations are one pose's.
        model.dynamic = false;
        assert!(Twins::new(&model).is_empty());
    }

    #[test]
    fn twins_are_found_by_the_usual_left_and_right_names() {
        assert!(twin_names("pLeftHeelFoot").contains(&"pRightHeelFoot".to_owned()));
        assert!(twin_names("LASI").contains(&"RASI".to_owned()));
        assert!(twin_names("R_HEE").contains(&"L_HEE".to_owned()));
        assert!(twin_names("HEE_L").contains(&"HEE_R".to_owned()));
        assert!(twin_names("lKnee").contains(&"rKnee".to_owned()));
        // Words that only start with L or R are no side.
        assert!(twin_names("Lateral").is_empty());
        assert!(twin_names("Rib").is_empty());
        assert!(twin_names("STRN").is_empty());
    }
}
