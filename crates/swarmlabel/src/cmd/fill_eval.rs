//! `swarmlabel fill-eval`: hide known stretches of a trial's trajectories, fill them, measure the error.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use fill::eval::{EvalOptions, EvalReport, MethodScore};
use fill::{Method, Options};
use serde_json::json;

#[derive(clap::Args)]
pub struct Args {
    /// A labelled trial (.c3d, .trc, .csv, .tsv).
    pub file: PathBuf,
    /// Seed of the stretches drawn.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// How many stretches to hide.
    #[arg(long, default_value_t = 30)]
    pub gaps: usize,
    /// Shortest and longest stretch, seconds.
    #[arg(long, default_value_t = 0.1)]
    pub min_gap: f64,
    #[arg(long, default_value_t = 1.0)]
    pub max_gap: f64,
    /// A template (TOML) whose segments give the rigid-body groups.
    #[arg(long)]
    pub template: Option<PathBuf>,
    /// End with one JSON line of the figures.
    #[arg(long)]
    pub json: bool,
    /// List every hidden stretch: auto's method, its expected and measured error, each method's error.
    #[arg(long, short)]
    pub verbose: bool,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if !(args.min_gap > 0.0 && args.max_gap >= args.min_gap) {
        bail!(
            "need 0 < --min-gap <= --max-gap (got {} and {})",
            args.min_gap,
            args.max_gap
        );
    }
    let recording = mocap_io::load(&args.file)?;
    // Anonymous trajectories (ghosts, unlabelled fragments) are not what anyone fills; score the markers.
    let labelled: Vec<usize> = (0..recording.trial.markers())
        .filter(|&m| !is_anonymous(&recording.trial.labels[m]))
        .collect();
    let trial = recording.trial.select(&labelled);
    let template = match &args.template {
        Some(p) => Some(
            label::template::Template::load(p)
                .with_context(|| format!("reading {}", p.display()))?,
        ),
        None => None,
    };
    let fill_options = Options {
        segments: template
            .map(|t| super::fill::segments_of(&t, &trial))
            .unwrap_or_default(),
        ..Options::default()
    };
    let options = EvalOptions {
        seed: args.seed,
        gaps: args.gaps,
        min_seconds: args.min_gap,
        max_seconds: args.max_gap,
        ..EvalOptions::default()
    };
    let report = fill::eval::evaluate(&trial, &options, &fill_options)?;
    let mut out = std::io::stdout().lock();
    print_table(&mut out, &args, &report)?;
    if args.verbose {
        print_gaps(&mut out, &report)?;
    }
    if args.json {
        writeln!(out, "{}", summary_json(&args, &report))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Names the labeller and vendors give unidentified trajectories: `*12` (Vicon), `U7`, or nothing.
pub(crate) fn is_anonymous(label: &str) -> bool {
    let l = label.rsplit(':').next().unwrap_or(label).trim();
    l.is_empty()
        || l.starts_with('*')
        || (l.len() > 1 && l.starts_with(['U', 'u']) && l[1..].chars().all(|c| c.is_ascii_digit()))
}

fn fmt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"))
}

fn print_table(out: &mut dyn Write, args: &Args, report: &EvalReport) -> std::io::Result<()> {
    writeln!(
        out,
        "{}: {} stretches hidden ({} of at least 0.5 s), seed {}",
        args.file.display(),
        report.hidden.len(),
        report.long_gaps,
        report.seed
    )?;
    writeln!(
        out,
        "{:<8} {:>7} {:>9} {:>14} {:>10} {:>13}",
        "method", "filled", "rmse mm", "mean gap rmse", "max mm", "long rmse mm"
    )?;
    for m in &report.methods {
        writeln!(
            out,
            "{:<8} {:>7} {:>9} {:>14} {:>10} {:>13}",
            m.method,
            format!("{}/{}", m.filled_gaps, report.hidden.len()),
            fmt(m.rmse_mm),
            fmt(m.mean_gap_rmse_mm),
            fmt(m.max_error_mm),
            fmt(m.long_rmse_mm)
        )?;
    }
    let chosen: Vec<String> = auto_choices(report)
        .map(|(m, count)| format!("{m} {count}"))
        .collect();
    writeln!(out, "auto chose: {}", chosen.join(", "))?;
    let (expected, actual) = expected_and_actual(report);
    writeln!(
        out,
        "auto's expected rmse (mean over stretches) {} mm, measured {} mm",
        fmt(expected),
        fmt(actual)
    )
}

fn print_gaps(out: &mut dyn Write, report: &EvalReport) -> std::io::Result<()> {
    write!(
        out,
        "{:<16} {:>11} {:>6} {:>8} {:>9} {:>9}",
        "marker", "frames", "s", "auto", "expected", "measured"
    )?;
    for m in report.methods.iter().skip(1) {
        write!(out, " {:>8}", m.method)?;
    }
    writeln!(out)?;
    let auto = &report.methods[0];
    for (i, g) in report.hidden.iter().enumerate() {
        let chosen = report.auto_methods[i].map_or("-", |m| m.name());
        write!(
            out,
            "{:<16} {:>11} {:>6.2} {:>8} {:>9} {:>9}",
            g.marker,
            format!("{}..{}", g.start_frame, g.end_frame),
            g.seconds,
            chosen,
            fmt(report.auto_expected_rmse_mm[i]),
            fmt(auto.gap_rmse_mm[i])
        )?;
        for m in report.methods.iter().skip(1) {
            write!(out, " {:>8}", fmt(m.gap_rmse_mm[i]))?;
        }
        writeln!(out)?;
    }
    Ok(())
}

/// How many gaps `auto` gave each method, in [`Method::ALL`] order.
fn auto_choices(report: &EvalReport) -> impl Iterator<Item = (Method, usize)> + '_ {
    Method::ALL.iter().map(|m| {
        let count = report
            .auto_methods
            .iter()
            .filter(|c| **c == Some(*m))
            .count();
        (*m, count)
    })
}
/// Mean over the stretches that have both of auto's expected RMSE and the RMSE actually measured.
fn expected_and_actual(report: &EvalReport) -> (Option<f64>, Option<f64>) {
    let Some(auto) = report.methods.iter().find(|m| m.method == "auto") else {
        return (None, None);
    };
    let pairs: Vec<(f64, f64)> = report
        .auto_expected_rmse_mm
        .iter()
        .zip(&auto.gap_rmse_mm)
        .filter_map(|(e, a)| Some(((*e)?, (*a)?)))
        .collect();
    if pairs.is_empty() {
        return (None, None);
    }
    let n = pairs.len() as f64;
    (
        Some(pairs.iter().map(|p| p.0).sum::<f64>() / n),
        Some(pairs.iter().map(|p| p.1).sum::<f64>() / n),
    )
}

