//! What a TAMP run shows a person: the summary text, one JSON object with everything, the
//! trajectories as JSON, and SVG pictures: a top and a side view of the scene before each step
//! with the gripper's path, and one per lemma with the blocked grasp marked.

use super::{Cause, Motions, Report, Scenery, Snapshot, Verdict};
use crate::ir::scene::{AttrValue, BodyKind, Scene};
use crate::ir::trajectory::StepMotion;
use crate::ir::{ObjId, Task};
use crate::motion::panda;
use serde_json::{Value, json};
use std::fmt::Write;

fn secs(d: std::time::Duration) -> f64 {
    (d.as_secs_f64() * 1000.0).round() / 1000.0
}

/// The times, on one line (kept apart from [`summary`], whose text is the same on every run).
pub fn times(r: &Report) -> String {
    format!(
        "time: task planning {:.3} s, motion {:.3} s, motion check {:.3} s",
        secs(r.task_time),
        secs(r.motion_time),
        secs(r.check_time)
    )
}

/// The account after the plan (`;` lines when printed with it): the same bytes for the same
/// input and seed.
pub fn summary(r: &Report) -> String {
    let mut s = String::new();
    let head = match &r.verdict {
        Verdict::Solved { motions, .. } => format!(
            "castl tamp: motion-feasible plan; every step's motion ({} steps) passed the independent motion check",
            motions.len()
        ),
        Verdict::NoPlan {
            bound,
            constraint_names,
            ..
        } => {
            let mut h = format!("no motion-feasible plan of up to {bound} steps");
            // Many lemmas read as a range (a long loop learns hundreds).
            let lemmas: Vec<String> = if r.lemmas.len() > 3 {
                let ids: Vec<usize> = r.lemmas.iter().map(|l| l.id.0 + 1).collect();
                vec![format!(
                    "lemmas {} to {} ({} in all)",
                    ids.iter().min().unwrap_or(&1),
                    ids.iter().max().unwrap_or(&1),
                    ids.len()
                )]
            } else {
                r.lemmas
                    .iter()
                    .map(|l| format!("lemma {}", l.id.0 + 1))
                    .collect()
            };
            let mut why: Vec<String> = lemmas;
            why.extend(
                constraint_names
                    .iter()
                    .map(|c| format!("the constraint `{c}`")),
            );
            match why.len() {
                0 => {}
                1 => {
                    let _ = write!(h, ": {} rules out every plan", why[0]);
                }
                n => {
                    let _ = write!(
                        h,
                        ": {} and {} rule out every plan",
                        why[..n - 1].join(", "),
                        why[n - 1]
                    );
                }
            }
            h
        }
        Verdict::Timeout => "no motion-feasible plan found: the time limit ran out".to_string(),
        Verdict::MotionFailed { step, why } => {
            format!("the given plan has no motion at step {}: {why}", step + 1)
        }
    };
    let _ = writeln!(s, "{head}");
    let plans = format!(
        "{} task plan{}, {} lemma{}",
        r.attempts,
        if r.attempts == 1 { "" } else { "s" },
        r.lemmas.len(),
        if r.lemmas.len() == 1 { "" } else { "s" },
    );
    let _ = match r.kind {
        super::Kind::Arm => writeln!(
            s,
            "{plans}, {} motion queries, {} IK calls, {} collision checks",
            r.stats.queries, r.stats.ik_calls, r.stats.collision_checks
        ),
        super::Kind::Base => writeln!(s, "{plans}, {} path searches (A*)", r.stats.queries),
    };
    for l in &r.lemmas {
        let when = if l.facts.is_empty() {
            String::new()
        } else {
            format!(" while {}", l.facts.join(" and "))
        };
        let _ = writeln!(
            s,
            "lemma {}: never {}{when} (plan {}, step {}: {})",
            l.id.0 + 1,
            l.action,
            l.attempt,
            l.step + 1,
            l.cause
        );
    }
    s
}

fn waypoints(m: &StepMotion) -> Value {
    Value::Array(
        m.segments
            .iter()
            .map(|seg| {
                json!({
                    "phase": seg.phase.name(),
                    "opening": round(seg.opening),
                    "waypoints": seg.waypoints.iter().map(|q| q.iter().map(|x| round(*x)).collect::<Vec<_>>()).collect::<Vec<_>>(),
                })
            })
            .collect(),
    )
}

