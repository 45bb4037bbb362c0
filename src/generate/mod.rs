//! Generated environments: `castl gen blocksworld` writes a BlocksWorld-on-tables problem and
//! its scene, `castl gen housechip` a HouseChip problem and its map (geometry and colours) from a seed, the same bytes for the same arguments on
//! every machine.
//!
//! Layout: the tables stand on an arc 0.5 m in front of the robot (0.55 m from four tables),
//! each 30 × 30 × 10 cm and turned to face it. Blocks are 4 cm cubes in six colours. Each block
//! either goes on a clear block (towers up to three high, a quarter of the time), or next to a
//! block already on a table at a gap of 4 to 12 mm (half of the rest: too close for the fingers
//! on that side, so some direct grasps fail), or at a free random spot at least 3 cm from the
//! others. The goal moves one or two blocks: a block onto another table, and sometimes one
//! block onto another.

use crate::motion::rng::Rng;

mod promise;
use std::f64::consts::PI;
use std::fmt::Write;

/// The environment classes of the CaStL paper's BlocksWorld: 1 (2 tables, 4–6 blocks) and
/// 2 (3 tables, 8–12 blocks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Class(pub u8);

#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub tables: usize,
    pub blocks: usize,
    pub seed: u64,
}

impl Params {
    /// The class's table and block counts for a seed.
    pub fn of_class(class: Class, seed: u64) -> Params {
        let mut r = Rng::derive(seed, &[0xc1a55]);
        match class.0 {
            1 => Params {
                tables: 2,
                blocks: 4 + r.below(3),
                seed,
            },
            _ => Params {
                tables: 3,
                blocks: 8 + r.below(5),
                seed,
            },
        }
    }
}

/// Why the arguments cannot be generated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GenError {
    #[error("--tables must be 1 to 4 (the tables stand within the arm's reach), not {0}")]
    Tables(usize),
    #[error("--blocks must be 1 to 40, not {0}")]
    Blocks(usize),
    #[error("found no free spot for block {0} after 2000 tries: give fewer blocks or more tables")]
    Crowded(usize),
    #[error("--rooms must be 2 to 30, not {0}")]
    Rooms(usize),
    #[error(
        "a map of {rooms} rooms has {max} pairs of neighbours off its spanning tree, so room for {max} obstacles behind extra doors, not {asked}"
    )]
    Obstacles {
        rooms: usize,
        max: usize,
        asked: usize,
    },
    #[error(
        "no layout of seed {seed} in {tries} sub-seeds keeps the promise ({what}): try another seed"
    )]
    Promise { seed: u64, tries: u64, what: String },
}

/// How many sub-seeds a generator tries to keep its promise.
const SUBSEEDS: u64 = 32;

const COLOURS: &[&str] = &["red", "orange", "blue", "green", "yellow", "purple"];
const TABLE: [f64; 3] = [0.3, 0.3, 0.1];
const BLOCK: f64 = 0.04;

#[derive(Debug, Clone, Copy)]
struct Placed {
    x: f64,
    y: f64,
    z: f64,
    yaw: f64,
    table: usize,
    on: Option<usize>,
    /// The block it was placed close to (a neighbour that blocks some grasps).
    near: Option<usize>,
}

/// A generated task: the domain, the problem and the scene, as text.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    pub name: String,
    pub domain: &'static str,
    pub problem: String,
    pub scene: String,
}

impl Generated {
    /// The environment as the inputs of `pipeline::prepare` (in memory, named as the files
    /// `castl gen` writes).
    pub fn inputs(&self) -> crate::pipeline::TaskInputs {
        use crate::pipeline::Input;
        crate::pipeline::TaskInputs {
            domain: Input::text("domain.pddl", self.domain),
            problem: Some(Input::text("problem.pddl", self.problem.clone())),
            spec: None,
            scene: Some(Input::text("scene.json", self.scene.clone())),
        }
    }
}

pub const DOMAIN: &str = include_str!("../../domains/blocksworld-tables/domain.pddl");

/// The 2-D distance between two footprints' nearest points, for same-yaw squares (a bound
/// from below for any yaw: centres' distance less both half diagonals).
fn gap(a: &Placed, b: &Placed) -> f64 {
    let d = (a.x - b.x).hypot(a.y - b.y);
    if (a.yaw - b.yaw).abs() < 1e-12 {
        let (c, s) = (a.yaw.cos(), a.yaw.sin());
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let (u, v) = ((c * dx + s * dy).abs(), (-s * dx + c * dy).abs());
        let (gu, gv) = ((u - BLOCK).max(0.0), (v - BLOCK).max(0.0));
        return gu.hypot(gv);
    }
    d - BLOCK * std::f64::consts::SQRT_2
}

