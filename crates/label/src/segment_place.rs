//! A standing template's segment names put back where the template holds them, when pair distances cannot tell.
//!
//! Some marker clusters look the same turned: HC002D's pelvis (SACR, RASI, LASI) is a triangle with sides of 168,
//! 170 and 168 mm, a head's four markers a rectangle, a wrist bar and its hand marker nearly equilateral. A boot
//! that labels such a cluster rotated a third of a turn fits every pair of the cluster, and a rotation keeps every
//! orientation check ([`crate::consistency`]) too. A standing template's checks are all within segments, so
//! nothing after the boot can see it: tracking carries the rotated names through the trial. HC002D's turn with
//! its static's template (clean + yaw seed 3, clean + so3 seed 2) booted its pelvis turned; the local search then
//! gave SACR's point the name of the lab's virtual hip joint centre LHJCHarrington (162 mm from RASI in the
//! template, against SACR's 168) and left LASI unnamed: 97.1 % of the trial right, 100 % with this pass.
//!
//! What does tell is where the markers sit on the body. Mapped back into the template's frame by the fit of every
//! named marker in their frame ([`crate::pose_free::place_in_template`]), a pelvis marker lands a few centimetres
//! from its template position whatever the subject does, and a rotated name 17 cm from it. So, segment by
//! segment, over each stretch of the trial in which fragments holding the segment's names follow each other with
//! overlaps:
//!
//! 1. each such fragment's place in the template's frame (the median of up to 8 of its frames);
//! 2. the best renaming σ of the names used, among the segment's names, that keeps the template distance of every
//!    pair of names used within [`crate::boot::pair_tolerance`] (so the named points still fit the segment): the
//!    one that puts the fragments, weighted by their frames, closest to their names' template positions (a
//!    depth-first search, pruned by the best so far);
//! 3. σ is taken when it at least halves the mean distance and lowers it by [`MIN_GAIN_MM`]: a limb posed
//!    otherwise than in the static has no renaming that fits its place much better, so it keeps its names.
//!
//! Only for a standing template: a template from motion has pairs across segments, which see a turned cluster.

use nalgebra::{Isometry3, Point3};

use crate::boot::{BodyModel, pair_tolerance};
use crate::tracking::Observations;

/// Fragments shorter than this (frames) are left out: their place is too uncertain.
const MIN_FRAMES: usize = 10;
/// The smallest drop (millimetres, per frame of the stretch's fragments) in the mean distance from the template
/// positions that a renaming must bring.
pub const MIN_GAIN_MM: f64 = 40.0;
/// Search nodes per stretch at most (a segment of 23 markers has few renamings that keep its distances, but the
/// search must stay bounded whatever the template).
const MAX_NODES: usize = 200_000;

