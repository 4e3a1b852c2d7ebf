//! Fragments from anonymous points: a point is linked to one in the next frame only when neither could belong to
//! anything else.
//!
//! Input whose trajectories mean nothing (every frame's points in a new order) loses what makes tracking robust:
//! a fragment's name, decided once by its whole life. Capture systems build such fragments themselves; this does
//! it conservatively, so that a wrong link (two markers crossing) is rare and a missed one only cuts a fragment:
//! each open fragment predicts its next point at constant velocity, and a fragment and a point of the next frame
//! are linked when each is the other's nearest, the nearest is under [`LinkOptions::ratio`] times the distance to
//! the second nearest on both sides, and the point is within [`LinkOptions::max_step_mm`] of the prediction.
//! Unlinked points start fragments of their own. The labeller then treats the result as tracklets input, whose
//! whole-fragment checks ([`crate::tracking::refine_fragments`], [`crate::consistency`]) catch what a wrong link
//! still joins.

use nalgebra::{Point3, Vector3};

use crate::tracking::Observations;

/// Options of [`link`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinkOptions {
    /// The nearest candidate must be closer than this share of the second nearest, on both sides.
    pub ratio: f64,
    /// Largest distance between a prediction and the point it is linked to, millimetres.
    pub max_step_mm: f64,
}

impl Default for LinkOptions {
    fn default() -> Self {
        LinkOptions {
            ratio: 0.4,
            max_step_mm: 150.0,
        }
    }
}

/// Gives every observation a fragment id (see the module docs), replacing the ones it has. Returns the number of
/// fragments.
pub fn link(obs: &mut Observations, opts: &LinkOptions) -> usize {
    obs.fragment.clear();
    obs.fragment.resize(obs.points.len(), 0);
    let mut next = 0u32;
    // Fragments open after the previous frame: id, last point, velocity.
    let mut open: Vec<(u32, Point3<f64>, Vector3<f64>)> = Vec::new();
    let mut now: Vec<(u32, Point3<f64>, Vector3<f64>)> = Vec::new();
    let mut best_of_point: Vec<(f64, f64, usize)> = Vec::new();
    for f in 0..obs.frames {
        let r = obs.frame(f);
        let pts = &obs.points[r.clone()];
        let preds: Vec<Point3<f64>> = open.iter().map(|(_, p, v)| p + v).collect();
        // Nearest and second-nearest distances of each point to the predictions, and of each prediction to the
        // points.
        best_of_point.clear();
        best_of_point.extend(pts.iter().map(|q| nearest_two(&preds, q)));
        now.clear();
        let mut linked = vec![false; pts.len()];
        for (a, x) in preds.iter().enumerate() {
            let (d1, d2, j) = nearest_two(pts, x);
            if j == usize::MAX || d1 > opts.max_step_mm || d1 >= opts.ratio * d2 {
                continue;
            }
            let (e1, e2, back) = best_of_point[j];
            if back != a || e1 >= opts.ratio * e2 {
                continue;
            }
            linked[j] = true;
            let (id, last, _) = open[a];
            obs.fragment[r.start + j] = id;
            now.push((id, pts[j], pts[j] - last));
        }
        for (j, p) in pts.iter().enumerate() {
            if !linked[j] {
                obs.fragment[r.start + j] = next;
                now.push((next, *p, Vector3::zeros()));
                next += 1;
            }
        }
        std::mem::swap(&mut open, &mut now);
    }
    next as usize
}

/// The nearest and second-nearest distances from `x` to `points`, and the nearest's index (`usize::MAX` when
/// there is none).
fn nearest_two(points: &[Point3<f64>], x: &Point3<f64>) -> (f64, f64, usize) {
    let (mut d1, mut d2, mut j) = (f64::INFINITY, f64::INFINITY, usize::MAX);
    for (k, p) in points.iter().enumerate() {
        let d = (p - x).norm();
        if d < d1 {
            (d2, d1, j) = (d1, d, k);
        } else if d < d2 {
            d2 = d;
        }
    }
    (d1, d2, j)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames_of(frames: &[Vec<[f64; 3]>]) -> Observations {
        let mut o = Observations {
            frames: frames.len(),
            start: vec![0],
            ..Default::default()
        };
        for fr in frames {
            for p in fr {
                o.points.push(Point3::new(p[0], p[1], p[2]));
                o.fragment.push(crate::tracking::NO_FRAGMENT);
            }
            o.start.push(o.points.len());
        }
        o
    }

    #[test]
    fn well_separated_points_are_linked_whatever_their_order() {
        // Two markers 300 mm apart moving 10 mm a frame, listed in a new order every other frame.
        let frames: Vec<Vec<[f64; 3]>> = (0..6)
            .map(|f| {
                let x = 10.0 * f as f64;
                let (a, b) = ([x, 0.0, 0.0], [x, 300.0, 0.0]);
                if f % 2 == 0 { vec![a, b] } else { vec![b, a] }
            })
            .collect();
        let mut o = frames_of(&frames);
        assert_eq!(link(&mut o, &LinkOptions::default()), 2);
        for f in 0..6 {
            for k in o.frame(f) {
                // Fragment 0 is the marker at y = 0.
                let expect = u32::from(o.points[k].y > 150.0);
                assert_eq!(o.fragment[k], expect, "frame {f}");
            }
        }
    }

    #[test]
    fn two_points_too_close_to_tell_apart_are_not_linked() {
        // Two markers 20 mm apart, each moving 15 mm a frame: after the first frame either could be either.
        let frames: Vec<Vec<[f64; 3]>> = (0..3)
            .map(|f| {
                let x = 15.0 * f as f64;
                vec![[x, 0.0, 0.0], [x, 20.0, 0.0]]
            })
            .collect();
        let mut o = frames_of(&frames);
        assert_eq!(link(&mut o, &LinkOptions::default()), 6);
    }
}
