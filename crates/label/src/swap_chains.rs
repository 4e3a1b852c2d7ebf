//! Two names swapped along chains of fragments.
//!
//! When two nearby markers are lost together (a heel and a toe in a fast turn of the foot, two wrist markers)
//! they can come back with each other's names, and stay swapped over several fragments of each: the occlusions
//! and breaks cut the two markers' trajectories at different frames. Renaming any one fragment alone gives one name
//! twice in some frame, so the moves of [`crate::consistency`], which rename a fragment and the holders it
//! displaces, do not reach it. Swapping the two names on a whole *chain* does: starting from one fragment holding
//! one of the names, every fragment holding either name whose span overlaps a fragment already in the chain. No
//! fragment outside the chain overlaps one inside it under those names, so the swap never names a marker twice in
//! a frame. A swap is kept when the chain's fragments then fit the template's pair distances to the other markers
//! clearly better: most of its checks that failed pass.
//!
//! The bounds are the calibration's range, widened: two markers a few centimetres apart can pass every check
//! under either name. For a template from motion, a chain is also swapped when its distances to the neighbours
//! that tell the pair apart (means several deviations apart) sit at the swapped names' means, not at their own
//! ([`Telling`]): the serve's wrist bar, swapped after both its markers were lost together, passed every bound.
//!
//! With a standing template the checks are each segment's own pairs held close to the static's distances
//! ([`segment_pairs`]), and the pairs tried are a segment's markers: a static measures a rigid cluster to a
//! millimetre, and the boot's tolerance, made for the skin and pose of a whole body, lets a near-equilateral
//! cluster's names fit swapped (HC002D's wrist bar and hand marker).

use crate::boot::BodyModel;
use crate::telling::{deviation, spread};
use crate::tracking::Observations;

/// Options of [`swap_chains`].
#[derive(Debug, Clone, PartialEq)]
pub struct SwapChainOptions {
    /// Frames sampled per fragment for its score, at most.
    pub samples: usize,
    /// The swap must lower the chain's error per check by this much, and to at most half.
    pub margin: f64,
    /// Checks made, at least, under the names as they are and swapped.
    pub min_checks: usize,
    /// Each marker is tried with this many of its nearest template neighbours.
    pub partners: usize,
    /// Passes over all name pairs, at most (each pass after the first only when the one before swapped).
    pub rounds: usize,
}

impl Default for SwapChainOptions {
    fn default() -> Self {
        SwapChainOptions {
            samples: 24,
            margin: 0.1,
            min_checks: 100,
            partners: 6,
            rounds: 3,
        }
    }
}

/// No observation (`holder` keeps observation indices as u32: see [`Observations::holders_u32`]).
const NONE: u32 = u32::MAX;

/// One checked pair: the other marker and the distance bounds (millimetres) with the slack a distance outside
/// them is measured in (as [`crate::consistency`] measures it).
struct Check {
    other: usize,
    lo: f64,
    hi: f64,
    slack: f64,
}

/// One fragment's checks as one marker (see `checked` in [`swap_chains`]), against the holders as they were at
/// the fragment's `stamp`: the errors of those that failed, in the order they were made, with the marker each is
/// against, and how many were made, against each marker and in all.
struct Checked {
    stamp: u32,
    failed: Vec<(usize, f64)>,
    made: usize,
    made_with: Vec<(usize, usize)>,
}

impl Checked {
    /// The error and the checks made against the holders of every marker but `skip` (the other name of the
    /// pair: their distance is the same either way round). The errors are added in the order they were made,
    /// as they were when each score made its own checks; a passing check added nothing there either, so the
    /// sum is the same to the bit.
    fn score(&self, skip: usize) -> (f64, usize) {
        let mut s = 0.0;
        for &(other, e) in &self.failed {
            if other != skip {
                s += e;
            }
        }
        let skipped = self
            .made_with
            .iter()
            .find(|x| x.0 == skip)
            .map_or(0, |x| x.1);
        (s, self.made - skipped)
    }
}

