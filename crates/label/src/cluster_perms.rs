//! A small cluster's names permuted among its markers, along chains of fragments.
//!
//! Four markers a few centimetres apart on one plate (a shank cluster, a hand) lie nearly in a plane, and their
//! names fit the plate turned over with two pairs exchanged: in c3d.org's Dance1 (40 markers) four markers 42–82 mm
//! apart were labelled with 125 and 126 exchanged and 127 and 128 exchanged over the whole trial under clean + yaw
//! (90.00% on every seed). Each pair's distance still fits its widened bounds, so neither [`crate::consistency`]
//! (one fragment at a time, or a cycle of three) nor [`crate::swap_chains`] (two names) moves it.
//!
//! The distances do tell, in the calibration's deviations: 125–128 is 82 ± 11 mm and 126–127 57 ± 4 mm. For each
//! cluster (see [`clusters`]) the fragments holding its names are taken in *chains* (every fragment holding one of
//! them whose span meets a fragment in the chain). Each permutation of the cluster's names is tried on the whole
//! chain and, for a swap that began or ended within it (under soma, mostly), on part of it: the fragments whose own
//! checks fit the permutation better, the stretch they span, from it or up to it, and each of the few that fit it
//! best alone ([`SEEDED`]); each part closed (a fragment whose new name another fragment holds in a frame they
//! share is renamed too), so no marker is named twice in a frame. A renaming is judged by the telling test
//! ([`crate::telling`]): over sampled frames of the renamed fragments, the capped squared deviations of their
//! distances to the markers held (the cluster's included, each under the name it would have) from the
//! calibration's mean for the names as they are and as renamed, over the checks whose two means differ by two
//! deviations. The best renaming that halves them, by 2 a check over 100 checks or more, is made.
//!
//! Only for a template from motion whose statistics the calibration saw (as [`crate::twins`]): a standing
//! template's deviations are one pose's, and a refitted one's are its first labelling's.

use crate::boot::BodyModel;
use crate::telling::{clearly_better, deviation, tells, trusts_deviations};
use crate::tracking::Observations;

/// Options of [`permute_clusters`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterPermOptions {
    /// Frames sampled per fragment, at most. 48: with [`crate::swap_chains`]' 24, Dance's plate (clean + yaw seed
    /// 3, four fragments over the trial, one telling pair each) made 96 checks, under the 100 a renaming needs.
    pub samples: usize,
    /// Checks a permutation needs at least.
    pub min_checks: usize,
    /// The squared deviation a permutation must lower per check.
    pub gain: f64,
}

impl Default for ClusterPermOptions {
    fn default() -> Self {
        ClusterPermOptions {
            samples: 48,
            min_checks: 100,
            gain: 2.0,
        }
    }
}

/// Markers closer together than this on average make a cluster (see [`clusters`]), millimetres.
const CLUSTER_MM: f64 = 100.0;
/// The most markers a cluster has. Seven: PronetoRun01's right forearm plate, wrist markers and hand marker (39–149
/// mm apart, rigid to 3 mm but the hand's) were named shifted round one another over 400 frames of the run under
/// soma (seed 3: 97.33%, 97.85% with seven; soma + so3 seed 7: 97.97 → 99.13%); five left them out.
const CLUSTER_MOST: usize = 7;
/// The farthest apart two markers of a cluster are on average, millimetres.
const CLUSTER_SPAN_MM: f64 = 150.0;

/// The fragments fitting a permutation best that are each tried alone (with the fragments its renaming closes
/// over). Walking_Hybrid_1_3 under soma + yaw had L_SHANK_2 and L_SHANK_4 exchanged on two fragments of a chain
/// of 57; every part above took right fragments with them and made the checks worse (seed 2: 97.28%, 99.59% with
/// these; seed 3: 96.94 → 98.55%). 8 is a first choice: a swap of two names closes over two fragments or a few.
const SEEDED: usize = 8;

/// The permutations of a chain tried on its parts at most, those whose fragments' own evidence adds up to most:
/// every one of a cluster of five (120), the best sixth of six's 720 and the best 42nd of seven's 5,040. On
/// PronetoRun01 (soma, seed 3), whose forearm is a cluster of seven, all of them took the whole labelling from 570M
/// instructions (clusters of at most five) to 2.18G; with these, 798M, and the same names.
const MOST_PERMS: usize = 120;

