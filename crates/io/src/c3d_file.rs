//! C3D files to and from trials: which points are markers, units, missing and interpolated points, and a
//! write-back that leaves everything else as it was.

use std::collections::{HashMap, HashSet};

use c3d::{C3d, Point, Residual, WriteOptions};
use trial::{Origin, Point3, Trial, Vector3};

use crate::SaveOptions;
use crate::error::{Inner, IoError};

/// POINT parameters that list the labels of model outputs rather than markers. Vicon writes ANGLES, FORCES,
/// MOMENTS, POWERS, SCALARS and MODELED_MARKERS (and names them again in POINT:TYPE_GROUPS); REACTIONS comes
/// from other modelling software.
const MODEL_OUTPUT_LISTS: [&str; 7] = [
    "ANGLES",
    "FORCES",
    "MOMENTS",
    "POWERS",
    "SCALARS",
    "REACTIONS",
    "MODELED_MARKERS",
];

/// A loaded C3D file and how its points map to the trial.
#[derive(Debug, Clone)]
pub(crate) struct C3dSource {
    pub c3d: C3d,
    /// Point indices of the markers, in file order; trial column `j` is point `markers[j]`.
    markers: Vec<usize>,
    /// Millimetres per POINT:UNITS.
    mm_per_unit: f64,
    /// No valid point of the file has a non-zero residual word, so residual 0 is read as measured (see
    /// [`zero_residual_is_measured`]).
    zero_is_measured: bool,
}

/// One analog channel, for `info`.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogChannel {
    pub label: String,
    pub description: String,
    pub units: String,
    pub rate_hz: f64,
}

/// One event, for `info`.
#[derive(Debug, Clone, PartialEq)]
pub struct EventInfo {
    pub label: String,
    /// `Left`, `Right`, `General`… (empty for header events).
    pub context: String,
    /// Seconds from the start of the trial.
    pub time_s: f64,
}

/// Labels of the points the file declares as model outputs.
fn model_output_names(c: &C3d) -> HashSet<String> {
    let params = c.parameters();
    let mut lists: Vec<String> = MODEL_OUTPUT_LISTS.iter().map(|s| s.to_string()).collect();
    // POINT:TYPE_GROUPS pairs a list parameter with its type name (ANGLES, ANGLE, …); a name that is itself a
    // POINT parameter is a list.
    for name in params.strings_continued("POINT", "TYPE_GROUPS") {
        let name = name.trim().to_string();
        let own = ["LABELS", "DESCRIPTIONS", "UNITS"]
            .iter()
            .any(|o| name.eq_ignore_ascii_case(o));
        if !own
            && !name.is_empty()
            && params.get("POINT", &name).is_some()
            && !lists.contains(&name)
        {
            lists.push(name);
        }
    }
    let mut names: HashSet<String> = lists
        .iter()
        .flat_map(|l| params.strings_continued("POINT", l))
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    names.extend(plug_in_gait_bones(&c.points().labels));
    let factor = trc::mm_per_unit(&c.points().units).unwrap_or(1.0);
    names.extend(segment_axes(c.points(), factor));
    names.extend(copies(c.points(), factor));
    names.extend(
        c.points()
            .labels
            .iter()
            .map(|l| l.trim())
            .filter(|l| is_named_model_point(l))
            .map(str::to_string),
    );
    names
}

/// Names that biomechanical models give their computed points and that no marker set uses for a marker: joint
/// centres (`LHJC`, `RKJC`, `LAJC`: Plug-in Gait, Visual3D and OpenSim conventions) and the centre of mass.
fn is_named_model_point(label: &str) -> bool {
    let joint_centre =
        label.len() <= 6 && label.ends_with("JC") && label.bytes().all(|b| b.is_ascii_uppercase());
    joint_centre || label.starts_with("CentreOfMass") || label.starts_with("CenterOfMass")
}

/// The rounding (millimetres) [`segment_axes`] allows a model's computed axes.
const ROUNDING_MM: f64 = 0.5;

