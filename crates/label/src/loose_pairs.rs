//! Rigid pairs refined from the trial being labelled.
//!
//! A template's rigid pairs are a guess where the template could not see motion: a standing trial shows one pose,
//! in which every pair looks rigid, so a marker's group is topped up with its nearest neighbours, and the wrist
//! that hangs beside the hip joins the pelvis. Once tracking and the votes have named most of the trial, each pair's
//! distance over the frames where both its markers are named tells whether it really is rigid. A pair whose
//! distance swings far beyond its tolerance through the middle of its range (the 10th to the 90th percentile, so
//! a few wrong names do not decide) is not, and is dropped from the checks of the passes that follow.

use crate::boot::BodyModel;
use crate::tracking::Observations;

/// Options of [`drop_loose_pairs`].
#[derive(Debug, Clone, PartialEq)]
pub struct LoosePairOptions {
    /// Frames with both markers named that a pair needs before it is judged.
    pub min_frames: usize,
    /// A pair is loose when its 10th–90th percentile range is over this many times its tolerance.
    pub spread: f64,
}

impl Default for LoosePairOptions {
    fn default() -> Self {
        LoosePairOptions {
            min_frames: 20,
            spread: 2.0,
        }
    }
}

/// The model without the rigid pairs that the named fragments show to be loose (see the module docs), and how
/// many were dropped; `None` when none is.
pub fn drop_loose_pairs(
    model: &BodyModel,
    obs: &Observations,
    names: &[Option<u32>],
    opts: &LoosePairOptions,
) -> Option<(BodyModel, usize)> {
    let n = model.len();
    if model.pairs.is_empty() || n == 0 {
        return None;
    }
    // Up to about 400 frames spread over the trial are enough for percentiles. Each marker's points over them in
    // one column (`seen[a * frames + x]`, frame x of the sample): a pair's distances read two columns straight
    // through, in frame order.
    let step = (obs.frames / 400).max(1);
    let frames = obs.frames.div_ceil(step);
    let mut seen: Vec<Option<nalgebra::Point3<f64>>> = vec![None; n * frames];
    let mut at = vec![None; n];
    for (x, f) in (0..obs.frames).step_by(step).enumerate() {
        obs.named_in_frame(f, names, &mut at);
        for (a, p) in at.iter().enumerate() {
            seen[a * frames + x] = *p;
        }
    }
    let column = |a: usize| &seen[a * frames..(a + 1) * frames];
    // Whether markers a and b stay rigid (their 10th–90th percentile range within `spread` tolerances), or
    // `None` with too few frames naming both.
    let rigid = |a: usize, b: usize, tol: Option<f64>| -> Option<bool> {
        let mut d: Vec<u64> = Vec::with_capacity(frames);
        for (pa, pb) in column(a).iter().zip(column(b)) {
            if let (Some(pa), Some(pb)) = (pa, pb) {
                d.push((pa - pb).norm().to_bits());
            }
        }
        if d.len() < opts.min_frames.max(2) {
            return None;
        }
        Some(judged_rigid(&mut d, tol, opts.spread))
    };
    // A pair one of whose markers is never named is judged by the other's ties to the first one's group: a wrist
    // that swings against the sacrum and the hip bones swings against the unnamed hip bone too.
    let by_group = |a: usize, b: usize| -> Option<bool> {
        let (mut loose, mut tight) = (0, 0);
        for &c in &model.groups[a] {
            if c == b {
                continue;
            }
            match rigid(c, b, None) {
                Some(true) => tight += 1,
                Some(false) => loose += 1,
                None => {}
            }
        }
        (loose + tight >= 2).then_some(tight >= loose)
    };
    let keep: Vec<bool> = model
        .pairs
        .iter()
        .map(|p| {
            rigid(p.a, p.b, Some(p.tol_mm))
                .or_else(|| match (by_group(p.a, p.b), by_group(p.b, p.a)) {
                    (Some(false), _) | (_, Some(false)) => Some(false),
                    _ => None,
                })
                .unwrap_or(true)
        })
        .collect();
    let dropped = keep.iter().filter(|&&k| !k).count();
    if dropped == 0 {
        return None;
    }
    let mut refined = model.clone();
    refined.pairs = model
        .pairs
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(p, _)| p.clone())
        .collect();
    refined.pairs_of = vec![Vec::new(); n];
    for (e, p) in refined.pairs.iter().enumerate() {
        refined.pairs_of[p.a].push(e);
        refined.pairs_of[p.b].push(e);
    }
    Some((refined, dropped))
}

