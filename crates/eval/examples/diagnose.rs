//! Where a labelling loses: every input fragment that did not get its true name, with its span, its truth and
//! what it got. A developer's tool for finding the labeller's failure modes.
//!
//! `cargo run --release -p swarmlabel-eval --example diagnose -- FILE [clean|soma] [none|yaw|so3] [SEED] [points]`
//! (`DIAG_TEMPLATE=subject.toml` to label against a template instead of one calibrated from the trial;
//! `DIAG_RENAME=LD1M0=LD1M` to read the truth's names as the template's, as `eval --rename` does;
//! `DIAG_GAPS=1` for how far each lost run is from a kept run of its marker;
//! `DIAG_OFF=swap_chains,cluster_perms,sporadic,consistency,loose_pairs,cross_check,refit` to switch those passes off;
//! `DIAG_BOOTS=K` (or a list of frames) to boot K frames spread over the trial alone and score each boot against the truth)

use label::auto::{AutoOptions, InputKind, assign_with_model};
use label::boot::BodyModel;
use label::calibration::{CalibrateOptions, calibrate};
use swarmlabel_eval::{CorruptOptions, InputForm, Protocol, Rotate, corrupt, score};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.first() else {
        eprintln!("usage: diagnose FILE [clean|soma] [none|yaw|so3] [SEED] [points]");
        std::process::exit(2);
    };
    let protocol = match args.get(1).map(String::as_str) {
        Some("clean") => Protocol::Clean,
        _ => Protocol::Soma,
    };
    let rotate = match args.get(2).map(String::as_str) {
        Some("none") => Rotate::None,
        Some("so3") => Rotate::So3,
        _ => Rotate::Yaw,
    };
    let seed = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let points = args.get(4).is_some_and(|s| s == "points");
    let mut rec = mocap_io::load(std::path::Path::new(path)).expect("readable trial");
    // DIAG_RENAME=LD1M0=LD1M,RD1M0=RD1M reads the truth's names as the template's, as `eval --rename` does.
    if let Ok(renames) = std::env::var("DIAG_RENAME") {
        for r in renames.split(',') {
            let Some((from, to)) = r.split_once('=') else {
                continue;
            };
            for l in rec.trial.labels.iter_mut() {
                if l.rsplit(':').next() == Some(from) {
                    *l = to.to_owned();
                }
            }
        }
    }
    // DIAG_TEMPLATE=subject.toml labels against that template instead of one calibrated from the trial.
    let template = match std::env::var("DIAG_TEMPLATE") {
        Ok(t) => label::template::Template::load(&t).expect("readable template"),
        Err(_) => calibrate(&rec.trial, &CalibrateOptions::default()).expect("calibrates"),
    };
    let names: Vec<String> = template.marker_names().map(str::to_owned).collect();
    let c = corrupt(
        &rec.trial,
        &names,
        &CorruptOptions {
            protocol,
            rotate,
            seed,
            up: template.up,
            input: if points {
                InputForm::Points
            } else {
                InputForm::Tracklets
            },
            ..CorruptOptions::default()
        },
    );
    let model = BodyModel::new(&template);
    let options = AutoOptions {
        input: if points {
            InputKind::Points
        } else {
            InputKind::Tracklets
        },
        ..AutoOptions::default()
    };
    // DIAG_OFF=swap_chains,sporadic,consistency,loose_pairs,cross_check,refit,pose_free,segment_place switches those
    // passes off, to see what they change.
    let off = std::env::var("DIAG_OFF").unwrap_or_default();
    let options = AutoOptions {
        swap_chains: options.swap_chains.filter(|_| !off.contains("swap_chains")),
        cluster_perms: options
            .cluster_perms
            .filter(|_| !off.contains("cluster_perms")),
        sporadic: options.sporadic.filter(|_| !off.contains("sporadic")),
        consistency: options.consistency.filter(|_| !off.contains("consistency")),
        loose_pairs: options.loose_pairs.filter(|_| !off.contains("loose_pairs")),
        refit: options.refit.filter(|_| !off.contains("refit")),
        pose_free: options.pose_free.filter(|_| !off.contains("pose_free")),
        segment_place: options.segment_place && !off.contains("segment_place"),
        cross_boots: if off.contains("cross_check") {
            0
        } else {
            options.cross_boots
        },
        ..options
    };
    let l = assign_with_model(&c.input, &model, &options);
    let s = score(&c, &l.names, names.len());
    println!(
        "accuracy {:.4} f1 {:.4} obs {} wrong {} unnamed {} ghosts {} named {} boot {:?} reboots {:?} refit {:?}",
        s.accuracy,
        s.f1,
        s.observations,
        s.wrong_name,
        s.unnamed,
        s.ghosts,
        s.ghosts_named,
        l.tracked.boot_frame,
        l.tracked.reboots,
        l.refit
    );
    let (frames, cols) = (c.input.frames(), c.input.markers());
    let name = |x: Option<u32>| x.map_or("-".to_owned(), |i| names[i as usize].clone());
    // Runs of one column with one (truth, prediction) pair.
    let mut rows = Vec::new();
    for col in 0..cols {
        let mut run: Option<(usize, Option<u32>, Option<u32>, bool)> = None;
        for f in 0..=frames {
            let cell = (f < frames && c.input.get(f, col).is_some()).then(|| {
                let k = f * cols + col;
                (c.truth[k], l.names[k], c.ghost[k])
            });
            let same = matches!((run, cell), (Some((_, t, p, _)), Some((t2, p2, _))) if t == t2 && p == p2);
            if !same {
                if let Some((start, t, p, g)) = run.take()
                    && t != p
                {
                    rows.push((f - start, start, f - 1, col, t, p, g));
                }
                run = cell.map(|(t, p, g)| (f, t, p, g));
            }
        }
    }
    rows.sort_by_key(|r| std::cmp::Reverse(r.0));
    let obs_cols: Vec<usize> = (0..frames)
        .flat_map(|f| {
            let input = &c.input;
            (0..cols).filter(move |&col| input.get(f, col).is_some())
        })
        .collect();
    timeline(&c, &l, &obs_cols, &names);
    if std::env::var("DIAG_GAPS").is_ok() {
        gaps(&c, &l.names, &names);
    }
    if let Ok(k) = std::env::var("DIAG_BOOTS") {
        let frames = c.input.frames();
        let list: Vec<usize> = match k.parse::<usize>() {
            Ok(k) => (0..k.max(1))
                .map(|a| (2 * a + 1) * frames / (2 * k.max(1)))
                .collect(),
            Err(_) => k.split(',').filter_map(|f| f.parse().ok()).collect(),
        };
        boots(&c, &model, &list);
    }
    println!(
        "{:>6} {:>6} {:>6} {:>5} {:>8} {:>8}",
        "len", "from", "to", "col", "truth", "got"
    );
    for (len, from, to, col, t, p, g) in rows.iter().take(40) {
        let truth = if *g { "ghost".to_owned() } else { name(*t) };
        println!(
            "{len:>6} {from:>6} {to:>6} {col:>5} {truth:>8} {:>8}",
            name(*p)
        );
    }
}

