//! Random and mutated XML: the reader and the checker return errors, never panic.
use modeldesc::{sample, ModelDescription};
use proptest::prelude::*;

fn seeds() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut v: Vec<String> = ["reference_style_me_cs.xml", "vendor_style.xml"]
        .iter()
        .map(|f| std::fs::read_to_string(dir.join(f)).unwrap())
        .collect();
    v.push(sample::every_attribute().to_xml());
    v
}

/// Parse, and if that succeeds, check and write again: none of it may panic.
fn exercise(xml: &str) {
    if let Ok(md) = ModelDescription::parse(xml) {
        let _ = md.check();
        let again = md.to_xml();
        // What we write from what we read must read back to the same thing.
        let back = ModelDescription::parse(&again).expect("our own output must parse");
        assert_eq!(back.to_xml(), again);
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete {
        at: usize,
        len: usize,
    },
    Insert {
        at: usize,
        text: String,
    },
    Replace {
        at: usize,
        byte: u8,
    },
    Swap {
        a: usize,
        b: usize,
        len: usize,
    },
    /// Replace the value of the n-th attribute, keeping the XML well-formed, so the checker sees odd but
    /// readable descriptions.
    AttrValue {
        nth: usize,
        value: String,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let fragments = prop::sample::select(vec![
        "<",
        ">",
        "/>",
        "\"",
        "=",
        "&",
        "&amp;",
        "<!--",
        "-->",
        "<ScalarVariable>",
        "</ModelVariables>",
        " index=\"0\"",
        " derivative=\"4294967295\"",
        " start=\"NaN\"",
        " start=\"1e999\"",
        " causality=\"bogus\"",
        " dependencies=\"1 x\"",
        " valueReference=\"-1\"",
        "<Real/>",
        "<Unknown index=\"1\"/>",
        "<![CDATA[x]]>",
        "\u{0}",
        "\u{feff}",
        "é",
    ]);
    let values = prop::sample::select(vec![
        "",
        "0",
        "1",
        "-1",
        "4294967295",
        "4294967296",
        "99",
        "2",
        "true",
        "false",
        "NaN",
        "INF",
        "-INF",
        "1e308",
        "exact",
        "approx",
        "calculated",
        "input",
        "output",
        "parameter",
        "local",
        "independent",
        "calculatedParameter",
        "constant",
        "fixed",
        "tunable",
        "discrete",
        "continuous",
        "1 2 3",
        "dependent",
        "der(x)",
        "a b",
        "N",
        "m",
    ]);
    prop_oneof![
        attr_mutation(values),
        (0usize..400, values2()).prop_map(|(nth, v)| Mutation::AttrValue { nth, value: v }),
        (any::<prop::sample::Index>(), 1usize..64).prop_map(|(i, len)| Mutation::Delete { at: i.index(1 << 20), len }),
        (any::<prop::sample::Index>(), fragments)
            .prop_map(|(i, t)| Mutation::Insert { at: i.index(1 << 20), text: t.to_string() }),
        (any::<prop::sample::Index>(), any::<u8>())
            .prop_map(|(i, b)| Mutation::Replace { at: i.index(1 << 20), byte: b }),
        (any::<prop::sample::Index>(), any::<prop::sample::Index>(), 1usize..200)
            .prop_map(|(a, b, len)| Mutation::Swap { a: a.index(1 << 20), b: b.index(1 << 20), len }),
    ]
}

fn attr_mutation(values: impl Strategy<Value = &'static str>) -> impl Strategy<Value = Mutation> {
    (0usize..400, values).prop_map(|(nth, v)| Mutation::AttrValue { nth, value: v.to_string() })
}

fn attr_values() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "",
        "0",
        "1",
        "-1",
        "4294967295",
        "99",
        "2",
        "true",
        "NaN",
        "INF",
        "exact",
        "approx",
        "calculated",
        "input",
        "output",
        "parameter",
        "local",
        "independent",
        "calculatedParameter",
        "constant",
        "fixed",
        "tunable",
        "discrete",
        "continuous",
        "1 2 3",
        "dependent",
        "der(x)",
        "N",
    ])
}

fn values2() -> impl Strategy<Value = String> {
    "[a-z0-9 .()]{0,8}"
}

fn apply(src: &str, muts: &[Mutation]) -> Vec<u8> {
    let mut b = src.as_bytes().to_vec();
    for m in muts {
        let n = b.len().max(1);
        match m {
            Mutation::Delete { at, len } => {
                let at = at % n;
                let end = (at + len).min(b.len());
                b.drain(at.min(b.len())..end);
            }
            Mutation::Insert { at, text } => {
                let at = at % (b.len() + 1);
                b.splice(at..at, text.bytes());
            }
            Mutation::Replace { at, byte } => {
                if !b.is_empty() {
                    let at = at % b.len();
                    b[at] = *byte;
                }
            }
            Mutation::AttrValue { nth, value } => {
                let text = String::from_utf8_lossy(&b).into_owned();
                let starts: Vec<usize> = text.match_indices("=\"").map(|(i, _)| i + 2).collect();
                if !starts.is_empty() {
                    let s0 = starts[nth % starts.len()];
                    if let Some(len) = text[s0..].find('"') {
                        let mut t = text.clone();
                        t.replace_range(s0..s0 + len, value);
                        b = t.into_bytes();
                    }
                }
            }
            Mutation::Swap { a, b: bb, len } => {
                if b.len() > 2 * len {
                    let (x, y) = (a % (b.len() - len), bb % (b.len() - len));
                    let chunk: Vec<u8> = b[x..x + len].to_vec();
                    b.drain(x..x + len);
                    let y = y.min(b.len());
                    b.splice(y..y, chunk);
                }
            }
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn mutated_descriptions_never_panic(seed in 0usize..3, muts in prop::collection::vec(mutation(), 1..6)) {
        let src = &seeds()[seed];
        let bytes = apply(src, &muts);
        match ModelDescription::parse_bytes(&bytes) {
            Ok(md) => { let _ = md.check(); exercise(&md.to_xml()); }
            Err(e) => prop_assert!(!e.message.is_empty()),
        }
    }

    #[test]
    fn odd_attribute_values_never_panic(seed in 0usize..3, muts in prop::collection::vec(attr_mutation(attr_values()), 1..5)) {
        let bytes = apply(&seeds()[seed], &muts);
        if let Ok(md) = ModelDescription::parse_bytes(&bytes) {
            let _ = md.check();
            exercise(&md.to_xml());
        }
    }

    #[test]
    fn random_text_never_panics(s in "\\PC{0,400}") {
        exercise(&s);
        let wrapped = format!("<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\">{s}<ModelVariables/><ModelStructure/></fmiModelDescription>");
        exercise(&wrapped);
    }
}
