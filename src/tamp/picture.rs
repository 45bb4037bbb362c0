//! What a TAMP run shows a person: the summary text, one JSON object with everything, the
//! trajectories as JSON, and SVG pictures: a top view and one side view per table before each
//! step with the gripper's path and the arm at the grasp, and one per lemma with the blocked
//! grasp marked.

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

/// "lemma 1", "lemmas 1 and 4", "lemmas 1, 4 and 7", or for many "lemmas 2 to 18 (17 in
/// all)".
fn lemma_list(ids: &[crate::encode::LemmaId]) -> String {
    let mut ids: Vec<usize> = ids.iter().map(|l| l.0 + 1).collect();
    ids.sort_unstable();
    let contiguous = ids.windows(2).all(|w| w[1] == w[0] + 1);
    match ids.as_slice() {
        [] => String::new(),
        [one] => format!("lemma {one}"),
        [first, .., last] if ids.len() > 8 || (ids.len() > 3 && contiguous) => {
            format!("lemmas {first} to {last} ({} in all)", ids.len())
        }
        [init @ .., last] => {
            let init: Vec<String> = init.iter().map(usize::to_string).collect();
            format!("lemmas {} and {last}", init.join(", "))
        }
    }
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
        Verdict::Infeasible {
            bound,
            core,
            constraint_names,
        } => {
            let mut why: Vec<String> = Vec::new();
            if !core.lemmas.is_empty() {
                why.push(lemma_list(&core.lemmas));
            }
            why.extend(
                constraint_names
                    .iter()
                    .map(|c| format!("the constraint `{c}`")),
            );
            let mut h = if core.lemmas.is_empty() {
                format!(
                    "infeasible: no task plan of up to {bound} steps satisfies the goal and the constraints"
                )
            } else {
                format!(
                    "infeasible: no motion-feasible plan of up to {bound} steps (every lemma used is sound)"
                )
            };
            match why.len() {
                0 => h.push_str(": the goal is not reachable within the bound"),
                1 if core.lemmas.len() > 1 => {
                    let _ = write!(h, ": {} rule out every plan", why[0]);
                }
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
        Verdict::NotFound { bound, heuristic } => {
            let mut h = match bound {
                Some(b) => format!(
                    "not found: no motion-feasible plan of up to {b} steps found with the largest sampling budgets"
                ),
                None => {
                    "not found: no motion-feasible plan found within the time limit".to_string()
                }
            };
            if !heuristic.is_empty() {
                let _ = write!(
                    h,
                    "; the heuristic {} in force may have cut one off",
                    lemma_list(heuristic)
                );
            }
            h
        }
        Verdict::MotionFailed { step, why } => {
            format!("the given plan has no motion at step {}: {why}", step + 1)
        }
    };
    let _ = writeln!(s, "{head}");
    let sound = r.lemmas.iter().filter(|l| l.sound).count();
    let mut plans = format!(
        "{} task plan{}, {} lemma{} ({sound} sound)",
        r.attempts,
        if r.attempts == 1 { "" } else { "s" },
        r.lemmas.len(),
        if r.lemmas.len() == 1 { "" } else { "s" },
    );
    if r.resamples > 0 {
        let _ = write!(plans, ", {} groundings re-sampled", r.resamples);
    }
    if r.rounds > 0 {
        let _ = write!(
            plans,
            ", heuristic lemmas retracted {} time{} (budgets ×{})",
            r.rounds,
            if r.rounds == 1 { "" } else { "s" },
            1u64 << r.rounds.min(63)
        );
    }
    let _ = match r.kind {
        super::Kind::Arm => writeln!(
            s,
            "{plans}, {} motion queries, {} IK calls, {} collision checks",
            r.stats.queries, r.stats.ik_calls, r.stats.collision_checks
        ),
        super::Kind::Base => writeln!(s, "{plans}, {} path searches (A*)", r.stats.queries),
    };
    for l in &r.lemmas {
        let mut conds = l.facts.clone();
        conds.extend(l.history.iter().cloned());
        let when = if conds.is_empty() {
            String::new()
        } else {
            format!(" while {}", conds.join(" and "))
        };
        let trust = match (l.sound, l.in_force) {
            (true, _) => "sound",
            (false, true) => "heuristic",
            (false, false) => "heuristic, retracted",
        };
        let at = if l.attempt == 0 {
            "before planning".to_string()
        } else {
            format!("plan {}, step {}", l.attempt, l.step + 1)
        };
        let _ = writeln!(
            s,
            "lemma {} ({trust}): never {}{when} ({at}: {})",
            l.id.0 + 1,
            l.action,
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
    let verdict = r.verdict.name();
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
            "history": l.history,
            "sound": l.sound,
            "trust": l.trust,
            "in_force": l.in_force,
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
    v["counts"]["sound_lemmas"] = json!(r.lemmas.iter().filter(|l| l.sound).count());
    v["counts"]["resampled_groundings"] = json!(r.resamples);
    v["counts"]["retraction_rounds"] = json!(r.rounds);
    match &r.verdict {
        Verdict::Infeasible {
            bound,
            core,
            constraint_names,
        } => {
            v["bound"] = json!(bound);
            v["ruled_out_by"] = json!({
                "lemmas": core.lemmas.iter().map(|l| l.0 + 1).collect::<Vec<_>>(),
                "constraints": constraint_names,
            });
        }
        Verdict::NotFound { bound, heuristic } => {
            v["bound"] = json!(bound);
            v["heuristic_in_force"] = json!(heuristic.iter().map(|l| l.0 + 1).collect::<Vec<_>>());
        }
        _ => {}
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
        OutOfReach { .. } => "out-of-reach",
        Inconsistent(_) => "inconsistent",
    }
}

/// The files `--out` writes: for the arm, `trajectory.json`, `step-NN.svg` per step,
/// `final.svg` and `lemma-NN-ACTION.svg` per lemma; for HouseChip, `route.json`, `map-NN.svg`
/// per step, `final.svg` and `lemma-NN-ACTION.svg`.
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
            // The arm where the approach ends: at the grasp or the placement.
            let at = m
                .segments
                .iter()
                .find(|s| s.phase == crate::ir::trajectory::Phase::Approach)
                .and_then(|s| s.waypoints.last());
            let arm = at.map(|q| (q, "at the grasp or placement"));
            let svg = draw(task, scene, &poses[i], &title, &path, None, arm);
            out.push((format!("step-{:02}.svg", i + 1), svg));
        }
        if let Some(last) = poses.last() {
            out.push((
                "final.svg".to_string(),
                draw(task, scene, last, "the end", &[], None, None),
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
        // A blocked grasp: the arm where it would take the block (collisions ignored).
        let blocked = match &l.failure {
            Cause::Arm(crate::motion::Failure::GraspBlocked { block, .. }) => {
                blocked_grasp(scene, poses, *block)
            }
            _ => None,
        };
        let arm = blocked
            .as_ref()
            .map(|q| (q, "at the blocked grasp, collisions ignored"));
        out.push((
            lemma_file(l),
            draw(task, scene, poses, &title, &[], mark.as_ref(), arm),
        ));
    }
    out
}

/// An arm configuration at the first top grasp of `block` where it stands in `poses`,
/// collisions ignored (inverse kinematics from the home configuration).
fn blocked_grasp(scene: &Scene, poses: &Snapshot, block: ObjId) -> Option<panda::Config> {
    let (p, b) = (poses.get(&block)?, scene.bodies.get(&block)?);
    let top = p.z + b.size[2] / 2.0;
    let depth = crate::motion::ground::grasp_depth(b.size[2]);
    let tcp = panda::top_grasp(p.x, p.y, top - depth, p.yaw);
    crate::motion::ik::descend(&super::base_of(scene), &super::home_of(scene), &tcp, 400)
}

/// A lemma's picture file, named after its action: `lemma-01-pick-up-red-table0.svg`.
pub(super) fn lemma_file(l: &super::LemmaRecord) -> String {
    let mut action = String::new();
    for c in l.action.chars() {
        match c {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '-' | '_' => action.push(c),
            ' ' if !action.is_empty() && !action.ends_with('-') => action.push('-'),
            _ => {}
        }
    }
    format!(
        "lemma-{:02}-{}.svg",
        l.id.0 + 1,
        action.trim_end_matches('-')
    )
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
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n"
    );
    // The title wrapped to the width (about 7 px a character at 13 px), on two lines at most.
    let per_line = ((w - 20.0) / 7.0).max(20.0) as usize;
    let lines = wrap(title, per_line);
    let size = if lines.len() > 1 { 12 } else { 14 };
    for (i, line) in lines.iter().take(2).enumerate() {
        let more = if i == 1 && lines.len() > 2 {
            " …"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "<text x=\"10\" y=\"{}\" font-size=\"{size}\">{}{more}</text>",
            16 + 14 * i,
            esc(line)
        );
    }
    s
}

/// Words into lines of at most `n` characters (a longer word stands alone).
fn wrap(text: &str, n: usize) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > n {
            out.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() || out.is_empty() {
        out.push(line);
    }
    out
}

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A top view (x right, y up, 1 px per 2.5 mm) beside one side view per table (along the
/// table's own x axis, z up), with the arm at `arm` (a configuration: its links projected,
/// grey) and the tool's path.
fn draw(
    task: &Task,
    scene: &Scene,
    poses: &Snapshot,
    title: &str,
    path: &[[f64; 3]],
    mark: Option<&(ObjId, Vec<ObjId>)>,
    arm: Option<(&panda::Config, &str)>,
) -> String {
    let scale = 400.0;
    let (w, h) = (1000.0, 560.0);
    // Top view: x in [-0.1, 1.0] → [20, 460], y in [-0.6, 0.6] → [540, 60] (y up).
    let tx = |x: f64| 20.0 + (x + 0.1) * scale;
    let ty = |y: f64| 300.0 - y * scale;
    let mut s = svg_open(w, h, title);
    let _ = writeln!(
        s,
        r##"<text x="10" y="48" fill="#555">top view (x →, y ↑)</text><line x1="500" y1="40" x2="500" y2="{h}" stroke="#ddd"/>"##
    );
    // The robot's base.
    let base_pose = super::base_of(scene);
    let base = base_pose.translation.vector;
    let _ = writeln!(
        s,
        r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#444"/><text x="{:.1}" y="{:.1}" fill="#444">robot</text>"##,
        tx(base.x),
        ty(base.y),
        0.09 * scale,
        tx(base.x) - 18.0,
        ty(base.y) + 50.0
    );
    let mut order: Vec<(&ObjId, &crate::ir::scene::Body)> = scene.bodies.iter().collect();
    // Tables first, then by height: upper blocks drawn over lower ones.
    order.sort_by(|a, b| {
        let za = poses.get(a.0).map_or(0.0, |p| p.z);
        let zb = poses.get(b.0).map_or(0.0, |p| p.z);
        za.total_cmp(&zb)
    });
    let style = |o: ObjId| match mark {
        Some((t, _)) if *t == o => ("#000", 3.0),
        Some((_, by)) if by.contains(&o) => ("#c0c", 2.5),
        _ => ("#333", 0.8),
    };
    for &(&o, b) in &order {
        let Some(p) = poses.get(&o) else { continue };
        let fill = colour(scene, o, b.kind);
        let (stroke, sw) = style(o);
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
    // One side view per table: the bodies over its top, along its own x axis.
    let tables: Vec<(ObjId, &crate::ir::scene::Body)> = scene
        .bodies
        .iter()
        .filter(|(_, b)| b.kind == BodyKind::Table)
        .map(|(o, b)| (*o, b))
        .collect();
    let n = tables.len().max(1) as f64;
    let pw = 480.0 / n;
    for (i, (t, tb)) in tables.iter().enumerate() {
        let Some(tp) = poses.get(t) else { continue };
        let (c, si) = (tp.yaw.cos(), tp.yaw.sin());
        let left = 510.0 + i as f64 * pw;
        let k = (scale).min((pw - 20.0) / (tb.size[0] + 0.1));
        let mid = left + pw / 2.0;
        // Along the table's x axis, and whether a point stands over the table (a margin aside).
        let local = |x: f64, y: f64| {
            let (dx, dy) = (x - tp.x, y - tp.y);
            (c * dx + si * dy, -si * dx + c * dy)
        };
        let over = |x: f64, y: f64, m: f64| {
            let (u, v) = local(x, y);
            u.abs() <= tb.size[0] / 2.0 + m && v.abs() <= tb.size[1] / 2.0 + m
        };
        let px = |u: f64| mid + u * k;
        let pz = |z: f64| 540.0 - z * k.min(400.0);
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="48" fill="#555">side of {} (its x →, z ↑)</text>"##,
            left + 4.0,
            esc(&task.object(*t).name)
        );
        for &(&o, b) in &order {
            let Some(p) = poses.get(&o) else { continue };
            if o != *t && (b.kind == BodyKind::Table || !over(p.x, p.y, 0.0)) {
                continue;
            }
            let (u, _) = local(p.x, p.y);
            let rel = p.yaw - tp.yaw;
            let ext = (b.size[0] / 2.0 * rel.cos()).abs() + (b.size[1] / 2.0 * rel.sin()).abs();
            let (stroke, sw) = style(o);
            let _ = writeln!(
                s,
                r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}" fill-opacity="0.85" stroke="{stroke}" stroke-width="{sw}"><title>{}</title></rect>"##,
                px(u - ext),
                pz(p.z + b.size[2] / 2.0),
                2.0 * ext * k,
                b.size[2] * k.min(400.0),
                colour(scene, o, b.kind),
                esc(&task.object(o).name)
            );
        }
        // The tool's path where it is over this table.
        let near: Vec<String> = path
            .iter()
            .filter(|p| over(p[0], p[1], 0.05))
            .map(|p| format!("{:.1},{:.1}", px(local(p[0], p[1]).0), pz(p[2])))
            .collect();
        if near.len() > 1 {
            let _ = writeln!(
                s,
                r##"<polyline points="{}" fill="none" stroke="#06c" stroke-width="1.5"/>"##,
                near.join(" ")
            );
        }
    }
    // The arm, its joints and the tool centre point projected on the top view.
    if let Some((q, what)) = arm {
        let f = panda::fk(&base_pose, q);
        let mut pts = vec![f.point(panda::At::Base(0.0))];
        pts.extend((1..=panda::DOF).map(|j| f.point(panda::At::Joint(j))));
        pts.push(f.point(panda::At::Flange));
        pts.push(nalgebra::Point3::from(f.tcp.translation.vector));
        let line: Vec<String> = pts
            .iter()
            .map(|p| format!("{:.1},{:.1}", tx(p.x), ty(p.y)))
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#888" stroke-width="6" stroke-opacity="0.6" stroke-linejoin="round"/>"##,
            line.join(" ")
        );
        let _ = writeln!(
            s,
            r##"<text x="10" y="{:.0}" fill="#888">grey: the arm {} (links projected)</text>"##,
            h - 44.0,
            esc(what)
        );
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
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#06c" stroke-width="1.5"/>"##,
            top.join(" ")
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
