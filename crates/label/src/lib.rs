//! Marker labelling for optical motion capture.
//!
//! The paper's method (Fang, He & Tolston 2010):
//! - [`template`]: what a subject's markers look like (names, reference pose, segments, pair distances);
//!   [`calibration`] learns one from a labelled trial.
//! - [`registration`]: the rotation search (PSO) and the paper's objectives D1 and D2.
//! - [`paper`]: the paper's frame-to-frame pipeline; [`experiment`]: its rotation experiments.
//! - [`axis`]: which way is up; [`synthetic`]: trials built in code with exact truth.
//!
//! The robust labeller:
//! - [`boot`]: labelling a frame with nothing known; [`assignment`]: optimal matching with a "no label" option;
//!   [`tracking`]: frame-to-frame tracking, fragment votes and swap splits; [`consistency`]: whole-trial
//!   local search on the fragment names; [`loose_pairs`]: rigid pairs refined from the trial itself; [`refit`]: a standing template's segments
//!   refitted from the trial it labelled;
//!   [`twins`]: a boot's left and right limb parts named as each other put right;
//!   [`swap_chains`]: two names swapped back along chains of fragments; [`cluster_perms`]: a small cluster's names
//!   permuted back along chains of fragments; [`sporadic`]: names withdrawn that
//!   the trial shows only in a few short fragments; [`report`]: the quality report;
//!   [`auto`]: the whole robust pipeline.
#![deny(clippy::unwrap_used)]

pub mod assignment;
pub mod auto;
pub mod axis;
pub mod boot;
pub mod calibration;
pub mod cluster_perms;
pub mod consistency;
pub mod experiment;
mod float_order;
pub mod linking;
pub mod loose_pairs;
pub mod paper;
pub mod pose_free;
pub mod refit;
pub mod registration;
pub mod report;
pub mod segment_place;
pub mod sporadic;
pub mod swap_chains;
pub mod synthetic;
pub mod telling;
pub mod template;
pub mod tracking;
pub mod twins;
