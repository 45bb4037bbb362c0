//! `castl schema`: the JSON Schema of a task's constraint JSON. Every bundled spec, in its
//! JSON form, validates against its task's schema; the failures the CaStL paper saw from LLMs
//! (an object that does not exist, missing or extra parameters, a wrong action name) do not.

mod common;
use common::*;
use serde_json::{Value, json};

fn schema(d: &str, p: &str, s: &str) -> Value {
    let o = castl(&["schema", d, p, "--scene", s]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("schema is JSON")
}

fn as_json(spec: &str) -> Value {
    let o = castl(&["fmt", spec, "--to", "json"]);
    assert_eq!(o.status.code(), Some(0), "{spec}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("spec JSON")
}

const BUNDLED: &[(&str, &str, &str, &str)] = &[
    (
        "domains/blocksworld",
        "p04.pddl",
        "scene-p04.json",
        "specs/p04-",
    ),
    (
        "domains/kitchen",
        "p01.pddl",
        "scene-p01.json",
        "specs/p01-",
    ),
    (
        "domains/kitchen",
        "small.pddl",
        "scene-small.json",
        "specs/small-",
    ),
    (
        "domains/housechip",
        "house1.pddl",
        "house1.json",
        "specs/house1-",
    ),
    (
        "domains/blocksworld-tables",
        "fig1.pddl",
        "fig1.json",
        "specs/fig1-",
    ),
];

#[test]
fn every_bundled_spec_validates_against_its_tasks_schema() {
    let mut n = 0;
    for (dir, p, s, prefix) in BUNDLED {
        let d = format!("{dir}/domain.pddl");
        let sch = schema(&d, &format!("{dir}/{p}"), &format!("{dir}/{s}"));
        let v = jsonschema::draft202012::new(&sch).expect("a valid draft 2020-12 schema");
        for kind in ["no", "impl", "glob", "impl-glob", "impl-glob-attr"] {
            let spec = format!("{dir}/{prefix}{kind}.spec");
            if !repo().join(&spec).exists() {
                continue;
            }
            let j = as_json(&spec);
            let errors: Vec<String> = v.iter_errors(&j).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{spec}: {errors:?}\n{j}");
            n += 1;
        }
    }
    assert!(n >= 20, "{n} specs");
}

#[test]
fn unknown_objects_wrong_arities_and_wrong_names_are_rejected() {
    let d = "domains/blocksworld/domain.pddl";
    let sch = schema(
        d,
        "domains/blocksworld/p04.pddl",
        "domains/blocksworld/scene-p04.json",
    );
    let v = jsonschema::draft202012::new(&sch).expect("schema");
    let spec = |c: Value| json!({"constraints": [c]});
    let good = spec(json!({"forbid": {"action": ["pick-up", "?b"],
        "where": {"=": [{"attr": ["color", "?b"]}, "blue"]},
        "until": {"atom": ["on", "a", "e"]}}}));
    assert!(
        v.is_valid(&good),
        "{:?}",
        v.iter_errors(&good)
            .map(|e| e.to_string())
            .collect::<Vec<_>>()
    );
    let bad = [
        (
            "a non-existent object",
            spec(json!({"never": {"atom": ["on", "a", "z"]}})),
        ),
        (
            "a missing parameter",
            spec(json!({"never": {"atom": ["on", "a"]}})),
        ),
        (
            "an extra parameter",
            spec(json!({"never": {"atom": ["clear", "a", "b"]}})),
        ),
        (
            "a wrong action name",
            spec(json!({"forbid": {"action": ["grab", "?b"]}})),
        ),
        (
            "a missing action parameter",
            spec(json!({"forbid": {"action": ["stack", "?x"]}})),
        ),
        (
            "an unknown attribute",
            spec(json!({"never": {"=": [{"attr": ["weight", "?x"]}, 3]}})),
        ),
        (
            "an unknown predicate",
            spec(json!({"never": {"atom": ["under", "a", "b"]}})),
        ),
        (
            "an unknown type",
            spec(
                json!({"never": {"exists": {"vars": [{"var": "?x", "type": "brick"}], "body": {"atom": ["clear", "?x"]}}}}),
            ),
        ),
        (
            "two class keys",
            spec(json!({"never": true, "always": true})),
        ),
        (
            "both unless and until",
            spec(json!({"forbid": {"action": ["pick-up", "a"], "unless": true, "until": true}})),
        ),
    ];
    for (what, j) in bad {
        assert!(!v.is_valid(&j), "{what} passed the schema: {j}");
        // castl's own checker agrees: the same spec is an error, located.
        let dir = tempdir("schema-bad");
        let f = dir.0.join("bad.json");
        std::fs::write(&f, j.to_string()).expect("write");
        let o = castl(&[
            "check",
            d,
            "domains/blocksworld/p04.pddl",
            "--spec",
            f.to_str().expect("path"),
            "--scene",
            "domains/blocksworld/scene-p04.json",
        ]);
        assert_eq!(o.status.code(), Some(2), "{what}: castl check accepted {j}");
    }
}

#[test]
fn the_schema_is_deterministic_and_bad_input_is_a_located_error() {
    let a = castl(&[
        "schema",
        "domains/housechip/domain.pddl",
        "domains/housechip/house1.pddl",
        "--scene",
        "domains/housechip/house1.json",
    ]);
    let b = castl(&[
        "schema",
        "domains/housechip/domain.pddl",
        "domains/housechip/house1.pddl",
        "--scene",
        "domains/housechip/house1.json",
    ]);
    assert_eq!(a.stdout, b.stdout);
    let o = castl(&[
        "schema",
        "domains/housechip/domain.pddl",
        "domains/housechip/nope.pddl",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nope.pddl"), "{}", stderr(&o));
}