fn num(x: f64) -> String {
    let s = format!("{:.4}", x);
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" { "0".into() } else { s }
}

/// A BlocksWorld-on-tables environment from a seed. The promise, checked with the TAMP loop
/// itself: its own goal has a motion-feasible plan; a layout without one is drawn again from
/// the next sub-seed (see [`kept_subseed`]).
pub fn blocksworld(p: &Params) -> Result<Generated, GenError> {
    generate_blocks(p, None, kept_subseed(p)?)
}

/// Trial `trial` of an environment, as the CaStL paper varies BlocksWorld trials: the same
/// problem (objects, colours, towers, which block stands close to which, the goal) with the
/// blocks placed anew on their tables. Trial 0 is [`blocksworld`]'s layout; the promise holds
/// for it, not for the trials (whose blocked grasps are the point of the benchmark).
pub fn blocksworld_trial(p: &Params, trial: u64) -> Result<Generated, GenError> {
    generate_blocks(p, (trial > 0).then_some(trial), kept_subseed(p)?)
}

/// The first sub-seed whose layout keeps [`blocksworld`]'s promise: the TAMP loop solves the
/// layout's own goal (no constraints) within 30 s, every motion checked.
fn kept_subseed(p: &Params) -> Result<u64, GenError> {
    for k in 0..SUBSEEDS {
        let g = generate_blocks(p, None, k)?;
        if promise::run(&g).is_some_and(|r| promise::detours(&r, 0)) {
            return Ok(k);
        }
    }
    Err(GenError::Promise {
        seed: p.seed,
        tries: SUBSEEDS,
        what: "a layout whose own goal the TAMP loop solves".into(),
    })
}