/// A model writes a segment's coordinate system as four points: an origin and three axis points at one fixed
/// distance from it, mutually perpendicular (Plug-in Gait's `LFEO LFEA LFEL LFEP`, foot models' `LFOF0..LFOF3`).
/// No four markers stand exactly so, so four consecutive trajectories that do in every frame where all four are
/// present are a segment's axes, whatever their names.
fn segment_axes(points: &c3d::Points, mm_per_unit: f64) -> Vec<String> {
    // Measured markers miss these by millimetres and degrees; computed axes hit them to float precision, or to
    // the step their values were once rounded to: sample 11's 2198928.c3d stores them as integers in steps of
    // 0.104 mm, and its trunk axes of 150 mm differ in length by up to 0.24 mm, with dot products up to 26 mm²
    // (0.1 % of 150², where float files stay under 0.01 %). The same values stay so rounded when the file is
    // saved as floats, so the allowance is in millimetres, whatever the storage: lengths equal within 0.5 mm
    // (plus 0.1 %), and the axes perpendicular within what 0.5 mm of each end allows.
    const REL_TOL: f64 = 1e-3;
    let rounding = ROUNDING_MM / mm_per_unit.max(f64::MIN_POSITIVE);
    let as_f64 = |p: &Point| {
        p.xyz()
            .map(|[x, y, z]| Vector3::new(f64::from(x), f64::from(y), f64::from(z)))
    };
    let n = points.count();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 4 <= n {
        let mut seen = 0usize;
        let axes = (0..points.frames()).all(|f| {
            let frame = points.frame(f);
            let q: Option<Vec<Vector3<f64>>> =
                (i..i + 4).map(|k| frame.get(k).and_then(as_f64)).collect();
            let Some(q) = q else { return true };
            let v = [q[1] - q[0], q[2] - q[0], q[3] - q[0]];
            let d = [v[0].norm(), v[1].norm(), v[2].norm()];
            if d[0] <= 0.0 {
                return false;
            }
            seen += 1;
            let equal = d
                .iter()
                .all(|x| (x - d[0]).abs() <= REL_TOL * d[0] + rounding);
            let perpendicular = [(0, 1), (0, 2), (1, 2)].iter().all(|&(a, b)| {
                v[a].dot(&v[b]).abs() <= REL_TOL * d[a] * d[b] + rounding * (d[a] + d[b])
            });
            equal && perpendicular
        });
        if axes && seen > 0 {
            out.extend(
                (i..i + 4).filter_map(|k| points.labels.get(k).map(|l| l.trim().to_string())),
            );
            i += 4;
        } else {
            i += 1;
        }
    }
    out
}

/// Two markers cannot stay on top of each other (a marker is 3–25 mm across, and camera systems merge points that
/// close), so a trajectory that is within `MAX_MM` of another in every frame both are present, and within
/// `MEDIAN_MM` in half of them, over nearly all of its own frames, is a computed copy of it (a virtual marker a
/// model places on a real one, as the McGill foot model's `LD1M0` on `LD1M` or `LHE1` on `LHEE`), not a second
/// marker. Of each such pair the trajectory with fewer frames (or, equal, the later one) is the copy.
fn copies(points: &c3d::Points, mm_per_unit: f64) -> Vec<String> {
    const MAX_MM: f64 = 5.0;
    const MEDIAN_MM: f64 = 1.5;
    let n = points.count();
    let frames = points.frames();
    let xyz = |f: usize, k: usize| -> Option<Vector3<f64>> {
        points
            .frame(f)
            .get(k)
            .filter(|p| p.is_valid())
            .and_then(Point::xyz)
            .filter(|&[x, y, z]| !(x == 0.0 && y == 0.0 && z == 0.0))
            .map(|[x, y, z]| Vector3::new(f64::from(x), f64::from(y), f64::from(z)) * mm_per_unit)
            .filter(|v| v.iter().all(|c| c.is_finite()))
    };
    let present: Vec<usize> = (0..n)
        .map(|k| (0..frames).filter(|&f| xyz(f, k).is_some()).count())
        .collect();
    let mut out = Vec::new();
    let mut copy = vec![false; n];
    for a in 0..n {
        for b in a + 1..n {
            if copy[a] || copy[b] || present[a] == 0 || present[b] == 0 {
                continue;
            }
            let (mut shared, mut near) = (0usize, 0usize);
            let close = (0..frames).all(|f| match (xyz(f, a), xyz(f, b)) {
                (Some(p), Some(q)) => {
                    let d = (p - q).norm();
                    shared += 1;
                    near += usize::from(d <= MEDIAN_MM);
                    d <= MAX_MM
                }
                _ => true,
            });
            let dup = if present[b] > present[a] { a } else { b };
            if close && shared >= 2 && 2 * near >= shared && 10 * shared >= 9 * present[dup] {
                copy[dup] = true;
                if let Some(l) = points.labels.get(dup) {
                    out.push(l.trim().to_string());
                }
            }
        }
    }
    out
}

