//! Labelling one frame with nothing known ("boot"): which point is which marker, from geometry alone.
//!
//! 1. **Robust centre**: the coordinate-wise median of the frame's points, and of the template's. Unlike the
//!    centre of mass (the paper's choice), a median barely moves when a few markers are occluded or ghosts appear.
//! 2. **Global rotation search**: a deterministic grid over all of SO(3) — the template's up vector sent to
//!    [`UP_DIRECTIONS`] directions spread evenly over the sphere (a Fibonacci lattice), times [`YAW_STEPS`]
//!    headings about it — scored by a capped nearest-point distance. A grid instead of a swarm: it is exhaustive at a
//!    known resolution (≤ ~20° from any rotation), deterministic, and costs a fixed ~600 evaluations, so any heading
//!    and any orientation (lying, upside down) is found in the same time.
//! 3. **Refinement** of the best few rotations: trimmed ICP (Kabsch on nearest pairs under a shrinking cut-off),
//!    then a local, per-group fit: each marker is predicted by the rigid fit of its own group (its segment, or its
//!    nearest template neighbours) to the points matched so far, and all markers are re-assigned optimally
//!    ([`crate::assignment`]). This is what lets a static-trial template label a walking frame, whose limbs are
//!    posed differently from the reference.
//! 4. **Verification** against the template's rigid pair distances; markers that fail are dropped, and the boot is
//!    accepted only when enough markers are verified (the *entrance threshold*).

use std::cell::OnceCell;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::assignment::Assigner;
use crate::template::Template;

/// Directions of the template's up vector tried by the global search.
pub const UP_DIRECTIONS: usize = 50;
/// Headings tried about each up direction.
pub const YAW_STEPS: usize = 12;

/// A pair of markers whose distance should stay (nearly) constant, with the tolerance used to check it.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidPair {
    pub a: usize,
    pub b: usize,
    pub mean_mm: f64,
    pub tol_mm: f64,
}

/// The template in the form the robust labeller works with: points, per-marker rigid groups, checkable pairs.
#[derive(Debug, Clone)]
pub struct BodyModel {
    pub names: Vec<String>,
    /// Reference pose, millimetres.
    pub reference: Vec<Point3<f64>>,
    /// Median of the reference pose.
    pub centre: Point3<f64>,
    pub up: Unit<Vector3<f64>>,
    /// For each marker, the other markers that move rigidly with it: its segment (when the template's segment has
    /// at least three other markers), topped up with its nearest template neighbours.
    pub groups: Vec<Vec<usize>>,
    /// Pairs checked for plausibility (within each marker's group).
    pub pairs: Vec<RigidPair>,
    /// Indices into `pairs` of the pairs each marker takes part in.
    pub pairs_of: Vec<Vec<usize>>,
    /// The template's segments (each marker in at most one), and each marker's segment.
    pub segments: Vec<Vec<usize>>,
    pub segment_of: Vec<Option<usize>>,
    /// Per segment of three or more markers, the three spanning the largest triangle (the search's anchor).
    anchors: Vec<Option<[usize; 3]>>,
    /// Dense `n × n` bounds on each pair's distance (`lo`, `hi`, millimetres; NaN when the template has no
    /// statistics for the pair), from the calibration's min and max widened by 5 mm + 10 %.
    pub bounds: Vec<(f64, f64)>,
    /// Dense `n × n` mean and standard deviation of each pair's distance in the calibration (millimetres; NaN
    /// when the template has no statistics for the pair).
    pub spread: Vec<(f64, f64)>,
    /// The rotation grid of the global search, as rotations of the centred template.
    grid: Vec<Rotation3<f64>>,
    /// Each grid rotation applied to each `coarse` marker's offset from `centre`, rotation-major: the same
    /// 600 × 24 products for every boot, so they are made once here.
    grid_coarse: Vec<Vector3<f64>>,
    /// The cells of [`COARSE_SIDE`] that `grid_coarse`'s offsets fall in (rounded down on each axis): the
    /// grid of every boot's [`CoarseCloud`], relative to the frame's centre, and each offset's cell in it.
    coarse_grid: CoarseGrid,
    grid_cells: Vec<u32>,
    /// The markers the global search scores rotations on: up to [`COARSE_MARKERS`], spread over the body
    /// (farthest-point order from the marker farthest from the centre).
    coarse: Vec<usize>,
    /// Whether the template's pair statistics come from a trial with motion: the median range (max − min) of the
    /// pairs under 450 mm is over 10 mm (about 30–130 mm for the walking, running, dancing and serving trials in
    /// ../shared/data, under 3 mm for the standing ones). Only then do `bounds` say how far apart two markers on
    /// different segments may be; a static trial's bounds are one pose's.
    pub dynamic: bool,
    /// Whether [`BodyModel::neighbour_pairs`] also checks pairs 450 mm apart or more whose distance the
    /// calibration saw rigid (standard deviation under 2 % of it): a golf club's two markers, 602 ± 4 mm apart,
    /// whose nearest other marker is 400 mm off and moves. Set with `dynamic` (a static trial sees every pair
    /// rigid); a template refitted from a first labelling ([`crate::refit`]) has learnt that labelling's
    /// mistakes along with its motion, and leaves it off. [`crate::twins`] trusts the calibration's deviations
    /// only with it on, for the same reason.
    pub far_rigid_pairs: bool,
    /// Per marker i, the markers k that [`grow`] measures it against when they are placed (bounds known, under
    /// 450 mm apart in the reference pose), ascending, with the bounds (lo, hi), their middle and half-width (at
    /// least 1 mm): the same for every row of every round of every boot, so worked out once here (they were a
    /// root per missing and placed marker, then a scan of all markers per row).
    grow_pairs: Vec<Vec<GrowPair>>,
    /// The orientation checks of [`crate::consistency`], made when first asked for (see
    /// [`crate::consistency::orientation_checks`]). They depend on `reference`, `segments`, `groups`, `bounds`
    /// and `dynamic`, which nothing changes once they are asked for (the refit sets `dynamic` on a new model
    /// before using it); a clone keeps them, as the copy with loose pairs dropped may (it changes `pairs` only).
    pub(crate) orientation: std::sync::OnceLock<crate::consistency::Tetrahedra>,
    /// The left and right limb parts a boot may have named as each other ([`crate::twins`]), made when first
    /// asked for; like `orientation`, they depend on what nothing changes once they are asked for.
    pub(crate) twins: std::sync::OnceLock<crate::twins::Twins>,
    /// The template the model was made from ([`crate::refit`] starts from it).
    pub template: Template,
}

/// One of [`BodyModel`]'s `grow_pairs`: the other marker, the pair's bounds (lo, hi), their middle and half-width.
type GrowPair = (usize, f64, f64, f64, f64);

/// How far a rigid pair's distance may stray from its calibrated mean, millimetres: skin moves over bone and a
/// static pose is not a dynamic one, so 8 mm plus 6 % of the length, plus three standard deviations of the
/// calibration trial.
pub fn pair_tolerance(mean_mm: f64, sd_mm: f64) -> f64 {
    8.0 + 0.06 * mean_mm + 3.0 * sd_mm
}

/// Markers the global rotation search scores on, at most.
pub const COARSE_MARKERS: usize = 24;

/// The cap of the coarse search's nearest distances, millimetres (see [`boot`]).
const COARSE_CAP: f64 = 120.0;
/// The side of [`CoarseCloud`]'s cells, millimetres: the cap, so that a point is listed in the cells of a block of
/// three or four a side about it. Smaller cells list fewer points each but each point in many more cells, whose
/// making cost more than the shorter scans saved (half the cap took 3% more of a 42-marker trial than the cap,
/// 0.75 and 1.5 caps 0.2% and 1.2% more).
const COARSE_SIDE: f64 = COARSE_CAP;

/// Neighbours added to a marker's group when its segment is small or unknown.
const GROUP_MIN: usize = 4;

impl BodyModel {
    pub fn new(template: &Template) -> BodyModel {
        let reference = template.points();
        let n = reference.len();
        let names: Vec<String> = template.marker_names().map(str::to_owned).collect();
        let centre = median_point(&reference).unwrap_or_else(Point3::origin);
        let up = template.up_vector();
        let seg_of: Vec<Option<&crate::template::Segment>> =
            names.iter().map(|m| template.segment_of(m)).collect();
        let mut groups = Vec::with_capacity(n);
        for i in 0..n {
            let mut g: Vec<usize> = match seg_of[i] {
                Some(s) => s
                    .markers
                    .iter()
                    .filter_map(|m| template.index_of(m))
                    .filter(|&j| j != i)
                    .collect(),
                None => Vec::new(),
            };
            if g.len() < GROUP_MIN {
                // Nearest neighbours in the reference pose, preferring markers of no other segment.
                let mut others: Vec<(f64, usize)> = (0..n)
                    .filter(|&j| j != i && !g.contains(&j))
                    .map(|j| ((reference[j] - reference[i]).norm(), j))
                    .collect();
                others.sort_by(|a, b| a.0.total_cmp(&b.0));
                for (_, j) in others.into_iter().take(GROUP_MIN - g.len()) {
                    g.push(j);
                }
            }
            groups.push(g);
        }
        let mut pairs = Vec::new();
        let mut pairs_of = vec![Vec::new(); n];
        for i in 0..n {
            for &j in &groups[i] {
                if j < i && groups[j].contains(&i) {
                    continue; // already added from j's side
                }
                let (mean, sd) = match template.distance(&names[i], &names[j]) {
                    Some(d) => (d.mean_mm, d.sd_mm),
                    None => ((reference[i] - reference[j]).norm(), 0.0),
                };
                let tol = pair_tolerance(mean, sd);
                pairs_of[i].push(pairs.len());
                pairs_of[j].push(pairs.len());
                pairs.push(RigidPair {
                    a: i,
                    b: j,
                    mean_mm: mean,
                    tol_mm: tol,
                });
            }
        }
        let grid = rotation_grid(&up);
        let coarse = spread_subset(&reference, &centre, COARSE_MARKERS);
        let mut grid_coarse = Vec::with_capacity(grid.len() * coarse.len());
        for r in &grid {
            grid_coarse.extend(coarse.iter().map(|&i| r * (reference[i] - centre)));
        }
        let (coarse_grid, grid_cells) = CoarseGrid::of(&grid_coarse);
        let mut segment_of = vec![None; n];
        let mut segments: Vec<Vec<usize>> = Vec::new();
        for s in &template.segments {
            let members: Vec<usize> = s
                .markers
                .iter()
                .filter_map(|m| template.index_of(m))
                .filter(|&i| segment_of[i].is_none())
                .collect();
            if members.is_empty() {
                continue;
            }
            for &i in &members {
                segment_of[i] = Some(segments.len());
            }
            segments.push(members);
        }
        let anchors = segments
            .iter()
            .map(|s| largest_triangle(&reference, s))
            .collect();
        let mut ranges: Vec<f64> = template
            .distances
            .iter()
            .filter(|d| d.mean_mm < 450.0)
            .map(|d| d.max_mm - d.min_mm)
            .collect();
        ranges.sort_by(f64::total_cmp);
        let dynamic = ranges.get(ranges.len() / 2).is_some_and(|&r| r > 10.0);
        let mut bounds = vec![(f64::NAN, f64::NAN); n * n];
        let mut spread = vec![(f64::NAN, f64::NAN); n * n];
        for d in &template.distances {
            if let (Some(a), Some(b)) = (template.index_of(&d.a), template.index_of(&d.b)) {
                spread[a * n + b] = (d.mean_mm, d.sd_mm);
                spread[b * n + a] = (d.mean_mm, d.sd_mm);
                let widen = 5.0 + 0.1 * d.mean_mm;
                let (lo, hi) = (
                    d.min_mm.min(d.mean_mm) - widen,
                    d.max_mm.max(d.mean_mm) + widen,
                );
                bounds[a * n + b] = (lo, hi);
                bounds[b * n + a] = (lo, hi);
            }
        }
        let reference_near: Vec<bool> = (0..n * n)
            .map(|e| (reference[e / n] - reference[e % n]).norm() < 450.0)
            .collect();
        // Bounds known and near in the reference pose, in the order of k.
        let grow_pairs = (0..n)
            .map(|i| {
                (0..n)
                    .filter_map(|k| {
                        let (lo, hi) = bounds[i * n + k];
                        (lo.is_finite() && reference_near[i * n + k])
                            .then(|| (k, lo, hi, 0.5 * (lo + hi), (0.5 * (hi - lo)).max(1.0)))
                    })
                    .collect()
            })
            .collect();
        BodyModel {
            names,
            reference,
            centre,
            up,
            groups,
            pairs,
            pairs_of,
            segments,
            segment_of,
            anchors,
            bounds,
            spread,
            grid,
            grid_coarse,
            coarse_grid,
            grid_cells,
            coarse,
            dynamic,
            far_rigid_pairs: dynamic,
            grow_pairs,
            orientation: std::sync::OnceLock::new(),
            twins: std::sync::OnceLock::new(),
            template: template.clone(),
        }
    }

