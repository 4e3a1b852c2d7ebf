//! Whole-trial consistency: fragment names improved by local search on the template's pair distances and
//! orientations.
//!
//! Tracking decides frame by frame, and the passes after it ([`crate::tracking::refine_fragments`],
//! [`crate::tracking::name_leftovers`]) each repair one kind of mistake. What remains are knots: a wrong name that
//! blocks the right fragment from taking it, which blocks the next (a forearm fragment named as the upper arm, so
//! the real upper-arm fragment stays unnamed). This pass scores a whole labelling and climbs:
//!
//! - **Score.** For each named fragment, in a sample of its frames, and each template neighbour of its name
//!   (pairs whose template mean is under 450 mm and whose calibration gives bounds) held in that frame:
//!   w·(1 − t²) when the distance is within the pair's bounds, t being its offset from their middle in
//!   half-widths, −w·(1 + excess / slack) (at most −3w) when it is not. A pair's weight w falls with the width of
//!   its bounds (a rigid pair says much, a pair across a joint little). A template from a standing trial knows
//!   one pose only ([`BodyModel::dynamic`]): it is judged on its rigid group pairs ([`BodyModel::pairs`])
//!   instead, with their tolerance as the bounds, graded over twice their width. Pair distances cannot tell a
//!   marker set from its mirror image (LASI and RASI swapped about a sacrum marker); orientation checks can: each
//!   marker's triangles with two rigid neighbours, and a far marker off their plane whose side does not change,
//!   add +w when the signed volume has the reference's sign and −2w when it is flipped. A right name gains from
//!   most of its checks, a ghost's or a wrong one's loses, so naming, renaming and un-naming all answer to one
//!   sum.
//! - **Moves**, fragment by fragment, longest first: give fragment g another name b (whoever holds b during g's
//!   life gives it up, and, when that is one fragment, may take g's old name in exchange, or another name of its
//!   own whose holder then gives it up or takes a name free over its life: a cycle of three; when several
//!   fragments hold b during g's life, they may all move on to one name together, and its holders to g's old name
//!   or a free one); take g's name away; or, when g's segment is its own mirror image (a left/right-symmetric
//!   cluster), swap every name of the segment for its mirror name on all the fragments holding them over the
//!   stretch they span. The best move that raises the score by more than [`ConsistencyOptions::min_gain`] per
//!   frame of g is made. Sweeps repeat until nothing moves.
//!
//! Names never overlap: every move keeps each name on at most one fragment per frame.

use crate::boot::BodyModel;
use crate::tracking::Observations;

/// Options of [`improve`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConsistencyOptions {
    /// Frames sampled per fragment (all, when it is shorter).
    pub samples: usize,
    /// Smallest score gain (in pair checks of weight 1, per frame of a fragment's life) worth a move.
    pub min_gain: f64,
    /// Sweeps over all fragments at most.
    pub sweeps: usize,
    /// Names tried in full per fragment (the most promising by a quick score).
    pub candidates: usize,
    /// Weight of one orientation check (the signed volume of a marker, two rigid neighbours and a far marker),
    /// against a pair check's 1 at most; 0 turns them off.
    pub chirality: f64,
}

impl Default for ConsistencyOptions {
    fn default() -> Self {
        ConsistencyOptions {
            samples: 24,
            // Half of what it was before the in-bounds grading, which roughly halved what a passing check scores.
            min_gain: 0.25,
            sweeps: 4,
            candidates: 4,
            chirality: 1.0,
        }
    }
}

/// Who holds a marker in a frame: the observation and its fragment side by side, so that a pair check reads the
/// fragment from the slot it already has instead of from the observations' fragment ids elsewhere in memory.
/// (Indices as u32, as the fragment ids already are: 2³² observations would be 96 GB of points.)
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Held {
    obs: u32,
    frag: u32,
}

impl Held {
    fn obs(self) -> usize {
        self.obs as usize
    }

    fn frag(self) -> usize {
        self.frag as usize
    }

    /// Whether no observation holds the slot. Every held slot has a real fragment (an observation outside any
    /// fragment is never named), so the fragment alone says it: the derived `== NONE` compared both fields with a
    /// branch each, in checks made millions of times a trial.
    fn is_none(self) -> bool {
        self.frag == u32::MAX
    }
}

/// No observation.
const NONE: Held = Held {
    obs: u32::MAX,
    frag: u32::MAX,
};

/// An orientation check of marker `i`: two markers rigidly tied to it (`a`, `b`) and a far marker `c` well off
/// their plane, with what the signed volume of (i, a, b, c) in the reference pose says. Pair distances are the same for a
/// marker set and its mirror image (left and right markers of a symmetric cluster swapped); the side of the
/// triangle's plane a far marker is on is not.
#[derive(Debug, Clone)]
pub(crate) struct Tetrahedron {
    a: usize,
    b: usize,
    c: usize,
    /// The least volume that says anything (a quarter of the reference's, in size) and the reference's sign, worked
    /// out once with the operations `agrees` made per check.
    least: f64,
    positive: bool,
}

impl Tetrahedron {
    /// Whether marker `i` at `p` with its partners at `a`, `b`, `c` has the reference's orientation; `None` when
    /// the four are too near a plane to say (under a quarter of the reference volume).
    fn agrees(
        &self,
        p: &nalgebra::Point3<f64>,
        a: &nalgebra::Point3<f64>,
        b: &nalgebra::Point3<f64>,
        c: &nalgebra::Point3<f64>,
    ) -> Option<bool> {
        let v = (a - p).dot(&(b - p).cross(&(c - p)));
        (v.abs() >= self.least).then_some((v > 0.0) == self.positive)
    }
}

/// The midpoint of a pair's bounds and the range (max − min) the calibration saw, `None` when the template has no
/// statistics for the pair: [`BodyModel::bounds`] are that range widened by 5 mm + 10 % on each side.
fn calibration_range(model: &BodyModel, a: usize, b: usize) -> Option<(f64, f64)> {
    let (lo, hi) = model.bounds[a * model.len() + b];
    let mid = 0.5 * (lo + hi);
    lo.is_finite()
        .then_some((mid, (hi - lo) - 2.0 * (5.0 + 0.1 * mid)))
}