/// With `DIAG_MARKERS=A,B,..` and `DIAG_FRAMES=from..to`: per frame and marker, the input column that truly holds
/// it, the column tracking gave the name, and the column the final labelling gave it.
pub fn timeline(
    c: &swarmlabel_eval::Corrupted,
    l: &label::auto::Labelling,
    obs_cols: &[usize],
    names: &[String],
) {
    let (Ok(markers), Ok(range)) = (std::env::var("DIAG_MARKERS"), std::env::var("DIAG_FRAMES"))
    else {
        return;
    };
    let (a, b) = range.split_once("..").expect("from..to");
    let (a, b): (usize, usize) = (a.parse().unwrap(), b.parse().unwrap());
    let cols = c.input.markers();
    let ids: Vec<(String, u32)> = markers
        .split(',')
        .filter_map(|m| {
            names
                .iter()
                .position(|n| n == m)
                .map(|i| (m.to_owned(), i as u32))
        })
        .collect();
    print!("frame");
    for (m, _) in &ids {
        print!(" | {m:>14}");
    }
    println!();
    let mut k = 0;
    for f in 0..c.input.frames() {
        let here: Vec<usize> = (0..cols)
            .filter(|&col| c.input.get(f, col).is_some())
            .collect();
        let base = k;
        k += here.len();
        if f < a || f > b {
            continue;
        }
        print!("{f:>5}");
        for &(_, i) in &ids {
            let t = (0..cols).find(|&col| c.truth[f * cols + col] == Some(i));
            let tr = (base..k)
                .find(|&o| l.tracked.labels[o] == Some(i))
                .map(|o| obs_cols[o]);
            let fin = (0..cols).find(|&col| l.names[f * cols + col] == Some(i));
            let s = |x: Option<usize>| x.map_or("-".to_owned(), |v| v.to_string());
            print!(" | {:>4} {:>4} {:>4}", s(t), s(tr), s(fin));
        }
        println!();
    }
}

