//! Trials built in code, with exact truth: a figure turning in a circle (the paper's hardest sequence).
//!
//! The figure is a [`Template`] (by default the paper's 14 markers) that walks around a circle, turning its
//! heading by [`TurningOptions::turn_deg`] over the trial, swinging arms and legs in opposition (for templates
//! that have the paper's shoulder and thigh names), with Gaussian noise and random occlusions. The unlabelled
//! version shuffles each frame's points over anonymous columns, as an optical system delivers them.
//!
//! ```
//! use swarmlabel_label::synthetic::{turning_figure, TurningOptions};
//! let (trial, truth) = turning_figure(&TurningOptions { frames: 10, ..Default::default() });
//! assert_eq!(trial.frames(), 10);
//! assert_eq!(truth.marker_of(0, 0).is_some(), trial.get(0, 0).is_some());
//! ```

use nalgebra::{Point3, Rotation3, Unit, Vector3};
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use trial::Trial;

use crate::template::Template;

/// Settings of the turning figure.
#[derive(Debug, Clone, PartialEq)]
pub struct TurningOptions {
    /// The figure's markers and standing pose.
    pub template: Template,
    pub frames: usize,
    /// Frame rate; the paper's Optotrak recorded at 60 Hz.
    pub rate_hz: f64,
    /// Heading change over the whole trial, degrees (360: once around).
    pub turn_deg: f64,
    /// Radius of the walked circle, millimetres (0: turning on the spot).
    pub path_radius_mm: f64,
    /// Amplitude of the arm and leg swing, degrees.
    pub swing_deg: f64,
    /// Duration of one stride (a full swing cycle), seconds.
    pub stride_s: f64,
    /// Standard deviation of the measurement noise per coordinate, millimetres.
    pub noise_mm: f64,
    /// Probability that a point is occluded in a frame.
    pub occlusion: f64,
    pub seed: u64,
}

impl Default for TurningOptions {
    fn default() -> Self {
        TurningOptions {
            template: Template::paper14(),
            frames: 360,
            rate_hz: 60.0,
            turn_deg: 360.0,
            path_radius_mm: 600.0,
            swing_deg: 20.0,
            stride_s: 1.2,
            noise_mm: 1.0,
            occlusion: 0.02,
            seed: 1,
        }
    }
}

impl TurningOptions {
    /// The figure standing still for `frames` frames: no turn, no walk, no swing, nothing occluded (a static
    /// calibration trial).
    pub fn standing(frames: usize) -> TurningOptions {
        TurningOptions {
            frames,
            turn_deg: 0.0,
            swing_deg: 0.0,
            path_radius_mm: 0.0,
            occlusion: 0.0,
            ..Default::default()
        }
    }
}

/// Which template marker each column of an unlabelled trial holds, frame by frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// Template marker names.
    pub names: Vec<String>,
    columns: usize,
    marker_of: Vec<Option<usize>>,
}

impl Truth {
    /// Template marker index held by `column` in `frame`, `None` where the column is empty.
    pub fn marker_of(&self, frame: usize, column: usize) -> Option<usize> {
        self.marker_of[frame * self.columns + column]
    }

    /// Name of the marker held by `column` in `frame`.
    pub fn name_of(&self, frame: usize, column: usize) -> Option<&str> {
        self.marker_of(frame, column)
            .map(|k| self.names[k].as_str())
    }

    /// The truth of a trial whose columns hold known markers.
    pub fn new(names: Vec<String>, columns: usize, marker_of: Vec<Option<usize>>) -> Truth {
        Truth {
            names,
            columns,
            marker_of,
        }
    }

    pub fn columns(&self) -> usize {
        self.columns
    }
}

/// The figure's true marker positions (template order) in every frame, before noise and occlusion.
pub fn turning_poses(opts: &TurningOptions) -> Vec<Vec<Point3<f64>>> {
    let t = &opts.template;
    let base = t.points();
    let up = t.up_vector();
    let idx = |n: &str| t.index_of(n);
    // Lateral (left) direction from the shoulders if the template has them, else any horizontal.
    let lateral = match (idx("LSHO"), idx("RSHO")) {
        (Some(l), Some(r)) => base[l] - base[r],
        _ => up
            .cross(&Vector3::x())
            .try_normalize(1e-9)
            .unwrap_or_else(|| up.cross(&Vector3::y())),
    };
    let lateral = Unit::new_normalize(lateral - up.into_inner() * lateral.dot(&up));
    let centroid = Point3::from(
        base.iter().map(|p| p.coords).sum::<Vector3<f64>>() / base.len().max(1) as f64,
    );
    let pivot = Point3::from(centroid.coords - up.into_inner() * centroid.coords.dot(&up));
    // Limb groups: (pivot marker or point, members, phase sign). Arms swing about the shoulder, legs about a
    // hip 200 mm above the thigh marker; left arm with right leg, as in walking.
    let mut limbs: Vec<(Point3<f64>, Vec<usize>, f64)> = Vec::new();
    for (side, sign) in [("L", 1.0), ("R", -1.0)] {
        let n = |s: &str| idx(&format!("{side}{s}"));
        if let Some(sho) = n("SHO") {
            let members: Vec<usize> = ["ELB", "WA"].iter().filter_map(|s| n(s)).collect();
            limbs.push((base[sho], members, sign));
        }
        if let Some(thi) = n("THI") {
            let hip = base[thi] + up.into_inner() * 200.0;
            let members: Vec<usize> = ["THI", "SHN", "ANK"].iter().filter_map(|s| n(s)).collect();
            limbs.push((hip, members, -sign));
        }
    }
    let frames = opts.frames;
    (0..frames)
        .map(|f| {
            let s = if frames > 1 {
                f as f64 / (frames - 1) as f64
            } else {
                0.0
            };
            let heading = opts.turn_deg.to_radians() * s;
            let time = f as f64 / opts.rate_hz;
            let swing =
                opts.swing_deg.to_radians() * (std::f64::consts::TAU * time / opts.stride_s).sin();
            let mut pose = base.clone();
            for (joint, members, sign) in &limbs {
                let r = Rotation3::from_axis_angle(&lateral, sign * swing);
                for &k in members {
                    pose[k] = joint + r * (base[k] - joint);
                }
            }
            // Walk the circle: body rotated by the heading, placed at radius r to its right.
            let turn = Rotation3::from_axis_angle(&up, heading);
            let offset = -lateral.into_inner() * opts.path_radius_mm;
            pose.iter()
                .map(|p| pivot + turn * (p - pivot + offset))
                .collect()
        })
        .collect()
}