/// Numbers to 6 decimals (micro-radians, micrometres): stable output to diff.
pub(super) fn round(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// Everything as one object.
pub fn json(task: &Task, r: &Report) -> Value {
    let name = |o: ObjId| task.object(o).name.clone();
    let verdict = match &r.verdict {
        Verdict::Solved { .. } => "solved",
        Verdict::NoPlan { .. } => "no-plan",
        Verdict::Timeout => "timeout",
        Verdict::MotionFailed { .. } => "motion-failed",
    };
    let plan: Vec<Value> = match &r.verdict {
        Verdict::Solved { text, motions, .. } => {
            let steps = text.lines().filter(|l| !l.starts_with(';'));
            match motions {
                Motions::Arm { motions, .. } => steps
                    .zip(motions)
                    .map(|(a, m)| {
                        json!({
                            "action": a,
                            "block": name(m.block),
                            "segments": m.segments.len(),
                            "waypoints": m.segments.iter().map(|s| s.waypoints.len()).sum::<usize>(),
                        })
                    })
                    .collect(),
                Motions::Base { routes, .. } => steps
                    .zip(routes)
                    .map(|(a, r)| {
                        let len: f64 = r
                            .points
                            .windows(2)
                            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                            .sum();
                        json!({
                            "action": a,
                            "points": r.points.len(),
                            "length": round(len),
                        })
                    })
                    .collect(),
            }
        }
        _ => Vec::new(),
    };
    let mut v = json!({
        "verdict": verdict,
        "plan": plan,
        "steps": r.steps.iter().map(|s| json!({
            "step": s.step + 1,
            "action": s.action,
            "motion": if s.ok { "ok" } else { "failed" },
            "failure": s.failure,
            "tries": s.tries,
        })).collect::<Vec<_>>(),
        "lemmas": r.lemmas.iter().map(|l| json!({
            "id": l.id.0 + 1,
            "plan": l.attempt,
            "step": l.step + 1,
            "action": l.action,
            "while": l.facts,
            "cause": l.cause,
            "kind": kind(&l.failure),
        })).collect::<Vec<_>>(),
        "counts": {
            "task_plans": r.attempts,
            "lemmas": r.lemmas.len(),
            "motion_queries": r.stats.queries,
            "ik_calls": r.stats.ik_calls,
            "collision_checks": r.stats.collision_checks,
        },
        "times": {
            "task_planning_s": secs(r.task_time),
            "motion_s": secs(r.motion_time),
            "motion_check_s": secs(r.check_time),
        },
    });
    if let Verdict::NoPlan {
        bound,
        constraint_names,
        ..
    } = &r.verdict
    {
        v["bound"] = json!(bound);
        v["ruled_out_by"] = json!({
            "lemmas": r.lemmas.iter().map(|l| l.id.0 + 1).collect::<Vec<_>>(),
            "constraints": constraint_names,
        });
    }
    v
}

fn kind(c: &Cause) -> &'static str {
    use crate::motion::Failure::*;
    let f = match c {
        Cause::Arm(f) => f,
        Cause::Base(r) if r.walled => return "walled-off",
        Cause::Base(_) => return "path-blocked",
    };
    match f {
        GraspBlocked { .. } => "grasp-blocked",
        TooWide { .. } => "too-wide",
        Unreachable { .. } => "unreachable",
        NoPlacement { .. } => "no-placement",
        PlaceBlocked { .. } => "placement-blocked",
        NoPath { .. } => "no-path",
        Inconsistent(_) => "inconsistent",
    }
}

/// The files `--out` writes: for the arm, `trajectory.json`, `step-NN.svg` per step,
/// `final.svg` and `lemma-NN.svg` per lemma; for HouseChip, `route.json`, `map-NN.svg` per
/// step, `final.svg` and `lemma-NN.svg`.
pub fn files(task: &Task, scene: &Scene, r: &Report) -> Vec<(String, String)> {
    match r.kind {
        super::Kind::Arm => arm_files(task, scene, r),
        super::Kind::Base => super::house_picture::files(task, scene, r),
    }
}