/// The layout of sub-seed `k` (0: the seed's own stream), or its trial `trial`.
fn generate_blocks(p: &Params, trial: Option<u64>, k: u64) -> Result<Generated, GenError> {
    if !(1..=4).contains(&p.tables) {
        return Err(GenError::Tables(p.tables));
    }
    if !(1..=40).contains(&p.blocks) {
        return Err(GenError::Blocks(p.blocks));
    }
    let mut r = if k == 0 {
        Rng::derive(p.seed, &[p.tables as u64, p.blocks as u64])
    } else {
        Rng::derive(p.seed, &[p.tables as u64, p.blocks as u64, 0xb10c, k])
    };
    let radius = if p.tables >= 4 { 0.55 } else { 0.5 };
    let spread = match p.tables {
        1 => 0.0,
        2 => 70f64.to_radians(),
        3 => 100f64.to_radians(),
        _ => 135f64.to_radians(),
    };
    let tables: Vec<(f64, f64, f64)> = (0..p.tables)
        .map(|i| {
            let a = if p.tables == 1 {
                0.0
            } else {
                -spread / 2.0 + spread * i as f64 / (p.tables - 1) as f64
            };
            (radius * a.cos(), radius * a.sin(), a)
        })
        .collect();
    let top = TABLE[2];
    let mut blocks: Vec<Placed> = Vec::new();
    let mut colours = Vec::new();
    for i in 0..p.blocks {
        colours.push(COLOURS[r.below(COLOURS.len())]);
        // A tower, a close neighbour, or a free spot.
        let clear: Vec<usize> = (0..blocks.len())
            .filter(|&j| !blocks.iter().any(|b| b.on == Some(j)))
            .filter(|&j| blocks[j].z < top + 2.0 * BLOCK)
            .collect();
        let roll = r.unit();
        if roll < 0.25 && !clear.is_empty() {
            let j = clear[r.below(clear.len())];
            let b = blocks[j];
            blocks.push(Placed {
                z: b.z + BLOCK,
                on: Some(j),
                near: None,
                ..b
            });
            continue;
        }
        let mut placed = None;
        for attempt in 0..2000 {
            let grounded: Vec<usize> = (0..blocks.len())
                .filter(|&j| blocks[j].on.is_none())
                .collect();
            let cand = if roll < 0.625 && !grounded.is_empty() && attempt < 200 {
                let k = grounded[r.below(grounded.len())];
                let b = blocks[k];
                let side = r.below(4) as f64 * PI / 2.0 + b.yaw;
                let d = BLOCK + r.range(0.004, 0.012);
                Placed {
                    x: b.x + d * side.cos(),
                    y: b.y + d * side.sin(),
                    z: top + BLOCK / 2.0,
                    yaw: b.yaw,
                    table: b.table,
                    on: None,
                    near: Some(k),
                }
            } else {
                let t = r.below(p.tables);
                let (tx, ty, ta) = tables[t];
                let m = TABLE[0] / 2.0 - BLOCK;
                let (u, v) = (r.range(-m, m), r.range(-m, m));
                Placed {
                    x: tx + u * ta.cos() - v * ta.sin(),
                    y: ty + u * ta.sin() + v * ta.cos(),
                    z: top + BLOCK / 2.0,
                    yaw: ta,
                    table: t,
                    on: None,
                    near: None,
                }
            };
            // On its table, well inside the edge, and apart from the others.
            let (tx, ty, ta) = tables[cand.table];
            let (dx, dy) = (cand.x - tx, cand.y - ty);
            let (u, v) = (
                ta.cos() * dx + ta.sin() * dy,
                -ta.sin() * dx + ta.cos() * dy,
            );
            let inside = u.abs() <= TABLE[0] / 2.0 - BLOCK && v.abs() <= TABLE[1] / 2.0 - BLOCK;
            let min_gap = if roll < 0.625 && attempt < 200 {
                0.003
            } else {
                0.03
            };
            let apart = blocks
                .iter()
                .filter(|b| b.on.is_none())
                .all(|b| gap(&cand, b) >= min_gap);
            if inside && apart {
                placed = Some(cand);
                break;
            }
        }
        blocks.push(placed.ok_or(GenError::Crowded(i))?);
    }
    if let Some(t) = trial {
        blocks = relayout(&blocks, &tables, Rng::derive(p.seed, &[0x1a7, t]))?;
    }
    // The goal: a block to another table, and sometimes one block on another.
    let mut goal = Vec::new();
    let mover = r.below(p.blocks);
    if p.tables > 1 {
        let mut t = r.below(p.tables - 1);
        if t >= blocks[mover].table {
            t += 1;
        }
        goal.push(format!("(on-table block{mover} table{t})"));
    }
    if p.blocks > 2 && (r.unit() < 0.5 || goal.is_empty()) {
        let a = (mover + 1 + r.below(p.blocks - 1)) % p.blocks;
        let mut b = r.below(p.blocks);
        while b == a || b == mover {
            b = (b + 1) % p.blocks;
        }
        goal.push(format!("(on block{a} block{b})"));
    }
    let name = format!("bw-t{}-b{}-s{}", p.tables, p.blocks, p.seed);
    let mut pr = String::new();
    let _ = writeln!(
        pr,
        "; Generated by `castl gen blocksworld --tables {} --blocks {} --seed {}`.",
        p.tables, p.blocks, p.seed
    );
    let _ = writeln!(
        pr,
        "(define (problem {name})\n  (:domain blocksworld-tables)"
    );
    let names: Vec<String> = (0..p.blocks).map(|i| format!("block{i}")).collect();
    let tnames: Vec<String> = (0..p.tables).map(|i| format!("table{i}")).collect();
    let _ = writeln!(
        pr,
        "  (:objects {} - block\n            {} - table)",
        names.join(" "),
        tnames.join(" ")
    );
    let _ = write!(pr, "  (:init (hand-empty)");
    for (i, b) in blocks.iter().enumerate() {
        match b.on {
            Some(j) => {
                let _ = write!(pr, "\n         (on block{i} block{j})");
            }
            None => {
                let _ = write!(pr, "\n         (on-table block{i} table{})", b.table);
            }
        }
        if !blocks.iter().any(|c| c.on == Some(i)) {
            let _ = write!(pr, " (clear block{i})");
        }
    }
    let _ = writeln!(pr, ")\n  (:goal (and {})))", goal.join(" "));
    let mut sc = String::new();
    let _ = writeln!(
        sc,
        "{{\n  \"robot\": {{\"base\": [0, 0, 0, 0]}},\n  \"objects\": {{"
    );
    let mut entries = Vec::new();
    for (i, (x, y, a)) in tables.iter().enumerate() {
        entries.push(format!(
            "    \"table{i}\": {{\"geometry\": {{\"kind\": \"table\", \"pose\": [{}, {}, {}, {}], \"size\": [{}, {}, {}]}}}}",
            num(*x), num(*y), num(TABLE[2] / 2.0), num(*a), num(TABLE[0]), num(TABLE[1]), num(TABLE[2])
        ));
    }
    for (i, b) in blocks.iter().enumerate() {
        entries.push(format!(
            "    \"block{i}\": {{\"color\": \"{}\", \"geometry\": {{\"kind\": \"block\", \"pose\": [{}, {}, {}, {}], \"size\": [{b4}, {b4}, {b4}]}}}}",
            colours[i], num(b.x), num(b.y), num(b.z), num(b.yaw), b4 = num(BLOCK)
        ));
    }
    let _ = writeln!(sc, "{}\n  }}\n}}", entries.join(",\n"));
    Ok(Generated {
        name,
        domain: DOMAIN,
        problem: pr,
        scene: sc,
    })
}

