//! The telling test shared by [`crate::twins`] and [`crate::cluster_perms`]: whether the calibration's
//! distance statistics tell a name from the one it would take, how far a distance sits from them, and when a
//! renaming fits them clearly better ([`clearly_better`]).
//!
//! A check compares a distance with the calibration's mean for a pair as named and as renamed, in that pair's
//! standard deviations (floored, capped). It tells when the two means are far apart for the sharper of the two
//! spreads: named right, a distance from a limb that swings (730 ± 175 mm) says little, named wrong, one from a
//! rigid neighbour (586 ± 15 mm) says much. ([`crate::swap_chains`] measures its checks with the same spreads and
//! deviations, but has its own rule for which neighbours tell: two of the wider spread apart, which a swap of two
//! neighbours needs, or four of the sharper.)
//!
//! Only a template from motion whose statistics the calibration saw is trusted with it: a standing template's
//! deviations are one pose's, and a refitted one's are its first labelling's ([`trusts_deviations`]).

use crate::boot::BodyModel;

/// The least standard deviation a check is measured in, millimetres: a pair on one bone can calibrate to a
/// deviation under a millimetre, which skin and noise in another stretch of the trial exceed.
const SD_FLOOR_MM: f64 = 3.0;
/// A check tells two names apart when their mean distances are this many standard deviations (the smaller of
/// the two) apart.
const APART: f64 = 2.0;
/// The most a check's squared deviation counts (4 deviations): a far outlier (a ghost's, a missing limb's, a wrong
/// name nearby) says no more than this.
const CAP: f64 = 16.0;

/// Whether the model's deviations may be trusted (see the module docs): a template from motion, not refitted
/// ([`BodyModel::far_rigid_pairs`] on).
pub(crate) fn trusts_deviations(model: &BodyModel) -> bool {
    model.dynamic && model.far_rigid_pairs
}

/// The calibration's mean and standard deviation (floored at [`SD_FLOOR_MM`]) of the distance of markers `i` and
/// `k`, when it has them.
#[inline]
pub(crate) fn spread(model: &BodyModel, i: usize, k: usize) -> Option<(f64, f64)> {
    let (mean, sd) = model.spread[i * model.len() + k];
    (mean.is_finite() && sd.is_finite()).then_some((mean, sd.max(SD_FLOOR_MM)))
}

/// Whether a check with spreads `mine` (as named) and `theirs` (as renamed) tells the two names apart.
#[inline]
pub(crate) fn tells(mine: (f64, f64), theirs: (f64, f64)) -> bool {
    (mine.0 - theirs.0).abs() > APART * mine.1.min(theirs.1)
}

/// The capped squared deviation of distance `d` from a spread (mean, sd).
#[inline]
pub(crate) fn deviation(d: f64, (mean, sd): (f64, f64)) -> f64 {
    (((d - mean) / sd).powi(2)).min(CAP)
}

/// Whether a renaming fits clearly better, given its checks' summed deviations as named (`own`) and as renamed
/// (`moved`) over `checks` checks: at least `min_checks` of them, the deviations at most halved, and lowered by
/// `gain` a check.
#[inline]
pub(crate) fn clearly_better(
    own: f64,
    moved: f64,
    checks: f64,
    min_checks: usize,
    gain: f64,
) -> bool {
    checks >= min_checks as f64 && moved <= 0.5 * own && own - moved >= gain * checks
}
