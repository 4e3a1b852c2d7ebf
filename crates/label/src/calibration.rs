//! Learning a subject's [`Template`] from a labelled trial.
//!
//! A static calibration trial (the usual case in labs) or a dynamic one. Steps:
//! 1. **Which trajectories are markers**: the io layer already leaves out model outputs (Plug-in Gait angles,
//!    forces, joint centres listed under POINT:ANGLES/FORCES/…); here anonymous trajectories (`*12`, `U7`,
//!    empty names) and trajectories present in fewer than [`CalibrateOptions::min_present`] of the frames are
//!    skipped, and subject prefixes are stripped (`Derrick:LASI` → `LASI`). A label on several trajectories of
//!    one subject names none of them (each is skipped); on trajectories of several subjects, the caller
//!    chooses the subject.
//! 2. **Reference pose**: among the frames with the most markers present, the one whose pair distances are
//!    closest to their medians over the trial (a typical pose, not a transient one). A marker missing there
//!    is placed by a rigid fit (Kabsch) of the nearest frame where it is present.
//! 3. **Pair distances**: mean, sd, min, max over the frames where both markers are present.
//! 4. **Segments**: complete-linkage clustering of markers whose mutual distances stay nearly constant
//!    (sd ≤ `rigid_sd_mm` + `rigid_sd_fraction` × mean). A static trial says nothing about which markers move
//!    together (every distance is constant), so there the fallback groups markers by spatial proximity
//!    (complete linkage, group diameter ≤ `proximity_mm`), and [`Calibration::segments_from`] says so.
//! 5. **Up**: [`crate::axis::detect_up`] on the markers kept.

use std::collections::HashMap;

use nalgebra::Point3;
use trial::{Origin, Trial};

use crate::axis::{self, AxisError, UpAxis};
use crate::template::{PairDistance, Segment, TEMPLATE_FORMAT, Template, TemplateMarker};

/// Settings of [`calibrate`].
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateOptions {
    /// Template name; default: the subject prefix, else "subject".
    pub name: Option<String>,
    /// Keep only trajectories of this subject prefix (`Derrick` for `Derrick:LASI`); needed when a file holds
    /// two subjects.
    pub subject: Option<String>,
    /// Skip trajectories present in fewer than this share of frames.
    pub min_present: f64,
    /// Skip trajectories whose present points are measured (not filled) in fewer than this share of frames.
    pub min_measured: f64,
    /// Absolute part of the rigidity threshold on a pair's distance sd, millimetres.
    pub rigid_sd_mm: f64,
    /// Relative part of the rigidity threshold (share of the pair's mean distance).
    pub rigid_sd_fraction: f64,
    /// The trial counts as static when 90 % of the pairs are rigid by the threshold above.
    pub static_rigid_share: f64,
    /// Largest diameter of a proximity group (static fallback), millimetres.
    pub proximity_mm: f64,
    /// Most frames used for statistics (evenly spaced); keeps long trials quick.
    pub max_frames: usize,
    /// Share of each pair's distances, at each end, left out of its bounds (its min and max): a lab's labelling
    /// has the odd frame with two names swapped (the tennis serve of Kinetics Toolkit has its right wrist and
    /// finger markers 43 mm apart in one frame, 96–106 mm in 98 % of them), and one such frame would set a
    /// bound for the whole template. 0.01, chosen from 0.005, 0.01 and 0.02 (all better than none on the
    /// self-calibrated evaluation); the bounds are widened by 5 mm + 10 % afterwards, which covers real extremes
    /// held for fewer frames.
    pub bounds_trim: f64,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            name: None,
            subject: None,
            min_present: 0.2,
            min_measured: 0.5,
            rigid_sd_mm: 4.0,
            rigid_sd_fraction: 0.01,
            static_rigid_share: 0.9,
            proximity_mm: 250.0,
            max_frames: 1000,
            bounds_trim: 0.01,
        }
    }
}

/// Where the segments came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum SegmentSource {
    /// Markers whose distances stayed constant while the subject moved.
    Motion,
    /// The trial was (nearly) static: markers grouped by spatial proximity, a guess.
    Proximity,
}

