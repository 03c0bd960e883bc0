//! The command line: parsing (clap), file handling and printing.
//!
//! Only this module knows about paths, clap and exit codes; the library
//! takes and returns values. Each subcommand is a file with its `Args`
//! (clap derive) and its `run`.

use clap::{Parser, Subcommand};

/// A line on stderr. A closed or full stderr is ignored: it is where
/// errors would go, so there is nowhere left to report it (and `eprintln!`
/// would panic).
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

mod args;
mod count;
mod draw;
mod export;
mod import;
mod info;
mod modes;
mod push;
mod respond;
mod settle;
mod solve;
mod study;
mod tradeoff;
mod util;

/// isopile: granular piles, their isostaticity and their response.
#[derive(Parser, Debug)]
#[command(name = "isopile", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Settle a pile under gravity with the DEM and write it as a pile file.
    #[command(allow_negative_numbers = true)]
    Settle(settle::Args),
    /// Validate pile files and summarize them (N, L, k_n, procedure, z).
    #[command(allow_negative_numbers = true)]
    Info(info::Args),
    /// Import a pile made elsewhere (LAMMPS dump or data file, CSV).
    #[command(allow_negative_numbers = true)]
    Import(import::Args),
    /// Solve the static response of a pile to the push of a floor disk.
    #[command(allow_negative_numbers = true)]
    Respond(respond::Args),
    /// Push a floor disk slowly in MD and compare with the linear solve.
    #[command(allow_negative_numbers = true)]
    Push(push::Args),
    /// Export a pile, its stiffness system (Matrix Market) or its response (VTK).
    #[command(allow_negative_numbers = true)]
    Export(export::Args),
    /// What accuracy costs in time: direct, CG and MD solves of one response.
    #[command(allow_negative_numbers = true)]
    Tradeoff(tradeoff::Args),
    /// Isostaticity counting report: contacts, rattlers, rank, floppy modes, self-stress.
    #[command(allow_negative_numbers = true)]
    Count(count::Args),
    /// Ensemble studies: the paper's Table 1 and figures, parallel and resumable.
    #[command(allow_negative_numbers = true)]
    Study(study::Args),
    /// Soft modes: the lowest eigenpairs of K (or K v = omega^2 M v) and which carry the push.
    Modes(modes::Args),
    /// Solve A x = b for a Matrix Market matrix with the direct sparse solver, timed.
    Solve(solve::Args),
    /// Draw a pile: force chains, response arrows, rattlers, rigid clusters, zeta, a soft mode.
    #[command(allow_negative_numbers = true)]
    Draw(draw::Args),
}

/// Parse the command line and run it; returns the process exit code.
pub fn run() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return parse_failure(e),
    };
    // one thread per solve unless a command says otherwise (`solve
    // --threads`): studies run realizations in parallel already
    faer::set_global_parallelism(faer::Par::Seq);
    let json = cli.command.json();
    let result = match cli.command {
        Command::Settle(a) => settle::run(a),
        Command::Info(a) => info::run(a),
        Command::Import(a) => import::run(a),
        Command::Respond(a) => respond::run(a),
        Command::Push(a) => push::run(a),
        Command::Export(a) => export::run(a),
        Command::Tradeoff(a) => tradeoff::run(a),
        Command::Count(a) => count::run(a),
        Command::Study(a) => study::run_cli(a),
        Command::Solve(a) => solve::run(a),
        Command::Modes(a) => modes::run(a),
        Command::Draw(a) => draw::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            if is_broken_pipe(&e) {
                return 0;
            }
            let msg = error_message(&e);
            say!("error: {msg}");
            if json {
                // a script reading the JSON on stdout gets the error there
                // (unless stdout is what failed: then stderr says so alone)
                use std::io::Write;
                let _ = writeln!(std::io::stdout(), "{}", serde_json::json!({ "error": msg }));
            }
            1
        }
    }
}

