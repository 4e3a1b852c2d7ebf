//! Frame-to-frame tracking of labelled markers, fragment votes.
//!
//! From a booted frame ([`crate::boot`]) the tracker walks forwards to the end and backwards to the start. In each
//! frame:
//! 1. every marker held in the previous frame is predicted at constant velocity, and the held markers are assigned
//!    to the frame's points optimally with a gate ([`crate::assignment`]); a point that continues the fragment
//!    (input trajectory piece) a marker was on is strongly preferred, so fragments keep their names;
//! 2. markers still unassigned (occluded, or never seen yet) are predicted *segment-rigidly*: the rigid motion of
//!    their group mates since the marker was last seen (or, for a marker never seen, the fit of the mates' template
//!    positions) carries the marker's position through the occlusion; they are assigned among the points left over;
//!    each such new assignment must agree with the group's pair distances;
//! 3. when fewer than a share of the markers are held, the frame is booted again.
//!
//! Points that no marker takes stay unlabelled: ghosts, or markers not in the template.
//!
//! [`vote`] then names whole fragments by majority over their frames, so a fragment carries one name from start to
//! end and two overlapping fragments never share one.

use std::ops::Range;

use nalgebra::Point3;

use crate::assignment::Assigner;
use crate::boot::{BodyModel, BootOptions, boot, kabsch};

/// Marker for "this observation belongs to no fragment" (anonymous per-frame points).
pub const NO_FRAGMENT: u32 = u32::MAX;
/// The end of a list of columns (see `State::by_name`).
const NO_COLUMN: u32 = u32::MAX;
/// Fewest columns (points) of a frame for which [`State::allow_near_by_name`] takes the place of
/// [`State::allow_near`] in its first pass: its lists of each name's columns cost a few instructions a column a
/// frame, and each row saves the distances to the columns between its gate and its limit along the axis, which
/// only a dense frame has many of. 36 from 20 to 36 on the soma benches: the 42- and 39-marker ones gain at every
/// count tried, the 34-marker ones (18 points a frame on average) lose below 36. Either way gives the same pairs.
const BY_NAME_COLUMNS: usize = 36;

/// How far along the sorted axis a scan for pairs within `limit` must reach: a little more than `limit`, so that
/// a column out of reach is over the limit's square by far more than rounding; every column when the limit is so
/// small that its square could be subnormal.
#[inline(always)]
fn axis_reach(limit: f64) -> f64 {
    if limit >= 1e-150 {
        limit * (1.0 + 1e-6)
    } else {
        f64::INFINITY
    }
}

/// Every frame's points, with the fragment each belongs to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observations {
    pub frames: usize,
    /// Frame `f`'s observations are `start[f]..start[f + 1]`.
    pub start: Vec<usize>,
    pub points: Vec<Point3<f64>>,
    /// Fragment id of each observation, [`NO_FRAGMENT`] when unknown.
    pub fragment: Vec<u32>,
}

impl Observations {
    pub fn frame(&self, f: usize) -> Range<usize> {
        self.start[f]..self.start[f + 1]
    }

    /// The observation holding each of `n` markers in each frame (`[f * n + i]`, `usize::MAX` for none) under the
    /// fragment names `names`, `frag_obs` each fragment's observations (a name outside the `n` markers holds
    /// nothing).
    pub(crate) fn holders(
        &self,
        n: usize,
        frag_obs: &[Vec<(usize, usize)>],
        names: &[Option<u32>],
    ) -> Vec<usize> {
        let mut holder = vec![usize::MAX; self.frames * n];
        for (list, name) in frag_obs.iter().zip(names) {
            if let Some(i) = name.map(|i| i as usize).filter(|&i| i < n) {
                for &(f, k) in list {
                    holder[f * n + i] = k;
                }
            }
        }
        holder
    }

    /// [`Observations::holders`] with the observations as u32 (`u32::MAX` for none), as the fragment ids are:
    /// half the memory to set up and to read, for the passes that look a name up in every sampled frame of
    /// every chain (2³² observations would be 96 GB of points).
    pub(crate) fn holders_u32(
        &self,
        n: usize,
        frag_obs: &[Vec<(usize, usize)>],
        names: &[Option<u32>],
    ) -> Vec<u32> {
        let mut holder = vec![u32::MAX; self.frames * n];
        for (list, name) in frag_obs.iter().zip(names) {
            if let Some(i) = name.map(|i| i as usize).filter(|&i| i < n) {
                for &(f, k) in list {
                    holder[f * n + i] = k as u32;
                }
            }
        }
        holder
    }

    /// A labelled trial as observations with one fragment per column (the column's index), for tests.
    #[cfg(test)]
    pub(crate) fn one_fragment_per_column(trial: &trial::Trial) -> Observations {
        let mut o = Observations {
            frames: trial.frames(),
            start: vec![0],
            ..Default::default()
        };
        for f in 0..trial.frames() {
            for t in 0..trial.markers() {
                if let Some(p) = trial.get(f, t) {
                    o.points.push(p);
                    o.fragment.push(t as u32);
                }
            }
            o.start.push(o.points.len());
        }
        o
    }

    /// The (frame, observation index) pairs of each of the first `nf` fragments, in frame order.
    pub fn by_fragment(&self, nf: usize) -> Vec<Vec<(usize, usize)>> {
        // Each list made at its final size: grown one push at a time, their reallocations were most of the cost.
        let mut len = vec![0usize; nf];
        for &g in &self.fragment {
            if g != NO_FRAGMENT && (g as usize) < nf {
                len[g as usize] += 1;
            }
        }
        let mut out: Vec<Vec<(usize, usize)>> = len.into_iter().map(Vec::with_capacity).collect();
        for f in 0..self.frames {
            for k in self.frame(f) {
                let g = self.fragment[k];
                if g != NO_FRAGMENT && (g as usize) < nf {
                    out[g as usize].push((f, k));
                }
            }
        }
        out
    }

    /// Frame `f`'s point for each marker under fragment names `names` (indexed by fragment id), `None` for a
    /// marker no fragment in the frame is named as; `at` must hold one entry per marker.
    pub fn named_in_frame(&self, f: usize, names: &[Option<u32>], at: &mut [Option<Point3<f64>>]) {
        at.iter_mut().for_each(|a| *a = None);
        for k in self.frame(f) {
            let g = self.fragment[k];
            if g != NO_FRAGMENT
                && let Some(Some(i)) = names.get(g as usize)
            {
                at[*i as usize] = Some(self.points[k]);
            }
        }
    }

    /// Number of fragments (one more than the largest id).
    pub fn fragments(&self) -> usize {
        self.fragment
            .iter()
            .filter(|&&g| g != NO_FRAGMENT)
            .map(|&g| g as usize + 1)
            .max()
            .unwrap_or(0)
    }
}

/// Options of [`track`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrackOptions {
    /// Gate of a held marker around its constant-velocity prediction, millimetres, plus `speed_gate` times its
    /// speed in millimetres per frame (a faster marker is predicted less well).
    pub gate_mm: f64,
    pub speed_gate: f64,
    /// Gate around a segment-rigid prediction from the marker's own last position.
    pub segment_gate_mm: f64,
    /// Gate around a prediction from the template (a marker not seen yet in this trial).
    pub template_gate_mm: f64,
    /// Re-boot when fewer than this share of `min(markers, points)` are held.
    pub reboot_fraction: f64,
    /// Frames between two re-boot attempts.
    pub reboot_interval: usize,
    /// A re-boot must verify at least this share of the template's markers. A frame with a handful of markers in
    /// view (the subject at the edge of the volume) and a few ghosts passes the relative entrance threshold with a
    /// wrong but self-consistent labelling; such stretches are named by continuity instead ([`name_leftovers`]).
    pub reboot_min_share: f64,
    /// Cost factor for a point continuing the fragment the marker is on.
    pub fragment_bonus: f64,
    pub boot: BootOptions,
    /// Frames tried for the first boot (the best accepted one is used).
    pub boot_attempts: usize,
    /// With a standing template, the share of `min(markers, points)` the best first boot must verify to be taken
    /// when none reached the boot's entrance ([`crate::boot::BootOptions::entrance`]).
    pub standing_entrance: f64,
    /// Frames between two searches for markers still missing ([`crate::boot::recover`]).
    pub recover_interval: usize,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            gate_mm: 25.0,
            speed_gate: 0.5,
            segment_gate_mm: 35.0,
            template_gate_mm: 50.0,
            reboot_fraction: 0.5,
            reboot_interval: 10,
            reboot_min_share: 0.3,
            fragment_bonus: 0.3,
            boot: BootOptions::default(),
            boot_attempts: 8,
            standing_entrance: 0.4,
            recover_interval: 10,
        }
    }
}

/// What tracking found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tracked {
    /// Marker index of each observation, `None` when unlabelled.
    pub labels: Vec<Option<u32>>,
    /// The first boot's frame, `None` when no frame could be booted.
    pub boot_frame: Option<usize>,
    /// Frames where tracking re-booted.
    pub reboots: Vec<usize>,
    /// Boots tried and accepted (the first boot's attempts included).
    pub boot_attempts: usize,
    pub boots_accepted: usize,
    /// The first boot's accepted attempts, by frame: each an independent labelling of its frame, which
    /// [`cross_check_boots`] may use instead of booting a frame of its own.
    pub first_boots: Vec<(usize, Vec<Option<usize>>)>,
}

struct State<'a> {
    model: &'a BodyModel,
    obs: &'a Observations,
    opts: &'a TrackOptions,
    n: usize,
    /// Labelled positions, frame-major `frames × n`.
    pos: Vec<Option<Point3<f64>>>,
    labels: Vec<Option<u32>>,
    frag_label: Vec<Option<u32>>,
    last_seen: Vec<Option<usize>>,
    assigner: Assigner,
    /// The allowed (row, column, cost) pairs of a [`State::solve`], each row's column, and the (marker,
    /// observation) pairs of the last solve.
    allowed: Vec<(usize, usize, f64)>,
    assignment: Vec<Option<usize>>,
    pairs: Vec<(usize, usize)>,
    /// The columns' points of a [`State::solve`], gathered once for all its rows, one coordinate per array (so
    /// that one row's distances to all of them are computed in a loop the compiler vectorises), and one row's
    /// squared distances to them.
    col_x: Vec<f64>,
    col_y: Vec<f64>,
    col_z: Vec<f64>,
    dist2: Vec<f64>,
    /// Whether the frame's first pass finds its pairs by [`State::allow_near_by_name`] (see
    /// [`BY_NAME_COLUMNS`]), and the lists it reads, made by [`State::list_names`] for the frame: each column's
    /// fragment's name (`NO_FRAGMENT` for none), and each name's columns (`own_first[i]`, then `own_next[b]`,
    /// [`NO_COLUMN`] ending them); and the names again by position in the frame's [`SortedColumns`], which the
    /// scan along the axis reads (in step with its points, not through the column's index).
    by_name: bool,
    col_name: Vec<u32>,
    sorted_name: Vec<u32>,
    own_first: Vec<u32>,
    own_next: Vec<u32>,
    gate: Vec<f64>,
    rows: Vec<usize>,
    cols: Vec<usize>,
    preds: Vec<Point3<f64>>,
    /// Per-frame scratch, kept across frames so that tracking allocates nothing per frame: each row's
    /// group-corrected prediction, each marker's residual and row, a frame's positions, a group's point pairs.
    corrected: Vec<Point3<f64>>,
    resid: Vec<Option<nalgebra::Vector3<f64>>>,
    row_of: Vec<usize>,
    frame_pos: Vec<Option<Point3<f64>>>,
    src: Vec<Point3<f64>>,
    dst: Vec<Point3<f64>>,
    reboots: Vec<usize>,
    attempts: usize,
    accepted: usize,
    first_boots: Vec<(usize, Vec<Option<usize>>)>,
    /// The previous frame was (re)booted: no velocity is known yet.
    fresh: bool,
    /// Frames between re-boot attempts while nothing is held, doubled after each failure.
    backoff: usize,
}

/// Tracks the whole trial (see the module docs).
pub fn track(model: &BodyModel, obs: &Observations, opts: &TrackOptions) -> Tracked {
    let n = model.len();
    let mut st = State {
        model,
        obs,
        opts,
        n,
        pos: vec![None; obs.frames * n],
        labels: vec![None; obs.points.len()],
        frag_label: vec![None; obs.fragments()],
        last_seen: vec![None; n],
        assigner: Assigner::new(),
        allowed: Vec::new(),
        assignment: Vec::new(),
        pairs: Vec::new(),
        col_x: Vec::new(),
        col_y: Vec::new(),
        col_z: Vec::new(),
        dist2: Vec::new(),
        by_name: false,
        col_name: Vec::new(),
        sorted_name: Vec::new(),
        own_first: Vec::new(),
        own_next: Vec::new(),
        gate: Vec::new(),
        rows: Vec::new(),
        cols: Vec::new(),
        preds: Vec::new(),
        corrected: Vec::new(),
        resid: Vec::new(),
        row_of: Vec::new(),
        frame_pos: Vec::new(),
        src: Vec::new(),
        dst: Vec::new(),
        reboots: Vec::new(),
        attempts: 0,
        first_boots: Vec::new(),
        accepted: 0,
        fresh: true,
        backoff: 1,
    };
    if n == 0 || obs.frames == 0 {
        return Tracked {
            labels: st.labels,
            ..Tracked::default()
        };
    }
    let Some(b) = st.first_boot() else {
        return Tracked {
            labels: st.labels,
            boot_frame: None,
            reboots: Vec::new(),
            boot_attempts: st.attempts,
            boots_accepted: 0,
            first_boots: st.first_boots,
        };
    };
    let frag_at_boot = st.frag_label.clone();
    st.reset_last_seen(b);
    st.fresh = true;
    let mut last_attempt = b;
    for f in b + 1..obs.frames {
        st.track_frame(f, f - 1, (f >= b + 2).then(|| f - 2), &mut last_attempt);
    }
    st.frag_label = frag_at_boot;
    st.reset_last_seen(b);
    st.fresh = true;
    last_attempt = b;
    for f in (0..b).rev() {
        st.track_frame(f, f + 1, (f + 2 <= b).then_some(f + 2), &mut last_attempt);
    }
    st.reboots.sort_unstable();
    Tracked {
        labels: st.labels,
        boot_frame: Some(b),
        reboots: st.reboots,
        boot_attempts: st.attempts,
        boots_accepted: st.accepted,
        first_boots: st.first_boots,
    }
}

