//! The robust labeller: any unlabelled input (anonymous points, fragments, partly labelled) → one trajectory per
//! template marker.
//!
//! 1. The input's trajectories are cut into *fragments*: contiguous runs, split again at implausible jumps (a
//!    second difference far beyond what the trial's motion shows: a swap of two markers inside one trajectory).
//!    When trajectories carry no identity at all (every frame's points in a new order) fragments are built by
//!    linking points that leave no doubt ([`crate::linking`]).
//! 2. [`crate::tracking::track`] boots a frame and tracks forwards and backwards.
//! 3. [`crate::tracking::vote`] names whole fragments by majority; existing names of a partly labelled input count
//!    as votes too, so good labels stay and labels that disagree with the geometry are reported.
//! 4. Whole fragments are checked against the template's pair distances and repaired: swaps, independent boots
//!    spread over the trial, names for fragments left over, and a local search over the whole trial
//!    ([`crate::consistency`]), then two names swapped along chains of fragments ([`crate::swap_chains`]) and a
//!    small cluster's names permuted along them ([`crate::cluster_perms`]);
//!    names the trial shows only in a few short fragments are withdrawn ([`crate::sporadic`]). With a standing
//!    template, markers it holds in another pose are named by the distances the trial shows rigid
//!    ([`crate::pose_free`]).
//! 5. The output has the template's markers in order, then every point left unlabelled in extra trajectories.
//!
//! ```
//! use swarmlabel_label::auto::{label, AutoOptions};
//! use swarmlabel_label::template::Template;
//! use trial::Trial;
//! let template = Template::paper14();
//! // One frame of the template's own pose, shuffled, under anonymous names.
//! let pts: Vec<_> = template.points().into_iter().rev().map(Some).collect();
//! let names = (0..pts.len()).map(|k| format!("*{k}")).collect();
//! let trial = Trial::from_points(names, 100.0, pts).unwrap();
//! let (out, report) = label(&trial, &template, &AutoOptions::default());
//! assert_eq!(out.labels[0], "CBHD");
//! assert_eq!(out.get(0, 0), Some(template.points()[0]));
//! assert_eq!(report.labelled_fraction, 1.0);
//! ```

use std::time::Instant;

use nalgebra::Point3;
use trial::Trial;

use crate::boot::BodyModel;
use crate::float_order::{from_total_order_key, total_order_key};
use crate::report::{Relabel, Report, Swap};
use crate::template::Template;
use crate::tracking::{NO_FRAGMENT, Observations, TrackOptions, Tracked, track, vote};

/// How the input's trajectories are to be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputKind {
    /// Decide from the data: trajectories whose frame-to-frame steps are as large as the distances between
    /// markers carry no identity.
    #[default]
    Auto,
    /// Trajectories are fragments (tracklets) of one marker each, possibly with swaps.
    Tracklets,
    /// Trajectories mean nothing: each frame is a bag of points.
    Points,
}

