//! `psps`: the PSPS test bench's command line, a thin layer over the
//! `psps_bench` library: it parses the flags and dispatches to each
//! command's `execute`. Exit codes: see `psps_bench::exit` (0 ok, 1 failure
//! verdict, 2 bad input, 3 internal error).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use psps_bench::{
    bridge, calibrate_cmd, compare, demo_cmd, eval_cmd, exit, judge_cmd, precheck_cmd, run, scan,
    smooth_cmd, sweep,
};

/// Physics-simulation test bench for Parameterized Similar Path Search (PSPS).
///
/// Exit codes: 0 ok; 1 the command ran and the verdict is a failure (`judge`); 2 bad input (a
/// flag, file, line or field, named in the message); 3 internal error.
#[derive(Debug, Parser)]
#[command(name = "psps", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run PSPS on a scene with its oracle; write summary.json, iterations.csv, learned.csv and
    /// the Fig. 3 map (fig3.png, fig3.svg).
    Run(run::RunArgs),
    /// The inner step alone: the smoothest trajectory within delta of a demonstration.
    Smooth(smooth_cmd::SmoothArgs),
    /// Ask a scene's oracle about one trajectory (exit 0 success, 1 failure).
    Judge(judge_cmd::JudgeArgs),
    /// Draw a mouse-like demonstration for a feeding-2d scene from a seed.
    #[command(name = "demo-2d")]
    Demo2d(demo_cmd::DemoArgs),
    /// One rollout of a trajectory in the rice-serving scene: the record's summary (exit 0 valid,
    /// 1 invalid rollout).
    Eval(eval_cmd::EvalArgs),
    /// Safety pre-check of a trajectory before a real-robot run (exit 0 safe, 1 unsafe, 2 bad input).
    #[command(long_about = precheck_cmd::LONG_ABOUT)]
    Precheck(precheck_cmd::PrecheckArgs),
    /// Many runs over a grid of schedules and seeds: parallel, resumable, shardable; one JSON
    /// line per run in DIR/runs.jsonl.
    Sweep(sweep::SweepArgs),
    /// Ground truth: roll out the candidate at each delta of a grid on K seeds with the noise-free
    /// oracle; scan.csv, scan.json (delta* with a bootstrap 90% interval) and Fig. 5. Resumable.
    Scan(scan::ScanArgs),
    /// Combine sweep folders (shards) into summary.csv and figures, one row per schedule.
    Merge(sweep::merge::MergeArgs),
    /// Compare verdicts: a human's against the oracle (re-judged) or against another verdict file.
    Compare(compare::CompareArgs),
    /// Calibration tests of a food preset at the scene's physics settings: angle of repose and
    /// loose bulk density, measured against cited targets; writes calibrate.json, grains.csv
    /// and the heap profile.
    Calibrate(calibrate_cmd::CalibrateArgs),
    /// Turn a NAOqi / ROS joint_states / CSV recording into a demonstration CSV.
    Import(bridge::ImportArgs),
    /// Write a trajectory as a NAOqi Python script, NAOqi JSON, or CSV.
    Export(bridge::ExportArgs),
}

fn dispatch(cli: &Cli) -> anyhow::Result<u8> {
    match &cli.command {
        Command::Run(a) => run::execute(a),
        Command::Smooth(a) => smooth_cmd::execute(a),
        Command::Judge(a) => judge_cmd::execute(a),
        Command::Demo2d(a) => demo_cmd::execute(a),
        Command::Eval(a) => eval_cmd::execute(a),
        Command::Calibrate(a) => calibrate_cmd::execute(a),
        Command::Precheck(a) => precheck_cmd::execute(a),
        Command::Sweep(a) => sweep_cmd(a),
        Command::Scan(a) => scan::execute(a),
        Command::Merge(a) => sweep::merge::merge(a)
            .map(|_| exit::OK)
            .map_err(|e| exit::bad_input(e.to_string())),
        Command::Compare(a) => compare::compare(a).map(|()| exit::OK),
        Command::Import(a) => bridge::import(a).map(|()| exit::OK),
        Command::Export(a) => bridge::export(a).map(|()| exit::OK),
    }
}

fn sweep_cmd(a: &sweep::SweepArgs) -> anyhow::Result<u8> {
    sweep::sweep(a, &sweep::exec::BenchExecutor)
        .map(|r| {
            if !a.list {
                eprintln!(
                    "sweep: done: {} runs in the grid{}, {} skipped (already done), {} run now in {:.1} s{}; rows in {}",
                    r.total,
                    a.shard.map_or(String::new(), |s| format!(" share {s}")),
                    r.skipped,
                    r.ran,
                    r.wall_time_s,
                    if r.repaired_bytes > 0 { ", a partial last line was repaired" } else { "" },
                    a.out.join("runs.jsonl").display()
                );
            }
            if r.errors > 0 { exit::FAILURE } else { exit::OK }
        })
        .map_err(|e| match e {
            sweep::SweepError::Store(sweep::store::StoreError::Io { .. }) => {
                exit::internal("writing the sweep's output", e)
            }
            sweep::SweepError::Truth(e) => e,
            e => exit::bad_input(e.to_string()),
        })
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version print to stdout and succeed; usage errors are bad input.
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() {
                exit::BAD_INPUT
            } else {
                exit::OK
            });
        }
    };
    // A panic is a bug: report it as an internal error, not as Rust's 101.
    match std::panic::catch_unwind(|| dispatch(&cli)) {
        Ok(Ok(code)) => ExitCode::from(code),
        Ok(Err(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit::classify(&e))
        }
        Err(_) => {
            eprintln!("error: internal error (a panic; please report it)");
            ExitCode::from(exit::INTERNAL)
        }
    }
}
