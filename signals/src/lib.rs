//! RailRig signals: multichannel time histories and their files (RPC III, CSV), preprocessing,
//! rainflow counting, S-N curves and Miner damage, and synchronous multichannel compression.
//!
//! Pure numerics and formats, no FMI. Units: time in seconds; stresses in MPa unless a channel's
//! unit says otherwise (the S-N curves are unit-agnostic: ranges and reference ranges share a unit).
pub mod case;
pub mod compress;
pub mod csvfile;
pub mod error;
pub mod fatigue;
pub mod file;
pub mod history;
pub mod preprocess;
pub mod rainflow;
pub mod rpc3;
pub mod sn;

pub use error::FileError;
pub use history::{BlockSource, ChannelInfo, TimeHistory};
