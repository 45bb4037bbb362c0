//! The TAMP loop's recall on layouts whose feasibility is known by construction: a generated
//! BlocksWorld layout, a random walk of arm steps grounded in motion and passed by the
//! independent motion check (the witness), and as the goal where that walk left the block it
//! moved last. Every such task has a motion-feasible plan (the witness), so every answer but
//! "solved" is a miss.

use crate::generate::{self, Class, Params};
use crate::ground::Grounded;
use crate::ir::ObjId;
use crate::ir::trajectory::StepMotion;
use crate::motion::rng::Rng;
use crate::motion::{Budget, Grounder, Primitive, World};
use crate::pipeline::{self, Prepared, Sources};
use crate::tamp;
use std::time::Instant;

/// One layout's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    pub class: u8,
    pub seed: u64,
    /// The witness's steps.
    pub witness: usize,
    pub goal: String,
    /// The loop's verdict (`solved`, `infeasible`, `not-found`).
    pub verdict: &'static str,
    pub seconds: f64,
    pub lemmas: usize,
    pub task_plans: usize,
}

fn prepare(g: &generate::Generated) -> Result<Prepared, String> {
    let mut src = Sources::new();
    pipeline::prepare(&mut src, &g.inputs())
        .ok_or_else(|| crate::diag::render_text(&src.map, &src.diags, false))
}

/// A random walk of `steps` arm steps (more, to end with the hand empty) from the layout's
/// start, each grounded in motion; its actions and motions.
fn walk(p: &Prepared, steps: usize, rng: &mut Rng) -> (Vec<usize>, Vec<StepMotion>) {
    let g: &Grounded = &p.grounded;
    let world = World::new(tamp::base_of(&p.scene), &p.scene.bodies);
    let mut grounder = Grounder::new(world, tamp::home_of(&p.scene), Budget::default());
    let mut s = g.init.clone();
    let (mut actions, mut motions) = (Vec::new(), Vec::new());
    let mut holding = false;
    while actions.len() < steps || holding {
        let mut candidates: Vec<(usize, Primitive)> = (0..g.actions.len())
            .filter(|&a| g.actions[a].pre.holds(&s))
            .filter_map(|a| Some((a, tamp::primitive(&p.task, g, a)?)))
            .collect();
        // A seeded shuffle, then up to eight tries.
        for i in (1..candidates.len()).rev() {
            candidates.swap(i, rng.below(i + 1));
        }
        let mut moved = false;
        for &(a, prim) in candidates.iter().take(8) {
            let saved = grounder.clone();
            match grounder.step(actions.len(), prim, rng) {
                Ok(m) => {
                    g.actions[a].apply(&mut s);
                    holding = matches!(prim, Primitive::Pick { .. });
                    actions.push(a);
                    motions.push(m);
                    moved = true;
                    break;
                }
                Err(_) => grounder = saved,
            }
        }
        if !moved || actions.len() > 4 * steps + 2 {
            break;
        }
    }
    if holding {
        actions.pop();
        motions.pop();
    }
    (actions, motions)
}

/// The supports of the blocks in a symbolic state: `(block, support)`, sorted.
fn supports(p: &Prepared, s: &[bool]) -> Vec<(ObjId, ObjId)> {
    let on = p.task.domain.find_pred("on");
    let on_table = p.task.domain.find_pred("on-table");
    let mut v: Vec<(ObjId, ObjId)> = p
        .grounded
        .fluents
        .iter()
        .enumerate()
        .filter(|(i, f)| s[*i] && (Some(f.pred) == on || Some(f.pred) == on_table))
        .map(|(_, f)| (f.args[0], f.args[1]))
        .collect();
    v.sort();
    v
}

/// Runs the recall trial of `class` and `seed` within `timeout` seconds for the loop.
/// `Ok(None)`: no witness could be built (the walk moved nothing).
pub fn trial(class: u8, seed: u64, timeout: f64) -> Result<Option<Trial>, String> {
    let params = Params::of_class(Class(class), seed);
    let g = generate::blocksworld(&params).map_err(|e| e.to_string())?;
    let p = prepare(&g)?;
    let mut rng = Rng::derive(seed, &[0x7ec0, u64::from(class)]);
    let steps = if class == 1 { 6 } else { 8 };
    let (actions, motions) = walk(&p, steps, &mut rng);
    // Where the walk left the blocks it moved: the goal.
    let mut end = p.grounded.init.clone();
    for &a in &actions {
        p.grounded.actions[a].apply(&mut end);
    }
    let (before, after) = (supports(&p, &p.grounded.init), supports(&p, &end));
    let table_ty = p.task.domain.find_type("table");
    let table_names: Vec<ObjId> = p
        .task
        .objects()
        .filter(|(_, o)| {
            table_ty.is_some_and(|t| o.ty.0.iter().any(|&x| p.task.domain.is_subtype(x, t)))
        })
        .map(|(id, _)| id)
        .collect();
    let name = |o: ObjId| p.task.object(o).name.clone();
    // The goal names the block the walk moved last, where it left it: the walk may have had
    // to clear its neighbours first, which a plan must find too.
    let last = actions
        .last()
        .and_then(|&a| match tamp::primitive(&p.task, &p.grounded, a) {
            Some(Primitive::Place { block, .. }) => Some(block),
            _ => None,
        });
    let changed: Vec<(ObjId, ObjId)> = after
        .iter()
        .copied()
        .filter(|x| !before.contains(x))
        .collect();
    let named: Vec<(ObjId, ObjId)> = changed
        .iter()
        .copied()
        .filter(|x| Some(x.0) == last)
        .collect();
    // (Should the last block be back where it started, every block the walk moved.)
    let goal: Vec<String> = if named.is_empty() { &changed } else { &named }
        .iter()
        .map(|&(b, on)| {
            if table_names.contains(&on) {
                format!("(on-table {} {})", name(b), name(on))
            } else {
                format!("(on {} {})", name(b), name(on))
            }
        })
        .collect();
    if goal.is_empty() {
        return Ok(None);
    }
    // The witness passes the independent motion check.
    let finals: Vec<(ObjId, Option<ObjId>)> = after.iter().map(|&(b, s)| (b, Some(s))).collect();
    let names: Vec<String> = p.task.objects().map(|(_, o)| o.name.clone()).collect();
    crate::motion_check::check(&p.scene, &motions, &finals, &names).map_err(|e| {
        format!(
            "class {class} seed {seed}: the witness fails the motion check at step {}: {}",
            e.step + 1,
            e.why
        )
    })?;
    let goal_text = format!("(:goal (and {}))", goal.join(" "));
    let problem = crate::llm::translate::replace_goal(&g.problem, &goal_text)
        .ok_or_else(|| "the generated problem has no goal".to_string())?;
    let task = prepare(&generate::Generated { problem, ..g })?;
    let opts = tamp::Options {
        timeout: Some(timeout),
        seed,
        ..tamp::Options::default()
    };
    let t0 = Instant::now();
    let r = tamp::tamp(&task, &opts).map_err(|b| b.to_string())?;
    Ok(Some(Trial {
        class,
        seed,
        witness: actions.len(),
        goal: goal_text,
        verdict: r.verdict.name(),
        seconds: t0.elapsed().as_secs_f64(),
        lemmas: r.lemmas.len(),
        task_plans: r.attempts,
    }))
}

/// Whether the loop solved the trial.
pub fn solved(t: &Trial) -> bool {
    t.verdict == "solved"
}