/// Options of [`label`].
#[derive(Debug, Clone, PartialEq)]
pub struct AutoOptions {
    pub track: TrackOptions,
    pub input: InputKind,
    /// Smallest second difference (millimetres per frame²) that splits a fragment; the trial's own 99th
    /// percentile, tripled, is used when larger.
    pub min_jump_mm: f64,
    /// Whether names the input already has (template names) count as votes for their fragment.
    pub keep_labels: bool,
    /// Votes per frame given to an existing name.
    pub prior_weight: f64,
    /// Naming fragments tracking left without a name.
    pub leftovers: crate::tracking::LeftoverOptions,
    /// Independent boots spread over the trial that check the tracked fragment names
    /// ([`crate::tracking::cross_check_boots`]), at most; 0 turns the check off. With a template from motion,
    /// one per `cross_boot_frames` frames of the trial, and at least `cross_boots_min`: see [`cross_boots`].
    pub cross_boots: usize,
    /// Frames of the trial per cross-check boot, with a template from motion.
    pub cross_boot_frames: usize,
    /// Cross-check boots at least, with a template from motion (at most `cross_boots`).
    pub cross_boots_min: usize,
    /// Share by which a boot's names must lower the labelling's pair-distance error to be taken.
    pub cross_margin: f64,
    /// Linking anonymous points into fragments ([`crate::linking`]); `None` labels them point by point.
    pub link: Option<crate::linking::LinkOptions>,
    /// The whole-trial local search on fragment names ([`crate::consistency`]); `None` turns it off.
    pub consistency: Option<crate::consistency::ConsistencyOptions>,
    /// Withdrawing names the trial shows only in a few short fragments ([`crate::sporadic`]); `None` keeps them.
    pub sporadic: Option<crate::sporadic::SporadicOptions>,
    /// Swapping two names along chains of fragments ([`crate::swap_chains`]); `None` turns it off.
    pub swap_chains: Option<crate::swap_chains::SwapChainOptions>,
    /// Permuting a small cluster's names along chains of fragments ([`crate::cluster_perms`]); `None` turns it
    /// off.
    pub cluster_perms: Option<crate::cluster_perms::ClusterPermOptions>,
    /// Dropping the template's rigid pairs that the voted names show to be loose in this trial, for the passes
    /// after the vote ([`crate::loose_pairs`]); `None` keeps them all.
    pub loose_pairs: Option<crate::loose_pairs::LoosePairOptions>,
    /// With a standing template: names for the markers it holds in another pose, from the distances the trial
    /// shows rigid ([`crate::pose_free`]); `None` turns it off. Templates from motion do without: on S09 with
    /// the PronetoRun template it named head and forearm fragments that broke their segments' distances.
    pub pose_free: Option<crate::pose_free::PoseFreeOptions>,
    /// With a standing template: a segment's names renamed among themselves when that puts its fragments much
    /// nearer the template's positions for them ([`crate::segment_place`]).
    pub segment_place: bool,
    /// A standing template's segments and pair statistics refitted from the trial it has labelled, which is
    /// then labelled again with them ([`crate::refit`]); `None` labels once.
    pub refit: Option<crate::refit::RefitOptions>,
}

impl Default for AutoOptions {
    fn default() -> Self {
        AutoOptions {
            track: TrackOptions::default(),
            input: InputKind::Auto,
            min_jump_mm: 20.0,
            keep_labels: true,
            prior_weight: 0.5,
            leftovers: crate::tracking::LeftoverOptions::default(),
            cross_boots: 9,
            cross_boot_frames: 100,
            cross_boots_min: 3,
            cross_margin: 0.03,
            link: Some(crate::linking::LinkOptions::default()),
            consistency: Some(crate::consistency::ConsistencyOptions::default()),
            sporadic: Some(crate::sporadic::SporadicOptions::default()),
            swap_chains: Some(crate::swap_chains::SwapChainOptions::default()),
            cluster_perms: Some(crate::cluster_perms::ClusterPermOptions::default()),
            loose_pairs: Some(crate::loose_pairs::LoosePairOptions::default()),
            pose_free: Some(crate::pose_free::PoseFreeOptions::default()),
            segment_place: true,
            refit: Some(crate::refit::RefitOptions::default()),
        }
    }
}

/// Which template marker each input point was given.
#[derive(Debug, Clone, PartialEq)]
pub struct Labelling {
    /// Frame-major `frames × input trajectories`: the template marker index of each input point, `None` when it
    /// stays unlabelled (or is missing).
    pub names: Vec<Option<u32>>,
    pub input_trajectories: usize,
    /// How the input was read.
    pub input: InputKind,
    pub tracked: Tracked,
    pub fragments: usize,
    /// Suspected swaps inside input trajectories.
    pub swaps: Vec<Swap>,
    /// Existing names the labeller changed.
    pub relabelled: Vec<Relabel>,
    /// Labelling time, seconds.
    pub seconds: f64,
    /// With a standing template: the second labelling, with the template refitted from the first
    /// ([`crate::refit`]), and which of the two was kept; `None` when the trial was labelled once.
    pub refit: Option<RefitOutcome>,
    /// Template markers (indices) that fragments were named as by the distances the trial shows rigid alone,
    /// where the template holds them in another pose ([`crate::pose_free`]): names a user may want to look at.
    pub named_by_distances: Vec<u32>,
}

