//! Scene files: static attributes of objects, as JSON.
//!
//! ```json
//! {"objects": {"b1": {"color": "red", "size": 2}, "room1": {"has": ["bed", "desk"], "lit": true}}}
//! ```
//! Values are strings, numbers, booleans, or arrays of strings and numbers. Attributes are read
//! by constraint filters at compile time; no solver sees them.
//!
//! Motion grounding reads geometry from the same file: an object's reserved `"geometry"` entry
//! (a box: its kind, the pose of its centre `[x, y, z]` or `[x, y, z, yaw]`, and its extents, in
//! metres and radians) and a top-level `"robot"` (its base pose and an optional home
//! configuration). Scenes without them read as before.
//!
//! ```json
//! {"robot": {"base": [0, 0, 0, 0]},
//!  "objects": {"t0": {"geometry": {"kind": "table", "pose": [0.5, 0, 0.1], "size": [0.4, 0.6, 0.2]}},
//!              "b1": {"color": "red", "geometry": {"kind": "block", "pose": [0.5, 0, 0.22], "size": [0.04, 0.04, 0.04]}}}}
//! ```
//! Geometry that cannot stand is an error (E0209): a size that is not positive, two boxes that
//! overlap, a block that rests on nothing, a table off the floor.

use crate::diag::{Diagnostic, Diagnostics, FileId, Span, codes, did_you_mean, list_names};
use crate::front::spec::json::{attach_pointers, locate};
pub use crate::ir::scene::{AttrValue, Scene};
use crate::ir::scene::{Body, BodyKind, Map, Pose, Region, RegionKind, Robot};
use crate::ir::{ObjId, Task};
use serde_json::Value;
use std::collections::BTreeMap;