/// Why a trajectory did not become a template marker.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Skipped {
    pub label: String,
    pub reason: String,
}

/// A template with the facts of how it was learnt.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub template: Template,
    /// Frame (0-based index into the trial) of the reference pose.
    pub reference_frame: usize,
    /// Trial trajectory index of each template marker, in template order.
    pub source_trajectories: Vec<usize>,
    /// Template markers that were missing in the reference frame and placed by a rigid fit.
    pub placed_by_fit: Vec<String>,
    pub skipped: Vec<Skipped>,
    pub segments_from: SegmentSource,
    pub up: UpAxis,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CalibrationError {
    #[error(
        "no marker trajectory to learn from ({skipped} trajectories skipped: anonymous, too rarely present or of another subject)"
    )]
    NoMarkers { skipped: usize },
    #[error("marker name `{name}` is used by several trajectories ({labels}); choose a subject")]
    DuplicateName { name: String, labels: String },
    #[error(transparent)]
    Axis(#[from] AxisError),
}

/// Splits `Derrick:LASI` into `(Some("Derrick"), "LASI")`.
pub fn split_subject(label: &str) -> (Option<&str>, &str) {
    match label.rsplit_once(':') {
        Some((prefix, name)) => (Some(prefix), name),
        None => (None, label),
    }
}

/// An anonymous trajectory name: empty, `*12` (Vicon), `U7`/`Unlabeled 3`/`Unnamed…` (other systems), or digits.
pub fn is_anonymous(label: &str) -> bool {
    let name = split_subject(label).1.trim();
    let lower = name.to_ascii_lowercase();
    name.is_empty()
        || name.starts_with('*')
        || name.chars().all(|c| c.is_ascii_digit())
        || lower.starts_with("unlabeled")
        || lower.starts_with("unlabelled")
        || lower.starts_with("unnamed")
        || (name.len() > 1
            && name.starts_with(['U', 'u'])
            && name[1..].chars().all(|c| c.is_ascii_digit()))
}

/// Plug-in Gait's virtual points, which some files list among the markers: the segment axes `<SEG>O/A/L/P`
/// (origin, anterior, lateral, proximal of HED, TRX, PEL and the left/right CL, HU, RA, HN, FE, TI, FO, TO
/// segments — Vicon Plug-in Gait Reference Guide, "bones") and the centre of mass.
pub fn is_plug_in_gait_output(name: &str) -> bool {
    const SEGMENTS: [&str; 8] = ["CL", "HU", "RA", "HN", "FE", "TI", "FO", "TO"];
    let n = name.trim();
    if n.eq_ignore_ascii_case("CentreOfMass") || n.eq_ignore_ascii_case("CentreOfMassFloor") {
        return true;
    }
    let b = n.as_bytes();
    if b.len() != 4 || !matches!(b[3], b'O' | b'A' | b'L' | b'P') {
        return false;
    }
    let seg = &n[..3];
    matches!(seg, "HED" | "TRX" | "PEL")
        || (matches!(b[0], b'L' | b'R') && SEGMENTS.contains(&&n[1..3]))
}

/// Learns a template from a labelled trial.
pub fn calibrate(trial: &Trial, opts: &CalibrateOptions) -> Result<Template, CalibrationError> {
    calibrate_with_report(trial, opts).map(|c| c.template)
}

