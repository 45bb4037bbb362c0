//! `castl bench motion`: castl's RRT-Connect and collision checks against OMPL's RRTConnect
//! with pybullet's collision checks (the Panda URDF of pybullet_data), on the same scenes and
//! the same start and goal configurations, in one run; and castl's whole TAMP loop per case.
//!
//! The queries are the hand-empty transits of castl's own TAMP runs on generated class-1 and
//! class-2 environments (from where the arm is to the pre-grasp above the next block), each
//! with the scene as it stands at that step. Both planners extend by 0.25 rad and check edges
//! at 0.01 rad, and both shortcut their paths. The robots differ in shape (castl's capsules,
//! pybullet's meshes), so a query whose ends collide in the peer's model is counted apart.
//! Last, HouseChip: castl's whole TAMP loop on generated maps (the paper gives 60 s a case).

use super::super::{EXIT_BAD_INPUT, EXIT_OK};
use super::median;
use crate::generate::{self, Class, Params};
use crate::ir::scene::Scene;
use crate::ir::trajectory::Phase;
use crate::motion::panda::Config;
use crate::motion::rng::Rng;
use crate::motion::{World, rrt};
use crate::pipeline::Sources;
use crate::tamp::{self, Verdict};
use serde_json::{Value, json};
use std::time::Instant;

const PEER: &str = include_str!("../../../bench/motion_peer.py");

struct Query {
    scene: Scene,
    start: Config,
    goal: Config,
}

fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

