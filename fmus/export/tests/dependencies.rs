//! Output dependencies declared on `Var` (`depends_on`, `depends_on_as`, `no_feedthrough`, `initial_depends_on`):
//! what reaches ModelStructure, and the declaration errors the layer reports instead of writing a wrong file.
use fmi_export::describe::model_description;
use fmi_export::modeldesc::{DependencyKind, ModelDescription, Unknown};
use fmi_export::{
    DefaultExperiment, Instance, Io, Known, Log, Model, ModelError, ModelInfo, Resources, StepOutcome, Var,
};
use std::sync::Mutex;

/// A test model whose variable list is swapped per test (the trait's `variables` is an associated function).
static VARS: Mutex<Option<fn() -> Vec<Var>>> = Mutex::new(None);
/// Tests share `VARS`: one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

struct T;
impl Model for T {
    const INFO: ModelInfo = ModelInfo {
        identifier: "t",
        name: "t",
        description: "",
        author: "",
        version: "0",
        variable_step: true,
        input_derivative_order: 0,
        max_output_derivative_order: 0,
        needs_resources: false,
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            tolerance: None,
            step_size: None,
        }),
        log_categories: &[],
    };
    fn variables(_: &Resources) -> Result<Vec<Var>, ModelError> {
        Ok((VARS.lock().unwrap().expect("set"))())
    }
    fn new(_: &Resources, _: &Io) -> Result<Self, ModelError> {
        Ok(T)
    }
    fn initialize(&mut self, _: &mut Io, _: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn step(&mut self, _: &mut Io, _: f64, _: &mut dyn Log) -> Result<StepOutcome, ModelError> {
        Ok(StepOutcome::Done)
    }
}

fn describe(vars: fn() -> Vec<Var>) -> Result<ModelDescription, ModelError> {
    *VARS.lock().unwrap() = Some(vars);
    model_description::<T>(&Resources::none())
}

/// Index 1 time, 2 u1, 3 k, 4 u2 (Integer, vr 2 like u1's Real vr), 5.. per test.
fn base() -> Vec<Var> {
    vec![Var::time(0), Var::real("u1", 1).input(0.0), Var::real("k", 2).parameter(3.0), Var::integer("u2", 1).input(0)]
}

fn with(extra: Vec<Var>) -> Vec<Var> {
    let mut v = base();
    v.extend(extra);
    v
}

fn unknown(list: &[Unknown], index: u32) -> &Unknown {
    list.iter().find(|u| u.index == index).unwrap_or_else(|| panic!("no Unknown {index} in {list:?}"))
}