/// New positions for the same arrangement: each tower over its new base, each close
/// neighbour again close to its block (on a side and at a gap drawn anew), each free block at a
/// new free spot of its own table.
fn relayout(
    old: &[Placed],
    tables: &[(f64, f64, f64)],
    mut r: Rng,
) -> Result<Vec<Placed>, GenError> {
    let top = TABLE[2];
    let mut new: Vec<Placed> = Vec::with_capacity(old.len());
    for (i, b) in old.iter().enumerate() {
        if let Some(j) = b.on {
            let base = new[j];
            new.push(
                Placed {
                    z: base.z + BLOCK,
                    ..*b
                }
                .at(base.x, base.y, base.yaw),
            );
            continue;
        }
        let (tx, ty, ta) = tables[b.table];
        let mut placed = None;
        for _ in 0..2000 {
            let cand = match b.near {
                Some(k) => {
                    let n = new[k];
                    let side = r.below(4) as f64 * PI / 2.0 + n.yaw;
                    let d = BLOCK + r.range(0.004, 0.012);
                    b.at(n.x + d * side.cos(), n.y + d * side.sin(), n.yaw)
                }
                None => {
                    let m = TABLE[0] / 2.0 - BLOCK;
                    let (u, v) = (r.range(-m, m), r.range(-m, m));
                    b.at(
                        tx + u * ta.cos() - v * ta.sin(),
                        ty + u * ta.sin() + v * ta.cos(),
                        ta,
                    )
                }
            };
            let (dx, dy) = (cand.x - tx, cand.y - ty);
            let (u, v) = (
                ta.cos() * dx + ta.sin() * dy,
                -ta.sin() * dx + ta.cos() * dy,
            );
            let inside = u.abs() <= TABLE[0] / 2.0 - BLOCK && v.abs() <= TABLE[1] / 2.0 - BLOCK;
            let min_gap = if b.near.is_some() { 0.003 } else { 0.03 };
            let apart = new
                .iter()
                .filter(|c| c.on.is_none())
                .all(|c| gap(&cand, c) >= min_gap);
            if inside && apart {
                placed = Some(Placed {
                    z: top + BLOCK / 2.0,
                    ..cand
                });
                break;
            }
        }
        new.push(placed.ok_or(GenError::Crowded(i))?);
    }
    Ok(new)
}

impl Placed {
    fn at(self, x: f64, y: f64, yaw: f64) -> Placed {
        Placed { x, y, yaw, ..self }
    }
}

/// A HouseChip environment's size.
#[derive(Debug, Clone, PartialEq)]
pub struct HouseParams {
    pub rooms: usize,
    /// Obstacles (wardrobes) that block doors the task does not need.
    pub obstacles: usize,
    pub seed: u64,
}

impl HouseParams {
    /// The CaStL paper's classes: 1 (4–6 rooms, one blocking obstacle), 2 (8–12 rooms, two).
    pub fn of_class(class: Class, seed: u64) -> HouseParams {
        let mut r = Rng::derive(seed, &[0x40a5e]);
        match class.0 {
            1 => HouseParams {
                rooms: 4 + r.below(3),
                obstacles: 1,
                seed,
            },
            _ => HouseParams {
                rooms: 8 + r.below(5),
                obstacles: 2,
                seed,
            },
        }
    }
}