/// No observation, or no place in the chain (`holder` as [`Observations::holders_u32`] makes it).
const NONE: u32 = u32::MAX;

/// The template's small clusters: the connected sets of markers under [`CLUSTER_MM`] apart on average (in the
/// calibration), of three to [`CLUSTER_MOST`] markers, no two over [`CLUSTER_SPAN_MM`] apart; each sorted.
pub fn clusters(model: &BodyModel) -> Vec<Vec<usize>> {
    let n = model.len();
    let mean = |i: usize, k: usize| model.spread[i * n + k].0;
    let mut seen = vec![false; n];
    let mut out = Vec::new();
    for start in 0..n {
        if seen[start] {
            continue;
        }
        let mut set = vec![start];
        seen[start] = true;
        let mut at = 0;
        while at < set.len() {
            let i = set[at];
            for (k, seen) in seen.iter_mut().enumerate() {
                if !*seen && mean(i, k) < CLUSTER_MM {
                    *seen = true;
                    set.push(k);
                }
            }
            at += 1;
        }
        let compact = set
            .iter()
            .all(|&i| set.iter().all(|&k| i == k || mean(i, k) <= CLUSTER_SPAN_MM));
        if (3..=CLUSTER_MOST).contains(&set.len()) && compact {
            set.sort_unstable();
            out.push(set);
        }
    }
    out
}

/// Every permutation of 0..k but the identity, each as where each element goes.
fn permutations(k: usize) -> Vec<Vec<usize>> {
    fn all(k: usize) -> Vec<Vec<usize>> {
        if k == 0 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for p in all(k - 1) {
            for at in 0..k {
                let mut q = p.clone();
                q.insert(at, k - 1);
                out.push(q);
            }
        }
        out
    }
    all(k)
        .into_iter()
        .filter(|p| p.iter().enumerate().any(|(a, &b)| a != b))
        .collect()
}

/// Permutes the names of each cluster along chains of fragments where that fits the calibration clearly better (see
/// the module docs); `names` indexed by fragment id. Returns the number of chains renamed.
pub fn permute_clusters(
    model: &BodyModel,
    obs: &Observations,
    names: &mut [Option<u32>],
    opts: &ClusterPermOptions,
) -> usize {
    permute_clusters_in(model, obs, &obs.by_fragment(names.len()), names, opts)
}