/// How a standing template's second labelling went ([`assign_with_model`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RefitOutcome {
    /// Whether the second labelling was kept (the other fields of [`Labelling`] are then its own).
    pub kept: bool,
    /// [`crate::refit::agreement`] of the first labelling and of the second.
    pub agreement_before: f64,
    pub agreement_after: f64,
}

impl Labelling {
    pub fn name_of(&self, frame: usize, trajectory: usize) -> Option<u32> {
        self.names[frame * self.input_trajectories + trajectory]
    }
}

/// Strips a subject prefix (`Derrick:LASI` → `LASI`).
fn bare(name: &str) -> &str {
    name.rsplit(':').next().unwrap_or(name)
}

/// Labels the trial's points (see the module docs) without building the output trial.
pub fn assign(trial: &Trial, template: &Template, options: &AutoOptions) -> Labelling {
    let model = BodyModel::new(template);
    assign_with_model(trial, &model, options)
}

/// As [`assign`], with a model built once for many trials.
///
/// A standing template (one whose statistics show no motion) labels the trial twice: once as it is, then once
/// refitted from that labelling ([`crate::refit`]), and the second labelling is kept when its markers agree
/// better with the standing template's shape ([`crate::refit::agreement`]) on the pairs that either labelling's
/// own motion shows rigid. On HC002D's walk and turn, labelled with the template of their static trial (`eval`,
/// seeds 1–5, both protocols, each rotation), no cell of the table went down, clean + so3 went from 98.40 to
/// 99.13 % and soma from 97.65 to 98.19 %. Always keeping the second labelling lost 2 points on the turn under
/// soma + yaw (seed 1), where the first labelling's wrist bar swap, learnt by the refit, came back longer;
/// judging each labelling on its own motion's segments only rejected a second labelling of the walk that was
/// right everywhere (soma, seed 3: 94.89 % kept instead of 100 %).
pub fn assign_with_model(trial: &Trial, model: &BodyModel, options: &AutoOptions) -> Labelling {
    assign_refitting(trial, model, options).labelling
}

/// What [`assign_refitting`] gives: the labelling, and the models it was made with when they are not the one
/// given.
struct Refitted {
    labelling: Labelling,
    /// The refitted model, when the second labelling was kept.
    made_with: Option<BodyModel>,
    /// The model the names were last checked against, when the trial showed some of its rigid pairs loose: the
    /// one they were made with, without those pairs.
    checked_with: Option<BodyModel>,
}

/// [`assign_with_model`], and the models the kept labelling was made and checked with.
fn assign_refitting(trial: &Trial, model: &BodyModel, options: &AutoOptions) -> Refitted {
    let once = |labelling, checked_with| Refitted {
        labelling,
        made_with: None,
        checked_with,
    };
    let started = Instant::now();
    let (first, first_checked) =
        assign_once(trial, model, (!model.dynamic).then_some(model), options);
    // A template from motion already knows which markers move together, and with no boot there is nothing to
    // learn from.
    let Some(ro) = options.refit.as_ref().filter(|_| !model.dynamic) else {
        return once(first, first_checked);
    };
    if first.tracked.boot_frame.is_none() {
        return once(first, first_checked);
    }
    let named = build_output(trial, model, &first);
    let Some(template) = crate::refit::refit(&model.template, &named, ro) else {
        return once(first, first_checked);
    };
    let mut refitted = BodyModel::new(&template);
    // The refitted statistics come from motion (`refit` gives none otherwise). The markers the first labelling
    // never named keep their standing statistics, which can pull the median range under `dynamic`'s threshold.
    refitted.dynamic = true;
    refitted.far_rigid_pairs = false;
    let (second, second_checked) = assign_once(trial, &refitted, Some(model), options);
    let renamed = build_output(trial, &refitted, &second);
    // Both labellings judged on the same checks: every pair that either labelling's own motion shows rigid.
    let again = crate::refit::refit(&model.template, &renamed, ro);
    let both: Vec<&Template> = std::iter::once(&template).chain(again.as_ref()).collect();
    let before = crate::refit::agreement(&model.template, &both, &named);
    let after = crate::refit::agreement(&model.template, &both, &renamed);
    // Both labellings and the refit in between.
    let seconds = started.elapsed().as_secs_f64();
    let refit = Some(RefitOutcome {
        kept: after > before,
        agreement_before: before,
        agreement_after: after,
    });
    if after > before {
        Refitted {
            labelling: Labelling {
                seconds,
                refit,
                ..second
            },
            made_with: Some(refitted),
            checked_with: second_checked,
        }
    } else {
        once(
            Labelling {
                seconds,
                refit,
                ..first
            },
            first_checked,
        )
    }
}

