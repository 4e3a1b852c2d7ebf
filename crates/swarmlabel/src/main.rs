//! `swarmlabel`: names the markers of optical motion capture automatically.
//!
//! The binary is thin: it parses the command line, calls into the library crates and prints. Every error is
//! reported once, on stderr, with its chain of context (`{:#}`), and the exit code is non-zero.

use std::process::ExitCode;

/// mimalloc rather than the system allocator: the labeller makes and drops many short vectors per trial, and
/// glibc's malloc, with the pages it hands back and faults in again, cost it 7–8% of its time (the tennis serve
/// at 20,800 → 22,500 frames/s, dataWithNaNsWithSpaces at 14,300 → 15,500, fastest of 25 runs each).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use clap::{Parser, Subcommand};

mod batch;
mod cmd;

#[derive(Parser)]
#[command(
    name = "swarmlabel",
    version,
    about = "Names the markers of optical motion capture automatically."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a C3D, TRC or TSV file: system, rate, frames, markers, gaps, analog channels, events.
    Info(cmd::info::Args),
    /// Convert between .c3d, .trc and .csv by extension.
    Convert(cmd::convert::Args),
    /// Learn a subject template from a labelled trial.
    Calibrate(cmd::calibrate::Args),
    /// Label the markers of a trial (or many) against a template.
    Label(cmd::label::Args),
    /// Reproduce the paper's experiments.
    #[command(subcommand)]
    Experiment(cmd::experiment::Experiment),
    /// Hide the labels of a labelled trial, label it again and score the result.
    Eval(cmd::eval::Args),
    /// Fill the gaps of labelled trajectories.
    Fill(cmd::fill::Args),
    /// Hide known stretches of trajectories, fill them and measure the error.
    FillEval(cmd::fill_eval::Args),
    /// Write a self-contained HTML page that shows a trial in 3D.
    View(cmd::view::Args),
    /// Run the whole job on a trial the program builds itself.
    Demo(cmd::demo::Args),
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(err) => {
            // A closed pipe (`swarmlabel info x.c3d | head`) is not an error worth reporting.
            if err.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return ExitCode::SUCCESS;
            }
            eprintln!("swarmlabel: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Command::Info(a) => cmd::info::run(a),
        Command::Convert(a) => cmd::convert::run(a),
        Command::Calibrate(a) => cmd::calibrate::run(a),
        Command::Label(a) => cmd::label::run(a),
        Command::Experiment(e) => cmd::experiment::run(e),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Fill(a) => cmd::fill::run(a),
        Command::FillEval(a) => cmd::fill_eval::run(a),
        Command::View(a) => cmd::view::run(a),
        Command::Demo(a) => cmd::demo::run(a),
    }
}
