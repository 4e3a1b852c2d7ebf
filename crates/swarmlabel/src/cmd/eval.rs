//! `swarmlabel eval`: hide the names of labelled trials, label them again, and score the result.
//!
//! Every combination of the given files, methods, protocols, rotations and seeds is one run; the runs go one
//! after the other (so frames per second are single-core figures) and are printed as one markdown table — the
//! README's results table is this command's output. With `--json` the last stdout line is a JSON object: one
//! run's scores, or for several runs their means plus every run under `runs` (and, with several seeds, the
//! per-seed means and their spread: a single seed's accuracy moves by points from seed to seed).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use eval::{CorruptOptions, Evaluation, InputForm, Method, Protocol, Rotate};
use label::calibration::{CalibrateOptions, calibrate};
use label::template::Template;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProtocolArg {
    Clean,
    Soma,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RotateArg {
    None,
    Yaw,
    So3,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InputArg {
    Tracklets,
    Points,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    Auto,
    Paper,
}

#[derive(clap::Args)]
pub struct Args {
    /// Labelled trials whose names are the ground truth (.c3d, .trc, .csv, .tsv).
    #[arg(required = true)]
    pub ground_truth: Vec<PathBuf>,
    /// Template to label against (`swarmlabel calibrate`, or `builtin:NAME`); without it each trial is
    /// calibrated from itself.
    #[arg(long)]
    pub template: Option<String>,
    /// Read the ground truth's marker TRIAL as the template's TEMPLATE (`TRIAL=TEMPLATE`, comma-separated): for a
    /// lab that named a marker one way in the static trial the template came from and another way in the motion
    /// trial. Without it, a truth name the template lacks counts as "no name", so naming that point is an error.
    #[arg(long, value_name = "TRIAL=TEMPLATE", value_delimiter = ',', value_parser = parse_rename)]
    pub rename: Vec<Rename>,
    /// Corruption protocol(s), comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "clean")]
    pub protocol: Vec<ProtocolArg>,
    /// Rotation(s) of the whole trial, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "none")]
    pub rotate: Vec<RotateArg>,
    /// What the labeller receives: fragments or per-frame points.
    #[arg(long, value_enum, default_value_t = InputArg::Tracklets)]
    pub input: InputArg,
    /// Labelling method(s), comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "auto")]
    pub method: Vec<MethodArg>,
    /// Seed(s) of the corruption: one (`7`), a comma-separated list (`1,2,3`), inclusive ranges (`1-5`) or both
    /// (`1-3,8`). With several seeds every run is repeated per seed: the per-run table gets a seed column, --wide
    /// cells are means over seeds with extra "sd over seeds" and "lowest trial (any seed)" rows, --json adds
    /// per-seed means and their standard deviation, and --sweep averages each point over the seeds.
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds, default_value = "1")]
    pub seed: Seeds,
    /// End with one JSON line of the scores.
    #[arg(long)]
    pub json: bool,
    /// Instead of one table, sweep one kind of corruption over several levels (soma protocol, the other kinds
    /// switched off, the first --rotate) and draw accuracy against the level for each method with --plot. With
    /// several --seed, each point is the mean over the trials of each trial's mean over the seeds.
    #[arg(long, value_enum)]
    pub sweep: Option<SweepArg>,
    /// Print one row per trial and one column per method and corruption (accuracy %, with mean, lowest and
    /// mean F1 rows) instead of one row per run: the README's results table. With several seeds each cell is
    /// the mean over the seeds.
    #[arg(long, conflicts_with = "sweep")]
    pub wide: bool,
    /// With --sweep: the figure (.svg or .png).
    #[arg(long, requires = "sweep")]
    pub plot: Option<PathBuf>,
}

/// What `--sweep` varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SweepArg {
    /// Markers occluded per frame at most: 0, 1, 2, 3, 5, 8.
    Occluded,
    /// Ghost points per frame at most: 0, 1, 2, 3, 5, 8.
    Ghosts,
    /// Extra fragment breaks per trial: 0, 25, 50, 100, 200, 400.
    Breaks,
}

