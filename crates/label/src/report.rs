//! The quality report of the robust labeller: `--report report.json` and a short summary for stderr.
//!
//! Low quality is reported, never an error. Frame numbers are 0-based indices into the trial (add the file's
//! first frame number to get the number a vendor tool shows). The viewer reads `suspected_swaps` and `reboots`.

use serde::{Deserialize, Serialize};
use trial::Trial;

use crate::auto::{InputKind, Labelling, RefitOutcome};
use crate::boot::BodyModel;

/// A stretch of frames where two markers are believed to have traded places.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Swap {
    pub start_frame: usize,
    pub end_frame: usize,
    pub markers: Vec<String>,
}

/// An existing name the labeller changed (a partly labelled input).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Relabel {
    /// The input trajectory's name.
    pub trajectory: String,
    /// Frames of it that now carry another name, or none.
    pub frames: usize,
    /// The first other name given, `None` when they were left unlabelled.
    pub now: Option<String>,
}

/// Per marker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MarkerQuality {
    pub name: String,
    /// Share of frames where the marker is labelled.
    pub labelled_fraction: f64,
    /// Gaps between labelled frames (runs of missing frames with the marker present before and after).
    pub gaps: usize,
    pub longest_gap_frames: usize,
}

/// A pair of markers of one segment whose distance left the template's tolerance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentViolation {
    pub markers: Vec<String>,
    pub expected_mm: f64,
    pub tolerance_mm: f64,
    pub frames: usize,
    pub first_frame: usize,
    pub last_frame: usize,
    pub worst_mm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub method: String,
    pub frames: usize,
    /// Template markers.
    pub markers: usize,
    /// `tracklets` or `points`: how the input's trajectories were read.
    pub input: String,
    /// Fragments the input was cut into (0 for points).
    pub fragments: usize,
    /// Share of (frame, marker) cells labelled.
    pub labelled_fraction: f64,
    /// Input points left unlabelled (ghosts, markers not in the template).
    pub unlabelled_points: usize,
    pub boot_frame: Option<usize>,
    pub boot_attempts: usize,
    pub boots_accepted: usize,
    /// Frames where tracking re-booted (0-based).
    pub reboots: Vec<usize>,
    /// With a standing template: whether the labelling with the template refitted from the trial was kept
    /// ([`crate::refit`]); absent when the trial was labelled once.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refit: Option<RefitOutcome>,
    /// Markers named on some fragments by the distances the trial shows rigid alone, where the template (a
    /// standing one) holds them in another pose ([`crate::pose_free`]); absent when there are none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub named_by_distances: Vec<String>,
    pub suspected_swaps: Vec<Swap>,
    pub relabelled: Vec<Relabel>,
    pub segment_violations: Vec<SegmentViolation>,
    /// Template pairs checked as rigid that this trial shows are not (their distance swings far beyond the
    /// tolerance through the middle of its range, [`crate::loose_pairs`]): left out of `segment_violations` and
    /// the confidence.
    #[serde(default)]
    pub loose_pairs: Vec<Vec<String>>,
    pub per_marker: Vec<MarkerQuality>,
    pub mean_confidence: f64,
    /// Per frame: share of the markers one could expect there (`min(markers, points)`) that are labelled and agree
    /// with their segment's pair distances.
    pub confidence: Vec<f64>,
    /// Labelling time, seconds, and frames per second.
    pub seconds: f64,
    pub frames_per_second: f64,
}