pub fn run_motion(seeds: u64, runs: usize, timeout: f64, python: Option<&str>) -> u8 {
    let runs = runs.max(1);
    outln!(
        "castl bench motion: generated environments, seeds 1..={seeds}, {runs} run(s) per query; times per query (plan + shortcut)"
    );
    let mut queries: Vec<(u8, Query)> = Vec::new();
    let mut loops: Vec<(u8, f64, bool)> = Vec::new();
    for class in [1u8, 2] {
        for seed in 1..=seeds {
            let params = Params::of_class(Class(class), seed);
            let Ok(g) = generate::blocksworld(&params) else {
                continue;
            };
            let mut src = Sources::new();
            let inputs = g.inputs();
            let Some(p) = crate::pipeline::prepare(&mut src, &inputs) else {
                errln!("error: the generated class-{class} seed-{seed} task does not load");
                return EXIT_BAD_INPUT;
            };
            let t0 = Instant::now();
            let r = tamp::tamp(
                &p,
                &tamp::Options {
                    seed,
                    ..tamp::Options::default()
                },
            );
            let secs = t0.elapsed().as_secs_f64();
            let Ok(r) = r else {
                errln!(
                    "internal error: castl tamp failed its own check on class {class} seed {seed}"
                );
                return super::super::solve::EXIT_INTERNAL;
            };
            let solved = matches!(r.verdict, Verdict::Solved { .. });
            loops.push((class, secs, solved));
            if let Verdict::Solved {
                motions: tamp::Motions::Arm { motions, poses },
                ..
            } = &r.verdict
            {
                for (i, m) in motions.iter().enumerate() {
                    for s in &m.segments {
                        if s.phase != Phase::Transit || s.holding.is_some() {
                            continue;
                        }
                        let (Some(a), Some(b)) = (s.waypoints.first(), s.waypoints.last()) else {
                            continue;
                        };
                        let mut scene = p.scene.clone();
                        for (o, pose) in &poses[i] {
                            if let Some(body) = scene.bodies.get_mut(o) {
                                body.pose = *pose;
                            }
                        }
                        queries.push((
                            class,
                            Query {
                                scene,
                                start: *a,
                                goal: *b,
                            },
                        ));
                    }
                }
            }
        }
    }
    // castl on every query.
    let mut ours: Vec<(u8, Vec<f64>, usize, u64, f64)> = Vec::new();
    for (class, q) in &queries {
        let world = World::new(tamp::base_of(&q.scene), &q.scene.bodies);
        let mut scratch = Vec::new();
        let mut times = Vec::new();
        let mut solved = 0;
        let (mut checks, mut check_time) = (0u64, 0.0);
        for run in 0..runs {
            let mut rng = Rng::derive(run as u64, &[0xbe7c]);
            let t0 = Instant::now();
            let mut n = 0u64;
            let mut ct = 0.0;
            let mut free = |c: &Config| {
                let t = Instant::now();
                n += 1;
                let ok = world.collides(c, &[], &mut scratch).is_none();
                ct += t.elapsed().as_secs_f64();
                ok
            };
            let r = rrt::connect(&q.start, &q.goal, 20_000, &mut rng, &mut free);
            if let Ok(mut path) = r {
                rrt::shortcut(&mut path, 60, &mut rng, &mut free);
                solved += 1;
            }
            times.push(t0.elapsed().as_secs_f64());
            checks += n;
            check_time += ct;
        }
        ours.push((*class, times, solved, checks, check_time));
    }
    // The peer on the same queries.
    let peer: Option<Vec<Value>> = python.and_then(|py| {
        let job = json!({
            "runs": runs,
            "timeout": timeout,
            "range": rrt::STEP,
            "resolution": rrt::RESOLUTION,
            "queries": queries.iter().map(|(_, q)| json!({
                "base": [0.0, 0.0, 0.0, 0.0],
                "boxes": q.scene.bodies.values().map(|b| vec![b.pose.x, b.pose.y, b.pose.z, b.pose.yaw, b.size[0], b.size[1], b.size[2]]).collect::<Vec<_>>(),
                "start": q.start,
                "goal": q.goal,
            })).collect::<Vec<_>>(),
        });
        peer_run(py, &job)
    });
    if python.is_some() && peer.is_none() {
        errln!(
            "warning: the peer did not run (needs `pip install ompl pybullet` in that Python); castl's figures only"
        );
    }
    outln!(
        "{:<7} {:>7} {:>26} {:>34} {:>8} {:>22}",
        "class",
        "queries",
        "castl median / p95 / solved",
        "OMPL+pybullet median / p95 / solved",
        "ratio",
        "checks/s castl / peer"
    );
    for class in [1u8, 2] {
        let idx: Vec<usize> = (0..queries.len())
            .filter(|&i| queries[i].0 == class)
            .collect();
        if idx.is_empty() {
            continue;
        }
        let med = |i: usize| median(ours[i].1.clone());
        let ct: Vec<f64> = idx.iter().map(|&i| med(i)).collect();
        let solved: usize = idx.iter().map(|&i| ours[i].2).sum();
        let (checks, ctime): (u64, f64) = idx
            .iter()
            .fold((0, 0.0), |a, &i| (a.0 + ours[i].3, a.1 + ours[i].4));
        let ours_cps = checks as f64 / ctime.max(1e-12);
        let mut line = format!(
            "{:<7} {:>7} {:>10.2} ms {:>7.2} ms {:>3}/{:<3}",
            class,
            idx.len(),
            1e3 * quantile(ct.clone(), 0.5),
            1e3 * quantile(ct.clone(), 0.95),
            solved,
            idx.len() * runs
        );
        match &peer {
            Some(res) => {
                let pt: Vec<f64> = idx
                    .iter()
                    .filter_map(|&i| res.get(i))
                    .map(|r| {
                        median(
                            r["times"]
                                .as_array()
                                .map(|v| v.iter().filter_map(Value::as_f64).collect())
                                .unwrap_or_default(),
                        )
                    })
                    .collect();
                let ps: u64 = idx
                    .iter()
                    .filter_map(|&i| res.get(i))
                    .map(|r| r["solved"].as_u64().unwrap_or(0))
                    .sum();
                let pc: f64 = idx
                    .iter()
                    .filter_map(|&i| res.get(i))
                    .map(|r| r["checks"].as_f64().unwrap_or(0.0))
                    .sum();
                let pct: f64 = idx
                    .iter()
                    .filter_map(|&i| res.get(i))
                    .map(|r| r["check_time"].as_f64().unwrap_or(0.0))
                    .sum();
                let bad: usize = idx
                    .iter()
                    .filter_map(|&i| res.get(i))
                    .filter(|r| r["ends_valid"] == false)
                    .count();
                let ratio = quantile(pt.clone(), 0.5) / quantile(ct.clone(), 0.5);
                line.push_str(&format!(
                    " {:>12.2} ms {:>9.2} ms {:>3}/{:<3}{} {:>7.1}x {:>10.0} / {:>8.0}",
                    1e3 * quantile(pt.clone(), 0.5),
                    1e3 * quantile(pt, 0.95),
                    ps,
                    idx.len() * runs,
                    if bad > 0 {
                        format!(" ({bad} ends in collision for it)")
                    } else {
                        String::new()
                    },
                    ratio,
                    ours_cps,
                    pc / pct.max(1e-12)
                ));
            }
            None => line.push_str(&format!(" {:>34} {:>8} {:>10.0} / -", "-", "-", ours_cps)),
        }
        outln!("{line}");
    }
    outln!("whole TAMP loop per case (castl tamp, generate + solve + motion + check):");
    for class in [1u8, 2] {
        let ts: Vec<f64> = loops.iter().filter(|l| l.0 == class).map(|l| l.1).collect();
        let ok = loops.iter().filter(|l| l.0 == class && l.2).count();
        if !ts.is_empty() {
            outln!(
                "  class {class}: {} cases, {ok} solved, median {:.3} s, p95 {:.3} s",
                ts.len(),
                quantile(ts.clone(), 0.5),
                quantile(ts, 0.95)
            );
        }
    }
    house(seeds * 4);
    EXIT_OK
}

