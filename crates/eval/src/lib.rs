//! Turn a labelled trial into realistic unlabelled input, and score a labeller against the truth it hid.
//!
//! - [`corrupt`]: the protocols. `clean` removes the names and shuffles the fragments (or, for
//!   [`InputForm::Points`], every frame's points); real gaps stay. `soma` (after SOMA, Ghorbani & Black 2021, made
//!   realistic) adds per-frame occlusion of up to 5 markers (partly in bursts), up to 3 ghost points per frame
//!   (Gaussian around the frame's median point with the markers' per-axis spread, each living a few frames), and
//!   50 extra fragment breaks. [`Rotate`] turns and moves the whole trial.
//! - [`score`]: accuracy (share of real-marker observations given their true name), macro F1 over the names plus a
//!   "no name" class (ghosts and markers outside the template), tracklet accuracy.
//! - [`evaluate`]: corrupt, label with a [`Method`] (the robust labeller or the paper's), score — timing the
//!   labelling alone.
//!
//! ```
//! use swarmlabel_eval::{corrupt, CorruptOptions, Protocol};
//! use label::synthetic::{labelled_turning_figure, TurningOptions};
//! let truth = labelled_turning_figure(&TurningOptions { frames: 50, ..Default::default() });
//! let names = truth.labels.clone();
//! let c = corrupt(&truth, &names, &CorruptOptions { protocol: Protocol::Soma, ..Default::default() });
//! // Ghosts were added, and no input trajectory keeps a marker name.
//! assert!(c.ghost_observations > 0);
//! assert!(c.input.labels.iter().all(|l| l.starts_with('*')));
//! ```
#![deny(clippy::unwrap_used)]

use std::time::Instant;

use label::auto::{AutoOptions, InputKind};
use label::template::Template;
use nalgebra::{Point3, Rotation3, Unit, UnitQuaternion, Vector3};
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use trial::Trial;

/// How the truth is hidden.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    #[default]
    Clean,
    Soma,
}

/// How the whole trial is moved before labelling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Rotate {
    #[default]
    None,
    /// A random heading about the vertical, and a random offset.
    Yaw,
    /// A uniformly random rotation, and a random offset.
    So3,
}

/// What the labeller receives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum InputForm {
    /// Fragments, as Vicon and Qualisys export unlabelled trajectories.
    #[default]
    Tracklets,
    /// Each frame a bag of points in random order.
    Points,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CorruptOptions {
    pub protocol: Protocol,
    pub rotate: Rotate,
    pub input: InputForm,
    pub seed: u64,
    /// The vertical of the trial (for `Rotate::Yaw`).
    pub up: [f64; 3],
    pub max_occluded: usize,
    pub max_ghosts: usize,
    pub breaks: usize,
}

impl Default for CorruptOptions {
    fn default() -> Self {
        CorruptOptions {
            protocol: Protocol::Clean,
            rotate: Rotate::None,
            input: InputForm::Tracklets,
            seed: 1,
            up: [0.0, 0.0, 1.0],
            max_occluded: 5,
            max_ghosts: 3,
            breaks: 50,
        }
    }
}

/// An unlabelled input with the truth it hides.
#[derive(Debug, Clone)]
pub struct Corrupted {
    pub input: Trial,
    /// Frame-major `frames × input columns`: the template marker index of each input point; `None` for a ghost, a
    /// marker outside the template, or an empty cell.
    pub truth: Vec<Option<u32>>,
    /// Whether each cell is an added ghost.
    pub ghost: Vec<bool>,
    /// Whether each cell comes from a trajectory the ground truth leaves anonymous (`*12`, `U7`: a point the lab
    /// did not label). What it is, is unknown, so it is not scored: naming it is neither right nor wrong.
    pub unknown: Vec<bool>,
    pub ghost_observations: usize,
    pub occluded_observations: usize,
}

/// An input point with its truth: position, template marker index, whether it is a ghost, whether its truth is
/// unknown.
type Cell = (Point3<f64>, Option<u32>, bool, bool);