/// Builds the report of a labelling; `out` is the output trial (template markers first). `made` is the model the
/// labelling was made with and `checked` the one its names were last checked against (`made` without the pairs
/// the trial showed loose, or `made` itself): the segment checks and the confidence are `checked`'s, and the pairs
/// it left out are [`Report::loose_pairs`].
pub fn build(made: &BodyModel, checked: &BodyModel, out: &Trial, labelling: &Labelling) -> Report {
    let model = checked;
    let (frames, n) = (out.frames(), model.len());
    let mut per_marker = Vec::with_capacity(n);
    let mut labelled_cells = 0usize;
    for i in 0..n {
        let present = out.trajectory(i).filter(Option::is_some).count();
        labelled_cells += present;
        let inner: Vec<usize> = out
            .gaps(i)
            .into_iter()
            .filter(|g| g.start > 0 && g.end < frames)
            .map(|g| g.len())
            .collect();
        per_marker.push(MarkerQuality {
            name: model.names[i].clone(),
            labelled_fraction: if frames > 0 {
                present as f64 / frames as f64
            } else {
                0.0
            },
            gaps: if present > 0 { inner.len() } else { 0 },
            longest_gap_frames: inner.iter().copied().max().unwrap_or(0),
        });
    }
    let mut unlabelled_points = 0;
    let mut confidence = Vec::with_capacity(frames);
    for f in 0..frames {
        let row = out.frame(f);
        let points = row.iter().filter(|p| p.is_some()).count();
        unlabelled_points += row[n.min(row.len())..]
            .iter()
            .filter(|p| p.is_some())
            .count();
        let pos = &row[..n.min(row.len())];
        let good = (0..pos.len())
            .filter(|&i| {
                pos[i].is_some_and(|p| {
                    let (checks, fails) = model.check_marker(i, &p, pos);
                    fails * 3 <= checks
                })
            })
            .count();
        let expect = n.min(points);
        confidence.push(if expect == 0 {
            1.0
        } else {
            good as f64 / expect as f64
        });
    }
    let mut segment_violations = Vec::new();
    for p in &model.pairs {
        let mut v: Option<SegmentViolation> = None;
        for f in 0..frames {
            if let (Some(a), Some(b)) = (out.get(f, p.a), out.get(f, p.b)) {
                let d = (a - b).norm();
                if (d - p.mean_mm).abs() > p.tol_mm {
                    let e = v.get_or_insert_with(|| SegmentViolation {
                        markers: vec![model.names[p.a].clone(), model.names[p.b].clone()],
                        expected_mm: p.mean_mm,
                        tolerance_mm: p.tol_mm,
                        frames: 0,
                        first_frame: f,
                        last_frame: f,
                        worst_mm: d,
                    });
                    e.frames += 1;
                    e.last_frame = f;
                    if (d - p.mean_mm).abs() > (e.worst_mm - p.mean_mm).abs() {
                        e.worst_mm = d;
                    }
                }
            }
        }
        segment_violations.extend(v);
    }
    segment_violations.sort_by_key(|v| std::cmp::Reverse(v.frames));
    let mean_confidence = if confidence.is_empty() {
        0.0
    } else {
        confidence.iter().sum::<f64>() / confidence.len() as f64
    };
    Report {
        method: "auto".into(),
        frames,
        markers: n,
        input: match labelling.input {
            InputKind::Points => "points".into(),
            _ => "tracklets".into(),
        },
        fragments: labelling.fragments,
        labelled_fraction: if frames * n > 0 {
            labelled_cells as f64 / (frames * n) as f64
        } else {
            0.0
        },
        unlabelled_points,
        boot_frame: labelling.tracked.boot_frame,
        boot_attempts: labelling.tracked.boot_attempts,
        boots_accepted: labelling.tracked.boots_accepted,
        reboots: labelling.tracked.reboots.clone(),
        refit: labelling.refit,
        named_by_distances: labelling
            .named_by_distances
            .iter()
            .map(|&i| made.names[i as usize].clone())
            .collect(),
        suspected_swaps: labelling.swaps.clone(),
        relabelled: labelling.relabelled.clone(),
        segment_violations,
        loose_pairs: loose_pairs(made, checked),
        per_marker,
        mean_confidence,
        confidence,
        seconds: labelling.seconds,
        frames_per_second: if labelling.seconds > 0.0 {
            frames as f64 / labelling.seconds
        } else {
            0.0
        },
    }
}