pub const HOUSE_DOMAIN: &str = include_str!("../../domains/housechip/domain.pddl");
const KINDS: &[&str] = &["kitchen", "bedroom", "bath", "office", "storage"];

/// A HouseChip map: rooms of 20 × 20 units on a grid, doors (4 wide) between neighbours, a
/// spanning tree of them from `room0` plus some extra doors that close cycles; every door
/// locked, its key in a room reachable before it; wardrobes behind some extra doors (never
/// one the tree needs), so a shortest plan through them fails in motion and a detour exists.
/// The goal visits two rooms (three from eight rooms up).
///
/// The promise, checked with the TAMP loop itself: exactly `obstacles` wardrobes, and the No
/// task's first (shortest) task plan goes through one of them, so that it fails in motion and
/// the loop finds the detour (Motion differs from Logic, as in the paper). A draft that
/// misses the route moves its first wardrobe behind an extra door the plan uses; a draft
/// whose plan uses none is drawn again from the next sub-seed.
pub fn housechip(p: &HouseParams) -> Result<Generated, GenError> {
    if !(2..=30).contains(&p.rooms) {
        return Err(GenError::Rooms(p.rooms));
    }
    for k in 0..SUBSEEDS {
        let (g, extra) = house_draft(p, k, None)?;
        let Some(report) = promise::run(&g) else {
            continue;
        };
        if promise::detours(&report, p.obstacles) {
            return Ok(g);
        }
        // The doors of the first plan's moves that are extra doors, in plan order.
        let Some(door) = promise::moves(&report)
            .into_iter()
            .find_map(|d| extra.iter().position(|(_, n)| *n == d))
        else {
            continue;
        };
        let (g, _) = house_draft(p, k, Some(extra[door].0))?;
        if promise::run(&g).is_some_and(|r| promise::detours(&r, p.obstacles)) {
            return Ok(g);
        }
    }
    Err(GenError::Promise {
        seed: p.seed,
        tries: SUBSEEDS,
        what: format!(
            "{} obstacles, one on the No task's shortest plan, and a detour",
            p.obstacles
        ),
    })
}

