//! The independent check of HouseChip paths: continuous geometry, not the planner's grid. Each
//! straight piece of a path must cross no wall (a room's edge, less the gaps of the doors
//! unlocked by then), touch no obstacle and stay on the floor of some room; each errand must
//! end where it should (in the next room, at the key, at the door, within the visit radius of
//! the room's centre); each path must start where the last one ended.

use super::Rejected;
use crate::ir::ObjId;
use crate::ir::scene::{Region, RegionKind, Scene};
use crate::ir::trajectory::{Errand, Route};
use std::collections::BTreeSet;

type Seg = [f64; 4];

fn orient(ax: f64, ay: f64, bx: f64, by: f64, cx: f64, cy: f64) -> f64 {
    (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
}

fn on_seg(s: &Seg, x: f64, y: f64) -> bool {
    x >= s[0].min(s[2]) - 1e-12
        && x <= s[0].max(s[2]) + 1e-12
        && y >= s[1].min(s[3]) - 1e-12
        && y <= s[1].max(s[3]) + 1e-12
}

/// Whether two closed segments meet (touching counts).
fn meet(a: &Seg, b: &Seg) -> bool {
    let d1 = orient(b[0], b[1], b[2], b[3], a[0], a[1]);
    let d2 = orient(b[0], b[1], b[2], b[3], a[2], a[3]);
    let d3 = orient(a[0], a[1], a[2], a[3], b[0], b[1]);
    let d4 = orient(a[0], a[1], a[2], a[3], b[2], b[3]);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_seg(b, a[0], a[1]))
        || (d2 == 0.0 && on_seg(b, a[2], a[3]))
        || (d3 == 0.0 && on_seg(a, b[0], b[1]))
        || (d4 == 0.0 && on_seg(a, b[2], b[3]))
}

