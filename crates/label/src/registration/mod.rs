//! Finding the rotation that lays a labelled model over an unlabelled frame.
//!
//! - [`pso`]: a small, seeded particle swarm optimiser (the paper used the PSO Toolbox for Matlab).
//! - [`objective`]: the paper's distances D1 and D2 between a rotated model and the data, both centred.
//! - [`rigid_fit`]: the least-squares rotation of known correspondences (Horn's quaternion, equal to Kabsch's), used where the
//!   correspondences are known (calibration, the experiment's ground truth).

pub mod objective;
pub mod pso;

use nalgebra::{Matrix3, Matrix4, Point3, Quaternion, Rotation3, UnitQuaternion, Vector3, Vector4};

/// Least-squares rigid transform of corresponding points `(from, to)`: returns `(to_from_rotation,
/// from_centroid, to_centroid)` with `to ≈ to_centroid + R (from − from_centroid)`, or `None` for fewer than
/// 3 pairs.
pub fn rigid_fit(
    pairs: &[(Point3<f64>, Point3<f64>)],
) -> Option<(Matrix3<f64>, Point3<f64>, Point3<f64>)> {
    fit(pairs.len(), |k| pairs[k]).map(|f| {
        (
            f.rotation.to_rotation_matrix().into_inner(),
            f.from_centroid,
            f.to_centroid,
        )
    })
}

/// A least-squares rigid fit: `to ≈ to_centroid + rotation (from − from_centroid)`.
pub(crate) struct Fit {
    pub rotation: UnitQuaternion<f64>,
    pub from_centroid: Point3<f64>,
    pub to_centroid: Point3<f64>,
    /// The pairs' cross-covariance has rank one or less (collinear or coincident points on either side), so the
    /// rotation about their line is not determined.
    pub degenerate: bool,
}

/// The one rigid fit of the crate ([`rigid_fit`] and [`crate::boot::kabsch`]) of the `n` pairs given by `pair`.
///
/// The fit sits in every ICP step of the boot and of the leftover naming, where nalgebra's general 3×3 SVD (an
/// eigen-decomposition with Householder steps) was an eighth of the labeller's time. So it is solved as Horn's
/// (1987) unit-quaternion problem, the eigenvector of the largest eigenvalue of a symmetric 4×4 matrix, with that
/// eigenvalue found as the largest root of the characteristic quartic by Newton's method (Theobald 2005, "QCP"),
/// and the eigenvector as a column of the adjugate. This is the best proper rotation, which is what Kabsch's
/// method gives once its reflection case is corrected; when the largest eigenvalue is (nearly) double the
/// adjugate vanishes, and the SVD answers instead.
pub(crate) fn fit(n: usize, pair: impl Fn(usize) -> (Point3<f64>, Point3<f64>)) -> Option<Fit> {
    if n < 3 {
        return None;
    }
    let (mut from_sum, mut to_sum) = (Vector3::zeros(), Vector3::zeros());
    for k in 0..n {
        let (a, b) = pair(k);
        from_sum += a.coords;
        to_sum += b.coords;
    }
    let from_c = Point3::from(from_sum / n as f64);
    let to_c = Point3::from(to_sum / n as f64);
    let mut h = Matrix3::zeros();
    let mut spread = 0.0;
    for k in 0..n {
        let (a, b) = pair(k);
        let (da, db) = (a - from_c, b - to_c);
        h += da * db.transpose();
        spread += da.norm_squared() + db.norm_squared();
    }
    // Rank ≤ 1: every 2×2 minor of H vanishes against its size (the sum of the minors' squares is
    // σ1²σ2² + σ1²σ3² + σ2²σ3², so this is σ2 < 1e-9 σ1 up to a factor under 2).
    let minors = cofactor_norm_squared(&h);
    let size = h.norm_squared();
    let degenerate = size == 0.0 || minors < 1e-18 * size * size;
    let rotation = if degenerate {
        None
    } else {
        horn_rotation(&h, 0.5 * spread)
    };
    let rotation = match rotation {
        Some(q) => q,
        None => svd_rotation(&h)?,
    };
    Some(Fit {
        rotation,
        from_centroid: from_c,
        to_centroid: to_c,
        degenerate,
    })
}