    pub fn len(&self) -> usize {
        self.reference.len()
    }

    pub fn is_empty(&self) -> bool {
        self.reference.is_empty()
    }

    /// Each marker's template neighbours checked over whole fragments: the markers whose pair has bounds with a
    /// midpoint under 450 mm, or that the calibration saw rigid (see `far_rigid_pairs`), as (marker, midpoint of
    /// the bounds, half their width but at least 5 mm).
    pub fn neighbour_pairs(&self) -> Vec<Vec<(usize, f64, f64)>> {
        let n = self.len();
        (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&k| k != i)
                    .filter_map(|k| {
                        let (lo, hi) = self.bounds[i * n + k];
                        let mean = 0.5 * (lo + hi);
                        let (m, sd) = self.spread[i * n + k];
                        let rigid = self.far_rigid_pairs && sd.is_finite() && sd < 0.02 * m;
                        (lo.is_finite() && (mean < 450.0 || rigid))
                            .then(|| (k, mean, (0.5 * (hi - lo)).max(5.0)))
                    })
                    .collect()
            })
            .collect()
    }

    /// For each marker, its `k` nearest [`BodyModel::neighbour_pairs`] (`near`, as that returns them) by the
    /// midpoint of their bounds, nearest first: the markers tracking confuses it with.
    pub fn closest_neighbours(near: &[Vec<(usize, f64, f64)>], k: usize) -> Vec<Vec<usize>> {
        near.iter()
            .map(|list| {
                let mut by_distance: Vec<(f64, usize)> =
                    list.iter().map(|&(j, mid, _)| (mid, j)).collect();
                by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
                by_distance.into_iter().take(k).map(|x| x.1).collect()
            })
            .collect()
    }

    /// Whether marker `i` at `pi` is consistent with the assigned positions of its group: returns
    /// (checks made, checks failed).
    pub fn check_marker(
        &self,
        i: usize,
        pi: &Point3<f64>,
        pos: &[Option<Point3<f64>>],
    ) -> (usize, usize) {
        let (mut checks, mut fails) = (0, 0);
        for &k in &self.pairs_of[i] {
            let p = &self.pairs[k];
            let other = if p.a == i { p.b } else { p.a };
            if let Some(q) = pos[other] {
                checks += 1;
                if ((q - pi).norm() - p.mean_mm).abs() > p.tol_mm {
                    fails += 1;
                }
            }
        }
        (checks, fails)
    }
}

/// Up to `k` indices of `points` spread over them: the point farthest from `centre`, then repeatedly the point
/// farthest from those chosen.
fn spread_subset(points: &[Point3<f64>], centre: &Point3<f64>, k: usize) -> Vec<usize> {
    if points.len() <= k {
        return (0..points.len()).collect();
    }
    let mut dist: Vec<f64> = points.iter().map(|p| (p - centre).norm_squared()).collect();
    let mut chosen = Vec::with_capacity(k);
    while chosen.len() < k {
        let Some((i, _)) = dist
            .iter()
            .enumerate()
            .filter(|(i, _)| !chosen.contains(i))
            .max_by(|a, b| a.1.total_cmp(b.1))
        else {
            break;
        };
        chosen.push(i);
        for (j, d) in dist.iter_mut().enumerate() {
            *d = d.min((points[j] - points[i]).norm_squared());
        }
    }
    chosen.sort_unstable();
    chosen
}

/// The three markers of `members` spanning the largest triangle, `None` for fewer than three or a degenerate set.
fn largest_triangle(reference: &[Point3<f64>], members: &[usize]) -> Option<[usize; 3]> {
    let mut best: Option<([usize; 3], f64)> = None;
    for (x, &a) in members.iter().enumerate() {
        for (y, &b) in members.iter().enumerate().skip(x + 1) {
            for &c in members.iter().skip(y + 1) {
                let area = (reference[b] - reference[a])
                    .cross(&(reference[c] - reference[a]))
                    .norm();
                if best.is_none_or(|(_, s)| area > s) {
                    best = Some(([a, b, c], area));
                }
            }
        }
    }
    best.filter(|(_, area)| *area > 100.0).map(|(t, _)| t)
}

/// Options of [`boot`].
#[derive(Debug, Clone, PartialEq)]
pub struct BootOptions {
    /// Share of `min(markers, points)` that must be verified for the boot to be accepted.
    pub entrance: f64,
    /// Rotations of the grid refined in full.
    pub candidates: usize,
    /// Final assignment gate, millimetres.
    pub gate_mm: f64,
}

impl Default for BootOptions {
    fn default() -> Self {
        BootOptions {
            entrance: 0.6,
            candidates: 6,
            gate_mm: 35.0,
        }
    }
}

/// A booted frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Boot {
    /// For each template marker, the index of its point in the frame.
    pub assignment: Vec<Option<usize>>,
    /// Markers assigned and verified against their group's pair distances.
    pub verified: usize,
    /// Mean distance between assigned points and their (group-fitted) prediction, millimetres.
    pub residual_mm: f64,
    /// Sum over markers of the distance to the prediction, or the gate for markers not verified: lower is better.
    pub score: f64,
    /// The global rigid fit.
    pub lab_from_template: Isometry3<f64>,
    /// Whether `verified` reached the entrance threshold.
    pub accepted: bool,
}

/// Labels one frame's points against the model (see the module docs). `None` when there are fewer than three
/// points or markers.
pub fn boot(model: &BodyModel, points: &[Point3<f64>], options: &BootOptions) -> Option<Boot> {
    let n = model.len();
    if points.len() < 3 || n < 3 {
        return None;
    }
    let data_centre = median_point(points)?;
    // Coarse score: capped squared nearest distance, so that limbs in another pose and missing markers cost a
    // bounded amount instead of dominating; over a spread subset of the markers, which ranks the grid's
    // rotations as well as all of them do at a fraction of the cost.
    let coarse_cloud = CoarseCloud::new(points, &data_centre, COARSE_CAP, &model.coarse_grid);
    // Only the best rotations matter (the candidates are picked from the top of the ranking), so a rotation
    // whose partial sum already exceeds the worst of the best `keep` found so far is dropped early: the sum only
    // grows. The ranking is by (sum, rotation), a rotation inserted after the equal sums before it.
    let per = model.coarse.len().max(1);
    let rank = |keep: usize| -> Vec<(f64, usize)> {
        let coarse = coarse_cloud.view();
        let mut scored: Vec<(f64, usize)> = Vec::with_capacity(keep + 1);
        let mut limit = f64::INFINITY;
        for (k, (rotated, cells)) in model
            .grid_coarse
            .chunks_exact(per)
            .zip(model.grid_cells.chunks_exact(per))
            .enumerate()
        {
            let s = coarse.sum_below(&data_centre, rotated, cells, limit);
            if s > limit {
                continue;
            }
            let at = scored.partition_point(|e| e.0 <= s);
            scored.insert(at, (s, k));
            if scored.len() > keep {
                scored.pop();
            }
            if scored.len() == keep {
                limit = scored[keep - 1].0;
            }
        }
        scored
    };
    // The distinct hypotheses from the top of a ranking: neighbours on the grid refine to the same optimum.
    let wanted = options.candidates.max(1);
    let choose = |scored: &[(f64, usize)]| -> Vec<Rotation3<f64>> {
        let mut chosen: Vec<Rotation3<f64>> = Vec::new();
        for (_, k) in scored {
            let r = model.grid[*k];
            if chosen.iter().all(|c| c.angle_to(&r) > 0.6) {
                chosen.push(r);
            }
            if chosen.len() >= wanted {
                break;
            }
        }
        chosen
    };
    // The candidates are found within the top dozen of the ranking in every boot of the soma benches, so the
    // best FIRST are ranked first, and the best KEEP only when those do not give them all. The best `keep` of a
    // ranking are the first `keep` of the full ranking, whatever `keep` is: a rotation among them has a sum no
    // higher than the worst kept at every point of the search (partial sums of non-negative terms never exceed
    // the whole, and the limit only falls to the final worst kept), so it is never dropped, and its sum is the
    // same terms added in the same order. So the best FIRST are the first FIRST of the best KEEP, and the
    // candidates picked from them, when they give them all, are those the best KEEP give. A smaller ranking
    // tightens the limit sooner, and more rotations are dropped after a few markers.
    const FIRST: usize = 16;
    const KEEP: usize = 64;
    let mut chosen = choose(&rank(FIRST));
    if chosen.len() < wanted {
        chosen = choose(&rank(KEEP));
    }
    let mut assigner = Assigner::new();
    let spacing = Spacing::new(model, points);
    let cloud = &spacing.cloud;
    let mut best: Option<Boot> = None;
    // The global fits refined so far, bit for bit. Two starts often converge to the same fit, and refining a fit
    // again gives the same candidate to the bit: its score equals the one it repeats, which is no lower than the
    // best since, so it could never be kept.
    let mut refined: Vec<[u64; 7]> = Vec::with_capacity(chosen.len());
    let mut icp_scratch = IcpScratch::with_capacity(model.len());
    for r in chosen {
        let init = Isometry3::from_parts(
            Translation3::from(data_centre.coords - r * model.centre.coords),
            UnitQuaternion::from_rotation_matrix(&r),
        );
        let global = trimmed_icp(&model.reference, points, cloud, init, &mut icp_scratch);
        let key = isometry_bits(&global);
        if refined.contains(&key) {
            continue;
        }
        refined.push(key);
        // A candidate replaces the best only with a lower score, so one whose score is sure not to be lower is
        // given up as soon as that is sure (see `refine_below`); only the best is returned.
        let beat = best.as_ref().map_or(f64::INFINITY, |b| b.score);
        let Some(candidate) = refine_below(
            model,
            points,
            &spacing,
            global,
            options,
            &mut assigner,
            beat,
        ) else {
            continue;
        };
        let better = match &best {
            None => true,
            Some(b) => candidate.score < b.score,
        };
        if better {
            best = Some(candidate);
        }
    }
    // A limb part named as its twin on the other side fits every pair the boot checked (see [`crate::twins`]).
    // Only an accepted boot is ever used by a template from motion, the one kind of template with twins to try.
    if let Some(b) = best.as_mut().filter(|b| b.accepted) {
        let twins = model.twins.get_or_init(|| crate::twins::Twins::new(model));
        if !twins.is_empty() {
            twins.repair(model, points, &mut b.assignment);
        }
    }
    best
}

/// The bits of an isometry's translation and rotation quaternion: equal exactly when every number is.
fn isometry_bits(t: &Isometry3<f64>) -> [u64; 7] {
    let (v, q) = (&t.translation.vector, t.rotation.coords);
    [
        v.x.to_bits(),
        v.y.to_bits(),
        v.z.to_bits(),
        q.x.to_bits(),
        q.y.to_bits(),
        q.z.to_bits(),
        q.w.to_bits(),
    ]
}

