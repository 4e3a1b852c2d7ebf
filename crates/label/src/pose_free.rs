//! Names for markers the template knows only in another pose: a static trial in a T-pose labelling a walk with
//! the arms down, a prone trial labelling a run.
//!
//! The boot and the passes after it place a marker where the template's pose puts it, relative to the markers
//! held around it; an arm held out in the static trial hangs half a metre away in the walk, so its markers are
//! never named. What does not change with the pose are the distances on one bone: elbow to wrist, the two wrist
//! markers, bicep to elbow. The trial shows which of its unnamed fragments keep a constant distance to each other
//! (or to a named marker); those distances, compared with the template's, say which names they can carry, and
//! the side of the body each cluster is on settles the left–right choice the distances alone leave open.
//!
//! At frames spread over the trial, the unnamed fragments in view are grouped into clusters of fragments rigid
//! to each other, and each cluster is given the names, among the markers the labelling has hardly named, that
//! best fit its rigid distances ([`name_unseen`]). A fragment takes the name most of its frames gave it.
//!
//! Only with a standing template ([`crate::auto`]): with S09's template from its PronetoRun trial, a template
//! from motion, it named head and forearm fragments whose segments' distances then broke for a thousand frames.

use nalgebra::{Isometry3, Point3};

use crate::boot::{BodyModel, kabsch};
use crate::tracking::Observations;

/// Options of [`name_unseen`]. The defaults are first choices from the distances of subject01's arms (rigid
/// ranges 2–9 mm, bone lengths within 7 mm of the static's), checked on subject01's walk and HC002D's static
/// (seeds 1–5, every protocol), not tuned by a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseFreeOptions {
    /// A marker held in fewer than this share of the trial's frames is looked for.
    pub unseen_share: f64,
    /// Shortest unnamed fragment considered, frames (ghosts live a few frames).
    pub min_frames: usize,
    /// Frames two fragments (or a fragment and a named marker) must share for their distance to be measured.
    pub min_overlap: usize,
    /// Frames of that overlap the distance is measured in, at most (spread evenly).
    pub samples: usize,
    /// Two fragments are rigid to each other when their distance's range (max − min over the samples) is at most
    /// `rigid_mm` plus `rigid_share` of it.
    pub rigid_mm: f64,
    pub rigid_share: f64,
    /// A rigid distance fits a template pair within `tol_mm` plus `tol_share` of the pair's distance plus three of
    /// its standard deviations.
    pub tol_mm: f64,
    pub tol_share: f64,
    /// Millimetres of the side term's scale: a fragment's position in the template's frame, farther from a name's
    /// template position than from the nearest looked-for marker's by this, costs one fitting pair.
    pub position_mm: f64,
    /// Clusters larger than this are not searched.
    pub max_cluster: usize,
    /// Smallest score (fitting pairs, less the side term) for which a cluster's names are voted.
    pub min_score: f64,
    /// Frames of the trial at which clusters are named, at most (spread evenly).
    pub frames: usize,
    /// A fragment takes the name it was voted in at least this share of the frames it had a vote.
    pub majority: f64,
    /// A name is not given to a fragment far from the name's rigid partners that are named around it: farther
    /// from the template's distance than `loose_mm` plus `loose_share` of it, in most of the fragment's frames.
    /// Loose, as a pose moves markers on different bones of one group, but an elbow hanging by the hip is not
    /// where a knee marker would be.
    pub loose_mm: f64,
    pub loose_share: f64,
    /// Before the local search ([`crate::consistency`]), a name is given only to a fragment at least this far
    /// (millimetres) from the name's template position in the body's frame: nearer, the template's pose holds,
    /// and the passes that work from it name the fragment better (HC002D's static on its walk: a thigh's three
    /// markers, which the local search names right, were given the names of a knee wand and of each other).
    pub before_search_far_mm: f64,
}

impl Default for PoseFreeOptions {
    fn default() -> Self {
        PoseFreeOptions {
            unseen_share: 0.25,
            min_frames: 10,
            min_overlap: 8,
            samples: 16,
            rigid_mm: 6.0,
            rigid_share: 0.03,
            tol_mm: 10.0,
            tol_share: 0.05,
            position_mm: 2000.0,
            max_cluster: 6,
            min_score: 1.0,
            frames: 32,
            majority: 0.6,
            loose_mm: 20.0,
            loose_share: 0.25,
            before_search_far_mm: 150.0,
        }
    }
}