/// The pairs checked for each marker: its neighbours' bounds (`near`, from [`BodyModel::neighbour_pairs`]: the
/// range the calibration saw, widened); in a standing template, its segment's markers (`near` from
/// [`segment_pairs`]) within [`STANDING_MM`] + [`STANDING_SHARE`] of the static's distance.
fn checks(model: &BodyModel, near: &[Vec<(usize, f64, f64)>]) -> Vec<Vec<Check>> {
    let n = model.len();
    near.iter()
        .enumerate()
        .map(|(i, list)| {
            list.iter()
                .map(|&(k, mid, _)| {
                    let (lo, hi) = if model.dynamic {
                        model.bounds[i * n + k]
                    } else {
                        let tol = STANDING_MM + STANDING_SHARE * mid;
                        (mid - tol, mid + tol)
                    };
                    Check {
                        other: k,
                        lo,
                        hi,
                        slack: 5.0 + 0.1 * mid,
                    }
                })
                .collect()
        })
        .collect()
}

/// How far a standing template's pair may be from the static's distance and still pass a check here: millimetres,
/// and a share of the distance. The static measures a rigid cluster's distances to a millimetre; the walk's skin
/// moves them a few: HC002D's wrist bar and hand marker (56, 67 and 62 mm apart walking, 59, 68 and 66 standing)
/// within 3.2 mm, where swapping the bar's two names puts them 8 and 12 mm off. The boot's tolerance (13 mm for
/// these) takes in both.
const STANDING_MM: f64 = 4.0;
const STANDING_SHARE: f64 = 0.03;

/// One neighbour that tells a pair (a, b) apart, for a template from motion: the neighbour, and the mean and
/// standard deviation (millimetres; floored as [`crate::telling::spread`] floors it) of its distance to a and to b.
///
/// The bounds the checks use are the calibration's range widened by 5 mm and a tenth, which two markers a few
/// centimetres apart both fit under either name: the serve's wrist bar (RWRA, RWRB) is 160 and 131 mm from the
/// forearm marker with deviations of 8 and 9 mm, 103 and 115 mm from the hand's (6 and 3 mm), and swapped it
/// passes every check. Its distances' spread tells: swapped, each is 3 to 4 deviations from its mean.
#[derive(Debug, Clone, Copy)]
struct Telling {
    other: usize,
    a: (f64, f64),
    b: (f64, f64),
}

/// A neighbour tells a pair apart when its mean distances to the two differ by this many of the larger deviation.
const TELL_APART: f64 = 2.0;
/// Or by this many of the smaller one: a neighbour rigidly tied to one of the two tells, however loose its tie to
/// the other. In OpenSim's dataWithNaNs (soma, seed 8) LTOE and LMT5 were swapped over frames 218–426; the heel
/// marker LCAL is 237 ± 1.1 mm (3, floored) from LTOE and 217 ± 10.7 from LMT5, under two of the larger deviation
/// apart, and no other neighbour told them (97.77%; 100% with this). Four, not [`TELL_APART`]'s two: two of the
/// smaller deviation also swapped Walking_Hybrid_1_5's shank plate corners wrongly under soma + yaw (98.24 →
/// 97.10%); with four, no run of `samples_sweep.sh 1-3`, `self_runs.sh 1-10`, `standing_runs.sh 1-10` or
/// `one_frame_statics.py 1-10` went down.
const TELL_SHARP: f64 = 4.0;
/// The telling neighbours a pair is checked against, at most: those that tell it apart best (the pass runs over
/// every chain of every pair: with three, the 42-marker trial of `label_once` takes 2.5 % more instructions to
/// label, with all 14 % more).
const TELLS: usize = 3;
/// The telling distances are measured in every third of a fragment's sampled frames (8 of 24): every sixth
/// lost three runs of the 1,020 self-calibrated ones, by up to 0.27 points.
const TELL_SAMPLE_STEP: usize = 3;
/// The smallest drop in the squared deviation per check that swaps a chain. Names right, a check's distance sits
/// on its own mean and the swapped mean's squared deviation is the means' gap (at least [`TELL_APART`]² = 4);
/// swapped, the other way round.
const TELL_GAIN: f64 = 2.0;