struct Rng(Xoshiro256PlusPlus);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(Xoshiro256PlusPlus::seed_from_u64(seed))
    }
    fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }
    fn normal(&mut self) -> f64 {
        // Box–Muller.
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn bare(name: &str) -> &str {
    name.rsplit(':').next().unwrap_or(name)
}

/// Hides the names of a labelled trial by the chosen protocol. `names` are the template's marker names; a
/// trajectory of the truth whose name is not among them counts as "no name".
pub fn corrupt(labelled: &Trial, names: &[String], options: &CorruptOptions) -> Corrupted {
    let mut rng = Rng::new(options.seed);
    let (frames, nt) = (labelled.frames(), labelled.markers());
    let truth_of: Vec<Option<u32>> = labelled
        .labels
        .iter()
        .map(|l| names.iter().position(|n| n == bare(l)).map(|i| i as u32))
        .collect();
    let unknown_of: Vec<bool> = labelled
        .labels
        .iter()
        .map(|l| label::calibration::is_anonymous(l))
        .collect();
    // Rotation and offset.
    let transform = match options.rotate {
        Rotate::None => None,
        Rotate::Yaw => {
            let up = Unit::new_normalize(Vector3::from(options.up));
            Some(Rotation3::from_axis_angle(
                &up,
                std::f64::consts::TAU * rng.uniform(),
            ))
        }
        Rotate::So3 => {
            // Uniform random unit quaternion (Shoemake 1992).
            let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
            let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
            let t = std::f64::consts::TAU;
            let q = nalgebra::Quaternion::new(
                b * (t * u3).cos(),
                a * (t * u2).sin(),
                a * (t * u2).cos(),
                b * (t * u3).sin(),
            );
            Some(UnitQuaternion::from_quaternion(q).to_rotation_matrix())
        }
    };
    let offset = match options.rotate {
        Rotate::None => Vector3::zeros(),
        _ => {
            Vector3::new(
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            ) * 4000.0
        }
    };
    let moved = |p: Point3<f64>| match &transform {
        Some(r) => r * p + offset,
        None => p,
    };
    // Cells: (frame, source trajectory or ghost id) with point. Start from the truth's observations.
    let mut present: Vec<Option<Point3<f64>>> = vec![None; frames * nt];
    for f in 0..frames {
        for t in 0..nt {
            present[f * nt + t] = labelled.get(f, t).map(moved);
        }
    }
    let mut occluded_observations = 0;
    // Break points: (frame, trajectory) where a new fragment starts although the point is present.
    let mut breaks = vec![false; frames * nt];
    let mut ghosts: Vec<(usize, usize, Vector3<f64>)> = Vec::new(); // (first frame, last frame, offset)
    if options.protocol == Protocol::Soma {
        // Occlusion: bursts of 1 frame (half of them) or 2–20 frames, at most `max_occluded` at once.
        let mut active: Vec<(usize, usize)> = Vec::new(); // (trajectory, frames left)
        for f in 0..frames {
            active.retain(|a| a.1 > 0);
            let target = rng.below(options.max_occluded + 1);
            let mut tries = 0;
            while active.len() < target && tries < 20 {
                tries += 1;
                let t = rng.below(nt.max(1));
                if nt == 0 || present[f * nt + t].is_none() || active.iter().any(|a| a.0 == t) {
                    continue;
                }
                let len = if rng.uniform() < 0.5 {
                    1
                } else {
                    2 + rng.below(19)
                };
                active.push((t, len));
            }
            for a in &mut active {
                if present[f * nt + a.0].take().is_some() {
                    occluded_observations += 1;
                }
                a.1 -= 1;
            }
        }
        // Ghosts around the frame's median, with the frame's per-axis spread, living 1–10 frames.
        let mut alive: Vec<usize> = Vec::new(); // indices into ghosts
        for f in 0..frames {
            alive.retain(|&g| ghosts[g].1 >= f);
            let target = rng.below(options.max_ghosts + 1);
            if alive.len() < target
                && let Some((_, sd)) = frame_stats(&present[f * nt..(f + 1) * nt])
            {
                while alive.len() < target {
                    let off = Vector3::new(
                        rng.normal() * sd.x,
                        rng.normal() * sd.y,
                        rng.normal() * sd.z,
                    );
                    let life = 1 + rng.below(10);
                    ghosts.push((f, (f + life - 1).min(frames.saturating_sub(1)), off));
                    alive.push(ghosts.len() - 1);
                }
            }
        }
        // Extra breaks of fragments.
        let candidates: Vec<usize> = (1..frames)
            .flat_map(|f| (0..nt).map(move |t| (f, t)))
            .filter(|&(f, t)| present[f * nt + t].is_some() && present[(f - 1) * nt + t].is_some())
            .map(|(f, t)| f * nt + t)
            .collect();
        for _ in 0..options.breaks.min(candidates.len()) {
            breaks[candidates[rng.below(candidates.len())]] = true;
        }
    }
    // Fragments: (trajectory or ghost, first frame, last frame).
    #[derive(Clone, Copy)]
    enum Source {
        Marker(usize),
        Ghost(usize),
    }
    let mut fragments: Vec<(Source, usize, usize)> = Vec::new();
    for t in 0..nt {
        let mut start = None;
        for f in 0..=frames {
            let here = f < frames && present[f * nt + t].is_some();
            let broken = f < frames && breaks[f * nt + t];
            if let Some(s) = start
                && (!here || broken)
            {
                fragments.push((Source::Marker(t), s, f - 1));
                start = None;
            }
            if here && start.is_none() {
                start = Some(f);
            }
        }
    }
    for (g, &(a, b, _)) in ghosts.iter().enumerate() {
        fragments.push((Source::Ghost(g), a, b));
    }
    let medians: Vec<Option<Point3<f64>>> = (0..frames)
        .map(|f| frame_stats(&present[f * nt..(f + 1) * nt]).map(|(m, _)| m))
        .collect();
    let ghost_point =
        |g: usize, f: usize| -> Option<Point3<f64>> { medians[f].map(|m| m + ghosts[g].2) };
    // Columns of the input.
    let columns: usize;
    // (frame, column, point, truth, ghost)
    let mut cells: Vec<(usize, usize, Cell)> = Vec::new();
    match options.input {
        InputForm::Tracklets => {
            // Shuffle the fragments, then pack them into columns, leaving at least one empty frame between two
            // fragments of a column so that a column never joins two fragments into one.
            for i in (1..fragments.len()).rev() {
                fragments.swap(i, rng.below(i + 1));
            }
            let mut order: Vec<usize> = (0..fragments.len()).collect();
            order.sort_by_key(|&i| fragments[i].1);
            let mut column_end: Vec<usize> = Vec::new();
            let mut column_of = vec![0; fragments.len()];
            for &i in &order {
                let (_, a, b) = fragments[i];
                let free: Vec<usize> = (0..column_end.len())
                    .filter(|&c| column_end[c] + 1 < a)
                    .collect();
                let c = if free.is_empty() {
                    column_end.push(0);
                    column_end.len() - 1
                } else {
                    free[rng.below(free.len())]
                };
                column_end[c] = b;
                column_of[i] = c;
            }
            columns = column_end.len();
            for (i, &(src, a, b)) in fragments.iter().enumerate() {
                for f in a..=b {
                    match src {
                        Source::Marker(t) => {
                            if let Some(p) = present[f * nt + t] {
                                cells.push((
                                    f,
                                    column_of[i],
                                    (p, truth_of[t], false, unknown_of[t]),
                                ));
                            }
                        }
                        Source::Ghost(g) => {
                            if let Some(p) = ghost_point(g, f) {
                                cells.push((f, column_of[i], (p, None, true, false)));
                            }
                        }
                    }
                }
            }
        }
        InputForm::Points => {
            let mut per_frame: Vec<Vec<Cell>> = vec![Vec::new(); frames];
            for &(src, a, b) in &fragments {
                for f in a..=b {
                    match src {
                        Source::Marker(t) => {
                            if let Some(p) = present[f * nt + t] {
                                per_frame[f].push((p, truth_of[t], false, unknown_of[t]));
                            }
                        }
                        Source::Ghost(g) => {
                            if let Some(p) = ghost_point(g, f) {
                                per_frame[f].push((p, None, true, false));
                            }
                        }
                    }
                }
            }
            columns = per_frame.iter().map(Vec::len).max().unwrap_or(0);
            for (f, pts) in per_frame.iter_mut().enumerate() {
                for i in (1..pts.len()).rev() {
                    pts.swap(i, rng.below(i + 1));
                }
                for (c, &cell) in pts.iter().enumerate() {
                    cells.push((f, c, cell));
                }
            }
        }
    }
    let mut input = Trial::new(
        (0..columns).map(|c| format!("*{c}")).collect(),
        frames,
        labelled.rate_hz,
    );
    input.first_frame = labelled.first_frame;
    let mut truth = vec![None; frames * columns];
    let mut ghost = vec![false; frames * columns];
    let mut unknown = vec![false; frames * columns];
    let mut ghost_observations = 0;
    for (f, c, (p, tr, gh, un)) in cells {
        input.set(f, c, Some(p));
        truth[f * columns + c] = tr;
        ghost[f * columns + c] = gh;
        unknown[f * columns + c] = un;
        ghost_observations += usize::from(gh);
    }
    Corrupted {
        input,
        truth,
        ghost,
        unknown,
        ghost_observations,
        occluded_observations,
    }
}

/// Median and per-axis standard deviation of a frame's points.
fn frame_stats(points: &[Option<Point3<f64>>]) -> Option<(Point3<f64>, Vector3<f64>)> {
    let pts: Vec<Point3<f64>> = points.iter().flatten().copied().collect();
    if pts.len() < 2 {
        return None;
    }
    let med = label::boot::median_point(&pts)?;
    let mean = pts.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / pts.len() as f64;
    let var = pts.iter().fold(Vector3::zeros(), |a, p| {
        let d = p.coords - mean;
        a + d.component_mul(&d)
    }) / (pts.len() - 1) as f64;
    Some((med, var.map(f64::sqrt)))
}

/// Scores of one labelling.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scores {
    /// Share of real-marker observations given their true name.
    pub accuracy: f64,
    /// Macro F1 over the template's names plus "no name".
    pub f1: f64,
    /// Real-marker observations, and those wrongly named or left unnamed.
    pub observations: usize,
    pub wrong_name: usize,
    pub unnamed: usize,
    /// Ghost observations, and those given a name.
    pub ghosts: usize,
    pub ghosts_named: usize,
    /// Points whose truth is unknown (trajectories the ground truth leaves anonymous), not scored.
    pub unscored: usize,
    /// Input fragments (contiguous runs of a column) whose every point got its true name (or none, for ghosts).
    pub tracklets: usize,
    pub tracklet_accuracy: f64,
}

