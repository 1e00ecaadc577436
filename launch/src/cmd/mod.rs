//! The command tree of `railcosim`: one module per command, in folders following the tree
//! (`contact solve` in `contact/solve.rs`, `bench contact` in `bench/contact.rs`, …). Each
//! command's arguments are a clap `Args` struct in its own module, with a help text for every
//! argument (the test below walks the whole tree).

// Output that stops quietly when the reader goes away (`| head`) instead of panicking on a
// broken pipe. In unit tests the standard macros, whose output the test harness captures.
#[cfg(not(test))]
macro_rules! println {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
#[cfg(not(test))]
macro_rules! print {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

pub mod bench {
    //! `railcosim bench …`: coupling, contact, geometry and flexible-track benchmarks.
    pub mod contact;
    pub mod coupling;
    pub mod geometry;
    pub mod machine;
    pub mod track;
}
pub mod conicity;
pub mod contact {
    //! `railcosim contact …`: the rigid contact geometry and contact solutions.
    pub mod geometry;
    pub mod solve;
}
pub mod profile;
pub mod run;
pub mod study;
pub mod sweep;
pub mod track;
pub mod wheelset;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "railcosim",
    version,
    about = "Railway vehicle–track co-simulation over shared memory"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Run a scenario (a TOML file or a built-in name; without one, the default `coach`).
    Run(run::RunArgs),
    /// Rebuild timeseries.csv, results, plots and summary.json from the parts of a run folder
    /// (a run whose launcher died); says what is missing.
    Join(run::JoinArgs),
    /// List the built-in scenarios.
    Scenarios,
    /// Run a scenario over a range of speeds; report hunting and the critical speed.
    Sweep(sweep::SweepArgs),
    /// Studies made of many runs, with one report: `study kaiser2012`.
    Study {
        #[command(subcommand)]
        command: study::StudyCmd,
    },
    /// Wheel and rail profiles.
    Profile {
        #[command(subcommand)]
        command: ProfileCmd,
    },
    /// Wheel–rail contact: rigid geometry and contact solutions.
    Contact {
        #[command(subcommand)]
        command: ContactCmd,
    },
    /// Equivalent conicity after EN 15302 and the rolling radius difference.
    Conicity(conicity::ConicityArgs),
    /// The flexible wheelset: modes and statics of the axisymmetric FE model.
    Wheelset {
        #[command(subcommand)]
        command: wheelset::WheelsetCmd,
    },
    /// Flexible track: rail section and modes.
    Track {
        #[command(subcommand)]
        command: track::TrackCmd,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        command: BenchCmd,
    },
    /// Internal: one peer of the socket coupling benchmark, started by `bench coupling`.
    #[command(name = "__socket-peer", hide = true)]
    SocketPeer(crate::socket_bench::PeerArgs),
}

#[derive(Debug, Subcommand)]
enum ProfileCmd {
    /// Points and characteristic dimensions of a profile.
    Show(profile::ProfileShowArgs),
}

#[derive(Debug, Subcommand)]
enum ContactCmd {
    /// Contact points, angles and rolling radii of a wheelset versus lateral shift.
    Geometry(contact::geometry::GeometryArgs),
    /// Solve one contact case (quadric or wheel-rail).
    Solve(contact::solve::SolveArgs),
}

#[derive(Debug, Subcommand)]
enum BenchCmd {
    /// Coupling latency of the protocol alone (null models), iceoryx2 vs Unix sockets vs TCP.
    Coupling(bench::coupling::CouplingArgs),
    /// Time per interpenetration field.
    Geometry(bench::geometry::BenchGeometryArgs),
    /// Contact solve times (cold, warm, Gauss–Seidel baseline).
    Contact(bench::contact::BenchContactArgs),
    /// One macro step of the flexible track with 8 moving wheels.
    Track(bench::track::BenchTrackArgs),
}

pub fn dispatch(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Cmd::Run(a) => run::command(a),
        Cmd::Join(a) => run::join_command(a),
        Cmd::Scenarios => crate::scenarios::list(),
        Cmd::Sweep(a) => sweep::command(a),
        Cmd::Study { command } => study::command(command),
        Cmd::Profile { command } => match command {
            ProfileCmd::Show(a) => profile::profile_show(a),
        },
        Cmd::Contact { command } => match command {
            ContactCmd::Geometry(a) => contact::geometry::contact_geometry(a),
            ContactCmd::Solve(a) => contact::solve::solve(a),
        },
        Cmd::Track { command } => track::dispatch(command),
        Cmd::Conicity(a) => conicity::conicity(a).map(|_| ()),
        Cmd::Bench { command } => match command {
            BenchCmd::Coupling(a) => bench::coupling::coupling(a),
            BenchCmd::Geometry(a) => bench::geometry::bench_geometry(a),
            BenchCmd::Contact(a) => bench::contact::bench_contact(a),
            BenchCmd::Track(a) => bench::track::bench_track(a),
        },
        Cmd::Wheelset { command } => wheelset::dispatch(command),
        Cmd::SocketPeer(a) => crate::socket_bench::peer_main(a),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    /// Every argument and option of every (visible) subcommand has a help text.
    #[test]
    fn help_documents_every_argument() {
        fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for a in cmd.get_arguments() {
                let id = a.get_id().as_str();
                if id == "help" || id == "version" || a.is_hide_set() {
                    continue;
                }
                if a.get_help().is_none() && a.get_long_help().is_none() {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
                if sub.get_about().is_none() {
                    missing.push(format!("{path} {} (no about)", sub.get_name()));
                }
                walk(sub, &format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut missing = Vec::new();
        walk(&super::Cli::command(), "railcosim", &mut missing);
        assert!(missing.is_empty(), "arguments without help: {missing:?}");
    }

    #[test]
    fn run_help_names_the_default_scenario() {
        let mut cmd = super::Cli::command();
        let run = cmd.find_subcommand_mut("run").expect("run subcommand");
        let help = run.render_long_help().to_string();
        assert!(help.contains(crate::scenarios::DEFAULT), "{help}");
    }
}