/// For each boot (a frame and its assignment, marker → point of the frame), how far the other boots agree with
/// it: +1 for every fragment another boot gives the same name, −1 for every fragment it gives another name.
///
/// Boots of different frames are independent looks at the subject, and the truth is one labelling: right boots
/// agree with each other wherever they see the same fragments, while wrong ones (a mirror, a limb's markers
/// shifted by one) go wrong in ways of their own. Boots that share no fragment support nothing either way.
fn fragment_support(obs: &Observations, boots: &[(usize, &[Option<usize>])]) -> Vec<i64> {
    // Each boot's (fragment, marker) pairs, sorted by fragment for the merge below.
    let named: Vec<Vec<(u32, usize)>> = boots
        .iter()
        .map(|(f, assignment)| {
            let start = obs.frame(*f).start;
            let mut v: Vec<(u32, usize)> = assignment
                .iter()
                .enumerate()
                .filter_map(|(i, a)| {
                    let g = obs.fragment[start + (*a)?];
                    (g != NO_FRAGMENT).then_some((g, i))
                })
                .collect();
            v.sort_unstable();
            v
        })
        .collect();
    let mut support = vec![0i64; boots.len()];
    for a in 0..named.len() {
        for b in a + 1..named.len() {
            let (mut x, mut y, mut s) = (0, 0, 0i64);
            while x < named[a].len() && y < named[b].len() {
                let ((ga, ia), (gb, ib)) = (named[a][x], named[b][y]);
                match ga.cmp(&gb) {
                    std::cmp::Ordering::Less => x += 1,
                    std::cmp::Ordering::Greater => y += 1,
                    std::cmp::Ordering::Equal => {
                        s += if ia == ib { 1 } else { -1 };
                        x += 1;
                        y += 1;
                    }
                }
            }
            support[a] += s;
            support[b] += s;
        }
    }
    support
}

/// A row's distance limit for its gate `g`, and the limit squared with a margin of a part in 10⁹ for rounding, as
/// [`State::allow`] takes them: a point of the fragment already holding the name costs its distance times `bonus`,
/// so none farther than `g / bonus` can come under the gate. One function for both scans, which must allow the same
/// pairs.
fn gate_limits(g: f64, bonus: f64) -> (f64, f64) {
    let lim = g / bonus;
    (lim, lim * lim * (1.0 + 1e-9))
}

