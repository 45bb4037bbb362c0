//! HouseChip pictures: the map (rooms, walls, doors locked or open, keys, obstacles, the visit
//! circles) with the robot's paths, one SVG per step and per lemma, and the paths as JSON.

use super::picture::{colour_or, esc, round, svg_open};
use super::{BaseState, Cause, Motions, Report, Scenery, Verdict};
use crate::ir::scene::{AttrValue, RegionKind, Scene};
use crate::ir::trajectory::{Errand, Route};
use crate::ir::{ObjId, Task};
use crate::motion::grid::walls;
use serde_json::json;
use std::fmt::Write;

pub(super) fn files(task: &Task, scene: &Scene, r: &Report) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let name = |o: ObjId| task.object(o).name.clone();
    if let Verdict::Solved {
        text,
        motions: Motions::Base { routes, states },
        ..
    } = &r.verdict
    {
        let steps: Vec<&str> = text.lines().filter(|l| !l.starts_with(';')).collect();
        let j = json!({
            "units": "map units (the scene's)",
            "steps": routes.iter().zip(&steps).map(|(r, a)| json!({
                "action": a,
                "errand": errand_name(&r.errand, &name),
                "points": r.points.iter().map(|p| [round(p[0]), round(p[1])]).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        });
        out.push((
            "route.json".to_string(),
            format!("{}\n", serde_json::to_string_pretty(&j).unwrap_or_default()),
        ));
        // The keys picked up before a picture's step are gone from it.
        let fetched = |rs: &[Route]| -> Vec<ObjId> {
            rs.iter()
                .filter_map(|r| match r.errand {
                    Errand::Fetch { key } => Some(key),
                    _ => None,
                })
                .collect()
        };
        for (i, _) in routes.iter().enumerate() {
            let title = format!("step {}: {}", i + 1, steps.get(i).unwrap_or(&""));
            let gone = fetched(&routes[..i]);
            out.push((
                format!("map-{:02}.svg", i + 1),
                draw(task, scene, &states[i], &routes[..=i], &title, &[], &gone),
            ));
        }
        if let Some(last) = states.last() {
            out.push((
                "final.svg".to_string(),
                draw(task, scene, last, routes, "the end", &[], &fetched(routes)),
            ));
        }
    }
    for l in &r.lemmas {
        let Scenery::Base(st) = &l.scenery else {
            continue;
        };
        let marked = match &l.failure {
            Cause::Base(f) => f.obstacles.clone(),
            Cause::Arm(_) => Vec::new(),
        };
        let title = format!("lemma {}: {} fails: {}", l.id.0 + 1, l.action, l.cause);
        out.push((
            super::picture::lemma_file(l),
            draw(task, scene, st, &[], &title, &marked, &[]),
        ));
    }
    out
}

fn errand_name(e: &Errand, name: &dyn Fn(ObjId) -> String) -> String {
    match *e {
        Errand::Move { from, to, door } => {
            format!("move {} -> {} through {}", name(from), name(to), name(door))
        }
        Errand::Fetch { key } => format!("fetch {}", name(key)),
        Errand::Unlock { door } => format!("unlock {}", name(door)),
        Errand::Visit { room } => format!("visit {}", name(room)),
    }
}

fn draw(
    task: &Task,
    scene: &Scene,
    st: &BaseState,
    routes: &[Route],
    title: &str,
    marked: &[usize],
    gone: &[ObjId],
) -> String {
    let rooms: Vec<(ObjId, &crate::ir::scene::Region)> = scene
        .regions
        .iter()
        .filter(|(_, r)| r.kind == RegionKind::Room)
        .map(|(o, r)| (*o, r))
        .collect();
    let [x0, y0, x1, y1] = crate::ir::scene::room_bounds(&scene.regions);
    let (w, h) = (900.0, 640.0);
    let k = ((w - 40.0) / (x1 - x0)).min((h - 90.0) / (y1 - y0));
    let px = |x: f64| 20.0 + (x - x0) * k;
    let py = |y: f64| h - 30.0 - (y - y0) * k;
    let mut s = svg_open(w, h, title);
    for (o, r) in &rooms {
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{}" fill-opacity="0.35"/>"##,
            px(r.rect[0]),
            py(r.rect[3]),
            (r.rect[2] - r.rect[0]) * k,
            (r.rect[3] - r.rect[1]) * k,
            colour_or(scene, *o, "#eee")
        );
        let label = match scene.get(*o, "kind") {
            Some(AttrValue::Str(kind)) => format!("{} ({kind})", task.object(*o).name),
            _ => task.object(*o).name.clone(),
        };
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{:.1}" fill="#333">{}</text>"##,
            px(r.rect[0]) + 6.0,
            py(r.rect[3]) + 16.0,
            esc(&label)
        );
    }
    let map = scene.map.as_ref();
    let doors: Vec<(ObjId, &crate::ir::scene::Region)> = scene
        .regions
        .iter()
        .filter(|(_, r)| r.kind == RegionKind::Door)
        .map(|(o, r)| (*o, r))
        .collect();
    let door_list: Vec<&crate::ir::scene::Region> = doors.iter().map(|(_, r)| *r).collect();
    for (_, r) in &rooms {
        for wseg in walls(r, &door_list) {
            let _ = writeln!(
                s,
                r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#222" stroke-width="3"/>"##,
                px(wseg[0]),
                py(wseg[1]),
                px(wseg[2]),
                py(wseg[3])
            );
        }
    }
    for (o, d) in &doors {
        let open = st.unlocked.contains(o);
        let (colour, dash) = if open {
            ("#2a2", "")
        } else {
            ("#d22", r#" stroke-dasharray="4,3""#)
        };
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="4"{dash}><title>{} ({})</title></line>"##,
            px(d.rect[0]),
            py(d.rect[1]),
            px(d.rect[2]),
            py(d.rect[3]),
            esc(&task.object(*o).name),
            if open { "open" } else { "locked" }
        );
    }
    for (i, ob) in map.map_or(&[][..], |m| &m.obstacles[..]).iter().enumerate() {
        let stroke = if marked.contains(&i) {
            r##" stroke="#c0c" stroke-width="3""##
        } else {
            ""
        };
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="#555"{stroke}/><text x="{:.1}" y="{:.1}" fill="white">#{}</text>"##,
            px(ob[0]),
            py(ob[3]),
            (ob[2] - ob[0]) * k,
            (ob[3] - ob[1]) * k,
            px(ob[0]) + 2.0,
            py(ob[3]) + 12.0,
            i + 1
        );
    }
    for (o, key) in scene
        .regions
        .iter()
        .filter(|(o, r)| r.kind == RegionKind::Key && !gone.contains(o))
    {
        let _ = writeln!(
            s,
            r##"<circle cx="{:.1}" cy="{:.1}" r="5" fill="gold" stroke="#850"/><text x="{:.1}" y="{:.1}" fill="#850">{}</text>"##,
            px(key.rect[0]),
            py(key.rect[1]),
            px(key.rect[0]) + 7.0,
            py(key.rect[1]) + 4.0,
            esc(&task.object(*o).name)
        );
    }
    let radius = map.map_or(5.0, |m| m.visit_radius);
    for r in routes {
        if let Errand::Visit { room } = r.errand
            && let Some(q) = scene.regions.get(&room)
        {
            let (cx, cy) = q.centre();
            let _ = writeln!(
                s,
                r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="#06c" stroke-dasharray="3,3"/>"##,
                px(cx),
                py(cy),
                radius * k
            );
        }
    }
    for (i, r) in routes.iter().enumerate() {
        let last = i + 1 == routes.len();
        let pts: Vec<String> = r
            .points
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(p[0]), py(p[1])))
            .collect();
        let (c, wdt) = if last { ("#06c", 2.5) } else { ("#9bd", 1.5) };
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="{c}" stroke-width="{wdt}"/>"##,
            pts.join(" ")
        );
    }
    let _ = writeln!(
        s,
        r##"<circle cx="{:.1}" cy="{:.1}" r="6" fill="#000"><title>the robot</title></circle>"##,
        px(st.at[0]),
        py(st.at[1])
    );
    let _ = writeln!(
        s,
        r##"<text x="10" y="{:.0}" fill="#555">doors: green open, red dashed locked; keys gold; obstacles grey{}; blue: the path (dashed circles: visit radius)</text>"##,
        h - 10.0,
        if marked.is_empty() {
            ""
        } else {
            " (magenta: blocking)"
        }
    );
    s.push_str("</svg>\n");
    s
}