/// Scores predicted names (frame-major `frames × input columns`, template marker indices) against the truth.
pub fn score(c: &Corrupted, predicted: &[Option<u32>], markers: usize) -> Scores {
    let (frames, cols) = (c.input.frames(), c.input.markers());
    let none = markers; // the "no name" class
    let mut tp = vec![0usize; markers + 1];
    let mut fp = vec![0usize; markers + 1];
    let mut fn_ = vec![0usize; markers + 1];
    let (mut obs, mut right, mut wrong, mut unnamed, mut ghosts, mut ghosts_named) =
        (0, 0, 0, 0, 0, 0);
    let mut unscored = 0;
    let unknown = |k: usize| c.unknown.get(k).copied().unwrap_or(false);
    for f in 0..frames {
        for col in 0..cols {
            if c.input.get(f, col).is_none() {
                continue;
            }
            let k = f * cols + col;
            if unknown(k) {
                unscored += 1;
                continue;
            }
            let t = c.truth[k].map_or(none, |x| x as usize);
            let p = predicted
                .get(k)
                .copied()
                .flatten()
                .map_or(none, |x| (x as usize).min(none));
            if c.truth[k].is_some() {
                obs += 1;
                if p == t {
                    right += 1;
                } else if p == none {
                    unnamed += 1;
                } else {
                    wrong += 1;
                }
            }
            if c.ghost[k] {
                ghosts += 1;
                ghosts_named += usize::from(p != none);
            }
            if p == t {
                tp[t] += 1;
            } else {
                fp[p] += 1;
                fn_[t] += 1;
            }
        }
    }
    let mut f1_sum = 0.0;
    let mut classes = 0;
    for k in 0..=markers {
        if tp[k] + fp[k] + fn_[k] > 0 {
            classes += 1;
            f1_sum += 2.0 * tp[k] as f64 / (2 * tp[k] + fp[k] + fn_[k]) as f64;
        }
    }
    // Tracklets.
    let (mut tracklets, mut good) = (0, 0);
    for col in 0..cols {
        let mut run_ok: Option<bool> = None;
        for f in 0..=frames {
            let here = f < frames && c.input.get(f, col).is_some();
            if !here {
                if let Some(ok) = run_ok.take() {
                    tracklets += 1;
                    good += usize::from(ok);
                }
                continue;
            }
            let k = f * cols + col;
            if unknown(k) {
                continue;
            }
            let ok = predicted.get(k).copied().flatten() == c.truth[k];
            run_ok = Some(run_ok.unwrap_or(true) && ok);
        }
    }
    Scores {
        accuracy: if obs > 0 {
            right as f64 / obs as f64
        } else {
            1.0
        },
        f1: if classes > 0 {
            f1_sum / classes as f64
        } else {
            1.0
        },
        observations: obs,
        wrong_name: wrong,
        unnamed,
        ghosts,
        ghosts_named,
        unscored,
        tracklets,
        tracklet_accuracy: if tracklets > 0 {
            good as f64 / tracklets as f64
        } else {
            1.0
        },
    }
}

