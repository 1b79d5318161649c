//! The command line: `photon-verify <subcommand>`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::accuracy;

/// Verification of photon-kernels.
#[derive(Debug, Parser)]
#[command(name = "photon-verify", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Error against run time: every estimator at equal time against a path-traced
    /// reference, written as an HTML/Markdown report with plots, images and a CSV.
    Report(crate::report::ReportArgs),
    /// Render path-traced references for `report` (the shipped ones live in
    /// verify/references).
    Reference(crate::report::ReferenceArgs),
    /// Render a scene with one estimator: linear EXR, tone-mapped PNG, JSON sidecar.
    Render(crate::commands::RenderArgs),
    /// Radiance along one ray, with its standard error from independent passes (JSON).
    Probe(crate::commands::ProbeArgs),
    /// List the built-in scenes.
    Scenes,
    /// Write a built-in scene as TOML (to stdout, or to --out).
    Export {
        /// The built-in scene.
        name: String,
        /// The file to write.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the accuracy table: every kernel over stiff and extreme regimes against a
    /// 256-bit oracle, as Markdown.
    Accuracy {
        /// Also write the table to this file.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Worker threads (the table does not depend on it).
        #[arg(long, default_value_t = accuracy::Config::default().threads)]
        threads: usize,
        /// Exit with status 1 if any row exceeds its bound.
        #[arg(long)]
        check: bool,
        /// Only kernels whose name contains this (repeatable).
        #[arg(long, value_name = "NAME")]
        kernel: Vec<String>,
    },
}

/// Runs the parsed command line.
#[must_use]
pub fn run(cli: Cli) -> ExitCode {
    let done = |r: Result<(), String>| match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("photon-verify: {e}");
            ExitCode::from(2)
        }
    };
    match cli.command {
        Command::Report(args) => done(crate::report::report(args).map(|index| {
            eprintln!("report written: {}", index.display());
        })),
        Command::Reference(args) => done(crate::report::references(args).map(|_| ())),
        Command::Render(args) => done(crate::commands::render(args)),
        Command::Probe(args) => done(crate::commands::probe(args)),
        Command::Scenes => {
            crate::commands::scenes();
            ExitCode::SUCCESS
        }
        Command::Export { name, out } => done(crate::commands::export(&name, out)),
        Command::Accuracy {
            out,
            threads,
            check,
            kernel,
        } => {
            let cfg = accuracy::Config {
                threads,
                kernels: kernel,
                ..accuracy::Config::default()
            };
            let report = accuracy::evaluate(&cfg);
            let table = report.markdown();
            print!("{table}");
            if let Some(path) = out
                && let Err(e) = std::fs::write(&path, &table)
            {
                eprintln!("photon-verify: cannot write {}: {e}", path.display());
                return ExitCode::from(2);
            }
            let failures = report.failures().count();
            eprintln!(
                "photon-verify accuracy: {} rows, {} over their bound, {:.2} s",
                report.entries.len(),
                failures,
                report.elapsed.as_secs_f64()
            );
            if check && failures > 0 {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            }
        }
    }
}

/// Parses the process arguments and runs.
#[must_use]
pub fn main() -> ExitCode {
    run(Cli::parse())
}