impl Report {
    /// A few lines for stderr: what was labelled, what looks wrong, where to look.
    pub fn summary(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "labelled {:.1}% of {} markers × {} frames ({} input, {} fragments) in {:.3} s ({:.0} frames/s); mean confidence {:.3}",
            100.0 * self.labelled_fraction,
            self.markers,
            self.frames,
            self.input,
            self.fragments,
            self.seconds,
            self.frames_per_second,
            self.mean_confidence
        );
        match self.boot_frame {
            Some(b) => {
                let _ = writeln!(
                    s,
                    "booted at frame {b} ({} of {} boots accepted); re-booted at {} frame(s){}",
                    self.boots_accepted,
                    self.boot_attempts,
                    self.reboots.len(),
                    list(&self.reboots)
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "no frame could be booted ({} tried): {}",
                    self.boot_attempts,
                    if self.labelled_fraction > 0.0 {
                        "the template does not fit this trial; the labels it had are kept as they were"
                    } else {
                        "nothing labelled"
                    }
                );
            }
        }
        if let Some(r) = &self.refit {
            let _ = writeln!(
                s,
                "standing template: {}",
                if r.kept {
                    "refitted from this trial's motion and labelled again (the second labelling fits its shape better)"
                } else {
                    "refitted from this trial's motion and labelled again, but the first labelling fits its shape better and is kept"
                }
            );
        }
        if !self.named_by_distances.is_empty() {
            let _ = writeln!(
                s,
                "named by their rigid distances alone, as the template holds them in another pose: {}",
                self.named_by_distances.join(", ")
            );
        }
        let _ = writeln!(s, "{} points left unlabelled", self.unlabelled_points);
        let weak: Vec<String> = self
            .per_marker
            .iter()
            .filter(|m| m.labelled_fraction < 0.9)
            .map(|m| format!("{} {:.0}%", m.name, 100.0 * m.labelled_fraction))
            .collect();
        if !weak.is_empty() {
            let _ = writeln!(
                s,
                "markers labelled in < 90% of frames: {}",
                weak.join(", ")
            );
        }
        if !self.suspected_swaps.is_empty() {
            let shown: Vec<String> = self
                .suspected_swaps
                .iter()
                .take(8)
                .map(|w| format!("{} {}–{}", w.markers.join("/"), w.start_frame, w.end_frame))
                .collect();
            let _ = writeln!(
                s,
                "{} suspected swap(s): {}",
                self.suspected_swaps.len(),
                shown.join(", ")
            );
        }
        if !self.relabelled.is_empty() {
            let _ = writeln!(
                s,
                "{} existing label(s) believed wrong and changed",
                self.relabelled.len()
            );
        }
        if !self.loose_pairs.is_empty() {
            let shown: Vec<String> = self
                .loose_pairs
                .iter()
                .take(5)
                .map(|p| p.join("–"))
                .collect();
            let _ = writeln!(
                s,
                "{} template pair(s) this trial shows are not rigid, not checked: {}{}",
                self.loose_pairs.len(),
                shown.join(", "),
                if self.loose_pairs.len() > 5 {
                    ", …"
                } else {
                    ""
                }
            );
        }
        let bad: Vec<&SegmentViolation> = self
            .segment_violations
            .iter()
            .filter(|v| v.frames > 0)
            .collect();
        if !bad.is_empty() {
            let shown: Vec<String> = bad
                .iter()
                .take(5)
                .map(|v| format!("{} ({} frames)", v.markers.join("–"), v.frames))
                .collect();
            let _ = writeln!(
                s,
                "{} segment pair(s) out of tolerance, worst: {}",
                bad.len(),
                shown.join(", ")
            );
        }
        s
    }
}

/// The rigid pairs of `made` that `checked` left out, by name (see [`Report::loose_pairs`]).
fn loose_pairs(made: &BodyModel, checked: &BodyModel) -> Vec<Vec<String>> {
    made.pairs
        .iter()
        .filter(|p| !checked.pairs.iter().any(|q| (q.a, q.b) == (p.a, p.b)))
        .map(|p| vec![made.names[p.a].clone(), made.names[p.b].clone()])
        .collect()
}

fn list(frames: &[usize]) -> String {
    if frames.is_empty() {
        return String::new();
    }
    let shown: Vec<String> = frames.iter().take(10).map(|f| f.to_string()).collect();
    format!(
        " ({}{})",
        shown.join(", "),
        if frames.len() > 10 { ", …" } else { "" }
    )
}