/// Gaussian samples by Box–Muller from a seeded xoshiro generator.
pub(crate) struct Gauss {
    rng: Xoshiro256PlusPlus,
    spare: Option<f64>,
}

impl Gauss {
    pub(crate) fn new(seed: u64) -> Gauss {
        Gauss {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            spare: None,
        }
    }

    /// Uniform in [0, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub(crate) fn below(&mut self, n: usize) -> usize {
        ((self.uniform() * n as f64) as usize).min(n.saturating_sub(1))
    }

    pub(crate) fn normal(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let a = std::f64::consts::TAU * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

/// The turning figure, labelled: one trajectory per template marker, with noise and occlusions.
pub fn labelled_turning_figure(opts: &TurningOptions) -> Trial {
    let poses = turning_poses(opts);
    let names: Vec<String> = opts.template.marker_names().map(str::to_string).collect();
    let mut trial = Trial::new(names, opts.frames, opts.rate_hz);
    let mut g = Gauss::new(opts.seed);
    for (f, pose) in poses.iter().enumerate() {
        for (k, p) in pose.iter().enumerate() {
            let noise = Vector3::new(g.normal(), g.normal(), g.normal()) * opts.noise_mm;
            let occluded = g.uniform() < opts.occlusion;
            trial.set(f, k, (!occluded).then_some(p + noise));
        }
    }
    trial
}

/// The turning figure as a labeller receives it: anonymous columns `*0`, `*1`, …, each frame's present points
/// shuffled over them, with the truth of which marker each column holds.
pub fn turning_figure(opts: &TurningOptions) -> (Trial, Truth) {
    let labelled = labelled_turning_figure(opts);
    shuffle_columns(&labelled, opts.seed ^ 0x5eed_5eed)
}

/// Hides the labels of a labelled trial: every frame's present points are shuffled over anonymous columns.
pub fn shuffle_columns(labelled: &Trial, seed: u64) -> (Trial, Truth) {
    let m = labelled.markers();
    let frames = labelled.frames();
    let mut out = Trial::new(
        (0..m).map(|i| format!("*{i}")).collect(),
        frames,
        labelled.rate_hz,
    );
    out.first_frame = labelled.first_frame;
    let mut marker_of = vec![None; frames * m];
    let mut g = Gauss::new(seed);
    for f in 0..frames {
        let mut present: Vec<usize> = (0..m).filter(|&k| labelled.get(f, k).is_some()).collect();
        for i in (1..present.len()).rev() {
            present.swap(i, g.below(i + 1));
        }
        for (col, &k) in present.iter().enumerate() {
            out.set_with_origin(f, col, labelled.get(f, k), labelled.origin(f, k));
            marker_of[f * m + col] = Some(k);
        }
    }
    (
        out,
        Truth {
            names: labelled.labels.clone(),
            columns: m,
            marker_of,
        },
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_figure_turns_by_the_requested_heading() {
        let opts = TurningOptions {
            frames: 91,
            turn_deg: 90.0,
            swing_deg: 0.0,
            noise_mm: 0.0,
            ..Default::default()
        };
        let poses = turning_poses(&opts);
        let t = &opts.template;
        let (l, r) = (t.index_of("LSHO").unwrap(), t.index_of("RSHO").unwrap());
        let across = |f: usize| poses[f][l] - poses[f][r];
        let a0 = across(0);
        let a1 = across(90);
        let angle = a0.angle(&a1).to_degrees();
        assert!((angle - 90.0).abs() < 1e-9, "{angle}");
        // Rigid without swing: the shoulder width is kept.
        assert!((a0.norm() - a1.norm()).abs() < 1e-9);
    }

    #[test]
    fn shuffled_columns_hold_what_the_truth_says() {
        let opts = TurningOptions {
            frames: 20,
            occlusion: 0.1,
            ..Default::default()
        };
        let labelled = labelled_turning_figure(&opts);
        let (anon, truth) = turning_figure(&opts);
        let mut moved = 0;
        for f in 0..20 {
            for c in 0..14 {
                match truth.marker_of(f, c) {
                    Some(k) => {
                        assert_eq!(anon.get(f, c), labelled.get(f, k));
                        moved += usize::from(k != c);
                    }
                    None => assert_eq!(anon.get(f, c), None),
                }
            }
        }
        assert!(moved > 100, "columns should be shuffled, {moved} moved");
    }
}
