//! Greedy action elimination (Fink and Yang 1992; Nakhost and Müller 2010): a plan found by
//! a greedy search or at a long SAT horizon often holds detours (pick a block up, put it
//! down). Each action in turn is dropped, with every later action that then no longer
//! applies; the cut is kept when the goal (and what the compiled constraints require at the
//! end) still holds. On the compiled task the monitors are fluents, so a cut that breaks a
//! constraint breaks a precondition or the goal, and is not kept.

use super::Control;
use super::space::{Successors, apply, holds, initial};
use crate::back::classical::Compiled;

/// `plan` (ground action indices) with redundant actions removed, or `None` when it does
/// not run on the compiled task to the goal (then it is not castl's to shorten). Stops
/// early, keeping what was cut so far, when `ctl` halts.
pub fn shorten(c: &Compiled, plan: &[usize], ctl: &Control) -> Option<Vec<usize>> {
    let mut steps = compiled_steps(c, plan)?;
    let words = super::space::words(c.names.len());
    let mut next = Vec::with_capacity(words);
    trace(c, &steps, words, |_| {})?;
    // `before`: the state before steps[i].
    let mut before = initial(c, words);
    let mut trial = Vec::with_capacity(words);
    let mut kept: Vec<u32> = Vec::with_capacity(steps.len());
    let mut i = 0;
    while i < steps.len() {
        if ctl.halted() {
            break;
        }
        trial.clear();
        trial.extend_from_slice(&before);
        kept.clear();
        for &b in &steps[i + 1..] {
            let a = &c.actions[b as usize];
            if holds(&a.pre, &trial) {
                apply(a, &trial, &mut next);
                std::mem::swap(&mut trial, &mut next);
                kept.push(b);
            }
        }
        if holds(&c.goal, &trial) {
            steps.truncate(i);
            steps.extend_from_slice(&kept);
            continue;
        }
        apply(&c.actions[steps[i] as usize], &before, &mut next);
        std::mem::swap(&mut before, &mut next);
        i += 1;
    }
    Some(
        steps
            .into_iter()
            .map(|a| c.actions[a as usize].ground)
            .collect(),
    )
}

/// Plan neighbourhood graph search (Nakhost and Müller 2010): the states of `plan` and every
/// state within a few actions of them, breadth first from all of them at once until
/// `budget` states are held; then the shortest path from the initial state to a goal state
/// through those states alone. It is never longer than `plan` (whose states are all held),
/// and is shorter when a detour of the plan has a shortcut near it. `None` when the plan
/// does not run on the compiled task or `ctl` halts.
pub fn neighbourhood(
    c: &Compiled,
    plan: &[usize],
    budget: usize,
    ctl: &Control,
) -> Option<Neighbourhood> {
    neighbourhood_with(c, &Successors::new(c), plan, budget, ctl)
}

/// What [`neighbourhood`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Neighbourhood {
    /// The shortest plan through the neighbourhood (ground action indices).
    pub plan: Vec<usize>,
    /// Whether the neighbourhood closed before the budget: it holds every state reachable
    /// from the initial one (which is among the plan's), so `plan` is a shortest plan.
    pub whole: bool,
}