/// Markers rigidly tied to `i`: calibration ranges under 10 mm in a template from motion; the marker's segment
/// (else its group) in a standing one, where every pair looks rigid.
fn rigid_neighbours(model: &BodyModel, i: usize) -> Vec<usize> {
    let n = model.len();
    if !model.dynamic {
        return match model.segment_of[i] {
            Some(s) if model.segments[s].len() >= 3 => model.segments[s]
                .iter()
                .copied()
                .filter(|&k| k != i)
                .collect(),
            _ => model.groups[i].clone(),
        };
    }
    let mut out: Vec<(f64, usize)> = (0..n)
        .filter(|&k| k != i)
        .filter_map(|k| {
            let (mid, range) = calibration_range(model, i, k)?;
            (mid < 450.0 && range < 10.0).then_some((mid, k))
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out.into_iter().take(6).map(|x| x.1).collect()
}

/// Every marker's orientation checks ([`tetrahedra`]).
pub(crate) type Tetrahedra = Vec<Vec<Tetrahedron>>;

/// The model's orientation checks, made once per model: with a standing template's large segments (HC002D's
/// 23-marker shank and foot) making them took 75M instructions, and the first boot and the local search of both
/// labellings each asked for them.
pub(crate) fn orientation_checks(model: &BodyModel) -> &Tetrahedra {
    model.orientation.get_or_init(|| tetrahedra(model))
}

/// For each marker, up to 6 orientation checks ([`Tetrahedron`]): a well-shaped triangle of the marker and two
/// rigid neighbours, and an apex 250–900 mm away at least 35° off the triangle's plane in the reference pose (so
/// that ordinary motion leaves it on the same side), steepest first, each apex used once.
fn tetrahedra(model: &BodyModel) -> Vec<Vec<Tetrahedron>> {
    let n = model.len();
    let r = &model.reference;
    // In a template from motion, the apex's distances to the triangle must have stayed within 25 %: then its
    // place relative to the triangle changed little, and the volume, which cannot change sign without passing
    // through zero, kept its sign over the whole calibration trial. (A standing template knows one pose; there
    // the 35° elevation alone has to do.)
    let steady = |x: usize, c: usize| {
        if !model.dynamic {
            return true;
        }
        calibration_range(model, x, c).is_some_and(|(mid, range)| range <= 0.25 * mid)
    };
    (0..n)
        .map(|i| {
            let rigid = rigid_neighbours(model, i);
            let mut found: Vec<(f64, Tetrahedron)> = Vec::new();
            for (x, &a) in rigid.iter().enumerate() {
                for &b in rigid.iter().skip(x + 1) {
                    let (ea, eb) = (r[a] - r[i], r[b] - r[i]);
                    let normal = ea.cross(&eb);
                    if normal.norm() < 0.3 * ea.norm() * eb.norm() {
                        continue; // a sliver: its plane is poorly defined
                    }
                    let unit = normal / normal.norm();
                    for c in 0..n {
                        if c == i || c == a || c == b {
                            continue;
                        }
                        let ec = r[c] - r[i];
                        let d = ec.norm();
                        if !(250.0..=900.0).contains(&d) {
                            continue;
                        }
                        let elevation = ec.dot(&unit).abs() / d;
                        if elevation >= 0.57 && steady(i, c) && steady(a, c) && steady(b, c) {
                            let volume = ea.dot(&eb.cross(&ec));
                            found.push((
                                elevation,
                                Tetrahedron {
                                    a,
                                    b,
                                    c,
                                    least: 0.25 * volume.abs(),
                                    positive: volume > 0.0,
                                },
                            ));
                        }
                    }
                }
            }
            found.sort_by(|p, q| q.0.total_cmp(&p.0));
            let mut out: Vec<Tetrahedron> = Vec::new();
            for (_, t) in found {
                if out.len() < 6 && out.iter().all(|o| o.c != t.c) {
                    out.push(t);
                }
            }
            out
        })
        .collect()
}

/// How many orientation checks ([`orientation_checks`]) of one frame's labelling (`at`: each marker's point, or
/// `None`; a boot's, say) agree with the reference and how many are flipped, as the local search judges
/// fragments; a check too near a plane to say counts in neither.
pub(crate) fn orientation_of(
    model: &BodyModel,
    at: &[Option<nalgebra::Point3<f64>>],
) -> (usize, usize) {
    let (mut agree, mut flipped) = (0, 0);
    for (i, list) in orientation_checks(model).iter().enumerate() {
        let Some(p) = at[i] else { continue };
        for t in list {
            if let (Some(a), Some(b), Some(c)) = (at[t.a], at[t.b], at[t.c]) {
                match t.agrees(&p, &a, &b, &c) {
                    Some(true) => agree += 1,
                    Some(false) => flipped += 1,
                    None => {}
                }
            }
        }
    }
    (agree, flipped)
}

/// For each segment that is its own mirror image in the reference pose (a plane maps every marker onto a marker
/// of the segment, within 8 mm + 5 % of the segment's size, and at least one onto another), the markers it swaps:
/// (marker, its mirror). A left/right-symmetric cluster labelled as its mirror image needs all its names swapped
/// at once; one swap alone breaks the cluster's own distances.
pub(crate) fn mirror_images(model: &BodyModel) -> Vec<Option<Vec<(usize, usize)>>> {
    let r = &model.reference;
    model
        .segments
        .iter()
        .map(|seg| {
            if seg.len() < 3 {
                return None; // two markers: the plain exchange move covers it
            }
            let size = seg
                .iter()
                .flat_map(|&a| seg.iter().map(move |&b| (r[a] - r[b]).norm()))
                .fold(0.0, f64::max);
            let tol = 8.0 + 0.05 * size;
            let mut best: Option<(f64, Vec<(usize, usize)>)> = None;
            for (x, &p) in seg.iter().enumerate() {
                for &q in seg.iter().skip(x + 1) {
                    // The plane that swaps p and q: through their midpoint, normal along p - q.
                    let Some(normal) = (r[p] - r[q]).try_normalize(1e-9) else {
                        continue;
                    };
                    let mid = nalgebra::center(&r[p], &r[q]);
                    let mut perm = Vec::with_capacity(seg.len());
                    let mut worst: f64 = 0.0;
                    for &k in seg {
                        let reflected = r[k] - 2.0 * (r[k] - mid).dot(&normal) * normal;
                        let (d, j) = seg
                            .iter()
                            .map(|&j| ((r[j] - reflected).norm(), j))
                            .fold((f64::INFINITY, k), |a, b| if b.0 < a.0 { b } else { a });
                        worst = worst.max(d);
                        perm.push((k, j));
                    }
                    let bijective = seg
                        .iter()
                        .all(|&j| perm.iter().filter(|x| x.1 == j).count() == 1);
                    if worst <= tol && bijective && best.as_ref().is_none_or(|b| worst < b.0) {
                        best = Some((worst, perm));
                    }
                }
            }
            best.map(|(_, perm)| perm.into_iter().filter(|(k, j)| k != j).collect::<Vec<_>>())
                .filter(|perm| perm.len() >= 2)
        })
        .collect()
}

/// A move: fragments and the names they take.
type Move = Vec<(usize, Option<u32>)>;

struct Pair {
    other: usize,
    lo: f64,
    hi: f64,
    slack: f64,
    /// The calibration's mean and standard deviation of the pair's distance (NaN for a standing template).
    mean: f64,
    sd: f64,
    weight: f64,
    /// The bounds' middle and half-width (at least 1e-9; a standing template's widened by
    /// [`STANDING_GRADE_WIDTH`]), and the spread SPREAD_SDS·sd + SPREAD_MM (NaN with `sd`):
    /// the grading's divisors, computed once per pair with the same operations as before rather than per check.
    mid: f64,
    half: f64,
    spread: f64,
    /// Whether `sd` is finite: a pair graded on the calibration's spread rather than on its bounds.
    graded: bool,
    /// −weight, what a failing check is scaled by (a negation is exact: the same bits as negating per check).
    neg_weight: f64,
    /// The most the checks after this one in its marker's list and the marker's orientation checks can add to
    /// one frame's sharp score (∞ when that is not known): see [`sharp_pairs_above`].
    after: f64,
}

impl Pair {
    /// The check's score at distance `d` (see `pair_score_with` in [`improve`]): graded on the calibration's
    /// spread when `sharp` and the pair has one (only a template from motion has), else on its bounds.
    ///
    /// It is written for the fewest instructions per pair (it is made hundreds of thousands of times a trial) with
    /// the same value to the bit as `excess = (lo - d).max(d - hi)`, `excess <= 0` inside, and `w·(1 − t²)`:
    /// lo − d ≤ 0 exactly when d ≥ lo (a difference of floats is zero only when they are equal), so inside is d
    /// within [lo, hi]; outside, one of the two is positive, and the larger is what the NaN-aware maximum gives (a
    /// NaN distance falls outside both ways and scores −3w both ways). The bounds are finite (`neighbour_pairs`
    /// keeps pairs with a finite lower bound and a middle under 450 mm; a standing template's are a mean ± a
    /// tolerance). Inlined always: the loop of the quick scores passes the grading as a constant, which takes its
    /// test out of it.
    #[inline(always)]
    fn score(&self, d: f64, sharp: bool) -> f64 {
        if (d >= self.lo) & (d <= self.hi) {
            let t = if sharp && self.graded {
                ((d - self.mean) / self.spread).clamp(-1.0, 1.0)
            } else {
                (d - self.mid) / self.half
            };
            self.weight * (1.0 - t * t)
        } else {
            let (below, above) = (self.lo - d, d - self.hi);
            let excess = if below > above { below } else { above };
            self.neg_weight * (1.0 + excess / self.slack).min(3.0)
        }
    }
}

/// The sums `(s, top)` with the checks `near` of one frame added on, one by one, `dist` holding the distance to
/// each marker's holder (−1 for none): `top` only on the bounds (not `SHARP`), the one score whose best is read.
fn frame_pairs<const SHARP: bool>(
    near: &[Pair],
    dist: &[f64],
    (mut s, mut top): (f64, f64),
) -> (f64, f64) {
    for pair in near {
        let d = dist[pair.other];
        if d < 0.0 {
            continue;
        }
        s += pair.score(d, SHARP);
        if !SHARP {
            top += pair.weight;
        }
    }
    (s, top)
}

/// [`frame_pairs`]' sharp sum (`SHARP`) from `s`, given up (`None`) as soon as it is sure to end below `floor`:
/// after a check no more than its `after` can still be added (every check scores at most its weight, every
/// orientation check its `agree`), so a sum that much short of `floor` ends below it (`floor` is taken low by far
/// more than the rounding of these sums). The terms are `frame_pairs`' in its order: a sum not given up is its sum
/// to the bit.
fn sharp_pairs_above(near: &[Pair], dist: &[f64], mut s: f64, floor: f64) -> Option<f64> {
    for pair in near {
        let d = dist[pair.other];
        if d < 0.0 {
            continue;
        }
        s += pair.score(d, true);
        if s + pair.after < floor {
            return None;
        }
    }
    Some(s)
}

/// The sharp checks `near` of fragment `c` at point `p` against the holders `row` of one frame, each term given to
/// `each` with the fragment it is made against, in `near`'s order; none against no holder or against `c` itself.
/// (For the checks before and after a move: the frame's row taken once and the template's kind a constant of the
/// loop, not an index and a test per pair.)
#[inline(always)]
fn held_pairs(
    near: &[Pair],
    row: &[Held],
    points: &[nalgebra::Point3<f64>],
    p: &nalgebra::Point3<f64>,
    c: usize,
    mut each: impl FnMut(f64, usize),
) {
    for pair in near {
        let h = row[pair.other];
        if h.is_none() {
            continue;
        }
        let fh = h.frag();
        if fh == c {
            continue;
        }
        each(pair.score((p - points[h.obs()]).norm(), true), fh);
    }
}

/// One fragment's checks under its name, to be kept (see `before_score` in [`improve`]): its name's pairs,
/// its samples, the holders, and the fragment, with the move's membership.
struct Keep<'a> {
    near: &'a [Pair],
    samples: &'a [(usize, usize)],
    holder: &'a [Held],
    n: usize,
    points: &'a [nalgebra::Point3<f64>],
    c: usize,
    member: &'a [bool],
}

impl Keep<'_> {
    /// `local_one`'s loop over the fragment's samples, each term pushed to `terms` with the fragment it is
    /// made against (`u32::MAX` for a frame's orientation checks, `chiral`), each fragment met the first time
    /// (`seen` not yet `fills`) to `against`; returns the sum with the move's halves and the plain sum. Out of
    /// line: in the scoring closure its sums and buffers went to the stack and back at every term.
    #[inline(never)]
    fn terms(
        &self,
        seen: &mut [u32],
        fills: u32,
        terms: &mut Vec<(f64, u32)>,
        against: &mut Vec<u32>,
        chiral: impl Fn(usize, &nalgebra::Point3<f64>) -> f64,
    ) -> (f64, f64) {
        let (mut s, mut alone) = (0.0, 0.0);
        for &(f, k) in self.samples {
            let p = self.points[k];
            let row = &self.holder[f * self.n..(f + 1) * self.n];
            let add = |v: f64, fh: usize| {
                s += if self.member[fh] { 0.5 * v } else { v };
                alone += v;
                terms.push((v, fh as u32));
                if seen[fh] != fills {
                    seen[fh] = fills;
                    against.push(fh as u32);
                }
            };
            held_pairs(self.near, row, self.points, &p, self.c, add);
            let v = chiral(f, &p);
            s += v;
            alone += v;
            terms.push((v, u32::MAX));
        }
        (s, alone)
    }
}

/// A standing template's pair checks are graded over this many times their tolerance: a distance at the
/// tolerance's edge still scores 3/4 of the weight. Mean accuracy of `eval` (clean and soma, seeds 1-10) with every
/// distance inside the tolerance scoring in full, graded over the tolerance, over 1.41 times and over twice it:
/// - static-calibrated (HC002D's walk and turn, subject01's T-pose walk; each rotation; 180 runs;
///   `scripts/standing_runs.sh`): 99.32, 99.47, 99.46, 99.47;
/// - standing templates made from the fullest frame of eight other trials (30 copies with 0.5 mm noise; + yaw;
///   160 runs; `scripts/one_frame_statics.py`): 98.04, 98.04, 98.18, 98.23. Graded over the tolerance, ballet_reduced lost its chest marker
///   (clean seed 1: 97.56 -> 90.24).
const STANDING_GRADE_WIDTH: f64 = 2.0;