/// [`calibrate`], with how the template was learnt.
pub fn calibrate_with_report(
    trial: &Trial,
    opts: &CalibrateOptions,
) -> Result<Calibration, CalibrationError> {
    // 1. Which trajectories are markers.
    let MarkerSelection {
        kept,
        skipped,
        prefixes,
    } = select_markers(trial, opts)?;
    let idx: Vec<usize> = kept.iter().map(|(j, _)| *j).collect();
    let names: Vec<String> = kept.iter().map(|(_, n)| n.clone()).collect();
    let mut sub = trial.select(&idx);
    sub.labels = names.clone();
    let m = names.len();

    // Frames used for statistics: evenly spaced, at most max_frames.
    let step = sub.frames().div_ceil(opts.max_frames.max(1)).max(1);
    let frames: Vec<usize> = (0..sub.frames()).step_by(step).collect();

    // 3. Pair statistics (needed by 2 and 4).
    let stats = pair_stats(&sub, &frames, opts.bounds_trim);

    // 2. Reference frame.
    let reference_frame = choose_reference(&sub, &frames, &stats);
    let mut placed_by_fit = Vec::new();
    let mut positions: Vec<Point3<f64>> = Vec::with_capacity(m);
    for (k, name) in names.iter().enumerate() {
        match sub.get(reference_frame, k) {
            Some(p) => positions.push(p),
            None => {
                placed_by_fit.push(name.clone());
                positions.push(place_missing(&sub, reference_frame, k));
            }
        }
    }

    // 4. Segments.
    let rigid_limit = |s: &PairStat| opts.rigid_sd_mm + opts.rigid_sd_fraction * s.mean;
    let co_min = (frames.len() / 10).max(2);
    let pair_count = m * (m - 1) / 2;
    let rigid_pairs = stats
        .iter()
        .filter(|s| s.n >= co_min && s.sd() <= rigid_limit(s))
        .count();
    let is_static =
        frames.len() < 10 || (rigid_pairs as f64) >= opts.static_rigid_share * pair_count as f64;
    let (groups, segments_from) = if is_static {
        // Linkage value: distance in the reference pose relative to the allowed diameter.
        let link = |a: usize, b: usize| (positions[a] - positions[b]).norm() / opts.proximity_mm;
        (complete_linkage(m, link), SegmentSource::Proximity)
    } else {
        let link = |a: usize, b: usize| {
            let s = &stats[pair_index(m, a, b)];
            if s.n < co_min {
                f64::INFINITY
            } else {
                s.sd() / rigid_limit(s)
            }
        };
        (complete_linkage(m, link), SegmentSource::Motion)
    };
    let segments = groups
        .into_iter()
        .enumerate()
        .map(|(g, members)| Segment {
            name: format!("seg{:02}_{}", g + 1, names[members[0]]),
            markers: members.iter().map(|&k| names[k].clone()).collect(),
        })
        .collect();

    // 5. Up.
    let up = axis::detect_up(&sub)?;

    let mut distances = Vec::with_capacity(pair_count);
    for a in 0..m {
        for b in a + 1..m {
            let s = &stats[pair_index(m, a, b)];
            if s.n >= 2 {
                distances.push(PairDistance {
                    a: names[a].clone(),
                    b: names[b].clone(),
                    mean_mm: s.mean,
                    sd_mm: s.sd(),
                    min_mm: s.min,
                    max_mm: s.max,
                });
            }
        }
    }
    let name = opts
        .name
        .clone()
        .or_else(|| opts.subject.clone())
        .or_else(|| prefixes.first().cloned());
    let template = Template {
        format: TEMPLATE_FORMAT,
        name: name.unwrap_or_else(|| "subject".into()),
        up: up.as_array(),
        markers: names
            .iter()
            .zip(&positions)
            .map(|(n, p)| TemplateMarker {
                name: n.clone(),
                position: [p.x, p.y, p.z],
            })
            .collect(),
        segments,
        distances,
    };
    Ok(Calibration {
        template,
        reference_frame,
        source_trajectories: idx,
        placed_by_fit,
        skipped,
        segments_from,
        up,
    })
}

/// The marker trajectories of a labelled trial (step 1 of [`calibrate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerSelection {
    /// (trajectory index, name without prefix), in trial order.
    pub kept: Vec<(usize, String)>,
    pub skipped: Vec<Skipped>,
    /// Subject prefixes seen among the kept trajectories.
    pub prefixes: Vec<String>,
}