/// Group-wise refinement, optimal assignment and pair-distance verification of one global hypothesis.
pub fn refine_and_verify(
    model: &BodyModel,
    points: &[Point3<f64>],
    spacing: &Spacing,
    global: Isometry3<f64>,
    options: &BootOptions,
    assigner: &mut Assigner,
) -> Boot {
    refine_below(
        model,
        points,
        spacing,
        global,
        options,
        assigner,
        f64::INFINITY,
    )
    .expect("no score is below an infinite bound")
}

/// [`refine_and_verify`], given up (`None`) once its score is sure to be no lower than `beat`: first on the global
/// fit alone ([`rigid_bound`]), then after the first verification.
///
/// After the first verification the score can be bounded from below without growing: a marker assigned then
/// keeps its point through [`grow`] (which only fills missing markers) and costs either its residual plus a
/// quarter of its capped rigid distance, or the full gate when the last check drops it; a missing marker costs
/// the full gate when it is not grown, and when it is, half the gate plus a quarter of its capped rigid distance,
/// at least the one to the nearest point (with half the gate alone, most hypotheses of a frame that boots badly
/// were grown in full only to lose); at most one missing marker per free point can be grown, so at least the
/// cheapest of them cost that. Every term is non-negative, so the score's sums are at least these, up to rounding: the
/// bound is taken a part in 10⁹ lower, far more than the rounding of a hundred-term sum (~10⁻¹⁴ of it).
fn refine_below(
    model: &BodyModel,
    points: &[Point3<f64>],
    spacing: &Spacing,
    global: Isometry3<f64>,
    options: &BootOptions,
    assigner: &mut Assigner,
    beat: f64,
) -> Option<Boot> {
    let n = model.len();
    let m = points.len();
    if beat.is_finite() && rigid_bound_reaches(model, spacing, &global, options.gate_mm, beat) {
        return None;
    }
    let pred = articulate(model, points, Some(spacing), &global, None, None);
    // Only the pairs under the gate, in row-major order: what `Assigner::assign` keeps of the full matrix of
    // distances. Nearly every pair is far beyond the gate and is ruled out on its squared distance, with a margin
    // far above rounding; the root (`norm` is that root, so the same cost to the bit) is taken only for the rest,
    // where a root for each of the n × m pairs was a tenth of the refinement.
    //
    // A point farther along the spacing's cloud's axis than `reach`, a little over the gate, is over `lim2` by
    // far more than rounding, so only the cloud's run within `reach` of each prediction is measured (a point
    // with a NaN coordinate, left out of the cloud, has a NaN distance, which no gate admits), the squared
    // distance summed as `norm_squared` sums it; the row's few pairs are then put in point order.
    let gate = options.gate_mm;
    let lim2 = gate * gate * (1.0 + 1e-9);
    let reach = if gate >= 1e-150 {
        gate * (1.0 + 1e-6)
    } else {
        f64::INFINITY
    };
    let mut near = Vec::with_capacity(2 * n);
    for (i, p) in pred.iter().enumerate() {
        let first = near.len();
        spacing.cloud.each_within(p, reach, |j, d2| {
            if d2 > lim2 {
                return;
            }
            let c = d2.sqrt();
            if c.is_finite() && c < gate {
                near.push((i, j, c));
            }
        });
        if near.len() > first + 1 {
            near[first..].sort_unstable_by_key(|e| e.1);
        }
    }
    let mut assignment = assigner.assign_pairs(n, m, &near, &vec![gate; n]);
    // Verify: drop markers whose pair distances disagree with the template, worst first, until all agree.
    let mut pos: Vec<Option<Point3<f64>>> =
        assignment.iter().map(|a| a.map(|j| points[j])).collect();
    loop {
        let mut worst: Option<(usize, usize)> = None;
        for i in 0..n {
            if let Some(p) = pos[i] {
                let (checks, fails) = model.check_marker(i, &p, &pos);
                if fails * 3 > checks && worst.is_none_or(|(_, f)| fails > f) {
                    worst = Some((i, fails));
                }
            }
        }
        match worst {
            Some((i, _)) => {
                pos[i] = None;
                assignment[i] = None;
            }
            None => break,
        }
    }
    if beat.is_finite() {
        let gate = options.gate_mm;
        let mut bound = 0.0;
        let mut placed = 0;
        // What each missing marker costs at least when it is grown: half the gate, and a quarter of the capped
        // distance from the point it is grown on to where the global fit puts it, which is no less than the
        // distance to the nearest point. Beyond twice the gate (and the cap) that is the full gate anyway, so the
        // nearest point is looked for within that. (The nearest free point, a tighter bound, pruned too few more
        // candidates to pay for its look-ups.)
        let cut = (2.0 * gate).min(150.0);
        let mut if_grown: Vec<f64> = Vec::new();
        for (i, a) in assignment.iter().enumerate() {
            if let Some(j) = *a {
                placed += 1;
                let kept = (points[j] - pred[i]).norm()
                    + 0.25 * (points[j] - global * model.reference[i]).norm().min(150.0);
                bound += kept.min(gate);
            } else {
                let x = global * model.reference[i];
                // The nearest point's squared distance, summed as `norm` sums it: its root is that norm.
                let least = match spacing.cloud.nearest_within(&x, cut) {
                    Some((_, d2)) => d2.sqrt(),
                    None => cut,
                };
                if_grown.push((gate / 2.0 + 0.25 * least.min(150.0)).min(gate));
            }
        }
        // At most one missing marker per free point is grown: at least the cheapest ones, the others the gate.
        let growable = (n - placed).min(m - placed);
        if_grown.sort_unstable_by(f64::total_cmp);
        bound += if_grown[..growable].iter().sum::<f64>() + (n - placed - growable) as f64 * gate;
        if bound * (1.0 - 1e-9) >= beat {
            return None;
        }
    }
    let grown = grow_with(model, points, spacing, &mut assignment, assigner);
    for (i, a) in assignment.iter().enumerate() {
        pos[i] = a.map(|j| points[j]);
    }
    let mut verified = 0;
    let mut residual = 0.0;
    let mut count = 0;
    for i in 0..n {
        if let Some(p) = pos[i] {
            let (checks, _) = model.check_marker(i, &p, &pos);
            if checks > 0 || grown[i] {
                verified += 1;
            } else {
                // A marker with no assigned group mate cannot be checked: do not trust it.
                assignment[i] = None;
                continue;
            }
            residual += if grown[i] {
                options.gate_mm / 2.0
            } else {
                (p - pred[i]).norm()
            };
            count += 1;
        }
    }
    let residual_mm = if count > 0 {
        residual / count as f64
    } else {
        f64::INFINITY
    };
    // Robust total: every marker not verified costs the full gate. Articulation lets segments move freely, so a
    // wrong global hypothesis (a figure turned front to back) can fit nearly as well segment by segment; the
    // distance to the rigid global fit, capped, breaks that tie in favour of the hypothesis that needs less bending.
    let rigid: f64 = (0..n)
        .filter_map(|i| {
            assignment[i].map(|j| (points[j] - global * model.reference[i]).norm().min(150.0))
        })
        .sum();
    let score = residual + (n - count) as f64 * options.gate_mm + 0.25 * rigid;
    let need = (options.entrance * n.min(m) as f64).ceil().max(3.0) as usize;
    Some(Boot {
        assignment,
        verified,
        residual_mm,
        score,
        lab_from_template: global,
        accepted: verified >= need,
    })
}

/// Whether the score [`refine_below`] would give the global fit `global` is sure to be no lower than `beat`, told
/// before anything is articulated, assigned or grown from a lower bound of it (a part in 10⁹ low for rounding, as
/// the bound after the verification is): most wrong hypotheses of a boot are given up here, at a look-up per marker
/// instead of an articulation.
///
/// Every marker either costs the full gate (not verified) or its residual, which is never negative, plus a
/// quarter of the capped distance from its point to where the global fit puts it; that distance is at least the
/// one to the nearest point. So each marker costs at least the least of the gate and a quarter of its capped
/// nearest distance. Only distances under four gates (and the cap) can cost less than the gate: the nearest point
/// is looked for within that, and a marker with none there costs at least a quarter of it. The markers not looked
/// at yet cost at most the gate each in the bound, so the look-ups stop as soon as it can no longer reach `beat`
/// (the answer is then no, as it would be at the end).
fn rigid_bound_reaches(
    model: &BodyModel,
    spacing: &Spacing,
    global: &Isometry3<f64>,
    gate: f64,
    beat: f64,
) -> bool {
    const RIGID_CAP: f64 = 150.0;
    let cut = (4.0 * gate).min(RIGID_CAP);
    let n = model.reference.len();
    let mut bound = 0.0;
    for (k, r) in model.reference.iter().enumerate() {
        let x = global * r;
        let least = match spacing.cloud.nearest_within(&x, cut) {
            // The nearest point's squared distance, summed as `norm` sums it: its root is that norm.
            Some((_, d2)) => d2.sqrt(),
            None => cut,
        };
        bound += (0.25 * least.min(RIGID_CAP)).min(gate);
        if bound * (1.0 - 1e-9) >= beat {
            return true;
        }
        if bound + (n - k - 1) as f64 * gate < beat {
            return false;
        }
    }
    false
}