/// Vicon Plug-in Gait writes each model segment as four virtual points, origin, anterior, lateral and
/// proximal (`PELO PELA PELL PELP`, `LFEO LFEA LFEL LFEP`, …), and lists them in no POINT parameter. Four
/// consecutive labels with one prefix, the origin first and then the suffixes A, L and P in any order, are such
/// a segment, not markers: Vicon's own sample `gait-pig.c3d` (sample 03) writes them O, P, A, L.
fn plug_in_gait_bones(labels: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for w in labels.windows(4) {
        let prefix = w[0].trim().strip_suffix('O').unwrap_or("");
        let mut suffixes: Vec<&str> = w[1..]
            .iter()
            .filter_map(|l| l.trim().strip_prefix(prefix))
            .collect();
        suffixes.sort_unstable();
        let is_bone = !prefix.is_empty() && suffixes == ["A", "L", "P"];
        if is_bone {
            out.extend(w.iter().map(|l| l.trim().to_string()));
        }
    }
    out
}

/// True when nothing in the file claims to be measured: no valid point has a non-zero residual word.
///
/// The C3D User Guide reads residual 0 with camera mask 0 as "interpolated or otherwise not measured", but many
/// writers store 0 for every point, measured or not: Vicon Nexus float files (the McGill HC002D trials, BTKData's
/// Plug-in Gait files, OpenSim's walking5, pyomeca's markers_analogs), the OptiTrack tennis trials, Motion
/// Analysis, ART and others in ../shared/data (every valid point of each of these has word 0). Taken literally
/// they would load as entirely filled, and a file's really filled points (after `swarmlabel fill`) could not be
/// told from its measured ones. A file in which no point carries a residual says nothing about interpolation,
/// so its points are measured; a file in which some do keeps the User Guide's meaning.
fn zero_residual_is_measured(c: &C3d) -> bool {
    let p = c.points();
    !(0..p.frames()).any(|f| {
        p.frame(f)
            .iter()
            .any(|q| q.is_valid() && !q.is_interpolated())
    })
}

/// What the trial holds for a stored point: `None` for invalid ones and for exact zeros (the old convention
/// for a missing point), else the point in millimetres and whether it was interpolated (residual 0 counts as
/// interpolated unless `zero_is_measured`).
fn reading(p: &Point, factor: f64, zero_is_measured: bool) -> Option<(Point3<f64>, Origin)> {
    let [x, y, z] = p.xyz()?;
    if (x == 0.0 && y == 0.0 && z == 0.0) || !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return None;
    }
    let origin = if p.is_interpolated() && !zero_is_measured {
        Origin::Filled
    } else {
        Origin::Measured
    };
    Some((
        Point3::new(
            f64::from(x) * factor,
            f64::from(y) * factor,
            f64::from(z) * factor,
        ),
        origin,
    ))
}