/// One labelling of the trial with `model`, and `model` without the rigid pairs this trial showed loose, when
/// some were ([`crate::loose_pairs`]): the pairs the passes after the vote checked. `standing`: the standing
/// template's model when `model`'s reference pose is one standing pose (a static trial's template, or one
/// refitted from it), which the trial's poses may be far from ([`crate::pose_free`]), and whose static measured
/// its segments more closely than a first labelling does ([`crate::segment_place`], [`crate::swap_chains`]).
fn assign_once(
    trial: &Trial,
    model: &BodyModel,
    standing: Option<&BodyModel>,
    options: &AutoOptions,
) -> (Labelling, Option<BodyModel>) {
    let started = Instant::now();
    let (frames, nt) = (trial.frames(), trial.markers());
    let kind = match options.input {
        InputKind::Auto => detect_input(trial),
        k => k,
    };
    let jump = jump_threshold(trial, options.min_jump_mm);
    // Fragments: (trajectory, first frame) of each, and each observation's fragment.
    let mut obs = Observations {
        frames,
        start: Vec::with_capacity(frames + 1),
        ..Default::default()
    };
    // One entry per present point in each of these: counted first, so that they are made at their size rather
    // than copied at every doubling on the way (the same entries in the same order).
    let present = trial.points().iter().filter(|p| p.is_some()).count();
    obs.points.reserve_exact(present);
    obs.fragment.reserve_exact(present);
    let mut obs_traj: Vec<u32> = Vec::with_capacity(present);
    let mut frag_of_traj: Vec<u32> = vec![NO_FRAGMENT; nt];
    let mut history: Vec<[Option<Point3<f64>>; 2]> = vec![[None, None]; nt];
    let mut frag_traj: Vec<(usize, usize)> = Vec::new();
    for f in 0..frames {
        obs.start.push(obs.points.len());
        for t in 0..nt {
            let Some(p) = trial.get(f, t) else {
                frag_of_traj[t] = NO_FRAGMENT;
                history[t] = [None, None];
                continue;
            };
            let g = if kind == InputKind::Points {
                NO_FRAGMENT
            } else {
                // The trajectory's last two points, updated in place: made anew, the pair went to the stack and
                // back at every point. A new fragment's first is dropped before the shift, so it keeps only `p`,
                // as before.
                let h = &mut history[t];
                let jumped = matches!(*h, [Some(a), Some(b)] if (p.coords - 2.0 * a.coords + b.coords).norm() > jump);
                if frag_of_traj[t] == NO_FRAGMENT || jumped {
                    frag_of_traj[t] = frag_traj.len() as u32;
                    frag_traj.push((t, f));
                    h[0] = None;
                }
                h[1] = h[0];
                h[0] = Some(p);
                frag_of_traj[t]
            };
            obs.points.push(p);
            obs.fragment.push(g);
            obs_traj.push(t as u32);
        }
    }
    obs.start.push(obs.points.len());
    // Anonymous points: fragments where the points themselves leave no doubt.
    let linked = match (&options.link, kind) {
        (Some(l), InputKind::Points) => Some(crate::linking::link(&mut obs, l)),
        _ => None,
    };
    let mut tracked = track(model, &obs, &options.track);
    // Used below, not part of what the labelling reports.
    let first_boots = std::mem::take(&mut tracked.first_boots);
    let mut span = vec![(usize::MAX, 0usize); linked.unwrap_or(frag_traj.len())];
    for f in 0..frames {
        for k in obs.frame(f) {
            let g = obs.fragment[k];
            if g != NO_FRAGMENT {
                let s = &mut span[g as usize];
                s.0 = s.0.min(f);
                s.1 = f;
            }
        }
    }
    // Existing template names as priors.
    let prior_of_traj: Vec<Option<u32>> = trial
        .labels
        .iter()
        .map(|l| {
            if options.keep_labels {
                model
                    .names
                    .iter()
                    .position(|m| m == bare(l))
                    .map(|i| i as u32)
            } else {
                None
            }
        })
        .collect();
    let mut names = vec![None; frames * nt];
    let fragments = linked.unwrap_or(frag_traj.len());
    let mut frag_names = Vec::new();
    if kind == InputKind::Points && linked.is_none() {
        for f in 0..frames {
            for k in obs.frame(f) {
                names[f * nt + obs_traj[k] as usize] = tracked.labels[k];
            }
        }
    } else {
        let prior: Vec<Option<u32>> = match linked {
            // A point's column says nothing about it.
            Some(nf) => vec![None; nf],
            None => frag_traj.iter().map(|&(t, _)| prior_of_traj[t]).collect(),
        };
        // No frame could be booted: the template does not fit this trial (another subject, another marker set),
        // so what it says about the input's own labels is worth less than the labels. They are kept as they are,
        // and the repairs below, which trust the template, are skipped.
        frag_names = if tracked.boot_frame.is_some() {
            vote(
                &obs,
                &tracked.labels,
                model.len(),
                &prior,
                options.prior_weight,
            )
        } else {
            prior
        };
    }
    let mut checked_with = None;
    // Fragments named by the distances alone ([`crate::pose_free`]).
    let mut by_distances: Vec<usize> = Vec::new();
    if tracked.boot_frame.is_some() && !frag_names.is_empty() {
        // The template's rigid pairs, as this trial shows them.
        let refined = options
            .loose_pairs
            .as_ref()
            .and_then(|o| crate::loose_pairs::drop_loose_pairs(model, &obs, &frag_names, o));
        let model = refined.as_ref().map_or(model, |r| &r.0);
        crate::tracking::cross_check_boots(
            model,
            &obs,
            &mut frag_names,
            cross_boots(options, model, frames),
            options.cross_margin,
            &options.track.boot,
            // The first boot's attempts are boots of frames spread over the trial against this same model
            // when no pair was dropped: a stretch holding one of them uses it instead of booting a frame of its
            // own. Against the model with loose pairs dropped they are not what its boot would give: taking
            // them there cost the static-calibrated walk 7 points under clean + so3 (seeds 4-5).
            if refined.is_none() { &first_boots } else { &[] },
        );
        // The passes below rename fragments but never change them: one list of each fragment's observations
        // serves them all.
        let frag_obs = obs.by_fragment(frag_names.len());
        crate::tracking::refine_fragments_in(model, &obs, &frag_obs, &mut frag_names);
        // Names continuing the fragments a pass has just named (each pass below is followed by it).
        let leftovers = |frag_names: &mut [Option<u32>]| {
            crate::tracking::name_leftovers_in(
                model,
                &obs,
                &frag_obs,
                frag_names,
                &options.leftovers,
            )
        };
        leftovers(&mut frag_names);
        // Markers a standing template holds in another pose, then names continuing the fragments they were given;
        // again after the local search, which judges them by the template's pose and can withdraw them.
        let pose_free =
            |frag_names: &mut Vec<Option<u32>>, before_search: bool, by: &mut Vec<usize>| {
                let Some(po) = options.pose_free.as_ref().filter(|_| standing.is_some()) else {
                    return;
                };
                let named = crate::pose_free::name_unseen(
                    model,
                    &obs,
                    &frag_obs,
                    frag_names,
                    before_search,
                    po,
                );
                if !named.is_empty() {
                    by.extend(named);
                    leftovers(frag_names);
                }
            };
        pose_free(&mut frag_names, true, &mut by_distances);
        // Knots the passes above leave (a wrong name blocking the right fragment), then names for what they free.
        if let Some(co) = &options.consistency
            && crate::consistency::improve_in(model, &obs, &frag_obs, &mut frag_names, co) > 0
        {
            leftovers(&mut frag_names);
        }
        // A standing template's segments whose names the boot turned (a pelvis triangle a third of a turn round),
        // which no pair within the segment sees, put back where the template holds them; then names for the
        // markers that frees. Before the local search, it changed nothing on the trials of ../shared/data. In the
        // second labelling too, against the standing template (the refitted one learnt the first's names).
        if let Some(statik) = standing.filter(|_| options.segment_place)
            && !crate::segment_place::put_back(statik, &obs, &frag_obs, &mut frag_names).is_empty()
        {
            leftovers(&mut frag_names);
        }
        pose_free(&mut frag_names, false, &mut by_distances);
        if let Some(sc) = &options.swap_chains {
            crate::swap_chains::swap_chains_in(model, &obs, &frag_obs, &mut frag_names, sc);
            // The second labelling's model learnt its segments from the first labelling, swaps and all: its
            // segments are checked against the static's distances as well (the first labelling's model is the
            // standing one, and the call above did that).
            if let Some(statik) = standing.filter(|_| model.dynamic) {
                crate::swap_chains::swap_chains_in(statik, &obs, &frag_obs, &mut frag_names, sc);
            }
        }
        // A plate's names turned over with two pairs exchanged, which neither pass above can move.
        if let Some(cp) = &options.cluster_perms {
            crate::cluster_perms::permute_clusters_in(model, &obs, &frag_obs, &mut frag_names, cp);
        }
        if let Some(so) = &options.sporadic {
            // The names the input itself gave the fragments stay (linked points have no input fragments).
            let keep: Vec<bool> = match linked {
                Some(_) => Vec::new(),
                None => (0..frag_names.len())
                    .map(|g| {
                        frag_names[g].is_some() && prior_of_traj[frag_traj[g].0] == frag_names[g]
                    })
                    .collect(),
            };
            crate::sporadic::withdraw(&obs, &mut frag_names, &keep, model.len(), so);
        }
        checked_with = refined.map(|r| r.0);
    }
    if !frag_names.is_empty() {
        for f in 0..frames {
            for k in obs.frame(f) {
                let g = obs.fragment[k];
                if g != NO_FRAGMENT {
                    names[f * nt + obs_traj[k] as usize] = frag_names[g as usize];
                }
            }
        }
    }
    // The markers some of whose fragments the distances alone named and still hold that name.
    let mut named_by_distances: Vec<u32> =
        by_distances.iter().filter_map(|&g| frag_names[g]).collect();
    named_by_distances.sort_unstable();
    named_by_distances.dedup();
    let seconds = started.elapsed().as_secs_f64();
    // Swaps: consecutive fragments of one trajectory, split at a jump, that got two different names.
    let mut swaps = Vec::new();
    let mut relabelled = Vec::new();
    if kind != InputKind::Points {
        let mut by_traj: Vec<Vec<usize>> = vec![Vec::new(); nt];
        for (g, &(t, _)) in frag_traj.iter().enumerate() {
            by_traj[t].push(g);
        }
        for (t, gs) in by_traj.iter().enumerate() {
            for w in gs.windows(2) {
                let (g0, g1) = (w[0], w[1]);
                let (end0, start1) = (span[g0].1, span[g1].0);
                // Only pieces that touch (a split at a jump, not a gap) are a swap.
                if end0 + 1 != start1 {
                    continue;
                }
                if let (Some(a), Some(b)) = (frag_names[g0], frag_names[g1])
                    && a != b
                {
                    let end = span[g1].1;
                    swaps.push(Swap {
                        start_frame: start1,
                        end_frame: end,
                        markers: vec![
                            model.names[a as usize].clone(),
                            model.names[b as usize].clone(),
                        ],
                    });
                }
            }
            if let Some(was) = prior_of_traj[t] {
                let mut changed = 0;
                let mut now = None;
                for f in 0..frames {
                    if trial.get(f, t).is_some() && names[f * nt + t] != Some(was) {
                        changed += 1;
                        now = now.or(names[f * nt + t]);
                    }
                }
                if changed > 0 {
                    relabelled.push(Relabel {
                        trajectory: trial.labels[t].clone(),
                        frames: changed,
                        now: now.map(|i| model.names[i as usize].clone()),
                    });
                }
            }
        }
    }
    (
        Labelling {
            names,
            input_trajectories: nt,
            input: kind,
            tracked,
            fragments,
            swaps,
            relabelled,
            seconds,
            refit: None,
            named_by_distances,
        },
        checked_with,
    )
}