/// Predicts every marker: each segment gets its own rigid transform, the best of (a) the global fit, (b) the
/// global fit refined by ICP on the segment alone, and (c) every placement of the segment's anchor triangle on three
/// points with the same pair distances (pose-free, so a limb posed unlike the template is still found), scored by
/// the capped fit of all the segment's markers plus a mild preference for staying near the global fit.
/// Markers of no segment follow the global fit. `used` marks points that are already taken. `spacing`, when
/// given, holds the points' pairwise distances (see [`Spacing`]); without it they are computed as needed.
pub fn articulate(
    model: &BodyModel,
    points: &[Point3<f64>],
    spacing: Option<&Spacing>,
    global: &Isometry3<f64>,
    used: Option<&[bool]>,
    wanted: Option<&[bool]>,
) -> Vec<Point3<f64>> {
    let mut pred: Vec<Point3<f64>> = model.reference.iter().map(|p| global * p).collect();
    let free: Vec<usize> = (0..points.len())
        .filter(|&j| used.is_none_or(|u| !u[j]))
        .collect();
    if free.len() < 3 {
        return pred;
    }
    const CAP: f64 = 30.0;
    let mut is_near: Vec<bool> = Vec::new();
    let mut own_spacing: Option<Vec<f64>> = None;
    // The anchor scan's points fitting one side from its first point, without a spacing (a buffer for all the
    // segments).
    let mut third: Vec<usize> = Vec::new();
    let mut second: Vec<usize> = Vec::new();
    // The segment fits below ask for nearest points thousands of times per call: over a sorted cloud. With every
    // point free it is the cloud of all of them in their order, which a boot's spacing holds already.
    let own_cloud;
    let free_cloud = match (spacing, used) {
        (Some(sp), None) => &sp.cloud,
        _ => {
            own_cloud = SortedCloud::new(free.iter().map(|&j| points[j]));
            &own_cloud
        }
    };
    let mut icp_scratch = IcpScratch::with_capacity(model.len());
    // The free points within reach of the segment at hand (one buffer for all the segments), and which of the
    // free points (by their index in `free`) they are.
    let mut near: Vec<usize> = Vec::with_capacity(free.len());
    let mut near_free: Vec<bool> = vec![false; free.len()];
    // Capped fit of a segment's markers to the points near it; stops as soon as it exceeds `limit`. Says whether
    // it went through every marker, when it is the whole fit. Each marker's nearest squared distance is capped
    // at CAP², so it is looked for only among the near points within CAP of it along the free cloud's axis (see
    // `SortedCloud::nearest_d2_capped`): the same capped value as the least over all of them.
    let fit_within =
        |seg: &[usize], t: &Isometry3<f64>, near: &[bool], limit: f64| -> (f64, bool) {
            let mut total = 0.0;
            for &i in seg {
                let x = t * model.reference[i];
                total += free_cloud.nearest_d2_capped(&x, CAP, near).min(CAP * CAP);
                if total > limit {
                    return (total, false);
                }
            }
            (total, true)
        };
    // The segment's best transform so far and its cost; its whole capped fit, when that has been made already
    // (it is again, the same sum, in the final comparison); and whether it is still the global fit, whose segment
    // ICP is made already (the same steps from the same start).
    struct Best {
        cost: f64,
        t: Isometry3<f64>,
        fit: Option<f64>,
        global: bool,
    }
    for (s, seg) in model.segments.iter().enumerate() {
        if seg.len() < 3 || wanted.is_some_and(|w| seg.iter().all(|&i| !w[i])) {
            continue;
        }
        let centre = seg
            .iter()
            .fold(Vector3::zeros(), |a, &i| a + model.reference[i].coords)
            / seg.len() as f64;
        let centre = Point3::from(centre);
        let home = global * centre;
        // Limbs move, but a segment placed far from where the global fit puts it, or turned far from it, needs
        // more evidence: a mild cost per millimetre and per radian (a segment turned inside out about its own
        // centre fits a symmetric marker set just as well).
        let prior = |t: &Isometry3<f64>| {
            1.8 * (t * centre - home).norm() + 400.0 * t.rotation.angle_to(&global.rotation)
        };
        near.clear();
        for (c, &j) in free.iter().enumerate() {
            let within = (points[j] - home).norm() < 800.0;
            near_free[c] = within;
            if within {
                near.push(j);
            }
        }
        let near = &near;
        if near.len() < 3 {
            continue;
        }
        let near_cloud = &near_free[..];
        let fit =
            |seg: &[usize], t: &Isometry3<f64>| fit_within(seg, t, near_cloud, f64::INFINITY).0;
        let fit_global = fit(seg, global);
        let mut best = Best {
            cost: fit_global,
            t: *global,
            fit: Some(fit_global),
            global: true,
        };
        let icp = segment_icp(
            model,
            seg,
            points,
            &free,
            free_cloud,
            *global,
            &mut icp_scratch,
        );
        let fit_icp = fit(seg, &icp);
        let c = fit_icp + prior(&icp);
        if c < best.cost {
            best = Best {
                cost: c,
                t: icp,
                fit: Some(fit_icp),
                global: false,
            };
        }
        if let Some(([a, b, c3], [dab, dac, dbc])) = anchor_sides(model, s) {
            let (ra, rb, rc) = (model.reference[a], model.reference[b], model.reference[c3]);
            // A budget of placements keeps dense clouds (100+ points) from taking hundreds of milliseconds.
            let mut budget = 400usize;
            let place = |t: Option<Isometry3<f64>>, best: &mut Best| {
                if let Some(t) = t {
                    let pr = prior(&t);
                    if pr >= best.cost {
                        return;
                    }
                    let (f, whole) = fit_within(seg, &t, near_cloud, best.cost - pr);
                    let c = f + pr;
                    if c < best.cost {
                        *best = Best {
                            cost: c,
                            t,
                            fit: whole.then_some(f),
                            global: false,
                        };
                    }
                }
            };
            match spacing {
                // The same placements in the same order as the scan below, from the frame's list of point
                // triples that fit the triangle's sides (see [`Spacing`]), kept to the points near the segment.
                // The scan stopped placing once the budget was spent, so stopping the list there is the same.
                Some(sp) => {
                    is_near.clear();
                    is_near.resize(points.len(), false);
                    for &j in near {
                        is_near[j] = true;
                    }
                    for (k, &[p, q, r]) in sp.triples[s].iter().enumerate() {
                        let (p, q, r) = (p as usize, q as usize, r as usize);
                        if !is_near[p] || !is_near[q] || !is_near[r] {
                            continue;
                        }
                        if budget == 0 {
                            break;
                        }
                        budget -= 1;
                        let t = sp.placed[s][k].get_or_init(|| {
                            kabsch(&[ra, rb, rc], &[points[p], points[q], points[r]])
                        });
                        place(*t, &mut best);
                    }
                }
                None => {
                    // The scan asks for each pair's distance many times over (every r for every fitting (p, q)),
                    // and for the same pairs in every segment: the frame's distances are taken once per call, the
                    // first time a segment scans, the same roots as before.
                    let d = own_spacing.get_or_insert_with(|| pairwise_distances(points));
                    let m = points.len();
                    // The r fitting side ac from the current p are the same for every q: listed once per p, in
                    // the scan's order (what the scan tested for each q, with r ≠ p, tested once); see
                    // `fitting_side`.
                    'scan: for &p in near {
                        let row = &d[p * m..(p + 1) * m];
                        fitting_side(row, near, p, dac, &mut third);
                        if third.is_empty() {
                            continue;
                        }
                        // The q fitting side ab from p, listed the same way: the scan's q in its order.
                        fitting_side(row, near, p, dab, &mut second);
                        for &q in &second {
                            let row = &d[q * m..(q + 1) * m];
                            for &r in &third {
                                // Over the tolerance rules the pair out; a NaN miss does not, as in
                                // `fitting_side`.
                                if r == q || (row[r] - dbc).abs() > anchor_tol(dbc) {
                                    continue;
                                }
                                // The budget spent, the scan places nothing more: it stops here.
                                if budget == 0 {
                                    break 'scan;
                                }
                                budget -= 1;
                                place(
                                    kabsch(&[ra, rb, rc], &[points[p], points[q], points[r]]),
                                    &mut best,
                                );
                            }
                        }
                    }
                }
            }
        }
        let (t, fit_t) = if best.global {
            (icp, fit_icp)
        } else {
            let t = segment_icp(
                model,
                seg,
                points,
                &free,
                free_cloud,
                best.t,
                &mut icp_scratch,
            );
            (t, fit(seg, &t))
        };
        let t = if fit_t <= best.fit.unwrap_or_else(|| fit(seg, &best.t)) {
            t
        } else {
            best.t
        };
        for &i in seg {
            pred[i] = t * model.reference[i];
        }
    }
    pred
}

/// The points of `near` other than `p` whose distances from it (`row`, p's row of the frame's distances) fit a
/// side of length `side`, in `near`'s order, into `out`: what the anchor scan of [`articulate`] tests for each
/// point, with a pair whose miss is NaN not ruled out, as the scan's `miss > tol` test leaves it. Out of line:
/// written in the scan, whose placements call out, the loop read the row, its length, the side and the tolerance
/// from the stack at every point.
#[inline(never)]
fn fitting_side(row: &[f64], near: &[usize], p: usize, side: f64, out: &mut Vec<usize>) {
    let tol = anchor_tol(side);
    out.clear();
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    out.extend(
        near.iter()
            .copied()
            .filter(|&r| r != p && !((row[r] - side).abs() > tol)),
    );
}

/// A segment's anchor triangle (see [`BodyModel`]) and its sides' lengths |ab|, |ac|, |bc|.
fn anchor_sides(model: &BodyModel, s: usize) -> Option<([usize; 3], [f64; 3])> {
    let [a, b, c] = model.anchors[s]?;
    let (ra, rb, rc) = (model.reference[a], model.reference[b], model.reference[c]);
    Some((
        [a, b, c],
        [(rb - ra).norm(), (rc - ra).norm(), (rc - rb).norm()],
    ))
}

/// How far a pair of points may be from an anchor side of length `d` and still be placed on it.
fn anchor_tol(d: f64) -> f64 {
    8.0 + 0.05 * d
}

/// What [`articulate`]'s anchor search asks of one frame's points, for every segment and every candidate rotation
/// of a boot: the same for all of them, so it is worked out once per boot. The search tries each placement of a
/// segment's anchor triangle (a, b, c) on three points near the segment whose distances fit its sides; scanning
/// every pair and triple of points near each segment for each candidate, and taking a root per pair, was the
/// larger part of a boot's articulation. Here are the pairwise distances (each exactly
/// `(points[b] - points[a]).norm()`), and per segment the point triples (p, q, r) whose distances fit sides ab,
/// ac and bc, in the order the scan met them (p, then q, then r, each by index), so the search tries the same
/// placements in the same order; only which points are near the segment depends on the candidate.
///
/// A placement (the rigid fit of the triangle onto its three points) depends on nothing else either, and a
/// boot's candidates mostly try the same ones (the segment's near points overlap): each is fitted the first time
/// one asks for it and kept for the others, the same transform to the bit as fitting it again.
pub struct Spacing {
    m: usize,
    d: Vec<f64>,
    /// Per segment, the (p, q, r) fitting its anchor's sides (none for a segment without an anchor).
    triples: Vec<Vec<[u32; 3]>>,
    /// Per segment, the placement on each of `triples`, once asked for.
    placed: Vec<Vec<OnceCell<Option<Isometry3<f64>>>>>,
    /// The points as a sorted cloud, in their order: the boot's ICP and every candidate's articulation (all
    /// points free) query the same one.
    cloud: SortedCloud,
}

/// The point triples (p, q, r) whose distances `d` (row-major `m × m`) fit an anchor's sides |ab|, |ac|, |bc|, in
/// the order a scan of p, then q, then r, each by index, meets them: what [`Spacing`] holds, by the plain scan.
fn scan_triples(d: &[f64], m: usize, [dab, dac, dbc]: [f64; 3]) -> Vec<[u32; 3]> {
    // The scan in `articulate` rules out a pair whose miss is over the tolerance; a NaN one it keeps, which the
    // negated comparison says in one instruction (`miss <= tol || miss.is_nan()` took two).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let fits = |miss: f64, tol: f64| !(miss > tol);
    let mut list = Vec::new();
    // The r fitting side ac from the current p.
    let mut third: Vec<u32> = Vec::new();
    for p in 0..m {
        third.clear();
        third.extend(
            (0..m as u32).filter(|&r| fits((d[p * m + r as usize] - dac).abs(), anchor_tol(dac))),
        );
        // No r for this p, so no triple whatever q is.
        if third.is_empty() {
            continue;
        }
        for q in 0..m {
            if p == q || !fits((d[p * m + q] - dab).abs(), anchor_tol(dab)) {
                continue;
            }
            for &r in &third {
                let r = r as usize;
                if r != p && r != q && fits((d[q * m + r] - dbc).abs(), anchor_tol(dbc)) {
                    list.push([p as u32, q as u32, r as u32]);
                }
            }
        }
    }
    list
}

/// Every pair's distance `(points[b] - points[a]).norm()`, row-major `m × m`, zero on the diagonal.
fn pairwise_distances(points: &[Point3<f64>]) -> Vec<f64> {
    let m = points.len();
    // Made row by row, each entry pushed once (not zeroed first and written over): a row's entries before the
    // diagonal are the earlier rows' at its column, already there.
    let mut d = Vec::with_capacity(m * m);
    for a in 0..m {
        for b in 0..a {
            // Negating a difference is exact and squares drop the sign: one root serves both orders.
            d.push(d[b * m + a]);
        }
        d.push(0.0);
        d.extend(points[a + 1..].iter().map(|q| (q - points[a]).norm()));
    }
    d
}