/// Whether distances `d` (their bits; not empty) stay within `spread` tolerances through the middle of their range
/// (the 10th to the 90th percentile), the tolerance `tol` or, without one, one grown with the median.
fn judged_rigid(d: &mut [u64], tol: Option<f64>, spread: f64) -> bool {
    // With the tolerance given, the answer reads only the range between the deciles, which lies within the whole
    // range: a pair whose whole range is within a finite limit is rigid without any selection (most pairs, on
    // the benches 95 %). The deciles are elements of `d`, so at least its least and at most its greatest, in
    // `total_cmp`'s order, which for floats with a clear sign bit is their bits' order (a NaN is the greatest,
    // and fails the test). Within a finite limit every distance is finite, and a rounded difference never
    // shrinks as the minuend grows or the subtrahend shrinks: `hi - lo <= max - min`.
    if let Some(tol) = tol {
        let limit = spread * tol;
        let (least, most, bits) = d.iter().fold((u64::MAX, 0, 0), |(a, b, s), &x| {
            (a.min(x), b.max(x), s | x)
        });
        if bits >> 63 == 0
            && limit.is_finite()
            && f64::from_bits(most) - f64::from_bits(least) <= limit
        {
            return true;
        }
    }
    let (lo, mid, hi) = deciles(d);
    let tol = tol.unwrap_or(8.0 + 0.06 * mid);
    hi - lo <= spread * tol
}

/// The values at the 10th, 50th and 90th percentile positions (`len / 10`, `len / 2`, `len * 9 / 10`) of `d`
/// sorted by `f64::total_cmp`, given as the values' bits; `d` is left partly ordered; not empty.
///
/// Distances are norms, never negative, and `total_cmp` orders floats whose sign bit is clear exactly as their
/// bits order as unsigned integers (positive NaNs above infinity included): then the selections compare the bits
/// themselves, each comparison an integer one. With some sign bit set (a NaN from an invalid operation) the
/// floats are selected with `total_cmp` itself.
fn deciles(d: &mut [u64]) -> (f64, f64, f64) {
    if d.iter().all(|&x| x >> 63 == 0) {
        let (lo, mid, hi) = deciles_by(d, u64::cmp);
        return (f64::from_bits(lo), f64::from_bits(mid), f64::from_bits(hi));
    }
    let mut f: Vec<f64> = d.iter().map(|&x| f64::from_bits(x)).collect();
    deciles_by(&mut f, f64::total_cmp)
}