fn method_json(m: &MethodScore) -> serde_json::Value {
    json!({
        "filled_gaps": m.filled_gaps,
        "rmse_mm": m.rmse_mm,
        "mean_gap_rmse_mm": m.mean_gap_rmse_mm,
        "max_error_mm": m.max_error_mm,
        "long_rmse_mm": m.long_rmse_mm,
        "long_gaps_filled": m.long_gaps_filled,
    })
}

fn summary_json(args: &Args, report: &EvalReport) -> serde_json::Value {
    let auto = report.methods.iter().find(|m| m.method == "auto");
    let spline = report.methods.iter().find(|m| m.method == "spline");
    let methods: serde_json::Map<String, serde_json::Value> = report
        .methods
        .iter()
        .map(|m| (m.method.clone(), method_json(m)))
        .collect();
    let chosen: serde_json::Map<String, serde_json::Value> = auto_choices(report)
        .map(|(m, count)| (m.name().to_string(), json!(count)))
        .collect();
    let (expected, actual) = expected_and_actual(report);
    json!({
        "file": args.file.display().to_string(),
        "seed": report.seed,
        "gaps": report.hidden.len(),
        "long_gaps": report.long_gaps,
        "filled_gaps": auto.map(|a| a.filled_gaps),
        "rmse_mm": auto.and_then(|a| a.rmse_mm),
        "mean_gap_rmse_mm": auto.and_then(|a| a.mean_gap_rmse_mm),
        "max_error_mm": auto.and_then(|a| a.max_error_mm),
        "long_rmse_mm": auto.and_then(|a| a.long_rmse_mm),
        "spline_long_rmse_mm": spline.and_then(|s| s.long_rmse_mm),
        "auto_chose": chosen,
        "expected_rmse_mm": expected,
        "measured_rmse_mm": actual,
        "methods": methods,
    })
}