impl Spacing {
    pub fn new(model: &BodyModel, points: &[Point3<f64>]) -> Spacing {
        let m = points.len();
        let d = pairwise_distances(points);
        let segments = model.segments.len();
        let mut triples = vec![Vec::new(); segments];
        // The scan in `articulate` rules out a pair whose miss is over the tolerance; a NaN one it keeps,
        // which the negated comparison says in one instruction (`miss <= tol || miss.is_nan()` took two).
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let fits = |miss: f64, tol: f64| !(miss > tol);
        // Every pair (a < b) by its distance. A side's fitting pairs are then one run of them: the miss
        // `(d - side).abs()` is computed from a difference that never decreases as d grows (rounding is monotone),
        // so it shrinks up to the side and grows beyond it, and the distances whose miss is within the tolerance
        // lie together. Each side's run is found by a bisection and a walk, and its pairs flag each other in one
        // bitset row per point, instead of every side testing every pair of every row. A NaN distance (a point
        // with a NaN coordinate) fits every side and sits in no order: then the scan of every row stays
        // (`scan_triples`).
        //
        // Only the pairs that might fit some side are sorted: a distance more than a micrometre outside every
        // side's side ± tolerance misses each by more than its tolerance (near those bounds, well under ten
        // metres, a difference rounds by less than 10⁻¹² mm), so it is in no run, and leaving it out of the order
        // keeps each run whole and the pairs before and after it as they were.
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in 0..segments {
            if let Some((_, sides)) = anchor_sides(model, s) {
                for side in sides {
                    lo = lo.min(side - anchor_tol(side));
                    hi = hi.max(side + anchor_tol(side));
                }
            }
        }
        let (lo, hi) = (lo - 1e-6, hi + 1e-6);
        let mut by_distance: Vec<(f64, u32, u32)> = Vec::new();
        let mut ordered = true;
        for a in 0..m {
            for b in a + 1..m {
                let v = d[a * m + b];
                ordered &= !v.is_nan();
                if v >= lo && v <= hi {
                    by_distance.push((v, a as u32, b as u32));
                }
            }
        }
        if ordered {
            // The distances are norms, never negative nor NaN here: `total_cmp` orders such floats as their bits
            // order as integers, so comparing the bits gives every comparison the same answer, and the sort the
            // same order, at an integer comparison each.
            by_distance.sort_unstable_by_key(|x| x.0.to_bits());
        }
        let words = m.div_ceil(64);
        // Per point, the points whose distance to it fits side ab, and side ac (never the point itself: the scan
        // wants p ≠ q and r ≠ p).
        let (mut fit_ab, mut fit_ac): (Vec<u64>, Vec<u64>) = (Vec::new(), Vec::new());
        let flag_run = |side: f64, rows: &mut Vec<u64>| {
            let tol = anchor_tol(side);
            rows.clear();
            rows.resize(m * words, 0);
            // Below the side the distances that miss by too much come first.
            let start =
                by_distance.partition_point(|e| e.0 < side && !fits((e.0 - side).abs(), tol));
            for &(v, a, b) in &by_distance[start..] {
                if !fits((v - side).abs(), tol) {
                    break;
                }
                let (a, b) = (a as usize, b as usize);
                rows[a * words + b / 64] |= 1 << (b % 64);
                rows[b * words + a / 64] |= 1 << (a % 64);
            }
        };
        // The set bits of a row, ascending: the order the scan meets the points in.
        fn each_bit(row: &[u64]) -> impl Iterator<Item = usize> + '_ {
            row.iter().enumerate().flat_map(|(w, &word)| {
                let mut rest = word;
                std::iter::from_fn(move || {
                    (rest != 0).then(|| {
                        let bit = rest.trailing_zeros() as usize;
                        rest &= rest - 1;
                        w * 64 + bit
                    })
                })
            })
        }
        for (s, list) in triples.iter_mut().enumerate() {
            let Some((_, [dab, dac, dbc])) = anchor_sides(model, s) else {
                continue;
            };
            if !ordered {
                *list = scan_triples(&d, m, [dab, dac, dbc]);
                continue;
            }
            flag_run(dab, &mut fit_ab);
            flag_run(dac, &mut fit_ac);
            for p in 0..m {
                let ac = &fit_ac[p * words..(p + 1) * words];
                if ac.iter().all(|&w| w == 0) {
                    continue;
                }
                for q in each_bit(&fit_ab[p * words..(p + 1) * words]) {
                    for r in each_bit(ac) {
                        if r != q && fits((d[q * m + r] - dbc).abs(), anchor_tol(dbc)) {
                            list.push([p as u32, q as u32, r as u32]);
                        }
                    }
                }
            }
        }
        let placed = triples
            .iter()
            .map(|t| t.iter().map(|_| OnceCell::new()).collect())
            .collect();
        Spacing {
            m,
            d,
            triples,
            placed,
            cloud: SortedCloud::new(points.iter().copied()),
        }
    }

    fn get(&self, a: usize, b: usize) -> f64 {
        self.d[a * self.m + b]
    }
}

/// Finds markers missing from a partial labelling of one frame: the markers assigned so far give a global fit,
/// [`articulate`] searches the segments that lack markers among the free points, and the missing markers are
/// assigned optimally within `gate_mm`; each must agree with its group's pair distances. Returns how many were
/// added to `assignment` (marker → point index).
pub fn recover(
    model: &BodyModel,
    points: &[Point3<f64>],
    assignment: &mut [Option<usize>],
    gate_mm: f64,
) -> usize {
    let n = model.len();
    let mut used = vec![false; points.len()];
    let (mut src, mut dst) = (Vec::new(), Vec::new());
    for (i, a) in assignment.iter().enumerate() {
        if let Some(j) = *a {
            used[j] = true;
            src.push(model.reference[i]);
            dst.push(points[j]);
        }
    }
    let missing: Vec<bool> = assignment.iter().map(Option::is_none).collect();
    let free: Vec<usize> = (0..points.len()).filter(|&j| !used[j]).collect();
    if free.is_empty() || !missing.iter().any(|&m| m) {
        return 0;
    }
    if !some_check_may_pass(model, points, assignment, &free) {
        return 0;
    }
    let Some(global) = kabsch(&src, &dst) else {
        return 0;
    };
    // Segments are fitted to all points (their markers already named are the best evidence of where they are);
    // only the free points are then assigned.
    let pred = articulate(model, points, None, &global, None, Some(&missing));
    let rows: Vec<usize> = (0..n).filter(|&i| missing[i]).collect();
    let mut cost = vec![f64::INFINITY; rows.len() * free.len()];
    for (a, &i) in rows.iter().enumerate() {
        for (b, &j) in free.iter().enumerate() {
            cost[a * free.len() + b] = (points[j] - pred[i]).norm();
        }
    }
    let got =
        crate::assignment::assign_gated(rows.len(), free.len(), &cost, &vec![gate_mm; rows.len()]);
    let mut pos: Vec<Option<Point3<f64>>> =
        assignment.iter().map(|a| a.map(|j| points[j])).collect();
    let mut added = Vec::new();
    for (a, b) in got.iter().enumerate() {
        if let Some(b) = b {
            pos[rows[a]] = Some(points[free[*b]]);
            added.push((rows[a], free[*b]));
        }
    }
    let mut count = 0;
    for (i, j) in added {
        let (checks, fails) = model.check_marker(i, &points[j], &pos);
        if checks > 0 && fails * 3 <= checks {
            assignment[i] = Some(j);
            count += 1;
        } else {
            pos[i] = None;
        }
    }
    count
}

/// Whether [`recover`] may add a marker: one it adds has a check of [`BodyModel::check_marker`] at least and at
/// most a third of them failing, against the markers assigned before and those added with it (on other free
/// points). For a missing marker on a free point (`free`), the checks against partners assigned already are known;
/// a missing partner adds a check only when it is added, on another free point, and a passing one only when one
/// of those passes. Counting each missing partner that may pass as passing and the others as absent (a failing
/// check only takes more passes) is the most the marker can have: unless that leaves at most a third failing for
/// some missing marker and free point, nothing is added (the same test on the same numbers; a NaN passes it, as in
/// `check_marker`), and the articulation and the assignment are not made. Most frames where markers are missing
/// have no free point that fits one.
fn some_check_may_pass(
    model: &BodyModel,
    points: &[Point3<f64>],
    assignment: &[Option<usize>],
    free: &[usize],
) -> bool {
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let passes = |pair: &RigidPair, q: &Point3<f64>, pi: &Point3<f64>| {
        !(((q - pi).norm() - pair.mean_mm).abs() > pair.tol_mm)
    };
    (0..model.len())
        .filter(|&i| assignment[i].is_none())
        .any(|i| {
            free.iter().any(|&j| {
                let (mut checks, mut fails) = (0, 0);
                for &e in &model.pairs_of[i] {
                    let pair = &model.pairs[e];
                    let other = if pair.a == i { pair.b } else { pair.a };
                    let pass = match assignment[other] {
                        Some(k) => Some(passes(pair, &points[k], &points[j])),
                        None => free
                            .iter()
                            .any(|&o| o != j && passes(pair, &points[o], &points[j]))
                            .then_some(true),
                    };
                    if let Some(pass) = pass {
                        checks += 1;
                        fails += usize::from(!pass);
                    }
                }
                checks > 0 && fails * 3 <= checks
            })
        })
}

/// Grows a partial labelling by distance bounds: a missing marker takes the free point whose distances to the
/// markers already placed nearby (template distance under 450 mm, at least two of them) all fall within the
/// template's bounds for those pairs. This reaches limbs whose segments have too few markers to be fitted
/// rigidly (a thigh with a wand and a knee marker), with no assumption about the pose. Rounds repeat while
/// markers are added; each round is an optimal assignment on the mean normalised excess. Returns which markers
/// were added. The distances between points are `spacing`'s: the same roots, so the same costs to the bit, where
/// each (missing marker, free point, placed neighbour) used to take its own.
pub fn grow(
    model: &BodyModel,
    points: &[Point3<f64>],
    spacing: &Spacing,
    assignment: &mut [Option<usize>],
) -> Vec<bool> {
    grow_with(model, points, spacing, assignment, &mut Assigner::new())
}

/// [`grow`], with the buffers of a caller's assigner (the same answers as a fresh one's: it keeps nothing else
/// from call to call).
fn grow_with(
    model: &BodyModel,
    points: &[Point3<f64>],
    spacing: &Spacing,
    assignment: &mut [Option<usize>],
    assigner: &mut Assigner,
) -> Vec<bool> {
    let n = model.len();
    let mut gates: Vec<f64> = Vec::new();
    let mut grown = vec![false; n];
    let mut used = vec![false; points.len()];
    let (mut rows, mut cols, mut cost) = (Vec::new(), Vec::new(), Vec::new());
    // Per missing marker, its placed neighbours: the point each sits on, its bounds, their middle and half-width
    // (at least 1 mm).
    let mut near: Vec<(usize, f64, f64, f64, f64)> = Vec::new();
    for _round in 0..4 {
        used.iter_mut().for_each(|u| *u = false);
        for j in assignment.iter().flatten() {
            used[*j] = true;
        }
        rows.clear();
        rows.extend((0..n).filter(|&i| assignment[i].is_none()));
        cols.clear();
        cols.extend((0..points.len()).filter(|&j| !used[j]));
        if rows.is_empty() || cols.is_empty() {
            break;
        }
        cost.clear();
        cost.resize(rows.len() * cols.len(), f64::INFINITY);
        for (a, &i) in rows.iter().enumerate() {
            near.clear();
            near.extend(
                model.grow_pairs[i]
                    .iter()
                    .filter_map(|&(k, lo, hi, mid, half)| {
                        Some((assignment[k]?, lo, hi, mid, half))
                    }),
            );
            if near.len() < 2 {
                continue;
            }
            for (b, &j) in cols.iter().enumerate() {
                let mut excess = 0.0;
                let mut bad = false;
                for &(q, lo, hi, mid, half) in &near {
                    let d = spacing.get(j, q);
                    // Outside the bounds: `(lo - d).max(d - hi).max(0.0) > 0.0` as it was written, without its
                    // NaN rules (a difference of two numbers is positive exactly when the first is the greater,
                    // and a NaN distance fails both this and that).
                    if d < lo || d > hi {
                        bad = true;
                        break;
                    }
                    // Prefer points in the middle of their ranges.
                    excess += ((d - mid) / half).abs();
                }
                if !bad {
                    cost[a * cols.len() + b] = excess / near.len() as f64;
                }
            }
        }
        gates.clear();
        gates.resize(rows.len(), 1.0);
        let got = assigner.assign(rows.len(), cols.len(), &cost, &gates);
        let mut added = 0;
        for (a, b) in got.iter().enumerate() {
            if let Some(b) = b {
                // A point that fits two missing markers equally is ambiguous: leave it to tracking.
                let c = cost[a * cols.len() + b];
                let rivals = (0..rows.len())
                    .filter(|&r| r != a && cost[r * cols.len() + b] < c + 0.1)
                    .count();
                let alternatives = (0..cols.len())
                    .filter(|&o| o != *b && cost[a * cols.len() + o] < c + 0.1)
                    .count();
                if rivals == 0 && alternatives == 0 {
                    assignment[rows[a]] = Some(cols[*b]);
                    grown[rows[a]] = true;
                    added += 1;
                }
            }
        }
        if added == 0 {
            break;
        }
    }
    grown
}