/// Sum of the squares of the 2×2 minors of `m`.
fn cofactor_norm_squared(m: &Matrix3<f64>) -> f64 {
    let mut total = 0.0;
    for (r0, r1) in [(0, 1), (0, 2), (1, 2)] {
        for (c0, c1) in [(0, 1), (0, 2), (1, 2)] {
            let minor = m[(r0, c0)] * m[(r1, c1)] - m[(r0, c1)] * m[(r1, c0)];
            total += minor * minor;
        }
    }
    total
}

/// Horn's quaternion of the rotation best taking the `from` side onto the `to` side of the cross-covariance
/// `h = Σ (from − c)(to − c)ᵀ`; `bound` is an upper bound of the largest eigenvalue (half the summed squared
/// norms). `None` when the eigenvector is not well determined.
fn horn_rotation(h: &Matrix3<f64>, bound: f64) -> Option<UnitQuaternion<f64>> {
    let (sxx, sxy, sxz) = (h[(0, 0)], h[(0, 1)], h[(0, 2)]);
    let (syx, syy, syz) = (h[(1, 0)], h[(1, 1)], h[(1, 2)]);
    let (szx, szy, szz) = (h[(2, 0)], h[(2, 1)], h[(2, 2)]);
    let k = Matrix4::new(
        sxx + syy + szz,
        syz - szy,
        szx - sxz,
        sxy - syx,
        syz - szy,
        sxx - syy - szz,
        sxy + syx,
        szx + sxz,
        szx - sxz,
        sxy + syx,
        -sxx + syy - szz,
        syz + szy,
        sxy - syx,
        szx + sxz,
        syz + szy,
        -sxx - syy + szz,
    );
    // det(K − λI) = λ⁴ + c2 λ² + c1 λ + c0 (K is traceless).
    let c2 = -2.0 * h.norm_squared();
    let c1 = -8.0 * h.determinant();
    // By cofactors along the first row: nalgebra's general determinant of a 4×4 runs an LU decomposition.
    let c0: f64 = [
        k[(0, 0)] * cofactor4::<0, 0>(&k),
        k[(0, 1)] * cofactor4::<0, 1>(&k),
        k[(0, 2)] * cofactor4::<0, 2>(&k),
        k[(0, 3)] * cofactor4::<0, 3>(&k),
    ]
    .into_iter()
    .sum();
    // From above the largest root the quartic is increasing and convex (its inflection points lie within
    // ±‖H‖/√3, below the root), so Newton's steps fall monotonically onto it.
    let mut lambda = bound;
    for _ in 0..50 {
        let l2 = lambda * lambda;
        let p = (l2 + c2) * l2 + c1 * lambda + c0;
        let dp = 4.0 * l2 * lambda + 2.0 * c2 * lambda + c1;
        if dp <= 0.0 {
            break;
        }
        let step = p / dp;
        lambda -= step;
        if step.abs() <= 1e-13 * lambda.abs() {
            break;
        }
    }
    // The eigenvector: the largest column of adj(K − λI), whose columns all lie along it when λ is simple.
    let a = k - Matrix4::identity() * lambda;
    let mut best = (Vector4::zeros(), 0.0);
    let columns = [
        adjugate_column::<0>(&a),
        adjugate_column::<1>(&a),
        adjugate_column::<2>(&a),
        adjugate_column::<3>(&a),
    ];
    for col in columns {
        let norm = col.norm_squared();
        if norm > best.1 {
            best = (col, norm);
        }
    }
    // A tiny adjugate means a (nearly) repeated eigenvalue: leave it to the SVD.
    let scale = lambda.abs().max(1e-300);
    if best.1.is_nan() || best.1.sqrt() <= 1e-6 * scale * scale * scale {
        return None;
    }
    let q = best.0;
    Some(UnitQuaternion::from_quaternion(Quaternion::new(
        q[0], q[1], q[2], q[3],
    )))
}