/// With `DIAG_GAPS=1`: for each run (one column, one true marker) that lost its name, the nearest run of the same
/// marker that kept it, the frames between, and how far extrapolations from that run land: at its own velocity,
/// and at the mean of both runs' velocities (what [`label::tracking::name_leftovers`] bridges with).
fn gaps(c: &swarmlabel_eval::Corrupted, got: &[Option<u32>], names: &[String]) {
    let (frames, cols) = (c.input.frames(), c.input.markers());
    // Runs: (column, first frame, last frame, true marker, named right throughout).
    let mut runs: Vec<(usize, usize, usize, u32, bool)> = Vec::new();
    for col in 0..cols {
        let mut f = 0;
        while f < frames {
            let k = f * cols + col;
            if c.input.get(f, col).is_none() || c.ghost[k] || c.truth[k].is_none() {
                f += 1;
                continue;
            }
            let t = c.truth[k].unwrap();
            let s = f;
            while f < frames && c.input.get(f, col).is_some() && c.truth[f * cols + col] == Some(t)
            {
                f += 1;
            }
            let right = (s..f).all(|g| got[g * cols + col] == Some(t));
            runs.push((col, s, f - 1, t, right));
        }
    }
    let at = |f: usize, col: usize| c.input.get(f, col).unwrap();
    let mut hist = std::collections::BTreeMap::new();
    for r in runs.iter().filter(|r| !r.4) {
        let len = r.2 - r.1 + 1;
        let mut best: Option<(usize, f64, f64, f64, f64)> = None;
        for o in runs.iter().filter(|o| o.4 && o.3 == r.3) {
            let (gap, q, p) = if o.2 < r.1 && o.2 > o.1 {
                let v = at(o.2, o.0) - at(o.2 - 1, o.0);
                let gap = r.1 - o.2;
                (gap, at(o.2, o.0) + v * gap as f64, at(r.1, r.0))
            } else if o.1 > r.2 && o.2 > o.1 {
                let v = at(o.1, o.0) - at(o.1 + 1, o.0);
                let gap = o.1 - r.2;
                (gap, at(o.1, o.0) + v * gap as f64, at(r.2, r.0))
            } else {
                continue;
            };
            let err = (p - q).norm();
            // Both sides: the kept run's velocity at its edge and the lost run's at its own.
            let (a_end, b_start, va, vb) = if o.2 < r.1 {
                let va = at(o.2, o.0) - at(o.2 - 1, o.0);
                let vb = if r.2 > r.1 {
                    at(r.1 + 1, r.0) - at(r.1, r.0)
                } else {
                    va
                };
                (at(o.2, o.0), at(r.1, r.0), va, vb)
            } else {
                let vb = at(o.1 + 1, o.0) - at(o.1, o.0);
                let va = if r.2 > r.1 {
                    at(r.2, r.0) - at(r.2 - 1, r.0)
                } else {
                    vb
                };
                (at(r.2, r.0), at(o.1, o.0), va, vb)
            };
            let two = ((b_start - a_end) - (va + vb) * (gap as f64 / 2.0)).norm();
            let acc = (vb - va).norm() / gap as f64;

            let speed = (at(o.1.max(o.2 - 1), o.0) - at(o.2, o.0)).norm();
            if best.is_none_or(|b| gap < b.0) {
                best = Some((gap, err, two, acc, speed));
            }
        }
        let key = best.map_or(999, |b| b.0.min(40));
        *hist.entry(key).or_insert(0usize) += len;
        if let Some((gap, err, two, acc, speed)) = best {
            println!(
                "gap {gap:>4} len {len:>3} {:>6} frames {}..{}: extrapolated {err:>6.1} mm off by its own \
                 velocity, {two:>6.1} mm by both sides'; speed {speed:>5.1} mm/frame, acceleration {acc:>4.2} \
                 mm/frame²",
                names[r.3 as usize], r.1, r.2
            );
        } else {
            println!(
                "gap none len {:>3} {:>6} frames {}..{}",
                len, names[r.3 as usize], r.1, r.2
            );
        }
    }
    println!(
        "lost observations by gap to a kept run of the same marker (40 = 40+, 999 = none): {hist:?}"
    );
}

/// With `DIAG_BOOTS=K` (or a list of frames, `DIAG_BOOTS=3,17,40`): boots K frames spread over the trial, each on its own, and prints what the boot says of
/// itself (verified, score, accepted) beside what the truth says of it (markers right, wrong).
fn boots(c: &swarmlabel_eval::Corrupted, model: &BodyModel, list: &[usize]) {
    let (frames, cols) = (c.input.frames(), c.input.markers());
    println!(
        "{:>5} {:>6} {:>8} {:>8} {:>8} {:>5} {:>5}",
        "frame", "points", "verified", "score", "accepted", "right", "wrong"
    );
    for &f in list.iter().filter(|&&f| f < frames) {
        let here: Vec<usize> = (0..cols)
            .filter(|&col| c.input.get(f, col).is_some())
            .collect();
        let points: Vec<_> = here
            .iter()
            .map(|&col| c.input.get(f, col).expect("kept above"))
            .collect();
        let Some(b) = label::boot::boot(model, &points, &label::boot::BootOptions::default())
        else {
            println!("{f:>5} {:>6} no boot", points.len());
            continue;
        };
        let (mut right, mut wrong) = (0, 0);
        let mut wrongs = Vec::new();
        for (i, a) in b.assignment.iter().enumerate() {
            let Some(j) = *a else { continue };
            let t = c.truth[f * cols + here[j]];
            if t == Some(i as u32) {
                right += 1;
            } else {
                wrong += 1;
                let truth = t.map_or("ghost", |t| model.names[t as usize].as_str());
                wrongs.push(format!("{}<-{truth}", model.names[i]));
            }
        }
        println!(
            "{f:>5} {:>6} {:>8} {:>8.1} {:>8} {right:>5} {wrong:>5} {}",
            points.len(),
            b.verified,
            b.score,
            b.accepted,
            wrongs.join(" ")
        );
    }
}
