//! Scene files: static attributes of objects, as JSON.
//!
//! ```json
//! {"objects": {"b1": {"color": "red", "size": 2}, "room1": {"has": ["bed", "desk"], "lit": true}}}
//! ```
//! Values are strings, numbers, booleans, or arrays of strings and numbers. Attributes are read
//! by constraint filters at compile time; no solver sees them.

use crate::diag::{Diagnostic, Diagnostics, FileId, Span, codes, did_you_mean, list_names};
use crate::front::spec::json::{attach_pointers, locate};
use crate::ir::Task;
pub use crate::ir::scene::{AttrValue, Scene};
use serde_json::Value;
use std::collections::BTreeMap;

/// Reads a scene against the task's objects.
pub fn parse(file: FileId, text: &str, task: &Task, diags: &mut Diagnostics) -> Option<Scene> {
    let mut local = Diagnostics::new();
    let span = |ptr: &str| {
        let (a, b) = locate(text, ptr).unwrap_or((0, 0));
        Span::new(file, a, b)
    };
    if serde_json::from_str::<serde::de::IgnoredAny>(text).is_ok() {
        if let Some(d) = crate::front::spec::json::duplicate_key_error(file, text, codes::SCENE) {
            diags.push(d);
            return None;
        }
    }
    let value: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            diags.push(
                Diagnostic::error(
                    codes::SCENE,
                    Span::new(file, 0, 0),
                    format!("the scene is not valid JSON: {e}"),
                )
                .with_label("here"),
            );
            return None;
        }
    };
    let Some(objects) = value.get("objects").and_then(Value::as_object) else {
        diags.push(
            Diagnostic::error(
                codes::SCENE,
                span(""),
                "a scene is `{\"objects\": {\"name\": {\"attribute\": value}}}`",
            )
            .with_label("no `objects` object here"),
        );
        return None;
    };
    let mut scene = Scene::default();
    for (name, attrs) in objects {
        let p = format!("/objects/{}", name.replace('~', "~0").replace('/', "~1"));
        let Some(o) = task.find_object(&name.to_lowercase()) else {
            let names: Vec<&str> = task.objects().map(|(_, o)| o.name.as_str()).collect();
            let help =
                did_you_mean(&name.to_lowercase(), names.iter().copied()).unwrap_or_else(|| {
                    format!(
                        "the problem's objects are: {}",
                        list_names(names.iter().copied(), 12)
                    )
                });
            local.push(
                Diagnostic::error(
                    codes::SCENE,
                    span(&p),
                    format!("the scene describes `{name}`, which is not an object of the problem"),
                )
                .with_label("unknown object")
                .with_help(help),
            );
            continue;
        };
        let Some(m) = attrs.as_object() else {
            local.push(
                Diagnostic::error(
                    codes::SCENE,
                    span(&p),
                    format!("the attributes of `{name}` must be an object"),
                )
                .with_label("expected `{...}`"),
            );
            continue;
        };
        let mut out = BTreeMap::new();
        for (k, v) in m {
            let q = format!("{p}/{}", k.replace('~', "~0").replace('/', "~1"));
            match value_of(v) {
                Some(x) => {
                    out.insert(k.to_lowercase(), x);
                }
                None => local.push(
                    Diagnostic::error(
                        codes::SCENE,
                        span(&q),
                        format!("`{k}` of `{name}` has a value castl cannot compare"),
                    )
                    .with_label("not a string, number, boolean or list of them")
                    .with_help(
                        "nested objects are not attributes; flatten them (`\"pose-x\": 0.4`)",
                    ),
                ),
            }
        }
        scene.attrs.insert(o, out);
    }
    attach_pointers(file, text, &mut local);
    let ok = !local.has_errors();
    diags.extend(local);
    ok.then_some(scene)
}

fn value_of(v: &Value) -> Option<AttrValue> {
    Some(match v {
        Value::String(s) => AttrValue::Str(s.to_lowercase()),
        Value::Number(n) => AttrValue::Num(n.as_f64()?),
        Value::Bool(b) => AttrValue::Bool(*b),
        Value::Array(xs) => AttrValue::List(
            xs.iter()
                .map(|x| match value_of(x) {
                    Some(AttrValue::List(_)) | None => None,
                    Some(y) => Some(y),
                })
                .collect::<Option<Vec<_>>>()?,
        ),
        Value::Null | Value::Object(_) => return None,
    })
}