/// Template pairs farther apart than this (millimetres) are not compared: long distances hold across joints.
const NEAR_MM: f64 = 450.0;

/// The median of `d` if its range shows the two points rigid to each other (`d` is reordered).
fn rigid_median(d: &mut [f64], opts: &PoseFreeOptions) -> Option<f64> {
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    (d[d.len() - 1] - d[0] <= opts.rigid_mm + opts.rigid_share * median).then_some(median)
}

/// Up to `samples` entries of `v`, spread evenly.
fn spread<T: Copy>(v: &[T], samples: usize) -> impl Iterator<Item = T> + '_ {
    let step = v.len().div_ceil(samples.max(1)).max(1);
    v.iter().copied().step_by(step)
}

/// Where a fragment (`list`, its (frame, observation) pairs) sits in the template's frame: per axis, the median
/// over up to 8 of its frames spread over its life of its point mapped back by the rigid fit (Kabsch) of the
/// markers named in that frame, from their template positions onto their points (`named_at(f, j)`: marker j's
/// observation in frame f). `None` when no frame has four markers named. `body` caches each frame's fit, indexed
/// by frame; `scratch` holds the fit's point lists.
pub(crate) fn place_in_template(
    model: &BodyModel,
    obs: &Observations,
    list: &[(usize, usize)],
    named_at: impl Fn(usize, usize) -> Option<usize>,
    body: &mut [Option<Option<Isometry3<f64>>>],
    scratch: &mut (Vec<Point3<f64>>, Vec<Point3<f64>>),
) -> Option<Point3<f64>> {
    let n = model.len();
    let (src, dst) = scratch;
    let mut at: Vec<[f64; 3]> = Vec::new();
    for (f, k) in spread(list, 8) {
        let t = body[f].get_or_insert_with(|| {
            src.clear();
            dst.clear();
            for j in 0..n {
                if let Some(h) = named_at(f, j) {
                    src.push(model.reference[j]);
                    dst.push(obs.points[h]);
                }
            }
            if src.len() >= 4 {
                kabsch(src, dst)
            } else {
                None
            }
        });
        if let Some(t) = t {
            let p = t.inverse_transform_point(&obs.points[k]);
            at.push([p.x, p.y, p.z]);
        }
    }
    if at.is_empty() {
        return None;
    }
    Some(Point3::from(std::array::from_fn::<f64, 3, _>(|a| {
        let mut v: Vec<f64> = at.iter().map(|q| q[a]).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    })))
}