/// A few ICP steps of one segment alone, pairing each marker with its nearest point among `free` (whose
/// [`SortedCloud`] is `cloud`). Steps as in [`trimmed_icp`].
fn segment_icp(
    model: &BodyModel,
    seg: &[usize],
    points: &[Point3<f64>],
    free: &[usize],
    cloud: &SortedCloud,
    t: Isometry3<f64>,
    scratch: &mut IcpScratch,
) -> Isometry3<f64> {
    shrinking_icp(
        seg.iter().map(|&i| model.reference[i]),
        |c| points[free[c]],
        cloud,
        t,
        &[60.0, 40.0, 25.0],
        1,
        scratch,
    )
}

/// ICP with a shrinking cut-off: each template point is paired with its nearest data point, pairs beyond the
/// cut-off are ignored, and the rigid fit is re-estimated (Besl & McKay 1992, trimmed as in Chetverikov 2002).
// Not inlined: it runs a few times a boot, and inlined into `boot` it cost 0.1M instructions more a bench
// (measured, in the code around it rather than in itself).
#[inline(never)]
fn trimmed_icp(
    reference: &[Point3<f64>],
    points: &[Point3<f64>],
    cloud: &SortedCloud,
    t: Isometry3<f64>,
    scratch: &mut IcpScratch,
) -> Isometry3<f64> {
    let cuts = [
        250.0, 180.0, 130.0, 100.0, 80.0, 60.0, 50.0, 40.0, 40.0, 40.0,
    ];
    shrinking_icp(
        reference.iter().copied(),
        |j| points[j],
        cloud,
        t,
        &cuts,
        3,
        scratch,
    )
}

/// The buffers of [`shrinking_icp`], kept by a caller that runs it many times (every segment of an
/// articulation, every candidate of a boot) rather than allocated and grown again in each run.
struct IcpScratch {
    src: Vec<Point3<f64>>,
    dst: Vec<Point3<f64>>,
    /// The nearest point (index, squared distance) of each reference point under the `t` they were found for,
    /// where it is within that step's cut-off; the cut-offs only shrink, so it is the nearest within each later
    /// one too, and a reference point with none has none within them.
    nearest: Vec<Option<(usize, f64)>>,
    /// Which reference points the step's pairs use, and which the last fit used (the fit that made `t`).
    used: Vec<bool>,
    used_before: Vec<bool>,
}

impl IcpScratch {
    /// Room for `n` reference points in each buffer (the runs ask for no more than the template's markers).
    fn with_capacity(n: usize) -> IcpScratch {
        IcpScratch {
            src: Vec::with_capacity(n),
            dst: Vec::with_capacity(n),
            nearest: Vec::with_capacity(n),
            used: Vec::with_capacity(n),
            used_before: Vec::with_capacity(n),
        }
    }
}

/// The steps of [`trimmed_icp`] and [`segment_icp`]: under each cut-off in turn, every reference point (placed
/// by `t`) is paired with its nearest point in `cloud` (`point` gives the point of a cloud index), the pairs
/// within the cut-off are fitted rigidly, and that fit is the next `t`; it stops early when fewer than `least`
/// pairs are within the cut-off, or when they cannot be fitted.
///
/// Once the fit stops moving, the steps repeat work: a step whose `t` is the one the nearest points were last
/// found for finds the same points again, and when the fit that made `t` started from that same `t` and used
/// the same pairs, fitting them again gives `t` once more. Both are skipped, which leaves every fit and the
/// result exactly as the plain loop makes them.
fn shrinking_icp(
    reference: impl Iterator<Item = Point3<f64>> + Clone,
    point: impl Fn(usize) -> Point3<f64>,
    cloud: &SortedCloud,
    mut t: Isometry3<f64>,
    cuts: &[f64],
    least: usize,
    scratch: &mut IcpScratch,
) -> Isometry3<f64> {
    let IcpScratch {
        src,
        dst,
        nearest,
        used,
        used_before,
    } = scratch;
    // Whatever an earlier call left: only `found_for` says the nearest points are this call's.
    used_before.clear();
    let mut found_for: Option<Isometry3<f64>> = None;
    for &cut in cuts {
        let fresh = found_for != Some(t);
        if fresh {
            nearest.clear();
            nearest.extend(
                reference
                    .clone()
                    .map(|q| cloud.nearest_within(&(t * q), cut)),
            );
            found_for = Some(t);
        }
        src.clear();
        dst.clear();
        used.clear();
        for (q, &near) in reference.clone().zip(nearest.iter()) {
            let within = near.filter(|&(_, d2)| d2 < cut * cut);
            used.push(within.is_some());
            if let Some((j, _)) = within {
                src.push(q);
                dst.push(point(j));
            }
        }
        if src.len() < least {
            break;
        }
        // The same pairs as the fit that made `t`: the nearest points were found for the `t` that fit started
        // from, which is `t` again (it did not move), and the same ones are within the cut-off.
        if !fresh && used == used_before {
            continue;
        }
        match kabsch(src, dst) {
            Some(next) => t = next,
            None => break,
        }
        std::mem::swap(used, used_before);
    }
    t
}

/// The least-squares rigid transform taking `src` onto `dst` (Kabsch 1976, with the reflection fix), `None` for
/// fewer than three pairs or a degenerate (collinear) set.
pub fn kabsch(src: &[Point3<f64>], dst: &[Point3<f64>]) -> Option<Isometry3<f64>> {
    let n = src.len().min(dst.len());
    // Both cut to `n`, so that the fit's reads (k < n) need no bound checks.
    let (src, dst) = (&src[..n], &dst[..n]);
    let fit = crate::registration::fit(n, |k| (src[k], dst[k]))?;
    // A rotation about the line of (nearly) collinear points is not determined.
    if fit.degenerate {
        return None;
    }
    let rot = fit.rotation;
    let t = fit.to_centroid.coords - rot * fit.from_centroid.coords;
    Some(Isometry3::from_parts(Translation3::from(t), rot))
}

/// Coordinate-wise median, `None` for no points.
pub fn median_point(points: &[Point3<f64>]) -> Option<Point3<f64>> {
    if points.is_empty() {
        return None;
    }
    let mut c = [0.0; 3];
    let mut buf: Vec<f64> = Vec::with_capacity(points.len());
    for (axis, out) in c.iter_mut().enumerate() {
        buf.clear();
        buf.extend(points.iter().map(|p| p[axis]));
        buf.sort_by(f64::total_cmp);
        let k = buf.len();
        *out = if k % 2 == 1 {
            buf[k / 2]
        } else {
            0.5 * (buf[k / 2 - 1] + buf[k / 2])
        };
    }
    Some(Point3::from(c))
}

/// The axis (0, 1 or 2) the points spread most on, the last of equals, and their least and greatest coordinate on
/// it; coordinates that are NaN are passed over. What [`SortedCloud`] cuts its points along.
fn widest_axis<'a>(points: impl Iterator<Item = &'a Point3<f64>> + Clone) -> (usize, (f64, f64)) {
    let range = |c: usize| {
        points
            .clone()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[c]), hi.max(p[c]))
            })
    };
    let ranges = [range(0), range(1), range(2)];
    let axis = (0..3)
        .max_by(|&a, &b| {
            let (ra, rb) = (ranges[a].1 - ranges[a].0, ranges[b].1 - ranges[b].0);
            ra.total_cmp(&rb)
        })
        .unwrap_or(0);
    (axis, ranges[axis])
}

/// [`SortedCloud`]'s key, x, y, z and index columns, all of one length.
type Columns<'a> = (&'a [f64], &'a [f64], &'a [f64], &'a [f64], &'a [usize]);

/// Points sorted along the axis they spread most on, for the ICP's nearest-point queries, which only ask for the
/// nearest point within a cut-off: the points within it lie in the run of the sorted order whose coordinate on
/// that axis is within the cut-off of the query's, found by bisection, and only that run (a fifth of the body
/// for the global ICP's cut-offs, far less for a segment's) is scanned. A full scan per query, with a branch per
/// point for the index, was the dearest part of a boot's ICP.
struct SortedCloud {
    axis: usize,
    /// The points' coordinates on `axis`, ascending, and all three, and each point's index in the input, in that
    /// order. Points with a NaN coordinate are left out: no distance to them is ever the least.
    key: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    index: Vec<usize>,
    /// Where a run starts, roughly, in one step instead of a bisection: the keys' span cut into as many equal
    /// buckets as there are keys, the bucket of `v` being `(v - base) * scale` rounded down (the last taking the
    /// top), and `start[t]` the first position in bucket `t` or after it. A hint only: [`SortedCloud::run_start`]
    /// is exact whatever it says.
    base: f64,
    scale: f64,
    start: Vec<u32>,
}

impl SortedCloud {
    fn new(points: impl IntoIterator<Item = Point3<f64>>) -> SortedCloud {
        let points: Vec<(usize, Point3<f64>)> = points
            .into_iter()
            .enumerate()
            .filter(|(_, p)| !(p.x.is_nan() || p.y.is_nan() || p.z.is_nan()))
            .collect();
        let (axis, _) = widest_axis(points.iter().map(|(_, p)| p));
        let mut order = points;
        order.sort_by(|a, b| a.1[axis].total_cmp(&b.1[axis]).then(a.0.cmp(&b.0)));
        let key: Vec<f64> = order.iter().map(|(_, p)| p[axis]).collect();
        let buckets = key.len().max(1);
        let base = key.first().copied().unwrap_or(0.0);
        let width = (key.last().copied().unwrap_or(0.0) - base) / buckets as f64;
        // An empty or infinite span puts every key in the first bucket: still exact, only slower.
        let scale = if width.is_finite() && width > 0.0 {
            1.0 / width
        } else {
            0.0
        };
        // The bucket never decreases as the key grows (each step of it rounds monotonically), so the keys in
        // bucket t or after it are a suffix of the sorted keys.
        let mut start = vec![0u32; buckets + 1];
        for &v in &key {
            start[(((v - base) * scale) as usize).min(buckets - 1) + 1] += 1;
        }
        for t in 0..buckets {
            start[t + 1] += start[t];
        }
        SortedCloud {
            axis,
            key,
            x: order.iter().map(|(_, p)| p.x).collect(),
            y: order.iter().map(|(_, p)| p.y).collect(),
            z: order.iter().map(|(_, p)| p.z).collect(),
            index: order.iter().map(|(j, _)| *j).collect(),
            base,
            scale,
            start,
        }
    }

    /// The first position whose key `a` has `a - qa > -cut` (the first within `cut` of `qa` along the axis, as
    /// the distance computes the offset): the bisection `partition_point(|&a| a - qa <= -cut)`, whose test holds
    /// for the keys before that position and none after (the keys ascend and rounding is monotone). From the
    /// bucket hint it walks on while the test holds; a hint already past the position (only by rounding at a
    /// bucket's edge) bisects what lies before it.
    // Inlined into its two callers: a call per query (thousands per boot) cost more than the walk.
    #[inline(always)]
    fn run_start(&self, qa: f64, cut: f64) -> usize {
        let before = |k: usize| self.key[k] - qa <= -cut;
        // A saturating conversion, 0 for NaN; a signed one is the cheaper.
        let t = (((qa - cut - self.base) * self.scale) as i64).clamp(0, self.start.len() as i64 - 2)
            as usize;
        let mut k = self.start[t] as usize;
        if k > 0 && !before(k - 1) {
            return self.key[..k].partition_point(|&a| a - qa <= -cut);
        }
        while k < self.key.len() && before(k) {
            k += 1;
        }
        k
    }