pub(crate) fn load(bytes: &[u8]) -> Result<(Trial, C3dSource, Vec<String>), Inner> {
    // The C3D reader must not panic on any input; should it still (fuzz/REGRESSIONS.md lists what fuzzing
    // found), the user gets an error naming the file rather than a crash.
    let c =
        std::panic::catch_unwind(|| C3d::from_bytes(bytes)).map_err(|_| Inner::ReaderPanic)??;
    let mut warnings: Vec<String> = c.warnings().iter().map(ToString::to_string).collect();
    let pts = c.points();
    let factor = match trc::mm_per_unit(&pts.units) {
        Some(f) => f,
        None => {
            warnings.push(format!(
                "POINT:UNITS {:?} unknown; coordinates taken as millimetres",
                pts.units
            ));
            1.0
        }
    };
    let outputs = model_output_names(&c);
    let markers: Vec<usize> = (0..pts.count())
        .filter(|&i| !outputs.contains(pts.labels.get(i).map_or("", |l| l.trim())))
        .collect();
    let labels: Vec<String> = markers
        .iter()
        .map(|&i| match pts.labels.get(i).map(|l| l.trim()) {
            Some(l) if !l.is_empty() => l.to_string(),
            _ => format!("*{i}"),
        })
        .collect();
    let rate = f64::from(pts.rate);
    let mut trial = Trial::new(labels, pts.frames(), rate);
    trial.first_frame = pts.first_frame;
    let zero_is_measured = zero_residual_is_measured(&c);
    let mut zeros = 0usize;
    for f in 0..pts.frames() {
        let frame = pts.frame(f);
        for (j, &i) in markers.iter().enumerate() {
            let Some(p) = frame.get(i) else { continue };
            match reading(p, factor, zero_is_measured) {
                Some((xyz, origin)) => trial.set_with_origin(f, j, Some(xyz), origin),
                None if p.is_valid() => zeros += 1,
                None => {}
            }
        }
    }
    if zeros > 0 {
        warnings.push(format!(
            "{zeros} marker points flagged valid but at exactly 0,0,0 (or not finite) read as missing"
        ));
    }
    Ok((
        trial,
        C3dSource {
            c3d: c,
            markers,
            mm_per_unit: factor,
            zero_is_measured,
        },
        warnings,
    ))
}

/// The stored point for a new value in file units.
fn new_point(
    p: Point3<f64>,
    origin: Origin,
    factor: f64,
    residual: Option<Residual>,
    scale: f32,
    zero_reads_measured: bool,
) -> Point {
    let r = match origin {
        // C3D User Guide: residual 0 with camera mask 0 marks an interpolated point.
        Origin::Filled => Residual::INTERPOLATED,
        // A measured point keeps the residual and camera mask the source gave it; a point we cannot trace
        // gets the smallest measured residual (never 0, which would read as interpolated), except in a file
        // that stays without residuals, where a first non-zero word would turn every other point into a
        // filled one.
        Origin::Measured => residual.unwrap_or_else(|| {
            if zero_reads_measured {
                Residual::INTERPOLATED
            } else {
                Residual::measured(0.0, scale, 0)
            }
        }),
    };
    Point::new(
        (p.x / factor) as f32,
        (p.y / factor) as f32,
        (p.z / factor) as f32,
        r,
    )
}

fn key(x: f32, y: f32, z: f32) -> [u32; 3] {
    [x.to_bits(), y.to_bits(), z.to_bits()]
}

