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
//! them whose span meets a fragment in the chain), so that renaming the whole chain by a permutation of the
//! cluster's names never names a marker twice in a frame. Each permutation is judged as [`crate::swap_chains`]'
//! telling test judges a swap: over sampled frames of the chain's fragments, the capped squared deviations of their
//! distances to the markers held (the cluster's included, under their permuted names) from the calibration's mean
//! for the names as they are and as permuted, over the checks whose two means differ by two deviations. The best
//! permutation that halves them, by 2 a check over 100 checks or more, is taken.
//!
//! Only for a template from motion whose statistics the calibration saw (as [`crate::twins`]): a standing
//! template's deviations are one pose's, and a refitted one's are its first labelling's.

use crate::boot::BodyModel;
use crate::tracking::Observations;

/// Options of [`permute_clusters`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterPermOptions {
    /// Frames sampled per fragment, at most.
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
/// The most markers a cluster has.
const CLUSTER_MOST: usize = 5;
/// The farthest apart two markers of a cluster are on average, millimetres.
const CLUSTER_SPAN_MM: f64 = 150.0;
/// The least standard deviation a check is measured in, millimetres (as the telling tests of
/// [`crate::swap_chains`] and [`crate::twins`]).
const SD_FLOOR_MM: f64 = 3.0;
/// A check tells two names apart when their mean distances are this many standard deviations (the smaller) apart.
const APART: f64 = 2.0;
/// The most a check's squared deviation counts.
const CAP: f64 = 16.0;

/// No observation.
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
    if !(model.dynamic && model.far_rigid_pairs) || n < 3 || names.is_empty() {
        return 0;
    }
    let clusters = clusters(model);
    if clusters.is_empty() {
        return 0;
    }
    let frames = obs.frames;
    let mut holder = vec![NONE; frames * n];
    for (g, name) in names.iter().enumerate() {
        if let Some(i) = name.map(|i| i as usize) {
            for &(f, k) in &frag_obs[g] {
                holder[f * n + i] = k as u32;
            }
        }
    }
    let span = |g: usize| match (frag_obs[g].first(), frag_obs[g].last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => (1, 0),
    };
    let spread = |i: usize, k: usize| {
        let (mean, sd) = model.spread[i * n + k];
        (mean.is_finite() && sd.is_finite()).then_some((mean, sd.max(SD_FLOOR_MM)))
    };
    let deviation = |d: f64, (mean, sd): (f64, f64)| (((d - mean) / sd).powi(2)).min(CAP);
    let mut renamed = 0;
    for cluster in &clusters {
        let perms = permutations(cluster.len());
        let slot = |i: usize| cluster.iter().position(|&c| c == i);
        let c = cluster.len();
        // The checks that tell, the same in every frame: a check against a marker outside the cluster depends on
        // the permutation only through the name the cluster's marker takes, so it is summed per (slot, name taken)
        // and shared by the permutations that agree there (`out_tells`, per slot and other marker: the name's slot
        // and the two spreads); a check inside the cluster is summed per permutation (`in_tells`: the permutation
        // and the two spreads).
        let tells = |mine: (f64, f64), theirs: (f64, f64)| {
            (mine.0 - theirs.0).abs() > APART * mine.1.min(theirs.1)
        };
        type Spreads = ((f64, f64), (f64, f64));
        let mut out_tells: Vec<Vec<(usize, Spreads)>> = vec![Vec::new(); c * n];
        let mut in_tells: Vec<Vec<(usize, Spreads)>> = vec![Vec::new(); c * n];
        for (sx, &x) in cluster.iter().enumerate() {
            for other in (0..n).filter(|&k| k != x) {
                let Some(mine) = spread(x, other) else {
                    continue;
                };
                match slot(other) {
                    None => {
                        for (st, &t) in cluster.iter().enumerate() {
                            if let Some(theirs) = spread(t, other).filter(|&th| tells(mine, th)) {
                                out_tells[sx * n + other].push((st, (mine, theirs)));
                            }
                        }
                    }
                    Some(so) => {
                        for (q, perm) in perms.iter().enumerate() {
                            let (t, tk) = (cluster[perm[sx]], cluster[perm[so]]);
                            if let Some(theirs) = spread(t, tk).filter(|&th| tells(mine, th)) {
                                in_tells[sx * n + other].push((q, (mine, theirs)));
                            }
                        }
                    }
                }
            }
        }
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
            // Each permutation's sums over the chain's sampled observations: (own, moved, checks made). A check
            // against a marker outside the cluster depends on the permutation only through the name `x` takes, so
            // it is summed per (slot of x, name taken) and shared by the permutations that agree there; a check
            // inside the cluster is summed per permutation.
            let mut outside = vec![[0.0; 3]; c * c];
            let mut inside = vec![[0.0; 3]; perms.len()];
            let add = |s: &mut [f64; 3], d: f64, (mine, theirs): ((f64, f64), (f64, f64))| {
                s[0] += deviation(d, mine);
                s[1] += deviation(d, theirs);
                s[2] += 1.0;
            };
            for &g in &chain {
                let Some(sx) = names[g].and_then(|i| slot(i as usize)) else {
                    continue;
                };
                let x = cluster[sx];
                let step = frag_obs[g].len().div_ceil(opts.samples.max(1)).max(1);
                for &(f, k) in frag_obs[g].iter().step_by(step) {
                    let p = obs.points[k];
                    for other in 0..n {
                        let h = holder[f * n + other];
                        if other == x || h == NONE {
                            continue;
                        }
                        let (out, within) = (&out_tells[sx * n + other], &in_tells[sx * n + other]);
                        if out.is_empty() && within.is_empty() {
                            continue;
                        }
                        let d = (p - obs.points[h as usize]).norm();
                        for &(st, m) in out {
                            add(&mut outside[sx * c + st], d, m);
                        }
                        for &(q, m) in within {
                            add(&mut inside[q], d, m);
                        }
                    }
                }
            }
            let sums: Vec<[f64; 3]> = perms
                .iter()
                .zip(&inside)
                .map(|(perm, within)| {
                    (0..c).fold(*within, |s, sx| {
                        let o = outside[sx * c + perm[sx]];
                        [s[0] + o[0], s[1] + o[1], s[2] + o[2]]
                    })
                })
                .collect();
            let own: Vec<f64> = sums.iter().map(|s| s[0]).collect();
            let moved: Vec<f64> = sums.iter().map(|s| s[1]).collect();
            let made: Vec<usize> = sums.iter().map(|s| s[2] as usize).collect();
            let best = (0..perms.len())
                .filter(|&q| {
                    made[q] >= opts.min_checks
                        && moved[q] <= 0.5 * own[q]
                        && own[q] - moved[q] >= opts.gain * made[q] as f64
                })
                .max_by(|&a, &b| (own[a] - moved[a]).total_cmp(&(own[b] - moved[b])));
            let Some(q) = best else {
                continue;
            };
            for &g in &chain {
                if let Some(s) = names[g].and_then(|i| slot(i as usize)) {
                    names[g] = Some(cluster[perms[q][s]] as u32);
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
                obs.fragment.push(k as u32);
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
}
