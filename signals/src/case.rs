//! The per-channel tables of a case file (`[defaults]`, `[channels.NAME]`; docs/case.md): which
//! S-N curve and which compression gate each channel of a record gets, the case file's entry for
//! the channel first, then the command line, then the case defaults.
use crate::compress::{ChannelGate, Threshold};
use crate::history::ChannelInfo;
use crate::sn::SnCurve;
use std::collections::BTreeMap;

/// One channel's curve and gate (`[channels.NAME]`), or the defaults (`[defaults]`).
#[derive(Debug, Default, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelCase {
    /// S-N spec (stress channels).
    pub sn: Option<String>,
    /// Gate spec: cutoff, range:X, fraction:F, pseudo:F.
    pub gate: Option<String>,
    /// Gate of cycles with compressive mean.
    pub compressive_gate: Option<String>,
    /// Gate of non-stress channels (in [defaults]).
    pub other_gate: Option<String>,
    pub pseudo_m: Option<f64>,
    /// Force stress / non-stress instead of deciding by unit.
    pub stress: Option<bool>,
}

/// `[defaults]` and `[channels.NAME]` of one case file, with the file's name for messages.
#[derive(Debug, Default, Clone)]
pub struct ChannelTables {
    pub path: String,
    pub defaults: ChannelCase,
    pub channels: BTreeMap<String, ChannelCase>,
}

impl ChannelTables {
    /// Checks that every `[channels.NAME]` names a channel of the record.
    pub fn check_channels(&self, ch: &[ChannelInfo]) -> Result<(), String> {
        for k in self.channels.keys() {
            if !ch.iter().any(|c| &c.name == k) {
                return Err(format!("case file {}: [channels.{k}]: the record has no channel named '{k}'", self.path));
            }
        }
        Ok(())
    }
}

/// Stress channels are recognised by unit.
pub fn is_stress_unit(u: &str) -> bool {
    matches!(u.trim(), "MPa" | "N/mm^2" | "N/mm2" | "N/mm²")
}

/// The S-N curve (spec and curve) a channel's damage is computed on: the case file's entry for
/// the channel, else `sn` (the command line), else the case defaults.
pub fn damage_curve(
    c: &ChannelInfo,
    case: Option<&ChannelTables>,
    sn: Option<&str>,
) -> Result<(String, SnCurve), String> {
    let own = case.and_then(|k| k.channels.get(&c.name)).and_then(|x| x.sn.clone());
    let spec = own
        .or_else(|| sn.map(str::to_string))
        .or_else(|| case.and_then(|k| k.defaults.sn.clone()))
        .ok_or_else(|| format!("channel {}: no S-N curve (--sn or case file)", c.name))?;
    let curve = SnCurve::parse(&spec).map_err(|e| format!("channel {}: {e}", c.name))?;
    Ok((spec, curve))
}

/// One channel's curve (if stress) and compression gate.
#[derive(Debug, Clone)]
pub struct Resolved {
    pub curve: Option<(String, SnCurve)>,
    pub gate: ChannelGate,
}

/// A channel's compression gate and curve from the case tables and the command line (`sn`,
/// `threshold` [MPa] for stress channels, `other_gate` for the others).
pub fn resolve_gate(
    c: &ChannelInfo,
    case: Option<&ChannelTables>,
    sn: Option<&str>,
    threshold: Option<f64>,
    other_gate: &str,
) -> Result<Resolved, String> {
    let empty = ChannelCase::default();
    let (def, own, cpath) = match case {
        Some(k) => (&k.defaults, k.channels.get(&c.name).unwrap_or(&empty), k.path.as_str()),
        None => (&empty, &empty, ""),
    };
    let key = |field: &str, own_has: bool| {
        if own_has {
            format!("case file {cpath}: channels.{}.{field}", c.name)
        } else {
            format!("case file {cpath}: defaults.{field}")
        }
    };
    let stress = own.stress.or(def.stress).unwrap_or_else(|| is_stress_unit(&c.unit));
    let pseudo_m = own.pseudo_m.or(def.pseudo_m).unwrap_or(if stress { 3.0 } else { 5.0 });
    if !(pseudo_m > 0.0 && pseudo_m.is_finite()) {
        return Err(format!("{}: pseudo_m = {pseudo_m} must be positive", key("pseudo_m", own.pseudo_m.is_some())));
    }
    let parse_gate = |s: &str, field: &str, own_has: bool| -> Result<Threshold, String> {
        Threshold::parse(s).map_err(|e| if case.is_some() { format!("{}: {e}", key(field, own_has)) } else { e })
    };
    if stress {
        let spec = own.sn.clone().or_else(|| sn.map(str::to_string)).or_else(|| def.sn.clone());
        let curve = match &spec {
            Some(s) => Some((
                s.clone(),
                SnCurve::parse(s)
                    .map_err(|e| if own.sn.is_some() { format!("{}: {e}", key("sn", true)) } else { e })?,
            )),
            None => None,
        };
        let tensile = match (threshold, own.gate.as_deref().or(def.gate.as_deref())) {
            (Some(t), _) => Threshold::Range(t),
            (None, Some(g)) => parse_gate(g, "gate", own.gate.is_some())?,
            (None, None) if curve.is_some() => Threshold::Cutoff,
            (None, None) => {
                return Err(format!("stress channel {}: give --threshold, --sn or a case file gate", c.name))
            }
        };
        if tensile == Threshold::Cutoff && curve.as_ref().is_none_or(|(_, k)| k.cutoff.is_none()) {
            return Err(format!(
                "stress channel {}: gate 'cutoff' needs an S-N curve with a cut-off (e.g. en1993:71)",
                c.name
            ));
        }
        let compressive = match own.compressive_gate.as_deref().or(def.compressive_gate.as_deref()) {
            Some(g) => Some(parse_gate(g, "compressive_gate", own.compressive_gate.is_some())?),
            None => None,
        };
        Ok(Resolved {
            gate: ChannelGate { tensile, compressive, curve: curve.as_ref().map(|(_, k)| k.clone()), pseudo_m },
            curve,
        })
    } else {
        let g = own.gate.as_deref().or(def.other_gate.as_deref()).unwrap_or(other_gate);
        let tensile = parse_gate(g, if own.gate.is_some() { "gate" } else { "other_gate" }, own.gate.is_some())?;
        if tensile == Threshold::Cutoff {
            return Err(format!(
                "channel {} [{}] has no S-N curve: gate 'cutoff' applies to stress channels only",
                c.name, c.unit
            ));
        }
        let compressive = match own.compressive_gate.as_deref() {
            Some(g) => Some(parse_gate(g, "compressive_gate", true)?),
            None => None,
        };
        Ok(Resolved { gate: ChannelGate { tensile, compressive, curve: None, pseudo_m }, curve: None })
    }
}