/// The neighbours of marker `a` (in `near`) that tell `a` from `b` by their distances (see [`Telling`]).
fn telling_neighbours(
    model: &BodyModel,
    near: &[Vec<(usize, f64, f64)>],
    a: usize,
    b: usize,
) -> Vec<Telling> {
    let mut tells: Vec<(f64, Telling)> = near[a]
        .iter()
        .filter(|&&(k, _, _)| k != b)
        .filter_map(|&(k, _, _)| {
            let (da, db) = (spread(model, a, k)?, spread(model, b, k)?);
            let gap = (da.0 - db.0).abs();
            let apart = gap / da.1.max(db.1);
            (apart > TELL_APART || gap > TELL_SHARP * da.1.min(db.1)).then_some((
                apart,
                Telling {
                    other: k,
                    a: da,
                    b: db,
                },
            ))
        })
        .collect();
    tells.sort_by(|x, y| y.0.total_cmp(&x.0));
    tells.into_iter().take(TELLS).map(|x| x.1).collect()
}

/// For each marker of a standing template's segment of three or more, the segment's other markers, as
/// [`BodyModel::neighbour_pairs`] gives neighbours: (marker, the static's distance, 0). A standing template's
/// groups are topped up with the markers nearest in the static's pose, which move apart in the trial (the hanging
/// wrist and the thigh); a segment of three or more is what it holds together.
fn segment_pairs(model: &BodyModel) -> Vec<Vec<(usize, f64, f64)>> {
    let n = model.len();
    (0..n)
        .map(|i| match model.segment_of[i] {
            Some(s) if model.segments[s].len() >= 3 => model.segments[s]
                .iter()
                .filter(|&&k| k != i)
                .map(|&k| {
                    let mean = model.spread[i * n + k].0;
                    let d = if mean.is_finite() {
                        mean
                    } else {
                        (model.reference[i] - model.reference[k]).norm()
                    };
                    (k, d, 0.0)
                })
                .collect(),
            _ => Vec::new(),
        })
        .collect()
}

/// Swaps names along chains of fragments where that fits the template clearly better (see the module docs);
/// `names` indexed by fragment id. Returns the number of chains swapped.
pub fn swap_chains(
    model: &BodyModel,
    obs: &Observations,
    names: &mut [Option<u32>],
    opts: &SwapChainOptions,
) -> usize {
    swap_chains_in(model, obs, &obs.by_fragment(names.len()), names, opts)
}