/// A pair check in a template from motion scores nothing beyond this many standard deviations of the pair's
/// calibrated distance, plus [`SPREAD_MM`] for a template from another session (markers put back a few millimetres
/// off). 2 and 5 mm: from 2–3 and 2–12 mm, the best mean over seeds 1–3 of `swarmlabel eval` soma + yaw and so3.
const SPREAD_SDS: f64 = 2.0;
const SPREAD_MM: f64 = 5.0;
/// A pair's spread is trusted when the median of its distance over at least this many sampled frames of the trial
/// is within one standard deviation plus [`TRUST_MM`] of the calibrated mean.
const TRUST_SAMPLES: usize = 5;
/// Most entries of the quick-score cache (24 bytes each: 96 MB).
const QUICK_CACHE_ENTRIES: usize = 4 << 20;
const TRUST_MM: f64 = 5.0;
/// Most check terms kept for scores before a move (16 bytes each: 16 MB), after which they are all dropped and
/// made again as needed; the scores are the same either way.
const KEPT_TERMS: usize = 1 << 20;

/// The distances from one fragment's point to every marker's holder in the frames of its quick score (see
/// `quick_raw` in [`improve`]), row by row, for the fragment's stamp; a fragment id of `usize::MAX` for none yet.
#[derive(Debug)]
struct QuickRows {
    fragment: usize,
    frames: usize,
    stamp: u32,
    /// Frames picked: `dist` holds one row of one entry per marker for each.
    picked: usize,
    dist: Vec<f64>,
}

impl Default for QuickRows {
    fn default() -> Self {
        QuickRows {
            fragment: usize::MAX,
            frames: 0,
            stamp: 0,
            picked: 0,
            dist: Vec::new(),
        }
    }
}

/// Each fragment's stamps, bumped when a move writes `holder` in a frame the fragment's scores read: `first` for its
/// first sample's frame (the one-frame quick score), `four` for the frames of its four-frame quick scores, `all` for
/// all its samples' frames (its checks before and after a move). A move writes `holder` only in the frames of the
/// fragments it renames; a fragment whose span meets one of them but whose read frames are not among theirs keeps
/// its scores, which are still exact.
#[derive(Debug)]
struct Stamps {
    first: Vec<u32>,
    four: Vec<u32>,
    all: Vec<u32>,
}

impl Stamps {
    /// The stamp of fragment g's quick scores on `frames` of its samples: any other count than 1 and 4 reads
    /// frames among all the samples'.
    fn quick(&self, g: usize, frames: usize) -> u32 {
        match frames {
            1 => self.first[g],
            4 => self.four[g],
            _ => self.all[g],
        }
    }
}

/// The hasher of the moves whose scores after are kept (see `after_kept` in [`improve`]): a multiply and a rotate
/// per integer of the move, where the default's SipHash, made to withstand chosen keys, took a hundred
/// instructions a fragment. The map is only looked into, so what it hashes to changes no result.
#[derive(Debug, Default)]
struct MoveHasher(u64);

impl MoveHasher {
    fn add(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl std::hash::Hasher for MoveHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.add(u64::from(b));
        }
    }

    fn write_u32(&mut self, x: u32) {
        self.add(u64::from(x));
    }

    fn write_u64(&mut self, x: u64) {
        self.add(x);
    }

    fn write_usize(&mut self, x: usize) {
        self.add(x as u64);
    }

    fn write_isize(&mut self, x: isize) {
        self.add(x as u64);
    }
}

/// Each fragment's part after a move, with its stamp then, by the move (see `after_kept` in [`improve`]).
type AfterKept = std::collections::HashMap<
    Move,
    Vec<(u32, Option<f64>)>,
    std::hash::BuildHasherDefault<MoveHasher>,
>;

/// Most moves whose scores after are kept (see `after_kept` in [`improve`]), after which they are all dropped and
/// made again as needed; the scores are the same either way.
const KEPT_MOVES: usize = 1 << 16;
/// Fewest fragments of a move whose scores after are kept: smaller moves seldom come again with the same
/// fragments unchanged, and keeping them cost more than it saved (8 against 2 and 4, on the soma benches).
const KEPT_MOVE_SIZE: usize = 8;

/// Where one fragment's checks under its current name are kept (see `before_score` in [`improve`]): its terms
/// and the fragments they are made against, as ranges of the shared arenas of one epoch, and their plain sum.
#[derive(Debug, Clone, Copy, Default)]
struct Kept {
    /// The fragment's stamp when they were made, 0 for none.
    stamp: u32,
    epoch: u32,
    terms: (usize, usize),
    against: (usize, usize),
    alone: f64,
    /// The last two sums with some terms halved: which of the fragments `against` are in the move (bit j for the
    /// j-th, 0 for none kept) and the sum then. The sum reads no more than that (every term is against one of
    /// them or none), and the moves of one visit have the same few of them in again and again.
    halves: [(u64, f64); 2],
}

/// Keeps the `keep` highest scores of `list`, highest first, ties in name order: what a stable sort by score,
/// highest first, then cutting to `keep` makes of a list in name order, since (score, name) orders the entries
/// wholly. The few best are kept in order at the front as the list is read, each entry compared with the worst of
/// them (as numbers, and by `f64::total_cmp`'s order as an integer key when that does not tell): cheaper than a
/// selection and a sort of what it picked, for the 2 or 8 kept of some 40 names, once per fragment visited and
/// per chain.
fn best_first(list: &mut Vec<(f64, usize)>, keep: usize) {
    let key = crate::float_order::total_order_key;
    // Whether x goes before y: a score above or below another as a number is so in the total order too; equal
    // ones (both zeros among them) and NaNs are told by the key, then by name.
    let before = |x: (f64, usize), y: (f64, usize)| {
        if x.0 > y.0 {
            true
        } else if x.0 < y.0 {
            false
        } else {
            let (k, l) = (key(x.0), key(y.0));
            k > l || (k == l && x.1 < y.1)
        }
    };
    // list[..kept] holds the best of list[..x], in order; x ≥ kept, so the entry read is never overwritten before
    // it is.
    let mut kept = 0;
    for x in 0..list.len() {
        let e = list[x];
        if kept == keep {
            if keep == 0 || !before(e, list[keep - 1]) {
                continue;
            }
            kept -= 1;
        }
        let mut at = kept;
        while at > 0 && before(e, list[at - 1]) {
            list[at] = list[at - 1];
            at -= 1;
        }
        list[at] = e;
        kept += 1;
    }
    list.truncate(kept);
}

/// Whether the median of `d` (the entry at d.len() / 2 in `f64::total_cmp`'s order) is within one standard
/// deviation `sd` plus [`TRUST_MM`] of `mean`, told by counting instead of selecting: the distances within it are
/// one run of that order (|x − mean| as rounded only grows away from the mean), those outside below it come before
/// the run and those above after it, so the median is in the run exactly when at most half are below and fewer
/// than the rest above. A selection was 2,400 instructions a pair, once per pair of the template.
fn median_near(d: &[f64], mean: f64, sd: f64) -> bool {
    let mid = d.len() / 2;
    let (mut below, mut above) = (0, 0);
    for &x in d {
        if (x - mean).abs() <= sd + TRUST_MM {
            continue;
        }
        if x.total_cmp(&mean).is_lt() {
            below += 1;
        } else {
            above += 1;
        }
    }
    below <= mid && mid < d.len() - above
}

/// Improves the fragment names in place (see the module docs). Returns how many moves were made.
pub fn improve(
    model: &BodyModel,
    obs: &Observations,
    names: &mut [Option<u32>],
    opts: &ConsistencyOptions,
) -> usize {
    improve_in(model, obs, &obs.by_fragment(names.len()), names, opts)
}