/// How many cross-check boots a trial of `frames` frames gets. Each costs a boot, about a millisecond for 40
/// markers, so 9 of them took a 427-frame trial as long as its tracking. A template from motion boots reliably:
/// with one boot per 100 frames (3 to 9) every self-calibrated run of the evaluation (17 trials, 6 protocols,
/// seeds 1–5) named the same share as with 9, and dataWithNaNsWithSpaces took 16 % fewer instructions. A standing
/// template knows one pose, its boots are less sure, and the short static-calibrated walk and turn lost up to
/// 1.4 points with fewer cross-checks: it keeps them all.
fn cross_boots(options: &AutoOptions, model: &BodyModel, frames: usize) -> usize {
    if model.dynamic {
        (frames / options.cross_boot_frames.max(1)).clamp(
            options.cross_boots_min.min(options.cross_boots),
            options.cross_boots,
        )
    } else {
        options.cross_boots
    }
}

/// Labels the trial and builds the output trial and the quality report.
pub fn label(trial: &Trial, template: &Template, options: &AutoOptions) -> (Trial, Report) {
    let model = BodyModel::new(template);
    let Refitted {
        labelling,
        made_with,
        checked_with,
    } = assign_refitting(trial, &model, options);
    let out = build_output(trial, &model, &labelling);
    // The segment checks and the confidence are the ones the kept labelling was last checked with: the refitted
    // model, without the pairs the trial showed loose. A standing template ties the hanging wrist to the pelvis
    // and groups the thigh with the shank, and would report every step of a walk as out of tolerance.
    let made = made_with.as_ref().unwrap_or(&model);
    let checked = checked_with.as_ref().unwrap_or(made);
    let report = crate::report::build(made, checked, &out, &labelling);
    (out, report)
}

