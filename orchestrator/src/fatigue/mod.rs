//! Fatigue test evaluation (docs/fatigue.md): Miner damage per measuring point from the rig's
//! response, equivalent mileage against the line record, test time, allowable damage and life, a
//! duty cycle of several records, and the rig's limit alarms; plus the target-vs-response
//! comparison of `railrig compare`.
pub(crate) mod case;
pub mod compare;
pub mod evaluate;
pub mod html;
pub(crate) mod mileage;
pub mod record;
pub(crate) mod spectrum;
