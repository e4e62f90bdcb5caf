//! One module per subcommand; each exposes `Args` (clap) and `run(Args) -> anyhow::Result<ExitCode>`.
pub mod inspect;
pub mod package;
pub mod modal;
pub mod compress;
pub mod damage;
pub mod rainflow;
pub mod simulate;
pub mod noise;
pub mod identify;
pub mod iterate;
pub mod rig;
pub mod fatigue;
pub mod compare;
pub mod line;
