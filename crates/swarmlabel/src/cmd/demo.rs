//! `swarmlabel demo`: the whole job on a trial the program builds itself.
//!
//! The demo is a list of steps sharing one [`Demo`] state; each step prints what it did: build a figure with
//! known truth, hide its names, label it with the robust labeller and with the paper's method (each scored
//! against the truth), fill the gaps of the labelled result, and write a page to look at it.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use label::paper::{self, PaperOptions};
use label::synthetic::{self, Truth, TurningOptions};
use label::template::Template;
use trial::Trial;

#[derive(clap::Args)]
pub struct Args {
    /// Folder for the demo's files (created; an existing folder must be an earlier demo's).
    #[arg(long, default_value = "swarmlabel-demo")]
    pub out: PathBuf,
    /// Frames of the turning figure (60 Hz).
    #[arg(long, default_value_t = 360)]
    pub frames: usize,
    /// Seed of the figure's noise, occlusions and shuffling, and of the PSO.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// What the steps share.
pub struct Demo {
    pub dir: PathBuf,
    pub opts: TurningOptions,
    pub template: Template,
    /// The figure with its true labels.
    pub truth_trial: Option<Trial>,
    /// The unlabelled file a labeller receives, and which marker each column holds.
    pub raw_path: PathBuf,
    pub truth: Option<Truth>,
    /// The robust labeller's output file and report, for the fill and view steps.
    pub labelled_path: PathBuf,
    pub report_path: PathBuf,
    /// The filled file, for the view step.
    pub filled_path: PathBuf,
    /// One line per step, for the closing summary.
    pub summary: Vec<String>,
}

type Step = fn(&mut Demo) -> anyhow::Result<()>;

/// The demo, in order.
const STEPS: &[(&str, Step)] = &[
    ("build a turning figure", build),
    ("write it labelled and unlabelled", write),
    ("label it with the robust labeller", label_auto),
    ("label it with the paper's method", label_paper),
    ("fill the gaps of the labelled trial", fill_gaps),
    ("write a page to look at it", view),
];

/// Written into the folder so that a later run knows it may overwrite it.
const STAMP: &str = "SWARMLABEL-DEMO.txt";

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    prepare_dir(&args.out)?;
    let opts = TurningOptions {
        frames: args.frames.max(2),
        seed: args.seed,
        ..TurningOptions::default()
    };
    let mut demo = Demo {
        dir: args.out.clone(),
        template: opts.template.clone(),
        opts,
        truth_trial: None,
        raw_path: args.out.join("turning_unlabelled.c3d"),
        truth: None,
        labelled_path: args.out.join("turning_labelled.c3d"),
        report_path: args.out.join("turning_labelled.report.json"),
        filled_path: args.out.join("turning_labelled_filled.c3d"),
        summary: Vec::new(),
    };
    println!("swarmlabel demo — files in {}/", demo.dir.display());
    for (i, (name, step)) in STEPS.iter().enumerate() {
        println!("\n{}. {name}", i + 1);
        step(&mut demo).with_context(|| format!("demo step {}: {name}", i + 1))?;
    }
    println!("\nsummary");
    for line in &demo.summary {
        println!("  {line}");
    }
    println!("files are in {}/", demo.dir.display());
    Ok(ExitCode::SUCCESS)
}

