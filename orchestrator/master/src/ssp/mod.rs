//! SSP 1.0: `.ssp` archives and `.ssd` files into the format-neutral `SystemStructure`, and back.
//!
//! Read: an `ssd:System` with nested sub-systems, flattened (a sub-system `sub`'s components become
//! `sub.component`; connections through sub-system connectors are resolved to the component outputs that feed
//! them, their LinearTransformations composed; a dangling or mis-directed system connector is an error),
//! components of type `application/x-fmu-sharedlibrary`, their connectors (kind and type, checked against
//! the FMU when the execution is built), connections with `ssc:LinearTransformation`, parameter bindings
//! inline and from `.ssv` (component level, and system level with `component.` names relative to that system),
//! with SSM parameter mappings (`.ssm` or inline: rename, LinearTransformation of Real values), root system
//! connectors, `DefaultExperiment` start/stop, and the OSP `FixedStepAlgorithm baseStepSize` / RailRig
//! `stepMultiple` annotations. Not supported: variants other than `SystemStructure.ssd`, signal dictionaries,
//! units conversion, Boolean/Integer/Enumeration mapping transformations.
//!
//! Write: one flat system, FMUs copied to `resources/`; the archive opens in libcosim, fmpy, ecos (whose
//! bindings apply as the named set [`PARAMETER_SET`]).
mod read;
mod write;

pub use read::{read, LoadedSystem};
pub use write::{write_ssp, PARAMETER_SET};

pub(crate) const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub(crate) const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub(crate) const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
pub(crate) const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
pub(crate) const NS_RAILRIG: &str = "urn:railrig:ssp";

#[derive(Debug, thiserror::Error)]
pub enum SspError {
    #[error(transparent)]
    Unzip(#[from] crate::import::UnzipError),
    #[error("{file}: {message}")]
    File { file: String, message: String },
    #[error("{file} line {line}: {message}")]
    At { file: String, line: u32, message: String },
}
