//! The subcommands of `coordinator`: one file each, holding its arguments and a
//! thin `run(args)` over the libraries (`engine`, `in_process`, `compare`,
//! `monitor`, `web`, `host`, `figures`), and the one list below that makes them a
//! command line.
//!
//! **Adding a subcommand is one file and one line in [`commands!`]**: the file
//! declares `pub struct Args` (clap) and `pub fn run(args: Args) -> anyhow::Result<()>`
//! (which builds its own runtime if it needs one); the line gives its name (the
//! variant, kebab-cased by clap), its module and its one-line help.

pub mod chaos;
pub mod compare;
pub mod design;
pub mod export;
pub mod flags;
pub mod generate;
pub mod host;
pub mod monitor;
pub mod replay;
pub mod run;
pub mod simulate;

/// The registry: `Variant(module) "help"`, one line per subcommand. It generates the
/// [`Command`] enum and its dispatch [`Command::run`].
macro_rules! commands {
    ($($variant:ident($module:ident) $help:literal,)+) => {
        /// A subcommand of `coordinator` (its flags are the module's `Args`).
        #[derive(Debug, clap::Subcommand)]
        pub enum Command {
            $(
                #[command(about = $help)]
                $variant(Box<$module::Args>),
            )+
            /// Run one agent in this process (how `run` starts its agents).
            #[command(hide = true)]
            Agent(Box<agent::AgentArgs>),
        }

        impl Command {
            /// Runs the subcommand (not `agent`, which `main` hands to the agent's
            /// own entry point before tracing is set up).
            pub fn run(self) -> anyhow::Result<()> {
                match self {
                    $(Command::$variant(args) => $module::run(*args),)+
                    Command::Agent(_) => {
                        anyhow::bail!("the agent subcommand runs through agent::main_with")
                    }
                }
            }
        }

        /// The registered subcommands' files (for the test that finds unregistered
        /// ones).
        #[cfg(test)]
        const MODULES: &[&str] = &[$(stringify!($module)),+];

        /// Every subcommand's name and help, in the registry's order.
        pub const COMMANDS: &[(&str, &str)] = &[$((stringify!($module), $help)),+];
    };
}

commands! {
    Simulate(simulate) "Run every agent in this process (the reference run) and write the results",
    Design(design) "Print P, K (Q, F), Ω and its eigenvalues, the compensation terms and the assumptions",
    Run(run) "Spawn one agent process per agent and run the swarm over Zenoh",
    Compare(compare) "Run the triggering rules on the same initial states and compare events and errors",
    Monitor(monitor) "Attach to a running swarm and show each agent's events, rate, last sample, liveness",
    Generate(generate) "Write a scenario file for a large generated formation (e.g. 1000 agents)",
    Host(host) "Run a host daemon: a router on this machine joined to the coordinator's, which starts the agents `run --hosts` places here",
    Replay(replay) "Serve the live view of a finished run from its trace.csv and report.json",
    Export(export) "Write a finished run as an MCAP recording (Foxglove, PlotJuggler) from its traces",
    Chaos(chaos) "Run a real-time swarm with restarts under seeded faults (kill, stop, hang, loss bursts), write chaos.json and check that nothing was lost or left behind",
}

#[cfg(test)]
mod tests {
    use clap::Subcommand;

    /// Every file of `cmd/` but the shared flags is a registered subcommand, and
    /// every registered one is on the command line under its module's name.
    #[test]
    fn every_command_file_is_registered() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cmd");
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
                continue;
            };
            if path.extension().is_some_and(|e| e == "rs") && !["mod", "flags"].contains(&stem) {
                assert!(
                    super::MODULES.contains(&stem),
                    "coordinator/src/cmd/{stem}.rs is not in the commands! registry of \
                     cmd/mod.rs: add one line `Name({stem}) \"help\",`"
                );
            }
        }
        let cli = super::Command::augment_subcommands(clap::Command::new("coordinator"));
        for (name, help) in super::COMMANDS {
            let sub = cli
                .find_subcommand(name)
                .unwrap_or_else(|| panic!("{name} is not a subcommand"));
            assert_eq!(
                sub.get_about().map(|a| a.to_string()).as_deref(),
                Some(*help)
            );
        }
    }
}