fn arm_files(task: &Task, scene: &Scene, r: &Report) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let base = super::base_of(scene);
    if let Verdict::Solved {
        text,
        motions: Motions::Arm { motions, poses },
        ..
    } = &r.verdict
    {
        let steps: Vec<&str> = text.lines().filter(|l| !l.starts_with(';')).collect();
        let t = json!({
            "joints": ["panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4", "panda_joint5", "panda_joint6", "panda_joint7"],
            "units": "radians; opening in metres",
            "steps": motions.iter().zip(&steps).map(|(m, a)| json!({
                "action": a,
                "segments": waypoints(m),
            })).collect::<Vec<_>>(),
        });
        out.push((
            "trajectory.json".to_string(),
            format!("{}\n", serde_json::to_string_pretty(&t).unwrap_or_default()),
        ));
        for (i, m) in motions.iter().enumerate() {
            let path: Vec<[f64; 3]> = m
                .segments
                .iter()
                .flat_map(|s| s.waypoints.iter())
                .map(|q| {
                    let p = panda::fk(&base, q).tcp.translation.vector;
                    [p.x, p.y, p.z]
                })
                .collect();
            let title = format!("step {}: {}", i + 1, steps.get(i).unwrap_or(&""));
            let svg = draw(task, scene, &poses[i], &title, &path, None);
            out.push((format!("step-{:02}.svg", i + 1), svg));
        }
        if let Some(last) = poses.last() {
            out.push((
                "final.svg".to_string(),
                draw(task, scene, last, "the end", &[], None),
            ));
        }
    }
    for l in &r.lemmas {
        let Scenery::Arm(poses) = &l.scenery else {
            continue;
        };
        let (target, by) = match &l.failure {
            Cause::Arm(crate::motion::Failure::GraspBlocked { block, by }) => {
                (Some(*block), by.clone())
            }
            Cause::Arm(
                crate::motion::Failure::NoPlacement { onto, by }
                | crate::motion::Failure::PlaceBlocked { onto, by },
            ) => (Some(*onto), by.clone()),
            _ => (None, Vec::new()),
        };
        let title = format!("lemma {}: {} fails: {}", l.id.0 + 1, l.action, l.cause);
        let mark = target.map(|t| (t, by));
        out.push((
            format!("lemma-{:02}.svg", l.id.0 + 1),
            draw(task, scene, poses, &title, &[], mark.as_ref()),
        ));
    }
    out
}

/// An object's `color` attribute when it is a plain colour name (never markup), else `default`.
pub(super) fn colour_or(scene: &Scene, o: ObjId, default: &str) -> String {
    match scene.get(o, "color") {
        Some(AttrValue::Str(c)) if c.chars().all(|ch| ch.is_ascii_alphanumeric()) => c.clone(),
        _ => default.into(),
    }
}

fn colour(scene: &Scene, o: ObjId, kind: BodyKind) -> String {
    let default = match kind {
        BodyKind::Table => "#c8b89a",
        BodyKind::Obstacle => "#777",
        BodyKind::Block => "#9ab",
    };
    colour_or(scene, o, default)
}

