//! A JSON Schema (draft 2020-12) of the constraint spec's JSON form, specialised to one task:
//! predicates and actions with their arities, each argument limited to a variable or an
//! object of the parameter's type, the attribute names and values of the scene, the domain's
//! types. A spec that validates can still be wrong (a variable of the wrong type, a formula
//! that means something else), but it cannot name an object, predicate, action or attribute
//! that does not exist, nor give one the wrong number of arguments: the two failures the
//! CaStL paper saw most from LLMs. `castl schema` prints it; the LLM front end sends it as the
//! structured-output format where the server takes one.

use crate::ir::scene::{AttrValue, Scene};
use crate::ir::{Param, Task, TypeSpec};
use serde_json::{Map, Value, json};
use std::collections::BTreeSet;

const VAR: &str = "^\\?[A-Za-z][A-Za-z0-9_-]*$";

/// The schema of a spec for `task` with `scene`.
pub fn spec_schema(task: &Task, scene: &Scene) -> Value {
    let d = &task.domain;
    let mut defs = Map::new();
    defs.insert("var".into(), json!({"type": "string", "pattern": VAR}));
    // One argument definition per type spec met in a signature.
    let mut arg_defs: BTreeSet<String> = BTreeSet::new();
    let mut arg = |ty: &TypeSpec, defs: &mut Map<String, Value>| -> Value {
        let key = format!(
            "arg-{}",
            ty.0.iter()
                .map(|&t| d.type_name(t))
                .collect::<Vec<_>>()
                .join("-or-")
        );
        if arg_defs.insert(key.clone()) {
            let objs: Vec<&str> = task
                .objects_of(ty)
                .map(|o| task.object(o).name.as_str())
                .collect();
            let v = if objs.is_empty() {
                json!({"$ref": "#/$defs/var"})
            } else {
                json!({"anyOf": [{"$ref": "#/$defs/var"}, {"enum": objs}]})
            };
            defs.insert(key.clone(), v);
        }
        json!({"$ref": format!("#/$defs/{key}")})
    };
    let app = |name: &str, args: Vec<Value>| -> Value {
        let n = args.len() + 1;
        let mut items = vec![json!({"const": name})];
        items.extend(args);
        json!({"type": "array", "prefixItems": items, "items": false, "minItems": n, "maxItems": n})
    };
    let sig = |ps: &[Param],
               arg: &mut dyn FnMut(&TypeSpec, &mut Map<String, Value>) -> Value,
               defs: &mut Map<String, Value>| {
        ps.iter().map(|p| arg(&p.ty, defs)).collect::<Vec<_>>()
    };

    // Attributes: names, and which are flags (booleans) or lists.
    let mut names: BTreeSet<&str> = BTreeSet::new();
    let mut values: BTreeSet<String> = BTreeSet::new();
    let mut numbers = false;
    for m in scene.attrs.values() {
        for (k, v) in m {
            names.insert(k);
            collect(v, &mut values, &mut numbers);
        }
    }
    let kind_of = |name: &str, f: fn(&AttrValue) -> bool| {
        scene.attrs.values().filter_map(|m| m.get(name)).all(f)
    };
    let any = json!({"$ref": "#/$defs/arg-object"});
    let _ = arg(&TypeSpec::object(), &mut defs);

    let mut atoms: Vec<Value> = Vec::new();
    for p in &d.predicates {
        let a = sig(&p.params, &mut arg, &mut defs);
        atoms.push(app(&p.name, a));
    }
    for n in &names {
        if kind_of(n, |v| matches!(v, AttrValue::Bool(_))) {
            atoms.push(app(n, vec![any.clone()]));
        } else if kind_of(n, |v| matches!(v, AttrValue::List(_))) {
            atoms.push(app(n, vec![any.clone(), json!({"$ref": "#/$defs/value"})]));
        }
    }
    let mut actions: Vec<Value> = Vec::new();
    for a in &d.actions {
        let s = sig(&a.params, &mut arg, &mut defs);
        actions.push(app(&a.name, s));
    }
    let mut value = Vec::new();
    if !values.is_empty() {
        value.push(json!({"enum": values.iter().collect::<Vec<_>>()}));
    }
    if numbers {
        value.push(json!({"type": "number"}));
    }
    // No values at all: nothing is one.
    defs.insert(
        "value".into(),
        if value.is_empty() {
            json!({"not": {}})
        } else {
            json!({"anyOf": value})
        },
    );
    defs.insert(
        "attr".into(),
        if names.is_empty() {
            json!({"not": {}})
        } else {
            json!({"type": "object", "properties": {"attr": {
                "type": "array",
                "prefixItems": [{"enum": names.iter().collect::<Vec<_>>()}, any],
                "items": false, "minItems": 2, "maxItems": 2}},
                "required": ["attr"], "additionalProperties": false})
        },
    );
    defs.insert(
        "term".into(),
        json!({"anyOf": [any, {"$ref": "#/$defs/attr"}, {"$ref": "#/$defs/value"}]}),
    );
    let types: Vec<&str> = d.types.iter().map(|t| t.name.as_str()).collect();
    defs.insert(
        "quant".into(),
        json!({"type": "object", "properties": {
            "vars": {"type": "array", "minItems": 1, "items": {
                "type": "object",
                "properties": {"var": {"$ref": "#/$defs/var"}, "type": {"enum": types}},
                "required": ["var", "type"], "additionalProperties": false}},
            "where": {"$ref": "#/$defs/formula"}},
            "required": ["vars"], "additionalProperties": false}),
    );
    let one = |k: &str, v: Value| -> Value {
        json!({"type": "object", "properties": {k: v}, "required": [k], "additionalProperties": false})
    };
    let f = json!({"$ref": "#/$defs/formula"});
    let fs = json!({"type": "array", "items": f});
    let pair = |a: Value, b: Value| json!({"type": "array", "prefixItems": [a, b], "items": false, "minItems": 2, "maxItems": 2});
    let steps = json!({"type": "integer", "minimum": 0});
    let mut formulas = vec![
        json!({"type": "boolean"}),
        one("atom", json!({"anyOf": atoms})),
        one("not", f.clone()),
        one("and", fs.clone()),
        one("or", fs.clone()),
        one("implies", pair(f.clone(), f.clone())),
    ];
    for q in ["forall", "exists"] {
        formulas.push(one(
            q,
            json!({"type": "object", "properties": {
                "vars": {"$ref": "#/$defs/quant/properties/vars"},
                "where": f, "body": f},
                "required": ["vars", "body"], "additionalProperties": false}),
        ));
    }
    let t = json!({"$ref": "#/$defs/term"});
    for op in ["=", "!=", "<", "<=", ">", ">="] {
        formulas.push(one(op, pair(t.clone(), t.clone())));
    }
    defs.insert("formula".into(), json!({"anyOf": formulas}));

    // Constraints: one class key, an optional label and prefix.
    let forbid = json!({"type": "object", "properties": {
        "action": {"anyOf": actions},
        "where": f, "unless": f, "until": f},
        "required": ["action"], "additionalProperties": false,
        "not": {"required": ["unless", "until"]}});
    let triple = |a: Value, b: Value, c: Value| json!({"type": "array", "prefixItems": [a, b, c], "items": false, "minItems": 3, "maxItems": 3});
    let classes: Vec<(&str, Value)> = vec![
        ("goal", f.clone()),
        ("always", f.clone()),
        ("never", f.clone()),
        ("forbid", forbid),
        ("sometime", f.clone()),
        ("at-most-once", f.clone()),
        ("sometime-before", pair(f.clone(), f.clone())),
        ("sometime-after", pair(f.clone(), f.clone())),
        ("at-end", f.clone()),
        ("within", pair(steps.clone(), f.clone())),
        ("always-within", triple(steps.clone(), f.clone(), f.clone())),
        (
            "hold-during",
            triple(steps.clone(), steps.clone(), f.clone()),
        ),
        ("hold-after", pair(steps, f.clone())),
    ];
    let constraint: Vec<Value> = classes
        .into_iter()
        .map(|(k, v)| {
            json!({"type": "object", "properties": {
                "label": {"type": "string", "pattern": "^[A-Za-z][A-Za-z0-9_-]*$"},
                "prefix": {"type": "array", "items": {"$ref": "#/$defs/quant"}},
                k: v},
                "required": [k], "additionalProperties": false})
        })
        .collect();
    defs.insert("constraint".into(), json!({"anyOf": constraint}));
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": format!("castl constraint spec for problem {} of domain {}", task.problem.name, d.name),
        "type": "object",
        "properties": {"constraints": {"type": "array", "items": {"$ref": "#/$defs/constraint"}}},
        "required": ["constraints"],
        "additionalProperties": false,
        "$defs": Value::Object(defs),
    })
}

fn collect(v: &AttrValue, out: &mut BTreeSet<String>, numbers: &mut bool) {
    match v {
        AttrValue::Str(s) => {
            out.insert(s.clone());
        }
        AttrValue::Num(_) => *numbers = true,
        AttrValue::Bool(_) => {}
        AttrValue::List(xs) => xs.iter().for_each(|x| collect(x, out, numbers)),
    }
}