    /// Each point whose offset from `q` along the axis is under `reach` either way (as the distance computes it),
    /// with its input index and its squared distance from `q`, `(dx² + dy²) + dz²` as `norm_squared` sums it;
    /// in the axis order.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn each_within(&self, q: &Point3<f64>, reach: f64, mut each: impl FnMut(usize, f64)) {
        let qa = q[self.axis];
        let from = self.run_start(qa, reach);
        let (key, x, y, z, index) = self.columns();
        for k in from..key.len() {
            if !(key[k] - qa < reach) {
                break;
            }
            let (dx, dy, dz) = (x[k] - q.x, y[k] - q.y, z[k] - q.z);
            each(index[k], dx * dx + dy * dy + dz * dz);
        }
    }

    /// The key, coordinate and index columns cut to one length, so that one bound serves every look-up of a walk
    /// over them. Inlined so that the caller sees the equal lengths: called, the walks took 2% more instructions.
    #[inline(always)]
    fn columns(&self) -> Columns<'_> {
        let len = self.key.len();
        (
            &self.key[..len],
            &self.x[..len],
            &self.y[..len],
            &self.z[..len],
            &self.index[..len],
        )
    }

    /// The nearest point to `q` (its input index, the first of equals, and its squared distance) when it is
    /// nearer than `cut`, else `None`: exactly what a full scan finds whenever that is nearer than `cut`. A point
    /// left out has an offset on the axis, computed as the distance computes it, of at least `cut`, so its
    /// squared distance (a sum of that offset's square and two more squares) is at least `cut`² too.
    ///
    /// The run's end is found by walking on from its start: the keys ascend, so `a - qa < cut` holds up to a
    /// point and no further, and the first key failing it is where a bisection for the end would stop (a NaN
    /// query fails it at once, an empty run as the bisection gives).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn nearest_within(&self, q: &Point3<f64>, cut: f64) -> Option<(usize, f64)> {
        let qa = q[self.axis];
        let from = self.run_start(qa, cut);
        let (mut best, mut at) = (f64::INFINITY, usize::MAX);
        let (key, x, y, z, index) = self.columns();
        let len = key.len();
        for k in from..len {
            if !(key[k] - qa < cut) {
                break;
            }
            let (dx, dy, dz) = (x[k] - q.x, y[k] - q.y, z[k] - q.z);
            let d = dx * dx + dy * dy + dz * dz;
            // Nearer, or as near with a lower index: most points are farther, which the first test alone says
            // (a NaN distance fails it, as it failed both tests before).
            if d <= best && (d < best || index[k] < at) {
                (best, at) = (d, index[k]);
            }
        }
        (best < cut * cut).then_some((at, best))
    }

    /// The least squared distance from `q` to the points flagged in `keep` (by input index), ∞ for none, where
    /// that is under `cut`²; else something at least `cut`². Capped at `cut`², it is the capped least over all
    /// the flagged points: a point left out has an offset on the axis of at least `cut`, so a squared distance of
    /// at least `cut`² (as in [`SortedCloud::nearest_within`]), and the least of the others is the same value
    /// whatever the order they are met in (a NaN distance, never below the best, is passed over either way).
    // The run's end is the test the bisection for it made, negated (a NaN query ends it at once, as there).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn nearest_d2_capped(&self, q: &Point3<f64>, cut: f64, keep: &[bool]) -> f64 {
        let qa = q[self.axis];
        let from = self.run_start(qa, cut);
        let mut best = f64::INFINITY;
        let (key, x, y, z, index) = self.columns();
        let len = key.len();
        // The keys ascend, so `a - qa < cut` holds up to a point and no further: the run ends at the first that
        // fails it, where the bisection for its end would put it.
        for k in from..len {
            if !(key[k] - qa < cut) {
                break;
            }
            if !keep[index[k]] {
                continue;
            }
            let (dx, dy, dz) = (x[k] - q.x, y[k] - q.y, z[k] - q.z);
            let d = dx * dx + dy * dy + dz * dz;
            best = if d < best { d } else { best };
        }
        best
    }
}

/// A grid of cubes relative to a frame's centre: their side, its first cell on each axis and its cells along
/// each. The model's is the smallest of cubes of [`COARSE_SIDE`] holding every query of the coarse search (see
/// [`CoarseCloud`]), or of cubes twice, four times... as wide when that would be over [`MAX_CELLS`] cells (a
/// template with a marker far from the others).
#[derive(Debug, Clone, Copy, PartialEq)]
struct CoarseGrid {
    side: f64,
    first: [i64; 3],
    dims: [usize; 3],
}

/// The coarse grid's cells at most (4 bytes a cell for every boot).
const MAX_CELLS: usize = 1 << 16;

impl CoarseGrid {
    /// The grid of the cells `offsets` fall in, and each offset's cell in it, by the index
    /// [`CoarseGrid::cell`] gives.
    fn of(offsets: &[Vector3<f64>]) -> (CoarseGrid, Vec<u32>) {
        // An offset with a coordinate that is not finite makes a query no point is near (its distances are
        // infinite or NaN, the cap's either way), whatever cell it scans: it is given the first.
        let finite = |v: &Vector3<f64>| v.iter().all(|c| c.is_finite());
        let mut side = COARSE_SIDE;
        loop {
            let cell_of = |v: &Vector3<f64>| [0, 1, 2].map(|c| (v[c] / side).floor() as i64);
            let (mut lo, mut hi) = ([0i64; 3], [0i64; 3]);
            for (k, v) in offsets.iter().filter(|v| finite(v)).enumerate() {
                let e = cell_of(v);
                for c in 0..3 {
                    (lo[c], hi[c]) = if k == 0 {
                        (e[c], e[c])
                    } else {
                        (lo[c].min(e[c]), hi[c].max(e[c]))
                    };
                }
            }
            let dims = [0, 1, 2].map(|c| (hi[c].saturating_sub(lo[c]) as usize).saturating_add(1));
            if dims.iter().fold(1usize, |a, &d| a.saturating_mul(d)) > MAX_CELLS {
                side *= 2.0;
                continue;
            }
            let grid = CoarseGrid {
                side,
                first: lo,
                dims,
            };
            let index = offsets
                .iter()
                .map(|v| {
                    if !finite(v) {
                        return 0;
                    }
                    let e = cell_of(v);
                    grid.cell([0, 1, 2].map(|c| (e[c] - lo[c]) as usize)) as u32
                })
                .collect();
            return (grid, index);
        }
    }

    fn cells(&self) -> usize {
        self.dims.iter().product()
    }

    /// The index of the cell at `at` (counted from the first on each axis).
    fn cell(&self, at: [usize; 3]) -> usize {
        (at[0] * self.dims[1] + at[1]) * self.dims[2] + at[2]
    }
}

/// A frame's points in single precision, for the boot's coarse search: it ranks rotations on distances capped
/// at the cap (120 mm), for which single precision (coordinates to a micrometre at 10 m) is plenty; the ICP's
/// nearest point stays in double precision.
///
/// The points are listed in the cells of a grid of cubes about the frame's centre: a cell lists every point within
/// the cap (and a margin for rounding) of its cube, so a query scans only its own cell's few points, and a query
/// in a cell listing none is answered with the cap at once. A point not listed in the query's cell is farther
/// than the cap from it, and its squared distance, in single precision too, at least the cap's, whose capped
/// value is the cap either way; the least of the others is the same whatever order they are met in (a NaN
/// distance is never the least, and a NaN query finds none). So the capped distance is the full scan's to the
/// bit. The scan over every point for each of 24 markers under 600 rotations was the largest part of a boot, and
/// slabs cut along one axis still scanned a dozen points for most queries; a cell lists a few.
///
/// A query's cell comes with it: the model's offsets of the search's rotated markers from the centre are the
/// same for every boot, and so is the cell each falls in, rounded down on each axis ([`BodyModel`]'s
/// `grid_cells`). The grid is the model's, the cells those offsets fall in, laid out from the frame's centre, so
/// a query is in its cell (up to the rounding of the sum, which the margin covers), and no coordinate of it is
/// converted nor any bound tested per query; a point too far from every query is listed in no cell.
struct CoarseCloud {
    /// Cell e lists `points[span[e].0..span[e].1]`: both ends in one entry, so that a query reads one entry
    /// with one bound, and an empty cell is told from it alone.
    span: Vec<(u32, u32)>,
    points: Vec<[f32; 3]>,
    /// The cap's square in single precision, as a double (exactly).
    cap2: f64,
}

impl CoarseCloud {
    fn new(
        points: &[Point3<f64>],
        centre: &Point3<f64>,
        cap: f64,
        grid: &CoarseGrid,
    ) -> CoarseCloud {
        let cap2 = f64::from((cap * cap) as f32);
        let total = grid.cells();
        // The points in single precision, those with a coordinate that is not finite left out: a distance to
        // them is NaN or infinite, never under the cap nor the least. (With a centre that is not finite every
        // query is NaN, and finds none.)
        let single: Vec<[f32; 3]> = if (0..3).all(|c| centre[c].is_finite()) {
            points
                .iter()
                .map(|p| [p.x as f32, p.y as f32, p.z as f32])
                .filter(|p| p.iter().all(|c| c.is_finite()))
                .collect()
        } else {
            Vec::new()
        };
        // A margin over the cap for rounding: a millimetre, and a part in 10⁵ of the largest coordinate (single
        // precision rounds each to a part in 10⁷), so that a point not listed in a query's cell is beyond the cap
        // in single precision too.
        let size = single
            .iter()
            .flatten()
            .fold(centre.coords.abs().max(), |a, &c| a.max(f64::from(c).abs()));
        let reach = cap + 1.0 + 1e-5 * size;
        // Each point's block of cells within `reach` along each axis, and of those the cells whose cube is within
        // `reach` of it, as (cell, point): then sorted into the cells by counting.
        let cell_range = |v: f64, c: usize| -> Option<(usize, usize)> {
            let cell = |w: f64| ((w / grid.side).floor() as i64).saturating_sub(grid.first[c]);
            let (from, to) = (cell(v - reach), cell(v + reach));
            (to >= 0 && from < grid.dims[c] as i64)
                .then(|| (from.max(0) as usize, (to as usize).min(grid.dims[c] - 1)))
        };
        let gap = |v: f64, c: usize, k: usize| {
            let low = (grid.first[c] + k as i64) as f64 * grid.side;
            (low - v).max(v - (low + grid.side)).max(0.0)
        };
        let mut entries: Vec<(u32, u32)> = Vec::with_capacity(64 * single.len());
        for (j, p) in single.iter().enumerate() {
            let v = [0, 1, 2].map(|c| f64::from(p[c]) - centre[c]);
            let (Some(ra), Some(rb), Some(rc)) = (
                cell_range(v[0], 0),
                cell_range(v[1], 1),
                cell_range(v[2], 2),
            ) else {
                continue;
            };
            for a in ra.0..=ra.1 {
                let ga = gap(v[0], 0, a);
                for b in rb.0..=rb.1 {
                    let gb = gap(v[1], 1, b);
                    for c in rc.0..=rc.1 {
                        let gc = gap(v[2], 2, c);
                        if ga * ga + gb * gb + gc * gc < reach * reach {
                            entries.push((grid.cell([a, b, c]) as u32, j as u32));
                        }
                    }
                }
            }
        }
        // Counted into each cell's entry, summed up to and including it (its end), then each point put before the
        // end of its cell, which moves back to the cell's start (a cell's points in reverse, as good for a least).
        let mut start = vec![0u32; total + 1];
        for &(cell, _) in &entries {
            start[cell as usize] += 1;
        }
        for c in 1..total {
            start[c] += start[c - 1];
        }
        start[total] = entries.len() as u32;
        let mut listed = vec![[0.0f32; 3]; entries.len()];
        for &(cell, j) in &entries {
            start[cell as usize] -= 1;
            listed[start[cell as usize] as usize] = single[j as usize];
        }
        CoarseCloud {
            span: start.windows(2).map(|w| (w[0], w[1])).collect(),
            points: listed,
            cap2,
        }
    }