/// Which trajectories of a labelled trial are markers of one subject (see the module doc, step 1).
pub fn select_markers(
    trial: &Trial,
    opts: &CalibrateOptions,
) -> Result<MarkerSelection, CalibrationError> {
    let mut skipped = Vec::new();
    let mut kept: Vec<(usize, String)> = Vec::new();
    let mut prefixes: Vec<String> = Vec::new();
    for (j, label) in trial.labels.iter().enumerate() {
        let (prefix, name) = split_subject(label);
        let skip = |reason: String| Skipped {
            label: label.clone(),
            reason,
        };
        if is_anonymous(label) {
            skipped.push(skip("anonymous trajectory".into()));
            continue;
        }
        if let Some(want) = &opts.subject
            && prefix != Some(want.as_str())
        {
            skipped.push(skip(format!("not of subject {want}")));
            continue;
        }
        let present = trial.present_fraction(j);
        if present < opts.min_present {
            skipped.push(skip(format!(
                "present in {:.0}% of frames",
                100.0 * present
            )));
            continue;
        }
        // A scalar model output stored as a point (leg length, arch height) has two coordinates exactly zero.
        let zeros = |p: trial::Point3<f64>| p.iter().filter(|c| **c == 0.0).count();
        if trial.trajectory(j).flatten().all(|p| zeros(p) >= 2) {
            skipped.push(skip(
                "a scalar stored as a point (two coordinates always 0)".into(),
            ));
            continue;
        }
        if is_plug_in_gait_output(name) {
            skipped.push(skip(
                "Plug-in Gait virtual point (segment axes or centre of mass)".into(),
            ));
            continue;
        }
        if let Some(p) = prefix
            && !prefixes.iter().any(|q| q == p)
        {
            prefixes.push(p.to_string());
        }
        kept.push((j, name.trim().to_string()));
    }
    // Model outputs a file does not list as such (virtual markers, joint centres) are written with residual 0,
    // which the io layer reads as filled: a trajectory that is (almost) never measured is not a marker — but
    // only if the file measures anything at all (some processed files write residual 0 everywhere).
    let measured_share = |j: usize| {
        let present = trial.trajectory(j).filter(Option::is_some).count();
        let measured = (0..trial.frames())
            .filter(|&f| trial.get(f, j).is_some() && trial.origin(f, j) == Origin::Measured)
            .count();
        measured as f64 / present.max(1) as f64
    };
    if kept
        .iter()
        .any(|&(j, _)| measured_share(j) >= opts.min_measured)
    {
        kept.retain(|&(j, _)| {
            let share = measured_share(j);
            let keep = share >= opts.min_measured;
            if !keep {
                skipped.push(Skipped {
                    label: trial.labels[j].clone(),
                    reason: format!(
                        "measured in only {:.0}% of its frames (a model output?)",
                        100.0 * share
                    ),
                });
            }
            keep
        });
    }
    if kept.is_empty() {
        return Err(CalibrationError::NoMarkers {
            skipped: skipped.len(),
        });
    }
    let mut by_name: HashMap<String, Vec<usize>> = HashMap::new();
    for (j, name) in &kept {
        by_name.entry(name.clone()).or_default().push(*j);
    }
    // One label on several trajectories of one subject (Motion Analysis's Walk1.c3d writes its virtual VMID three
    // times, at the mid-pelvis, mid-hip and mid-shoulder points): no trajectory of them can be told to be the
    // marker, so none is. The same name under different subjects' prefixes is another matter: the caller picks
    // the subject (below).
    let same_label = |js: &[usize]| js.iter().all(|&j| trial.labels[j] == trial.labels[js[0]]);
    // (trajectory, how many trajectories carry its label), in trajectory order.
    let mut ambiguous: Vec<(usize, usize)> = by_name
        .values()
        .filter(|js| js.len() > 1 && same_label(js))
        .flat_map(|js| js.iter().map(move |&j| (j, js.len())))
        .collect();
    ambiguous.sort_unstable();
    if !ambiguous.is_empty() {
        kept.retain(|(j, _)| !ambiguous.iter().any(|a| a.0 == *j));
        for &(j, count) in &ambiguous {
            skipped.push(Skipped {
                label: trial.labels[j].clone(),
                reason: format!("its name is on {count} trajectories"),
            });
        }
    }
    if let Some((name, js)) = kept
        .iter()
        .map(|(_, n)| (n, &by_name[n.as_str()]))
        .find(|(_, js)| js.len() > 1)
    {
        let labels = js
            .iter()
            .map(|&j| trial.labels[j].as_str())
            .collect::<Vec<_>>()
            .join(", ");
        return Err(CalibrationError::DuplicateName {
            name: name.clone(),
            labels,
        });
    }
    Ok(MarkerSelection {
        kept,
        skipped,
        prefixes,
    })
}

