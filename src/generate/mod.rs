//! Generated environments: `castl gen blocksworld` writes a BlocksWorld-on-tables problem and
//! its scene (geometry and colours) from a seed, the same bytes for the same arguments on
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
}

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
}

/// A generated task: the domain, the problem and the scene, as text.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    pub name: String,
    pub domain: &'static str,
    pub problem: String,
    pub scene: String,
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

pub fn blocksworld(p: &Params) -> Result<Generated, GenError> {
    if !(1..=4).contains(&p.tables) {
        return Err(GenError::Tables(p.tables));
    }
    if !(1..=40).contains(&p.blocks) {
        return Err(GenError::Blocks(p.blocks));
    }
    let mut r = Rng::derive(p.seed, &[p.tables as u64, p.blocks as u64]);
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
                let b = blocks[grounded[r.below(grounded.len())]];
                let side = r.below(4) as f64 * PI / 2.0 + b.yaw;
                let d = BLOCK + r.range(0.004, 0.012);
                Placed {
                    x: b.x + d * side.cos(),
                    y: b.y + d * side.sin(),
                    z: top + BLOCK / 2.0,
                    yaw: b.yaw,
                    table: b.table,
                    on: None,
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