/// Column `C` of the adjugate of a 4×4 matrix: the cofactors (r, C), r = 0..4.
#[inline(always)]
fn adjugate_column<const C: usize>(a: &Matrix4<f64>) -> Vector4<f64> {
    Vector4::new(
        cofactor4::<0, C>(a),
        cofactor4::<1, C>(a),
        cofactor4::<2, C>(a),
        cofactor4::<3, C>(a),
    )
}

/// The (R, C) cofactor of a 4×4 matrix: the signed determinant with row R and column C struck out.
// The row and column as constants: every index and the sign are then known where it is inlined, rather than
// looked up and tested in each of a Horn fit's twenty cofactors (fits run thousands of times a trial). The same
// products and sums as with them as arguments.
#[inline(always)]
fn cofactor4<const R: usize, const C: usize>(a: &Matrix4<f64>) -> f64 {
    // The rows (columns) left when one is struck out.
    const LEFT: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
    let (rows, cols) = (LEFT[R], LEFT[C]);
    let m = |i: usize, j: usize| a[(rows[i], cols[j])];
    let det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
        - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
        + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    if (R + C).is_multiple_of(2) { det } else { -det }
}

/// Kabsch's rotation through nalgebra's SVD, with the reflection case corrected.
fn svd_rotation(h: &Matrix3<f64>) -> Option<UnitQuaternion<f64>> {
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let correction =
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, if d < 0.0 { -1.0 } else { 1.0 }));
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(v * correction * u.transpose()),
    ))
}

/// A fixed pseudo-random sequence in [-0.5, 0.5) (xorshift64), for tests that need many varied cases.
#[cfg(test)]
pub(crate) fn test_sequence(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    #[test]
    fn the_quaternion_fit_equals_kabsch_with_noise_and_reflections() {
        // A fixed pseudo-random sequence: noisy pairs, mirrored ones (where Kabsch needs its reflection fix) and
        // nearly flat ones.
        let mut next = test_sequence(0x9e37_79b9_7f4a_7c15);
        for case in 0..300 {
            let rot = Rotation3::from_euler_angles(6.0 * next(), 3.0 * next(), 6.0 * next());
            let n = 3 + case % 7;
            let flat = if case % 5 == 0 { 1e-3 } else { 1.0 };
            let pairs: Vec<_> = (0..n)
                .map(|_| {
                    let a = Point3::new(400.0 * next(), 300.0 * next(), 200.0 * flat * next());
                    let mut b = rot * a + Vector3::new(900.0, -40.0, 1000.0);
                    b += Vector3::new(next(), next(), next())
                        * if case % 3 == 0 { 80.0 } else { 2.0 };
                    if case % 4 == 0 {
                        b.x = -b.x;
                    }
                    (a, b)
                })
                .collect();
            let fast = fit(n, |k| pairs[k]).unwrap();
            let (fc, tc) = (fast.from_centroid, fast.to_centroid);
            let mut h = Matrix3::zeros();
            for (a, b) in &pairs {
                h += (a - fc) * (b - tc).transpose();
            }
            let reference = svd_rotation(&h).unwrap();
            // Both maximise tr(R Hᵀ); compare the objective, which is what the fit promises.
            let objective =
                |q: &UnitQuaternion<f64>| (q.to_rotation_matrix().matrix() * h.transpose()).trace();
            let (got, want) = (objective(&fast.rotation), objective(&reference));
            assert!(
                got >= want - 1e-9 * want.abs().max(1.0),
                "case {case}: quaternion fit {got} below Kabsch {want}"
            );
        }
    }

    #[test]
    fn collinear_points_are_degenerate() {
        let pairs: Vec<_> = (0..5)
            .map(|k| {
                let a = Point3::new(10.0 * k as f64, 20.0 * k as f64, -5.0 * k as f64);
                (a, a + Vector3::new(1.0, 2.0, 3.0))
            })
            .collect();
        assert!(fit(5, |k| pairs[k]).unwrap().degenerate);
        let mut bent = pairs.clone();
        bent[2].0.x += 30.0;
        bent[2].1.x += 30.0;
        assert!(!fit(5, |k| bent[k]).unwrap().degenerate);
    }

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