/// Running statistics of one pair's distance (Welford).
#[derive(Debug, Clone, Copy)]
struct PairStat {
    n: usize,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl PairStat {
    fn sd(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            (self.m2 / (self.n - 1) as f64).sqrt()
        }
    }
}

/// Index of pair (a, b), a ≠ b, in the upper-triangle order (0,1), (0,2), …, (1,2), …
fn pair_index(m: usize, a: usize, b: usize) -> usize {
    let (a, b) = if a < b { (a, b) } else { (b, a) };
    a * (2 * m - a - 1) / 2 + (b - a - 1)
}

/// Calls `visit(pair, distance)` for every pair of markers present together in each of `frames` (pairs in
/// [`pair_index`] order).
fn each_pair_distance(t: &Trial, frames: &[usize], mut visit: impl FnMut(usize, f64)) {
    let m = t.markers();
    for &f in frames {
        let pts = t.frame(f);
        for (a, pa) in pts.iter().enumerate() {
            let Some(pa) = pa else { continue };
            for (b, pb) in pts.iter().enumerate().skip(a + 1) {
                let Some(pb) = pb else { continue };
                visit(pair_index(m, a, b), (pa - pb).norm());
            }
        }
    }
}

/// Each pair's distance statistics over `frames`. With `trim` > 0 its min and max are the `trim` and
/// `1 − trim` quantiles of its distances (the sample of that rank; [`CalibrateOptions::bounds_trim`] says why),
/// from the same pass over the frames.
fn pair_stats(t: &Trial, frames: &[usize], trim: f64) -> Vec<PairStat> {
    let m = t.markers();
    let mut stats = vec![
        PairStat {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY
        };
        m * m.saturating_sub(1) / 2
    ];
    let mut kept: Vec<Vec<f32>> = vec![Vec::new(); if trim > 0.0 { stats.len() } else { 0 }];
    each_pair_distance(t, frames, |pair, d| {
        let s = &mut stats[pair];
        s.n += 1;
        let delta = d - s.mean;
        s.mean += delta / s.n as f64;
        s.m2 += delta * (d - s.mean);
        s.min = s.min.min(d);
        s.max = s.max.max(d);
        if let Some(v) = kept.get_mut(pair) {
            v.push(d as f32);
        }
    });
    for (s, v) in stats.iter_mut().zip(kept.iter_mut()) {
        if v.len() < 2 {
            continue;
        }
        // Two order statistics, each found by selection rather than by sorting the whole list (a sort of every
        // pair's distances was half of calibrating an 84-marker walk). Under `total_cmp` the value of a rank is the
        // same however the rest is ordered, so both are the sorted list's entries to the bit.
        let k = ((trim * v.len() as f64) as usize).min(v.len() - 1);
        let top = v.len() - 1 - k;
        s.min = f64::from(*v.select_nth_unstable_by(k, f32::total_cmp).1);
        s.max = f64::from(*v.select_nth_unstable_by(top, f32::total_cmp).1);
    }
    stats
}