/// Whether a segment meets a closed rectangle (Liang–Barsky clipping).
fn hits_rect(s: &Seg, r: &[f64; 4]) -> bool {
    let (dx, dy) = (s[2] - s[0], s[3] - s[1]);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, s[0] - r[0]),
        (dx, r[2] - s[0]),
        (-dy, s[1] - r[1]),
        (dy, r[3] - s[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The walls: every room edge, cut where an unlocked door's gap lies on it. A locked door's
/// gap is wall.
fn wall_pieces(rooms: &[&Region], doors: &[(ObjId, &Region)], open: &BTreeSet<ObjId>) -> Vec<Seg> {
    let mut out = Vec::new();
    for r in rooms {
        let [x0, y0, x1, y1] = r.rect;
        for e in [
            [x0, y0, x1, y0],
            [x0, y1, x1, y1],
            [x0, y0, x0, y1],
            [x1, y0, x1, y1],
        ] {
            let along_x = e[1] == e[3];
            let mut cuts: Vec<(f64, f64)> = Vec::new();
            for (d, g) in doors {
                if !open.contains(d) {
                    continue;
                }
                let g = g.rect;
                if along_x && g[1] == g[3] && g[1] == e[1] {
                    cuts.push((g[0].min(g[2]), g[0].max(g[2])));
                } else if !along_x && g[0] == g[2] && g[0] == e[0] {
                    cuts.push((g[1].min(g[3]), g[1].max(g[3])));
                }
            }
            cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (lo, hi) = if along_x { (e[0], e[2]) } else { (e[1], e[3]) };
            let mut from = lo;
            for (a, b) in cuts {
                if a > from {
                    out.push(if along_x {
                        [from, e[1], a, e[1]]
                    } else {
                        [e[0], from, e[0], a]
                    });
                }
                from = from.max(b);
            }
            if hi > from {
                out.push(if along_x {
                    [from, e[1], hi, e[1]]
                } else {
                    [e[0], from, e[0], hi]
                });
            }
        }
    }
    out
}

/// Checks the routes from the map's start; `names` are the objects' names by id.
pub fn check(scene: &Scene, routes: &[Route], names: &[String]) -> Result<usize, Rejected> {
    let name = |o: ObjId| {
        names
            .get(o.0 as usize)
            .cloned()
            .unwrap_or_else(|| format!("#{}", o.0))
    };
    let Some(map) = &scene.map else {
        return Err(Rejected {
            step: 0,
            why: "the scene has no map".into(),
        });
    };
    let rooms: Vec<&Region> = scene
        .regions
        .values()
        .filter(|r| r.kind == RegionKind::Room)
        .collect();
    let doors: Vec<(ObjId, &Region)> = scene
        .regions
        .iter()
        .filter(|(_, r)| r.kind == RegionKind::Door)
        .map(|(o, r)| (*o, r))
        .collect();
    let mut open: BTreeSet<ObjId> = doors
        .iter()
        .filter(|(_, r)| r.locked == Some(false))
        .map(|(o, _)| *o)
        .collect();
    let mut at = map.start;
    let mut pieces = 0;
    for r in routes {
        let err = |why: String| Rejected { step: r.step, why };
        let Some(first) = r.points.first() else {
            return Err(err("an empty path".into()));
        };
        if (first[0] - at[0]).hypot(first[1] - at[1]) > 1e-9 {
            return Err(err(format!(
                "the path starts at {first:?}, but the robot stands at {at:?}"
            )));
        }
        let walls = wall_pieces(&rooms, &doors, &open);
        for w in r.points.windows(2) {
            pieces += 1;
            let s = [w[0][0], w[0][1], w[1][0], w[1][1]];
            if let Some(x) = walls.iter().find(|x| meet(&s, x)) {
                return Err(err(format!(
                    "the path from {:?} to {:?} crosses the wall {x:?}",
                    w[0], w[1]
                )));
            }
            if let Some(i) = map.obstacles.iter().position(|o| hits_rect(&s, o)) {
                return Err(err(format!(
                    "the path from {:?} to {:?} runs into obstacle #{}",
                    w[0],
                    w[1],
                    i + 1
                )));
            }
            let mid = [(s[0] + s[2]) / 2.0, (s[1] + s[3]) / 2.0];
            if !rooms.iter().any(|q| q.holds(mid[0], mid[1], 0.0)) {
                return Err(err(format!("the path leaves the rooms at {mid:?}")));
            }
        }
        let end = *r.points.last().unwrap_or(first);
        let region = |o: ObjId| scene.regions.get(&o);
        let ok = match r.errand {
            Errand::Move { to, .. } => region(to).is_some_and(|q| q.holds(end[0], end[1], 0.0)),
            Errand::Fetch { key } => region(key).is_some_and(|k| {
                (end[0] - k.rect[0]).hypot(end[1] - k.rect[1]) <= 1.5 * map.resolution
            }),
            Errand::Unlock { door } => region(door).is_some_and(|d| {
                let (cx, cy) = d.centre();
                let half = (d.rect[2] - d.rect[0]).hypot(d.rect[3] - d.rect[1]) / 2.0;
                (end[0] - cx).hypot(end[1] - cy) <= half + 3.0 * map.resolution
            }),
            Errand::Visit { room } => region(room).is_some_and(|q| {
                let (cx, cy) = q.centre();
                (end[0] - cx).hypot(end[1] - cy) <= map.visit_radius + 1e-9
                    && q.holds(end[0], end[1], 0.0)
            }),
        };
        if !ok {
            let what = match r.errand {
                Errand::Move { to, .. } => format!("inside `{}`", name(to)),
                Errand::Fetch { key } => format!("at the key `{}`", name(key)),
                Errand::Unlock { door } => format!("at the door `{}`", name(door)),
                Errand::Visit { room } => format!(
                    "within {} of the centre of `{}`",
                    map.visit_radius,
                    name(room)
                ),
            };
            return Err(err(format!("the path ends at {end:?}, not {what}")));
        }
        if let Errand::Unlock { door } = r.errand {
            open.insert(door);
        }
        at = end;
    }
    Ok(pieces)
}