#[test]
fn declared_dependencies_reach_model_structure_in_ascending_index_order() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let md = describe(|| {
        with(vec![
            // declared out of order, mixed types: written sorted by variable index
            Var::real("y", 5)
                .output()
                .depends_on(&[Known::integer(1), Known::real(1)])
                .initial_depends_on(&[Known::real(2), Known::real(1)]),
            Var::real("z", 6).output().no_feedthrough().no_initial_dependencies(),
            Var::real("w", 7).output().depends_on_as(&[(1, DependencyKind::Fixed)]),
            Var::real("all", 8).output(),
        ])
    })
    .unwrap();
    let ms = &md.model_structure;
    let y = unknown(&ms.outputs, 5);
    assert_eq!((y.dependencies.clone(), y.dependencies_kind.clone()), (Some(vec![2, 4]), None));
    assert_eq!(unknown(&ms.initial_unknowns, 5).dependencies, Some(vec![2, 3]));
    assert_eq!(unknown(&ms.outputs, 6).dependencies, Some(vec![]));
    assert_eq!(unknown(&ms.initial_unknowns, 6).dependencies, Some(vec![]));
    let w = unknown(&ms.outputs, 7);
    assert_eq!(
        (w.dependencies.clone(), w.dependencies_kind.clone()),
        (Some(vec![2]), Some(vec![DependencyKind::Fixed]))
    );
    // not declared: absent, i.e. "depends on every known" (what every output meant before)
    assert_eq!(unknown(&ms.outputs, 8).dependencies, None);
    assert_eq!(unknown(&ms.initial_unknowns, 7).dependencies, None);
    // the XML says the same, and the rule checker accepts it
    let xml = md.to_xml();
    assert!(xml.contains(r#"<Unknown index="5" dependencies="2 4"/>"#), "{xml}");
    assert!(xml.contains(r#"<Unknown index="6" dependencies=""/>"#), "{xml}");
    assert!(xml.contains(r#"<Unknown index="7" dependencies="2" dependenciesKind="fixed"/>"#), "{xml}");
    assert!(xml.contains(r#"<Unknown index="8"/>"#), "{xml}");
    let back = ModelDescription::parse(&xml).unwrap();
    assert_eq!(back.model_structure, md.model_structure);
    assert!(back.check().is_empty(), "{:?}", back.check());
}

#[test]
fn dependencies_change_the_guid() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let a = describe(|| with(vec![Var::real("y", 5).output()])).unwrap().guid;
    let b = describe(|| with(vec![Var::real("y", 5).output().no_feedthrough()])).unwrap().guid;
    assert_ne!(a, b, "a binary with other dependencies must not accept the old XML");
}

fn error_of(vars: fn() -> Vec<Var>) -> String {
    let e = describe(vars).expect_err("declarations must be refused").0;
    // the same refusal at fmi2Instantiate (the binary validates its own list again)
    let i = Instance::<T>::new("t", None, Resources::none(), None, false);
    assert_eq!(i.err().as_deref(), Some(e.as_str()));
    e
}

#[test]
fn declaration_errors_name_the_variable_and_the_problem() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let cases: [(fn() -> Vec<Var>, &str); 11] = [
        (
            || with(vec![Var::real("y", 5).output().depends_on(&[99])]),
            "'y' dependencies: no Real variable with value reference 99 is declared",
        ),
        (
            || with(vec![Var::real("y", 5).output().depends_on(&[Known::boolean(1)])]),
            "no Boolean variable with value reference 1",
        ),
        (|| with(vec![Var::real("y", 5).output().depends_on(&[2])]), "'k' (causality parameter) is not a known here"),
        (|| with(vec![Var::real("y", 5).output().depends_on(&[5])]), "cannot depend on itself"),
        (|| with(vec![Var::real("y", 5).output().depends_on(&[1, 1])]), "'u1' is listed twice"),
        (
            || with(vec![Var::real("y", 5).parameter(1.0).depends_on(&[1])]),
            "'y' (causality parameter) declares dependencies but is not an output",
        ),
        (
            || {
                with(vec![Var::real("y", 5)
                    .output()
                    .depends_on(&[1])
                    .depends_on_as(&[(Known::integer(1), DependencyKind::Dependent)])])
            },
            "for every entry or for none",
        ),
        (
            || with(vec![Var::real("y", 5).output().initial_depends_on_as(&[(1, DependencyKind::Fixed)])]),
            "\"fixed\" on 'u1' is not allowed in InitialUnknowns",
        ),
        (
            || with(vec![Var::real("y", 5).output().depends_on_as(&[(Known::integer(1), DependencyKind::Fixed)])]),
            "needs a Real unknown and a Real known",
        ),
        // an initial unknown's knowns: inputs and exact/approx variables, not other calculated outputs
        (
            || with(vec![Var::real("y", 5).output(), Var::real("z", 6).output().initial_depends_on(&[5])]),
            "'y' (causality output) is not a known here",
        ),
        (
            || with(vec![Var::real("y", 5).initial_depends_on(&[1])]),
            "declares initial dependencies but is not an initial unknown",
        ),
    ];
    for (vars, want) in cases {
        let e = error_of(vars);
        assert!(e.contains(want), "error {e:?} lacks {want:?}");
        assert!(e.starts_with("t: invalid variable declarations:"), "{e}");
    }
    // parameters are knowns at initialization
    assert!(describe(|| with(vec![Var::real("y", 5).output().initial_depends_on(&[1, 2])])).is_ok());
}