/// The frame with the most markers present whose pair distances deviate least (median absolute deviation
/// over pairs) from the pairs' mean distances.
fn choose_reference(t: &Trial, frames: &[usize], stats: &[PairStat]) -> usize {
    let m = t.markers();
    let count = |f: usize| t.frame(f).iter().flatten().count();
    let best = frames.iter().map(|&f| count(f)).max().unwrap_or(0);
    let candidates: Vec<usize> = frames
        .iter()
        .copied()
        .filter(|&f| count(f) == best)
        .collect();
    // Score at most 300 candidates, evenly spaced: the pose changes slowly.
    let step = candidates.len().div_ceil(300).max(1);
    let mut devs = Vec::with_capacity(m * m / 2);
    let mut best_frame = candidates.first().copied().unwrap_or(0);
    let mut best_score = f64::INFINITY;
    for &f in candidates.iter().step_by(step) {
        devs.clear();
        let pts = t.frame(f);
        for a in 0..m {
            let Some(pa) = pts[a] else { continue };
            for b in a + 1..m {
                let Some(pb) = pts[b] else { continue };
                let s = &stats[pair_index(m, a, b)];
                devs.push(((pa - pb).norm() - s.mean).abs());
            }
        }
        let score = axis::median(&mut devs);
        if score < best_score {
            best_score = score;
            best_frame = f;
        }
    }
    best_frame
}

/// Position of marker `k` in frame `f` where it is missing: from the nearest frame where it is present, moved
/// by the rigid transform that best maps that frame's other markers onto frame `f` (Kabsch).
fn place_missing(t: &Trial, f: usize, k: usize) -> Point3<f64> {
    let n = t.frames();
    let nearest = (1..n)
        .flat_map(|d| [f.checked_sub(d), Some(f + d)])
        .flatten()
        .find(|&g| g < n && t.get(g, k).is_some());
    let Some(g) = nearest else {
        return Point3::origin();
    };
    let Some(p) = t.get(g, k) else {
        return Point3::origin();
    };
    let pairs: Vec<(Point3<f64>, Point3<f64>)> = (0..t.markers())
        .filter_map(|j| Some((t.get(g, j)?, t.get(f, j)?)))
        .collect();
    match crate::registration::rigid_fit(&pairs) {
        Some((rot, from_c, to_c)) => to_c + rot * (p - from_c),
        None => p,
    }
}