/// The opening of a picture: the canvas, a white ground and the title.
pub(super) fn svg_open(w: f64, h: f64, title: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n<text x=\"10\" y=\"20\" font-size=\"14\">{}</text>\n",
        esc(title)
    )
}

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A top view (x right, y up) beside a side view (x right, z up), 1 px per 2 mm.
fn draw(
    task: &Task,
    scene: &Scene,
    poses: &Snapshot,
    title: &str,
    path: &[[f64; 3]],
    mark: Option<&(ObjId, Vec<ObjId>)>,
) -> String {
    // One scale for both views: 400 px per metre.
    let scale = 400.0;
    let (w, h) = (1000.0, 560.0);
    // Top view: x in [-0.1, 1.0] → [20, 460], y in [-0.6, 0.6] → [540, 60] (y up).
    let tx = |x: f64| 20.0 + (x + 0.1) * scale;
    let ty = |y: f64| 300.0 - y * scale;
    // Side view: x → [520, 960], z in [0, 1.0] → [540, 140].
    let sx = |x: f64| 520.0 + (x + 0.1) * scale;
    let sz = |z: f64| 540.0 - z * scale;
    let mut s = svg_open(w, h, title);
    let _ = writeln!(
        s,
        r##"<text x="10" y="40" fill="#555">top view (x →, y ↑)</text><text x="510" y="40" fill="#555">side view (x →, z ↑)</text>"##
    );
    let _ = writeln!(
        s,
        r##"<line x1="500" y1="30" x2="500" y2="{h}" stroke="#ddd"/>"##
    );
    // The robot's base.
    let base = super::base_of(scene).translation.vector;
    let _ = writeln!(
        s,
        r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#444"/><text x="{:.1}" y="{:.1}" fill="#444">robot</text>"##,
        tx(base.x),
        ty(base.y),
        0.09 * scale,
        tx(base.x) - 18.0,
        ty(base.y) + 50.0
    );
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#444"/>"##,
        sx(base.x - 0.09),
        sz(0.333),
        0.18 * scale,
        0.333 * scale
    );
    let mut order: Vec<(&ObjId, &crate::ir::scene::Body)> = scene.bodies.iter().collect();
    // Tables first, then by height: upper blocks drawn over lower ones.
    order.sort_by(|a, b| {
        let za = poses.get(a.0).map_or(0.0, |p| p.z);
        let zb = poses.get(b.0).map_or(0.0, |p| p.z);
        za.total_cmp(&zb)
    });
    for (&o, b) in order {
        let Some(p) = poses.get(&o) else { continue };
        let fill = colour(scene, o, b.kind);
        let (stroke, sw) = match mark {
            Some((t, _)) if *t == o => ("#000", 3.0),
            Some((_, by)) if by.contains(&o) => ("#c0c", 2.5),
            _ => ("#333", 0.8),
        };
        let (c, si) = (p.yaw.cos(), p.yaw.sin());
        let (hx, hy) = (b.size[0] / 2.0, b.size[1] / 2.0);
        let pts: Vec<String> = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
            .iter()
            .map(|(u, v)| {
                format!(
                    "{:.1},{:.1}",
                    tx(p.x + c * u - si * v),
                    ty(p.y + si * u + c * v)
                )
            })
            .collect();
        let name = &task.object(o).name;
        let _ = writeln!(
            s,
            r##"<polygon points="{}" fill="{fill}" fill-opacity="0.85" stroke="{stroke}" stroke-width="{sw}"><title>{}</title></polygon>"##,
            pts.join(" "),
            esc(name)
        );
        // Side view: the box's extent along x.
        let ext = (hx * c).abs() + (hy * si).abs();
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{fill}" fill-opacity="0.85" stroke="{stroke}" stroke-width="{sw}"/>"##,
            sx(p.x - ext),
            sz(p.z + b.size[2] / 2.0),
            2.0 * ext * scale,
            b.size[2] * scale
        );
        if b.kind == BodyKind::Table {
            let _ = writeln!(
                s,
                r##"<text x="{:.1}" y="{:.1}" fill="#555">{}</text>"##,
                tx(p.x) - 20.0,
                ty(p.y) + hy * scale + 14.0,
                esc(name)
            );
        }
    }
    if let Some((t, by)) = mark
        && let Some(p) = poses.get(t)
    {
        let (x, y) = (tx(p.x), ty(p.y));
        let _ = writeln!(
            s,
            r##"<path d="M{:.1},{:.1} l12,12 m-12,0 l12,-12" stroke="#000" stroke-width="2.5" transform="translate(-6,-6)"/>"##,
            x, y
        );
        let names: Vec<&str> = by.iter().map(|&o| task.object(o).name.as_str()).collect();
        let _ = writeln!(
            s,
            r##"<text x="10" y="{:.0}" fill="#c0c">blocked by (magenta): {}</text>"##,
            h - 12.0,
            esc(&names.join(", "))
        );
    }
    if path.len() > 1 {
        let top: Vec<String> = path
            .iter()
            .map(|p| format!("{:.1},{:.1}", tx(p[0]), ty(p[1])))
            .collect();
        let side: Vec<String> = path
            .iter()
            .map(|p| format!("{:.1},{:.1}", sx(p[0]), sz(p[2])))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#06c" stroke-width="1.5"/>"##,
            top.join(" ")
        );
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#06c" stroke-width="1.5"/>"##,
            side.join(" ")
        );
        let _ = writeln!(
            s,
            r##"<text x="10" y="{:.0}" fill="#06c">blue: the gripper's path (tool centre point)</text>"##,
            h - 28.0
        );
    }
    s.push_str("</svg>\n");
    s
}