/// Reads a scene against the task's objects.
pub fn parse(file: FileId, text: &str, task: &Task, diags: &mut Diagnostics) -> Option<Scene> {
    let mut local = Diagnostics::new();
    let span = |ptr: &str| {
        let (a, b) = locate(text, ptr).unwrap_or((0, 0));
        Span::new(file, a, b)
    };
    if serde_json::from_str::<serde::de::IgnoredAny>(text).is_ok()
        && let Some(d) = crate::front::spec::json::duplicate_key_error(file, text, codes::SCENE)
    {
        diags.push(d);
        return None;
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
    if let Some(r) = value.get("robot") {
        scene.robot = robot(r, &span, &mut local);
    }
    if let Some(m) = value.get("map") {
        scene.map = map_of(m, &span, &mut local);
    }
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
            if k == "geometry" {
                let region = v
                    .get("kind")
                    .and_then(Value::as_str)
                    .is_some_and(|k| RegionKind::ALL.iter().any(|(_, n)| *n == k));
                if region {
                    if let Some(r) = region_of(name, v, &q, &span, &mut local) {
                        scene.regions.insert(o, r);
                    }
                } else if let Some(b) = body(name, v, &q, &span, &mut local) {
                    scene.bodies.insert(o, b);
                }
                continue;
            }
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
    if !local.has_errors() {
        stands(task, &scene, &mut local);
        map_stands(task, &scene, &mut local);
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

/// Tolerance for resting contact and overlap: a tenth of a millimetre.
const EPS: f64 = 1e-4;

fn geometry_error(span: Span, msg: String, label: &str, help: &str) -> Diagnostic {
    Diagnostic::error(codes::GEOMETRY, span, msg)
        .with_label(label)
        .with_help(help)
}

/// `n` finite numbers at `ptr` (or between `lo` and `n` of them).
fn numbers(
    v: &Value,
    lo: usize,
    n: usize,
    what: &str,
    ptr: &str,
    span: &dyn Fn(&str) -> Span,
    diags: &mut Diagnostics,
) -> Option<Vec<f64>> {
    let xs = v.as_array().and_then(|xs| {
        xs.iter()
            .map(Value::as_f64)
            .collect::<Option<Vec<f64>>>()
            .filter(|xs| (lo..=n).contains(&xs.len()))
    });
    let count = if lo == n {
        format!("{n}")
    } else {
        format!("{lo} or {n}")
    };
    match xs {
        Some(xs) if xs.iter().all(|x| x.is_finite()) => Some(xs),
        _ => {
            diags.push(geometry_error(
                span(ptr),
                format!("{what} must be a list of {count} finite numbers"),
                "not a list of numbers",
                &format!("write it as `[{}]`", vec!["0.1"; lo].join(", ")),
            ));
            None
        }
    }
}

fn pose_of(xs: &[f64]) -> Pose {
    Pose {
        x: xs[0],
        y: xs[1],
        z: xs[2],
        yaw: xs.get(3).copied().unwrap_or(0.0),
    }
}

fn robot(v: &Value, span: &dyn Fn(&str) -> Span, diags: &mut Diagnostics) -> Option<Robot> {
    let Some(m) = v.as_object() else {
        diags.push(geometry_error(
            span("/robot"),
            "`robot` must be an object".into(),
            "expected `{\"base\": [x, y, z, yaw]}`",
            "write `\"robot\": {\"base\": [0, 0, 0, 0]}`",
        ));
        return None;
    };
    let mut base = Pose {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        yaw: 0.0,
    };
    let mut home = None;
    let mut ok = true;
    for (k, x) in m {
        let ptr = format!("/robot/{k}");
        match k.as_str() {
            "base" => match numbers(x, 3, 4, "the robot's base pose", &ptr, span, diags) {
                Some(xs) => base = pose_of(&xs),
                None => ok = false,
            },
            "home" => match numbers(
                x,
                1,
                16,
                "the robot's home configuration",
                &ptr,
                span,
                diags,
            ) {
                Some(xs) => home = Some(xs),
                None => ok = false,
            },
            _ => {
                diags.push(
                    Diagnostic::error(
                        codes::SCENE,
                        span(&ptr),
                        format!("`robot` has no field `{k}`"),
                    )
                    .with_label("unknown field")
                    .with_help(
                        did_you_mean(k, ["base", "home"])
                            .unwrap_or_else(|| "its fields are `base` and `home`".into()),
                    ),
                );
                ok = false;
            }
        }
    }
    ok.then(|| Robot {
        base,
        home,
        span: span("/robot"),
    })
}

fn body(
    name: &str,
    v: &Value,
    ptr: &str,
    span: &dyn Fn(&str) -> Span,
    diags: &mut Diagnostics,
) -> Option<Body> {
    let shape = "`{\"kind\": \"block\", \"pose\": [x, y, z, yaw], \"size\": [dx, dy, dz]}`";
    let Some(m) = v.as_object() else {
        diags.push(geometry_error(
            span(ptr),
            format!("the geometry of `{name}` must be an object"),
            "not an object",
            &format!("write it as {shape}"),
        ));
        return None;
    };
    let (mut kind, mut pose, mut size) = (None, None, None);
    let mut ok = true;
    for (k, x) in m {
        let q = format!("{ptr}/{k}");
        match k.as_str() {
            "kind" => {
                let kinds = BodyKind::ALL
                    .iter()
                    .map(|(_, s)| *s)
                    .chain(RegionKind::ALL.iter().map(|(_, s)| *s));
                match x
                    .as_str()
                    .and_then(|s| BodyKind::ALL.iter().find(|(_, n)| *n == s))
                {
                    Some((kk, _)) => kind = Some(*kk),
                    None => {
                        let got = x.as_str().unwrap_or("");
                        diags.push(geometry_error(
                            span(&q),
                            format!("`{}` is not a kind of body", x),
                            "unknown kind",
                            &did_you_mean(got, kinds.clone()).unwrap_or_else(|| {
                                format!("the kinds are {}", list_names(kinds, 6))
                            }),
                        ));
                        ok = false;
                    }
                }
            }
            "pose" => {
                pose = numbers(x, 3, 4, &format!("the pose of `{name}`"), &q, span, diags);
                ok &= pose.is_some();
            }
            "size" => {
                size = numbers(x, 3, 3, &format!("the size of `{name}`"), &q, span, diags);
                match &size {
                    Some(s) if s.iter().any(|&d| d <= 0.0) => {
                        diags.push(geometry_error(
                            span(&q),
                            format!(
                                "the size of `{name}` must be positive along every axis, not {s:?}"
                            ),
                            "not a positive size",
                            "give the box's full extents in metres, e.g. `[0.04, 0.04, 0.04]`",
                        ));
                        ok = false;
                    }
                    Some(_) => {}
                    None => ok = false,
                }
            }
            _ => {
                diags.push(
                    Diagnostic::error(
                        codes::SCENE,
                        span(&q),
                        format!("a geometry has no field `{k}`"),
                    )
                    .with_label("unknown field")
                    .with_help(
                        did_you_mean(k, ["kind", "pose", "size"])
                            .unwrap_or_else(|| format!("a geometry is {shape}")),
                    ),
                );
                ok = false;
            }
        }
    }
    for (field, missing) in [
        ("kind", kind.is_none()),
        ("pose", pose.is_none()),
        ("size", size.is_none()),
    ] {
        if missing && ok {
            diags.push(geometry_error(
                span(ptr),
                format!("the geometry of `{name}` has no `{field}`"),
                "incomplete geometry",
                &format!("a geometry is {shape}"),
            ));
            ok = false;
        }
    }
    if !ok {
        return None;
    }
    let s = size?;
    Some(Body {
        kind: kind?,
        pose: pose_of(&pose?),
        size: [s[0], s[1], s[2]],
        span: span(ptr),
    })
}

/// The corners of a body's footprint, counter-clockwise.
fn footprint(b: &Body) -> [(f64, f64); 4] {
    let (c, s) = (b.pose.yaw.cos(), b.pose.yaw.sin());
    let (hx, hy) = (b.size[0] / 2.0, b.size[1] / 2.0);
    [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
        .map(|(u, v)| (b.pose.x + c * u - s * v, b.pose.y + s * u + c * v))
}

/// How deep two footprints overlap: the smallest penetration over the separating axes
/// (negative or zero when they are apart or touch).
fn footprint_overlap(a: &Body, b: &Body) -> f64 {
    let (pa, pb) = (footprint(a), footprint(b));
    let mut depth = f64::INFINITY;
    for yaw in [a.pose.yaw, b.pose.yaw] {
        for axis in [(yaw.cos(), yaw.sin()), (-yaw.sin(), yaw.cos())] {
            let proj = |p: &[(f64, f64); 4]| {
                let ds = p.map(|(x, y)| x * axis.0 + y * axis.1);
                (
                    ds.iter().copied().fold(f64::INFINITY, f64::min),
                    ds.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                )
            };
            let ((a0, a1), (b0, b1)) = (proj(&pa), proj(&pb));
            depth = depth.min(a1.min(b1) - a0.max(b0));
        }
    }
    depth
}

/// Whether the point lies on the body's footprint.
fn over(b: &Body, x: f64, y: f64) -> bool {
    let (c, s) = (b.pose.yaw.cos(), b.pose.yaw.sin());
    let (dx, dy) = (x - b.pose.x, y - b.pose.y);
    let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
    u.abs() <= b.size[0] / 2.0 + EPS && v.abs() <= b.size[1] / 2.0 + EPS
}

/// Bodies that overlap, blocks that rest on nothing, tables off the floor.
fn stands(task: &Task, scene: &Scene, diags: &mut Diagnostics) {
    let name = |o| task.object(o).name.as_str();
    let bodies: Vec<(ObjId, &Body)> = scene.bodies.iter().map(|(o, b)| (*o, b)).collect();
    for (i, &(oa, a)) in bodies.iter().enumerate() {
        for &(ob, b) in &bodies[i + 1..] {
            let dz = a.top().min(b.top()) - a.bottom().max(b.bottom());
            let dxy = footprint_overlap(a, b);
            if dz > EPS && dxy > EPS {
                diags.push(
                    geometry_error(
                        b.span,
                        format!(
                            "`{}` and `{}` overlap by {:.1} mm",
                            name(oa),
                            name(ob),
                            1000.0 * dz.min(dxy)
                        ),
                        "overlaps another body",
                        "move one of them: solid boxes may touch but not overlap",
                    )
                    .with_secondary(a.span, format!("`{}` is here", name(oa))),
                );
            }
        }
        match a.kind {
            BodyKind::Table if a.bottom().abs() > EPS => diags.push(geometry_error(
                a.span,
                format!(
                    "the table `{}` does not stand on the floor: its bottom is at z = {:.3} m",
                    name(oa),
                    a.bottom()
                ),
                "off the floor",
                &format!(
                    "a table's pose is its centre: put it at z = {:.3} (half its height)",
                    a.size[2] / 2.0
                ),
            )),
            BodyKind::Block => {
                let rests = bodies.iter().any(|&(os, s)| {
                    os != oa
                        && s.kind != BodyKind::Obstacle
                        && (s.top() - a.bottom()).abs() <= 1e-3
                        && over(s, a.pose.x, a.pose.y)
                });
                if !rests {
                    diags.push(geometry_error(
                        a.span,
                        format!(
                            "the block `{}` rests on nothing: its bottom (z = {:.3} m) meets no table or block top under its centre",
                            name(oa),
                            a.bottom()
                        ),
                        "floating block",
                        "set z to the supporting top plus half the block's height",
                    ));
                }
            }
            _ => {}
        }
    }
}

fn unknown_field(span: Span, what: &str, k: &str, fields: &[&str]) -> Diagnostic {
    Diagnostic::error(codes::SCENE, span, format!("{what} has no field `{k}`"))
        .with_label("unknown field")
        .with_help(
            did_you_mean(k, fields.iter().copied()).unwrap_or_else(|| {
                format!("its fields are {}", list_names(fields.iter().copied(), 8))
            }),
        )
}

fn map_of(v: &Value, span: &dyn Fn(&str) -> Span, diags: &mut Diagnostics) -> Option<Map> {
    let Some(m) = v.as_object() else {
        diags.push(geometry_error(
            span("/map"),
            "`map` must be an object".into(),
            "not an object",
            "write `\"map\": {\"resolution\": 1, \"wall\": 1, \"start\": [x, y]}`",
        ));
        return None;
    };
    let mut out = Map {
        resolution: 1.0,
        wall: 1.0,
        start: [0.0, 0.0],
        obstacles: Vec::new(),
        visit_radius: 5.0,
        span: span("/map"),
    };
    let mut ok = true;
    let mut has_start = false;
    for (k, x) in m {
        let ptr = format!("/map/{k}");
        match k.as_str() {
            "resolution" | "wall" | "visit_radius" => match x.as_f64() {
                Some(r) if r.is_finite() && r > 0.0 => match k.as_str() {
                    "resolution" => out.resolution = r,
                    "wall" => out.wall = r,
                    _ => out.visit_radius = r,
                },
                _ => {
                    diags.push(geometry_error(
                        span(&ptr),
                        format!("`{k}` must be a positive finite number"),
                        "not a positive number",
                        "give it in map units, e.g. `1`",
                    ));
                    ok = false;
                }
            },
            "start" => match numbers(x, 2, 2, "the robot's start", &ptr, span, diags) {
                Some(xs) => {
                    out.start = [xs[0], xs[1]];
                    has_start = true;
                }
                None => ok = false,
            },
            "obstacles" => {
                let Some(xs) = x.as_array() else {
                    diags.push(geometry_error(
                        span(&ptr),
                        "`obstacles` must be a list of rectangles `[x0, y0, x1, y1]`".into(),
                        "not a list",
                        "write `\"obstacles\": [[2, 2, 4, 6]]`",
                    ));
                    ok = false;
                    continue;
                };
                for (i, r) in xs.iter().enumerate() {
                    let p = format!("{ptr}/{i}");
                    match numbers(r, 4, 4, "an obstacle", &p, span, diags) {
                        Some(r) if r[0] < r[2] && r[1] < r[3] => {
                            out.obstacles.push([r[0], r[1], r[2], r[3]])
                        }
                        Some(_) => {
                            diags.push(geometry_error(
                                span(&p),
                                "an obstacle must have x0 < x1 and y0 < y1".into(),
                                "empty rectangle",
                                "write the lower-left corner first: `[x0, y0, x1, y1]`",
                            ));
                            ok = false;
                        }
                        None => ok = false,
                    }
                }
            }
            _ => {
                diags.push(unknown_field(
                    span(&ptr),
                    "`map`",
                    k,
                    &["resolution", "wall", "start", "obstacles", "visit_radius"],
                ));
                ok = false;
            }
        }
    }
    if !has_start && ok {
        diags.push(geometry_error(
            span("/map"),
            "the map has no `start` for the robot".into(),
            "no start",
            "add `\"start\": [x, y]` inside the robot's first room",
        ));
        ok = false;
    }
    ok.then_some(out)
}

fn region_of(
    name: &str,
    v: &Value,
    ptr: &str,
    span: &dyn Fn(&str) -> Span,
    diags: &mut Diagnostics,
) -> Option<Region> {
    let m = v.as_object()?;
    let kind = m
        .get("kind")
        .and_then(Value::as_str)
        .and_then(|s| RegionKind::ALL.iter().find(|(_, n)| *n == s))
        .map(|(k, _)| *k)?;
    let (field, n, shape) = match kind {
        RegionKind::Room => ("rect", 4, "`\"rect\": [x0, y0, x1, y1]`"),
        RegionKind::Door => (
            "gap",
            4,
            "`\"gap\": [x0, y0, x1, y1]` (a segment of a wall)",
        ),
        RegionKind::Key => ("at", 2, "`\"at\": [x, y]`"),
    };
    let mut rect = None;
    let mut locked = None;
    let mut ok = true;
    for (k, x) in m {
        let q = format!("{ptr}/{k}");
        match k.as_str() {
            "kind" => {}
            "locked" if kind == RegionKind::Door => match x.as_bool() {
                Some(b) => locked = Some(b),
                None => {
                    diags.push(geometry_error(
                        span(&q),
                        "`locked` must be true or false".into(),
                        "not a boolean",
                        "write `\"locked\": true`",
                    ));
                    ok = false;
                }
            },
            f if f == field => match numbers(
                x,
                n,
                n,
                &format!("the {field} of `{name}`"),
                &q,
                span,
                diags,
            ) {
                Some(xs) if n == 2 => rect = Some([xs[0], xs[1], xs[0], xs[1]]),
                Some(xs) => rect = Some([xs[0], xs[1], xs[2], xs[3]]),
                None => ok = false,
            },
            _ => {
                let mut fields = vec!["kind", field];
                if kind == RegionKind::Door {
                    fields.push("locked");
                }
                diags.push(unknown_field(
                    span(&q),
                    &format!("a {}", kind.name()),
                    k,
                    &fields,
                ));
                ok = false;
            }
        }
    }
    let Some(mut r) = rect else {
        if ok {
            diags.push(geometry_error(
                span(ptr),
                format!("the {} `{name}` has no `{field}`", kind.name()),
                "incomplete geometry",
                &format!("give it {shape}"),
            ));
        }
        return None;
    };
    match kind {
        RegionKind::Room if !(r[0] < r[2] && r[1] < r[3]) => {
            diags.push(geometry_error(
                span(&format!("{ptr}/rect")),
                format!("the room `{name}` must have x0 < x1 and y0 < y1"),
                "empty rectangle",
                "write the lower-left corner first: `[x0, y0, x1, y1]`",
            ));
            ok = false;
        }
        RegionKind::Door => {
            // A segment, stored with its ends in order.
            if r[0] > r[2] || r[1] > r[3] {
                r = [r[2], r[3], r[0], r[1]];
            }
            let horizontal = r[1] == r[3] && r[0] < r[2];
            let vertical = r[0] == r[2] && r[1] < r[3];
            if !horizontal && !vertical {
                diags.push(geometry_error(
                    span(&format!("{ptr}/gap")),
                    format!(
                        "the door `{name}` must be a horizontal or vertical gap of some length"
                    ),
                    "not a wall segment",
                    "give the two ends of the gap on the wall the rooms share: `[20, 8, 20, 12]`",
                ));
                ok = false;
            }
        }
        _ => {}
    }
    ok.then(|| Region {
        kind,
        rect: r,
        locked,
        span: span(ptr),
    })
}

/// Rooms that overlap, doors not in a shared wall, keys and the start inside walls.
fn map_stands(task: &Task, scene: &Scene, diags: &mut Diagnostics) {
    let name = |o: ObjId| task.object(o).name.as_str();
    let wall = scene.map.as_ref().map_or(1.0, |m| m.wall);
    let rooms: Vec<(ObjId, &Region)> = scene
        .regions
        .iter()
        .filter(|(_, r)| r.kind == RegionKind::Room)
        .map(|(o, r)| (*o, r))
        .collect();
    for (i, &(oa, a)) in rooms.iter().enumerate() {
        for &(ob, b) in &rooms[i + 1..] {
            let dx = a.rect[2].min(b.rect[2]) - a.rect[0].max(b.rect[0]);
            let dy = a.rect[3].min(b.rect[3]) - a.rect[1].max(b.rect[1]);
            if dx > EPS && dy > EPS {
                diags.push(
                    geometry_error(
                        b.span,
                        format!(
                            "the rooms `{}` and `{}` overlap ({dx} × {dy})",
                            name(oa),
                            name(ob)
                        ),
                        "overlaps another room",
                        "rooms may share a wall but not floor: move one of them",
                    )
                    .with_secondary(a.span, format!("`{}` is here", name(oa))),
                );
            }
        }
    }
    let inside = |x: f64, y: f64| {
        rooms
            .iter()
            .find(|(_, r)| r.holds(x, y, wall / 2.0))
            .map(|(o, _)| *o)
    };
    for (&o, r) in &scene.regions {
        match r.kind {
            RegionKind::Door => {
                let on = scene.door_rooms(r);
                if on.len() != 2 {
                    let msg = if on.is_empty() {
                        format!(
                            "the door `{}` is not in a wall: its gap lies on no room's edge",
                            name(o)
                        )
                    } else if on.len() == 1 {
                        format!(
                            "the door `{}` is in an outer wall: only `{}` has that edge",
                            name(o),
                            name(on[0])
                        )
                    } else {
                        format!(
                            "the door `{}` lies on the edges of {} rooms",
                            name(o),
                            on.len()
                        )
                    };
                    diags.push(geometry_error(
                        r.span,
                        msg,
                        "not a door between two rooms",
                        "put the gap on the wall two rooms share, within both rooms' edges",
                    ));
                }
            }
            RegionKind::Key if inside(r.rect[0], r.rect[1]).is_none() => {
                diags.push(geometry_error(
                    r.span,
                    format!(
                        "the key `{}` at ({}, {}) is inside a wall or outside every room",
                        name(o),
                        r.rect[0],
                        r.rect[1]
                    ),
                    "not in a room",
                    &format!(
                        "put it at least {} (half a wall) inside a room's edges",
                        wall / 2.0
                    ),
                ));
            }
            _ => {}
        }
    }
    if let Some(m) = &scene.map
        && !rooms.is_empty()
        && inside(m.start[0], m.start[1]).is_none()
    {
        diags.push(geometry_error(
            m.span,
            format!(
                "the robot's start ({}, {}) is inside a wall or outside every room",
                m.start[0], m.start[1]
            ),
            "not in a room",
            "put the start inside the first room, away from its walls",
        ));
    }
}