impl SweepArg {
    fn levels(self) -> &'static [usize] {
        match self {
            SweepArg::Occluded | SweepArg::Ghosts => &[0, 1, 2, 3, 5, 8],
            SweepArg::Breaks => &[0, 25, 50, 100, 200, 400],
        }
    }

    fn axis(self) -> &'static str {
        match self {
            SweepArg::Occluded => "markers occluded per frame (at most)",
            SweepArg::Ghosts => "ghost points per frame (at most)",
            SweepArg::Breaks => "extra fragment breaks per trial",
        }
    }

    fn apply(self, options: &mut CorruptOptions, level: usize) {
        match self {
            SweepArg::Occluded => options.max_occluded = level,
            SweepArg::Ghosts => options.max_ghosts = level,
            SweepArg::Breaks => options.breaks = level,
        }
    }
}

/// One `--rename`: a ground-truth marker name read as a template marker name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rename {
    pub trial: String,
    pub template: String,
}

fn parse_rename(text: &str) -> Result<Rename, String> {
    match text.split_once('=') {
        Some((a, b)) if !a.trim().is_empty() && !b.trim().is_empty() => Ok(Rename {
            trial: a.trim().to_owned(),
            template: b.trim().to_owned(),
        }),
        _ => Err(format!(
            "`{text}` is not a rename (write TRIAL=TEMPLATE, e.g. LD1M0=LD1M)"
        )),
    }
}

/// Applies one `--rename` to one ground truth and says how many trajectories it renamed. A name is matched
/// without its `subject:` prefix, which the new name keeps. Refuses a rename onto a name the trial also has: two trajectories would share
/// one truth.
fn apply_rename(trial: &mut trial::Trial, r: &Rename, path: &Path) -> anyhow::Result<usize> {
    let bare = |l: &str| l.rsplit(':').next().unwrap_or(l).to_owned();
    let has = |name: &str| trial.labels.iter().any(|l| bare(l) == name);
    if has(&r.trial) && has(&r.template) {
        anyhow::bail!(
            "--rename {}={}: {} already has a marker named {}",
            r.trial,
            r.template,
            path.display(),
            r.template
        );
    }
    let mut n = 0;
    for l in trial.labels.iter_mut() {
        if bare(l) == r.trial {
            // The subject prefix stays: a template calibrated from this trial keeps one subject.
            *l = match l.rsplit_once(':') {
                Some((subject, _)) => format!("{subject}:{}", r.template),
                None => r.template.clone(),
            };
            n += 1;
        }
    }
    Ok(n)
}

/// The corruption seeds of `--seed`, in the order given, each once.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Seeds(pub Vec<u64>);

/// More seeds than anyone would wait for; a typo like `1-10000` is refused instead of running for days.
const MAX_SEEDS: usize = 1000;

impl Seeds {
    fn several(&self) -> bool {
        self.0.len() > 1
    }

    /// `1` or `1,2,3`, for titles.
    fn list(&self) -> String {
        let items: Vec<String> = self.0.iter().map(u64::to_string).collect();
        items.join(",")
    }
}

/// Parses `7`, `1,2,3`, `1-5` or `1-3,8` (ranges inclusive). Refuses empty items, backward ranges, repeats
/// (a seed counted twice would shrink the spread over seeds) and more than [`MAX_SEEDS`] seeds.
fn parse_seeds(text: &str) -> Result<Seeds, String> {
    let number = |s: &str| {
        s.trim().parse::<u64>().map_err(|_| {
            format!(
                "`{}` is not a seed (a whole number from 0 to {})",
                s.trim(),
                u64::MAX
            )
        })
    };
    let mut seeds: Vec<u64> = Vec::new();
    for item in text.split(',') {
        let item = item.trim();
        if item.is_empty() {
            return Err("empty item in the seed list (write e.g. `1,2,3` or `1-5`)".into());
        }
        let (start, end) = match item.split_once('-') {
            Some((a, b)) => (number(a)?, number(b)?),
            None => {
                let n = number(item)?;
                (n, n)
            }
        };
        if start > end {
            return Err(format!(
                "the range `{item}` runs backwards (write `{end}-{start}`)"
            ));
        }
        if end - start >= MAX_SEEDS as u64 || seeds.len() + ((end - start) as usize) >= MAX_SEEDS {
            return Err(format!("more than {MAX_SEEDS} seeds"));
        }
        for seed in start..=end {
            if seeds.contains(&seed) {
                return Err(format!("seed {seed} is given twice"));
            }
            seeds.push(seed);
        }
    }
    Ok(Seeds(seeds))
}