/// Which labeller to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    #[default]
    Auto,
    Paper,
}

/// One evaluation: what was run and how well it did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    pub method: Method,
    pub protocol: Protocol,
    pub rotate: Rotate,
    pub input: InputForm,
    pub seed: u64,
    pub frames: usize,
    pub markers: usize,
    #[serde(flatten)]
    pub scores: Scores,
    /// Labelling time only (not reading or corrupting), seconds, and frames per second.
    pub seconds: f64,
    pub frames_per_second: f64,
    /// Auto: boots tried, accepted, and the share of the first booted frame's real markers named right.
    pub boot_attempts: usize,
    pub boots_accepted: usize,
    pub boot_frame_accuracy: Option<f64>,
    pub reboots: usize,
}

/// Corrupts `labelled`, labels it with `method` against `template`, and scores it.
pub fn evaluate(
    labelled: &Trial,
    template: &Template,
    method: Method,
    corrupt_options: &CorruptOptions,
) -> Evaluation {
    let names: Vec<String> = template.marker_names().map(str::to_owned).collect();
    let c = corrupt(labelled, &names, corrupt_options);
    let frames = c.input.frames();
    let cols = c.input.markers();
    let (predicted, seconds, boot) = match method {
        Method::Auto => {
            let options = AutoOptions {
                input: match corrupt_options.input {
                    InputForm::Tracklets => InputKind::Tracklets,
                    InputForm::Points => InputKind::Points,
                },
                ..AutoOptions::default()
            };
            let model = label::boot::BodyModel::new(template);
            let started = Instant::now();
            let l = label::auto::assign_with_model(&c.input, &model, &options);
            let seconds = started.elapsed().as_secs_f64();
            let boot_acc = l.tracked.boot_frame.map(|b| {
                let (mut n, mut ok) = (0, 0);
                for col in 0..cols {
                    if let Some(t) = c.truth[b * cols + col] {
                        n += 1;
                        ok += usize::from(l.names[b * cols + col] == Some(t));
                    }
                }
                if n > 0 { ok as f64 / n as f64 } else { 1.0 }
            });
            let boot = (
                l.tracked.boot_attempts,
                l.tracked.boots_accepted,
                boot_acc,
                l.tracked.reboots.len(),
            );
            (l.names, seconds, boot)
        }
        Method::Paper => {
            let started = Instant::now();
            let out =
                label::paper::label(&c.input, template, &label::paper::PaperOptions::default());
            let seconds = started.elapsed().as_secs_f64();
            let mut predicted = vec![None; frames * cols];
            for f in 0..frames {
                for col in 0..cols {
                    predicted[f * cols + col] = out.assigned(f, col).map(|i| i as u32);
                }
            }
            (predicted, seconds, (0, 0, None, 0))
        }
    };
    let scores = score(&c, &predicted, names.len());
    Evaluation {
        method,
        protocol: corrupt_options.protocol,
        rotate: corrupt_options.rotate,
        input: corrupt_options.input,
        seed: corrupt_options.seed,
        frames,
        markers: names.len(),
        scores,
        seconds,
        frames_per_second: if seconds > 0.0 {
            frames as f64 / seconds
        } else {
            0.0
        },
        boot_attempts: boot.0,
        boots_accepted: boot.1,
        boot_frame_accuracy: boot.2,
        reboots: boot.3,
    }
}
