//! railcosim: the launcher and the command-line tools of the co-simulator. The command tree
//! is in [`cmd`]; the other modules are what the commands share (process set, run folder,
//! plots, scenarios, the socket bench's peers).

// `!(x > 0.0)` is deliberate throughout: it refuses NaN together with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod cache;
mod cmd;
mod contact_plot;
mod plot;
mod procset;
mod progress;
mod range;
mod recorder;
mod scenarios;
mod socket_bench;
mod stale;
mod supervise;
mod wheel_rail_case;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cmd::Cli::parse();
    // iceoryx2 warns that no config file exists; its defaults are what we want.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    match cmd::dispatch(&cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // The message and its causes, without a backtrace (RUST_BACKTRACE is for bugs,
            // not for bad input).
            eprintln!("Error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