/// Renames the fragments (`names`, indexed by fragment; `frag_obs` each fragment's observations) of each segment
/// stretch whose names sit much closer to their template positions renamed (see the module's text). Returns the
/// fragments renamed.
pub fn put_back(
    model: &BodyModel,
    obs: &Observations,
    frag_obs: &[Vec<(usize, usize)>],
    names: &mut [Option<u32>],
) -> Vec<usize> {
    let n = model.len();
    let frames = obs.frames;
    if n == 0 || frames == 0 || model.dynamic {
        return Vec::new();
    }
    let holder = obs.holders(n, frag_obs, names);
    let named_at = |f: usize, j: usize| Some(holder[f * n + j]).filter(|&k| k != usize::MAX);
    let mut body: Vec<Option<Option<Isometry3<f64>>>> = vec![None; frames];
    let mut scratch = (Vec::new(), Vec::new());
    let mut renamed = Vec::new();
    for segment in &model.segments {
        if segment.len() < 3 {
            continue;
        }
        // The segment's fragments long enough to place, by their first frame.
        let mut frags: Vec<(usize, usize, usize)> = frag_obs
            .iter()
            .enumerate()
            .filter(|&(g, list)| {
                list.len() >= MIN_FRAMES
                    && names[g].is_some_and(|i| segment.contains(&(i as usize)))
            })
            .map(|(g, list)| (list[0].0, list[list.len() - 1].0, g))
            .collect();
        frags.sort_unstable();
        // Stretches: runs of fragments each overlapping the run so far.
        let mut stretches: Vec<Vec<usize>> = Vec::new();
        let mut end = 0;
        for &(first, last, g) in &frags {
            match stretches.last_mut() {
                Some(run) if first <= end => run.push(g),
                _ => stretches.push(vec![g]),
            }
            end = end.max(last);
        }
        for stretch in stretches {
            let placed: Vec<(usize, usize, Point3<f64>)> = stretch
                .iter()
                .filter_map(|&g| {
                    let i = names[g]? as usize;
                    let at = crate::pose_free::place_in_template(
                        model,
                        obs,
                        &frag_obs[g],
                        named_at,
                        &mut body,
                        &mut scratch,
                    )?;
                    Some((g, i, at))
                })
                .collect();
            let Some(sigma) = best_renaming(model, segment, &placed, frag_obs) else {
                continue;
            };
            // A fragment left out of the stretch (too short to place, or with no frame to place it in) that holds
            // a name some fragment of the stretch is renamed to, with lives that overlap, gives the name up: names
            // never overlap. (Renaming such fragments with the stretch instead cost the turn under soma seed 8
            // 100 -> 95.61 %: short fragments with the segment's names are mostly ghosts.)
            let span = |g: usize| (frag_obs[g][0].0, frag_obs[g][frag_obs[g].len() - 1].0);
            for (c, list) in frag_obs.iter().enumerate() {
                let Some(held) = names[c].map(|x| x as usize) else {
                    continue;
                };
                if list.is_empty() || placed.iter().any(|p| p.0 == c) {
                    continue;
                }
                let (from, to) = span(c);
                let clashes = placed.iter().any(|&(g, i, _)| {
                    let x = segment.iter().position(|&s| s == i);
                    x.is_some_and(|x| sigma[x] == held && sigma[x] != i) && {
                        let (a, b) = span(g);
                        a <= to && from <= b
                    }
                });
                if clashes {
                    names[c] = None;
                    renamed.push(c);
                }
            }
            for &(g, i, _) in &placed {
                let to = sigma[segment.iter().position(|&s| s == i).unwrap_or(0)];
                if to != i {
                    names[g] = Some(to as u32);
                    renamed.push(g);
                }
            }
        }
    }
    renamed
}

/// The renaming of the names `placed` uses (each entry: fragment, name, place in the template's frame) that
/// [`put_back`] takes, as each of `segment`'s markers' new name (unused ones map to themselves), or `None`.
fn best_renaming(
    model: &BodyModel,
    segment: &[usize],
    placed: &[(usize, usize, Point3<f64>)],
    frag_obs: &[Vec<(usize, usize)>],
) -> Option<Vec<usize>> {
    let r = &model.reference;
    // The names used, and each one's frames and frame-weighted distance to every name of the segment.
    let mut used: Vec<usize> = placed.iter().map(|x| x.1).collect();
    used.sort_unstable();
    used.dedup();
    if used.len() < 2 {
        return None; // one name alone: no pair distance says whether it may move
    }
    let m = segment.len();
    let mut cost = vec![0.0; used.len() * m];
    let mut weight = 0.0;
    for &(g, i, at) in placed {
        let u = used.binary_search(&i).ok()?;
        let w = frag_obs[g].len() as f64;
        weight += w;
        for (x, &s) in segment.iter().enumerate() {
            cost[u * m + x] += w * (at - r[s]).norm();
        }
    }
    let position = |i: usize| segment.iter().position(|&s| s == i);
    let identity: f64 = used
        .iter()
        .enumerate()
        .map(|(u, &i)| position(i).map_or(f64::INFINITY, |x| cost[u * m + x]))
        .sum();
    let mut search = Search {
        model,
        segment,
        used: &used,
        cost: &cost,
        chosen: Vec::with_capacity(used.len()),
        taken: vec![false; m],
        best: (identity, None),
        nodes: 0,
    };
    search.descend(0.0);
    let (best, found) = search.best;
    let found = found?;
    if best > 0.5 * identity || (identity - best) / weight < MIN_GAIN_MM {
        return None;
    }
    let mut sigma: Vec<usize> = segment.to_vec();
    for (u, &i) in used.iter().enumerate() {
        sigma[position(i)?] = segment[found[u]];
    }
    Some(sigma)
}

/// The depth-first search of [`best_renaming`]: `chosen[u]` is the segment index given to the u-th name used.
struct Search<'a> {
    model: &'a BodyModel,
    segment: &'a [usize],
    used: &'a [usize],
    cost: &'a [f64],
    chosen: Vec<usize>,
    taken: Vec<bool>,
    /// The lowest cost so far and its renaming (`None`: none better than keeping the names).
    best: (f64, Option<Vec<usize>>),
    nodes: usize,
}

