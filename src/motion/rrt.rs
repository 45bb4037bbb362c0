//! RRT-Connect (Kuffner and LaValle 2000) in joint space, with edge checks at a fixed
//! resolution and random shortcut smoothing. Written here rather than taken from openrr's `rrt`
//! crate: that crate draws from `rand`'s thread-local generator, and castl's runs must repeat
//! bit for bit under `--seed`.

use super::panda::{self, Config, DOF};
use super::rng::Rng;

/// The largest joint change between two configurations an edge check tests.
pub const RESOLUTION: f64 = 0.01;
/// How far one extension reaches (Euclidean, radians).
pub const STEP: f64 = 0.25;

pub fn distance(a: &Config, b: &Config) -> f64 {
    (0..DOF).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

pub fn lerp(a: &Config, b: &Config, t: f64) -> Config {
    let mut q = *a;
    for i in 0..DOF {
        q[i] = a[i] + (b[i] - a[i]) * t;
    }
    q
}

/// Whether the straight edge is free, tested every [`RESOLUTION`] of the largest joint change
/// (the end points included).
pub fn edge_free(a: &Config, b: &Config, free: &mut dyn FnMut(&Config) -> bool) -> bool {
    let span = (0..DOF).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
    let n = (span / RESOLUTION).ceil().max(1.0) as usize;
    (0..=n).all(|k| free(&lerp(a, b, k as f64 / n as f64)))
}

struct Tree {
    nodes: Vec<Config>,
    parent: Vec<usize>,
}

impl Tree {
    fn nearest(&self, q: &Config) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, n) in self.nodes.iter().enumerate() {
            let d = distance(n, q);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }
    fn path_to_root(&self, mut i: usize) -> Vec<Config> {
        let mut out = vec![self.nodes[i]];
        while i != 0 {
            i = self.parent[i];
            out.push(self.nodes[i]);
        }
        out
    }
    /// Extends toward `q` by one step; the new node's index, and whether it reached `q`.
    fn extend(
        &mut self,
        q: &Config,
        free: &mut dyn FnMut(&Config) -> bool,
    ) -> Option<(usize, bool)> {
        let near = self.nearest(q);
        let from = self.nodes[near];
        let d = distance(&from, q);
        let (to, reached) = if d <= STEP {
            (*q, true)
        } else {
            (lerp(&from, q, STEP / d), false)
        };
        if !edge_free(&from, &to, free) {
            return None;
        }
        self.nodes.push(to);
        self.parent.push(near);
        Some((self.nodes.len() - 1, reached))
    }
}

/// Why a query failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoPath {
    StartInCollision,
    GoalInCollision,
    Budget { iterations: usize },
}

/// A collision-free path from `start` to `goal` (both included), within `iterations`.
pub fn connect(
    start: &Config,
    goal: &Config,
    iterations: usize,
    rng: &mut Rng,
    free: &mut dyn FnMut(&Config) -> bool,
) -> Result<Vec<Config>, NoPath> {
    if !free(start) {
        return Err(NoPath::StartInCollision);
    }
    if !free(goal) {
        return Err(NoPath::GoalInCollision);
    }
    if edge_free(start, goal, free) {
        return Ok(vec![*start, *goal]);
    }
    let mut a = Tree {
        nodes: vec![*start],
        parent: vec![0],
    };
    let mut b = Tree {
        nodes: vec![*goal],
        parent: vec![0],
    };
    let mut a_is_start = true;
    for _ in 0..iterations {
        let mut sample = [0.0; DOF];
        for (i, s) in sample.iter_mut().enumerate() {
            *s = rng.range(panda::LOWER[i], panda::UPPER[i]);
        }
        if let Some((new, _)) = a.extend(&sample, free) {
            let target = a.nodes[new];
            // Connect: extend b toward the new node until it arrives or is stopped.
            loop {
                match b.extend(&target, free) {
                    Some((nb, true)) => {
                        let mut pa = a.path_to_root(new);
                        let pb = b.path_to_root(nb);
                        pa.reverse();
                        pa.extend(pb.into_iter().skip(1));
                        if !a_is_start {
                            pa.reverse();
                        }
                        return Ok(pa);
                    }
                    Some((_, false)) => {}
                    None => break,
                }
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    Err(NoPath::Budget { iterations })
}

/// Random shortcuts: joins two waypoints directly where the edge is free, `rounds` times.
pub fn shortcut(
    path: &mut Vec<Config>,
    rounds: usize,
    rng: &mut Rng,
    free: &mut dyn FnMut(&Config) -> bool,
) {
    for _ in 0..rounds {
        if path.len() < 3 {
            return;
        }
        let i = rng.below(path.len() - 2);
        let j = i + 2 + rng.below(path.len() - i - 2);
        if edge_free(&path[i], &path[j], free) {
            path.drain(i + 1..j);
        }
    }
}