/// [`neighbourhood`] with the successor index of `c` already built (the search has one).
pub(super) fn neighbourhood_with(
    c: &Compiled,
    succ: &Successors,
    plan: &[usize],
    budget: usize,
    ctl: &Control,
) -> Option<Neighbourhood> {
    use super::space::{NONE, Space};
    use std::collections::VecDeque;
    let steps = compiled_steps(c, plan)?;
    // Room for the whole neighbourhood at once (up to the search's own cap): grown by
    // doubling, the arena and the table would hold up to twice what they use, and three
    // times while a vector is copied.
    let room = budget.min(super::neighbourhood_states(c)) + plan.len() + 1;
    let mut v = Space::with_capacity(c.names.len(), room);
    let words = v.words;
    let mut next = Vec::with_capacity(words);
    let mut queue: VecDeque<u32> = VecDeque::with_capacity(room);
    // Every state of the plan, the initial one first (node 0).
    let mut s = trace(c, &steps, words, |s| {
        if v.find(s).is_none() {
            let id = v.insert(s, NONE, NONE, 0);
            queue.push_back(id);
        }
    })?;
    let root = 0;
    // Grow the neighbourhood breadth first (g: distance from the plan).
    let mut apps = Vec::new();
    let mut tick = 0u32;
    let mut whole = true;
    'grow: while let Some(id) = queue.pop_front() {
        tick = tick.wrapping_add(1);
        if tick.is_multiple_of(256) && ctl.halted() {
            return None;
        }
        s.clear();
        s.extend_from_slice(v.state(id));
        let g = v.nodes[id as usize].g;
        succ.applicable(c, &s, &mut apps);
        for &a in &apps {
            apply(&c.actions[a as usize], &s, &mut next);
            if v.find(&next).is_none() {
                let n = v.insert(&next, NONE, NONE, g + 1);
                queue.push_back(n);
                if v.nodes.len() >= budget {
                    whole = false;
                    break 'grow;
                }
            }
        }
    }
    // Breadth first from the initial state through the neighbourhood alone.
    let n = v.nodes.len();
    let mut parent: Vec<(u32, u32)> = vec![(NONE, NONE); n];
    let mut seen = vec![false; n];
    seen[root as usize] = true;
    queue.clear();
    queue.push_back(root);
    while let Some(id) = queue.pop_front() {
        tick = tick.wrapping_add(1);
        if tick.is_multiple_of(256) && ctl.halted() {
            return None;
        }
        s.clear();
        s.extend_from_slice(v.state(id));
        if holds(&c.goal, &s) {
            let mut out = Vec::new();
            let mut at = id;
            while parent[at as usize].0 != NONE {
                let (p, a) = parent[at as usize];
                out.push(c.actions[a as usize].ground);
                at = p;
            }
            out.reverse();
            return Some(Neighbourhood { plan: out, whole });
        }
        succ.applicable(c, &s, &mut apps);
        for &a in &apps {
            apply(&c.actions[a as usize], &s, &mut next);
            if let Some(w) = v.find(&next)
                && !seen[w as usize]
            {
                seen[w as usize] = true;
                parent[w as usize] = (id, a);
                queue.push_back(w);
            }
        }
    }
    // Not reached: the plan's own states lead to the goal.
    None
}

/// Runs compiled steps from the initial state, showing `visit` every state on the way
/// (the initial one first); the final state, or `None` when a precondition or the goal
/// fails.
fn trace(
    c: &Compiled,
    steps: &[u32],
    words: usize,
    mut visit: impl FnMut(&[u64]),
) -> Option<Vec<u64>> {
    let mut s = initial(c, words);
    let mut next = Vec::with_capacity(words);
    visit(&s);
    for &a in steps {
        let a = &c.actions[a as usize];
        if !holds(&a.pre, &s) {
            return None;
        }
        apply(a, &s, &mut next);
        std::mem::swap(&mut s, &mut next);
        visit(&s);
    }
    holds(&c.goal, &s).then_some(s)
}

/// The compiled actions of a plan of ground actions (`None`: one of them was compiled away).
fn compiled_steps(c: &Compiled, plan: &[usize]) -> Option<Vec<u32>> {
    const NONE: u32 = u32::MAX;
    let top = c.actions.iter().map(|a| a.ground + 1).max().unwrap_or(0);
    let mut of_ground = vec![NONE; top];
    for (i, a) in c.actions.iter().enumerate() {
        of_ground[a.ground] = i as u32;
    }
    plan.iter()
        .map(|&g| of_ground.get(g).copied().filter(|&i| i != NONE))
        .collect()
}