/// The output trial: template markers first (in template order), then one trajectory per input trajectory that
/// kept unlabelled points, under its input name (or `*k` when that name is a template name).
#[allow(clippy::needless_range_loop)] // trajectories index the input, the labelling and the extras at once
pub fn build_output(trial: &Trial, model: &BodyModel, labelling: &Labelling) -> Trial {
    let (frames, nt, n) = (trial.frames(), trial.markers(), model.len());
    let mut leftover = vec![false; nt];
    for f in 0..frames {
        for (t, left) in leftover.iter_mut().enumerate() {
            if trial.get(f, t).is_some() && labelling.name_of(f, t).is_none() {
                *left = true;
            }
        }
    }
    let mut labels: Vec<String> = model.names.clone();
    let mut extra_of = vec![usize::MAX; nt];
    let mut k = 0;
    for t in 0..nt {
        if leftover[t] {
            extra_of[t] = labels.len();
            let name = &trial.labels[t];
            if model.names.iter().any(|m| m == bare(name)) || labels.contains(name) {
                while labels.iter().any(|l| *l == format!("*{k}"))
                    || trial.labels.iter().any(|l| *l == format!("*{k}"))
                {
                    k += 1;
                }
                labels.push(format!("*{k}"));
                k += 1;
            } else {
                labels.push(name.clone());
            }
        }
    }
    let mut out = Trial::new(labels, frames, trial.rate_hz);
    out.first_frame = trial.first_frame;
    for f in 0..frames {
        for t in 0..nt {
            let Some(p) = trial.get(f, t) else { continue };
            let target = match labelling.name_of(f, t) {
                Some(i) => i as usize,
                None => extra_of[t],
            };
            if target < n && out.get(f, target).is_some() {
                continue; // cannot happen: tracking and voting never give a name twice in a frame
            }
            out.set_with_origin(f, target, Some(p), trial.origin(f, t));
        }
    }
    out
}