/// HouseChip: the whole TAMP loop per generated case (A* on the map's grid).
fn house(seeds: u64) {
    outln!("HouseChip, whole TAMP loop per generated case (seeds 1..={seeds}; A* on the grid):");
    outln!(
        "  {:<7} {:>6} {:>7} {:>20} {:>14} {:>12} {:>14}",
        "class",
        "cases",
        "solved",
        "median / p95 time",
        "task plans",
        "A* queries",
        "A* median"
    );
    for class in [1u8, 2] {
        let (mut times, mut plans, mut queries, mut astar) =
            (Vec::new(), 0usize, 0usize, Vec::new());
        let mut solved = 0;
        for seed in 1..=seeds {
            let params = generate::HouseParams::of_class(Class(class), seed);
            let Ok(g) = generate::housechip(&params) else {
                continue;
            };
            let mut src = Sources::new();
            let inputs = g.inputs();
            let t0 = Instant::now();
            let Some(p) = crate::pipeline::prepare(&mut src, &inputs) else {
                continue;
            };
            let Ok(r) = tamp::tamp(
                &p,
                &tamp::Options {
                    seed,
                    ..tamp::Options::default()
                },
            ) else {
                continue;
            };
            times.push(t0.elapsed().as_secs_f64());
            solved += usize::from(matches!(r.verdict, Verdict::Solved { .. }));
            plans += r.attempts;
            queries += r.stats.queries;
            astar.push(r.motion_time.as_secs_f64() / r.stats.queries.max(1) as f64);
        }
        if times.is_empty() {
            continue;
        }
        let n = times.len();
        outln!(
            "  {:<7} {:>6} {:>7} {:>9.3} / {:>6.3} s {:>14.2} {:>12} {:>11.1} us",
            class,
            n,
            solved,
            quantile(times.clone(), 0.5),
            quantile(times, 0.95),
            plans as f64 / n as f64,
            queries,
            1e6 * quantile(astar, 0.5)
        );
    }
}

fn peer_run(python: &str, job: &Value) -> Option<Vec<Value>> {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let mut child = Command::new(python)
        .args(["-c", PEER])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let text = serde_json::to_string(job).ok()?;
    child.stdin.take()?.write_all(text.as_bytes()).ok()?;
    let out = child.wait_with_output().ok()?;
    let v: Value = serde_json::from_slice(&out.stdout).ok()?;
    v["results"].as_array().cloned()
}