impl C3dSource {
    /// The file with the trial's markers in place of the source's, everything else unchanged.
    pub fn save(&self, trial: &Trial, opts: &SaveOptions) -> Result<Vec<u8>, Inner> {
        let src = self.c3d.points();
        let factor = self.mm_per_unit;
        let frames = trial.frames();
        let others: Vec<usize> = (0..src.count())
            .filter(|i| !self.markers.contains(i))
            .collect();
        // Same number of marker columns: keep every point where it was (model outputs may sit between
        // markers). Otherwise the trial's markers come first, then the other points in file order.
        let positional = trial.markers() == self.markers.len();
        let total = trial.markers() + others.len();
        let mut slots: Vec<Slot> = Vec::with_capacity(total);
        if positional {
            let mut j = 0;
            for i in 0..src.count() {
                if self.markers.contains(&i) {
                    slots.push(Slot::Trial(j));
                    j += 1;
                } else {
                    slots.push(Slot::Source(i));
                }
            }
        } else {
            slots.extend((0..trial.markers()).map(Slot::Trial));
            slots.extend(others.iter().map(|&i| Slot::Source(i)));
        }
        let descriptions_by_label: HashMap<&str, &str> = self
            .markers
            .iter()
            .filter_map(|&i| {
                Some((
                    src.labels.get(i)?.trim(),
                    src.descriptions.get(i).map_or("", String::as_str),
                ))
            })
            .collect();
        let mut labels = Vec::with_capacity(total);
        let mut descriptions = Vec::with_capacity(total);
        for s in &slots {
            match *s {
                Slot::Trial(j) => {
                    let l = &trial.labels[j];
                    labels.push(l.clone());
                    descriptions.push(
                        descriptions_by_label
                            .get(l.as_str())
                            .copied()
                            .unwrap_or("")
                            .to_string(),
                    );
                }
                Slot::Source(i) => {
                    labels.push(src.labels.get(i).cloned().unwrap_or_default());
                    descriptions.push(src.descriptions.get(i).cloned().unwrap_or_default());
                }
            }
        }
        // A source without residuals that now gets filled points must tell them apart: its measured points
        // then get the smallest measured residual (same coordinates), and the written file has the User
        // Guide's meaning. Without filled points (labelling only) every untouched point stays bit for bit.
        let has_filled = (0..frames).any(|f| {
            (0..trial.markers())
                .any(|j| trial.get(f, j).is_some() && trial.origin(f, j) == Origin::Filled)
        });
        let mark_measured = self.zero_is_measured && has_filled;
        let zero_reads_measured = self.zero_is_measured && !has_filled;
        let mut data = Vec::with_capacity(frames * total);
        for f in 0..frames {
            let old = src.frame(f);
            let mut by_position: Option<HashMap<[u32; 3], Residual>> = None;
            for s in &slots {
                let point = match *s {
                    Slot::Source(i) => old.get(i).copied().unwrap_or(Point::MISSING),
                    Slot::Trial(j) => {
                        let want = trial.get(f, j).map(|p| (p, trial.origin(f, j)));
                        let candidate = self.markers.get(j).and_then(|&i| old.get(i));
                        match (candidate, want) {
                            // Untouched: the stored point, bit for bit (residual word, camera mask, and the
                            // exact bytes of a missing point).
                            (Some(c), w) if reading(c, factor, self.zero_is_measured) == w => {
                                if mark_measured && c.is_interpolated() {
                                    Point::new(c.x, c.y, c.z, Residual::measured(0.0, src.scale, 0))
                                } else {
                                    *c
                                }
                            }
                            (_, None) => Point::MISSING,
                            (_, Some((p, origin))) => {
                                let (x, y, z) = (
                                    (p.x / factor) as f32,
                                    (p.y / factor) as f32,
                                    (p.z / factor) as f32,
                                );
                                let map = by_position.get_or_insert_with(|| {
                                    self.markers
                                        .iter()
                                        .filter_map(|&i| old.get(i))
                                        .filter(|q| {
                                            q.is_valid()
                                                && (zero_reads_measured || !q.is_interpolated())
                                        })
                                        .map(|q| (key(q.x, q.y, q.z), q.residual))
                                        .collect()
                                });
                                new_point(
                                    p,
                                    origin,
                                    factor,
                                    map.get(&key(x, y, z)).copied(),
                                    src.scale,
                                    zero_reads_measured,
                                )
                            }
                        }
                    }
                };
                data.push(point);
            }
        }
        let mut c = self.c3d.clone();
        c.set_points(labels, descriptions, frames, data)
            .map_err(|e| Inner::Trial(e.to_string()))?;
        let wo = if opts.c3d_like_input {
            WriteOptions::like_input(&self.c3d)
        } else {
            WriteOptions::default()
        };
        Ok(c.to_bytes(&wo)?)
    }

    pub fn system(&self) -> Option<String> {
        let p = self.c3d.parameters();
        let s = |name: &str| {
            p.strings("MANUFACTURER", name)
                .and_then(|v| v.first().cloned())
                .unwrap_or_default()
        };
        let version = match s("VERSION_LABEL") {
            v if !v.trim().is_empty() => v,
            _ => match p.get("MANUFACTURER", "VERSION").and_then(|v| v.as_i64s()) {
                Some(v) if !v.is_empty() => v
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("."),
                _ => s("VERSION"),
            },
        };
        let parts: Vec<String> = [s("COMPANY"), s("SOFTWARE"), version]
            .into_iter()
            .map(|x| x.trim().to_string())
            .filter(|x| !x.is_empty())
            .collect();
        (!parts.is_empty()).then(|| parts.join(" "))
    }