/// Decides whether the input's trajectories carry identity: compares the median frame-to-frame step of a
/// trajectory with the median distance from a point to its nearest neighbour in the same frame.
pub fn detect_input(trial: &Trial) -> InputKind {
    let (frames, nt) = (trial.frames(), trial.markers());
    let stride = (frames / 200).max(1);
    let mut steps = Vec::new();
    let mut nn = Vec::new();
    for f in (1..frames).step_by(stride) {
        let pts: Vec<Point3<f64>> = trial.frame(f).iter().flatten().copied().collect();
        for t in 0..nt {
            if let (Some(a), Some(b)) = (trial.get(f, t), trial.get(f - 1, t)) {
                steps.push((a - b).norm());
            }
        }
        for (i, p) in pts.iter().enumerate() {
            let d = pts
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, q)| (q - p).norm())
                .fold(f64::INFINITY, f64::min);
            if d.is_finite() {
                nn.push(d);
            }
        }
    }
    match (median(&mut steps), median(&mut nn)) {
        (Some(s), Some(d)) if s > 0.5 * d => InputKind::Points,
        _ => InputKind::Tracklets,
    }
}

/// The second difference above which a trajectory is cut: the larger of `floor` and three times the trial's 99th
/// percentile (real motion has a smooth, heavy-tailed acceleration; a swap is an outlier far beyond it).
pub fn jump_threshold(trial: &Trial, floor: f64) -> f64 {
    let (frames, nt) = (trial.frames(), trial.markers());
    let stride = (frames * nt / 50_000).max(1);
    let mut acc = Vec::with_capacity(frames.saturating_sub(2).div_ceil(stride) * nt);
    // Frame by frame, the trial's own order (it is stored frame-major): walking one trajectory at a time jumped a
    // whole frame's worth of memory for every value. The same values in another order, and the percentile below
    // (an element of a total order) does not depend on the order. The three frames are read as rows of the
    // points, side by side (the same points `get` returns, without an index and its bounds per value).
    let points = trial.points();
    for f in (2..frames).step_by(stride) {
        let row = |f: usize| &points[f * nt..(f + 1) * nt];
        for ((a, b), c) in row(f).iter().zip(row(f - 1)).zip(row(f - 2)) {
            if let (Some(a), Some(b), Some(c)) = (a, b, c) {
                acc.push(total_order_key(
                    (a.coords - 2.0 * b.coords + c.coords).norm(),
                ));
            }
        }
    }
    if acc.is_empty() {
        return floor;
    }
    let at = ((acc.len() - 1) as f64 * 0.99) as usize;
    let q99 = from_total_order_key(key_at(&acc, at));
    floor.max(3.0 * q99)
}