impl Search<'_> {
    fn descend(&mut self, so_far: f64) {
        let u = self.chosen.len();
        if u == self.used.len() {
            if so_far < self.best.0 {
                self.best = (so_far, Some(self.chosen.clone()));
            }
            return;
        }
        let r = &self.model.reference;
        let m = self.segment.len();
        for x in 0..m {
            self.nodes += 1;
            if self.nodes > MAX_NODES {
                return;
            }
            let c = so_far + self.cost[u * m + x];
            if self.taken[x] || c >= self.best.0 {
                continue;
            }
            // Every pair of names used keeps its template distance, within the boot's tolerance.
            let to = self.segment[x];
            let keeps = self.chosen.iter().enumerate().all(|(v, &y)| {
                let was = (r[self.used[u]] - r[self.used[v]]).norm();
                let now = (r[to] - r[self.segment[y]]).norm();
                (now - was).abs() <= pair_tolerance(was, 0.0)
            });
            if !keeps {
                continue;
            }
            self.taken[x] = true;
            self.chosen.push(x);
            self.descend(c);
            self.chosen.pop();
            self.taken[x] = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{CalibrateOptions, calibrate};
    use crate::synthetic::{TurningOptions, labelled_turning_figure};
    use crate::template::{Segment, Template, TemplateMarker};

    /// The paper's figure with a pelvis of three markers on an equilateral triangle (sides of 170 mm, as HC002D's
    /// SACR, RASI and LASI), whose distances cannot tell it from itself turned a third of a turn.
    fn with_pelvis() -> Template {
        let mut t = Template::paper14();
        let r = 170.0 / 3f64.sqrt();
        let turn = std::f64::consts::TAU / 3.0;
        for (k, name) in ["SACR", "LASI", "RASI"].into_iter().enumerate() {
            // SACR behind the centre, the two ASIS in front, left (+y) and right.
            let a = std::f64::consts::PI + k as f64 * turn;
            t.markers.push(TemplateMarker {
                name: name.into(),
                position: [-20.0 + r * a.cos(), r * a.sin(), 960.0],
            });
        }
        t.segments.push(Segment {
            name: "pelvis".into(),
            markers: vec!["SACR".into(), "LASI".into(), "RASI".into()],
        });
        let standing = labelled_turning_figure(&TurningOptions {
            template: t,
            ..TurningOptions::standing(50)
        });
        calibrate(&standing, &CalibrateOptions::default()).expect("standing template")
    }

    /// The turning, walking figure with one fragment per marker, each named by the truth except as `rename` says,
    /// after `put_back`: each fragment's name.
    fn put_back_after(rename: &[(&str, &str)]) -> (Vec<String>, Vec<Option<String>>) {
        let template = with_pelvis();
        let model = BodyModel::new(&template);
        assert!(!model.dynamic, "a standing template");
        let walk = labelled_turning_figure(&TurningOptions {
            template: template.clone(),
            ..TurningOptions::default()
        });
        let obs = Observations::one_fragment_per_column(&walk);
        let index = |name: &str| model.names.iter().position(|m| m == name).map(|i| i as u32);
        let mut names: Vec<Option<u32>> = walk
            .labels
            .iter()
            .map(|l| {
                let given = rename.iter().find(|r| r.0 == l).map_or(l.as_str(), |r| r.1);
                index(given)
            })
            .collect();
        let frag_obs = obs.by_fragment(names.len());
        put_back(&model, &obs, &frag_obs, &mut names);
        let got = names
            .iter()
            .map(|n| n.map(|i| model.names[i as usize].clone()))
            .collect();
        (walk.labels.clone(), got)
    }

    #[test]
    fn a_pelvis_named_a_third_of_a_turn_round_is_put_back() {
        let (truth, got) = put_back_after(&[("SACR", "LASI"), ("LASI", "RASI"), ("RASI", "SACR")]);
        for (t, g) in truth.iter().zip(&got) {
            assert_eq!(Some(t), g.as_ref(), "{t}");
        }
    }

    #[test]
    fn names_in_place_are_kept_though_the_limbs_swing_away_from_the_template() {
        let (truth, got) = put_back_after(&[]);
        for (t, g) in truth.iter().zip(&got) {
            assert_eq!(Some(t), g.as_ref(), "{t}");
        }
    }
}