/// One draft of [`housechip`] from sub-seed `k` (0: the seed's own stream); `force`: a door
/// (index) that gets the first wardrobe. Also gives the extra doors, by index and name.
fn house_draft(
    p: &HouseParams,
    k: u64,
    force: Option<usize>,
) -> Result<(Generated, Vec<(usize, String)>), GenError> {
    let mut r = if k == 0 {
        Rng::derive(p.seed, &[p.rooms as u64, p.obstacles as u64, 0x40])
    } else {
        Rng::derive(p.seed, &[p.rooms as u64, p.obstacles as u64, 0x40, k])
    };
    let n = p.rooms;
    let cols = (n as f64).sqrt().ceil() as usize;
    let pos = |i: usize| (i % cols, i / cols);
    let rect = |i: usize| {
        let (c, w) = pos(i);
        [
            20.0 * c as f64,
            20.0 * w as f64,
            20.0 * c as f64 + 20.0,
            20.0 * w as f64 + 20.0,
        ]
    };
    // Neighbour pairs (right, up).
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let ((a, b), (c, d)) = (pos(i), pos(j));
            if (a.abs_diff(c) == 1 && b == d) || (a == c && b.abs_diff(d) == 1) {
                pairs.push((i, j));
            }
        }
    }
    // A random spanning tree from room 0 (Prim's order with random picks).
    let mut parent: Vec<Option<usize>> = vec![None; n];
    let mut inside = vec![false; n];
    inside[0] = true;
    let mut tree = Vec::new();
    while tree.len() + 1 < n {
        let frontier: Vec<(usize, usize)> = pairs
            .iter()
            .flat_map(|&(a, b)| [(a, b), (b, a)])
            .filter(|&(a, b)| inside[a] && !inside[b])
            .collect();
        if frontier.is_empty() {
            break;
        }
        let (a, b) = frontier[r.below(frontier.len())];
        inside[b] = true;
        parent[b] = Some(a);
        tree.push((a, b));
    }
    let off_tree: Vec<(usize, usize)> = pairs
        .iter()
        .copied()
        .filter(|&(a, b)| !tree.contains(&(a, b)) && !tree.contains(&(b, a)))
        .collect();
    let mut extra: Vec<(usize, usize)> = off_tree
        .iter()
        .copied()
        .filter(|_| r.unit() < 0.4)
        .collect();
    // Exactly as many wardrobes as asked: more extra doors when the draw gave too few.
    if off_tree.len() < p.obstacles {
        return Err(GenError::Obstacles {
            rooms: n,
            max: off_tree.len(),
            asked: p.obstacles,
        });
    }
    for &pair in &off_tree {
        if extra.len() >= p.obstacles {
            break;
        }
        if !extra.contains(&pair) {
            extra.push(pair);
        }
    }
    let ancestors = |mut i: usize| {
        let mut v = vec![i];
        while let Some(pp) = parent[i] {
            v.push(pp);
            i = pp;
        }
        v
    };
    // Doors: (from, to, gap) with the key's room.
    struct Door {
        a: usize,
        b: usize,
        gap: [f64; 4],
        key_room: usize,
        extra: bool,
    }
    let mut doors: Vec<Door> = Vec::new();
    for (k, &(a, b)) in tree.iter().chain(extra.iter()).enumerate() {
        let (ra, rb) = (rect(a), rect(b));
        let off = r.range(7.0, 13.0).round();
        let gap = if ra[2] == rb[0] || rb[2] == ra[0] {
            let x = if ra[2] == rb[0] { ra[2] } else { ra[0] };
            [x, ra[1] + off - 2.0, x, ra[1] + off + 2.0]
        } else {
            let y = if ra[3] == rb[1] { ra[3] } else { ra[1] };
            [ra[0] + off - 2.0, y, ra[0] + off + 2.0, y]
        };
        let anc = ancestors(a);
        doors.push(Door {
            a,
            b,
            gap,
            key_room: anc[r.below(anc.len())],
            extra: k >= tree.len(),
        });
    }
    // Wardrobes behind extra doors, on the far side from room 0's tree.
    let mut obstacles: Vec<[f64; 4]> = Vec::new();
    let mut blocked: Vec<usize> = (0..doors.len()).filter(|&d| doors[d].extra).collect();
    let mut picked = Vec::new();
    while picked.len() < p.obstacles && !blocked.is_empty() {
        picked.push(blocked.remove(r.below(blocked.len())));
    }
    if let Some(f) = force
        && !picked.contains(&f)
        && !picked.is_empty()
    {
        picked[0] = f;
    }
    picked.sort_unstable();
    for &d in &picked {
        let dr = &doors[d];
        let side = if r.unit() < 0.5 { dr.a } else { dr.b };
        let rr = rect(side);
        let g = dr.gap;
        let o = if g[0] == g[2] {
            // A vertical wall: the wardrobe stands on `side`'s side of it.
            let (x0, x1) = if g[0] == rr[0] {
                (g[0] + 0.5, g[0] + 3.5)
            } else {
                (g[0] - 3.5, g[0] - 0.5)
            };
            [x0, g[1] - 1.0, x1, g[3] + 1.0]
        } else {
            let (y0, y1) = if g[1] == rr[1] {
                (g[1] + 0.5, g[1] + 3.5)
            } else {
                (g[1] - 3.5, g[1] - 0.5)
            };
            [g[0] - 1.0, y0, g[2] + 1.0, y1]
        };
        obstacles.push(o);
    }
    // Keys: a free spot in their room, away from walls and obstacles.
    let mut keys: Vec<[f64; 2]> = Vec::new();
    for d in &doors {
        let rr = rect(d.key_room);
        let mut at = [rr[0] + 5.0, rr[1] + 5.0];
        for _ in 0..200 {
            let c = [
                r.range(rr[0] + 3.0, rr[2] - 3.0).round(),
                r.range(rr[1] + 3.0, rr[3] - 3.0).round(),
            ];
            let clear = obstacles.iter().all(|o| {
                c[0] < o[0] - 2.0 || c[0] > o[2] + 2.0 || c[1] < o[1] - 2.0 || c[1] > o[3] + 2.0
            });
            let apart = keys.iter().all(|k| (k[0] - c[0]).hypot(k[1] - c[1]) >= 2.0);
            if clear && apart {
                at = c;
                break;
            }
        }
        keys.push(at);
    }
    // Attributes.
    let mut kinds = vec!["hall"];
    for _ in 1..n {
        kinds.push(KINDS[r.below(KINDS.len())]);
    }
    let goal_count = if n >= 8 { 3 } else { 2 };
    let mut goal: Vec<usize> = Vec::new();
    while goal.len() < goal_count.min(n - 1) {
        let g = 1 + r.below(n - 1);
        if !goal.contains(&g) {
            goal.push(g);
        }
    }
    goal.sort_unstable();
    let dname = |d: &Door| format!("d{}-{}", d.a, d.b);
    let name = format!("house-r{}-o{}-s{}", n, p.obstacles, p.seed);
    let mut pr = String::new();
    let _ = writeln!(
        pr,
        "; Generated by `castl gen housechip --rooms {} --obstacles {} --seed {}`.",
        n, p.obstacles, p.seed
    );
    let _ = writeln!(pr, "(define (problem {name})\n  (:domain housechip)");
    let rooms: Vec<String> = (0..n).map(|i| format!("room{i}")).collect();
    let dnames: Vec<String> = doors.iter().map(dname).collect();
    let knames: Vec<String> = (0..doors.len()).map(|i| format!("key{i}")).collect();
    let _ = writeln!(
        pr,
        "  (:objects {} - room\n            {} - door\n            {} - key)",
        rooms.join(" "),
        dnames.join(" "),
        knames.join(" ")
    );
    let _ = write!(pr, "  (:init (at room0)");
    for (i, d) in doors.iter().enumerate() {
        let dn = dname(d);
        let _ = write!(
            pr,
            "\n         (connects {dn} room{a} room{b}) (connects {dn} room{b} room{a}) (locked {dn})\n         (key-at key{i} room{k}) (opens key{i} {dn})",
            a = d.a,
            b = d.b,
            k = d.key_room
        );
    }
    let goals: Vec<String> = goal.iter().map(|g| format!("(visited room{g})")).collect();
    let _ = writeln!(pr, ")\n  (:goal (and {})))", goals.join(" "));
    let mut sc = String::new();
    let obs: Vec<String> = obstacles
        .iter()
        .map(|o| {
            format!(
                "[{}, {}, {}, {}]",
                num(o[0]),
                num(o[1]),
                num(o[2]),
                num(o[3])
            )
        })
        .collect();
    let _ = writeln!(
        sc,
        "{{\n  \"map\": {{\"resolution\": 1, \"wall\": 1, \"start\": [5, 5], \"visit_radius\": 5, \"obstacles\": [{}]}},\n  \"objects\": {{",
        obs.join(", ")
    );
    let mut entries = Vec::new();
    for (i, &kind) in kinds.iter().enumerate() {
        let rr = rect(i);
        let (furniture, bed) = match kind {
            "bedroom" => (
                "[\"bed\"]".to_string(),
                format!(", \"bed-size\": {}", 1 + r.below(4)),
            ),
            "kitchen" => ("[\"table\", \"stove\"]".to_string(), String::new()),
            "office" => ("[\"desk\"]".to_string(), String::new()),
            "hall" => ("[\"sofa\"]".to_string(), String::new()),
            _ => ("[]".to_string(), String::new()),
        };
        entries.push(format!(
            "    \"room{i}\": {{\"kind\": \"{kind}\", \"furniture\": {furniture}{bed}, \"geometry\": {{\"kind\": \"room\", \"rect\": [{}, {}, {}, {}]}}}}",
            num(rr[0]), num(rr[1]), num(rr[2]), num(rr[3])
        ));
    }
    for d in &doors {
        let g = d.gap;
        entries.push(format!(
            "    \"{}\": {{\"geometry\": {{\"kind\": \"door\", \"gap\": [{}, {}, {}, {}], \"locked\": true}}}}",
            dname(d), num(g[0]), num(g[1]), num(g[2]), num(g[3])
        ));
    }
    for (i, k) in keys.iter().enumerate() {
        entries.push(format!(
            "    \"key{i}\": {{\"geometry\": {{\"kind\": \"key\", \"at\": [{}, {}]}}}}",
            num(k[0]),
            num(k[1])
        ));
    }
    let _ = writeln!(sc, "{}\n  }}\n}}", entries.join(",\n"));
    let extra_doors = doors
        .iter()
        .enumerate()
        .filter(|(_, d)| d.extra)
        .map(|(i, d)| (i, dname(d)))
        .collect();
    Ok((
        Generated {
            name,
            domain: HOUSE_DOMAIN,
            problem: pr,
            scene: sc,
        },
        extra_doors,
    ))
}