/// [`permute_clusters`], given the observations of each fragment (`obs.by_fragment(names.len())`).
pub(crate) fn permute_clusters_in(
    model: &BodyModel,
    obs: &Observations,
    frag_obs: &[Vec<(usize, usize)>],
    names: &mut [Option<u32>],
    opts: &ClusterPermOptions,
) -> usize {
    let n = model.len();
    if !trusts_deviations(model) || n < 3 || names.is_empty() {
        return 0;
    }
    let clusters = clusters(model);
    if clusters.is_empty() {
        return 0;
    }
    let mut holder = obs.holders_u32(n, frag_obs, names);
    let span = |g: usize| match (frag_obs[g].first(), frag_obs[g].last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => (1, 0),
    };
    let spread = |i: usize, k: usize| crate::telling::spread(model, i, k);
    let mut renamed = 0;
    // Each fragment's place in the chain at hand (NONE outside it).
    let mut place_of = vec![NONE; names.len()];
    for cluster in &clusters {
        let perms = permutations(cluster.len());
        let slot = |i: usize| cluster.iter().position(|&c| c == i);
        let c = cluster.len();
        // The checks against markers outside the cluster that tell, the same in every frame: they depend on the
        // permutation only through the name the cluster's marker takes, so they are summed per (slot, name taken)
        // and shared by the permutations that agree there (`out_tells`, per slot and other marker: the slot of
        // the name taken and the two spreads).
        // A check's (mean, sd) as named and as it would be named.
        type Spreads = ((f64, f64), (f64, f64));
        let mut out_tells: Vec<Vec<(usize, Spreads)>> = vec![Vec::new(); c * n];
        // And inside it, per (slot, other's slot): each pair of names the two may take that tells, as its place
        // in a fragment's table (the first name's slot times the cluster's size plus the second's), with the two
        // spreads.
        let mut in_tells: Vec<Vec<(usize, Spreads)>> = vec![Vec::new(); c * c];
        for (sx, &x) in cluster.iter().enumerate() {
            for (so, &o) in cluster.iter().enumerate() {
                let Some(mine) = spread(x, o).filter(|_| sx != so) else {
                    continue;
                };
                for (st, &t) in cluster.iter().enumerate() {
                    for (sk, &tk) in cluster.iter().enumerate() {
                        if t == tk || (st == sx && sk == so) {
                            continue;
                        }
                        if let Some(theirs) = spread(t, tk).filter(|&th| tells(mine, th)) {
                            in_tells[sx * c + so].push((st * c + sk, (mine, theirs)));
                        }
                    }
                }
            }
        }
        for (sx, &x) in cluster.iter().enumerate() {
            for other in (0..n).filter(|&k| k != x && slot(k).is_none()) {
                let Some(mine) = spread(x, other) else {
                    continue;
                };
                for (st, &t) in cluster.iter().enumerate() {
                    if let Some(theirs) = spread(t, other).filter(|&th| tells(mine, th)) {
                        out_tells[sx * n + other].push((st, (mine, theirs)));
                    }
                }
            }
        }
        // Per slot, the markers some check of it is against.
        let telling_others: Vec<Vec<usize>> = (0..c)
            .map(|sx| {
                (0..n)
                    .filter(|&k| match slot(k) {
                        None => !out_tells[sx * n + k].is_empty(),
                        Some(so) => !in_tells[sx * c + so].is_empty(),
                    })
                    .collect()
            })
            .collect();
        // The cluster's fragments, in chains.
        let mut members: Vec<usize> = (0..names.len())
            .filter(|&g| names[g].is_some_and(|i| slot(i as usize).is_some()))
            .collect();
        members.sort_by_key(|&g| span(g));
        let mut chained = vec![false; members.len()];
        for first in 0..members.len() {
            if chained[first] {
                continue;
            }
            // Sorted by first frame, a chain is a run of fragments each starting before the run's last frame so
            // far: the spans meeting it.
            chained[first] = true;
            let mut chain = vec![members[first]];
            let mut last = span(members[first]).1;
            for (x, &g) in members.iter().enumerate().skip(first + 1) {
                let (a, b) = span(g);
                if a > last {
                    break;
                }
                chained[x] = true;
                chain.push(g);
                last = last.max(b);
            }
            // Each fragment's sampled checks, summed: those against markers outside the cluster per name the
            // fragment's marker may take (`out`, by slot: own, moved, checks), and those against each other
            // fragment of the chain holding a cluster name in the frames sampled (its partner) per pair of names
            // the two may take (`pairs`, per fragment: the partner and its table, by the slot the fragment's name
            // takes times the cluster's size plus the slot the partner's takes). A renaming's sums are then looked
            // up, fragment by fragment, whatever part of the chain it renames.
            for (i, &g) in chain.iter().enumerate() {
                place_of[g] = i as u32;
            }
            let place = |g: usize| {
                place_of
                    .get(g)
                    .copied()
                    .filter(|&i| i != NONE)
                    .map(|i| i as usize)
            };
            let slots: Vec<usize> = chain
                .iter()
                .map(|&g| names[g].and_then(|m| slot(m as usize)).unwrap_or(0))
                .collect();
            let mut out: Vec<[f64; 3]> = vec![[0.0; 3]; chain.len() * c];
            let mut pairs: Vec<Vec<(usize, Vec<[f64; 3]>)>> = vec![Vec::new(); chain.len()];
            for (i, &g) in chain.iter().enumerate() {
                let sx = slots[i];
                let step = frag_obs[g].len().div_ceil(opts.samples.max(1)).max(1);
                for &(f, k) in frag_obs[g].iter().step_by(step) {
                    let p = obs.points[k];
                    for &other in &telling_others[sx] {
                        let h = holder[f * n + other];
                        if h == NONE {
                            continue;
                        }
                        let d = || (p - obs.points[h as usize]).norm();
                        match slot(other) {
                            None => {
                                let tells = &out_tells[sx * n + other];
                                if tells.is_empty() {
                                    continue;
                                }
                                let d = d();
                                for &(st, (mine, theirs)) in tells {
                                    let s = &mut out[i * c + st];
                                    s[0] += deviation(d, mine);
                                    s[1] += deviation(d, theirs);
                                    s[2] += 1.0;
                                }
                            }
                            Some(so) => {
                                let Some(j) = place(obs.fragment[h as usize] as usize) else {
                                    continue;
                                };
                                let tells = &in_tells[sx * c + so];
                                if tells.is_empty() {
                                    continue;
                                }
                                let d = d();
                                let own = deviation(d, tells[0].1.0);
                                let at = match pairs[i].iter().position(|e| e.0 == j) {
                                    Some(at) => at,
                                    None => {
                                        pairs[i].push((j, vec![[0.0; 3]; c * c]));
                                        pairs[i].len() - 1
                                    }
                                };
                                let table = &mut pairs[i][at].1;
                                for &(e, (_, theirs)) in tells {
                                    let s = &mut table[e];
                                    s[0] += own;
                                    s[1] += deviation(d, theirs);
                                    s[2] += 1.0;
                                }
                            }
                        }
                    }
                }
            }
            // The fragments of the chain each one meets in time, for the renamings that would name two at once.
            let spans: Vec<(usize, usize)> = chain.iter().map(|&g| span(g)).collect();
            let meets: Vec<Vec<usize>> = (0..chain.len())
                .map(|i| {
                    (0..chain.len())
                        .filter(|&j| j != i && spans[j].0 <= spans[i].1 && spans[i].0 <= spans[j].1)
                        .collect()
                })
                .collect();
            // Fragment i's sums (own, moved, checks) under permutation `perm`, the partners renamed as `renamed`
            // says; `None` when its new name is another's in a frame they share.
            let one = |i: usize, perm: &[usize], renamed: &[bool]| -> Option<[f64; 3]> {
                let (sx, to) = (slots[i], perm[slots[i]]);
                if to != sx && meets[i].iter().any(|&j| !renamed[j] && slots[j] == to) {
                    return None;
                }
                let mut s = out[i * c + to];
                for (j, table) in &pairs[i] {
                    let sk = slots[*j];
                    let tk = if renamed[*j] { perm[sk] } else { sk };
                    let o = table[to * c + tk];
                    s = [s[0] + o[0], s[1] + o[1], s[2] + o[2]];
                }
                Some(s)
            };
            // The sums of renaming the fragments `renamed` by permutation q, or `None` when that names a marker
            // twice in a frame.
            let judge = |q: usize, renamed: &[bool]| -> Option<[f64; 3]> {
                let perm = &perms[q];
                let mut s = [0.0; 3];
                for i in (0..chain.len()).filter(|&i| renamed[i]) {
                    let o = one(i, perm, renamed)?;
                    s = [s[0] + o[0], s[1] + o[1], s[2] + o[2]];
                }
                Some(s)
            };
            let passes = |s: [f64; 3]| clearly_better(s[0], s[1], s[2], opts.min_checks, opts.gain);
            // Each fragment's own evidence for a permutation: its gain (own minus moved) with every fragment of the
            // chain renamed by it. Its checks against the chain's other fragments are summed by the partner's slot,
            // per pair of names the two may take, so that is one lookup per slot, not one per partner. A long chain under soma
            // has dozens of partners per fragment, and a cluster of seven 5,040 permutations to weigh.
            let cc = c * c;
            let mut by_slot = vec![0.0f64; chain.len() * c * cc];
            for (i, partners) in pairs.iter().enumerate() {
                for (j, table) in partners {
                    let base = (i * c + slots[*j]) * cc;
                    for (sum, o) in by_slot[base..base + cc].iter_mut().zip(table) {
                        *sum += o[0] - o[1];
                    }
                }
            }
            let own_gain = |i: usize, perm: &[usize]| -> f64 {
                let to = perm[slots[i]];
                let o = out[i * c + to];
                let rows = &by_slot[i * c * cc..(i + 1) * c * cc];
                (0..c).fold(o[0] - o[1], |g, sk| g + rows[sk * cc + to * c + perm[sk]])
            };
            // For each permutation, the whole chain renamed, and the fragments whose own checks fit it better.
            let all = vec![true; chain.len()];
            let mut best: Option<(f64, usize, Vec<bool>)> = None;
            // The whole chain renamed gains the sum of the fragments' own evidence, no more than its positive
            // part, and a renaming passes only with a gain of `gain` a check over `min_checks` checks: a
            // permutation whose fragments' own evidence cannot add up to that is not tried, on part of the chain
            // either (most are not, and trying each part was most of the pass's time on a long trial). Of the
            // rest, the [`MOST_PERMS`] with the most positive evidence.
            let mut promising: Vec<(f64, usize)> = perms
                .iter()
                .enumerate()
                .filter_map(|(q, perm)| {
                    let positive: f64 = (0..chain.len()).map(|i| own_gain(i, perm).max(0.0)).sum();
                    (positive >= opts.gain * opts.min_checks as f64).then_some((positive, q))
                })
                .collect();
            if promising.len() > MOST_PERMS {
                promising.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
                promising.truncate(MOST_PERMS);
                promising.sort_by_key(|p| p.1);
            }
            for &(_, q) in &promising {
                let perm = &perms[q];
                let own_evidence: Vec<f64> = (0..chain.len()).map(|i| own_gain(i, perm)).collect();
                let fitting: Vec<bool> = own_evidence.iter().map(|&e| e > 0.0).collect();
                let fit_spans = (0..chain.len()).filter(|&i| fitting[i]).map(|i| spans[i]);
                let stretch = fit_spans
                    .clone()
                    .map(|s| s.0)
                    .min()
                    .zip(fit_spans.map(|s| s.1).max());
                // The whole chain; the fragments whose own checks fit the permutation better; and those within,
                // from and up to the stretch those span (a swap that began or ended within the chain).
                let mut candidates = vec![all.clone()];
                if let Some((from, to)) = stretch {
                    candidates.push(fitting);
                    candidates.push(
                        (0..chain.len())
                            .map(|i| spans[i].0 >= from && spans[i].1 <= to)
                            .collect(),
                    );
                    candidates.push((0..chain.len()).map(|i| spans[i].0 >= from).collect());
                    candidates.push((0..chain.len()).map(|i| spans[i].1 <= to).collect());
                }
                // And each of the fragments whose own checks fit it best, alone (closed below): two fragments
                // exchanged for a while within a long chain, which the parts above take with right ones.
                let mut fitting_most: Vec<(f64, usize)> = own_evidence
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| **e > 0.0)
                    .map(|(i, &e)| (e, i))
                    .collect();
                fitting_most.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
                for &(_, i) in fitting_most.iter().take(SEEDED) {
                    candidates.push((0..chain.len()).map(|j| j == i).collect());
                }
                for mut renamed in candidates {
                    // Closed: a fragment whose new name another holds in a frame they share is renamed too.
                    let mut todo: Vec<usize> = (0..chain.len()).filter(|&i| renamed[i]).collect();
                    while let Some(i) = todo.pop() {
                        let to = perm[slots[i]];
                        for &j in &meets[i] {
                            if !renamed[j] && slots[j] == to {
                                renamed[j] = true;
                                todo.push(j);
                            }
                        }
                    }
                    if let Some(s) = judge(q, &renamed).filter(|&s| passes(s))
                        && best.as_ref().is_none_or(|b| s[0] - s[1] > b.0)
                    {
                        best = Some((s[0] - s[1], q, renamed));
                    }
                }
            }
            for &g in &chain {
                place_of[g] = NONE;
            }
            let Some((_, q, rename)) = best else {
                continue;
            };
            for (i, &g) in chain.iter().enumerate() {
                if rename[i] {
                    names[g] = Some(cluster[perms[q][slots[i]]] as u32);
                }
            }
            // The holders of the chain's frames, under the new names (a chain's names are only its own).
            for &g in &chain {
                for &(f, _) in &frag_obs[g] {
                    for &c in cluster {
                        holder[f * n + c] = NONE;
                    }
                }
            }
            for &g in &chain {
                if let Some(i) = names[g] {
                    for &(f, k) in &frag_obs[g] {
                        holder[f * n + i as usize] = k as u32;
                    }
                }
            }
            renamed += 1;
        }
    }
    renamed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{CalibrateOptions, calibrate};
    use nalgebra::{Point3, Rotation3, Vector3};
    use trial::Trial;

    /// A plate of four markers 42–82 mm apart (Dance1's cluster) and three markers half a metre off, turning and
    /// moving over 200 frames; its template, with the model called one from motion (a rigid figure's ranges are
    /// under the rule's 10 mm); and its observations, one fragment per marker for the whole trial.
    fn plate() -> (BodyModel, Observations) {
        plate_broken_at(usize::MAX)
    }

    /// [`plate`], with each plate marker's fragment broken in two, P1's and P2's at frame `at`, P3's and P4's ten
    /// frames later, so that the plate's fragments make one chain (its second fragments' ids are 7 more).
    fn plate_broken_at(at: usize) -> (BodyModel, Observations) {
        let plate = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(42.0, 0.0, 0.0),
            Point3::new(33.0, 41.0, 0.0),
            Point3::new(-12.0, 47.0, 2.0),
        ];
        let others = [
            Point3::new(400.0, 0.0, 0.0),
            Point3::new(0.0, 450.0, 100.0),
            Point3::new(-300.0, -300.0, 50.0),
        ];
        let names: Vec<String> = ["P1", "P2", "P3", "P4", "A", "B", "C"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let frames = 200;
        let mut trial = Trial::new(names, frames, 100.0);
        for f in 0..frames {
            let a = f as f64 * 0.02;
            let r = Rotation3::from_euler_angles(0.3 * a.sin(), 0.2 * a.cos(), a);
            let at = Vector3::new(f as f64 * 5.0, 0.0, 1000.0);
            for (k, p) in plate.iter().chain(&others).enumerate() {
                trial.set(f, k, Some(r * p + at));
            }
        }
        let template = calibrate(&trial, &CalibrateOptions::default()).expect("calibrates");
        let mut model = BodyModel::new(&template);
        model.dynamic = true;
        model.far_rigid_pairs = true;
        let mut obs = Observations {
            frames,
            start: vec![0],
            ..Default::default()
        };
        for f in 0..frames {
            for k in 0..trial.markers() {
                obs.points.push(trial.get(f, k).expect("present"));
                let broken =
                    (k < 2 && f >= at) || ((2..4).contains(&k) && f >= at.saturating_add(10));
                obs.fragment.push(if broken { k + 7 } else { k } as u32);
            }
            obs.start.push(obs.points.len());
        }
        (model, obs)
    }

    #[test]
    fn a_plate_named_turned_over_gets_its_names_back() {
        let (model, obs) = plate();
        assert_eq!(clusters(&model).len(), 1);
        let id = |m: &str| model.names.iter().position(|x| x == m).map(|i| i as u32);
        let right: Vec<Option<u32>> = ["P1", "P2", "P3", "P4", "A", "B", "C"]
            .iter()
            .map(|m| id(m))
            .collect();
        // Two pairs exchanged, as Dance1's cluster was: every distance of the plate still within a few
        // centimetres of one of its own.
        let mut names = right.clone();
        names.swap(0, 1);
        names.swap(2, 3);
        let opts = ClusterPermOptions::default();
        assert_eq!(permute_clusters(&model, &obs, &mut names, &opts), 1);
        assert_eq!(names, right);
        // Named right, nothing moves.
        assert_eq!(permute_clusters(&model, &obs, &mut names, &opts), 0);
        assert_eq!(names, right);
    }

    #[test]
    fn a_plate_named_turned_over_halfway_through_gets_its_names_back_from_there() {
        let (model, obs) = plate_broken_at(100);
        let id = |m: &str| model.names.iter().position(|x| x == m).map(|i| i as u32);
        let first: Vec<Option<u32>> = ["P1", "P2", "P3", "P4", "A", "B", "C"]
            .iter()
            .map(|m| id(m))
            .collect();
        let mut right = first.clone();
        right.extend_from_slice(&first[..4]);
        // The plate's second fragments took its names turned over; the first ones are right, so renaming the
        // whole chain would break them.
        let mut names = right.clone();
        names.swap(7, 8);
        names.swap(9, 10);
        let opts = ClusterPermOptions::default();
        assert_eq!(permute_clusters(&model, &obs, &mut names, &opts), 1);
        assert_eq!(names, right);
    }
}
