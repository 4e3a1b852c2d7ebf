//! Names the trial hardly shows: a template marker that only a few short fragments were given over the whole trial
//! is most likely not on the subject at all, and those fragments ghosts that happened to sit where it would be.
//!
//! A template from a static trial often has markers that come off before the motion trials (medial knee and ankle
//! markers, calibration wands, virtual points). Nothing holds their names in the motion trial, so a ghost that
//! falls near one of those places fits it well and is given the name: under the soma protocol, the static
//! template of HC002D named ghosts LKAX and PEL0 for a few frames in walks where those markers are absent. A
//! marker that is on the subject is seen for long stretches somewhere in the trial; a name given only to short
//! fragments adding up to a sliver of the trial is withdrawn, and its fragments left unnamed.

use crate::tracking::Observations;

/// When a name counts as sporadic ([`withdraw`]). The defaults, chosen from 15–25 frames and 5–15 %: on the
/// self-calibrated evaluation and on S09 none of them withdraws any name; on the static-calibrated walk and turn
/// (soma + yaw, seeds 1–5) the F1 is 98.7 % at 15 frames and 5 %, 99.4 % at these, 99.5 % at 25 frames and 15 %,
/// the loosest, which was not taken for that.
#[derive(Debug, Clone, PartialEq)]
pub struct SporadicOptions {
    /// A name held by a fragment this long (frames) is kept, whatever else.
    pub longest_frames: usize,
    /// A name whose fragments hold it, all together, for at most this share of the trial's frames is withdrawn
    /// (when none of them is long). A share, not a count of frames: in a trial of a few frames every name is held
    /// only briefly.
    pub share: f64,
}

impl Default for SporadicOptions {
    fn default() -> Self {
        SporadicOptions {
            longest_frames: 20,
            share: 0.1,
        }
    }
}

/// Withdraws every sporadic name from the fragments holding it (`names` indexed by fragment id), except from the
/// fragments `keep` flags (a name the input itself gave a fragment: a marker the lab labelled by hand in a few
/// frames is on the subject, however rarely it is seen), and returns the sporadic names (template marker
/// indices).
pub fn withdraw(
    obs: &Observations,
    names: &mut [Option<u32>],
    keep: &[bool],
    markers: usize,
    opts: &SporadicOptions,
) -> Vec<u32> {
    let mut length = vec![0usize; names.len()];
    for &g in &obs.fragment {
        if let Some(l) = length.get_mut(g as usize) {
            *l += 1;
        }
    }
    let (mut total, mut longest) = (vec![0usize; markers], vec![0usize; markers]);
    for (g, name) in names.iter().enumerate() {
        if let Some(i) = name.map(|i| i as usize).filter(|&i| i < markers) {
            total[i] += length[g];
            longest[i] = longest[i].max(length[g]);
        }
    }
    let cap = opts.share * obs.frames as f64;
    let sporadic: Vec<u32> = (0..markers)
        .filter(|&i| total[i] > 0 && total[i] as f64 <= cap && longest[i] < opts.longest_frames)
        .map(|i| i as u32)
        .collect();
    for (g, name) in names.iter_mut().enumerate() {
        if name.is_some_and(|i| sporadic.contains(&i)) && !keep.get(g).copied().unwrap_or(false) {
            *name = None;
        }
    }
    sporadic
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::NO_FRAGMENT;
    use nalgebra::Point3;

    /// `frames` frames; fragment g covers frames `spans[g]`, one observation a frame.
    fn observations(frames: usize, spans: &[std::ops::Range<usize>]) -> Observations {
        let (mut start, mut fragment) = (vec![0], Vec::new());
        for f in 0..frames {
            for (g, span) in spans.iter().enumerate() {
                if span.contains(&f) {
                    fragment.push(g as u32);
                }
            }
            // An observation of no fragment in every frame: it counts for nothing.
            fragment.push(NO_FRAGMENT);
            start.push(fragment.len());
        }
        Observations {
            frames,
            start,
            points: vec![Point3::origin(); fragment.len()],
            fragment,
        }
    }

    #[test]
    fn a_name_held_only_by_a_few_short_fragments_is_withdrawn() {
        // 1000 frames: marker 0 is seen throughout; marker 1 only in two ghost-like bursts of 6 and 3 frames;
        // marker 2 once for 25 frames (a marker seen long enough to be real); marker 3 in 30 bursts of 5.
        let mut spans = vec![0..1000, 100..106, 500..503, 700..725];
        let mut names = vec![Some(0), Some(1), Some(1), Some(2)];
        for b in 0..30 {
            spans.push(b * 30..b * 30 + 5);
            names.push(Some(3));
        }
        let obs = observations(1000, &spans);
        let withdrawn = withdraw(&obs, &mut names, &[], 4, &SporadicOptions::default());
        assert_eq!(withdrawn, vec![1]);
        assert_eq!(&names[..4], &[Some(0), None, None, Some(2)]);
        // A fragment flagged to keep its name keeps it, though the name is withdrawn from the others.
        let mut names = vec![Some(0), Some(1), Some(1), Some(2)];
        names.extend(std::iter::repeat_n(Some(3), 30));
        let keep = [false, false, true];
        assert_eq!(
            withdraw(&obs, &mut names, &keep, 4, &SporadicOptions::default()),
            vec![1]
        );
        assert_eq!(&names[..4], &[Some(0), None, Some(1), Some(2)]);
        // 150 frames of marker 3 are 15 % of the trial: it is kept, though every fragment is short.
        assert!(names[4..].iter().all(|&n| n == Some(3)));
    }

    #[test]
    fn a_short_trial_keeps_its_names() {
        // Five frames, every marker seen in all of them: short fragments, but the whole trial.
        let obs = observations(5, &[0..5, 0..5, 0..5]);
        let mut names = vec![Some(0), Some(1), Some(2)];
        assert!(withdraw(&obs, &mut names, &[], 3, &SporadicOptions::default()).is_empty());
        assert_eq!(names, vec![Some(0), Some(1), Some(2)]);
    }
}