impl Command {
    /// Whether the command was asked for JSON output (`--format json`).
    fn json(&self) -> bool {
        match self {
            Command::Respond(a) => a.json(),
            Command::Push(a) => a.json(),
            Command::Count(a) => a.json(),
            Command::Solve(a) => a.json(),
            Command::Modes(a) => a.json(),
            _ => false,
        }
    }
}

/// `e` and its causes, `: `-separated, each [`capped`]; a cause whose
/// text the message above it already holds (an error that prints its
/// source in its own message) is not repeated.
fn error_message(e: &anyhow::Error) -> String {
    let mut msg: Vec<String> = Vec::new();
    let mut above = String::new();
    for c in e.chain() {
        let text = c.to_string();
        if !above.is_empty() && above.contains(&text) {
            continue;
        }
        msg.push(capped(&text));
        above = text;
    }
    msg.join(": ")
}

/// The longest message of one cause printed whole, in bytes.
const MAX_CAUSE_BYTES: usize = 2000;

/// `msg`, its middle cut out when it is longer than [`MAX_CAUSE_BYTES`]
/// (at character boundaries), with the number of bytes left out: an error
/// that echoes a value from a file (an unknown name, a bad number, a path
/// of thousands of bytes) stays readable however long the value is, and
/// keeps its end, where the reason usually is.
fn capped(msg: &str) -> String {
    if msg.len() <= MAX_CAUSE_BYTES {
        return msg.to_string();
    }
    let mut head = MAX_CAUSE_BYTES * 3 / 4;
    while !msg.is_char_boundary(head) {
        head -= 1;
    }
    let mut tail = msg.len() - MAX_CAUSE_BYTES / 4;
    while !msg.is_char_boundary(tail) {
        tail += 1;
    }
    format!(
        "{} ... ({} more bytes) ... {}",
        &msg[..head],
        tail - head,
        &msg[tail..]
    )
}

/// Print clap's help, version or usage error; the exit code clap gives it
/// (0 for help and version, 2 for a usage error), or 1 when the help could
/// not be written (`--help > /dev/full`), 0 when stdout was closed.
fn parse_failure(e: clap::Error) -> i32 {
    use std::io::Write;
    let code = e.exit_code();
    if !e.use_stderr() {
        let text = e.render().to_string();
        let mut out = std::io::stdout().lock();
        return match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
            Ok(()) => code,
            Err(err) if err.kind() == std::io::ErrorKind::BrokenPipe => 0,
            Err(err) => {
                say!("error: writing the help to stdout: {err}");
                1
            }
        };
    }
    let _ = e.print();
    if args_ask_json(std::env::args_os().skip(1)) {
        // a script reading the JSON on stdout gets the usage error there
        // too, as it gets every later one
        let text = e.render().to_string();
        let msg = text
            .split("\n\n")
            .next()
            .unwrap_or_default()
            .trim()
            .trim_start_matches("error: ");
        let _ = writeln!(std::io::stdout(), "{}", serde_json::json!({ "error": msg }));
    }
    code
}

/// Whether a command line that did not parse asks a command with JSON
/// output (`respond`, `push`, `count`, `modes`, `solve`) for it
/// (`--format json` or `--format=json`).
fn args_ask_json(args: impl Iterator<Item = std::ffi::OsString>) -> bool {
    let args: Vec<_> = args.collect();
    let command = args.iter().find(|a| !a.to_string_lossy().starts_with('-'));
    let json_command = command.is_some_and(|c| {
        matches!(
            c.to_str(),
            Some("respond" | "push" | "count" | "modes" | "solve")
        )
    });
    json_command
        && args.iter().enumerate().any(|(k, a)| {
            a == "--format=json"
                || (a == "--format" && args.get(k + 1).is_some_and(|v| v == "json"))
        })
}

/// Whether a failure is a closed stdout (`| head`): any error of the chain
/// ([`isopile::is_broken_pipe`]).
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(isopile::is_broken_pipe)
}