/// [`swap_chains`], given the observations of each fragment (`obs.by_fragment(names.len())`): the passes after the
/// vote take the same lists, which `auto` makes once for all of them.
pub(crate) fn swap_chains_in(
    model: &BodyModel,
    obs: &Observations,
    frag_obs: &[Vec<(usize, usize)>],
    names: &mut [Option<u32>],
    opts: &SwapChainOptions,
) -> usize {
    let n = model.len();
    let nf = names.len();
    // A standing template's bounds are one pose plus a tolerance, and its rigid groups take in markers of two
    // bones (HC002D's shank and foot): errors against them come from the motion as much as from the names, and
    // swapping on them lost 2 points of the static-calibrated turn. There the checks are its segments' own pairs,
    // held to the static's distances more tightly ([`segment_pairs`]).
    if n < 3 || nf == 0 {
        return 0;
    }
    let frames = obs.frames;
    let span: Vec<(usize, usize)> = frag_obs
        .iter()
        .map(|l| match (l.first(), l.last()) {
            (Some(a), Some(b)) => (a.0, b.0),
            _ => (1, 0),
        })
        .collect();
    let samples: Vec<Vec<(usize, usize)>> = frag_obs
        .iter()
        .map(|l| {
            let step = l.len().div_ceil(opts.samples.max(1)).max(1);
            l.iter().copied().step_by(step).collect()
        })
        .collect();
    let near = if model.dynamic {
        model.neighbour_pairs()
    } else {
        segment_pairs(model)
    };
    let checks = checks(model, &near);
    // A standing template's checks are its segments' own pairs, a few per frame where the other templates' are
    // all neighbours under 450 mm: HC002D's wrist bar swapped over the walk's fragments made 93 checks, 127 of
    // error as named and none swapped.
    let min_checks = if model.dynamic {
        opts.min_checks
    } else {
        opts.min_checks / 4
    };
    // The pairs tried: each marker with its nearest neighbours in the template. Names are confused between
    // markers that are close (a heel and a toe, a wrist and a finger), and trying every pair in reach cost the
    // pass most of its time.
    let mut partners = BodyModel::closest_neighbours(&near, opts.partners);
    // Whether a chain's fragments (`roles`: fragment, name, name swapped) sit at the distances from the
    // `telling` neighbours of the pair (a, b) that their swapped names have, and not those their names have:
    // the capped squared deviations (in standard deviations) from the swapped names' means at most half those
    // from their own names', by [`TELL_GAIN`] a check at least, over `min_checks` checks or more.
    let fits_swapped = |holder: &[u32],
                        roles: &[(usize, usize, usize)],
                        a: usize,
                        tells: &[Telling],
                        min_checks: usize|
     -> bool {
        let (mut own_sum, mut swapped_sum, mut made) = (0.0, 0.0, 0usize);
        for &(g, i, _) in roles {
            for &(f, k) in samples[g].iter().step_by(TELL_SAMPLE_STEP) {
                let p = obs.points[k];
                for t in tells {
                    let h = holder[f * n + t.other];
                    if h == NONE {
                        continue;
                    }
                    let d = (p - obs.points[h as usize]).norm();
                    let (mine, other) = if i == a { (t.a, t.b) } else { (t.b, t.a) };
                    own_sum += deviation(d, mine);
                    swapped_sum += deviation(d, other);
                    made += 1;
                }
            }
        }
        made >= min_checks
            && swapped_sum <= 0.5 * own_sum
            && (own_sum - swapped_sum) / made as f64 > TELL_GAIN
    };
    let mut holder = obs.holders_u32(n, frag_obs, names);
    let mut held_by: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (g, name) in names.iter().enumerate() {
        if let Some(i) = name.map(|i| i as usize) {
            held_by[i].push(g);
        }
    }
    if !model.dynamic {
        // A standing template's pair is tried only where its segment tells the two apart: some third marker the
        // labelling holds in a quarter of the frames or more whose static distances to them differ by more than a
        // check's tolerance. PiG's hand (67, 71 and 67 mm: 4 mm apart against a 6 mm tolerance) is told apart by
        // the walk's noise alone, and a swap on it put the wrist bar's names the wrong way round over a trial;
        // HC002D's ASIS are told apart only by the virtual hip joint centres of the static, whose names the walk
        // gives to a ghost or two, and a swap on those put LASI and RASI the wrong way round.
        let mut held_frames = vec![0usize; n];
        for (k, count) in held_frames.iter_mut().enumerate() {
            *count = (0..frames).filter(|&f| holder[f * n + k] != NONE).count();
        }
        for (a, list) in partners.iter_mut().enumerate() {
            list.retain(|&b| {
                near[a].iter().any(|&(k, dak, _)| {
                    k != b
                        && 4 * held_frames[k] >= frames
                        && near[b].iter().any(|&(j, dbk, _)| {
                            j == k && (dak - dbk).abs() > STANDING_MM + STANDING_SHARE * dak
                        })
                })
            });
        }
    }
    // Whether fragment g as marker i fails a check against the holder of any marker: whether its error with no
    // marker skipped ([`Checked::score`]) is above 0.0 (every error added is at least 1, and nothing else is
    // added), stopping at the first failure. A check fails when its excess (lo − d).max(d − hi) is above 0.0,
    // that is when d < lo or d > hi (a difference of floats is positive exactly when the first is the larger),
    // which two comparisons tell without the NaN-aware maximum (the bounds are finite: `neighbour_pairs` keeps a
    // pair with a finite lower bound and a middle under 450 mm); a NaN distance fails neither way.
    let fails = |holder: &[u32], g: usize, i: usize| -> bool {
        samples[g].iter().any(|&(f, k)| {
            let p = obs.points[k];
            checks[i].iter().any(|c| {
                let h = holder[f * n + c.other];
                h != NONE && {
                    let d = (p - obs.points[h as usize]).norm();
                    d < c.lo || d > c.hi
                }
            })
        })
    };
    // The checks of fragment g as marker i against the holders of its neighbours: nothing for a check inside
    // the bounds, an error of 1 + excess/slack (at most 4) outside. Only errors count: two markers a few
    // centimetres apart both pass most checks under either name, and the number passing moves with the ghosts
    // nearby. They are taken once and kept with the fragment's stamp (`kept`): a fragment is in the chains of
    // every pair its name is in, each skipping another marker, and is scored under its name and its partner's
    // in each. A swap writes `holder` only in its fragments' frames and bumps the stamp of every fragment sharing
    // frames with one of them; the checks read it only in g's frames, so an entry whose stamp is its fragment's
    // still holds.
    let checked = |holder: &[u32], g: usize, i: usize, stamp: u32| -> Checked {
        let mut out = Checked {
            stamp,
            failed: Vec::new(),
            made: 0,
            made_with: checks[i].iter().map(|c| (c.other, 0)).collect(),
        };
        for &(f, k) in &samples[g] {
            let p = obs.points[k];
            for (c, with) in checks[i].iter().zip(out.made_with.iter_mut()) {
                let h = holder[f * n + c.other];
                if h == NONE {
                    continue;
                }
                let d = (p - obs.points[h as usize]).norm();
                out.made += 1;
                with.1 += 1;
                // The excess (lo − d).max(d − hi) is above 0.0 exactly when d < lo or d > hi (see `fails`), and
                // then it is the larger of the two differences, the one above 0.0.
                if d < c.lo || d > c.hi {
                    let (below, above) = (c.lo - d, d - c.hi);
                    let excess = if below > above { below } else { above };
                    out.failed
                        .push((c.other, (1.0 + excess / c.slack).min(4.0)));
                }
            }
        }
        out
    };
    // By fragment, then by marker: a fragment is checked under a few names only (its own and its partners'), found
    // by a short scan where hashing the pair cost more.
    let mut kept: Vec<Vec<(usize, Checked)>> = (0..nf).map(|_| Vec::new()).collect();
    let mut stamp: Vec<u32> = vec![0; nf];
    let mut swapped = 0;
    let mut in_chain = vec![false; nf];
    // Whether each fragment fails a check under its own name, as the round starts. A chain whose fragments all
    // fail none cannot gain on the bounds (its error without the pair's own distance is none too), and most
    // chains of a labelling that is nearly right are such: they are not scored both ways on them. A swap in
    // the round can give a fragment an error after this was taken; the next round, which a swap brings, sees it.
    let mut own: Vec<bool> = (0..nf)
        .map(|g| names[g].is_some_and(|i| fails(&holder, g, i as usize)))
        .collect();
    // The fragments swapped in the round: the next round takes again only the `own` of fragments sharing frames
    // with one of them. A swap writes `holder` only in its fragments' frames, and `fails` reads it only in the
    // frames of g's life and g's name, so the others' are what they would be taken again.
    let mut moved: Vec<usize> = Vec::new();
    for round in 0..opts.rounds.max(1) {
        let before = swapped;
        if round > 0 {
            for (g, o) in own.iter_mut().enumerate() {
                if moved
                    .iter()
                    .any(|&m| span[m].0 <= span[g].1 && span[g].0 <= span[m].1)
                {
                    *o = names[g].is_some_and(|i| fails(&holder, g, i as usize));
                }
            }
            moved.clear();
        }
        for a in 0..n {
            for &b in &partners[a] {
                if b <= a && partners[b].contains(&a) {
                    continue; // each pair once
                }
                // For a template from motion, the neighbours that tell a from b by their distances' spread, if
                // any; looked up when a chain first holds both names.
                let mut tells: Option<Vec<Telling>> = None;
                // Every chain of fragments holding a or b, grown from each fragment not yet in a chain.
                let mut pool: Vec<usize> = held_by[a].iter().chain(&held_by[b]).copied().collect();
                pool.sort_by_key(|&g| span[g].0);
                // Only the pool's fragments are ever flagged: clearing them is clearing all.
                for &g in &pool {
                    in_chain[g] = false;
                }
                for (at, &seed) in pool.iter().enumerate() {
                    if in_chain[seed] {
                        continue;
                    }
                    // The pool sorted by first frame: a chain is a run of fragments whose spans overlap the union
                    // of those before them (every fragment before the seed is in a chain already).
                    let mut chain = vec![seed];
                    in_chain[seed] = true;
                    let mut end = span[seed].1;
                    for &g in &pool[at + 1..] {
                        if span[g].0 > end {
                            break;
                        }
                        in_chain[g] = true;
                        chain.push(g);
                        end = end.max(span[g].1);
                    }
                    // Both names must be in the chain: a chain of one name's fragments only would just rename.
                    let has = |x: usize| chain.iter().any(|&g| names[g] == Some(x as u32));
                    if !has(a) || !has(b) {
                        continue;
                    }
                    let failing = chain.iter().any(|&g| own[g]);
                    let tells = tells.get_or_insert_with(|| {
                        if model.dynamic {
                            telling_neighbours(model, &near, a, b)
                        } else {
                            Vec::new()
                        }
                    });
                    if !failing && tells.is_empty() {
                        continue;
                    }
                    // Each fragment of the chain with its name now and its name swapped.
                    let roles: Vec<(usize, usize, usize)> = chain
                        .iter()
                        .map(|&g| {
                            if names[g] == Some(a as u32) {
                                (g, a, b)
                            } else {
                                (g, b, a)
                            }
                        })
                        .collect();
                    let by_bounds = failing
                        && 'bounds: {
                            // Errors per check made, under the names as they are and swapped. Both must rest on enough
                            // checks: where few markers are in view (a subject at the edge of the volume) the names around
                            // are the least sure, and a name whose neighbours are all out of view fails no check at all.
                            let mut errors = |swapped: bool| {
                                roles.iter().fold((0.0, 0usize), |(e, m), &(g, i, j)| {
                                    let (i, j) = if swapped { (j, i) } else { (i, j) };
                                    let list = &mut kept[g];
                                    let at = match list.iter().position(|x| x.0 == i) {
                                        Some(at) => {
                                            if list[at].1.stamp != stamp[g] {
                                                list[at].1 = checked(&holder, g, i, stamp[g]);
                                            }
                                            at
                                        }
                                        None => {
                                            list.push((i, checked(&holder, g, i, stamp[g])));
                                            list.len() - 1
                                        }
                                    };
                                    let kept = &list[at].1;
                                    let (s, k) = kept.score(j);
                                    (e + s, m + k)
                                })
                            };
                            let now = errors(false);

                            if now.1 < min_checks || now.0 / (now.1 as f64) <= opts.margin {
                                break 'bounds false; // the swap could not gain enough, whatever its error
                            }
                            let then = errors(true);
                            if then.1 < min_checks {
                                break 'bounds false;
                            }
                            let (rate_now, rate_then) =
                                (now.0 / now.1 as f64, then.0 / then.1 as f64);
                            rate_then <= 0.5 * rate_now && rate_now - rate_then > opts.margin
                        };
                    if !by_bounds
                        && (tells.is_empty()
                            || !fits_swapped(&holder, &roles, a, tells, min_checks / 4))
                    {
                        continue;
                    }
                    for (x, st) in stamp.iter_mut().enumerate() {
                        if roles
                            .iter()
                            .any(|&(g, _, _)| span[g].0 <= span[x].1 && span[x].0 <= span[g].1)
                        {
                            *st += 1;
                        }
                    }
                    for &(g, i, j) in &roles {
                        moved.push(g);
                        names[g] = Some(j as u32);
                        for &(f, k) in &frag_obs[g] {
                            holder[f * n + j] = k as u32;
                            if holder[f * n + i] == k as u32 {
                                holder[f * n + i] = NONE;
                            }
                        }
                    }
                    held_by[a].clear();
                    held_by[b].clear();
                    for (g, name) in names.iter().enumerate() {
                        match name.map(|x| x as usize) {
                            Some(x) if x == a => held_by[a].push(g),
                            Some(x) if x == b => held_by[b].push(g),
                            _ => {}
                        }
                    }
                    swapped += 1;
                }
            }
        }
        if swapped == before {
            break;
        }
    }
    swapped
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{CalibrateOptions, calibrate};
    use crate::synthetic::{TurningOptions, labelled_turning_figure};

    /// The paper's figure, swinging its limbs, labelled right and labelled with its left shank and ankle markers
    /// swapped over fragments that break at different frames; the model (called one from motion) and the options
    /// the pass needs for its 14 markers.
    fn shank_and_ankle_swapped() -> (
        BodyModel,
        Observations,
        Vec<Option<u32>>,
        Vec<Option<u32>>,
        SwapChainOptions,
    ) {
        let trial = labelled_turning_figure(&TurningOptions {
            occlusion: 0.0,
            swing_deg: 45.0,
            ..TurningOptions::default()
        });
        let template = calibrate(&trial, &CalibrateOptions::default()).expect("calibrates");
        let mut model = BodyModel::new(&template);
        // Most of the 14 markers' pairs are on the rigid trunk and head, so the median-range rule does not call
        // this template one from motion; its bounds are still the ranges the swinging limbs took.
        assert!(!model.dynamic);
        model.dynamic = true;
        let (nt, frames) = (trial.markers(), trial.frames());
        let col = |m: &str| trial.index_of(m).expect("a marker of the figure");
        let (shank, ankle) = (col("LSHN"), col("LANK"));
        // Every column one fragment, but the shank's broken in thirds and the ankle's in halves (ids after the
        // columns'): no frame where both break, so no single fragment can be renamed alone (the consistency
        // search leaves this labelling as it is).
        let mut obs = Observations {
            frames,
            start: vec![0],
            ..Default::default()
        };
        for f in 0..frames {
            for t in 0..nt {
                if let Some(p) = trial.get(f, t) {
                    obs.points.push(p);
                    obs.fragment.push(match t {
                        t if t == shank => (nt + (3 * f / frames)) as u32,
                        t if t == ankle => (nt + 3 + (2 * f / frames)) as u32,
                        t => t as u32,
                    });
                }
            }
            obs.start.push(obs.points.len());
        }
        let id = |m: &str| model.names.iter().position(|x| x == m).map(|i| i as u32);
        let mut right: Vec<Option<u32>> = (0..nt).map(|t| id(&trial.labels[t])).collect();
        right[shank] = None;
        right[ankle] = None;
        right.extend([id("LSHN"); 3]);
        right.extend([id("LANK"); 2]);
        let mut names = right.clone();
        names[nt..nt + 3].fill(id("LANK"));
        names[nt + 3..].fill(id("LSHN"));
        // The figure's 14 markers give the shank and the ankle only 46 checks over the trial: fewer than a full
        // marker set's 100.
        let opts = SwapChainOptions {
            min_checks: 40,
            ..SwapChainOptions::default()
        };
        (model, obs, right, names, opts)
    }

    #[test]
    fn two_names_swapped_across_unaligned_fragments_are_swapped_back() {
        let (model, obs, right, mut names, opts) = shank_and_ankle_swapped();
        assert_eq!(swap_chains(&model, &obs, &mut names, &opts), 1);
        assert_eq!(names, right);
        // A right labelling is left as it is.
        assert_eq!(swap_chains(&model, &obs, &mut names, &opts), 0);
        assert_eq!(names, right);
    }

    #[test]
    fn a_swap_every_bound_lets_through_is_told_by_the_distances_spread() {
        let (mut model, obs, right, mut names, opts) = shank_and_ankle_swapped();
        // Bounds a metre wider either way: every check passes under either name, as the serve's wrist bar passes
        // its widened bounds swapped.
        for b in &mut model.bounds {
            *b = (b.0 - 1000.0, b.1 + 1000.0);
        }
        // Without the distances' spread (a template that has only bounds), nothing tells: the swap stays.
        let mut bounds_only = model.clone();
        bounds_only.spread.fill((f64::NAN, f64::NAN));
        let mut by_bounds = names.clone();
        assert_eq!(swap_chains(&bounds_only, &obs, &mut by_bounds, &opts), 0);
        assert_eq!(by_bounds, names);
        assert_eq!(swap_chains(&model, &obs, &mut names, &opts), 1);
        assert_eq!(names, right);
        assert_eq!(swap_chains(&model, &obs, &mut names, &opts), 0);
        assert_eq!(names, right);
    }
}