    pub fn processor_summary(&self) -> String {
        let pts = self.c3d.points();
        let storage = if pts.is_float() {
            "float".to_string()
        } else {
            format!("integer (scale {})", pts.scale)
        };
        format!("{}, {storage}", self.c3d.processor())
    }

    pub fn analog_channels(&self) -> Vec<AnalogChannel> {
        let a = self.c3d.analog();
        (0..a.channels())
            .map(|k| AnalogChannel {
                label: a.labels.get(k).cloned().unwrap_or_default(),
                description: a.descriptions.get(k).cloned().unwrap_or_default(),
                units: a.units.get(k).cloned().unwrap_or_default(),
                rate_hz: f64::from(a.rate),
            })
            .collect()
    }

    pub fn events(&self) -> Vec<EventInfo> {
        let group: Vec<EventInfo> = self
            .c3d
            .events()
            .into_iter()
            .map(|e| EventInfo {
                label: e.label,
                context: e.context,
                time_s: e.time,
            })
            .collect();
        if !group.is_empty() {
            return group;
        }
        self.c3d
            .header_events()
            .iter()
            .map(|e| EventInfo {
                label: e.label.clone(),
                context: String::new(),
                time_s: f64::from(e.time),
            })
            .collect()
    }

    pub fn model_output_labels(&self) -> Vec<String> {
        let pts = self.c3d.points();
        (0..pts.count())
            .filter(|i| !self.markers.contains(i))
            .map(|i| pts.labels.get(i).cloned().unwrap_or_default())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plug_in_gait_segments_are_found_by_their_four_points() {
        let labels: Vec<String> = [
            "LASI", "PELO", "PELA", "PELL", "PELP", "LFEO", "LFEA", "LFEL", "RASI", "O", "A",
        ]
        .map(String::from)
        .to_vec();
        assert_eq!(
            plug_in_gait_bones(&labels),
            ["PELO", "PELA", "PELL", "PELP"]
        );
    }

    #[test]
    fn plug_in_gait_segments_are_found_in_vicons_own_order_and_with_a_subject_prefix() {
        // Vicon's sample gait-pig.c3d: origin, proximal, anterior, lateral, after a subject's prefix.
        let labels: Vec<String> = [
            "A22:SACR", "A22:PELO", "A22:PELP", "A22:PELA", "A22:PELL", "A22:LFEO", "A22:LFEP",
            "A22:LFEA", "A22:LKNE",
        ]
        .map(String::from)
        .to_vec();
        assert_eq!(
            plug_in_gait_bones(&labels),
            ["A22:PELO", "A22:PELP", "A22:PELA", "A22:PELL"]
        );
    }
}

#[derive(Debug, Clone, Copy)]
enum Slot {
    /// Column of the trial.
    Trial(usize),
    /// A non-marker point of the source, copied.
    Source(usize),
}

/// A new C3D file (Intel float, millimetres) for a trial without a source.
pub(crate) fn new_file(trial: &Trial, path: &std::path::Path) -> Result<Vec<u8>, IoError> {
    let mut c = C3d::new(trial.rate_hz as f32);
    c.points_mut().first_frame = trial.first_frame.max(1);
    let scale = c.points().scale;
    let mut data = Vec::with_capacity(trial.frames() * trial.markers());
    for f in 0..trial.frames() {
        for (j, p) in trial.frame(f).iter().enumerate() {
            data.push(match p {
                Some(p) => new_point(*p, trial.origin(f, j), 1.0, None, scale, false),
                None => Point::MISSING,
            });
        }
    }
    let path = path.to_path_buf();
    c.set_points(trial.labels.clone(), Vec::new(), trial.frames(), data)
        .map_err(|e| IoError::Trial {
            path: path.clone(),
            reason: e.to_string(),
        })?;
    c.to_bytes(&WriteOptions::default())
        .map_err(|source| IoError::C3dWrite {
            path,
            cause: source,
        })
}