fn prepare_dir(dir: &Path) -> anyhow::Result<()> {
    if dir.exists() {
        let empty = std::fs::read_dir(dir)
            .with_context(|| format!("reading {}", dir.display()))?
            .next()
            .is_none();
        if !empty && !dir.join(STAMP).exists() {
            bail!(
                "{} exists and is not an earlier demo's folder; choose another with --out",
                dir.display()
            );
        }
    } else {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(
        dir.join(STAMP),
        "Files written by `swarmlabel demo`; the next demo run may overwrite them.\n",
    )
    .with_context(|| format!("writing into {}", dir.display()))
}

fn save(trial: &Trial, path: &Path) -> anyhow::Result<()> {
    let opts = mocap_io::SaveOptions {
        force: true,
        ..Default::default()
    };
    mocap_io::save_new(trial, path, &opts).with_context(|| format!("writing {}", path.display()))
}

fn build(d: &mut Demo) -> anyhow::Result<()> {
    let o = &d.opts;
    let truth_trial = synthetic::labelled_turning_figure(o);
    let (raw, truth) = synthetic::shuffle_columns(&truth_trial, o.seed ^ 0x5eed_5eed);
    let present: usize = (0..raw.frames())
        .map(|f| raw.frame(f).iter().flatten().count())
        .sum();
    println!(
        "   the paper's {} markers on a figure walking a {:.1} m circle, turning {:.0}° in {} frames at {:.0} Hz",
        d.template.markers.len(),
        2.0 * o.path_radius_mm / 1000.0,
        o.turn_deg,
        o.frames,
        o.rate_hz
    );
    println!(
        "   arms and legs swing ±{:.0}°, {:.1} mm noise, {:.0}% of points occluded; {} points in all",
        o.swing_deg,
        o.noise_mm,
        100.0 * o.occlusion,
        present
    );
    d.truth_trial = Some(truth_trial);
    d.truth = Some(truth);
    let raw_path = d.raw_path.clone();
    save(&raw, &raw_path)?;
    Ok(())
}

fn write(d: &mut Demo) -> anyhow::Result<()> {
    let truth_path = d.dir.join("turning_truth.c3d");
    let template_path = d.dir.join("paper14.toml");
    if let Some(t) = &d.truth_trial {
        save(t, &truth_path)?;
    }
    d.template.save(&template_path, true)?;
    println!(
        "   {}  the figure with its true labels",
        truth_path.display()
    );
    println!(
        "   {}  the same points, labels hidden, shuffled every frame",
        d.raw_path.display()
    );
    println!(
        "   {}  the built-in 14-marker template",
        template_path.display()
    );
    Ok(())
}

fn label_paper(d: &mut Demo) -> anyhow::Result<()> {
    let rec = mocap_io::load(&d.raw_path)?;
    let out = paper::label(
        &rec.trial,
        &d.template,
        &PaperOptions {
            seed: d.opts.seed,
            ..PaperOptions::default()
        },
    );
    let out_path = d.dir.join("turning_labelled_paper.c3d");
    let report_path = d.dir.join("turning_labelled_paper.report.json");
    let save_opts = mocap_io::SaveOptions {
        force: true,
        ..Default::default()
    };
    rec.save_as(&out.trial, &out_path, &save_opts)?;
    super::write_output(
        &report_path,
        serde_json::to_string_pretty(&out.report)?.as_bytes(),
        true,
    )?;
    let truth = d.truth.as_ref().context("the figure was not built")?;
    let accuracy = out.accuracy(truth);
    let r = &out.report;
    let secs = r.total_micros as f64 / 1e6;
    let iters: usize = r.per_frame.iter().map(|f| f.iterations).sum();
    println!(
        "   first frame against the template (PSO over the heading), then each frame against the previous one"
    );
    println!(
        "   {} frames in {:.3} s ({:.0} frames/s), {:.1} PSO iterations per frame on average",
        r.frames,
        secs,
        r.frames as f64 / secs.max(1e-9),
        iters as f64 / r.frames.max(1) as f64
    );
    println!(
        "   accuracy against the truth: {:.2}% of points named correctly; {} frames gave a name twice",
        100.0 * accuracy,
        r.frames_with_duplicates
    );
    println!(
        "   {}  labelled; {}  per-frame report",
        out_path.display(),
        report_path.display()
    );
    d.summary.push(format!(
        "paper method: {:.2}% correct, {:.0} frames/s",
        100.0 * accuracy,
        r.frames as f64 / secs.max(1e-9)
    ));
    Ok(())
}

/// Share of the truth's present points that the labelled trial holds under their true name. Both trials carry
/// the template's markers first, in template order; positions went through a float C3D, hence the tolerance.
fn accuracy_against(truth: &Trial, labelled: &Trial, markers: usize) -> f64 {
    let (mut right, mut total) = (0usize, 0usize);
    for f in 0..truth.frames().min(labelled.frames()) {
        for k in 0..markers {
            if let Some(p) = truth.get(f, k) {
                total += 1;
                right += usize::from(labelled.get(f, k).is_some_and(|q| (p - q).norm() < 0.01));
            }
        }
    }
    if total == 0 {
        0.0
    } else {
        right as f64 / total as f64
    }
}

fn label_auto(d: &mut Demo) -> anyhow::Result<()> {
    let rec = mocap_io::load(&d.raw_path)?;
    let (out, report) = label::auto::label(
        &rec.trial,
        &d.template,
        &label::auto::AutoOptions::default(),
    );
    let save_opts = mocap_io::SaveOptions {
        force: true,
        ..Default::default()
    };
    rec.save_as(&out, &d.labelled_path, &save_opts)?;
    let json = serde_json::to_string_pretty(&report)? + "\n";
    super::write_output(&d.report_path, json.as_bytes(), true)?;
    let truth = d.truth_trial.as_ref().context("the figure was not built")?;
    let accuracy = accuracy_against(truth, &out, d.template.markers.len());
    println!(
        "   boot from nothing (any orientation), then tracking with optimal assignment and a \"no label\" option"
    );
    for line in report.summary().lines() {
        println!("   {line}");
    }
    println!(
        "   accuracy against the truth: {:.2}% of points named correctly",
        100.0 * accuracy
    );
    println!(
        "   {}  labelled; {}  quality report",
        d.labelled_path.display(),
        d.report_path.display()
    );
    d.summary.push(format!(
        "robust labeller: {:.2}% correct, {:.0} frames/s",
        100.0 * accuracy,
        report.frames_per_second
    ));
    Ok(())
}

fn fill_gaps(d: &mut Demo) -> anyhow::Result<()> {
    let rec = mocap_io::load(&d.labelled_path)?;
    let mut trial = rec.trial.clone();
    let markers = d.template.markers.len().min(trial.markers());
    let gaps: Vec<(usize, std::ops::Range<usize>)> = (0..markers)
        .flat_map(|m| trial.gaps(m).into_iter().map(move |g| (m, g)))
        .collect();
    let options = fill::Options {
        max_gap_frames: trial.rate_hz.round() as usize,
        segments: super::fill::segments_of(&d.template, &trial),
        ..fill::Options::default()
    };
    let report = fill::fill_gaps(&mut trial, &gaps, &options)?;
    let save_opts = mocap_io::SaveOptions {
        force: true,
        ..Default::default()
    };
    rec.save_as(&trial, &d.filled_path, &save_opts)?;
    // The figure's true positions (before noise and occlusion) know every hidden point, so the fill can be
    // scored too.
    let poses = synthetic::turning_poses(&d.opts);
    let (mut sq, mut n) = (0.0, 0usize);
    for (f, pose) in poses.iter().enumerate().take(trial.frames()) {
        for (k, q) in pose.iter().enumerate().take(markers) {
            if trial.origin(f, k) == trial::Origin::Filled
                && let Some(p) = trial.get(f, k)
            {
                sq += (p - q).norm_squared();
                n += 1;
            }
        }
    }
    let rmse = (n > 0).then(|| (sq / n as f64).sqrt());
    let rmse_text = rmse.map_or("no filled point to score".to_owned(), |r| {
        format!("RMSE {r:.1} mm against the true positions")
    });
    let mut by_method = std::collections::BTreeMap::<&str, usize>::new();
    for g in report
        .gaps
        .iter()
        .filter(|g| g.status == fill::GapStatus::Filled)
    {
        *by_method
            .entry(g.method.map_or("?", |m| m.name()))
            .or_default() += 1;
    }
    let methods: Vec<String> = by_method.iter().map(|(m, c)| format!("{m} {c}")).collect();
    println!(
        "   {} of {} gaps filled ({} points; by method: {}), the rest start or end the trial or are too long",
        report.filled_gaps(),
        report.gaps.len(),
        report.filled_points,
        methods.join(", ")
    );
    println!("   filled points marked as interpolated (residual 0, camera mask 0); {rmse_text}");
    println!("   {}  filled", d.filled_path.display());
    d.summary.push(format!(
        "gap filling: {} points filled, {rmse_text}",
        report.filled_points
    ));
    Ok(())
}

fn view(d: &mut Demo) -> anyhow::Result<()> {
    let rec = mocap_io::load(&d.filled_path)?;
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&d.report_path)
            .with_context(|| format!("reading {}", d.report_path.display()))?,
    )
    .with_context(|| format!("{} is not JSON", d.report_path.display()))?;
    let page_path = d.dir.join("view.html");
    let (html, description) = super::view::page_for(
        &rec.trial,
        "swarmlabel demo: turning figure",
        Some(&d.template),
        Some(&report),
    )?;
    super::write_output(&page_path, html.as_bytes(), true)?;
    println!("   {description}");
    println!(
        "   {}  open it in a browser: drag to rotate, wheel to zoom, space to play",
        page_path.display()
    );
    d.summary.push(format!("viewer: {}", page_path.display()));
    Ok(())
}