/// Mean of some values; 0 for none.
fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// Sample standard deviation (n - 1 in the denominator: the seeds are a sample of all seeds); 0 for fewer than
/// two values.
fn sd(values: &[f64]) -> f64 {
    if values.len() < 2 {
        return 0.0;
    }
    let m = mean(values);
    let squares: f64 = values.iter().map(|v| (v - m) * (v - m)).sum();
    (squares / (values.len() - 1) as f64).sqrt()
}

fn protocol_of(p: ProtocolArg) -> Protocol {
    match p {
        ProtocolArg::Clean => Protocol::Clean,
        ProtocolArg::Soma => Protocol::Soma,
    }
}

fn rotate_of(r: RotateArg) -> Rotate {
    match r {
        RotateArg::None => Rotate::None,
        RotateArg::Yaw => Rotate::Yaw,
        RotateArg::So3 => Rotate::So3,
    }
}

fn method_of(m: MethodArg) -> Method {
    match m {
        MethodArg::Auto => Method::Auto,
        MethodArg::Paper => Method::Paper,
    }
}

fn display_name(path: &Path) -> String {
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    // The shared data's names are `<source>--<path with / as __>`: the file name at the end of the path is
    // what identifies the trial.
    let path_part = name.rsplit("--").next().unwrap_or(&name);
    path_part
        .rsplit("__")
        .next()
        .unwrap_or(path_part)
        .to_string()
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let fixed: Option<Template> = match &args.template {
        Some(spec) => Some(match spec.strip_prefix("builtin:") {
            Some(name) => Template::builtin(name)
                .with_context(|| format!("no built-in marker set `{name}`"))?,
            None => Template::load(spec).with_context(|| format!("reading template {spec}"))?,
        }),
        None => None,
    };
    let input = match args.input {
        InputArg::Tracklets => InputForm::Tracklets,
        InputArg::Points => InputForm::Points,
    };
    let mut trials = Vec::new();
    let mut renamed = vec![0usize; args.rename.len()];
    for path in &args.ground_truth {
        let mut rec = mocap_io::load(path)?;
        for (n, r) in renamed.iter_mut().zip(&args.rename) {
            *n += apply_rename(&mut rec.trial, r, path)?;
        }
        let template = match &fixed {
            Some(t) => t.clone(),
            None => calibrate(&rec.trial, &CalibrateOptions::default())
                .with_context(|| format!("calibrating from {}", path.display()))?,
        };
        trials.push((path, rec, template));
    }
    for (r, &n) in args.rename.iter().zip(&renamed) {
        // A rename that changes nothing, or points at a name the template lacks, is a typo that would
        // otherwise go unnoticed.
        if n == 0 {
            anyhow::bail!(
                "--rename {}={}: no trial has a marker named {}",
                r.trial,
                r.template,
                r.trial
            );
        }
        if let Some(t) = &fixed
            && !t.marker_names().any(|m| m == r.template)
        {
            anyhow::bail!(
                "--rename {}={}: the template has no marker named {}",
                r.trial,
                r.template,
                r.template
            );
        }
    }
    if let Some(sweep) = args.sweep {
        return run_sweep(&args, sweep, input, &trials);
    }
    let mut rows: Vec<(String, Evaluation)> = Vec::new();
    for (path, rec, template) in &trials {
        for &method in &args.method {
            for &protocol in &args.protocol {
                for &rotate in &args.rotate {
                    // The seed varies fastest, so one configuration's seeds sit together in the per-run table.
                    for &seed in &args.seed.0 {
                        let options = CorruptOptions {
                            protocol: protocol_of(protocol),
                            rotate: rotate_of(rotate),
                            input,
                            seed,
                            up: template.up,
                            ..CorruptOptions::default()
                        };
                        let method = method_of(method);
                        let e = eval::evaluate(&rec.trial, template, method, &options);
                        let seed_note = if args.seed.several() {
                            format!(" seed {seed}")
                        } else {
                            String::new()
                        };
                        eprintln!(
                            "{}: {:?} {:?}/{:?}{seed_note}: accuracy {:.4}, F1 {:.4}, {:.0} frames/s",
                            display_name(path),
                            method,
                            e.protocol,
                            e.rotate,
                            e.scores.accuracy,
                            e.scores.f1,
                            e.frames_per_second
                        );
                        rows.push((display_name(path), e));
                    }
                }
            }
        }
    }
    if args.wide {
        print_wide(&rows, &args.seed);
    } else {
        print_long(&rows, &args.seed);
    }
    if args.json {
        let line = if rows.len() == 1 {
            serde_json::to_string(&rows[0].1)?
        } else {
            let k = rows.len().max(1) as f64;
            let frames: usize = rows.iter().map(|r| r.1.frames).sum();
            let seconds: f64 = rows.iter().map(|r| r.1.seconds).sum();
            let runs: Vec<serde_json::Value> = rows
                .iter()
                .map(|(name, e)| {
                    let mut v = serde_json::to_value(e).unwrap_or_default();
                    if let Some(o) = v.as_object_mut() {
                        o.insert("trial".into(), name.clone().into());
                    }
                    v
                })
                .collect();
            let mut summary = serde_json::json!({
                "accuracy": rows.iter().map(|r| r.1.scores.accuracy).sum::<f64>() / k,
                "min_accuracy": rows.iter().map(|r| r.1.scores.accuracy).fold(f64::INFINITY, f64::min),
                "f1": rows.iter().map(|r| r.1.scores.f1).sum::<f64>() / k,
                "frames": frames,
                "frames_per_second": if seconds > 0.0 { frames as f64 / seconds } else { 0.0 },
                "runs": runs,
            });
            if args.seed.several()
                && let Some(o) = summary.as_object_mut()
            {
                // Every seed has the same runs, so the mean of the per-seed means is `accuracy` above.
                let by_seed = |score: &dyn Fn(&Evaluation) -> f64| -> Vec<f64> {
                    args.seed
                        .0
                        .iter()
                        .map(|&seed| {
                            let values: Vec<f64> = rows
                                .iter()
                                .filter(|r| r.1.seed == seed)
                                .map(|r| score(&r.1))
                                .collect();
                            mean(&values)
                        })
                        .collect()
                };
                let accuracy = by_seed(&|e| e.scores.accuracy);
                let f1 = by_seed(&|e| e.scores.f1);
                o.insert("seeds".into(), serde_json::json!(args.seed.0));
                o.insert("accuracy_sd_over_seeds".into(), sd(&accuracy).into());
                o.insert("f1_sd_over_seeds".into(), sd(&f1).into());
                o.insert("accuracy_by_seed".into(), serde_json::json!(accuracy));
                o.insert("f1_by_seed".into(), serde_json::json!(f1));
            }
            serde_json::to_string(&summary)?
        };
        println!("{line}");
    }
    Ok(ExitCode::SUCCESS)
}