/// Complete-linkage agglomerative clustering: merges the closest clusters while their linkage (the largest
/// `link` between members) is ≤ 1. Returns groups of indices, each sorted, groups ordered by first member.
#[allow(clippy::needless_range_loop)] // a symmetric matrix reads best indexed
fn complete_linkage(n: usize, link: impl Fn(usize, usize) -> f64) -> Vec<Vec<usize>> {
    let mut clusters: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    let mut d = vec![vec![0.0; n]; n];
    for a in 0..n {
        for b in a + 1..n {
            let v = link(a, b);
            d[a][b] = v;
            d[b][a] = v;
        }
    }
    let mut alive: Vec<bool> = vec![true; n];
    loop {
        let mut best = (f64::INFINITY, 0, 0);
        for a in 0..n {
            if !alive[a] {
                continue;
            }
            for b in a + 1..n {
                if alive[b] && d[a][b] < best.0 {
                    best = (d[a][b], a, b);
                }
            }
        }
        let (v, a, b) = best;
        if v > 1.0 || !v.is_finite() {
            break;
        }
        let moved = std::mem::take(&mut clusters[b]);
        clusters[a].extend(moved);
        alive[b] = false;
        for c in 0..n {
            if alive[c] && c != a {
                let v = d[a][c].max(d[b][c]);
                d[a][c] = v;
                d[c][a] = v;
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = clusters.into_iter().filter(|c| !c.is_empty()).collect();
    for g in &mut groups {
        g.sort_unstable();
    }
    groups.sort_by_key(|g| g[0]);
    groups
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_and_anonymous_names() {
        assert_eq!(split_subject("Derrick:LASI"), (Some("Derrick"), "LASI"));
        assert_eq!(split_subject("LASI"), (None, "LASI"));
        for a in ["*12", "U7", "Unlabeled 3", "", "17"] {
            assert!(is_anonymous(a), "{a}");
        }
        for n in ["LASI", "Derrick:LASI", "UPA", "CBHD"] {
            assert!(!is_anonymous(n), "{n}");
        }
        for v in ["HEDO", "LFEP", "RTOA", "TRXL", "PELP", "CentreOfMass"] {
            assert!(is_plug_in_gait_output(v), "{v}");
        }
        for n in [
            "LFHD", "LTOE", "RHEE", "LKNE", "LTIB", "LFIN", "RASI", "CLAV", "LELB", "LSHO",
        ] {
            assert!(!is_plug_in_gait_output(n), "{n}");
        }
    }

    #[test]
    fn pair_index_enumerates_the_upper_triangle() {
        let m = 5;
        let mut k = 0;
        for a in 0..m {
            for b in a + 1..m {
                assert_eq!(pair_index(m, a, b), k);
                assert_eq!(pair_index(m, b, a), k);
                k += 1;
            }
        }
    }

    #[test]
    fn complete_linkage_needs_every_pair_close() {
        // 0–1 and 1–2 close, 0–2 far: complete linkage must not chain them.
        let d = |a: usize, b: usize| {
            if (a, b) == (0, 2) || (a, b) == (2, 0) {
                5.0
            } else {
                0.5
            }
        };
        let groups = complete_linkage(3, d);
        assert_eq!(groups.len(), 2);
    }

    fn synthetic_walker() -> Trial {
        let opts = crate::synthetic::TurningOptions {
            frames: 240,
            occlusion: 0.03,
            ..Default::default()
        };
        let mut t = crate::synthetic::labelled_turning_figure(&opts);
        for l in &mut t.labels {
            *l = format!("Sim:{l}");
        }
        // A ghost and a marker seen only twice: neither may become a template marker.
        let ghost = t.add_trajectory("*7".into());
        let rare = t.add_trajectory("Sim:LFIN".into());
        for f in [3, 4] {
            t.set(f, ghost, Some(Point3::new(1.0, 2.0, 3.0)));
            t.set(f, rare, Some(Point3::new(4.0, 5.0, 6.0)));
        }
        t
    }

    #[test]
    fn a_dynamic_trial_gives_names_segments_and_up() {
        let trial = synthetic_walker();
        let c = calibrate_with_report(&trial, &CalibrateOptions::default()).unwrap();
        let t = &c.template;
        assert_eq!(t.name, "Sim");
        assert_eq!(
            t.marker_names().collect::<Vec<_>>(),
            Template::paper14().marker_names().collect::<Vec<_>>()
        );
        assert_eq!(c.skipped.len(), 2);
        assert_eq!(t.up, [0.0, 0.0, 1.0]);
        assert_eq!(c.segments_from, SegmentSource::Motion);
        // The legs swing about a hip that carries no marker: each leg is one rigid group.
        // (Markers near the hip's axis, like CBHD far above it, may join: their distance barely changes.)
        let left_leg = &t.segment_of("LTHI").unwrap().markers;
        for m in ["LSHN", "LANK"] {
            assert!(left_leg.iter().any(|n| n == m), "{left_leg:?}");
        }
        assert!(
            left_leg
                .iter()
                .all(|n| !n.starts_with('R') && !n.ends_with("WA")),
            "{left_leg:?}"
        );
        assert!(
            t.segment_of("LWA")
                .unwrap()
                .markers
                .contains(&"LELB".to_string())
        );
        // The reference pose is a real frame with every marker present.
        let f = c.reference_frame;
        for (k, m) in t.markers.iter().enumerate() {
            assert_eq!(trial.get(f, k), Some(Point3::from(m.position)));
        }
        // Rigid pairs have a small sd, pairs across the swinging hip a large one.
        assert!(t.distance("LTHI", "LANK").unwrap().sd_mm < 3.0);
        assert!(t.distance("LANK", "RANK").unwrap().sd_mm > 30.0);
    }

    #[test]
    fn one_frame_with_two_names_swapped_does_not_set_the_bounds() {
        let mut trial =
            crate::synthetic::labelled_turning_figure(&crate::synthetic::TurningOptions {
                frames: 240,
                ..Default::default()
            });
        let (wrist, elbow) = (
            trial.index_of("LWA").expect("LWA"),
            trial.index_of("LELB").expect("LELB"),
        );
        let clean = calibrate(&trial, &CalibrateOptions::default()).expect("calibrates");
        let d = |t: &Template| t.distance("LWA", "LSHO").expect("a pair").clone();
        // The lab's labelling swaps the wrist and elbow names in one frame: the wrist's distance to the shoulder
        // there is the elbow's.
        let (pw, pe) = (trial.get(100, wrist), trial.get(100, elbow));
        trial.set(100, wrist, pe);
        trial.set(100, elbow, pw);
        let swapped = calibrate(&trial, &CalibrateOptions::default()).expect("calibrates");
        assert!(
            d(&swapped).min_mm >= d(&clean).min_mm - 1.0,
            "{:?} {:?}",
            d(&swapped),
            d(&clean)
        );
        // Without the trimming, that one frame is the pair's minimum.
        let untrimmed = calibrate(
            &trial,
            &CalibrateOptions {
                bounds_trim: 0.0,
                ..CalibrateOptions::default()
            },
        )
        .expect("calibrates");
        assert!(
            d(&untrimmed).min_mm < d(&clean).min_mm - 50.0,
            "{:?}",
            d(&untrimmed)
        );
    }

    #[test]
    fn a_static_trial_falls_back_to_proximity_groups() {
        let trial = crate::synthetic::labelled_turning_figure(
            &crate::synthetic::TurningOptions::standing(50),
        );
        let c = calibrate_with_report(&trial, &CalibrateOptions::default()).unwrap();
        assert_eq!(c.segments_from, SegmentSource::Proximity);
        // Every group fits in the proximity diameter of the reference pose.
        for s in &c.template.segments {
            for a in &s.markers {
                for b in &s.markers {
                    assert!(c.template.distance(a, b).map_or(0.0, |d| d.mean_mm) <= 250.0 + 3.0);
                }
            }
        }
    }

    #[test]
    fn two_subjects_need_a_choice() {
        let mut t = crate::synthetic::labelled_turning_figure(&crate::synthetic::TurningOptions {
            frames: 30,
            ..Default::default()
        });
        let n = t.markers();
        for k in 0..n {
            let name = t.labels[k].clone();
            t.labels[k] = format!("A:{name}");
            let j = t.add_trajectory(format!("B:{name}"));
            for f in 0..t.frames() {
                let p = t
                    .get(f, k)
                    .map(|p| p + nalgebra::Vector3::new(2000.0, 0.0, 0.0));
                t.set(f, j, p);
            }
        }
        let err = calibrate(&t, &CalibrateOptions::default()).unwrap_err();
        assert!(
            matches!(err, CalibrationError::DuplicateName { .. }),
            "{err}"
        );
        let b = calibrate(
            &t,
            &CalibrateOptions {
                subject: Some("B".into()),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(b.markers.len(), n);
        assert!(b.markers[0].position[0] > 1000.0);
    }

    #[test]
    fn a_name_on_two_trajectories_of_one_subject_is_left_out_and_said_why() {
        let mut t = crate::synthetic::labelled_turning_figure(&crate::synthetic::TurningOptions {
            frames: 30,
            ..Default::default()
        });
        let n = t.markers();
        // A second "LTHI" 100 mm beside the first, as Motion Analysis's Jump2.c3d has two "LKNE" knee markers.
        let k = t.index_of("LTHI").expect("the figure's thigh");
        let j = t.add_trajectory("LTHI".into());
        for f in 0..t.frames() {
            let p = t
                .get(f, k)
                .map(|p| p + nalgebra::Vector3::new(0.0, 100.0, 0.0));
            t.set(f, j, p);
        }
        let c = calibrate_with_report(&t, &CalibrateOptions::default()).expect("calibrates");
        assert_eq!(c.template.markers.len(), n - 1);
        assert!(c.template.index_of("LTHI").is_none());
        let why: Vec<&Skipped> = c.skipped.iter().filter(|s| s.label == "LTHI").collect();
        assert_eq!(why.len(), 2, "{:?}", c.skipped);
        assert!(
            why.iter()
                .all(|s| s.reason == "its name is on 2 trajectories")
        );
    }
}