/// The values at the 10th, 50th and 90th percentile positions of `d` sorted by `cmp`, by three selections instead
/// of a sort, at about a third of its cost.
fn deciles_by<T: Copy>(
    d: &mut [T],
    cmp: impl Fn(&T, &T) -> std::cmp::Ordering + Copy,
) -> (T, T, T) {
    let len = d.len();
    let (below, &mut mid, above) = d.select_nth_unstable_by(len / 2, cmp);
    let lo = if len / 10 < len / 2 {
        *below.select_nth_unstable_by(len / 10, cmp).1
    } else {
        mid
    };
    let hi = if len * 9 / 10 > len / 2 {
        *above
            .select_nth_unstable_by(len * 9 / 10 - len / 2 - 1, cmp)
            .1
    } else {
        mid
    };
    (lo, mid, hi)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::boot::RigidPair;
    use nalgebra::Point3;

    #[test]
    fn the_whole_range_test_agrees_with_the_deciles() {
        // Distances with and without outliers, infinities and NaNs, judged against the sorted deciles.
        for case in 0..400usize {
            let len = 2 + case % 50;
            let mut d: Vec<f64> = (0..len)
                .map(|i| 100.0 + ((i * 37 + case * 11) % 23) as f64 * (case % 7) as f64 * 0.8)
                .collect();
            match case % 9 {
                1 => d[len / 2] = 400.0,
                2 => d[0] = f64::INFINITY,
                3 => d[len - 1] = f64::NAN,
                4 => d[len / 3] = -f64::NAN,
                5 => d.iter_mut().for_each(|x| *x = f64::INFINITY),
                _ => {}
            }
            for tol in [
                Some(3.0),
                Some(14.0),
                Some(f64::INFINITY),
                Some(f64::NAN),
                None,
            ] {
                let mut sorted = d.clone();
                sorted.sort_by(f64::total_cmp);
                let (lo, mid, hi) = (sorted[len / 10], sorted[len / 2], sorted[len * 9 / 10]);
                let want = hi - lo <= 2.0 * tol.unwrap_or(8.0 + 0.06 * mid);
                let mut bits: Vec<u64> = d.iter().map(|x| x.to_bits()).collect();
                assert_eq!(
                    judged_rigid(&mut bits, tol, 2.0),
                    want,
                    "case {case}, {tol:?}"
                );
            }
        }
    }

    #[test]
    fn the_deciles_are_those_of_the_sorted_distances() {
        // Every length from one up, with repeated values, against the sort they replace.
        for len in 1..60usize {
            let mut d: Vec<f64> = (0..len).map(|i| ((i * 37) % 23) as f64 * 1.5).collect();
            // Now and then an infinity, a NaN of either sign (with a negative one the floats' own order is used).
            if len % 7 == 3 {
                d[len / 3] = f64::INFINITY;
                d[len / 2] = f64::NAN;
            }
            if len % 11 == 5 {
                d[len - 1] = -f64::NAN;
            }
            let mut sorted = d.clone();
            sorted.sort_by(f64::total_cmp);
            let want = (sorted[len / 10], sorted[len / 2], sorted[len * 9 / 10]);
            let mut bits: Vec<u64> = d.iter().map(|x| x.to_bits()).collect();
            let got = deciles(&mut bits);
            let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
            assert!(
                same(got.0, want.0) && same(got.1, want.1) && same(got.2, want.2),
                "{len} distances: {got:?} against {want:?}"
            );
        }
    }

    #[test]
    fn a_pair_that_swings_is_dropped_and_a_rigid_one_kept() {
        // Three markers: 0 and 1 stay 100 mm apart, 2 swings from 80 to 300 mm away from 0.
        let mut template = crate::template::Template::paper14();
        template.distances.clear();
        let mut model = BodyModel::new(&template);
        model.pairs = vec![
            RigidPair {
                a: 0,
                b: 1,
                mean_mm: 100.0,
                tol_mm: 14.0,
            },
            RigidPair {
                a: 0,
                b: 2,
                mean_mm: 100.0,
                tol_mm: 14.0,
            },
        ];
        let mut obs = Observations {
            frames: 50,
            start: vec![0],
            ..Default::default()
        };
        for f in 0..50 {
            let swing = 80.0 + 220.0 * (f as f64 / 49.0);
            for (g, p) in [
                Point3::new(0.0, 0.0, 1000.0),
                Point3::new(100.0, 0.0, 1000.0),
                Point3::new(0.0, swing, 1000.0),
            ]
            .into_iter()
            .enumerate()
            {
                obs.points.push(p);
                obs.fragment.push(g as u32);
            }
            obs.start.push(obs.points.len());
        }
        let names = [Some(0), Some(1), Some(2)];
        let (refined, dropped) =
            drop_loose_pairs(&model, &obs, &names, &LoosePairOptions::default()).unwrap();
        assert_eq!(dropped, 1);
        assert_eq!(refined.pairs.len(), 1);
        assert_eq!((refined.pairs[0].a, refined.pairs[0].b), (0, 1));
        assert_eq!(refined.pairs_of[0], vec![0]);
        assert!(refined.pairs_of[2].is_empty());
        // With marker 2 unnamed, nothing is known against the pair: it stays.
        let names = [Some(0), Some(1), None];
        assert!(drop_loose_pairs(&model, &obs, &names, &LoosePairOptions::default()).is_none());
    }

    #[test]
    fn a_never_named_marker_loses_the_pair_its_group_shows_to_be_loose() {
        // Markers 0 and 1 are hip bones, 3 a third one never named, 2 a wrist swinging past them all.
        let mut template = crate::template::Template::paper14();
        template.distances.clear();
        let mut model = BodyModel::new(&template);
        let pair = |a, b| RigidPair {
            a,
            b,
            mean_mm: 150.0,
            tol_mm: 17.0,
        };
        model.pairs = vec![pair(0, 1), pair(3, 2), pair(3, 0)];
        model.groups[3] = vec![0, 1, 2];
        let mut obs = Observations {
            frames: 60,
            start: vec![0],
            ..Default::default()
        };
        for f in 0..60 {
            let swing = 300.0 * (f as f64 * 0.2).sin();
            for (g, p) in [
                Point3::new(0.0, 0.0, 1000.0),
                Point3::new(150.0, 0.0, 1000.0),
                Point3::new(75.0, swing, 850.0),
                Point3::new(75.0, 130.0, 1000.0),
            ]
            .into_iter()
            .enumerate()
            {
                obs.points.push(p);
                obs.fragment.push(g as u32);
            }
            obs.start.push(obs.points.len());
        }
        let names = [Some(0), Some(1), Some(2), None];
        let (refined, dropped) =
            drop_loose_pairs(&model, &obs, &names, &LoosePairOptions::default()).unwrap();
        assert_eq!(dropped, 1);
        let kept: Vec<(usize, usize)> = refined.pairs.iter().map(|p| (p.a, p.b)).collect();
        assert_eq!(kept, vec![(0, 1), (3, 0)]);
    }
}