impl State<'_> {
    fn frame_points(&self, f: usize) -> &[Point3<f64>] {
        &self.obs.points[self.obs.frame(f)]
    }

    fn reset_last_seen(&mut self, b: usize) {
        for i in 0..self.n {
            self.last_seen[i] = self.pos[b * self.n + i].map(|_| b);
        }
    }

    /// Whether a first boot short of the entrance may still be taken: only with a standing template, whose
    /// pair checks know one pose, so that a subject who walks with the arms down against a template standing with
    /// them out (a T-pose) verifies little beyond the legs, and only when it verified
    /// [`TrackOptions::standing_entrance`] of the markers it could.
    fn standing_fallback(&self, f: usize, bt: &crate::boot::Boot) -> bool {
        let could = self.n.min(self.obs.frame(f).len()) as f64;
        !self.model.dynamic
            && bt.verified as f64 >= (self.opts.standing_entrance * could).ceil().max(3.0)
    }

    /// Boots the frames most likely to succeed (those whose point count is closest to the marker count, spread over
    /// the trial) until one is accepted; applies it and returns its frame.
    fn first_boot(&mut self) -> Option<usize> {
        let n = self.n as f64;
        let order: Vec<(f64, usize)> = (0..self.obs.frames)
            .map(|f| {
                let c = self.obs.frame(f).len() as f64;
                (c.min(n) - 0.5 * (c - n).max(0.0), f)
            })
            .collect();
        // Frames with (nearly) the most markers, and of those a few spread evenly over the trial: one of them
        // is likely to be posed like the template. The best accepted boot is kept (by score, or for a standing
        // template by its orientation checks first: see below).
        let top = order.iter().map(|o| o.0).fold(f64::NEG_INFINITY, f64::max);
        let good: Vec<usize> = order
            .iter()
            .filter(|o| o.0 >= top - 2.0)
            .map(|o| o.1)
            .collect();
        let k = self.opts.boot_attempts.max(1).min(good.len());
        let mut picks: Vec<usize> = (0..k)
            .map(|a| good[(2 * a + 1) * good.len() / (2 * k)])
            .collect();
        // If none of those is accepted, more frames from the whole trial, in between.
        let more = 3 * k;
        let frames = self.obs.frames;
        let extra: Vec<usize> = (0..more)
            .map(|a| (2 * a + 1) * frames / (2 * more))
            .filter(|f| !picks.contains(f))
            .collect();
        picks.extend(extra);
        // And if none of those either, frames at even steps over the whole trial, about DENSE more: a template from
        // a fast motion boots only near its own pose (c3d.org's golf swing, soma + yaw seed 2, booted only within
        // a few frames of its reference frame, none of the 32 above, and nothing was named: 0.00%, 68.39% with
        // these). They cost only a trial that no other frame boots. A standing template has its fallbacks for
        // that (see below), chosen among the frames above.
        const DENSE: usize = 120;
        if self.model.dynamic {
            let step = (frames / DENSE).max(1);
            let dense: Vec<usize> = (0..frames)
                .step_by(step)
                .filter(|f| !picks.contains(f))
                .collect();
            picks.extend(dense);
        }
        let mut best: Option<(usize, crate::boot::Boot)> = None;
        // Every boot short of the entrance that a standing fallback could take, for the vote between them below.
        let mut fallbacks: Vec<(usize, crate::boot::Boot)> = Vec::new();
        // The scores of the accepted ones (`self.first_boots` holds their frames and names), of which a standing
        // template takes the one fewest orientation checks deny.
        let mut accepted_scores: Vec<f64> = Vec::new();
        for (tried, f) in picks.into_iter().enumerate() {
            if tried >= k && best.as_ref().is_some_and(|b| b.1.accepted) {
                break;
            }
            self.attempts += 1;
            let Some(bt) = boot(self.model, self.frame_points(f), &self.opts.boot) else {
                continue;
            };
            let better = match &best {
                None => true,
                Some((_, b)) => (bt.accepted, -bt.score) > (b.accepted, -b.score),
            };
            // Good enough to stop looking: a few millimetres per marker from its prediction.
            let perfect = bt.accepted && bt.score < 3.0 * self.n as f64;
            if bt.accepted {
                self.first_boots.push((f, bt.assignment.clone()));
                accepted_scores.push(bt.score);
            }
            if !bt.accepted && self.standing_fallback(f, &bt) {
                fallbacks.push((f, bt.clone()));
            }
            if better {
                best = Some((f, bt));
            }
            if perfect {
                break;
            }
        }
        let (f, bt) = best?;
        // With a standing template, of several boots the one with the fewest orientation checks flipped (a
        // mirror image fits every pair distance, but not the side of a triangle a far marker is on); a template
        // from motion boots reliably, and its best score is taken.
        let flipped = |f: usize, assignment: &[Option<usize>]| -> usize {
            let points = self.frame_points(f);
            let at: Vec<Option<Point3<f64>>> =
                assignment.iter().map(|a| a.map(|j| points[j])).collect();
            crate::consistency::orientation_of(self.model, &at).1
        };
        let (f, assignment) = if !bt.accepted {
            // None reached the entrance: of the fallbacks, the fewest checks flipped, then the one the others
            // agree with most by the fragments they name alike (see `fragment_support`), then the lowest score.
            let support = fragment_support(
                self.obs,
                &fallbacks
                    .iter()
                    .map(|(f, b)| (*f, b.assignment.as_slice()))
                    .collect::<Vec<_>>(),
            );
            // (Only a standing template has fallbacks: see `standing_fallback`.)
            let flipped: Vec<usize> = fallbacks
                .iter()
                .map(|(f, b)| flipped(*f, &b.assignment))
                .collect();
            let chosen = (0..fallbacks.len()).min_by(|&a, &b| {
                flipped[a]
                    .cmp(&flipped[b])
                    .then(support[b].cmp(&support[a]))
                    .then(fallbacks[a].1.score.total_cmp(&fallbacks[b].1.score))
            })?;
            let (f, b) = fallbacks.swap_remove(chosen);
            (f, b.assignment)
        } else if self.model.dynamic || self.first_boots.len() < 2 {
            (f, bt.assignment)
        } else {
            // Accepted boots: the fewest checks flipped, then the lowest score.
            let flipped: Vec<usize> = self
                .first_boots
                .iter()
                .map(|(f, a)| flipped(*f, a))
                .collect();
            let chosen = (0..flipped.len())
                .min_by(|&a, &b| {
                    flipped[a]
                        .cmp(&flipped[b])
                        .then(accepted_scores[a].total_cmp(&accepted_scores[b]))
                })
                .unwrap_or(0);
            self.first_boots[chosen].clone()
        };
        self.accepted += 1;
        self.apply_boot(f, &assignment, true);
        Some(f)
    }

    fn apply_boot(&mut self, f: usize, assignment: &[Option<usize>], replace: bool) {
        let r = self.obs.frame(f);
        if replace {
            for k in r.clone() {
                self.labels[k] = None;
            }
            for i in 0..self.n {
                self.pos[f * self.n + i] = None;
            }
        }
        for (i, a) in assignment.iter().enumerate() {
            let Some(j) = *a else { continue };
            let k = r.start + j;
            if self.pos[f * self.n + i].is_some() || self.labels[k].is_some() {
                continue;
            }
            self.set(f, i, k);
        }
    }

    // Inlined: it is a handful of stores, made for nearly every point of every frame.
    #[inline(always)]
    fn set(&mut self, f: usize, i: usize, k: usize) {
        self.labels[k] = Some(i as u32);
        self.pos[f * self.n + i] = Some(self.obs.points[k]);
        self.last_seen[i] = Some(f);
        let g = self.obs.fragment[k];
        if g != NO_FRAGMENT {
            self.frag_label[g as usize] = Some(i as u32);
        }
    }

    fn fragment_cost(&self, i: usize, k: usize, d: f64, gate: f64) -> f64 {
        let g = self.obs.fragment[k];
        if g == NO_FRAGMENT {
            return d;
        }
        match self.frag_label[g as usize] {
            Some(l) if l as usize == i => d * self.opts.fragment_bonus,
            Some(_) => d + 0.5 * gate,
            None => d,
        }
    }

    fn track_frame(
        &mut self,
        f: usize,
        prev: usize,
        prev2: Option<usize>,
        last_attempt: &mut usize,
    ) {
        let n = self.n;
        let r = self.obs.frame(f);
        let m = r.len();
        // Right after a boot no velocity is known: wider gates; the group-shift correction below does the rest.
        let widen = if std::mem::take(&mut self.fresh) {
            2.0
        } else {
            1.0
        };
        // Pass 1: held markers at constant velocity.
        // Room for every marker, written in place and cut to the markers held in `prev`.
        self.rows.clear();
        self.rows.resize(n, 0);
        self.preds.clear();
        self.preds.resize(n, Point3::origin());
        self.gate.clear();
        self.gate.resize(n, 0.0);
        let mut held = 0;
        for i in 0..n {
            if let Some(p1) = self.pos[prev * n + i] {
                let v = prev2
                    .and_then(|p| self.pos[p * n + i])
                    .map_or(nalgebra::Vector3::zeros(), |p2| p1 - p2);
                self.rows[held] = i;
                self.preds[held] = p1 + v;
                self.gate[held] = widen * (self.opts.gate_mm + self.opts.speed_gate * v.norm());
                held += 1;
            }
        }
        self.rows.truncate(held);
        self.preds.truncate(held);
        self.gate.truncate(held);
        self.cols.clear();
        self.cols.extend(r.clone());
        // The frame's points sorted along one axis, and their fragments' names, once for both solves of this pass
        // (their columns are the same, and nothing is named between them).
        let sorted = self.sort_columns();
        self.by_name = self.cols.len() >= BY_NAME_COLUMNS;
        if self.by_name {
            self.list_names(&sorted);
        }
        // The pair list is a buffer kept across frames, taken out while `set` needs the whole state.
        let mut pairs = std::mem::take(&mut self.pairs);
        self.solve(&mut pairs, Some(&sorted));
        // A segment that accelerates (or has no velocity yet, right after a boot) is predicted off by a common
        // shift, which can slide a dense cluster (a foot) by one marker. Correct each prediction by the mean
        // residual of its group, and solve again.
        if !pairs.is_empty() {
            let (resid, row_of) = (&mut self.resid, &mut self.row_of);
            resid.clear();
            resid.resize(n, None);
            row_of.clear();
            row_of.resize(n, usize::MAX);
            for (a, &i) in self.rows.iter().enumerate() {
                row_of[i] = a;
            }
            for &(i, k) in &pairs {
                resid[i] = Some(self.obs.points[k] - self.preds[row_of[i]]);
            }
            let mut worst: f64 = 0.0;
            self.corrected.clear();
            self.corrected.extend_from_slice(&self.preds);
            for (a, &i) in self.rows.iter().enumerate() {
                // The marker's own residual first, then its group's in order: the sums a chain of the two would
                // give, without the chained iterator's test, at every step, of which part it is in.
                let (mut sum, mut cnt) = (nalgebra::Vector3::zeros(), 0);
                if let Some(v) = resid[i] {
                    sum += v;
                    cnt += 1;
                }
                for &k in &self.model.groups[i] {
                    if let Some(v) = resid[k] {
                        sum += v;
                        cnt += 1;
                    }
                }
                if cnt > 0 {
                    let c = sum / cnt as f64;
                    worst = worst.max(c.norm());
                    self.corrected[a] += c;
                }
            }
            if worst > 3.0 {
                std::mem::swap(&mut self.preds, &mut self.corrected);
                self.solve(&mut pairs, Some(&sorted));
            }
        }
        for &(i, k) in &pairs {
            self.set(f, i, k);
        }
        self.pairs = pairs;
        self.after_pass1(f, r, m, last_attempt);
    }

    fn after_pass1(&mut self, f: usize, r: Range<usize>, m: usize, last_attempt: &mut usize) {
        let n = self.n;
        // Pass 2: the others, segment-rigidly, among the points left.
        self.cols.clear();
        for k in r.clone() {
            if self.labels[k].is_none() {
                self.cols.push(k);
            }
        }
        self.rows.clear();
        self.preds.clear();
        self.gate.clear();
        // With no point left no prediction can be given one: their rigid fits are skipped.
        if !self.cols.is_empty() {
            for i in 0..n {
                if self.pos[f * n + i].is_some() {
                    continue;
                }
                if let Some((p, g)) = self.segment_prediction(f, i) {
                    self.rows.push(i);
                    self.preds.push(p);
                    self.gate.push(g);
                }
            }
        }
        if !self.rows.is_empty() {
            // Few rows (the markers not held), among the points left: a scan of all columns costs less than
            // sorting them.
            let mut newly = std::mem::take(&mut self.pairs);
            self.solve(&mut newly, None);
            for &(i, k) in &newly {
                self.set(f, i, k);
            }
            // New assignments must agree with their group's pair distances.
            // Checked against the frame as it was before any of them is dropped.
            self.frame_pos.clear();
            self.frame_pos
                .extend_from_slice(&self.pos[f * n..(f + 1) * n]);
            for &(i, k) in &newly {
                let (checks, fails) =
                    self.model
                        .check_marker(i, &self.obs.points[k], &self.frame_pos);
                if checks == 0 || fails * 3 > checks {
                    self.labels[k] = None;
                    self.pos[f * n + i] = None;
                }
            }
            self.pairs = newly;
        }
        // Look for markers still missing, now and then.
        if f.is_multiple_of(self.opts.recover_interval.max(1)) {
            let held_now = self.pos[f * n..(f + 1) * n]
                .iter()
                .filter(|p| p.is_some())
                .count();
            if held_now < n && held_now < m && held_now >= 3 {
                let mut assignment: Vec<Option<usize>> = vec![None; n];
                for k in r.clone() {
                    if let Some(i) = self.labels[k] {
                        assignment[i as usize] = Some(k - r.start);
                    }
                }
                let before = assignment.clone();
                let gate = self.opts.boot.gate_mm;
                if crate::boot::recover(self.model, self.frame_points(f), &mut assignment, gate) > 0
                {
                    for i in 0..n {
                        if before[i].is_none()
                            && let Some(j) = assignment[i]
                        {
                            self.set(f, i, r.start + j);
                        }
                    }
                }
            }
        }
        // Re-boot when too little is held.
        let held = (0..n).filter(|&i| self.pos[f * n + i].is_some()).count();
        let need = self.opts.reboot_fraction * n.min(m) as f64;
        if (held as f64) < need
            && m >= 3
            && (f.abs_diff(*last_attempt) >= self.opts.reboot_interval
                || (held == 0 && f.abs_diff(*last_attempt) >= self.backoff))
        {
            *last_attempt = f;
            self.attempts += 1;
            // A boot verifies at most one marker per point: with fewer points than the share a re-boot must
            // verify, the attempt fails without being run.
            let floor = self.opts.reboot_min_share * n as f64;
            if m as f64 >= floor
                && let Some(bt) = boot(self.model, self.frame_points(f), &self.opts.boot)
                && bt.accepted
                && bt.verified > held
                && bt.verified as f64 >= floor
            {
                self.accepted += 1;
                self.reboots.push(f);
                self.apply_boot(f, &bt.assignment, bt.verified >= 2 * held);
                self.fresh = true;
                self.backoff = 1;
            } else {
                // With nothing held, a stretch where booting fails (the subject out of view) is retried at growing
                // intervals rather than every frame.
                self.backoff = (2 * self.backoff).min(16);
            }
        }
    }

    /// `cols` sorted along the axis of their widest spread, for [`State::solve`].
    fn sort_columns(&mut self) -> SortedColumns {
        let points = &self.obs.points;
        // The spread only chooses the axis (any axis gives the same pairs): `if v < lo` is one instruction where
        // `f64::min` adds NaN handling, and a NaN coordinate is simply passed over by either.
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &k in &self.cols {
            let q = &points[k];
            for c in 0..3 {
                lo[c] = if q[c] < lo[c] { q[c] } else { lo[c] };
                hi[c] = if q[c] > hi[c] { q[c] } else { hi[c] };
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        SortedColumns::new(
            axis,
            self.cols.iter().map(|&k| points[k]),
            (lo[axis], hi[axis]),
        )
    }

    /// Solves the gated assignment of `rows` (with `preds`, `gate`) to observation indices `cols`; `out` is
    /// given the (marker, observation) pairs. With `sorted` (made by [`State::sort_columns`] for these columns)
    /// each row tries only the columns near it along the sorted axis; without, every column.
    fn solve(&mut self, out: &mut Vec<(usize, usize)>, sorted: Option<&SortedColumns>) {
        out.clear();
        let (nr, nc) = (self.rows.len(), self.cols.len());
        if nr == 0 || nc == 0 {
            return;
        }
        // Only the allowed pairs, for the assigner: a prediction has one or two points within its gate.
        self.allowed.clear();
        let bonus = self.opts.fragment_bonus.max(1e-3);
        match sorted {
            Some(sorted) if self.by_name => self.allow_near_by_name(sorted, bonus),
            Some(sorted) => self.allow_near(sorted, bonus),
            None => self.allow_all(bonus),
        }
        self.assigner
            .assign_pairs_into(nr, nc, &self.allowed, &self.gate, &mut self.assignment);
        for (a, col) in self.assignment.iter().enumerate() {
            if let Some(b) = *col {
                out.push((self.rows[a], self.cols[b]));
            }
        }
    }

    /// The pair of row `a` (marker `i`, gate `g`) with column `b` for [`State::solve`], pushed to `allowed` when
    /// allowed, given their squared distance `d2`: the row's limit is `lim` (its gate over the fragment bonus), and
    /// `lim2` its square with a margin. Nearly every pair lies far outside the gate: those are ruled out on the
    /// squared distance, and the root (the cost) is taken only for the rest. The margin is far above rounding, so a
    /// pair whose rounded root is under `lim` is never ruled out, and the exact test decides.
    #[allow(clippy::too_many_arguments)] // one pair's figures, passed as they are in the loops that call it
    #[inline(always)]
    fn allow(
        &self,
        allowed: &mut Vec<(usize, usize, f64)>,
        (a, i, b): (usize, usize, usize),
        d2: f64,
        lim: f64,
        lim2: f64,
        g: f64,
    ) {
        if d2 > lim2 {
            return;
        }
        let d = d2.sqrt();
        if d < lim {
            let c = self.fragment_cost(i, self.cols[b], d, g);
            if c.is_finite() && c < g {
                allowed.push((a, b, c));
            }
        }
    }

    /// [`State::solve`]'s allowed pairs by a scan of every column for every row.
    fn allow_all(&mut self, bonus: f64) {
        // Every row scans every column: read the columns' points from three short runs, not through `cols` into
        // the whole trial's points each time (the same coordinates, so the same distances to the bit).
        self.col_x.clear();
        self.col_y.clear();
        self.col_z.clear();
        for &k in &self.cols {
            let q = &self.obs.points[k];
            self.col_x.push(q.x);
            self.col_y.push(q.y);
            self.col_z.push(q.z);
        }
        // Taken out while the rows are scanned, so that the scan may read the rest of the state.
        let mut allowed = std::mem::take(&mut self.allowed);
        let mut dist2 = std::mem::take(&mut self.dist2);
        dist2.clear();
        dist2.resize(self.cols.len(), 0.0);
        for (a, ((&i, p), &g)) in self
            .rows
            .iter()
            .zip(&self.preds)
            .zip(&self.gate)
            .enumerate()
        {
            let (lim, lim2) = gate_limits(g, bonus);
            // All of the row's squared distances first, without a branch (deciding pair by pair which to keep was
            // a mispredicted branch on every column): `(dx² + dy²) + dz²` in that order is exactly what
            // nalgebra's `(q - p).norm_squared()` computes for a 3-vector (it adds that to 0.0, which changes no
            // bit of a non-negative sum or a NaN), and there is no fused multiply-add without target flags.
            for (((d2, &x), &y), &z) in dist2
                .iter_mut()
                .zip(&self.col_x)
                .zip(&self.col_y)
                .zip(&self.col_z)
            {
                let (dx, dy, dz) = (x - p.x, y - p.y, z - p.z);
                *d2 = (dx * dx + dy * dy) + dz * dz;
            }
            // Then the few under the limit (a rarely taken branch, so a well predicted one).
            for (b, &d2) in dist2.iter().enumerate() {
                self.allow(&mut allowed, (a, i, b), d2, lim, lim2, g);
            }
        }
        self.allowed = allowed;
        self.dist2 = dist2;
    }

    /// The name of each column's fragment, by column and by position in `sorted`, and the columns of each name,
    /// for [`State::allow_near_by_name`] (see `col_name`): good while `cols`, `sorted` made of them, and the
    /// fragments' names stay as they are.
    fn list_names(&mut self, sorted: &SortedColumns) {
        let (col_name, own_first, own_next) =
            (&mut self.col_name, &mut self.own_first, &mut self.own_next);
        // One entry of each per column, written in place rather than pushed.
        col_name.clear();
        col_name.resize(self.cols.len(), NO_FRAGMENT);
        own_next.clear();
        own_next.resize(self.cols.len(), NO_COLUMN);
        own_first.clear();
        own_first.resize(self.n, NO_COLUMN);
        // Each column put at the head of its name's list: a list comes out last column first, and the pairs are
        // put in column order afterwards anyway.
        for ((b, &k), (col, next)) in self
            .cols
            .iter()
            .enumerate()
            .zip(col_name.iter_mut().zip(own_next.iter_mut()))
        {
            let g = self.obs.fragment[k];
            let name = if g == NO_FRAGMENT {
                NO_FRAGMENT
            } else {
                self.frag_label[g as usize].unwrap_or(NO_FRAGMENT)
            };
            *col = name;
            *next = match own_first.get_mut(name as usize) {
                Some(head) => std::mem::replace(head, b as u32),
                None => NO_COLUMN,
            };
        }
        self.sorted_name.clear();
        self.sorted_name
            .extend(sorted.order.iter().map(|&(_, b)| col_name[b as usize]));
    }

    /// [`State::solve`]'s allowed pairs, each row trying only the columns of `sorted` near it on the sorted axis:
    /// the same pairs as [`State::allow_all`], in the same order.
    #[inline(never)]
    fn allow_near(&mut self, sorted: &SortedColumns, bonus: f64) {
        // Taken out while the rows are scanned, so that the scan may read the rest of the state.
        let mut allowed = std::mem::take(&mut self.allowed);
        let n = sorted.order.len();
        let (order, point) = (&sorted.order[..n], &sorted.point[..n]);
        for (a, ((&i, p), &g)) in self
            .rows
            .iter()
            .zip(&self.preds)
            .zip(&self.gate)
            .enumerate()
        {
            let (lim, lim2) = gate_limits(g, bonus);
            // Only the columns whose coordinate along the axis is within `lim` of the prediction's can pass: the
            // squared distance is at least that coordinate's difference squared, rounding included.
            let reach = axis_reach(lim);
            let at = p[sorted.axis];
            let first = allowed.len();
            let s = sorted.first_within(at, reach);
            for s in s..n {
                let ((v, b), q) = (order[s], &point[s]);
                // `v` is the column's coordinate along the axis, so this is the distance's own difference there
                // and the end of the run is exact.
                if v - at > reach {
                    break;
                }
                // `(dx² + dy²) + dz²` in that order, as in `allow_all`.
                let (dx, dy, dz) = (q.x - p.x, q.y - p.y, q.z - p.z);
                let d2 = (dx * dx + dy * dy) + dz * dz;
                self.allow(&mut allowed, (a, i, b as usize), d2, lim, lim2, g);
            }
            // The row's pairs by column, as a scan of all columns in turn lists them.
            if allowed.len() > first + 1 {
                allowed[first..].sort_unstable_by_key(|e| e.1);
            }
        }
        self.allowed = allowed;
    }

    /// [`State::allow_near`]'s pairs, in the same order, found by name (see [`BY_NAME_COLUMNS`]).
    ///
    /// Only a point of a fragment already named as the row's marker costs less than its distance (its distance
    /// times the bonus); every other costs its distance or more, and is allowed only under the gate `g`. So the
    /// run along the axis is cut at `g` for the others, and the row's own columns (found from the list of each
    /// name's columns) are tried apart, wherever they lie: a column of the row's name beyond the wider run is
    /// beyond `lim` by far more than rounding and is refused by the test it is given either way. The pairs are
    /// then put in column order, as before.
    #[inline(never)]
    fn allow_near_by_name(&mut self, sorted: &SortedColumns, bonus: f64) {
        debug_assert_eq!(self.col_name.len(), self.cols.len());
        debug_assert_eq!(self.sorted_name.len(), sorted.order.len());
        // Taken out while the rows are scanned, so that the scan may read the rest of the state.
        let mut allowed = std::mem::take(&mut self.allowed);
        let (sorted_name, own_first, own_next) = (
            std::mem::take(&mut self.sorted_name),
            std::mem::take(&mut self.own_first),
            std::mem::take(&mut self.own_next),
        );
        let n = sorted.order.len();
        let (order, point, names) = (&sorted.order[..n], &sorted.point[..n], &sorted_name[..n]);
        let (points, cols, fragment_bonus) = (
            &self.obs.points[..],
            &self.cols[..],
            self.opts.fragment_bonus,
        );
        // [`State::allow`] with the cost from the column's name as [`State::fragment_cost`] works it out
        // (`own`: the row's name, else `name`, `NO_FRAGMENT` for none): the same tests on the same numbers,
        // without looking the fragment and its name up again.
        let allow = |allowed: &mut Vec<(usize, usize, f64)>,
                     (a, b): (usize, usize),
                     d2: f64,
                     (lim, lim2, g): (f64, f64, f64),
                     own: bool,
                     name: u32| {
            if d2 > lim2 {
                return;
            }
            let d = d2.sqrt();
            if d < lim {
                let c = if own {
                    d * fragment_bonus
                } else if name == NO_FRAGMENT {
                    d
                } else {
                    d + 0.5 * g
                };
                if c.is_finite() && c < g {
                    allowed.push((a, b, c));
                }
            }
        };
        for (a, ((&i, p), &g)) in self
            .rows
            .iter()
            .zip(&self.preds)
            .zip(&self.gate)
            .enumerate()
        {
            let (lim, lim2) = gate_limits(g, bonus);
            // Only the columns whose coordinate along the axis is within `g` of the prediction's can pass, but
            // for the row's own: the squared distance is at least that coordinate's difference squared, rounding
            // included.
            let reach = axis_reach(g);
            let at = p[sorted.axis];
            let first = allowed.len();
            let s = sorted.first_within(at, reach);
            for s in s..n {
                let ((v, b), q) = (order[s], &point[s]);
                // `v` is the column's coordinate along the axis, so this is the distance's own difference there
                // and the end of the run is exact.
                if v - at > reach {
                    break;
                }
                // The name of column b (`col_name[b]`), read by its position.
                let name = names[s];
                if name == i as u32 {
                    continue;
                }
                // `(dx² + dy²) + dz²` in that order, as in `allow_all`.
                let (dx, dy, dz) = (q.x - p.x, q.y - p.y, q.z - p.z);
                let d2 = (dx * dx + dy * dy) + dz * dz;
                allow(
                    &mut allowed,
                    (a, b as usize),
                    d2,
                    (lim, lim2, g),
                    false,
                    name,
                );
            }
            let mut b = own_first.get(i).copied().unwrap_or(NO_COLUMN);
            while b != NO_COLUMN {
                let q = &points[cols[b as usize]];
                let (dx, dy, dz) = (q.x - p.x, q.y - p.y, q.z - p.z);
                let d2 = (dx * dx + dy * dy) + dz * dz;
                allow(
                    &mut allowed,
                    (a, b as usize),
                    d2,
                    (lim, lim2, g),
                    true,
                    i as u32,
                );
                b = own_next[b as usize];
            }
            // The row's pairs by column, as a scan of all columns in turn lists them.
            if allowed.len() > first + 1 {
                allowed[first..].sort_unstable_by_key(|e| e.1);
            }
        }
        self.allowed = allowed;
        (self.sorted_name, self.own_first, self.own_next) = (sorted_name, own_first, own_next);
    }

    /// Where marker `i` should be in frame `f` given its group mates already assigned there, and the gate.
    fn segment_prediction(&mut self, f: usize, i: usize) -> Option<(Point3<f64>, f64)> {
        let n = self.n;
        let model = self.model;
        let group = &model.groups[i];
        let (src, dst) = (&mut self.src, &mut self.dst);
        src.clear();
        dst.clear();
        if let Some(s) = self.last_seen[i] {
            for &k in group {
                if let (Some(a), Some(b)) = (self.pos[s * n + k], self.pos[f * n + k]) {
                    src.push(a);
                    dst.push(b);
                }
            }
            let p_then = self.pos[s * n + i]?;
            if !self.may_reach(&p_then, self.opts.segment_gate_mm) {
                return None;
            }
            let (src, dst) = (&self.src, &self.dst);
            if let Some(t) = kabsch(src, dst) {
                return Some((t * p_then, self.opts.segment_gate_mm));
            }
            if !src.is_empty() {
                let shift = dst
                    .iter()
                    .zip(src.iter())
                    .fold(nalgebra::Vector3::zeros(), |a, (d, s)| a + (d - s))
                    / src.len() as f64;
                return Some((p_then + shift, self.opts.segment_gate_mm));
            }
            return None;
        }
        for &k in group {
            if let Some(b) = self.pos[f * n + k] {
                src.push(model.reference[k]);
                dst.push(b);
            }
        }
        if !self.may_reach(&model.reference[i], self.opts.template_gate_mm) {
            return None;
        }
        let t = kabsch(&self.src, &self.dst)?;
        Some((t * model.reference[i], self.opts.template_gate_mm))
    }

    /// Whether a point of `cols` may be paired with where [`State::segment_prediction`] puts `x` from the pairs
    /// `src` → `dst` under gate `g`, told before the fit is made: a pair is allowed only nearer than the gate's
    /// limit (see [`State::allow`]), and the prediction (the rigid fit's image of `x`, or `x` moved by the mean
    /// shift when the fit is degenerate) lies as far from the centroid of `dst` as `x` lies from the centroid of
    /// `src` (the fit takes the one centroid onto the other and keeps distances), so a point whose distance from
    /// that centroid differs from this by more than the limit is beyond it. The margin is far above the rounding
    /// of these distances and of the fit (parts in 10¹³ of the coordinates); a NaN says maybe. A marker missing
    /// for many frames was fitted at every one of them, with no free point anywhere near.
    fn may_reach(&self, x: &Point3<f64>, g: f64) -> bool {
        let k = self.src.len();
        if k == 0 {
            return true;
        }
        let centroid = |v: &[Point3<f64>]| {
            v.iter()
                .fold(nalgebra::Vector3::zeros(), |a, p| a + p.coords)
                / k as f64
        };
        let (from, to) = (centroid(&self.src), centroid(&self.dst));
        let r = (x.coords - from).norm();
        let (lim, _) = gate_limits(g, self.opts.fragment_bonus.max(1e-3));
        let reach = lim + 1e-6 * (1.0 + x.coords.norm() + from.norm() + to.norm());
        let points = &self.obs.points;
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        self.cols
            .iter()
            .any(|&c| !(((points[c].coords - to).norm() - r).abs() > reach))
    }
}

/// A frame's columns sorted by their coordinate along one axis, for a row to find the run of those whose
/// coordinate is near its own without trying the others.
struct SortedColumns {
    axis: usize,
    /// (coordinate, column) by ascending coordinate, the column an index into [`State::cols`]. A column whose
    /// coordinate is NaN is left out: its distance to anything is NaN, which no limit admits.
    order: Vec<(f64, u32)>,
    /// Where a run starts, roughly, found in one step instead of a bisection: the coordinates' span cut into as
    /// many equal buckets as there are columns, the bucket of `v` being `(v - base) * scale` rounded down (the
    /// last taking the top), and `start[t]` the first position in bucket `t` or after it. A hint only:
    /// [`SortedColumns::first_within`] is exact whatever it says.
    base: f64,
    scale: f64,
    start: Vec<u32>,
    /// Each position's point, in sorted order so that a row's run reads one short stretch.
    point: Vec<Point3<f64>>,
}

impl SortedColumns {
    /// Sorts the columns, given by their points (in column order), by their coordinate along `axis`; `span` is
    /// the least and the greatest of those coordinates that are not NaN.
    fn new(
        axis: usize,
        points: impl ExactSizeIterator<Item = Point3<f64>>,
        span: (f64, f64),
    ) -> Self {
        let buckets = points.len().max(1);
        let (base, top) = span;
        let width = (top - base) / buckets as f64;
        // An empty span (or an infinite one) puts every column in the first bucket: still exact, only slower.
        let scale = if width.is_finite() && width > 0.0 {
            1.0 / width
        } else {
            0.0
        };
        // The columns are sorted by distributing them into the buckets, which hold about one each, and sorting
        // what each bucket holds: the bucket never decreases as the coordinate grows (each step of it rounds
        // monotonically), so that is the order of the coordinates. A sort of the whole was most of the cost.
        let bucket = |v: f64| (((v - base) * scale) as usize).min(buckets - 1);
        let mut start = vec![0u32; buckets + 1];
        // Room for every column, written in place and cut to those kept (a NaN coordinate is left out).
        let mut by_column: Vec<(Point3<f64>, u32, u32)> =
            vec![(Point3::origin(), 0, 0); points.len()];
        let mut kept = 0;
        for (b, q) in points.enumerate() {
            if !q[axis].is_nan() {
                let t = bucket(q[axis]);
                start[t + 1] += 1;
                by_column[kept] = (q, b as u32, t as u32);
                kept += 1;
            }
        }
        by_column.truncate(kept);
        for t in 0..buckets {
            start[t + 1] += start[t];
        }
        let n = by_column.len();
        let mut order = vec![(0.0, 0); n];
        let mut point = vec![Point3::origin(); n];
        for &(q, b, t) in &by_column {
            let s = start[t as usize] as usize;
            (order[s], point[s]) = ((q[axis], b), q);
            start[t as usize] += 1;
        }
        // Each bucket's entry now holds the next one's start: moved back one place.
        start.copy_within(0..buckets, 1);
        start[0] = 0;
        // An insertion sort of the whole moves each column only within its bucket.
        for s in 1..n {
            let x = (order[s], point[s]);
            let mut t = s;
            while t > 0 && order[t - 1].0 > x.0.0 {
                (order[t], point[t]) = (order[t - 1], point[t - 1]);
                t -= 1;
            }
            (order[t], point[t]) = x;
        }
        SortedColumns {
            axis,
            order,
            base,
            scale,
            start,
            point,
        }
    }

    /// The first position whose rounded difference `coordinate - at` is not under `-reach`: the start of the run
    /// whose differences lie within `-reach..=reach`. The difference never decreases as the coordinate grows, so the
    /// positions before it are exactly those under `-reach`. With `at` or `reach` NaN, 0.
    // Inlined always: kept out of line, its call was a tenth of a scan that now tries two or three columns a row.
    #[inline(always)]
    fn first_within(&self, at: f64, reach: f64) -> usize {
        let below = |s: usize| self.order[s].0 - at < -reach;
        // The hint: the bucket of `at - reach` (a saturating conversion, 0 for NaN; a signed one is the cheaper).
        let t = (((at - reach - self.base) * self.scale) as i64)
            .clamp(0, self.start.len() as i64 - 1) as usize;
        let mut s = self.start[t] as usize;
        if s > 0 && !below(s - 1) {
            // The hint is past the start (only by rounding at a bucket's edge): bisect what lies before it.
            return self.order[..s].partition_point(|x| x.0 - at < -reach);
        }
        while s < self.order.len() && below(s) {
            s += 1;
        }
        s
    }
}

/// Names whole fragments by majority vote over the frames where tracking named their points.
///
/// `prior[g]` is a label the input already gave fragment `g` (a partly labelled file), counted as
/// `prior_weight` times the fragment's length in votes. Fragments are settled strongest first; a fragment whose
/// best name is already used in an overlapping frame by a stronger fragment takes its next best, or none. Returns
/// each fragment's name.
pub fn vote(
    obs: &Observations,
    labels: &[Option<u32>],
    markers: usize,
    prior: &[Option<u32>],
    prior_weight: f64,
) -> Vec<Option<u32>> {
    let nf = obs.fragments();
    // Votes per fragment: a small sorted list of (marker, count).
    let mut votes: Vec<Vec<(u32, f64)>> = vec![Vec::new(); nf];
    let mut span: Vec<(usize, usize, usize)> = vec![(usize::MAX, 0, 0); nf]; // first frame, last frame, length
    for f in 0..obs.frames {
        for k in obs.frame(f) {
            let g = obs.fragment[k];
            if g == NO_FRAGMENT {
                continue;
            }
            let s = &mut span[g as usize];
            s.0 = s.0.min(f);
            s.1 = s.1.max(f);
            s.2 += 1;
            if let Some(l) = labels[k] {
                let v = &mut votes[g as usize];
                match v.iter_mut().find(|(m, _)| *m == l) {
                    Some(e) => e.1 += 1.0,
                    None => v.push((l, 1.0)),
                }
            }
        }
    }
    for (g, p) in prior.iter().enumerate().take(nf) {
        if let Some(l) = p {
            let w = prior_weight * span[g].2 as f64;
            let v = &mut votes[g];
            match v.iter_mut().find(|(m, _)| m == l) {
                Some(e) => e.1 += w,
                None => v.push((*l, w)),
            }
        }
    }
    for v in &mut votes {
        v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    }
    let mut order: Vec<usize> = (0..nf).filter(|&g| !votes[g].is_empty()).collect();
    order.sort_by(|&a, &b| votes[b][0].1.total_cmp(&votes[a][0].1).then(a.cmp(&b)));
    // Frames already taken by each marker.
    let mut taken: Vec<Vec<(usize, usize)>> = vec![Vec::new(); markers];
    let mut out = vec![None; nf];
    for g in order {
        let (a, b, len) = span[g];
        for &(l, count) in &votes[g] {
            // A name needs the support of a fair share of the fragment's frames, else it is a passing ghost.
            if count < 0.25 * len as f64 {
                break;
            }
            let t = &mut taken[l as usize];
            if t.iter().all(|&(s, e)| b < s || a > e) {
                t.push((a, b));
                out[g] = Some(l);
                break;
            }
        }
    }
    out
}

/// How near (millimetres, in the body's frame) to where a standing template puts a marker the labelling hardly
/// holds a fragment must be to take its name in [`refine_fragments`]: the distance [`crate::pose_free`] takes
/// the template's pose to hold within.
const RARE_NAME_REACH_MM: f64 = 150.0;

/// Template neighbours of a marker tried as swap partners by [`refine_fragments`].
const SWAP_PARTNERS: usize = 10;

/// Checks whole fragments against the template's pair distances after the vote, and repairs what tracking got
/// wrong for good: two overlapping fragments whose names fit much better swapped are swapped, and a fragment left
/// without a name takes the one free name whose pair distances it clearly fits best.
///
/// The cost of fragment `g` as marker `i` is the mean, over a sample of its frames and over `i`'s template
/// neighbours (under 450 mm) named in those frames, of |distance − template mean| / tolerance. This uses what a
/// single frame cannot: a whole fragment's worth of evidence. Returns how many fragments changed.
pub fn refine_fragments(model: &BodyModel, obs: &Observations, names: &mut [Option<u32>]) -> usize {
    refine_fragments_in(model, obs, &obs.by_fragment(names.len()), names)
}

/// A neighbour a fragment's cost in [`refine_fragments_in`] reads: its marker, the template's mean distance and
/// tolerance, and (for a cost made two ways at once) which of the two sums take its terms.
trait CostRead: Copy {
    fn read(self) -> (usize, f64, f64, bool, bool);
}

impl CostRead for (usize, f64, f64) {
    #[inline(always)]
    fn read(self) -> (usize, f64, f64, bool, bool) {
        (self.0, self.1, self.2, true, true)
    }
}

impl CostRead for (usize, f64, f64, bool, bool) {
    #[inline(always)]
    fn read(self) -> (usize, f64, f64, bool, bool) {
        self
    }
}

/// The terms |distance − mean| / tolerance of fragment `g` (its observations `list`) against the neighbours
/// `reads` held by other fragments in each frame of `sample`, given to `add` one by one with the read's two flags,
/// frame by frame and each frame in `reads`' order. Out of line, with `add` inlined into it: written in the
/// closures of [`refine_fragments_in`], short of registers, the loop read the points' slice from the stack and
/// took the sums there and back at every term; here the slice stays in registers, and so does a single sum. The
/// same terms in the same order, so the callers' sums are the same.
#[inline(never)]
fn sample_terms<R: CostRead>(
    reads: &[R],
    points: &[Point3<f64>],
    list: &[(usize, usize)],
    (holder, held, n): (&[u32], &[usize], usize),
    g: usize,
    sample: &[usize],
    mut add: impl FnMut(f64, bool, bool),
) {
    for &f in sample {
        let Some(p) = observed_in(list, f).map(|k| points[k]) else {
            continue;
        };
        let (holder, held) = (&holder[f * n..(f + 1) * n], &held[f * n..(f + 1) * n]);
        for &r in reads {
            let (k, mean, tol, one, two) = r.read();
            let h = holder[k];
            if h == NO_FRAGMENT || h as usize == g {
                continue;
            }
            if let Some(&q) = points.get(held[k]) {
                add(((p - q).norm() - mean).abs() / tol, one, two);
            }
        }
    }
}

/// [`refine_fragments`], given the observations of each fragment (`obs.by_fragment(names.len())`): the passes after the
/// vote take the same lists, which `auto` makes once for all of them.
pub(crate) fn refine_fragments_in(
    model: &BodyModel,
    obs: &Observations,
    frag_obs: &[Vec<(usize, usize)>],
    names: &mut [Option<u32>],
) -> usize {
    let n = model.len();
    let nf = names.len();
    let frames = obs.frames;
    // Neighbours with their expected distance and tolerance.
    let near = model.neighbour_pairs();
    let point_of = |g: usize, f: usize| observed_in(&frag_obs[g], f).map(|k| obs.points[k]);
    // Which fragment holds each marker in each frame, and its observation there (`held`; a fragment is one
    // trajectory's piece, one point a frame): the cost below reads a neighbour's point in every sampled frame for
    // every template neighbour, and finding it with `point_of` in the holder's list each time was a third of
    // this pass.
    let mut holder = vec![NO_FRAGMENT; frames * n];
    let mut held = vec![usize::MAX; frames * n];
    for (g, list) in frag_obs.iter().enumerate() {
        if let Some(i) = names[g] {
            for &(f, k) in list {
                holder[f * n + i as usize] = g as u32;
                held[f * n + i as usize] = k;
            }
        }
    }
    // The neighbours a cost reads, `skip` left out once per call rather than tested in every frame (the same
    // neighbours in the same order, so the same sum), in a buffer kept from call to call.
    let mut reads: Vec<(usize, f64, f64)> = Vec::new();
    let mut cost = |holder: &[u32],
                    held: &[usize],
                    g: usize,
                    i: usize,
                    skip: &[usize],
                    sample: &[usize]|
     -> (f64, usize) {
        reads.clear();
        reads.extend(near[i].iter().filter(|x| !skip.contains(&x.0)));
        let (mut c, mut cnt) = (0.0, 0);
        sample_terms(
            &reads[..],
            &obs.points,
            &frag_obs[g],
            (holder, held, n),
            g,
            sample,
            |t, _, _| {
                c += t;
                cnt += 1;
            },
        );
        (c, cnt)
    };
    // The cost of fragment g as marker i over `sample` without the neighbours `skip` and, at once, without those
    // of `skip_too`: each term taken once for both sums, each sum the one `cost` makes (the same terms in the
    // same order).
    let mut reads_both: Vec<(usize, f64, f64, bool, bool)> = Vec::new();
    let mut cost_both = |holder: &[u32],
                         held: &[usize],
                         g: usize,
                         i: usize,
                         skip: &[usize],
                         skip_too: &[usize],
                         sample: &[usize]|
     -> ((f64, usize), (f64, usize)) {
        reads_both.clear();
        reads_both.extend(near[i].iter().filter_map(|&(k, mean, tol)| {
            let (one, two) = (!skip.contains(&k), !skip_too.contains(&k));
            (one || two).then_some((k, mean, tol, one, two))
        }));
        let ((mut c1, mut n1), (mut c2, mut n2)) = ((0.0, 0), (0.0, 0));
        sample_terms(
            &reads_both[..],
            &obs.points,
            &frag_obs[g],
            (holder, held, n),
            g,
            sample,
            |t, one, two| {
                if one {
                    c1 += t;
                    n1 += 1;
                }
                if two {
                    c2 += t;
                    n2 += 1;
                }
            },
        );
        ((c1, n1), (c2, n2))
    };
    // The names a fragment's permutation test is about (see below): its own, then its template neighbours held
    // in the middle frame of its sample, six at most.
    // Made at its full size at once and only as far as it is kept (the filter reads and changes nothing): grown
    // from one entry and cut afterwards, it reallocated at most calls.
    let labels_at = |holder: &[u32], i: usize, mid: usize| -> Vec<usize> {
        let mut labels: Vec<usize> = Vec::with_capacity(6);
        labels.push(i);
        labels.extend(
            near[i]
                .iter()
                .map(|x| x.0)
                .filter(|&j| holder[mid * n + j] != NO_FRAGMENT)
                .take(5),
        );
        labels
    };
    // A fragment's list is in frame order, so its frames in `from..=to` are one run of it, found by bisection
    // rather than copied out by a filter before the sample is taken.
    let sample_of = |list: &[(usize, usize)], from: usize, to: usize| -> Vec<usize> {
        let lo = list.partition_point(|x| x.0 < from);
        let hi = lo + list[lo..].partition_point(|x| x.0 <= to);
        let step = ((hi - lo) / 30).max(1);
        list[lo..hi].iter().step_by(step).map(|x| x.0).collect()
    };
    // Swap partners: the nearest template neighbours (tracking confuses markers that are close; a large marker
    // set has dozens of neighbours within reach, and trying them all made this pass the labeller's slowest).
    let closest = BodyModel::closest_neighbours(&near, SWAP_PARTNERS);
    let mut changed = 0;
    // Writes of `holder` so far: each fragment's cost for the permutations below is taken with its cost for the
    // swaps, from the same terms, and is still the one they would take while no write came in between (the cost
    // and the names it is about read nothing else that changes).
    let mut writes = 0usize;
    let mut for_permutation: Vec<Option<(usize, (f64, usize))>> = vec![None; nf];
    // Swaps between overlapping fragments named as template neighbours.
    for a in 0..nf {
        let Some(i) = names[a].map(|x| x as usize) else {
            continue;
        };
        let (Some(&(a0, _)), Some(&(a1, _))) = (frag_obs[a].first(), frag_obs[a].last()) else {
            continue;
        };
        let sample = sample_of(&frag_obs[a], a0, a1);
        // Only a fragment that fits its name poorly is worth a swap test.
        let (c, cnt) = match sample.get(sample.len() / 2) {
            Some(&mid) => {
                let labels = labels_at(&holder, i, mid);
                let (own, permuted) = cost_both(&holder, &held, a, i, &[i], &labels, &sample);
                for_permutation[a] = Some((writes, permuted));
                own
            }
            None => cost(&holder, &held, a, i, &[i], &sample),
        };
        if cnt < 5 || c / (cnt as f64) < 1.0 {
            continue;
        }
        for &j in &closest[i] {
            // The fragment holding j in the middle of a's sample.
            let Some(&mid) = sample.get(sample.len() / 2) else {
                continue;
            };
            let b = holder[mid * n + j];
            if b == NO_FRAGMENT || b as usize == a {
                continue;
            }
            let b = b as usize;
            let (Some(&(b0, _)), Some(&(b1, _))) = (frag_obs[b].first(), frag_obs[b].last()) else {
                continue;
            };
            let (o0, o1) = (a0.max(b0), a1.min(b1));
            if o0 > o1 {
                continue;
            }
            let overlap = sample_of(&frag_obs[a], o0, o1);
            let skip = [i, j];
            // The swapped costs only when the present ones leave room for a gain.
            let (c_ai, n_ai) = cost(&holder, &held, a, i, &skip, &overlap);
            let (c_bj, n_bj) = cost(&holder, &held, b, j, &skip, &overlap);
            if n_ai.min(n_bj) < 5 {
                continue;
            }
            let now = c_ai / n_ai as f64 + c_bj / n_bj as f64;
            if now < 1.0 {
                continue;
            }
            let (c_aj, n_aj) = cost(&holder, &held, a, j, &skip, &overlap);
            let (c_bi, n_bi) = cost(&holder, &held, b, i, &skip, &overlap);
            if n_aj.min(n_bi) < 5 {
                continue;
            }
            let swapped = c_aj / n_aj as f64 + c_bi / n_bi as f64;
            if swapped >= 0.5 * now {
                continue;
            }
            // The swap must not give a name twice anywhere.
            let free_a = frag_obs[a].iter().all(|&(f, _)| {
                let h = holder[f * n + j];
                h == NO_FRAGMENT || h as usize == b
            });
            let free_b = frag_obs[b].iter().all(|&(f, _)| {
                let h = holder[f * n + i];
                h == NO_FRAGMENT || h as usize == a
            });
            if !(free_a && free_b) {
                continue;
            }
            for &(f, _) in &frag_obs[a] {
                holder[f * n + i] = NO_FRAGMENT;
            }
            for &(f, _) in &frag_obs[b] {
                holder[f * n + j] = NO_FRAGMENT;
            }
            for &(f, o) in &frag_obs[a] {
                holder[f * n + j] = a as u32;
                held[f * n + j] = o;
            }
            for &(f, o) in &frag_obs[b] {
                holder[f * n + i] = b as u32;
                held[f * n + i] = o;
            }
            names[a] = Some(j as u32);
            names[b] = Some(i as u32);
            changed += 2;
            writes += 1;
            break;
        }
    }
    // Permutations (a cycle of three names shifted along a limb, which no single swap undoes): the fragments
    // holding a poorly fitting fragment's template neighbours in its middle frame are re-assigned among their own
    // names optimally, judged by the neighbours outside that group.
    for a in 0..nf {
        let Some(i) = names[a].map(|x| x as usize) else {
            continue;
        };
        let (Some(&(a0, _)), Some(&(a1, _))) = (frag_obs[a].first(), frag_obs[a].last()) else {
            continue;
        };
        let sample = sample_of(&frag_obs[a], a0, a1);
        let Some(&mid) = sample.get(sample.len() / 2) else {
            continue;
        };
        let labels = labels_at(&holder, i, mid);
        let frags: Vec<usize> = labels
            .iter()
            .map(|&j| holder[mid * n + j] as usize)
            .collect();
        if frags.len() < 3 || frags[0] != a {
            continue;
        }
        let (c, cnt) = match for_permutation[a] {
            Some((at, kept)) if at == writes => kept,
            _ => cost(&holder, &held, a, i, &labels, &sample),
        };
        if cnt < 5 || c / (cnt as f64) < 1.0 {
            continue;
        }
        // Frames where all of them are present.
        let common: Vec<usize> = sample
            .iter()
            .copied()
            .filter(|&f| frags.iter().all(|&g| point_of(g, f).is_some()))
            .collect();
        if common.len() < 5 {
            continue;
        }
        let k = labels.len();
        let mut m = vec![f64::INFINITY; k * k];
        for (x, &g) in frags.iter().enumerate() {
            for (y, &j) in labels.iter().enumerate() {
                let (c, cnt) = cost(&holder, &held, g, j, &labels, &common);
                if cnt > 0 {
                    m[x * k + y] = c / cnt as f64;
                }
            }
        }
        let now: f64 = (0..k).map(|x| m[x * k + x]).sum();
        let got = crate::assignment::assign_gated(k, k, &m, &vec![1e6; k]);
        if got.iter().any(Option::is_none) {
            continue;
        }
        let new: f64 = got
            .iter()
            .enumerate()
            .map(|(x, y)| m[x * k + y.unwrap_or(x)])
            .sum();
        if new.is_nan() || new >= 0.5 * now || got.iter().enumerate().all(|(x, y)| *y == Some(x)) {
            continue;
        }
        // Each fragment's new name must be free over its whole life (or held by one of the group).
        let ok = frags.iter().enumerate().all(|(x, &g)| {
            let j = labels[got[x].unwrap_or(x)];
            frag_obs[g].iter().all(|&(f, _)| {
                let h = holder[f * n + j];
                h == NO_FRAGMENT || frags.contains(&(h as usize))
            })
        });
        if !ok {
            continue;
        }
        for (x, &g) in frags.iter().enumerate() {
            for &(f, _) in &frag_obs[g] {
                if holder[f * n + labels[x]] == g as u32 {
                    holder[f * n + labels[x]] = NO_FRAGMENT;
                }
            }
        }
        for (x, &g) in frags.iter().enumerate() {
            let j = labels[got[x].unwrap_or(x)];
            for &(f, o) in &frag_obs[g] {
                holder[f * n + j] = g as u32;
                held[f * n + j] = o;
            }
            names[g] = Some(j as u32);
        }
        changed += k;
        writes += 1;
    }
    // Names for long fragments left without one.
    //
    // A standing template knows one pose. A marker the labelling so far holds in under a quarter of the frames
    // is likely one the trial holds in another (a T-pose static's arms, hanging in the walk), and that pose's
    // distances across its joints say nothing of the trial: by them, subject01's right acromion fitted the left
    // bicep as the T-pose holds it out. Such a name is given here only to a fragment near where the template puts
    // it in the body's frame ([`crate::pose_free::place_in_template`]), where its pose holds; farther, it is left
    // to [`crate::pose_free`], which names by the distances the trial shows rigid.
    let rare: Vec<bool> = if model.dynamic {
        vec![false; n]
    } else {
        (0..n)
            .map(|i| {
                let held = (0..frames)
                    .filter(|&f| holder[f * n + i] != NO_FRAGMENT)
                    .count();
                4 * held < frames
            })
            .collect()
    };
    let mut body = vec![None; if rare.contains(&true) { frames } else { 0 }];
    let mut scratch = (Vec::new(), Vec::new());
    for g in 0..nf {
        if names[g].is_some() || frag_obs[g].len() < 10 {
            continue;
        }
        let placed = if rare.contains(&true) {
            crate::pose_free::place_in_template(
                model,
                obs,
                &frag_obs[g],
                |f, j| (holder[f * n + j] != NO_FRAGMENT).then(|| held[f * n + j]),
                &mut body,
                &mut scratch,
            )
        } else {
            None
        };
        let far =
            |i: usize| placed.is_none_or(|p| (p - model.reference[i]).norm() >= RARE_NAME_REACH_MM);
        let list = &frag_obs[g];
        let sample = sample_of(list, list[0].0, list[list.len() - 1].0);
        let mut scored: Vec<(f64, usize)> = Vec::new();
        for i in 0..n {
            if (rare[i] && far(i)) || !sample.iter().all(|&f| holder[f * n + i] == NO_FRAGMENT) {
                continue;
            }
            let (c, cnt) = cost(&holder, &held, g, i, &[], &sample);
            if cnt >= 2 * sample.len().min(5) {
                scored.push((c / cnt as f64, i));
            }
        }
        scored.sort_by(|a, b| a.0.total_cmp(&b.0));
        let Some(&(best, i)) = scored.first() else {
            continue;
        };
        let second = scored.get(1).map_or(f64::INFINITY, |s| s.0);
        if best < 0.8
            && second > 2.0 * best
            && list.iter().all(|&(f, _)| holder[f * n + i] == NO_FRAGMENT)
        {
            for &(f, o) in list {
                holder[f * n + i] = g as u32;
                held[f * n + i] = o;
            }
            names[g] = Some(i as u32);
            changed += 1;
        }
    }
    changed
}

/// The observation in frame `f` of a fragment whose (frame, observation) list is `list`, in frame order. Read for
/// every sampled frame of every cost in [`refine_fragments`]: the common case is inlined there, the search kept
/// out of line.
#[inline(always)]
fn observed_in(list: &[(usize, usize)], f: usize) -> Option<usize> {
    // A fragment cut from a trajectory has one point in each frame of its span: the point is at its offset.
    let first = list.first()?.0;
    if let Some(&(at, k)) = f.checked_sub(first).and_then(|d| list.get(d))
        && at == f
    {
        return Some(k);
    }
    observed_in_gapped(list, f)
}

/// [`observed_in`] for a fragment with frames missing in its span (or a frame outside it).
#[inline(never)]
fn observed_in_gapped(list: &[(usize, usize)], f: usize) -> Option<usize> {
    list.binary_search_by_key(&f, |x| x.0)
        .ok()
        .map(|x| list[x].1)
}

/// How many of marker `i`'s rigid pairs can be checked on observation `k` as `i` (their other marker held in the
/// frame: `row` is the frame's holder per marker, `usize::MAX` for none), and how many of those are farther from
/// the pair's mean distance than `limit` of the pair allows.
#[inline]
pub(crate) fn pair_checks(
    model: &BodyModel,
    obs: &Observations,
    row: &[usize],
    i: usize,
    k: usize,
    limit: impl Fn(&crate::boot::RigidPair) -> f64,
) -> (usize, usize) {
    let (mut checks, mut fails) = (0, 0);
    for &e in &model.pairs_of[i] {
        let pair = &model.pairs[e];
        let other = if pair.a == i { pair.b } else { pair.a };
        let h = row[other];
        if h != usize::MAX {
            checks += 1;
            let d = (obs.points[h] - obs.points[k]).norm();
            fails += usize::from((d - pair.mean_mm).abs() > limit(pair));
        }
    }
    (checks, fails)
}

/// Most rounds of [`name_leftovers`]; it stops earlier when a round names nothing. A round carries a name along a
/// chain of fragments at most one gap it can bridge further (up to `bridge_gap` frames from where the name is
/// held), and a marker nearly alone in view for long (the subject standing at the end of the walkway, 9 of 22
/// markers seen, 4 of them under soma: Codamotion's gait wands) is a chain of dozens over 800 frames.
/// 4 rounds named 86.4–87.6% of that trial (soma + yaw seeds 1–3), 64 name 87.2–89.8%; on the sample sweep 13
/// runs went up and none down, on `self_runs.sh 1-10` 18 up and 3 down by at most 0.04. After the first round
/// only fragments near a newly named one are scored again, so the rounds past the chains' ends cost little.
const LEFTOVER_ROUNDS: usize = 64;

/// Options of [`name_leftovers`].
#[derive(Debug, Clone, PartialEq)]
pub struct LeftoverOptions {
    /// Shortest fragment considered, frames.
    pub min_frames: usize,
    /// Largest median distance (millimetres) between a fragment and a name's rigid prediction (doubled for a
    /// prediction across joints).
    pub gate_mm: f64,
    /// The best name's median distance must be under this share of the next best's.
    pub margin: f64,
    /// Frames a name may be missing between the fragment that held it and an unnamed fragment that continues it.
    pub max_gap: usize,
    /// Longest gap (frames) bridged with both sides' velocities known, and its gate: `bridge_gate_mm` plus
    /// `bridge_per_mm` per millimetre travelled across the gap.
    pub bridge_gap: usize,
    pub bridge_gate_mm: f64,
    pub bridge_per_mm: f64,
}

impl Default for LeftoverOptions {
    fn default() -> Self {
        LeftoverOptions {
            min_frames: 1,
            gate_mm: 20.0,
            margin: 0.5,
            max_gap: 6,
            bridge_gap: 40,
            bridge_gate_mm: 15.0,
            bridge_per_mm: 0.1,
        }
    }
}

/// Names fragments that tracking left without a name (a marker re-appearing after an occlusion next to markers
/// that are held, where the frame-by-frame gates were too tight or the tracker looked elsewhere; or a marker
/// nearly alone in view at the edge of the volume, where tracking holds too little and re-boots are refused).
///
/// A fragment may continue a name held just before it starts (or just after it ends): within `max_gap` frames by
/// the name's own velocity; within `bridge_gap` frames when both sides' velocities are known, by their mean, which
/// is exact for constant acceleration. A chain of such fragments is named a gap further each round, up to
/// [`LEFTOVER_ROUNDS`] rounds.
///
/// For each unnamed fragment and each name free over the fragment's whole life, the name's position is predicted
/// in a sample of the fragment's frames by the rigid fit of its group mates' template positions onto the points
/// holding them in that frame. A fragment takes the name whose predictions it follows within `gate_mm` (median),
/// when no other free name comes close; candidates are settled best first, so two fragments never share a name in
/// a frame. Returns how many fragments got a name.
pub fn name_leftovers(
    model: &BodyModel,
    obs: &Observations,
    names: &mut [Option<u32>],
    opts: &LeftoverOptions,
) -> usize {
    name_leftovers_in(model, obs, &obs.by_fragment(names.len()), names, opts)
}

/// [`name_leftovers`], given the observations of each fragment (`obs.by_fragment(names.len())`): the passes after the
/// vote take the same lists, which `auto` makes once for all of them.
pub(crate) fn name_leftovers_in(
    model: &BodyModel,
    obs: &Observations,
    frag_obs: &[Vec<(usize, usize)>],
    names: &mut [Option<u32>],
    opts: &LeftoverOptions,
) -> usize {
    let n = model.len();
    let nf = names.len();
    let frames = obs.frames;
    if n == 0 || nf == 0 {
        return 0;
    }
    // The observation holding each marker in each frame.
    let mut holder = obs.holders(n, frag_obs, names);
    // Each marker's nearest template neighbours, for a group of which too few are held (a whole foot lost).
    let near: Vec<Vec<usize>> = (0..n)
        .map(|i| {
            let mut o: Vec<(f64, usize)> = (0..n)
                .filter(|&j| j != i)
                .map(|j| ((model.reference[j] - model.reference[i]).norm(), j))
                .collect();
            // The ten nearest in order, ties by index as a stable sort by distance leaves them: ordered by
            // (distance, index), all are in that same order, and only the first ten need sorting.
            let by = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
            if o.len() > 10 {
                o.select_nth_unstable_by(10, by);
                o.truncate(10);
            }
            o.sort_unstable_by(by);
            o.into_iter().map(|x| x.1).collect()
        })
        .collect();
    // The predicted position and the gate it comes with: the rigid group's fit, else (across joints, looser) the
    // fit of the nearest held neighbours.
    // Its point pairs in two buffers kept from call to call (it is called for every sampled frame of every
    // candidate name).
    let (mut src, mut dst) = (Vec::new(), Vec::new());
    let mut predict = |holder: &[usize], f: usize, i: usize| -> Option<(Point3<f64>, f64)> {
        src.clear();
        dst.clear();
        for &k in &model.groups[i] {
            let h = holder[f * n + k];
            if h != usize::MAX {
                src.push(model.reference[k]);
                dst.push(obs.points[h]);
            }
        }
        if src.len() >= 3
            && let Some(t) = kabsch(&src, &dst)
        {
            return Some((t * model.reference[i], opts.gate_mm));
        }
        src.clear();
        dst.clear();
        for &k in &near[i] {
            let h = holder[f * n + k];
            if h != usize::MAX {
                src.push(model.reference[k]);
                dst.push(obs.points[h]);
                if src.len() == 5 {
                    break;
                }
            }
        }
        kabsch(&src, &dst).map(|t| (t * model.reference[i], 2.0 * opts.gate_mm))
    };
    let mut total = 0;
    // Rounds: names given in one make predictions possible in the next.
    const NOT_HELD: u32 = u32::MAX;
    let mut prev_held = vec![NOT_HELD; frames * n];
    // Each candidate name's distances over the sample, kept from one to the next.
    let mut d: Vec<f64> = Vec::new();
    let mut next_held = vec![NOT_HELD; frames * n];
    // The names given in the last round: only their columns of `prev_held` and `next_held` can have changed.
    let mut renamed: Vec<usize> = Vec::new();
    // A fragment's candidate name (and its score) reads `holder` only in the frames of its own span and, for
    // the continuity, up to the longest gap and one frame more beyond either end (the nearest held frame and
    // the one before it; a name held farther away adds nothing); a round only fills slots of `holder` in the
    // frames of the fragments it names. So a fragment none of whose reach meets the span of one named in the
    // last round has the candidate it had then: kept (`cand_of`, with the spans of the last round's names in
    // `named_spans`) rather than scored again for every free name, most of each round after the first.
    let reach = opts.max_gap.max(opts.bridge_gap) + 2;
    let mut cand_of: Vec<Option<(f64, usize)>> = vec![None; nf];
    let mut named_spans: Vec<(usize, usize)> = Vec::new();
    for round in 0..LEFTOVER_ROUNDS {
        // For each frame and name, the last frame up to it and the first from it where the name is held. In the
        // first round for every name: one running row carried frame to frame and copied out, so each frame is one
        // pass over whole rows (the index arithmetic and bounds checks of a per-entry walk cost more than the
        // comparisons). After that only for the names just given; the others' columns of `holder` are as they
        // were, and so are theirs.
        if round == 0 {
            let mut carried = vec![NOT_HELD; n];
            for (f, (row, hold)) in prev_held
                .chunks_exact_mut(n)
                .zip(holder.chunks_exact(n))
                .enumerate()
            {
                for (c, &h) in carried.iter_mut().zip(hold) {
                    if h != usize::MAX {
                        *c = f as u32;
                    }
                }
                row.copy_from_slice(&carried);
            }
            carried.fill(NOT_HELD);
            for (f, (row, hold)) in next_held
                .chunks_exact_mut(n)
                .zip(holder.chunks_exact(n))
                .enumerate()
                .rev()
            {
                for (c, &h) in carried.iter_mut().zip(hold) {
                    if h != usize::MAX {
                        *c = f as u32;
                    }
                }
                row.copy_from_slice(&carried);
            }
        } else {
            renamed.sort_unstable();
            renamed.dedup();
            for &i in &renamed {
                let mut c = NOT_HELD;
                for f in 0..frames {
                    if holder[f * n + i] != usize::MAX {
                        c = f as u32;
                    }
                    prev_held[f * n + i] = c;
                }
                c = NOT_HELD;
                for f in (0..frames).rev() {
                    if holder[f * n + i] != usize::MAX {
                        c = f as u32;
                    }
                    next_held[f * n + i] = c;
                }
            }
        }
        renamed.clear();
        let mut cands: Vec<(f64, usize, usize)> = Vec::new();
        for g in 0..nf {
            let list = &frag_obs[g];
            if names[g].is_some() || list.len() < opts.min_frames {
                continue;
            }
            if round > 0 {
                let (f0, f1) = (list[0].0, list[list.len() - 1].0);
                if named_spans
                    .iter()
                    .all(|&(a, b)| a > f1 + reach || b + reach < f0)
                {
                    if let Some((best, i)) = cand_of[g] {
                        cands.push((best, g, i));
                    }
                    continue;
                }
            }
            cand_of[g] = None;
            let step = (list.len() / 12).max(1);
            let sample: Vec<(usize, usize)> = list.iter().copied().step_by(step).collect();
            let (fm, km) = sample[sample.len() / 2];
            let mut scored: Vec<(f64, usize)> = Vec::new();
            let (f0, k0) = list[0];
            let (f1, k1) = list[list.len() - 1];
            // The fragment's next observation inwards from each edge, when it is in the adjacent frame.
            let in0 = list.get(1).filter(|x| x.0 == f0 + 1).map(|x| x.1);
            let in1 = (list.len() >= 2)
                .then(|| list[list.len() - 2])
                .filter(|x| x.0 + 1 == f1)
                .map(|x| x.1);
            for (i, &h) in holder[fm * n..(fm + 1) * n].iter().enumerate() {
                if h != usize::MAX {
                    continue;
                }
                // Continuity: the fragment starts where the name, held just before, was heading (or ends where the
                // name, held just after, comes from).
                let mut cont = f64::INFINITY;
                for (edge, k, inner, dir) in [(f0, k0, in0, -1isize), (f1, k1, in1, 1)] {
                    // The nearest frame beyond the edge where the name is held, as the frame-by-frame walk outwards
                    // would find it (a held frame at the trial's first or last frame has no velocity: skipped).
                    let f_a = if dir < 0 {
                        edge.checked_sub(1).map(|e| prev_held[e * n + i])
                    } else {
                        (edge + 1 < frames).then(|| next_held[(edge + 1) * n + i])
                    };
                    let Some(f_a) = f_a.filter(|&x| x != NOT_HELD).map(|x| x as usize) else {
                        continue;
                    };
                    let gap = f_a.abs_diff(edge);
                    let f_b = f_a as isize + dir;
                    if gap <= opts.max_gap.max(opts.bridge_gap) && f_b >= 0 && f_b < frames as isize
                    {
                        let (ha, hb) = (holder[f_a * n + i], holder[f_b as usize * n + i]);
                        let v = if hb == usize::MAX {
                            nalgebra::Vector3::zeros()
                        } else {
                            obs.points[ha] - obs.points[hb]
                        };
                        if gap <= opts.max_gap {
                            let q = obs.points[ha] + v * gap as f64;
                            let gate = (opts.gate_mm + 0.5 * v.norm()) * gap as f64;
                            cont = cont.min((obs.points[k] - q).norm() / gate);
                        }
                        // Both sides' velocities: the mean of the two carries the name across a longer gap (its
                        // error grows with the jerk, not with the acceleration), gated by the distance travelled.
                        if hb != usize::MAX
                            && let Some(w) = inner.map(|j| obs.points[j] - obs.points[k])
                        {
                            let q = obs.points[ha] + (v + w) * (gap as f64 / 2.0);
                            let gate = opts.bridge_gate_mm
                                + opts.bridge_per_mm * gap as f64 * (v.norm() + w.norm()) / 2.0;
                            cont = cont.min((obs.points[k] - q).norm() / gate);
                        }
                    }
                }
                if cont.is_finite() && !list.iter().all(|&(f, _)| holder[f * n + i] == usize::MAX) {
                    cont = f64::INFINITY;
                }
                // Cheap tests at the middle frame first: the rigid pairs of the name (twice their tolerance, so a
                // fit that would pass is never ruled out here), then the group's fit.
                let (checks, fails) =
                    pair_checks(model, obs, &holder[fm * n..(fm + 1) * n], i, km, |pair| {
                        2.0 * pair.tol_mm
                    });
                let rigid = if checks >= 2 && 2 * fails > checks {
                    None
                } else {
                    predict(&holder, fm, i)
                        .filter(|(q, gate)| (obs.points[km] - q).norm() <= 3.0 * gate)
                };
                if rigid.is_none() {
                    if cont.is_finite() {
                        scored.push((cont, i));
                    }
                    continue;
                }
                if !cont.is_finite() && !list.iter().all(|&(f, _)| holder[f * n + i] == usize::MAX)
                {
                    continue;
                }
                d.clear();
                d.extend(sample.iter().filter_map(|&(f, k)| {
                    predict(&holder, f, i).map(|(q, gate)| (obs.points[k] - q).norm() / gate)
                }));
                if 2 * d.len() < sample.len() {
                    if cont.is_finite() {
                        scored.push((cont, i));
                    }
                    continue;
                }
                d.sort_by(f64::total_cmp);
                scored.push((d[d.len() / 2].min(cont), i));
            }
            scored.sort_by(|a, b| a.0.total_cmp(&b.0));
            let Some(&(best, i)) = scored.first() else {
                continue;
            };
            let second = scored.get(1).map_or(f64::INFINITY, |s| s.0);
            if best < 1.0 && best < opts.margin * second {
                cand_of[g] = Some((best, i));
                cands.push((best, g, i));
            }
        }
        cands.sort_by(|a, b| a.0.total_cmp(&b.0));
        named_spans.clear();
        let mut got = 0;
        for (_, g, i) in cands {
            if !frag_obs[g]
                .iter()
                .all(|&(f, _)| holder[f * n + i] == usize::MAX)
            {
                continue;
            }
            for &(f, k) in &frag_obs[g] {
                holder[f * n + i] = k;
            }
            names[g] = Some(i as u32);
            renamed.push(i);
            named_spans.push((frag_obs[g][0].0, frag_obs[g][frag_obs[g].len() - 1].0));
            got += 1;
        }
        total += got;
        if got == 0 {
            break;
        }
    }
    total
}

/// How much a boot's names for one segment must improve the whole-trial fit to be taken. One segment is a small
/// part of the mean, so any clear improvement counts: the margin is only there against rounding.
const SEGMENT_MARGIN: f64 = 0.001;

/// Checks the fragment names against independent boots at frames spread over the whole trial, so that one wrong
/// first boot carried by tracking for the whole trial (two ankle markers swapped at the boot frame, say) is
/// repaired.
///
/// Each of `boots` frames (the fullest frame of each of `boots` equal stretches) is booted on its own; a stretch
/// holding a frame of `known` (accepted boots made already, by frame, against this model: the first boot's
/// attempts) takes the first of those instead of a boot of its own (eight of the tennis serve's nine). Where an
/// accepted boot names fragments differently, its names are tried on those whole fragments (an overlapping
/// fragment that held a taken name gets the name given up, when free, else none) and kept when the whole
/// labelling then fits the template's pair distances better: the mean of |distance − template mean| / tolerance
/// over neighbour pairs (under 450 mm) in a sample of frames drops by `margin` or more, without losing more than
/// 1% of the named observations; or, for a swap the pair distances barely tell apart (two markers of one wrist
/// bar), when the fit is no worse and most accepted boots (3 at least), wherever they saw it, ask for each renaming.
/// Boots in unusual poses make mistakes of their own; the whole-trial fit is what tells the two apart. A boot whose
/// names are not taken as a whole is tried segment by segment, where it renames two or more of a segment's markers:
/// names shifted round a forearm cluster at the first boot are put right by a boot that got the forearm right and
/// a leg wrong. Returns how many boots' (or segments') names were taken.
pub fn cross_check_boots(
    model: &BodyModel,
    obs: &Observations,
    names: &mut [Option<u32>],
    boots: usize,
    margin: f64,
    options: &BootOptions,
    known: &[(usize, Vec<Option<usize>>)],
) -> usize {
    let n = model.len();
    let nf = names.len();
    let frames = obs.frames;
    if n < 3 || nf == 0 || frames == 0 || boots == 0 {
        return 0;
    }
    let mut span = vec![(usize::MAX, 0usize); nf];
    let mut size = vec![0usize; nf];
    for f in 0..frames {
        for k in obs.frame(f) {
            let g = obs.fragment[k];
            if g != NO_FRAGMENT && (g as usize) < nf {
                let s = &mut span[g as usize];
                s.0 = s.0.min(f);
                s.1 = f;
                size[g as usize] += 1;
            }
        }
    }
    let overlaps = |a: usize, b: usize| span[a].0 <= span[b].1 && span[b].0 <= span[a].1;
    let near = model.neighbour_pairs();
    let sample: Vec<usize> = (0..frames).step_by((frames / 80).max(1)).collect();
    // Mean pair-distance error of a labelling over the sample (`named_in` counts its named observations). The
    // sum is one running sum over the sample's frames in order; a renaming changes the terms only of the frames
    // that hold a renamed fragment, so each labelling's terms are kept, frame by frame, with the sum before each
    // frame: a trial starts from the sum before its first changed frame, and adds the kept terms of every frame it
    // leaves unchanged, in the same order, so its sum is the full sum to the bit. A trial taken keeps its terms for
    // the next.
    //
    // Within a changed frame a renaming moves only a few markers to other points: the terms of a marker's row
    // (its checks against its neighbours) are the kept ones when neither it nor any of those neighbours is named
    // on another observation than before, the same distances of the same points. So each frame's rows are kept
    // too, where each starts among the frame's terms, with the observation each marker was named on.
    #[derive(Default)]
    struct Sums {
        /// The terms, frame after frame, where each sample frame's start, and the running sum before it.
        terms: Vec<f64>,
        start: Vec<usize>,
        before: Vec<f64>,
        total: f64,
        /// Per sample frame, n + 1 entries: where each marker's row starts among the frame's terms, then their
        /// count.
        rows: Vec<u32>,
        /// Per sample frame, n entries: the observation each marker is named on, `NO_OBS` for none.
        held: Vec<u32>,
    }
    /// No observation, in `Sums::held`.
    const NO_OBS: u32 = u32::MAX;
    /// The kept sums of one frame under the labelling renamed: its observation per marker, its rows and terms.
    struct KeptFrame<'a> {
        held: &'a [u32],
        rows: &'a [u32],
        terms: &'a [f64],
    }
    /// Adds frame `f`'s terms under `names` to `c`, one by one as the sum takes them, and to `sums` with the
    /// frame's rows and observations; a row that `was` (the frame under the labelling renamed) holds unchanged is
    /// copied from it. `reach[i]`, for at most 64 markers, flags marker i and its neighbours.
    #[allow(clippy::too_many_arguments)] // one frame's inputs, as the fit passes them
    fn frame_terms(
        obs: &Observations,
        near: &[Vec<(usize, f64, f64)>],
        reach: &[u64],
        f: usize,
        names: &[Option<u32>],
        was: Option<KeptFrame>,
        c: &mut f64,
        sums: &mut Sums,
    ) {
        let n = near.len();
        let from = sums.held.len();
        sums.held.resize(from + n, NO_OBS);
        let held = &mut sums.held[from..];
        for k in obs.frame(f) {
            let g = obs.fragment[k];
            if g != NO_FRAGMENT
                && let Some(Some(i)) = names.get(g as usize)
            {
                held[*i as usize] = k as u32;
            }
        }
        let held = &sums.held[from..];
        // The markers named on another observation than under the labelling renamed, as bits when they fit.
        let moved = was.as_ref().map_or(u64::MAX, |w| {
            if reach.is_empty() {
                return u64::MAX;
            }
            (0..n).fold(0u64, |m, i| m | (u64::from(held[i] != w.held[i]) << i))
        });
        let start = sums.terms.len();
        for (i, list) in near.iter().enumerate() {
            sums.rows.push((sums.terms.len() - start) as u32);
            if held[i] == NO_OBS {
                continue;
            }
            if let Some(w) = &was {
                let same = if reach.is_empty() {
                    held[i] == w.held[i] && list.iter().all(|&(k, _, _)| held[k] == w.held[k])
                } else {
                    reach[i] & moved == 0
                };
                if same {
                    let row = &w.terms[w.rows[i] as usize..w.rows[i + 1] as usize];
                    for &t in row {
                        *c += t;
                    }
                    sums.terms.extend_from_slice(row);
                    continue;
                }
            }
            let p = obs.points[held[i] as usize];
            for &(k, mean, tol) in list {
                if held[k] != NO_OBS {
                    let q = obs.points[held[k] as usize];
                    let t = ((p - q).norm() - mean).abs() / tol;
                    *c += t;
                    sums.terms.push(t);
                }
            }
        }
        sums.rows.push((sums.terms.len() - start) as u32);
    }
    let reach: Vec<u64> = if n <= 64 {
        near.iter()
            .enumerate()
            .map(|(i, list)| list.iter().fold(1u64 << i, |m, &(k, _, _)| m | (1u64 << k)))
            .collect()
    } else {
        Vec::new()
    };
    let checks: usize = near.iter().map(Vec::len).sum();
    let (mut kept, mut trial) = (Sums::default(), Sums::default());
    let mut renamed = vec![false; nf];
    let named_in = |names: &[Option<u32>]| -> usize {
        (0..nf)
            .filter(|&g| names[g].is_some())
            .map(|g| size[g])
            .sum()
    };
    // The fit of `trial_names` into `trial`: a renaming of `names`, whose sums are `kept`, or with `names` None,
    // afresh.
    let mut fit = |kept: &Sums,
                   trial: &mut Sums,
                   names: Option<&[Option<u32>]>,
                   trial_names: &[Option<u32>]|
     -> f64 {
        if let Some(names) = names {
            for (r, (a, b)) in renamed.iter_mut().zip(names.iter().zip(trial_names)) {
                *r = a != b;
            }
        }
        let changed = |renamed: &[bool], f: usize| {
            obs.frame(f).any(|k| {
                let g = obs.fragment[k];
                g != NO_FRAGMENT && (g as usize) < nf && renamed[g as usize]
            })
        };
        let first = match names {
            Some(_) => (0..sample.len())
                .find(|&x| changed(&renamed, sample[x]))
                .unwrap_or(sample.len()),
            None => 0,
        };
        trial.terms.clear();
        trial.start.clear();
        trial.before.clear();
        trial.rows.clear();
        trial.held.clear();
        // A renaming keeps about as many terms as the labelling it renames: room for those at once, rather than
        // a copy of the buffer at every doubling on the way there (the buffers take turns, so each grows).
        // The first fit, from nothing, has at most one term per check per sampled frame.
        trial.terms.reserve(if names.is_some() {
            kept.terms.len() + kept.terms.len() / 8
        } else {
            sample.len() * checks
        });
        trial.rows.reserve(sample.len() * (n + 1));
        trial.held.reserve(sample.len() * n);
        let mut c = 0.0;
        if first > 0 {
            trial
                .terms
                .extend_from_slice(&kept.terms[..kept.start[first]]);
            trial.start.extend_from_slice(&kept.start[..first]);
            trial.before.extend_from_slice(&kept.before[..first]);
            trial.rows.extend_from_slice(&kept.rows[..first * (n + 1)]);
            trial.held.extend_from_slice(&kept.held[..first * n]);
            c = kept.before.get(first).copied().unwrap_or(kept.total);
        }
        for (x, &f) in sample.iter().enumerate().skip(first) {
            trial.start.push(trial.terms.len());
            trial.before.push(c);
            let was = names.map(|_| KeptFrame {
                held: &kept.held[x * n..(x + 1) * n],
                rows: &kept.rows[x * (n + 1)..(x + 1) * (n + 1)],
                terms: &kept.terms[kept.start[x]..kept.start[x + 1]],
            });
            if names.is_none() || changed(&renamed, f) {
                frame_terms(obs, &near, &reach, f, trial_names, was, &mut c, trial);
            } else {
                let terms = &kept.terms[kept.start[x]..kept.start[x + 1]];
                for &t in terms {
                    c += t;
                }
                trial.terms.extend_from_slice(terms);
                trial
                    .rows
                    .extend_from_slice(&kept.rows[x * (n + 1)..(x + 1) * (n + 1)]);
                trial.held.extend_from_slice(&kept.held[x * n..(x + 1) * n]);
            }
        }
        trial.start.push(trial.terms.len());
        trial.total = c;
        let cnt = trial.terms.len();
        if cnt == 0 {
            f64::INFINITY
        } else {
            c / cnt as f64
        }
    };
    let top = (0..frames).map(|f| obs.frame(f).len()).max().unwrap_or(0);
    // First every boot, so that each fragment's names can be counted across them.
    let mut booted: Vec<(usize, Vec<Option<usize>>)> = Vec::new();
    let mut renames: Vec<((u32, u32), usize)> = Vec::new();
    for a in 0..boots {
        let lo = a * frames / boots;
        let hi = ((a + 1) * frames / boots).clamp(lo + 1, frames);
        let Some(f) = (lo..hi).max_by_key(|&f| (obs.frame(f).len().min(n), usize::MAX - f)) else {
            continue;
        };
        if 4 * obs.frame(f).len() < 3 * top.min(n) {
            continue;
        }
        let (f, assignment) = match known.iter().find(|k| (lo..hi).contains(&k.0)) {
            Some(k) => (k.0, k.1.clone()),
            None => {
                let r = obs.frame(f);
                let Some(bt) = boot(model, &obs.points[r.clone()], options) else {
                    continue;
                };
                if !bt.accepted {
                    continue;
                }
                (f, bt.assignment)
            }
        };
        let r = obs.frame(f);
        // The renamings this boot asks for, by (current name, new name), each counted once per boot.
        let mut asked: Vec<(u32, u32)> = Vec::new();
        for (i, j) in assignment.iter().enumerate() {
            let Some(j) = *j else { continue };
            let g = obs.fragment[r.start + j];
            if g != NO_FRAGMENT
                && (g as usize) < nf
                && let Some(m) = names[g as usize]
                && m != i as u32
                && !asked.contains(&(m, i as u32))
            {
                asked.push((m, i as u32));
            }
        }
        for p in asked {
            match renames.iter_mut().find(|e| e.0 == p) {
                Some(e) => e.1 += 1,
                None => renames.push((p, 1)),
            }
        }
        booted.push((f, assignment));
    }
    let accepted_boots = booted.len();
    let asked_by = |m: u32, i: u32| renames.iter().find(|e| e.0 == (m, i)).map_or(0, |e| e.1);
    let mut taken = 0;
    let (mut now, mut named) = (fit(&kept, &mut trial, None, names), named_in(names));
    std::mem::swap(&mut kept, &mut trial);
    for (f, assignment) in booted {
        let r = obs.frame(f);
        let mut change: Vec<(usize, u32)> = Vec::new();
        for (i, j) in assignment.iter().enumerate() {
            let Some(j) = *j else { continue };
            let g = obs.fragment[r.start + j];
            if g != NO_FRAGMENT && (g as usize) < nf && names[g as usize] != Some(i as u32) {
                change.push((g as usize, i as u32));
            }
        }
        if change.is_empty() {
            continue;
        }
        // The boot's names on the fragments it saw: an overlapping fragment that held a taken name gets the one
        // given up, when free, else none.
        let rename = |names: &[Option<u32>], change: &[(usize, u32)]| -> Vec<Option<u32>> {
            let mut trial_names = names.to_vec();
            // The fragments renamed and the names they take, flagged: most fragments are neither, and hold no
            // name taken, which the scans of the change below would find out one entry at a time.
            let (mut in_change, mut taken) = (vec![false; nf], vec![false; n]);
            for &(g, i) in change {
                trial_names[g] = Some(i);
                in_change[g] = true;
                if let Some(t) = taken.get_mut(i as usize) {
                    *t = true;
                }
            }
            for h in 0..nf {
                if in_change[h] {
                    continue;
                }
                let Some(m) = names[h] else { continue };
                if taken.get(m as usize) == Some(&false) {
                    continue;
                }
                let Some(&(g, _)) = change.iter().find(|&&(g, i)| i == m && overlaps(g, h)) else {
                    continue;
                };
                let freed = names[g].filter(|&x| {
                    (0..nf).all(|o| o == h || trial_names[o] != Some(x) || !overlaps(o, h))
                });
                trial_names[h] = freed;
            }
            trial_names
        };
        let trial_names = rename(names, &change);
        // A renaming that loses more than 1% of the named observations is not taken however it fits: its fit,
        // which costs a pass over the sample, is made only for one that keeps enough of them.
        let named_after = named_in(&trial_names);
        if 100 * named_after >= 99 * named {
            let after = fit(&kept, &mut trial, Some(names), &trial_names);
            // Or most boots agree on every renaming (wherever in the trial they saw it), and the fit is no worse.
            let agreed = change.iter().all(|&(g, i)| {
                names[g].is_none_or(|m| {
                    let c = asked_by(m, i);
                    c >= 3 && 2 * c > accepted_boots
                })
            });
            let better = after < (1.0 - margin) * now || (agreed && after <= now);
            if better {
                names.copy_from_slice(&trial_names);
                (now, named) = (after, named_after);
                std::mem::swap(&mut kept, &mut trial);
                taken += 1;
                continue;
            }
        }
        // A boot right about one segment and wrong elsewhere (names shifted round a forearm cluster by tracking,
        // a leg the boot itself got wrong): its names for each segment on their own, where it renames two or more.
        let mut segs: Vec<usize> = change
            .iter()
            .filter_map(|&(_, i)| model.segment_of[i as usize])
            .collect();
        segs.sort_unstable();
        segs.dedup();
        for sgm in segs {
            let part: Vec<(usize, u32)> = change
                .iter()
                .copied()
                .filter(|&(_, i)| model.segment_of[i as usize] == Some(sgm))
                .collect();
            if part.len() < 2 {
                continue;
            }
            let trial_names = rename(names, &part);
            let named_after = named_in(&trial_names);
            if 100 * named_after < 99 * named {
                continue;
            }
            let after = fit(&kept, &mut trial, Some(names), &trial_names);
            if after < (1.0 - SEGMENT_MARGIN) * now {
                names.copy_from_slice(&trial_names);
                (now, named) = (after, named_after);
                std::mem::swap(&mut kept, &mut trial);
                taken += 1;
            }
        }
    }
    taken
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs_of(frames: &[&[(f64, u32)]]) -> Observations {
        let mut o = Observations {
            frames: frames.len(),
            start: vec![0],
            ..Default::default()
        };
        for fr in frames {
            for &(x, g) in *fr {
                o.points.push(Point3::new(x, 0.0, 0.0));
                o.fragment.push(g);
            }
            o.start.push(o.points.len());
        }
        o
    }

    #[test]
    fn the_fallback_boot_the_others_agree_with_is_supported_most() {
        // Three fragments (0, 1, 2) seen in frames 0–2, and an anonymous point in frame 1.
        let obs = obs_of(&[
            &[(0.0, 0), (10.0, 1), (20.0, 2)],
            &[(20.0, 2), (10.0, 1), (0.0, 0), (30.0, NO_FRAGMENT)],
            &[(0.0, 0), (10.0, 1), (20.0, 2)],
        ]);
        // Frames 0 and 2 name the fragments alike (marker i on fragment i); frame 1 swaps markers 0 and 1 and
        // puts marker 2 on the anonymous point, which supports nothing.
        let right0: Vec<Option<usize>> = vec![Some(0), Some(1), Some(2)];
        let swapped1: Vec<Option<usize>> = vec![Some(1), Some(2), Some(3)];
        let right2: Vec<Option<usize>> = vec![Some(0), Some(1), None];
        let support = fragment_support(&obs, &[(0, &right0), (1, &swapped1), (2, &right2)]);
        // right0 agrees with right2 on two fragments and disagrees with swapped1 on two.
        assert_eq!(support, vec![0, -4, 0]);
        let alone = fragment_support(&obs, &[(1, &swapped1)]);
        assert_eq!(alone, vec![0]);
    }

    #[test]
    fn each_fragments_list_holds_its_observations_in_frame_order() {
        let mut o = obs_of(&[
            &[(0.0, 0), (1.0, 1)],
            &[(2.0, 1)],
            &[(3.0, 0), (4.0, NO_FRAGMENT)],
        ]);
        assert_eq!(
            o.by_fragment(2),
            vec![vec![(0, 0), (2, 3)], vec![(0, 1), (1, 2)]]
        );
        // Only the first `nf` fragments; an observation of no fragment is in no list.
        assert_eq!(o.by_fragment(1), vec![vec![(0, 0), (2, 3)]]);
        o.fragment[2] = 0;
        assert_eq!(
            o.by_fragment(2),
            vec![vec![(0, 0), (1, 2), (2, 3)], vec![(0, 1)]]
        );
    }

    #[test]
    fn an_unnamed_fragment_continuing_a_named_one_takes_its_name() {
        // Marker 0 moves 10 mm a frame along x: fragment 0 (named) for frames 0-4, a break, fragment 1 (unnamed)
        // for frames 5-9 on the same line; fragment 2 (unnamed) sits 300 mm away (a ghost).
        let frames: Vec<Vec<(f64, u32)>> = (0..10)
            .map(|f| {
                let x = 10.0 * f as f64;
                let mut v = vec![(x, if f < 5 { 0 } else { 1 })];
                if f >= 5 {
                    v.push((x + 300.0, 2));
                }
                v
            })
            .collect();
        let refs: Vec<&[(f64, u32)]> = frames.iter().map(Vec::as_slice).collect();
        let o = obs_of(&refs);
        let template = crate::template::Template::paper14();
        let model = BodyModel::new(&template);
        let mut names = vec![Some(0), None, None];
        let got = name_leftovers(&model, &o, &mut names, &LeftoverOptions::default());
        assert_eq!(got, 1);
        assert_eq!(names, vec![Some(0), Some(0), None]);
        // Ten millimetres further away per frame than the gate allows, it stays unnamed.
        let far: Vec<Vec<(f64, u32)>> = (0..10)
            .map(|f| {
                vec![(
                    10.0 * f as f64 + if f >= 5 { 60.0 } else { 0.0 },
                    if f < 5 { 0 } else { 1 },
                )]
            })
            .collect();
        let refs: Vec<&[(f64, u32)]> = far.iter().map(Vec::as_slice).collect();
        let o = obs_of(&refs);
        let mut names = vec![Some(0), None];
        name_leftovers(&model, &o, &mut names, &LeftoverOptions::default());
        assert_eq!(names, vec![Some(0), None]);
    }

    #[test]
    fn a_marker_alone_in_view_is_carried_across_a_long_occlusion_by_both_sides_velocities() {
        // Marker 0 accelerates along x (x = 10 f + 0.1 f²) with no group mate in view: named in frames 0-9,
        // occluded for 25 frames, back unnamed in frames 35-44; a ghost 300 mm away lives over the same frames.
        let x = |f: usize, shift: f64| 10.0 * f as f64 + 0.1 * (f * f) as f64 + shift;
        let trial = |shift: f64| -> Observations {
            let frames: Vec<Vec<(f64, u32)>> = (0..45)
                .map(|f| match f {
                    0..10 => vec![(x(f, 0.0), 0)],
                    10..35 => vec![],
                    _ => vec![(x(f, shift), 1), (x(f, 300.0), 2)],
                })
                .collect();
            let refs: Vec<&[(f64, u32)]> = frames.iter().map(Vec::as_slice).collect();
            obs_of(&refs)
        };
        let model = BodyModel::new(&crate::template::Template::paper14());
        let mut names = vec![Some(0), None, None];
        name_leftovers(&model, &trial(0.0), &mut names, &LeftoverOptions::default());
        assert_eq!(names, vec![Some(0), Some(0), None]);
        // Back 60 mm off the path it was on, it is not taken for the same marker.
        let mut names = vec![Some(0), None, None];
        name_leftovers(
            &model,
            &trial(60.0),
            &mut names,
            &LeftoverOptions::default(),
        );
        assert_eq!(names, vec![Some(0), None, None]);
    }

    #[test]
    fn a_marker_standing_alone_in_view_keeps_its_name_over_a_long_chain_of_fragments() {
        // Marker 0 stands still (x = 500, 0.2 mm of jitter) with nothing else of the subject in view for 240
        // frames, broken by occlusions of 3 frames into thirty fragments of 5 frames, the first named; a ghost
        // 300 mm away lives all along.
        let frames: Vec<Vec<(f64, u32)>> = (0..240)
            .map(|f| {
                let jitter = 0.2 * ((f % 3) as f64 - 1.0);
                let ghost = (500.0 + 300.0 + jitter, 30);
                if f % 8 < 5 {
                    vec![(500.0 + jitter, (f / 8) as u32), ghost]
                } else {
                    vec![ghost]
                }
            })
            .collect();
        let refs: Vec<&[(f64, u32)]> = frames.iter().map(Vec::as_slice).collect();
        let o = obs_of(&refs);
        let model = BodyModel::new(&crate::template::Template::paper14());
        let mut names = vec![None; 31];
        names[0] = Some(0);
        name_leftovers(&model, &o, &mut names, &LeftoverOptions::default());
        // Every link of the chain. A round reaches at most one bridge (40 frames) further, and 4 rounds named
        // only the fragments of the first 165 frames.
        let mut want = vec![Some(0); 30];
        want.push(None);
        assert_eq!(names, want);
    }

    /// `coord` sorted as coordinates along `axis`, their span found as [`State::sort_columns`] finds it.
    fn sorted_of(axis: usize, coord: &[f64]) -> SortedColumns {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in coord {
            lo = if v < lo { v } else { lo };
            hi = if v > hi { v } else { hi };
        }
        let point = |v: f64| {
            let mut q = Point3::new(1.0, -2.0, 3.0);
            q[axis] = v;
            q
        };
        SortedColumns::new(axis, coord.iter().map(|&v| point(v)), (lo, hi))
    }

    /// Where the run within `reach` of `at` starts and ends, by testing every coordinate.
    fn run_by_scan(coord: &[f64], at: f64, reach: f64) -> (usize, usize) {
        let sorted = sorted_of(0, coord);
        let o = &sorted.order;
        let lo = o.iter().take_while(|x| x.0 - at < -reach).count();
        let hi = lo
            + o[lo..]
                .iter()
                .take_while(|x| (x.0 - at).partial_cmp(&reach) != Some(std::cmp::Ordering::Greater))
                .count();
        (lo, hi)
    }

    fn run_by_hint(coord: &[f64], at: f64, reach: f64) -> (usize, usize) {
        let sorted = sorted_of(0, coord);
        let lo = sorted.first_within(at, reach);
        let o = &sorted.order;
        (
            lo,
            lo + o[lo..]
                .iter()
                .take_while(|x| (x.0 - at).partial_cmp(&reach) != Some(std::cmp::Ordering::Greater))
                .count(),
        )
    }

    #[test]
    fn sorted_columns_leave_out_nan_and_find_runs_at_their_edges() {
        let coord = [30.0, f64::NAN, -5.0, 12.5, 12.5, 100.0, 0.0];
        let sorted = sorted_of(1, &coord);
        let cols: Vec<u32> = sorted.order.iter().map(|x| x.1).collect();
        assert_eq!(cols[0], 2);
        assert_eq!(cols[5], 5);
        assert!(!cols.contains(&1));
        assert!(sorted.order.windows(2).all(|w| w[0].0 <= w[1].0));
        // A run whose ends fall exactly on coordinates keeps them; NaN or infinite queries; empty and single
        // frames; every coordinate the same (no span to cut into buckets); infinite coordinates.
        let cases: [&[f64]; 5] = [
            &coord,
            &[],
            &[7.0],
            &[4.0, 4.0, 4.0],
            &[f64::NEG_INFINITY, 1.0, 2.0, f64::INFINITY],
        ];
        for c in cases {
            for at in [
                -10.0,
                -5.0,
                0.0,
                4.0,
                7.0,
                12.5,
                17.5,
                100.0,
                1e9,
                f64::NAN,
                f64::INFINITY,
            ] {
                for reach in [0.0, 5.0, 7.5, 1e12, f64::INFINITY, f64::NAN] {
                    assert_eq!(
                        run_by_hint(c, at, reach),
                        run_by_scan(c, at, reach),
                        "{c:?} {at} {reach}"
                    );
                }
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn sorted_columns_find_the_run_a_scan_finds(
            coord in proptest::collection::vec(-2000.0f64..2000.0, 0..60),
            at in -2500.0f64..2500.0,
            reach in 0.0f64..400.0,
            // Queries on a coordinate's bucket edge, where the hint may be off by rounding.
            edge in proptest::option::of(0usize..60),
        ) {
            let at = match edge {
                Some(e) if e < coord.len() => coord[e] + reach,
                _ => at,
            };
            proptest::prop_assert_eq!(run_by_hint(&coord, at, reach), run_by_scan(&coord, at, reach));
        }

        #[test]
        fn sorted_columns_are_every_column_with_a_coordinate_in_order(
            // Few distinct values, for ties and crowded buckets; NaN among them.
            coord in proptest::collection::vec(proptest::sample::select(vec![
                -3.0, 0.0, 0.5, 1.0, 1.0 + 1e-12, 2.0, 250.0, f64::NAN,
            ]), 0..40),
        ) {
            let sorted = sorted_of(2, &coord);
            proptest::prop_assert!(sorted.order.windows(2).all(|w| w[0].0 <= w[1].0));
            let mut cols: Vec<u32> = sorted.order.iter().map(|x| x.1).collect();
            cols.sort_unstable();
            let want: Vec<u32> = (0..coord.len() as u32).filter(|&b| !coord[b as usize].is_nan()).collect();
            proptest::prop_assert_eq!(cols, want);
            proptest::prop_assert!(sorted.order.iter().all(|x| x.0 == coord[x.1 as usize]));
            proptest::prop_assert!(sorted.order.iter().zip(&sorted.point).all(|(x, q)| q.z == x.0 && q.x == 1.0));
        }
    }

    #[test]
    fn vote_names_a_fragment_by_majority_and_never_twice_at_once() {
        // Fragment 0 over 3 frames voted A, A, B; fragment 1 overlapping, voted A once.
        let o = obs_of(&[&[(0.0, 0), (5.0, 1)], &[(0.0, 0)], &[(0.0, 0)]]);
        let labels = [Some(0), Some(0), Some(0), Some(1)];
        let names = vote(&o, &labels, 2, &[], 0.0);
        assert_eq!(names, vec![Some(0), None]);
    }
}