/// `--sweep`: mean accuracy over the trials at each level of one corruption, per method; a table, the figure,
/// and with --json the curves as the last line.
fn run_sweep(
    args: &Args,
    sweep: SweepArg,
    input: InputForm,
    trials: &[(&PathBuf, mocap_io::Recording, Template)],
) -> anyhow::Result<ExitCode> {
    let rotate = rotate_of(args.rotate.first().copied().unwrap_or(RotateArg::None));
    let mut series = Vec::new();
    println!(
        "| method | {} | mean accuracy % | lowest % | mean F1 % |",
        sweep.axis()
    );
    println!("|---|---:|---:|---:|---:|");
    for &m in &args.method {
        let method = method_of(m);
        let name = format!("{method:?}").to_lowercase();
        let mut points = Vec::new();
        for &level in sweep.levels() {
            let mut options = CorruptOptions {
                protocol: Protocol::Soma,
                rotate,
                input,
                ..CorruptOptions::default()
            };
            // Only the swept kind varies: the others are switched off so the curve shows that kind alone.
            options.max_occluded = 0;
            options.max_ghosts = 0;
            options.breaks = 0;
            sweep.apply(&mut options, level);
            // Each trial's (accuracy, F1), averaged over the seeds.
            let scores: Vec<(f64, f64)> = trials
                .iter()
                .map(|(_, rec, template)| {
                    let runs: Vec<(f64, f64)> = args
                        .seed
                        .0
                        .iter()
                        .map(|&seed| {
                            let o = CorruptOptions {
                                up: template.up,
                                seed,
                                ..options.clone()
                            };
                            let e = eval::evaluate(&rec.trial, template, method, &o);
                            (e.scores.accuracy, e.scores.f1)
                        })
                        .collect();
                    let accuracy: Vec<f64> = runs.iter().map(|r| r.0).collect();
                    let f1: Vec<f64> = runs.iter().map(|r| r.1).collect();
                    (mean(&accuracy), mean(&f1))
                })
                .collect();
            let k = scores.len().max(1) as f64;
            let accuracy = scores.iter().map(|s| s.0).sum::<f64>() / k;
            let lowest = scores.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
            let f1 = scores.iter().map(|s| s.1).sum::<f64>() / k;
            eprintln!("{name} at {level}: accuracy {accuracy:.4}");
            println!(
                "| {name} | {level} | {:.2} | {:.2} | {:.2} |",
                100.0 * accuracy,
                100.0 * lowest,
                100.0 * f1
            );
            points.push((level as f64, accuracy));
        }
        series.push(plot::accuracy::Series { name, points });
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "accuracy against corruption ({} trial(s), seed{} {})",
            trials.len(),
            if args.seed.several() { "s" } else { "" },
            args.seed.list()
        );
        plot::accuracy::accuracy_curves(path, &title, sweep.axis(), &series)
            .with_context(|| format!("drawing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    if args.json {
        let curves: serde_json::Map<String, serde_json::Value> = series
            .iter()
            .map(|s| (s.name.clone(), serde_json::json!(s.points)))
            .collect();
        println!(
            "{}",
            if args.seed.several() {
                serde_json::json!({
                    "sweep": format!("{sweep:?}").to_lowercase(),
                    "curves": curves,
                    "seeds": args.seed.0,
                })
            } else {
                serde_json::json!({ "sweep": format!("{sweep:?}").to_lowercase(), "curves": curves })
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// What a run's corruption is called in a table: `soma + yaw`, `clean (points)`.
fn corruption_name(e: &Evaluation) -> String {
    let mut protocol = format!("{:?}", e.protocol).to_lowercase();
    if e.rotate != Rotate::None {
        protocol.push_str(&format!(" + {:?}", e.rotate).to_lowercase());
    }
    if e.input == InputForm::Points {
        protocol.push_str(" (points)");
    }
    protocol
}

/// One row per run; with several seeds a seed column tells a configuration's runs apart.
fn print_long(rows: &[(String, Evaluation)], seeds: &Seeds) {
    let (seed_head, seed_rule) = if seeds.several() {
        (" seed |", "---:|")
    } else {
        ("", "")
    };
    println!(
        "| trial | protocol | method |{seed_head} markers | frames | accuracy % | F1 % | tracklets % | frames/s |"
    );
    println!("|---|---|---|{seed_rule}---:|---:|---:|---:|---:|---:|");
    for (name, e) in rows {
        let seed = if seeds.several() {
            format!(" {} |", e.seed)
        } else {
            String::new()
        };
        println!(
            "| {name} | {} | {} |{seed} {} | {} | {:.2} | {:.2} | {:.1} | {:.0} |",
            corruption_name(e),
            format!("{:?}", e.method).to_lowercase(),
            e.markers,
            e.frames,
            100.0 * e.scores.accuracy,
            100.0 * e.scores.f1,
            100.0 * e.scores.tracklet_accuracy,
            e.frames_per_second
        );
    }
}

/// One row per trial, one column per (method, corruption); each cell is the trial's accuracy, its mean over the
/// seeds. Then per column: the mean accuracy over all its runs; with several seeds the standard deviation over
/// the seeds of that mean (each seed's mean over the trials); the lowest cell; with several seeds the lowest
/// single run; the mean F1; and the frames per second over all its runs.
fn print_wide(rows: &[(String, Evaluation)], seeds: &Seeds) {
    let column_name = |e: &Evaluation| {
        format!(
            "{} {}",
            format!("{:?}", e.method).to_lowercase(),
            corruption_name(e)
        )
    };
    let mut columns: Vec<String> = Vec::new();
    let mut trials: Vec<(String, usize, usize)> = Vec::new();
    // (trial, column) of each run, as indices into `trials` and `columns`.
    let mut place: Vec<(usize, usize)> = Vec::new();
    for (name, e) in rows {
        let c = column_name(e);
        let column = columns.iter().position(|x| *x == c).unwrap_or_else(|| {
            columns.push(c);
            columns.len() - 1
        });
        let trial = trials.iter().position(|t| &t.0 == name).unwrap_or_else(|| {
            trials.push((name.clone(), e.markers, e.frames));
            trials.len() - 1
        });
        place.push((trial, column));
    }
    // The runs of one column, of one trial if given.
    let runs = |trial: Option<usize>, column: usize| -> Vec<&Evaluation> {
        rows.iter()
            .zip(&place)
            .filter(|(_, p)| p.1 == column && trial.is_none_or(|t| t == p.0))
            .map(|((_, e), _)| e)
            .collect()
    };
    let accuracies =
        |es: &[&Evaluation]| -> Vec<f64> { es.iter().map(|e| e.scores.accuracy).collect() };
    let cell = |trial: usize, column: usize| -> Option<f64> {
        let es = runs(Some(trial), column);
        (!es.is_empty()).then(|| mean(&accuracies(&es)))
    };
    println!("| trial | markers | frames | {} |", columns.join(" | "));
    println!("|---|---:|---:|{}", "---:|".repeat(columns.len()));
    for (t, (name, markers, frames)) in trials.iter().enumerate() {
        let cells: Vec<String> = (0..columns.len())
            .map(|c| cell(t, c).map_or("".into(), |a| format!("{:.2}", 100.0 * a)))
            .collect();
        println!("| {name} | {markers} | {frames} | {} |", cells.join(" | "));
    }
    let summary = |label: &str, f: &dyn Fn(usize, &[&Evaluation]) -> String| {
        let cells: Vec<String> = (0..columns.len()).map(|c| f(c, &runs(None, c))).collect();
        println!("| **{label}** | | | {} |", cells.join(" | "));
    };
    let lowest = |values: &[f64]| values.iter().copied().fold(f64::INFINITY, f64::min);
    summary("mean accuracy %", &|_, es| {
        format!("{:.2}", 100.0 * mean(&accuracies(es)))
    });
    if seeds.several() {
        summary("sd over seeds %", &|_, es| {
            let by_seed: Vec<f64> = seeds
                .0
                .iter()
                .map(|&seed| {
                    let of_seed: Vec<&Evaluation> =
                        es.iter().copied().filter(|e| e.seed == seed).collect();
                    mean(&accuracies(&of_seed))
                })
                .collect();
            format!("{:.2}", 100.0 * sd(&by_seed))
        });
    }
    summary("lowest accuracy %", &|c, _| {
        let cells: Vec<f64> = (0..trials.len()).filter_map(|t| cell(t, c)).collect();
        format!("{:.2}", 100.0 * lowest(&cells))
    });
    if seeds.several() {
        summary("lowest trial (any seed) %", &|_, es| {
            format!("{:.2}", 100.0 * lowest(&accuracies(es)))
        });
    }
    summary("mean F1 %", &|_, es| {
        let f1: Vec<f64> = es.iter().map(|e| e.scores.f1).collect();
        format!("{:.2}", 100.0 * mean(&f1))
    });
    summary("frames/s", &|_, es| {
        let frames: usize = es.iter().map(|e| e.frames).sum();
        let seconds: f64 = es.iter().map(|e| e.seconds).sum();
        format!(
            "{:.0}",
            if seconds > 0.0 {
                frames as f64 / seconds
            } else {
                0.0
            }
        )
    });
}
