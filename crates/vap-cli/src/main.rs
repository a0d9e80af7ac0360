//! `vap`: the VAP Studio command line (docs/method.md §13).
//!
//! Parses the arguments (clap; usage errors exit with 2), runs one command, prints its output on
//! stdout and, on failure, one line per failed file on stderr, `vap: <file>: <problem>`, and
//! exits with 1. Nothing here panics on user data: every fallible step returns a [`CliError`].

mod args;
mod batch;
mod cli;
mod clone;
mod curvature;
mod decode;
mod dmp;
mod encode;
mod error;
mod escape;
mod example;
mod features;
mod input;
mod manipulability;
mod optimize;
mod output;
mod periodic;
mod progress;
mod reproduce;

use std::process::ExitCode;

use clap::{CommandFactory as _, Parser as _};

use crate::cli::{BasisName, Cli, Command, FitName, ManipulabilityBasis};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => exit_usage(&e),
    };
    if let Err(e) = check_combinations(&cli.command) {
        exit_usage(&e);
    }
    let result = match &cli.command {
        Command::Encode(a) => encode::run(a),
        Command::Compare(a) => encode::compare(a),
        Command::Dmp(a) => dmp::run(a),
        Command::Manipulability(a) => manipulability::run(a).map_err(|e| vec![e]),
        Command::Clone(a) => clone::run(a),
        Command::Curvature(a) => curvature::run(a),
        Command::Optimize(a) => optimize::run(a),
        Command::Reproduce(a) => reproduce::run(a).map_err(|e| vec![e]),
        Command::Features(a) => features::run(a),
        Command::Decode(a) => decode::run(a).map_err(|e| vec![e]),
        Command::Example(a) => example::run(a)
            .map(Option::unwrap_or_default)
            .map_err(|e| vec![e]),
    };
    let result = result.and_then(|text| output::write_stdout(&text).map_err(|e| vec![e]));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(errors) => {
            error::report(&errors);
            ExitCode::FAILURE
        }
    }
}

/// Prints a clap error and exits with its status. Usage errors echo the arguments, which may come
/// from file names (a shell glob): they are printed without colour and with their control
/// characters escaped. Help and version go to stdout as clap writes them.
fn exit_usage(e: &clap::Error) -> ! {
    use std::io::Write as _;
    if !e.use_stderr() {
        e.exit();
    }
    let text = e.render().to_string();
    // Nothing sensible is left to do if stderr itself is gone.
    let _ = std::io::stderr()
        .lock()
        .write_all(output::terminal_text(&text).as_bytes());
    std::process::exit(e.exit_code());
}

/// Usage errors clap cannot see: options that do not go together (exit status 2).
fn check_combinations(command: &Command) -> Result<(), clap::Error> {
    let batch = match command {
        Command::Encode(a) => Some(("encode", &a.files, &a.batch)),
        Command::Dmp(a) => Some(("dmp", &a.files, &a.batch)),
        Command::Curvature(a) => Some(("curvature", &a.files, &a.batch)),
        Command::Features(a) => Some(("features", &a.files, &a.batch)),
        _ => None,
    };
    if let Some((name, files, args)) = batch
        && let Some(msg) = batch::usage_problem(files, args)
    {
        return Err(usage_error(name, &msg));
    }
    if let Command::Curvature(a) = command
        && a.no_series
        && !a.json
        && !a.batch.jsonl
    {
        return Err(usage_error(
            "curvature",
            "--no-series applies only to --json or --jsonl",
        ));
    }
    // δ belongs to N-Bernstein only (the DMP forcing basis has no δ either).
    let (name, delta, nbernstein) = match command {
        Command::Encode(a) => (
            "encode",
            a.basis.delta.is_some(),
            a.basis.basis == BasisName::Nbernstein,
        ),
        Command::Features(a) => {
            if let Some(msg) = features::usage_problem(a) {
                return Err(usage_error("features", &msg));
            }
            (
                "features",
                a.basis.delta.is_some(),
                a.basis.basis == BasisName::Nbernstein,
            )
        }
        Command::Manipulability(a) => (
            "manipulability",
            a.delta.is_some(),
            a.basis == ManipulabilityBasis::Nbernstein,
        ),
        Command::Curvature(a) => (
            "curvature",
            a.basis.delta.is_some(),
            a.basis.basis == BasisName::Nbernstein,
        ),
        Command::Clone(a) => (
            "clone",
            a.basis.delta.is_some(),
            a.basis.basis == BasisName::Nbernstein,
        ),
        Command::Optimize(a) => (
            "optimize",
            a.delta.is_some(),
            BasisName::from(a.basis) == BasisName::Nbernstein,
        ),
        Command::Compare(_)
        | Command::Dmp(_)
        | Command::Example(_)
        | Command::Reproduce(_)
        | Command::Decode(_) => {
            return Ok(());
        }
    };
    let basis_args = match command {
        Command::Encode(a) => Some(&a.basis),
        Command::Features(a) => Some(&a.basis),
        Command::Curvature(a) => Some(&a.basis),
        Command::Clone(a) => Some(&a.basis),
        _ => None,
    };
    if let Some(b) = basis_args
        && b.fit == FitName::Near
        && b.basis == BasisName::Power
    {
        return Err(usage_error(
            name,
            "--fit near needs --basis nbernstein or bernstein (the power basis has no points on the path)",
        ));
    }
    if delta && !nbernstein {
        return Err(usage_error(
            name,
            "--delta applies only to --basis nbernstein",
        ));
    }
    Ok(())
}

/// A usage error of subcommand `name`, with its usage line.
fn usage_error(name: &str, msg: &str) -> clap::Error {
    let mut cmd = Cli::command();
    cmd.build();
    let sub = cmd.find_subcommand_mut(name).map(std::mem::take);
    let kind = clap::error::ErrorKind::ArgumentConflict;
    sub.map_or_else(
        || Cli::command().error(kind, msg),
        |mut s| s.error(kind, msg),
    )
}