/// [`improve`], given the observations of each fragment (`obs.by_fragment(names.len())`): the passes after the
/// vote take the same lists, which `auto` makes once for all of them.
pub(crate) fn improve_in(
    model: &BodyModel,
    obs: &Observations,
    frag_obs: &[Vec<(usize, usize)>],
    names: &mut [Option<u32>],
    opts: &ConsistencyOptions,
) -> usize {
    let n = model.len();
    let nf = names.len();
    let frames = obs.frames;
    if n < 2 || nf == 0 {
        return 0;
    }
    // Sample frames of each fragment, and the weight of each sample (the frames it stands for).
    let samples: Vec<Vec<(usize, usize)>> = frag_obs
        .iter()
        .map(|list| {
            let step = list.len().div_ceil(opts.samples.max(1)).max(1);
            list.iter().copied().step_by(step).collect()
        })
        .collect();
    let sample_weight: Vec<f64> = (0..nf)
        .map(|g| frag_obs[g].len() as f64 / samples[g].len().max(1) as f64)
        .collect();
    let neighbours = model.neighbour_pairs();
    let mut near: Vec<Vec<Pair>> = (0..n)
        .map(|i| {
            if !model.dynamic {
                // A standing template's bounds are one pose's: only the rigid pairs of each marker's group, with
                // the tolerance for skin and pose the boot uses.
                return model.pairs_of[i]
                    .iter()
                    .map(|&e| {
                        let p = &model.pairs[e];
                        Pair {
                            other: if p.a == i { p.b } else { p.a },
                            lo: p.mean_mm - p.tol_mm,
                            hi: p.mean_mm + p.tol_mm,
                            slack: p.tol_mm,
                            mean: f64::NAN,
                            sd: f64::NAN,
                            weight: 1.0,
                            mid: 0.0,
                            half: 0.0,
                            spread: f64::NAN,
                            graded: false,
                            neg_weight: 0.0,
                            after: f64::INFINITY,
                        }
                    })
                    .collect();
            }
            neighbours[i]
                .iter()
                .map(|&(k, _, _)| {
                    let (lo, hi) = model.bounds[i * n + k];
                    // Bounds and spread come from the same calibrated pair, so both are known here.
                    let (mean, sd) = model.spread[i * n + k];
                    Pair {
                        other: k,
                        lo,
                        hi,
                        mean,
                        sd,
                        slack: 5.0 + 0.1 * mean,
                        weight: 1.0 / (1.0 + (hi - lo) / 50.0),
                        mid: 0.0,
                        half: 0.0,
                        spread: f64::NAN,
                        graded: false,
                        neg_weight: 0.0,
                        after: f64::INFINITY,
                    }
                })
                .collect()
        })
        .collect();
    // The observation holding each marker in each frame.
    let mut holder = vec![NONE; frames * n];
    for (g, list) in frag_obs.iter().enumerate() {
        if let Some(i) = names[g] {
            for &(f, k) in list {
                holder[f * n + i as usize] = Held {
                    obs: k as u32,
                    frag: g as u32,
                };
            }
        }
    }
    // The calibration's spread is trusted for a pair only where the trial, as named so far, agrees with its mean: a
    // template from another session (markers put back elsewhere, another subject's proportions) has pairs whose
    // distances sit off the calibrated mean, and grading them sharply turns noise into evidence.
    if model.dynamic {
        let step = (frames / 100).max(1);
        // The sampled distances of each pair, taken once for both of its directions (`taken[i * n + k]`, a range
        // of `arena`): b − a is a − b negated, which squares to the same bits, in the same frames.
        // Room for every pair's samples at once, an upper bound (each pair is listed in both directions, and is
        // taken for both at once): grown from empty it was copied over again a dozen times.
        let per_pair = frames.div_ceil(step);
        let listed = near.iter().flatten().filter(|p| p.sd.is_finite()).count();
        let mut arena: Vec<f64> = Vec::with_capacity(listed * per_pair);
        let mut taken: Vec<Option<(usize, usize)>> = vec![None; n * n];
        for i in 0..n {
            for p in near[i].iter_mut() {
                if !p.sd.is_finite() {
                    continue;
                }
                let k = p.other;
                let (from, to) = match taken[i * n + k] {
                    Some(r) => r,
                    None => {
                        let from = arena.len();
                        for f in (0..frames).step_by(step) {
                            let (a, b) = (holder[f * n + i], holder[f * n + k]);
                            if !a.is_none() && !b.is_none() {
                                arena.push((obs.points[a.obs()] - obs.points[b.obs()]).norm());
                            }
                        }
                        taken[i * n + k] = Some((from, arena.len()));
                        taken[k * n + i] = Some((from, arena.len()));
                        (from, arena.len())
                    }
                };
                let d = &arena[from..to];
                let trusted = d.len() >= TRUST_SAMPLES && median_near(d, p.mean, p.sd);
                if !trusted {
                    p.sd = f64::NAN;
                }
            }
        }
    }
    for p in near.iter_mut().flatten() {
        p.mid = 0.5 * (p.lo + p.hi);
        p.half = (0.5 * (p.hi - p.lo)).max(1e-9);
        if !model.dynamic {
            p.half *= STANDING_GRADE_WIDTH;
        }
        p.spread = SPREAD_SDS * p.sd + SPREAD_MM;
        p.graded = p.sd.is_finite();
        p.neg_weight = -p.weight;
    }
    let no_checks: Tetrahedra = vec![Vec::new(); if opts.chirality > 0.0 { 0 } else { n }];
    let tetra: &Tetrahedra = if opts.chirality > 0.0 {
        orientation_checks(model)
    } else {
        &no_checks
    };
    // Orientation checks of marker i at p in frame f: +w for each of its tetrahedra whose volume has the
    // reference's sign, -2w for each whose sign is flipped (a mirror image); near-flat ones say nothing.
    // (Its two values worked out once: this is asked for tens of thousands of times a trial.)
    let (agree, flip) = (opts.chirality, -2.0 * opts.chirality);
    // The most one frame's orientation checks of marker i can add (each `agree` or `flip`, agree > 0 when there
    // are any), and its checks and orientation checks together; each check's `after`; and a bound on the size of
    // one frame's partial sums and of these bounds (a check scores between −3 and 1 weight, an orientation check
    // between −2 and 1 agree). They hold for checks of positive weight and slack (a check outside its bounds then
    // scores below zero); for a marker with another, `after` stays ∞ and the scale too: nothing is given up.
    let mut most_chiral = vec![0.0; n];
    let mut most_frame = vec![f64::INFINITY; n];
    let mut bound_scale = vec![f64::INFINITY; n];
    for i in 0..n {
        let c = tetra[i].len() as f64 * agree;
        most_chiral[i] = c;
        if near[i].iter().all(|p| p.weight > 0.0 && p.slack > 0.0) && c >= 0.0 {
            let mut rest = c;
            for p in near[i].iter_mut().rev() {
                p.after = rest;
                rest += p.weight;
            }
            most_frame[i] = rest;
            bound_scale[i] = 4.0 * rest;
        }
    }
    let chiral = |holder: &[Held], f: usize, p: &nalgebra::Point3<f64>, i: usize| -> (f64, f64) {
        let (mut s, mut top) = (0.0, 0.0);
        for t in &tetra[i] {
            let (ha, hb, hc) = (
                holder[f * n + t.a],
                holder[f * n + t.b],
                holder[f * n + t.c],
            );
            if ha.is_none() || hb.is_none() || hc.is_none() {
                continue;
            }
            let Some(agrees) = t.agrees(
                p,
                &obs.points[ha.obs()],
                &obs.points[hb.obs()],
                &obs.points[hc.obs()],
            ) else {
                continue;
            };
            top += agree;
            s += if agrees { agree } else { flip };
        }
        (s, top)
    };
    // In a template from motion a pair's bounds are the range its distance took, so a distance near its usual value
    // says more than one at their edge: inside the bounds, a check scores from its full weight at the calibration's
    // mean down to nothing SPREAD_SDS standard deviations + SPREAD_MM away, and stays at nothing out to the bounds;
    // where the template has no spread for the pair, or the trial does not bear it out, from the bounds' middle to
    // their edge. Without this, markers a few centimetres apart (fingertips, a forefoot's three) fit each other's
    // names nearly as well as their own: the hand of recording.tsv has a middle fingertip 66 ± 1.5 mm from its
    // middle phalanx, 70 mm from the ring finger's, both well inside bounds widened by 5 mm + 10 %. A standing
    // template's bounds are one pose plus a tolerance, graded from their middle more gently
    // (`STANDING_GRADE_WIDTH`): scoring every distance inside them in full left HC002D's wrist bar (62 mm, its
    // markers 56 and 67 mm from the hand's, 59 and 68 in the static, tolerance 13 mm) swapped over the whole walk
    // with its static's template in clean + so3 seed 5 (97 %; 100 % graded), as the swap fitted as well as the
    // truth.
    // (The check itself is `Pair::score`.)
    let pair_score_with = |p: &Pair, d: f64, sharp: bool| -> f64 { p.score(d, sharp) };
    // The score of a move's fragments (`local`) under the current `holder`/`names` is the sum, in the move's order,
    // of each named one's part times its sample weight; pairs inside the move count half from each side. This is
    // one fragment's part, `None` for a fragment with no name; `member` flags the move's fragments (a lookup per
    // pair instead of a scan of the move).
    let local_one =
        |holder: &[Held], names: &[Option<u32>], c: usize, member: &[bool]| -> Option<f64> {
            let i = names[c]? as usize;
            let mut s = 0.0;
            for &(f, k) in &samples[c] {
                let p = obs.points[k];
                let row = &holder[f * n..(f + 1) * n];
                let add = |v: f64, fh: usize| s += if member[fh] { 0.5 * v } else { v };
                held_pairs(&near[i], row, &obs.points, &p, c, add);
                s += chiral(holder, f, &p, i).0;
            }
            Some(s)
        };
    // A quick score of fragment g as marker i at a few frames, against the current holders, and the best it
    // could be (every pair checked passing): worked out on the bounds only (`sharp` false), the one score whose
    // best is read; the sharp scores leave it at 0.
    //
    // The scores are asked for many names of one fragment in a row (every name at each visit, every name of a
    // holder in a chain), and each name's pairs measure g's point against the same holders: the distances from g's
    // point to every marker's holder in its few frames are taken once (`rows`, -1 where no other fragment holds
    // the marker; a norm is never negative) and read by each name. They are the same `(p - q).norm()` as before,
    // added in the same order, so every score is the same to the bit. Like a quick score, the rows read `holder`
    // only in g's sample frames, so they stay exact while g's stamp does.
    let rows = [(); 2].map(|_| std::cell::RefCell::new(QuickRows::default()));
    // The frames of g's samples a quick score on `frames` of them reads: every step-th from the middle of the
    // remainder. Those of the four-frame scores are worked out once per fragment: integer divisions per score
    // were a tenth of its time.
    let pick = |len: usize, frames: usize| {
        let step = (len / frames).max(1);
        (len % step / 2, step)
    };
    let four: Vec<(usize, usize)> = samples.iter().map(|l| pick(l.len(), 4)).collect();
    let quick_step = |g: usize, frames: usize| match frames {
        1 => (0, samples[g].len().max(1)),
        4 => four[g],
        _ => pick(samples[g].len(), frames),
    };
    // The rows of fragment g's picked frames under the current holders, for its stamp `stamp`.
    let fill_rows = |holder: &[Held], g: usize, frames: usize, stamp: u32, rows: &mut QuickRows| {
        let (skip, step) = quick_step(g, frames);
        let list = &samples[g];
        let picked = (skip..list.len()).step_by(step);
        rows.fragment = g;
        rows.frames = frames;
        rows.stamp = stamp;
        rows.dist.clear();
        rows.picked = picked.len();
        // Every entry −1 first, then the held ones written over: the same values as pushing each in turn, without
        // a length update and a capacity check per entry.
        rows.dist.resize(rows.picked * n, -1.0);
        for (x, out) in picked.zip(rows.dist.chunks_exact_mut(n.max(1))) {
            let (f, k) = list[x];
            let p = obs.points[k];
            for (d, &h) in out.iter_mut().zip(&holder[f * n..(f + 1) * n]) {
                if !(h.is_none() || h.frag() == g) {
                    *d = (p - obs.points[h.obs()]).norm();
                }
            }
        }
    };
    // The sums `(s, top)` with marker i's checks at frame f (observation k, distances `dist` to each marker's
    // holder) added on, one by one (`top` on the bounds only), in a loop made for the template's kind and the
    // grading: tested per pair, they were a sixth of its instructions.
    let add_frame = |holder: &[Held],
                     dist: &[f64],
                     f: usize,
                     k: usize,
                     i: usize,
                     sharp: bool,
                     (mut s, mut top): (f64, f64)|
     -> (f64, f64) {
        (s, top) = if sharp {
            frame_pairs::<true>(&near[i], dist, (s, top))
        } else {
            frame_pairs::<false>(&near[i], dist, (s, top))
        };
        let (cs, ct) = chiral(holder, f, &obs.points[k], i);
        (s + cs, if sharp { top } else { top + ct })
    };
    // The score from the picked frame `from.0` on, added to the sums `from.1` and `from.2` of the frames before it.
    let quick_raw = |holder: &[Held],
                     stamp: &Stamps,
                     g: usize,
                     i: usize,
                     frames: usize,
                     sharp: bool,
                     from: (usize, f64, f64)|
     -> (f64, f64) {
        let (skip, step) = quick_step(g, frames);
        let list = &samples[g];
        let picked = (skip..list.len()).step_by(step);
        // The one-frame and the four-frame scores' rows kept apart: a visit asks for both in turn.
        let mut rows = rows[usize::from(frames == 1)].borrow_mut();
        let (done, mut s, mut top) = from;
        let fresh = (rows.fragment, rows.frames, rows.stamp) != (g, frames, stamp.quick(g, frames));
        if fresh && !sharp {
            // The score on the bounds is asked for one name per visit, g's own, and decides whether the visit
            // goes on: its few distances are taken as they are needed (the same norms), and the rows are made
            // only for the names scored after it, when there are any.
            for x in picked.skip(done) {
                let (f, k) = list[x];
                let p = obs.points[k];
                for pair in &near[i] {
                    let h = holder[f * n + pair.other];
                    if h.is_none() || h.frag() == g {
                        continue;
                    }
                    s += pair_score_with(pair, (p - obs.points[h.obs()]).norm(), sharp);
                    top += pair.weight;
                }
                let (cs, ct) = chiral(holder, f, &p, i);
                s += cs;
                top += ct;
            }
            return (s, top);
        }
        if fresh {
            fill_rows(holder, g, frames, stamp.quick(g, frames), &mut rows);
        }
        for x in done..rows.picked {
            let (f, k) = list[skip + x * step];
            (s, top) = add_frame(
                holder,
                &rows.dist[x * n..(x + 1) * n],
                f,
                k,
                i,
                sharp,
                (s, top),
            );
        }
        (s, top)
    };
    // The quick scores asked for again and again (each fragment's for every name at each visit, a holder's for
    // every name in each chain), kept until a move writes `holder` in a frame they read: a quick score reads it
    // only in the frames of g's picked samples, and a move writes it only in the frames of the fragments it
    // renames, so an entry none of whose frames are theirs is still exact. An entry is valid while its stamp
    // equals its fragment's for the frames it reads (`stamps`), which a move bumps when it writes one of them.
    // (Bumped for any move of a fragment whose span met g's, a tenth of the scores were made again for nothing.)
    // The three uses are (1 frame, sharp), (4, sharp) and (4, on the bounds).
    let mut stamps = Stamps {
        first: vec![1; nf],
        four: vec![1; nf],
        all: vec![1; nf],
    };
    // 24 bytes an entry: a very long raw capture (tens of thousands of ghost fragments) goes without the cache
    // rather than take hundreds of megabytes; the scores are the same either way.
    let cached = 3 * nf * n <= QUICK_CACHE_ENTRIES;
    let quick_cache: Vec<std::cell::Cell<(u32, f64, f64)>> =
        vec![std::cell::Cell::new((0, 0.0, 0.0)); if cached { 3 * nf * n } else { 0 }];
    let quick_at = |holder: &[Held],
                    stamp: &Stamps,
                    g: usize,
                    i: usize,
                    frames: usize,
                    sharp: bool|
     -> (f64, f64) {
        let variant = match (frames, sharp) {
            (1, true) => 0,
            (4, true) => 1,
            (4, false) => 2,
            _ => return quick_raw(holder, stamp, g, i, frames, sharp, (0, 0.0, 0.0)),
        };
        if !cached {
            return quick_raw(holder, stamp, g, i, frames, sharp, (0, 0.0, 0.0));
        }
        let entry = &quick_cache[(variant * nf + g) * n + i];
        let (st, s, top) = entry.get();
        let now = stamp.quick(g, frames);
        if st == now {
            return (s, top);
        }
        // The one-frame score reads the first sample, and so does the four-frame one when the remainder leaves it
        // first: then the four-frame sums start where the one-frame ones stop (the same terms added in the same
        // order from the same zeros, so the same bits), and a fragment's best names, scored on one frame and then
        // on four, have their first frame scored once.
        let mut from = (0, 0.0, 0.0);
        if variant == 1 && !samples[g].is_empty() && quick_step(g, 4).0 == 0 {
            let (st, s, top) = quick_cache[g * n + i].get();
            if st == stamp.first[g] {
                from = (1, s, top);
            }
        }
        let (s, top) = quick_raw(holder, stamp, g, i, frames, sharp, from);
        entry.set((now, s, top));
        (s, top)
    };
    let quick = |holder: &[Held], stamp: &Stamps, g: usize, i: usize| {
        quick_at(holder, stamp, g, i, 4, true)
    };
    // `quick(..).0`, or `None` once it is sure to be below `floor`: then the score is not kept, but that it is
    // below `floor` is (`quick_below`, with the stamp, as the score would be), and a later ask with a floor no
    // lower is answered from it. The same sums as `quick_at`'s (the same head start from the one-frame score, the
    // same rows, the same terms in the same order, so the same score when it is made), given up frame by frame:
    // the frames after the one at hand can add at most `most_frame` each. The floor is taken low by a part in 10⁹
    // of the sums' and the floor's sizes, far more than their rounding (a part in 10¹⁵ a term); a NaN sum is never
    // given up. Most of the names a chain asks for score far below the best two, or below zero, after a few checks
    // of their first frame.
    let quick_below: Vec<std::cell::Cell<(u32, f64)>> =
        vec![std::cell::Cell::new((0, 0.0)); if cached { nf * n } else { 0 }];
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let quick_above = |holder: &[Held], stamp: &Stamps, g: usize, i: usize, floor: f64| {
        if !cached {
            return Some(quick(holder, stamp, g, i).0);
        }
        let entry = &quick_cache[(nf + g) * n + i];
        let (st, s, _) = entry.get();
        let now = stamp.four[g];
        if st == now {
            return Some(s);
        }
        let below = &quick_below[g * n + i];
        let (bt, under) = below.get();
        if bt == now && under <= floor {
            return None;
        }
        let asked = floor;
        let (mut done, mut s, top) = (0, 0.0, 0.0);
        if !samples[g].is_empty() && quick_step(g, 4).0 == 0 {
            let (st, s1, top1) = quick_cache[g * n + i].get();
            if st == stamp.first[g] {
                (done, s) = (1, s1);
                debug_assert_eq!(top1, 0.0);
            }
        }
        let (skip, step) = quick_step(g, 4);
        let list = &samples[g];
        let mut rows = rows[0].borrow_mut();
        if (rows.fragment, rows.frames, rows.stamp) != (g, 4, now) {
            fill_rows(holder, g, 4, now, &mut rows);
        }
        let picked = rows.picked;
        let floor = floor - 1e-9 * (picked as f64 * bound_scale[i] + floor.abs());
        for x in done..picked {
            let (f, k) = list[skip + x * step];
            let floor = floor - (picked - 1 - x) as f64 * most_frame[i];
            let dist = &rows.dist[x * n..(x + 1) * n];
            match sharp_pairs_above(&near[i], dist, s, floor) {
                Some(t) if !(t + most_chiral[i] < floor) => s = t,
                _ => {
                    below.set((now, asked));
                    return None;
                }
            }
            s += chiral(holder, f, &obs.points[k], i).0;
        }
        entry.set((now, s, top));
        Some(s)
    };
    // The positive quick scores of fragment g as each of `names`, in their order, into `out`, but for those sure
    // to be below the `keep` best listed so far (or at most 0 while fewer are): of what is listed the best `keep`
    // (by `best_first`, or the greatest) are those of all the positive scores, where `keep` will be taken. (Each
    // score left out has `keep` listed numerically above it, or is not positive.)
    let positive_quick = |holder: &[Held],
                          stamp: &Stamps,
                          g: usize,
                          names: &mut dyn Iterator<Item = usize>,
                          keep: usize,
                          out: &mut Vec<(f64, usize)>| {
        out.clear();
        // The best `keep` (at most 2) listed, highest first.
        let mut top = [f64::NEG_INFINITY; 2];
        let keep = keep.clamp(1, 2);
        for c in names {
            let floor = if top[keep - 1] > 0.0 {
                top[keep - 1]
            } else {
                0.0
            };
            let Some(s) = quick_above(holder, stamp, g, c, floor).filter(|&s| s > 0.0) else {
                continue;
            };
            out.push((s, c));
            if s > top[0] {
                top = [s, top[0]];
            } else if s > top[1] {
                top[1] = s;
            }
        }
    };
    // The one-frame quick scores of g as every name but `skip`, in name order, into `out`: `quick_at(.., 1, true)`
    // for each, in one loop over the one frame's row rather than a call and a look at the rows per name (the
    // same terms from the same zeros, so the same scores).
    let quick_one_frame = |holder: &[Held],
                           stamp: &Stamps,
                           g: usize,
                           skip: Option<u32>,
                           out: &mut Vec<(f64, usize)>| {
        let mut rows = rows[1].borrow_mut();
        for i in (0..n).filter(|&i| Some(i as u32) != skip) {
            let entry = quick_cache.get(g * n + i);
            if let Some((st, s, _)) = entry.map(std::cell::Cell::get)
                && st == stamp.first[g]
            {
                out.push((s, i));
                continue;
            }
            let (s, top) = match samples[g].first() {
                None => (0.0, 0.0),
                Some(&(f, k)) => {
                    if (rows.fragment, rows.frames, rows.stamp) != (g, 1, stamp.first[g]) {
                        fill_rows(holder, g, 1, stamp.first[g], &mut rows);
                    }
                    add_frame(holder, &rows.dist[..n], f, k, i, true, (0.0, 0.0))
                }
            };
            if let Some(e) = entry {
                e.set((stamp.first[g], s, top));
            }
            out.push((s, i));
        }
    };
    // `local` before a move, from kept checks. Every move of a visit is scored against the same state, and a
    // fragment is in the moves of many visits (g in all of its own, a long holder in those of each fragment beside
    // it), so each fragment's checks under its name are kept: the value each adds, in `local`'s order, and the
    // fragment it is made against (its value counts half when that fragment is in the move too), or none for a
    // frame's orientation checks. Summed again in the same order they give `local`'s score to the bit; when none is
    // against another fragment of the move, that sum is the one made when they were kept. A fragment's checks read
    // what its quick scores read (`holder` in its samples' frames, and its name), so they stay exact while its
    // stamp does. Scattered reads of `holder`, the points and the fragment ids, a root and the grading per check
    // were half of the whole search on the tennis serve.
    let mut kept: Vec<Kept> = vec![Kept::default(); nf];
    // Room for the terms of every fragment named now, once each (a term per pair and one per frame's orientation
    // checks): grown from empty, the arena was copied over a dozen times a trial, 2 M instructions of 40 M.
    let room: usize = (0..nf)
        .filter_map(|g| Some(samples[g].len() * (near[names[g]? as usize].len() + 1)))
        .sum();
    let mut kept_terms: Vec<(f64, u32)> = Vec::with_capacity(room.min(KEPT_TERMS));
    let mut kept_against: Vec<u32> = Vec::new();
    let mut epoch: u32 = 1;
    // The fragments already in the list being made: `seen[x] == fills` (a lookup per check instead of a scan).
    let mut seen: Vec<u32> = vec![0; nf];
    let mut fills: u32 = 0;
    let mut before_score = |holder: &[Held],
                            names: &[Option<u32>],
                            set: &[usize],
                            member: &[bool],
                            stamp: &Stamps|
     -> f64 {
        let mut total = 0.0;
        for &c in set {
            let Some(i) = names[c].map(|x| x as usize) else {
                continue;
            };
            let e = kept[c];
            let s = if e.epoch == epoch && e.stamp == stamp.all[c] {
                let against = &kept_against[e.against.0..e.against.1];
                // Which of them are in the move, as bits when they are 64 at most.
                let mask = (against.len() <= 64).then(|| {
                    against
                        .iter()
                        .enumerate()
                        .fold(0u64, |m, (j, &x)| m | (u64::from(member[x as usize]) << j))
                });
                let halved = match mask {
                    Some(m) => m != 0,
                    None => against.iter().any(|&x| member[x as usize]),
                };
                if !halved {
                    e.alone
                } else if let Some(&(_, s)) = mask.and_then(|m| e.halves.iter().find(|h| h.0 == m))
                {
                    s
                } else {
                    let mut s = 0.0;
                    for &(v, fh) in &kept_terms[e.terms.0..e.terms.1] {
                        s += if fh != u32::MAX && member[fh as usize] {
                            0.5 * v
                        } else {
                            v
                        };
                    }
                    if let Some(m) = mask {
                        kept[c].halves = [(m, s), e.halves[0]];
                    }
                    s
                }
            } else {
                // `local_one`'s loop, keeping its terms on the way.
                if kept_terms.len() >= KEPT_TERMS {
                    kept_terms.clear();
                    kept_against.clear();
                    epoch += 1;
                }
                if fills == u32::MAX {
                    seen.iter_mut().for_each(|x| *x = 0);
                    fills = 0;
                }
                fills += 1;
                let (start, from) = (kept_terms.len(), kept_against.len());
                let keep = Keep {
                    near: &near[i],
                    samples: &samples[c],
                    holder,
                    n,
                    points: &obs.points,
                    c,
                    member,
                };
                let (s, alone) = keep.terms(
                    &mut seen,
                    fills,
                    &mut kept_terms,
                    &mut kept_against,
                    |f, p| chiral(holder, f, p, i).0,
                );
                kept[c] = Kept {
                    stamp: stamp.all[c],
                    epoch,
                    terms: (start, kept_terms.len()),
                    against: (from, kept_against.len()),
                    alone,
                    halves: [(0, 0.0); 2],
                };
                s
            };
            total += s * sample_weight[c];
        }
        total
    };
    // Whether name d is free over fragment o's whole life once the fragments `vacating` give up theirs.
    let free_over = |holder: &[Held], o: usize, d: usize, vacating: &[usize]| {
        frag_obs[o].iter().all(|&(f, _)| {
            let x = holder[f * n + d];
            x.is_none() || vacating.contains(&x.frag())
        })
    };
    let set_name = |holder: &mut [Held], names: &mut [Option<u32>], g: usize, to: Option<u32>| {
        if let Some(i) = names[g] {
            for &(f, k) in &frag_obs[g] {
                if holder[f * n + i as usize].obs() == k {
                    holder[f * n + i as usize] = NONE;
                }
            }
        }
        names[g] = to;
        if let Some(i) = to {
            for &(f, k) in &frag_obs[g] {
                holder[f * n + i as usize] = Held {
                    obs: k as u32,
                    frag: g as u32,
                };
            }
        }
    };
    // Fragment g renamed `to` in one pass over its life: its slot under its old name cleared where it still holds
    // it, then its slot under the new one written, frame by frame. A move's fragments renamed one after another so
    // end where `set_name` over them all twice (every old name cleared, then every new one written) ends, since a
    // move names no marker twice in a frame, nor did the state before it: a slot a fragment of the move held
    // before is written by that one fragment only (and a clear takes only a slot its own fragment still holds),
    // and a slot one of them holds after is written by that one only; every other slot is cleared by the
    // fragment that held it before, or left. The same holds back again, from the state after to the one before.
    // Half the passes over the move's lives, each scored move done and undone.
    let rename = |holder: &mut [Held], names: &mut [Option<u32>], g: usize, to: Option<u32>| {
        let from = names[g].map(|i| i as usize);
        let to_i = to.map(|i| i as usize);
        for &(f, k) in &frag_obs[g] {
            if let Some(i) = from
                && holder[f * n + i].obs() == k
            {
                holder[f * n + i] = NONE;
            }
            if let Some(j) = to_i {
                holder[f * n + j] = Held {
                    obs: k as u32,
                    frag: g as u32,
                };
            }
        }
        names[g] = to;
    };
    let mirrors = mirror_images(model);
    let mut order: Vec<usize> = (0..nf).filter(|&g| !frag_obs[g].is_empty()).collect();
    order.sort_by(|&a, &b| frag_obs[b].len().cmp(&frag_obs[a].len()).then(a.cmp(&b)));
    let mut moves = 0;
    let mut quick_scores: Vec<(f64, usize)> = Vec::with_capacity(n);
    // The best `candidates` quick scores made so far at a visit, highest first.
    let mut tried_best: Vec<f64> = Vec::with_capacity(opts.candidates + 2);
    let span: Vec<(usize, usize)> = frag_obs
        .iter()
        .map(|l| (l.first().map_or(0, |x| x.0), l.last().map_or(0, |x| x.0)))
        .collect();
    // Fragments worth a visit: all at first, then those sharing frames with a fragment that changed.
    // (`written[f] == mark`: frame f was written by the last move.)
    let mut written: Vec<u32> = vec![0; frames];
    let mut mark: u32 = 0;
    let mut visit = vec![true; nf];
    let mut changed: Vec<usize> = Vec::new();
    // Scratch of `consider`, kept across calls: the moved fragments, their names before, and their flags.
    let (mut set, mut old): (Vec<usize>, Move) = (Vec::new(), Vec::new());
    let mut member = vec![false; nf];
    // Each fragment's part of `local` after a move (and its stamp then), by the move's fragments and names in id
    // order: the same move is scored at the visit of each fragment in it (a mirror move of a whole segment, over
    // the fragments of most of the trial, once for each of them). A fragment's part reads its name, the move's
    // membership and `holder` in its samples' frames only; there the state after the move is the state before it
    // (the same while the fragment's `all` stamp is) with the move's renames written in, so
    // with the same move and the same stamp it is the same number, and summed again in the move's order `local`
    // is the same to the bit.
    let mut after_kept: AfterKept = AfterKept::default();
    let mut parts: Vec<(u32, Option<f64>)> = Vec::new();
    let mut sorted: Move = Vec::new();
    // The fragments found so far in the stretch of a mirror move (a lookup per frame and name instead of a scan).
    let mut in_stretch = vec![false; nf];
    for _ in 0..opts.sweeps {
        let mut moved = 0;
        changed.clear();
        for &g in &order {
            if !visit[g] {
                continue;
            }
            let a = names[g];
            // A name that (nearly) every pair check confirms is left alone. Confirmed on the bounds, not on the
            // calibration's spread: under it even right names score well under their checks' full weight, and
            // searching every fragment again costs a third more time for nothing (seeds 1-3 the same or better).
            if let Some(i) = a {
                let (s, top) = quick_at(&holder, &stamps, g, i as usize, 4, false);
                if top > 0.0 && s >= 0.9 * top {
                    continue;
                }
            }
            // Candidate names: the best few by the quick score, among the best by one frame's.
            quick_scores.clear();
            quick_one_frame(&holder, &stamps, g, a, &mut quick_scores);
            best_first(&mut quick_scores, 2 * opts.candidates);
            // Only the first `candidates` of them, sorted, are tried, and none from the first at most 0 on: a score
            // sure to be below the `candidates`-th best made so far, or below 0, is never reached, and is put last
            // (the others keep their order, the stable sort's).
            tried_best.clear();
            tried_best.resize(opts.candidates.max(1), f64::NEG_INFINITY);
            for q in quick_scores.iter_mut() {
                let last = tried_best[tried_best.len() - 1];
                let floor = if last > 0.0 { last } else { 0.0 };
                q.0 = quick_above(&holder, &stamps, g, q.1, floor).unwrap_or(f64::NEG_INFINITY);
                if q.0 > last {
                    let at = tried_best.partition_point(|&b| b >= q.0);
                    tried_best.insert(at, q.0);
                    tried_best.pop();
                }
            }
            quick_scores.sort_by(|x, y| y.0.total_cmp(&x.0));
            let mut best: Option<(f64, Move)> = None;
            // What a move must gain to be made.
            let least = opts.min_gain * frag_obs[g].len().max(1) as f64;
            let mut consider = |holder: &mut [Held], names: &mut [Option<u32>], change: Move| {
                set.clear();
                set.extend(change.iter().map(|c| c.0));
                for &c in set.iter() {
                    member[c] = true;
                }
                let before = before_score(holder, names, &set, &member, &stamps);
                // A move is made only when it gains more than `least` and than every move scored before it at the
                // visit (the first of equal gains kept): one sure to gain no more than both the best so far and
                // `least` changes neither which move is made nor whether one is, and is not scored after (its
                // fragments renamed over their lives and all their checks made again). Each renamed fragment's
                // part is at most `most_frame` of its new name per sample (a check, halved or not, scores at most
                // its weight, an orientation check its agree), so the move gains at most `most` − `before` (a
                // part in 10⁹ added against rounding; a NaN `before` or an unbounded name, ∞, skips nothing, and a
                // bounded name's checks score finite values). Most moves scored at a visit lose by far.
                let most: f64 = change
                    .iter()
                    .filter_map(|&(c, to)| {
                        Some(samples[c].len() as f64 * most_frame[to? as usize] * sample_weight[c])
                    })
                    .sum();
                let floor = best.as_ref().map_or(least, |b| b.0.max(least));
                if most + 1e-9 * (most.abs() + before.abs()) - before <= floor {
                    for &c in set.iter() {
                        member[c] = false;
                    }
                    return;
                }
                // A move that only takes names away (g's own un-naming) leaves its fragments nothing to score:
                // `local` would add no term to its 0.0, so it is not made and undone over their whole lives.
                let after = if change.iter().all(|c| c.1.is_none()) {
                    0.0
                } else {
                    // `local` after the move, each fragment's part kept from the last time this same move was
                    // scored when the fragment's stamp is still the same, summed again in the move's order.
                    // The parts are kept by the move's fragments in id order: a fragment's part does not depend
                    // on the order the move lists them in (each visit lists a mirror move's from its own
                    // fragment outwards), only their sum does, which is taken in the move's order.
                    let keep = change.len() >= KEPT_MOVE_SIZE;
                    sorted.clear();
                    if keep {
                        sorted.extend_from_slice(&change);
                        sorted.sort_unstable();
                    } else {
                        sorted.extend(change.iter().map(|&(c, _)| (c, None)));
                    }
                    let at = |c: usize| {
                        if keep {
                            sorted.binary_search_by_key(&c, |x| x.0).unwrap_or(0)
                        } else {
                            set.iter().position(|&x| x == c).unwrap_or(0)
                        }
                    };
                    let known = if keep { after_kept.get(&sorted) } else { None };
                    let still =
                        |x: usize| known.is_some_and(|parts| parts[x].0 == stamps.all[sorted[x].0]);
                    parts.clear();
                    if let Some(kept) = known
                        && (0..sorted.len()).all(still)
                    {
                        parts.extend_from_slice(kept);
                    } else {
                        old.clear();
                        old.extend(set.iter().map(|&c| (c, names[c])));
                        for &(c, to) in &change {
                            rename(holder, names, c, to);
                        }
                        for (x, &(c, _)) in sorted.iter().enumerate() {
                            let part = match known {
                                Some(kept) if still(x) => kept[x].1,
                                _ => local_one(holder, names, c, &member),
                            };
                            parts.push((stamps.all[c], part));
                        }
                        for &(c, to) in old.iter() {
                            rename(holder, names, c, to);
                        }
                        if keep {
                            if after_kept.len() >= KEPT_MOVES {
                                after_kept.clear();
                            }
                            after_kept.insert(sorted.clone(), parts.clone());
                        }
                    }
                    let mut total = 0.0;
                    for &c in set.iter() {
                        if let Some(s) = parts[at(c)].1 {
                            total += s * sample_weight[c];
                        }
                    }
                    total
                };
                for &c in set.iter() {
                    member[c] = false;
                }
                let gain = after - before;
                if best.as_ref().is_none_or(|b| gain > b.0) {
                    best = Some((gain, change));
                }
            };
            if a.is_some() {
                consider(&mut holder, names, vec![(g, None)]);
            }
            // The mirror image of g's whole segment: every fragment holding one of its swapped names, from g's
            // life outwards until no fragment holding one reaches beyond the stretch, takes the mirror name.
            if let Some(perm) = a
                .and_then(|i| model.segment_of[i as usize])
                .and_then(|s| mirrors[s].as_ref())
            {
                let (mut lo, mut hi) = span[g];
                let mut set: Vec<usize> = vec![g];
                in_stretch[g] = true;
                // Frames already searched for holders; the stretch grows to cover every holder found.
                let mut scanned: Option<(usize, usize)> = None;
                while scanned != Some((lo, hi)) {
                    // The frames not searched yet, in order: those before the searched ones, then those after.
                    let (first, then) = match scanned {
                        None => (lo..hi + 1, 0..0),
                        Some((a, b)) => (lo..a, b + 1..hi + 1),
                    };
                    for f in first.chain(then) {
                        for &(k, _) in perm {
                            let h = holder[f * n + k];
                            if !h.is_none() && !in_stretch[h.frag()] {
                                in_stretch[h.frag()] = true;
                                set.push(h.frag());
                            }
                        }
                    }
                    scanned = Some((lo, hi));
                    for &c in &set {
                        lo = lo.min(span[c].0);
                        hi = hi.max(span[c].1);
                    }
                }
                for &c in &set {
                    in_stretch[c] = false;
                }
                let change: Move = set
                    .iter()
                    .filter_map(|&c| {
                        let k = names[c]? as usize;
                        perm.iter()
                            .find(|x| x.0 == k)
                            .map(|x| (c, Some(x.1 as u32)))
                    })
                    .collect();
                if change.len() >= 2 {
                    consider(&mut holder, names, change);
                }
            }
            for &(q, b) in quick_scores.iter().take(opts.candidates) {
                if q <= 0.0 {
                    break;
                }
                // Who holds b during g's life.
                let mut holders: Vec<usize> = Vec::new();
                for &(f, _) in &frag_obs[g] {
                    let h = holder[f * n + b];
                    if !h.is_none() && !holders.contains(&h.frag()) {
                        holders.push(h.frag());
                    }
                }
                let mut change: Move = vec![(g, Some(b as u32))];
                change.extend(holders.iter().map(|&h| (h, None)));
                consider(&mut holder, names, change.clone());
                // With several holders (g outlives each fragment of the marker it should be), they may all move
                // on to one name c together, the best of the longest holder's, and whoever holds c during their
                // lives to g's old name, or to a name free over all of theirs, or to none: a cycle of three
                // names that tracking kept up across fragments.
                if holders.len() >= 2 {
                    let longest = *holders
                        .iter()
                        .max_by_key(|&&h| frag_obs[h].len())
                        .unwrap_or(&holders[0]);
                    let mut own: Vec<(f64, usize)> = Vec::new();
                    positive_quick(
                        &holder,
                        &stamps,
                        longest,
                        &mut (0..n).filter(|&c| c != b && Some(c as u32) != a),
                        2,
                        &mut own,
                    );
                    best_first(&mut own, 2);
                    for &(_, c) in &own {
                        let mut change: Move = vec![(g, Some(b as u32))];
                        change.extend(holders.iter().map(|&h| (h, Some(c as u32))));
                        let mut displaced: Vec<usize> = Vec::new();
                        for &h in &holders {
                            for &(f, _) in &frag_obs[h] {
                                let o = holder[f * n + c];
                                if !o.is_none()
                                    && o.frag() != g
                                    && !holders.contains(&o.frag())
                                    && !displaced.contains(&o.frag())
                                {
                                    displaced.push(o.frag());
                                }
                            }
                        }
                        let free_for_all =
                            |d: usize| displaced.iter().all(|&o| free_over(&holder, o, d, &[g]));
                        let then: Option<u32> =
                            match displaced.iter().max_by_key(|&&o| frag_obs[o].len()) {
                                None => None,
                                Some(&o) => a
                                    .map(|x| x as usize)
                                    .into_iter()
                                    .chain(
                                        (0..n)
                                            .filter(|&d| d != b && d != c)
                                            .map(|d| (quick(&holder, &stamps, o, d).0, d))
                                            .filter(|x| x.0 > 0.0)
                                            .max_by(|x, y| x.0.total_cmp(&y.0))
                                            .map(|x| x.1),
                                    )
                                    .find(|&d| d != b && d != c && free_for_all(d))
                                    .map(|d| d as u32),
                            };
                        change.extend(displaced.iter().map(|&o| (o, then)));
                        consider(&mut holder, names, change);
                    }
                }
                // The chain: the one holder takes another name c, g's old one or one of its own best, and
                // whoever holds c during the holder's life gives it up (a cycle of three names shifted along a
                // foot needs this; g's old name makes it a plain exchange).
                if let [h] = holders.as_slice() {
                    let h = *h;
                    let mut next: Vec<usize> = a.map(|x| x as usize).into_iter().collect();
                    let mut own: Vec<(f64, usize)> = Vec::new();
                    positive_quick(
                        &holder,
                        &stamps,
                        h,
                        &mut (0..n).filter(|&c| {
                            c != b && Some(c as u32) != a && Some(c as u32) != names[h]
                        }),
                        2,
                        &mut own,
                    );
                    best_first(&mut own, 2);
                    next.extend(own.iter().map(|x| x.1));
                    for c in next {
                        let mut change: Move = vec![(g, Some(b as u32)), (h, Some(c as u32))];
                        for &(f, _) in &frag_obs[h] {
                            let o = holder[f * n + c];
                            if !o.is_none()
                                && o.frag() != g
                                && !change.iter().any(|x| x.0 == o.frag())
                            {
                                change.push((o.frag(), None));
                            }
                        }
                        // One fragment displaced at the end of the chain may take a name free over its whole
                        // life (the third name of the cycle, which no one holds while the first is unnamed).
                        let last = match change.as_slice() {
                            [_, _, (o, None)] => Some(*o),
                            _ => None,
                        };
                        consider(&mut holder, names, change.clone());
                        if let Some(o) = last {
                            let freed = |d: usize| free_over(&holder, o, d, &[g, h]);
                            let best_free = (0..n)
                                .filter(|&d| d != b && d != c && Some(d as u32) != names[o])
                                .filter(|&d| freed(d))
                                .map(|d| (quick(&holder, &stamps, o, d).0, d))
                                .filter(|x| x.0 > 0.0)
                                .max_by(|x, y| x.0.total_cmp(&y.0));
                            if let Some((_, d)) = best_free {
                                change[2].1 = Some(d as u32);
                                consider(&mut holder, names, change);
                            }
                        }
                    }
                }
            }
            if let Some((gain, change)) = best
                && gain > least
            {
                for &(c, _) in &change {
                    set_name(&mut holder, names, c, None);
                }
                for &(c, to) in &change {
                    set_name(&mut holder, names, c, to);
                }
                changed.extend(change.iter().map(|c| c.0));
                moved += 1;
                // The frames the move wrote, then the stamps of each fragment reading one of them (only a fragment
                // whose span meets a renamed one's can).
                mark += 1;
                for &(c, _) in &change {
                    for &(f, _) in &frag_obs[c] {
                        written[f] = mark;
                    }
                }
                let hit = |&(f, _): &(usize, usize)| written[f] == mark;
                for x in 0..nf {
                    if !change
                        .iter()
                        .any(|&(c, _)| span[c].0 <= span[x].1 && span[x].0 <= span[c].1)
                    {
                        continue;
                    }
                    let list = &samples[x];
                    if list.first().is_some_and(hit) {
                        stamps.first[x] += 1;
                    }
                    let (skip, step) = four[x];
                    if list.iter().skip(skip).step_by(step).any(hit) {
                        stamps.four[x] += 1;
                    }
                    if list.iter().any(hit) {
                        stamps.all[x] += 1;
                    }
                }
            }
        }
        moves += moved;
        if moved == 0 {
            break;
        }
        for (g, v) in visit.iter_mut().enumerate() {
            *v = changed
                .iter()
                .any(|&c| span[c].0 <= span[g].1 && span[g].0 <= span[c].1);
        }
    }
    moves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{CalibrateOptions, calibrate};
    use crate::synthetic::{TurningOptions, labelled_turning_figure};

    /// Every column of a labelled trial as one fragment.
    fn fragments_of(trial: &trial::Trial) -> Observations {
        Observations::one_fragment_per_column(trial)
    }

    /// A small linear congruential generator for the tests' shuffled inputs (the same numbers every run).
    fn lcg(mut seed: u64) -> impl FnMut() -> usize {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize
        }
    }

    #[test]
    fn best_first_keeps_what_a_full_sort_keeps() {
        // Lists in name order with ties, both zeros, infinities and NaNs, against a stable sort and a cut.
        let mut next = lcg(7);
        let values = [
            -3.0,
            -0.0,
            0.0,
            0.5,
            0.5,
            1.25,
            2.0,
            -1.0,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        let bits = |l: &[(f64, usize)]| l.iter().map(|x| (x.0.to_bits(), x.1)).collect::<Vec<_>>();
        for len in 0..50 {
            for keep in [0, 1, 2, 3, 8, 60] {
                let list: Vec<(f64, usize)> = (0..len)
                    .map(|i| (values[next() % values.len()], i))
                    .collect();
                let mut expected = list.clone();
                expected.sort_by(|x, y| y.0.total_cmp(&x.0));
                expected.truncate(keep);
                let mut got = list;
                best_first(&mut got, keep);
                assert_eq!(bits(&got), bits(&expected), "len {len}, keep {keep}");
            }
        }
    }

    #[test]
    fn median_near_decides_as_the_selected_median() {
        // Samples with repeats, both zeros, infinities and a NaN, around a mean, against the median selected.
        let mut next = lcg(11);
        let values = [
            0.0,
            -0.0,
            88.0,
            93.0,
            94.999,
            95.0,
            100.0,
            105.0,
            105.001,
            120.0,
            f64::INFINITY,
            f64::NAN,
        ];
        for len in 1..40 {
            for _ in 0..20 {
                let d: Vec<f64> = (0..len).map(|_| values[next() % values.len()]).collect();
                for (mean, sd) in [(100.0, 0.0), (100.0, 1e-9), (90.0, 3.0), (0.0, 0.5)] {
                    let mut sorted = d.clone();
                    let m = *sorted.select_nth_unstable_by(len / 2, f64::total_cmp).1;
                    let expected = (m - mean).abs() <= sd + TRUST_MM;
                    assert_eq!(median_near(&d, mean, sd), expected, "{d:?} {mean} {sd}");
                }
            }
        }
    }

    #[test]
    fn a_mirror_image_fails_every_orientation_check() {
        // The built-in set's pose alone, as a standing template knows it.
        let mut template = crate::template::Template::paper14();
        template.distances.clear();
        let model = BodyModel::new(&template);
        assert!(!model.dynamic);
        let tetra = tetrahedra(&model);
        let checks: usize = tetra.iter().map(Vec::len).sum();
        assert!(checks >= 14, "{checks} orientation checks");
        let r = &model.reference;
        // The same pose reflected left for right (y → −y): every pair distance is the same.
        let mirror: Vec<nalgebra::Point3<f64>> = r
            .iter()
            .map(|p| nalgebra::Point3::new(p.x, -p.y, p.z))
            .collect();
        for (i, list) in tetra.iter().enumerate() {
            for t in list {
                assert_eq!(t.agrees(&r[i], &r[t.a], &r[t.b], &r[t.c]), Some(true));
                let m = |k: usize| &mirror[k];
                assert_eq!(t.agrees(m(i), m(t.a), m(t.b), m(t.c)), Some(false));
            }
        }
        // Counted over a labelling as a boot gives it: every check of the pose agrees, every one of its mirror
        // image is flipped, and a marker left out takes its checks with it.
        let pose: Vec<_> = r.iter().copied().map(Some).collect();
        assert_eq!(orientation_of(&model, &pose), (checks, 0));
        let mut mirrored: Vec<_> = mirror.iter().copied().map(Some).collect();
        assert_eq!(orientation_of(&model, &mirrored), (0, checks));
        mirrored[0] = None;
        let (agree, flipped) = orientation_of(&model, &mirrored);
        assert_eq!(agree, 0);
        assert!(flipped < checks);
    }

    #[test]
    fn a_left_right_symmetric_segment_knows_its_mirror_names() {
        let model = BodyModel::new(&crate::template::Template::paper14());
        let mirrors = mirror_images(&model);
        let name = |i: usize| model.names[i].as_str();
        // The trunk (LSHO, RSHO, CLAD) is symmetric about the sagittal plane: the shoulders swap, CLAD stays.
        let trunk = model
            .segments
            .iter()
            .position(|s| s.iter().any(|&i| name(i) == "CLAD"))
            .expect("trunk segment");
        let perm = mirrors[trunk].as_ref().expect("the trunk is symmetric");
        let mut swapped: Vec<(&str, &str)> =
            perm.iter().map(|&(k, j)| (name(k), name(j))).collect();
        swapped.sort_unstable();
        assert_eq!(swapped, [("LSHO", "RSHO"), ("RSHO", "LSHO")]);
    }

    /// The turning figure with its limbs swinging 45°, unoccluded, and the model of its own calibration.
    fn swinging_figure() -> (trial::Trial, BodyModel) {
        let trial = labelled_turning_figure(&TurningOptions {
            occlusion: 0.0,
            swing_deg: 45.0,
            ..TurningOptions::default()
        });
        let template = calibrate(&trial, &CalibrateOptions::default()).expect("calibrates");
        (trial, BodyModel::new(&template))
    }

    #[test]
    fn a_wrong_name_blocking_the_right_fragment_is_undone() {
        let (trial, model) = swinging_figure();
        let obs = fragments_of(&trial);
        let right: Vec<Option<u32>> = (0..trial.markers())
            .map(|t| {
                model
                    .names
                    .iter()
                    .position(|m| *m == trial.labels[t])
                    .map(|i| i as u32)
            })
            .collect();
        // The left shank marker's fragment named as the left ankle, so the ankle's own fragment could not take its name.
        let (shank, ankle) = (
            trial.index_of("LSHN").expect("LSHN"),
            trial.index_of("LANK").expect("LANK"),
        );
        let mut names = right.clone();
        names[shank] = right[ankle];
        names[ankle] = None;
        let moves = improve(&model, &obs, &mut names, &ConsistencyOptions::default());
        assert!(moves >= 1);
        assert_eq!(names, right);
        // A right labelling is left as it is.
        let mut names = right.clone();
        assert_eq!(
            improve(&model, &obs, &mut names, &ConsistencyOptions::default()),
            0
        );
        assert_eq!(names, right);
    }

    #[test]
    fn three_names_shifted_along_a_leg_across_fragments_are_put_back() {
        let (trial, model) = swinging_figure();
        let nt = trial.markers();
        let col = |m: &str| trial.index_of(m).expect("a marker of the figure");
        let (thigh, shank, ankle) = (col("LTHI"), col("LSHN"), col("LANK"));
        // The shank's and the ankle's columns each broken into three fragments (ids after the columns'), the
        // thigh's left whole.
        let mut obs = fragments_of(&trial);
        let third = trial.frames() / 3;
        for f in 0..trial.frames() {
            for k in obs.frame(f) {
                let t = obs.fragment[k] as usize;
                let piece = (f / third).min(2) as u32;
                if t == shank {
                    obs.fragment[k] = nt as u32 + piece;
                } else if t == ankle {
                    obs.fragment[k] = nt as u32 + 3 + piece;
                }
            }
        }
        let id = |m: &str| model.names.iter().position(|x| x == m).map(|i| i as u32);
        let mut right: Vec<Option<u32>> = (0..nt).map(|t| id(&trial.labels[t])).collect();
        right[shank] = None;
        right[ankle] = None;
        right.extend([id("LSHN"); 3]);
        right.extend([id("LANK"); 3]);
        // Tracking's cycle: the shank pieces named as the thigh, the ankle pieces as the shank, the thigh unnamed.
        let mut names = right.clone();
        names[thigh] = None;
        for p in 0..3 {
            names[nt + p] = id("LTHI");
            names[nt + 3 + p] = id("LSHN");
        }
        improve(&model, &obs, &mut names, &ConsistencyOptions::default());
        assert_eq!(names, right);
    }
}
