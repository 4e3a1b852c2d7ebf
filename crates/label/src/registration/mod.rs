//! Finding the rotation that lays a labelled model over an unlabelled frame.
//!
//! - [`pso`]: a small, seeded particle swarm optimiser (the paper used the PSO Toolbox for Matlab).
//! - [`objective`]: the paper's distances D1 and D2 between a rotated model and the data, both centred.
//! - [`rigid_fit`]: the least-squares rotation of known correspondences (Kabsch), used where the
//!   correspondences are known (calibration, the experiment's ground truth).

pub mod objective;
pub mod pso;

use nalgebra::{Matrix3, Point3, Vector3};

/// Least-squares rigid transform of corresponding points `(from, to)`: returns `(to_from_rotation,
/// from_centroid, to_centroid)` with `to ≈ to_centroid + R (from − from_centroid)`, or `None` for fewer than
/// 3 pairs. Kabsch's method through nalgebra's SVD, with the reflection case corrected.
pub fn rigid_fit(
    pairs: &[(Point3<f64>, Point3<f64>)],
) -> Option<(Matrix3<f64>, Point3<f64>, Point3<f64>)> {
    fit(pairs.len(), |k| pairs[k]).map(|f| (f.rotation, f.from_centroid, f.to_centroid))
}

/// A least-squares rigid fit: `to ≈ to_centroid + rotation (from − from_centroid)`.
pub(crate) struct Fit {
    pub rotation: Matrix3<f64>,
    pub from_centroid: Point3<f64>,
    pub to_centroid: Point3<f64>,
    /// Singular values of the pairs' cross-covariance, largest first.
    pub singular_values: Vector3<f64>,
}

/// The one Kabsch fit of the crate ([`rigid_fit`] and [`crate::boot::kabsch`]) of the `n` pairs given by `pair`;
/// the singular values let a caller refuse (nearly) collinear points.
pub(crate) fn fit(n: usize, pair: impl Fn(usize) -> (Point3<f64>, Point3<f64>)) -> Option<Fit> {
    if n < 3 {
        return None;
    }
    let from_c = Point3::from((0..n).map(|k| pair(k).0.coords).sum::<Vector3<f64>>() / n as f64);
    let to_c = Point3::from((0..n).map(|k| pair(k).1.coords).sum::<Vector3<f64>>() / n as f64);
    let mut h = Matrix3::zeros();
    for k in 0..n {
        let (a, b) = pair(k);
        h += (a - from_c) * (b - to_c).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let correction =
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, if d < 0.0 { -1.0 } else { 1.0 }));
    Some(Fit {
        rotation: v * correction * u.transpose(),
        from_centroid: from_c,
        to_centroid: to_c,
        singular_values: svd.singular_values,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    #[test]
    fn rigid_fit_recovers_a_known_motion() {
        let rot = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let shift = Vector3::new(100.0, -50.0, 900.0);
        let from = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(300.0, 0.0, 10.0),
            Point3::new(0.0, 200.0, -40.0),
            Point3::new(50.0, 60.0, 700.0),
        ];
        let pairs: Vec<_> = from.iter().map(|p| (*p, rot * p + shift)).collect();
        let (r, fc, tc) = rigid_fit(&pairs).unwrap();
        for (a, b) in &pairs {
            assert!((tc + r * (a - fc) - b).norm() < 1e-9);
        }
    }
}