    /// The cloud's lists as slices, taken once for a search's queries: read through the cloud, their pointers,
    /// lengths and the cap were loaded again for every query.
    fn view(&self) -> CoarseView<'_> {
        CoarseView {
            span: &self.span,
            points: &self.points,
            cap2: self.cap2,
        }
    }
}

/// A [`CoarseCloud`] borrowed for its queries.
#[derive(Clone, Copy)]
struct CoarseView<'a> {
    span: &'a [(u32, u32)],
    points: &'a [[f32; 3]],
    cap2: f64,
}

impl CoarseView<'_> {
    /// The sum of the capped squared distances of the queries `offsets` (in `cells`) in order, stopped as soon
    /// as it is over `limit`.
    // Out of line: written in the search's loop, the running sum went to the stack and back at every query
    // (0.3M instructions of a 42-marker bench).
    #[inline(never)]
    fn sum_below(
        &self,
        centre: &Point3<f64>,
        offsets: &[Vector3<f64>],
        cells: &[u32],
        limit: f64,
    ) -> f64 {
        let mut s = 0.0;
        for (rq, &cell) in offsets.iter().zip(cells) {
            s += self.nearest2_capped(centre, rq, cell);
            if s > limit {
                break;
            }
        }
        s
    }

    /// Squared distance from `centre + offset` to the nearest point, in single precision, or the cap's square
    /// when there is none within the cap; `cell` is the model's cell of `offset` (see [`CoarseCloud`]).
    // Inlined: it is called some 14,000 times a boot and does little when the cell lists nothing.
    #[inline(always)]
    fn nearest2_capped(&self, centre: &Point3<f64>, offset: &Vector3<f64>, cell: u32) -> f64 {
        let cap2 = self.cap2;
        let (from, to) = self.span[cell as usize];
        if from == to {
            return cap2;
        }
        let (from, to) = (from as usize, to as usize);
        let q = centre + offset;
        let (qx, qy, qz) = (q.x as f32, q.y as f32, q.z as f32);
        let mut best = f32::INFINITY;
        for p in &self.points[from..to] {
            let (dx, dy, dz) = (p[0] - qx, p[1] - qy, p[2] - qz);
            let d = dx * dx + dy * dy + dz * dz;
            best = if d < best { d } else { best };
        }
        let least = f64::from(best);
        if least < cap2 { least } else { cap2 }
    }
}

/// Rotations that send `up` to each of [`UP_DIRECTIONS`] Fibonacci-lattice directions, times [`YAW_STEPS`]
/// headings about `up` (applied first).
fn rotation_grid(up: &Unit<Vector3<f64>>) -> Vec<Rotation3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut out = Vec::with_capacity(UP_DIRECTIONS * YAW_STEPS);
    for k in 0..UP_DIRECTIONS {
        let z = 1.0 - 2.0 * (k as f64 + 0.5) / UP_DIRECTIONS as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * k as f64;
        let dir = Vector3::new(r * phi.cos(), r * phi.sin(), z);
        let align = Rotation3::rotation_between(up, &dir).unwrap_or_else(|| {
            // Antiparallel: half a turn about any axis perpendicular to up.
            let axis = up
                .cross(&Vector3::x())
                .try_normalize(1e-9)
                .unwrap_or_else(|| up.cross(&Vector3::y()).normalize());
            Rotation3::from_axis_angle(&Unit::new_normalize(axis), std::f64::consts::PI)
        });
        for s in 0..YAW_STEPS {
            let yaw =
                Rotation3::from_axis_angle(up, std::f64::consts::TAU * s as f64 / YAW_STEPS as f64);
            out.push(align * yaw);
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn kabsch_recovers_a_rotation_and_translation() {
        let src = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(100.0, 0.0, 0.0),
            Point3::new(0.0, 50.0, 0.0),
            Point3::new(0.0, 0.0, 30.0),
        ];
        let t = Isometry3::new(Vector3::new(5.0, -3.0, 800.0), Vector3::new(0.3, -1.2, 2.0));
        let dst: Vec<_> = src.iter().map(|p| t * p).collect();
        let got = kabsch(&src, &dst).unwrap();
        for p in &src {
            assert!((got * p - t * p).norm() < 1e-9);
        }
    }

    #[test]
    fn median_ignores_a_far_ghost() {
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 1.0),
            Point3::new(2.0, 2.0, 2.0),
            Point3::new(1e4, 1e4, 1e4),
        ];
        let m = median_point(&pts).unwrap();
        assert_eq!(m, Point3::new(1.5, 1.5, 1.5));
    }

    #[test]
    fn the_clouds_answer_as_a_plain_scan_does() {
        // A fixed pseudo-random body-sized cloud and queries in and around it, some far outside.
        let mut next = crate::registration::test_sequence(0x2545_f491_4f6c_dd1d);
        for case in 0..40 {
            let m = 3 + case % 37;
            let mut points: Vec<Point3<f64>> = (0..m)
                .map(|_| Point3::new(600.0 * next(), 400.0 * next(), 900.0 + 1800.0 * next()))
                .collect();
            // Now and then a point with a NaN coordinate, or a ghost far from every query.
            if case % 5 == 4 {
                points[m / 2].y = f64::NAN;
            }
            if case % 7 == 6 {
                points[0] = Point3::new(4e5, -3e5, 2e5);
            }
            let cap = COARSE_CAP;
            let cap2 = cap * cap;
            let centre = median_point(&points).unwrap();
            // Half anywhere, half within a few centimetres of a point (where the cap does not decide).
            let queries: Vec<Point3<f64>> = (0..200)
                .map(|k| {
                    if k % 2 == 0 {
                        Point3::new(900.0 * next(), 700.0 * next(), 900.0 + 2600.0 * next())
                    } else {
                        let near = points[((next() + 0.5) * m as f64) as usize % m];
                        near + Vector3::new(next(), next(), next()) * 200.0
                    }
                })
                .collect();
            // The grid of the queries' cells, as a model's is of its search's: every query in it.
            let offsets: Vec<Vector3<f64>> = queries.iter().map(|q| q - centre).collect();
            let (grid, cells) = CoarseGrid::of(&offsets);
            let coarse = CoarseCloud::new(&points, &centre, cap, &grid);
            let sorted = SortedCloud::new(points.iter().copied());
            let mut within = 0;
            for (k, q) in queries.iter().enumerate() {
                let q = *q;
                let d2: Vec<f64> = points.iter().map(|p| (p - q).norm_squared()).collect();
                let (mut at, mut least) = (usize::MAX, f64::INFINITY);
                for (j, &d) in d2.iter().enumerate() {
                    if d < least {
                        (at, least) = (j, d);
                    }
                }
                // Every point, and every third one left out.
                let keep: Vec<bool> = (0..m).map(|j| j % 3 != 1).collect();
                let kept_least = d2
                    .iter()
                    .zip(&keep)
                    .filter(|e| *e.1)
                    .fold(f64::INFINITY, |a, e| if *e.0 < a { *e.0 } else { a });
                for cut in [25.0, 30.0, 60.0, 250.0, 1e4] {
                    let within = (least < cut * cut).then_some((at, least));
                    assert_eq!(sorted.nearest_within(&q, cut), within, "cut {cut}");
                    let all = vec![true; m];
                    let capped =
                        |keep: &[bool]| sorted.nearest_d2_capped(&q, cut, keep).min(cut * cut);
                    assert_eq!(capped(&all), least.min(cut * cut), "cut {cut}");
                    assert_eq!(capped(&keep), kept_least.min(cut * cut), "cut {cut}");
                    // The run within `cut` on the axis: each point's squared distance as `norm_squared` has it,
                    // every point within `cut` among them.
                    let mut run = Vec::new();
                    sorted.each_within(&q, cut, |j, e| run.push((j, e)));
                    for &(j, e) in &run {
                        assert_eq!(e.to_bits(), d2[j].to_bits(), "cut {cut}");
                    }
                    for (j, &e) in d2.iter().enumerate() {
                        if e < cut * cut {
                            assert!(run.iter().any(|x| x.0 == j), "cut {cut}");
                        }
                    }
                }
                // The coarse search's query: an offset from the centre, in its cell of the grid.
                let (offset, cell) = (offsets[k], cells[k]);
                let at = centre + offset;
                let (qx, qy, qz) = (at.x as f32, at.y as f32, at.z as f32);
                let scan = points
                    .iter()
                    .map(|p| {
                        let (dx, dy, dz) = (p.x as f32 - qx, p.y as f32 - qy, p.z as f32 - qz);
                        dx * dx + dy * dy + dz * dz
                    })
                    .fold(f32::INFINITY, |a, b| if b < a { b } else { a });
                assert_eq!(
                    coarse.view().nearest2_capped(&centre, &offset, cell),
                    f64::from(scan).min(cap2)
                );
                within += usize::from(f64::from(scan) < cap2);
            }
            // The queries near the points are mostly within the cap: the cells decide those.
            assert!(
                within >= 60,
                "case {case}: only {within} queries within the cap"
            );
        }
    }

    #[test]
    fn the_spacing_lists_the_triples_the_scan_finds() {
        let template = crate::template::Template::paper14();
        let model = BodyModel::new(&template);
        assert!((0..model.segments.len()).any(|s| anchor_sides(&model, s).is_some()));
        let mut next = crate::registration::test_sequence(0x9e37_79b9_7f4a_7c15);
        let mut found = 0;
        for case in 0..30 {
            let m = 3 + case * 3;
            // Clustered points (sides of a few centimetres to half a metre occur often), one with a NaN now
            // and then, which fits every side.
            let mut points: Vec<Point3<f64>> = (0..m)
                .map(|_| Point3::new(400.0 * next(), 300.0 * next(), 900.0 * next()))
                .collect();
            if case % 5 == 4 {
                points[m / 2].y = f64::NAN;
            }
            let sp = Spacing::new(&model, &points);
            let d = pairwise_distances(&points);
            for s in 0..model.segments.len() {
                let want = anchor_sides(&model, s)
                    .map_or_else(Vec::new, |(_, sides)| scan_triples(&d, m, sides));
                assert_eq!(sp.triples[s], want, "case {case}, segment {s}");
                found += want.len();
            }
        }
        assert!(found > 1000, "{found} triples");
    }

    #[test]
    fn the_nearest_of_two_equal_points_is_the_first_given() {
        // The same point at inputs 1 and 3, and sorting must not change which is answered.
        let a = Point3::new(10.0, 20.0, 30.0);
        let points = [
            Point3::new(500.0, 0.0, 0.0),
            a,
            Point3::new(-400.0, 5.0, 9.0),
            a,
        ];
        let sorted = SortedCloud::new(points);
        let q = Point3::new(12.0, 21.0, 29.0);
        assert_eq!(sorted.nearest_within(&q, 50.0), Some((1, 6.0)));
        assert_eq!(sorted.nearest_within(&q, 2.0), None);
    }

    #[test]
    fn grid_covers_so3_within_25_degrees() {
        let grid = rotation_grid(&Unit::new_normalize(Vector3::z()));
        // Deterministic sample of rotations.
        for k in 0..200 {
            let a = k as f64 * 0.731;
            let r = Rotation3::from_euler_angles(a.sin() * 3.0, (a * 1.7).cos() * 1.5, a * 2.3);
            let best = grid
                .iter()
                .map(|g| g.angle_to(&r))
                .fold(f64::INFINITY, f64::min);
            assert!(
                best.to_degrees() < 25.0,
                "rotation {k} is {:.1}° from the grid",
                best.to_degrees()
            );
        }
    }
}
