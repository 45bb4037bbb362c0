//! HouseChip's motion: an occupancy grid from the map (rooms' walls with their door gaps,
//! obstacles), A* on it (the `pathfinding` crate, 8-connected, Euclidean step costs, no corner
//! cutting), locked doors as walls until unlocked. Each errand is a path from where the robot
//! stands; a failure says what blocks it.

use crate::ir::ObjId;
use crate::ir::scene::{Map, Region, RegionKind};
use crate::ir::trajectory::Errand;
use std::collections::{BTreeMap, BTreeSet};

/// A cell: column, row.
pub type Cell = (i32, i32);

/// Why an errand has no path.
#[derive(Debug, Clone, PartialEq)]
pub struct NoRoute {
    pub errand: Errand,
    /// The obstacles (indices into the map's list) on the path there would be without them.
    pub obstacles: Vec<usize>,
    /// No path even without obstacles: the walls and locked doors close it off.
    pub walled: bool,
}

/// The connected parts of a room's free cells ([`Grid::parts`]).
#[derive(Debug, Clone, Default)]
pub struct Parts {
    label: BTreeMap<Cell, u32>,
}

/// The grid and what it knows of the map.
#[derive(Debug, Clone)]
pub struct Grid {
    origin: (f64, f64),
    res: f64,
    w: i32,
    h: i32,
    /// Blocked by a wall (not counting door gaps) or outside every room.
    wall: Vec<bool>,
    /// Blocked by an obstacle: its index.
    obstacle: Vec<Option<usize>>,
    /// The cells each door's gap would block, were it a wall.
    door_cells: BTreeMap<ObjId, Vec<usize>>,
    rooms: BTreeMap<ObjId, Region>,
    doors: BTreeMap<ObjId, Region>,
    keys: BTreeMap<ObjId, Region>,
    pub visit_radius: f64,
    /// A* searches made and cells expanded, for the statistics.
    pub queries: std::cell::Cell<usize>,
}

