//! FMI 2.0 `modelDescription.xml` as Rust types: an XSD-ordered writer, a reader that accepts every valid file and
//! reports the line of a malformed one, the standard's rules, and a builder that derives `ModelStructure` from
//! the variables.
//!
//! ```text
//! let md = ModelDescription::parse(&xml)?;   // read (errors carry line and column)
//! let problems = md.check();                 // the spec's rules; empty = valid
//! let xml = md.to_xml();                     // write, XSD element order, indented
//! ```
pub mod read;
pub mod rules;
pub mod sample;
pub mod structure;
mod types;
pub mod write;

pub use read::ReadError;
pub use rules::{Rule, Violation};
pub use types::*;