/// The key a sort of `keys` (not empty) would put at `at`: the least of the `len - at` greatest (a multiset's, so
/// the same value whichever equal ones are kept), found with a min-heap of that many. For the 99th percentile
/// that is a hundredth of the values, which most values only compare against its top; a selection over all of
/// them moved each one several times.
fn key_at(keys: &[u64], at: usize) -> u64 {
    let keep = keys.len() - at;
    let mut top: std::collections::BinaryHeap<std::cmp::Reverse<u64>> =
        std::collections::BinaryHeap::with_capacity(keep + 1);
    for &x in keys {
        if top.len() < keep {
            top.push(std::cmp::Reverse(x));
        } else if let Some(mut least) = top.peek_mut()
            && x > least.0
        {
            *least = std::cmp::Reverse(x);
        }
    }
    top.peek().map_or(0, |r| r.0)
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_keys_order_floats_as_total_cmp_and_pick_the_sorted_element() {
        let mut v: Vec<f64> = (0..300).map(|i| ((i * 7919) % 257) as f64 * 0.37).collect();
        v.extend([
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            1e-310,
            -2.5,
        ]);
        for &x in &v {
            assert_eq!(
                from_total_order_key(total_order_key(x)).to_bits(),
                x.to_bits()
            );
            for &y in &v {
                assert_eq!(total_order_key(x).cmp(&total_order_key(y)), x.total_cmp(&y));
            }
        }
        let keys: Vec<u64> = v.iter().map(|&x| total_order_key(x)).collect();
        let mut sorted = v.clone();
        sorted.sort_by(f64::total_cmp);
        for at in [
            0,
            1,
            7,
            150,
            keys.len() * 99 / 100,
            keys.len() - 2,
            keys.len() - 1,
        ] {
            let got = from_total_order_key(key_at(&keys, at));
            assert_eq!(got.to_bits(), sorted[at].to_bits(), "at {at}");
        }
    }
}