fn seg_dist(px: f64, py: f64, s: [f64; 4]) -> f64 {
    let (dx, dy) = (s[2] - s[0], s[3] - s[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((px - s[0]) * dx + (py - s[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (px - (s[0] + t * dx)).hypot(py - (s[1] + t * dy))
}

/// A room's four edges less the door gaps on them.
pub fn walls(room: &Region, doors: &[&Region]) -> Vec<[f64; 4]> {
    let [x0, y0, x1, y1] = room.rect;
    let edges = [
        [x0, y0, x1, y0],
        [x0, y1, x1, y1],
        [x0, y0, x0, y1],
        [x1, y0, x1, y1],
    ];
    let mut out = Vec::new();
    for e in edges {
        let horizontal = e[1] == e[3];
        // Gaps on this edge, as intervals along it.
        let mut gaps: Vec<(f64, f64)> = doors
            .iter()
            .filter(|d| {
                if horizontal {
                    d.rect[1] == d.rect[3] && d.rect[1] == e[1]
                } else {
                    d.rect[0] == d.rect[2] && d.rect[0] == e[0]
                }
            })
            .map(|d| {
                if horizontal {
                    (d.rect[0], d.rect[2])
                } else {
                    (d.rect[1], d.rect[3])
                }
            })
            .collect();
        gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (lo, hi) = if horizontal {
            (e[0], e[2])
        } else {
            (e[1], e[3])
        };
        let mut at = lo;
        for (a, b) in gaps.into_iter().chain([(hi, hi)]) {
            if a > at {
                out.push(if horizontal {
                    [at, e[1], a, e[1]]
                } else {
                    [e[0], at, e[0], a]
                });
            }
            at = at.max(b);
        }
    }
    out
}

impl Grid {
    pub fn new(map: &Map, regions: &BTreeMap<ObjId, Region>) -> Grid {
        let of = |k: RegionKind| -> BTreeMap<ObjId, Region> {
            regions
                .iter()
                .filter(|(_, r)| r.kind == k)
                .map(|(o, r)| (*o, r.clone()))
                .collect()
        };
        let (rooms, doors, keys) = (
            of(RegionKind::Room),
            of(RegionKind::Door),
            of(RegionKind::Key),
        );
        let [x0, y0, x1, y1] = crate::ir::scene::room_bounds(regions);
        let res = map.resolution;
        let w = (((x1 - x0) / res).ceil() as i32).clamp(1, 4000);
        let h = (((y1 - y0) / res).ceil() as i32).clamp(1, 4000);
        let n = (w * h) as usize;
        // A cell is blocked by a segment when its centre is within half a wall of it, or so
        // close that its square could touch it (then no straight step between free cell
        // centres crosses the segment).
        let reach = (map.wall / 2.0).max(res * 0.75);
        let door_list: Vec<&Region> = doors.values().collect();
        let mut segs: Vec<[f64; 4]> = Vec::new();
        for r in rooms.values() {
            segs.extend(walls(r, &door_list));
        }
        let mut wall = vec![false; n];
        let mut obstacle = vec![None; n];
        let mut door_cells: BTreeMap<ObjId, Vec<usize>> = BTreeMap::new();
        for j in 0..h {
            for i in 0..w {
                let (cx, cy) = (x0 + (i as f64 + 0.5) * res, y0 + (j as f64 + 0.5) * res);
                let k = (j * w + i) as usize;
                let in_room = rooms.values().any(|r| r.holds(cx, cy, 0.0));
                wall[k] = !in_room || segs.iter().any(|s| seg_dist(cx, cy, *s) < reach);
                let half = res / 2.0;
                obstacle[k] = map.obstacles.iter().position(|o| {
                    cx + half >= o[0] && cx - half <= o[2] && cy + half >= o[1] && cy - half <= o[3]
                });
                for (&d, r) in &doors {
                    if seg_dist(cx, cy, r.rect) < reach {
                        door_cells.entry(d).or_default().push(k);
                    }
                }
            }
        }
        Grid {
            origin: (x0, y0),
            res,
            w,
            h,
            wall,
            obstacle,
            door_cells,
            rooms,
            doors,
            keys,
            visit_radius: map.visit_radius,
            queries: std::cell::Cell::new(0),
        }
    }

    pub fn cell_of(&self, x: f64, y: f64) -> Cell {
        (
            ((x - self.origin.0) / self.res).floor() as i32,
            ((y - self.origin.1) / self.res).floor() as i32,
        )
    }
    pub fn centre(&self, c: Cell) -> [f64; 2] {
        [
            self.origin.0 + (c.0 as f64 + 0.5) * self.res,
            self.origin.1 + (c.1 as f64 + 0.5) * self.res,
        ]
    }
    fn index(&self, c: Cell) -> Option<usize> {
        (c.0 >= 0 && c.1 >= 0 && c.0 < self.w && c.1 < self.h)
            .then(|| (c.1 * self.w + c.0) as usize)
    }

    /// Whether a cell is free with these doors unlocked (`obstacles`: whether they count).
    fn free(&self, c: Cell, unlocked: &BTreeSet<ObjId>, obstacles: bool) -> bool {
        let Some(k) = self.index(c) else { return false };
        if self.wall[k] || (obstacles && self.obstacle[k].is_some()) {
            return false;
        }
        !self
            .door_cells
            .iter()
            .any(|(d, cells)| !unlocked.contains(d) && cells.binary_search(&k).is_ok())
    }

    fn in_rooms(&self, c: Cell, rooms: &[ObjId]) -> bool {
        let [x, y] = self.centre(c);
        rooms
            .iter()
            .any(|r| self.rooms.get(r).is_some_and(|r| r.holds(x, y, 0.0)))
    }

    /// The connected parts of one room's free cells with these doors unlocked (obstacles
    /// and locked doors as walls; 4-connected, which A*'s eight moves without corner
    /// cutting equal).
    pub fn parts(&self, room: ObjId, unlocked: &BTreeSet<ObjId>) -> Parts {
        let mut label: BTreeMap<Cell, u32> = BTreeMap::new();
        let Some(r) = self.rooms.get(&room) else {
            return Parts { label };
        };
        let (lo, hi) = (
            self.cell_of(r.rect[0], r.rect[1]),
            self.cell_of(r.rect[2], r.rect[3]),
        );
        let open = |c: Cell| self.free(c, unlocked, true) && self.in_rooms(c, &[room]);
        let mut next = 0;
        for j in lo.1.min(hi.1)..=lo.1.max(hi.1) {
            for i in lo.0.min(hi.0)..=lo.0.max(hi.0) {
                if label.contains_key(&(i, j)) || !open((i, j)) {
                    continue;
                }
                label.insert((i, j), next);
                let mut stack = vec![(i, j)];
                while let Some((x, y)) = stack.pop() {
                    for c in [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)] {
                        if !label.contains_key(&c) && open(c) {
                            label.insert(c, next);
                            stack.push(c);
                        }
                    }
                }
                next += 1;
            }
        }
        Parts { label }
    }

    /// Every door of the map.
    pub fn all_doors(&self) -> BTreeSet<ObjId> {
        self.doors.keys().copied().collect()
    }

    /// The part a point lies in.
    pub fn part_at(&self, parts: &Parts, at: [f64; 2]) -> Option<u32> {
        parts.label.get(&self.cell_of(at[0], at[1])).copied()
    }

    /// The parts of a room that a door's gap opens onto (its cells and their neighbours).
    pub fn door_parts(&self, parts: &Parts, door: ObjId) -> BTreeSet<u32> {
        let mut out = BTreeSet::new();
        for &k in self.door_cells.get(&door).into_iter().flatten() {
            let (x, y) = ((k % self.w as usize) as i32, (k / self.w as usize) as i32);
            for c in [(x, y), (x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)] {
                out.extend(parts.label.get(&c));
            }
        }
        out
    }

    /// The path of an errand from `at`, with these doors unlocked; the last point is where
    /// the robot ends.
    pub fn route(
        &self,
        at: [f64; 2],
        errand: Errand,
        unlocked: &BTreeSet<ObjId>,
    ) -> Result<Vec<[f64; 2]>, NoRoute> {
        match self.search(at, errand, unlocked, true) {
            Some(p) => Ok(p),
            None => {
                let without = self.search(at, errand, unlocked, false);
                let mut obstacles: Vec<usize> = without
                    .iter()
                    .flatten()
                    .filter_map(|p| {
                        self.index(self.cell_of(p[0], p[1]))
                            .and_then(|k| self.obstacle[k])
                    })
                    .collect();
                obstacles.sort_unstable();
                obstacles.dedup();
                Err(NoRoute {
                    errand,
                    walled: without.is_none(),
                    obstacles,
                })
            }
        }
    }

    fn search(
        &self,
        at: [f64; 2],
        errand: Errand,
        unlocked: &BTreeSet<ObjId>,
        obstacles: bool,
    ) -> Option<Vec<[f64; 2]>> {
        self.queries.set(self.queries.get() + 1);
        let start = self.cell_of(at[0], at[1]);
        let res = self.res;
        // The rooms the path may use, the goal test and a point the heuristic aims at (with
        // how far short of it the goal may be, to keep the heuristic admissible).
        let room_of = |x: f64, y: f64| {
            self.rooms
                .iter()
                .find(|(_, r)| r.holds(x, y, 0.0))
                .map(|(o, _)| *o)
        };
        let here: Vec<ObjId> = room_of(at[0], at[1]).into_iter().collect();
        let (rooms, aim, slack): (Vec<ObjId>, [f64; 2], f64) = match errand {
            Errand::Move { from, to, door } => {
                let (cx, cy) = self.doors.get(&door)?.centre();
                (vec![from, to], [cx, cy], 3.0 * res)
            }
            Errand::Fetch { key } => {
                let k = self.keys.get(&key)?;
                (here.clone(), [k.rect[0], k.rect[1]], res)
            }
            Errand::Unlock { door } => {
                let (cx, cy) = self.doors.get(&door)?.centre();
                (here.clone(), [cx, cy], 3.0 * res)
            }
            Errand::Visit { room } => {
                let (cx, cy) = self.rooms.get(&room)?.centre();
                (vec![room], [cx, cy], self.visit_radius)
            }
        };
        let goal = |c: Cell| -> bool {
            let [x, y] = self.centre(c);
            match errand {
                Errand::Move { to, door, .. } => {
                    let d = &self.doors[&door];
                    self.rooms[&to].holds(x, y, 0.0) && seg_dist(x, y, d.rect) >= 1.5 * res
                }
                Errand::Fetch { .. } => (x - aim[0]).hypot(y - aim[1]) <= res,
                Errand::Unlock { door } => {
                    let d = &self.doors[&door];
                    seg_dist(x, y, d.rect) <= 2.5 * res
                        && here.iter().any(|r| self.rooms[r].holds(x, y, 0.0))
                }
                Errand::Visit { room } => {
                    (x - aim[0]).hypot(y - aim[1]) <= self.visit_radius
                        && self.rooms[&room].holds(x, y, 0.0)
                }
            }
        };
        let scale = 10_000.0 / res;
        let h = |c: &Cell| -> u64 {
            let [x, y] = self.centre(*c);
            let (dx, dy) = ((x - aim[0]).abs(), (y - aim[1]).abs());
            let octile = dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy);
            ((octile - slack - res).max(0.0) * scale * 0.999) as u64
        };
        let ok =
            |c: Cell| self.free(c, unlocked, obstacles) && (self.in_rooms(c, &rooms) || c == start);
        if !self.free(start, unlocked, obstacles) {
            return None;
        }
        let succ = |&(i, j): &Cell| -> Vec<(Cell, u64)> {
            let mut out = Vec::with_capacity(8);
            for (di, dj) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let c = (i + di, j + dj);
                if !ok(c) {
                    continue;
                }
                if di != 0 && dj != 0 {
                    // No corner cutting: both orthogonal neighbours free too.
                    if !ok((i + di, j)) || !ok((i, j + dj)) {
                        continue;
                    }
                    out.push((c, 14_142));
                } else {
                    out.push((c, 10_000));
                }
            }
            out
        };
        let (cells, _) = pathfinding::prelude::astar(&start, succ, h, |c| goal(*c))?;
        let mut pts: Vec<[f64; 2]> = Vec::with_capacity(cells.len() + 1);
        pts.push(at);
        pts.extend(cells.iter().skip(1).map(|&c| self.centre(c)));
        if pts.len() == 1 {
            pts.push(at);
        }
        Some(pts)
    }
}