/// Names unnamed fragments (`names`, indexed by fragment; `frag_obs` each fragment's observations) as markers the
/// labelling held in fewer than `unseen_share` of the frames, by the distances the trial shows rigid (see the
/// module's text); `before_search`: called before the local search (see `before_search_far_mm`). Returns the
/// fragments it named.
pub fn name_unseen(
    model: &BodyModel,
    obs: &Observations,
    frag_obs: &[Vec<(usize, usize)>],
    names: &mut [Option<u32>],
    before_search: bool,
    opts: &PoseFreeOptions,
) -> Vec<usize> {
    let n = model.len();
    let frames = obs.frames;
    if n == 0 || frames == 0 {
        return Vec::new();
    }
    let mut holder = obs.holders(n, frag_obs, names);
    let mut held = vec![0usize; n];
    for (list, name) in frag_obs.iter().zip(names.iter()) {
        if let Some(i) = name.map(|i| i as usize).filter(|&i| i < n) {
            held[i] += list.len();
        }
    }
    let unseen: Vec<usize> = (0..n)
        .filter(|&i| (held[i] as f64) < opts.unseen_share * frames as f64)
        .collect();
    let cands: Vec<usize> = (0..names.len())
        .filter(|&g| names[g].is_none() && frag_obs[g].len() >= opts.min_frames.max(1))
        .collect();
    if unseen.is_empty() || cands.is_empty() {
        return Vec::new();
    }
    let u = unseen.len();
    // The template's distance between two markers and how far a rigid distance may be from it.
    let standing = |i: usize, j: usize| -> (f64, f64) {
        let (mean, sd) = model.spread[i * n + j];
        let (mean, sd) = if mean.is_finite() {
            (mean, if sd.is_finite() { sd } else { 0.0 })
        } else {
            ((model.reference[i] - model.reference[j]).norm(), 0.0)
        };
        (mean, opts.tol_mm + opts.tol_share * mean + 3.0 * sd)
    };
    // How well a rigid distance `d` fits the pair (i, j): 1 when exact, down to 0 at the tolerance and beyond. A
    // rigid distance that does not fit is no evidence against the names: a pose changes the distances across a
    // joint that the motion then keeps nearly constant (subject01's acromion to bicep: 175 mm in the T-pose, 207
    // mm ± 4 in the walk; counted against the names, it left the acromion and the bicep unnamed).
    let fit = |d: f64, i: usize, j: usize| -> f64 {
        let (mean, tol) = standing(i, j);
        if mean > NEAR_MM {
            return 0.0;
        }
        (1.0 - (d - mean).abs() / tol).max(0.0)
    };

    let mut dist: Vec<f64> = Vec::with_capacity(opts.samples);
    // Per candidate and looked-for name: the fit of the named markers rigid to it, less the side term; and
    // whether any of those fits (a name is given only with a fitting pair, to a named marker or in its cluster).
    let mut unary = vec![0.0f64; cands.len() * u];
    let mut anchored = vec![false; cands.len() * u];
    // The body's frame at a frame, from the named markers' template positions (computed when first asked).
    let mut body: Vec<Option<Option<Isometry3<f64>>>> = vec![None; frames];
    let mut scratch = (Vec::new(), Vec::new());
    for (c, &g) in cands.iter().enumerate() {
        let list = &frag_obs[g];
        for j in 0..n {
            if held[j] == 0 || unseen.contains(&j) {
                continue;
            }
            dist.clear();
            let shared: Vec<(usize, usize)> = list
                .iter()
                .filter_map(|&(f, k)| {
                    let h = holder[f * n + j];
                    (h != usize::MAX).then_some((k, h))
                })
                .collect();
            if shared.len() < opts.min_overlap {
                continue;
            }
            dist.extend(
                spread(&shared, opts.samples).map(|(k, h)| (obs.points[k] - obs.points[h]).norm()),
            );
            let Some(d) = rigid_median(&mut dist, opts) else {
                continue;
            };
            for (x, &i) in unseen.iter().enumerate() {
                let s = fit(d, i, j);
                if s > 0.0 {
                    unary[c * u + x] += s;
                    anchored[c * u + x] = true;
                }
            }
        }
        // The side term: the fragment's place in the template's frame (the named markers' fit), against each
        // looked-for name's template position. It cannot place an arm that hangs where the template holds it out,
        // but it tells the left arm from the right, which the distances on one bone leave open.
        if let Some(p) = place_in_template(
            model,
            obs,
            list,
            |f, j| Some(holder[f * n + j]).filter(|&h| h != usize::MAX),
            &mut body,
            &mut scratch,
        ) {
            let away: Vec<f64> = unseen
                .iter()
                .map(|&i| (p - model.reference[i]).norm())
                .collect();
            let nearest = away.iter().copied().fold(f64::INFINITY, f64::min);
            for x in 0..u {
                unary[c * u + x] -= (away[x] - nearest) / opts.position_mm;
                if before_search && away[x] < opts.before_search_far_mm {
                    unary[c * u + x] = f64::NEG_INFINITY;
                }
            }
        }
    }

    // Names a fragment is too far from the rigid partners of: a majority of the checks (two at least) fail.
    for (c, &g) in cands.iter().enumerate() {
        for (x, &i) in unseen.iter().enumerate() {
            let (mut checks, mut fails) = (0, 0);
            for (f, k) in spread(&frag_obs[g], 8) {
                let (checked, failed) = crate::tracking::pair_checks(
                    model,
                    obs,
                    &holder[f * n..(f + 1) * n],
                    i,
                    k,
                    |pair| opts.loose_mm + opts.loose_share * pair.mean_mm,
                );
                checks += checked;
                fails += failed;
            }
            if checks >= 2 && 2 * fails > checks {
                anchored[c * u + x] = false;
                unary[c * u + x] = f64::NEG_INFINITY;
            }
        }
    }

    // Candidates rigid to each other, with their distance.
    let mut edges: Vec<Vec<(usize, f64)>> = vec![Vec::new(); cands.len()];
    for a in 0..cands.len() {
        let la = &frag_obs[cands[a]];
        for b in a + 1..cands.len() {
            let lb = &frag_obs[cands[b]];
            if la[0].0 > lb[lb.len() - 1].0 || lb[0].0 > la[la.len() - 1].0 {
                continue;
            }
            let mut shared = Vec::new();
            let (mut x, mut y) = (0, 0);
            while x < la.len() && y < lb.len() {
                match la[x].0.cmp(&lb[y].0) {
                    std::cmp::Ordering::Less => x += 1,
                    std::cmp::Ordering::Greater => y += 1,
                    std::cmp::Ordering::Equal => {
                        shared.push((la[x].1, lb[y].1));
                        x += 1;
                        y += 1;
                    }
                }
            }
            if shared.len() < opts.min_overlap {
                continue;
            }
            dist.clear();
            dist.extend(
                spread(&shared, opts.samples).map(|(k, h)| (obs.points[k] - obs.points[h]).norm()),
            );
            if let Some(d) = rigid_median(&mut dist, opts).filter(|&d| d <= NEAR_MM) {
                edges[a].push((b, d));
                edges[b].push((a, d));
            }
        }
    }

    // Votes: (candidate, looked-for name) → frames, and the frames each candidate was in view.
    let mut votes = vec![0usize; cands.len() * u];
    let mut seen = vec![0usize; cands.len()];
    let span: Vec<(usize, usize)> = cands
        .iter()
        .map(|&g| (frag_obs[g][0].0, frag_obs[g][frag_obs[g].len() - 1].0))
        .collect();
    let in_view = |c: usize, f: usize| -> bool {
        f >= span[c].0
            && f <= span[c].1
            && frag_obs[cands[c]].binary_search_by_key(&f, |x| x.0).is_ok()
    };
    let step = frames.div_ceil(opts.frames.max(1)).max(1);
    let mut search = Search {
        unary: &unary,
        anchored: &anchored,
        u,
        best: Vec::new(),
        best_score: 0.0,
        current: Vec::new(),
        used: vec![false; u],
        visits: 0,
    };
    for f in (0..frames).step_by(step) {
        let view: Vec<usize> = (0..cands.len()).filter(|&c| in_view(c, f)).collect();
        if view.is_empty() {
            continue;
        }
        for &c in &view {
            seen[c] += 1;
        }
        // Clusters: the candidates in view connected by rigid distances.
        let mut cluster_of = vec![usize::MAX; cands.len()];
        let mut clusters: Vec<Vec<usize>> = Vec::new();
        for &c in &view {
            if cluster_of[c] != usize::MAX {
                continue;
            }
            let id = clusters.len();
            let mut members = vec![c];
            cluster_of[c] = id;
            let mut next = 0;
            while next < members.len() {
                let a = members[next];
                next += 1;
                for &(b, _) in &edges[a] {
                    if cluster_of[b] == usize::MAX && in_view(b, f) {
                        cluster_of[b] = id;
                        members.push(b);
                    }
                }
            }
            clusters.push(members);
        }
        // Clusters named best first, each from the names the ones before left.
        search.used.iter_mut().for_each(|x| *x = false);
        let mut open: Vec<usize> = (0..clusters.len())
            .filter(|&k| clusters[k].len() <= opts.max_cluster)
            .collect();
        while !open.is_empty() {
            let mut pick: Option<(f64, usize, Vec<Option<usize>>)> = None;
            for &k in &open {
                let (score, names) = search.run(&clusters[k], &edges, &fit, &unseen);
                if score >= opts.min_score && pick.as_ref().is_none_or(|p| score > p.0) {
                    pick = Some((score, k, names));
                }
            }
            let Some((_, k, given)) = pick else {
                break;
            };
            for (&c, x) in clusters[k].iter().zip(&given) {
                if let Some(x) = *x {
                    votes[c * u + x] += 1;
                    search.used[x] = true;
                }
            }
            open.retain(|&o| o != k);
        }
    }

    // Fragments settled most-voted first; a name goes to no two fragments in one frame, and only where it is free.
    let mut settled: Vec<(f64, usize, usize, usize)> = Vec::new();
    for c in 0..cands.len() {
        let total: usize = votes[c * u..(c + 1) * u].iter().sum();
        if total == 0 {
            continue;
        }
        let (x, &most) = votes[c * u..(c + 1) * u]
            .iter()
            .enumerate()
            .max_by_key(|&(x, &v)| (v, std::cmp::Reverse(x)))
            .expect("u > 0");
        if (most as f64) < opts.majority * seen[c] as f64 {
            continue;
        }
        settled.push((most as f64 / seen[c] as f64, most, c, x));
    }
    settled.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)).then(a.2.cmp(&b.2)));
    let mut got = Vec::new();
    for (_, _, c, x) in settled {
        let (g, i) = (cands[c], unseen[x]);
        if frag_obs[g]
            .iter()
            .any(|&(f, _)| holder[f * n + i] != usize::MAX)
        {
            continue;
        }
        for &(f, k) in &frag_obs[g] {
            holder[f * n + i] = k;
        }
        names[g] = Some(i as u32);
        got.push(g);
    }
    got
}

