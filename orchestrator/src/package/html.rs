//! `documentation/index.html`: ports, units, parameters and defaults, from the model description.
use modeldesc::{Causality, ModelDescription, ScalarVariable, VariableValue};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `(type, unit, start)` of a variable as text; the unit is its own or its declared type's.
pub(crate) fn type_unit_start(md: &ModelDescription, v: &ScalarVariable) -> (&'static str, String, String) {
    match &v.value {
        VariableValue::Real(r) => {
            ("Real", md.unit_of(v).unwrap_or_default().to_string(), r.start.map(|x| x.to_string()).unwrap_or_default())
        }
        VariableValue::Integer(r) => ("Integer", String::new(), r.start.map(|x| x.to_string()).unwrap_or_default()),
        VariableValue::Boolean(r) => ("Boolean", String::new(), r.start.map(|x| x.to_string()).unwrap_or_default()),
        VariableValue::String(r) => {
            ("String", String::new(), r.start.clone().map(|s| format!("\"{s}\"")).unwrap_or_default())
        }
        VariableValue::Enumeration(r) => {
            ("Enumeration", String::new(), r.start.map(|x| x.to_string()).unwrap_or_default())
        }
    }
}

pub(crate) fn index(md: &ModelDescription) -> String {
    let mut h = String::new();
    let title = esc(&md.model_name);
    h.push_str(&format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{title}</title>\n<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:2px 8px;text-align:left}}</style></head>\n<body>\n<h1>{title}</h1>\n"
    ));
    if let Some(d) = &md.description {
        h.push_str(&format!("<p>{}</p>\n", esc(d)));
    }
    h.push_str(&format!("<p>FMI {} co-simulation, GUID <code>{}</code>", esc(&md.fmi_version), esc(&md.guid)));
    if let Some(v) = &md.version {
        h.push_str(&format!(", version {}", esc(v)));
    }
    h.push_str(".</p>\n");
    if let Some(cs) = &md.co_simulation {
        h.push_str("<h2>Capabilities</h2>\n<ul>\n");
        let flag = |n: &str, b: Option<bool>| format!("<li>{n}: {}</li>\n", b.unwrap_or(false));
        h.push_str(&format!("<li>modelIdentifier: <code>{}</code></li>\n", esc(&cs.model_identifier)));
        h.push_str(&flag("canHandleVariableCommunicationStepSize", cs.can_handle_variable_communication_step_size));
        h.push_str(&flag("canInterpolateInputs", cs.can_interpolate_inputs));
        h.push_str(&format!("<li>maxOutputDerivativeOrder: {}</li>\n", cs.max_output_derivative_order.unwrap_or(0)));
        h.push_str(&flag("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state));
        h.push_str(&flag("canSerializeFMUstate", cs.can_serialize_fmu_state));
        h.push_str(&flag("canBeInstantiatedOnlyOncePerProcess", cs.can_be_instantiated_only_once_per_process));
        h.push_str("</ul>\n");
    }
    if let Some(de) = &md.default_experiment {
        let f = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_else(|| "-".into());
        h.push_str(&format!(
            "<h2>Default experiment</h2>\n<p>start {} s, stop {} s, step size {} s, tolerance {}</p>\n",
            f(de.start_time),
            f(de.stop_time),
            f(de.step_size),
            f(de.tolerance)
        ));
    }
    let groups: [(&str, &[Causality]); 4] = [
        ("Inputs", &[Causality::Input]),
        ("Outputs", &[Causality::Output]),
        ("Parameters", &[Causality::Parameter, Causality::CalculatedParameter]),
        ("Other variables", &[Causality::Local, Causality::Independent]),
    ];
    for (title, causes) in groups {
        let vars: Vec<&ScalarVariable> =
            md.model_variables.iter().filter(|v| causes.contains(&v.causality())).collect();
        if vars.is_empty() {
            continue;
        }
        h.push_str(&format!(
            "<h2>{title}</h2>\n<table>\n<tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>description</th></tr>\n"
        ));
        for v in vars {
            let (t, unit, start) = type_unit_start(md, v);
            h.push_str(&format!(
                "<tr><td><code>{}</code></td><td>{}</td><td>{t}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                esc(&v.name),
                v.value_reference,
                v.causality().as_str(),
                v.variability().as_str(),
                esc(&unit),
                esc(&start),
                esc(v.description.as_deref().unwrap_or(""))
            ));
        }
        h.push_str("</table>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}