/// The best names for one cluster: a depth-first search over each member's looked-for names (or none), pruned
/// by the best the members left could still add.
struct Search<'a> {
    unary: &'a [f64],
    anchored: &'a [bool],
    u: usize,
    best: Vec<Option<usize>>,
    best_score: f64,
    current: Vec<Option<usize>>,
    /// Names given to clusters named before in this frame.
    used: Vec<bool>,
    visits: usize,
}

/// Nodes one cluster's search may visit; a cluster that needs more keeps the best found by then.
const MAX_VISITS: usize = 200_000;

impl Search<'_> {
    /// The best score and names (indices into the looked-for markers) of `members`.
    fn run(
        &mut self,
        members: &[usize],
        edges: &[Vec<(usize, f64)>],
        fit: &impl Fn(f64, usize, usize) -> f64,
        unseen: &[usize],
    ) -> (f64, Vec<Option<usize>>) {
        let m = members.len();
        // Each member's rigid distances to the members before it, by position in `members`.
        let links: Vec<Vec<(usize, f64)>> = (0..m)
            .map(|p| {
                edges[members[p]]
                    .iter()
                    .filter_map(|&(b, d)| members[..p].iter().position(|&x| x == b).map(|q| (q, d)))
                    .collect()
            })
            .collect();
        // The most each member can add: its best unary term, and at most 1 per link to an earlier member (each
        // link counted at its later end).
        let bound: Vec<f64> = (0..m)
            .map(|p| {
                let c = members[p];
                let best_unary = (0..self.u)
                    .map(|x| self.unary[c * self.u + x])
                    .fold(0.0f64, f64::max);
                best_unary + links[p].len() as f64
            })
            .collect();
        let mut rest = vec![0.0; m + 1];
        for p in (0..m).rev() {
            rest[p] = rest[p + 1] + bound[p];
        }
        // Each member's possible names: those with a fitting pair, to a named marker or to some name of a member
        // it is rigid to, best first.
        let options: Vec<Vec<usize>> = (0..m)
            .map(|p| {
                let c = members[p];
                let mut o: Vec<(f64, usize)> = (0..self.u)
                    .filter(|&x| !self.used[x])
                    .filter_map(|x| {
                        let mut best_link = 0.0f64;
                        for &(b, d) in &edges[c] {
                            if members.contains(&b) {
                                for y in (0..self.u).filter(|&y| y != x && !self.used[y]) {
                                    best_link = best_link.max(fit(d, unseen[x], unseen[y]));
                                }
                            }
                        }
                        let a = self.anchored[c * self.u + x];
                        let unary = self.unary[c * self.u + x];
                        (unary.is_finite() && (a || best_link > 0.0))
                            .then_some((unary + best_link, x))
                    })
                    .collect();
                o.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
                o.into_iter().map(|x| x.1).collect()
            })
            .collect();
        self.best = vec![None; m];
        self.best_score = 0.0;
        self.current = vec![None; m];
        self.visits = 0;
        self.descend(0, 0.0, members, &links, &rest, &options, fit, unseen);
        (self.best_score, self.best.clone())
    }

    #[allow(clippy::too_many_arguments)]
    fn descend(
        &mut self,
        p: usize,
        score: f64,
        members: &[usize],
        links: &[Vec<(usize, f64)>],
        rest: &[f64],
        options: &[Vec<usize>],
        fit: &impl Fn(f64, usize, usize) -> f64,
        unseen: &[usize],
    ) {
        self.visits += 1;
        if self.visits > MAX_VISITS || score + rest[p] <= self.best_score {
            return;
        }
        if p == members.len() {
            if self.supported(members, links, fit, unseen) {
                self.best_score = score;
                self.best.clone_from(&self.current);
            }
            return;
        }
        let c = members[p];
        for &x in &options[p] {
            if self.current[..p].contains(&Some(x)) {
                continue;
            }
            let mut s = self.unary[c * self.u + x];
            for &(q, d) in &links[p] {
                if let Some(y) = self.current[q] {
                    s += fit(d, unseen[x], unseen[y]);
                }
            }
            self.current[p] = Some(x);
            self.descend(p + 1, score + s, members, links, rest, options, fit, unseen);
        }
        self.current[p] = None;
        self.descend(p + 1, score, members, links, rest, options, fit, unseen);
    }

    /// Whether every named member has a fitting pair: to a named marker, or to another named member.
    fn supported(
        &self,
        members: &[usize],
        links: &[Vec<(usize, f64)>],
        fit: &impl Fn(f64, usize, usize) -> f64,
        unseen: &[usize],
    ) -> bool {
        (0..members.len()).all(|p| {
            let Some(x) = self.current[p] else {
                return true;
            };
            self.anchored[members[p] * self.u + x]
                || links[p].iter().any(|&(q, d)| {
                    self.current[q].is_some_and(|y| fit(d, unseen[x], unseen[y]) > 0.0)
                })
                || (p + 1..members.len()).any(|r| {
                    self.current[r].is_some_and(|y| {
                        links[r]
                            .iter()
                            .any(|&(q, d)| q == p && fit(d, unseen[y], unseen[x]) > 0.0)
                    })
                })
        })
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use nalgebra::{Rotation3, Unit, Vector3};

    use super::*;
    use crate::calibration::{CalibrateOptions, calibrate};
    use crate::synthetic::{TurningOptions, labelled_turning_figure};
    use crate::template::Template;

    /// A standing template of the paper's figure with its arms held out sideways, as in a T-pose static trial.
    fn t_pose_template() -> Template {
        let mut t = Template::paper14();
        let at = |t: &Template, n: &str| {
            Vector3::from(t.markers[t.index_of(n).expect("paper14 marker")].position)
        };
        let up = t.up_vector().into_inner();
        let left = (at(&t, "LSHO") - at(&t, "RSHO")).normalize();
        let forward = Unit::new_normalize(up.cross(&left));
        for (side, out) in [("L", left), ("R", -left)] {
            let shoulder = at(&t, &format!("{side}SHO"));
            let elbow = at(&t, &format!("{side}ELB")) - shoulder;
            // The quarter turn about the forward axis that lifts the hanging arm outwards.
            let lift = [FRAC_PI_2, -FRAC_PI_2]
                .map(|a| Rotation3::from_axis_angle(&forward, a))
                .into_iter()
                .max_by(|a, b| (a * elbow).dot(&out).total_cmp(&(b * elbow).dot(&out)))
                .expect("two turns");
            for m in ["ELB", "WA"] {
                let k = t.index_of(&format!("{side}{m}")).expect("paper14 arm");
                let p = shoulder + lift * (at(&t, &format!("{side}{m}")) - shoulder);
                t.markers[k].position = [p.x, p.y, p.z];
            }
        }
        let standing = labelled_turning_figure(&TurningOptions {
            template: t,
            ..TurningOptions::standing(50)
        });
        calibrate(&standing, &CalibrateOptions::default()).expect("standing template")
    }

    /// The walking figure, one fragment per marker, against the T-pose template: the trunk and legs named, the
    /// arms (which hang and swing) not; with `stray`, one more fragment: a reflection fixed in the room where the
    /// left wrist is in the first frame. Returns what `name_unseen` names the arms (and the stray, last), with
    /// their true names.
    fn arms_of_the_walk(stray: bool) -> Vec<(String, Option<String>)> {
        let template = t_pose_template();
        let model = BodyModel::new(&template);
        let mut walk = labelled_turning_figure(&TurningOptions::default());
        if stray {
            let wrist = walk.labels.iter().position(|l| l == "LWA").expect("LWA");
            let at = (0..walk.frames())
                .find_map(|f| walk.get(f, wrist))
                .expect("a wrist");
            let mut points = Vec::new();
            for f in 0..walk.frames() {
                points.extend((0..walk.markers()).map(|c| walk.get(f, c)));
                points.push(Some(at));
            }
            let mut labels = walk.labels.clone();
            labels.push("stray".into());
            walk =
                trial::Trial::from_points(labels, walk.rate_hz, points).expect("one more column");
        }
        let obs = Observations::one_fragment_per_column(&walk);
        let index = |name: &str| model.names.iter().position(|m| m == name).map(|i| i as u32);
        let looked_for =
            |name: &str| name.ends_with("ELB") || name.ends_with("WA") || name == "stray";
        let mut names: Vec<Option<u32>> = walk
            .labels
            .iter()
            .map(|l| if looked_for(l) { None } else { index(l) })
            .collect();
        let frag_obs = obs.by_fragment(names.len());
        name_unseen(
            &model,
            &obs,
            &frag_obs,
            &mut names,
            true,
            &PoseFreeOptions::default(),
        );
        walk.labels
            .iter()
            .zip(&names)
            .filter(|(l, _)| looked_for(l))
            .map(|(l, n)| (l.clone(), n.map(|i| model.names[i as usize].clone())))
            .collect()
    }

    #[test]
    fn a_fragment_is_placed_where_the_template_holds_its_marker_however_the_body_is_moved() {
        let model = BodyModel::new(&Template::paper14());
        let n = model.len();
        let moved = Isometry3::new(
            Vector3::new(1500.0, -300.0, 40.0),
            Vector3::new(0.3, -1.2, 2.0),
        );
        // Two frames of every marker at its template position moved; marker 0 is the fragment placed, and is not
        // named itself.
        let mut obs = Observations {
            frames: 2,
            start: vec![0, n, 2 * n],
            ..Default::default()
        };
        for _ in 0..2 {
            for r in &model.reference {
                obs.points.push(moved * r);
                obs.fragment.push(crate::tracking::NO_FRAGMENT);
            }
        }
        let list = [(0, 0), (1, n)];
        let mut body = vec![None; 2];
        let mut scratch = (Vec::new(), Vec::new());
        let named = |f: usize, j: usize| (j != 0).then_some(f * n + j);
        let p = place_in_template(&model, &obs, &list, named, &mut body, &mut scratch)
            .expect("13 markers named");
        assert!((p - model.reference[0]).norm() < 1e-6, "placed at {p}");
        // Three markers named are too few for the body's frame.
        let mut body = vec![None; 2];
        let few = |f: usize, j: usize| (1..4).contains(&j).then_some(f * n + j);
        assert!(place_in_template(&model, &obs, &list, few, &mut body, &mut scratch).is_none());
    }

    #[test]
    fn the_arms_a_t_pose_template_holds_out_are_named_hanging() {
        let arms = arms_of_the_walk(false);
        assert_eq!(arms.len(), 4);
        for (truth, got) in &arms {
            assert_eq!(Some(truth), got.as_ref(), "{arms:?}");
        }
    }

    #[test]
    fn a_reflection_fixed_in_the_room_is_not_named() {
        let arms = arms_of_the_walk(true);
        assert_eq!(arms.last(), Some(&("stray".to_string(), None)), "{arms:?}");
        for (truth, got) in &arms[..arms.len() - 1] {
            assert_eq!(Some(truth), got.as_ref(), "{arms:?}");
        }
    }
}
