//! The compiled task printed lifted: every action schema whose groundings the constraints
//! leave alone stays a schema, as the domain wrote it; only the groundings a constraint
//! changes (a precondition added, a monitor updated, the action forbidden) are specialised,
//! as 0-ary actions, and the schema excludes them by equality on its parameters.
//!
//! A planner then grounds (and prunes) the task itself, as it would the original files: on a
//! task without constraints the output is the original domain. Specialised actions name
//! problem objects, which a domain can only name as constants, so when there are any the
//! objects move to the domain's `:constants` (in order: every object keeps its id).
//!
//! Which groundings a constraint touches is read off the ground compilation ([`lower`]): a
//! ground action is unchanged when its compiled precondition and effects are its own. The
//! exclusion is `(not (= ?p o))` for each value o when one parameter tells the touched
//! groundings from the others, else a static marker predicate true of exactly the touched
//! argument tuples, `(not (castl-special-stack ?x ?y))`. 0-ary schemas (and, for
//! `--no-conditional-effects`, schemas with `when`) are printed ground. Domains the lifted
//! form cannot carry over faithfully (derived predicates, PDDL 1.2 `:vars`, preferences in
//! preconditions or goals) are printed ground throughout ([`super::compile`]).

use super::{
    Action, Classical, Compiled, Eff, Options, Stats, Unsupported, lower, printable,
    split_conditional,
};
use crate::back::{ground_atom, ground_formula};
use crate::ground::{Grounded, Prop};
use crate::ir::*;

/// Compiles the constraints away and prints the task lifted where the constraints allow.
pub fn compile_lifted(
    task: &Task,
    g: &Grounded,
    opts: Options,
) -> Result<Classical, Vec<Unsupported>> {
    let d = &task.domain;
    let ground_only = !d.derived.is_empty()
        || d.actions
            .iter()
            .any(|a| !a.vars.is_empty() || has_preference(&a.precondition))
        || has_preference(&task.problem.goal)
        || d.requirements.contains(&Requirement::DurativeActions);
    if ground_only {
        return super::compile(g, &d.name, &task.problem.name, opts);
    }
    let c = printable(lower(g))?;
    Ok(print_lifted(task, g, &c, opts))
}

fn has_preference(f: &Formula) -> bool {
    match f {
        Formula::Preference(..) => true,
        Formula::True | Formula::Atom(_) | Formula::Eq(..) => false,
        Formula::Not(x) | Formula::Forall(_, x) | Formula::Exists(_, x) => has_preference(x),
        Formula::And(xs) | Formula::Or(xs) => xs.iter().any(has_preference),
        Formula::Imply(a, b) => has_preference(a) || has_preference(b),
    }
}

/// How a schema is printed.
enum Form {
    /// As written, plus this exclusion of the specialised groundings (none: `True`).
    Lifted(Formula),
    /// As written, excluding these argument tuples by a static predicate that holds of them
    /// (`(not (castl-special-stack ?x ?y))`): no single parameter tells them apart, and a
    /// conjunction of `(not (and (= ?x a) (= ?y b)))` is a disjunction per tuple, which
    /// planners multiply out (2^k actions).
    Marked(Vec<Vec<ObjId>>),
    /// Every grounding specialised.
    Ground,
}

fn unchanged(g: &Grounded, compiled: &[Option<&Action>], i: usize) -> bool {
    let Some(a) = compiled[i] else { return false };
    let o = &g.actions[i];
    a.pre == o.pre
        && a.effects.len() == o.effects.len()
        && a.effects
            .iter()
            .zip(&o.effects)
            .all(|(x, y)| x.cond == y.cond && x.fluent == y.fluent && x.add == y.add)
}

fn has_when(e: &Effect) -> bool {
    match e {
        Effect::When(..) => true,
        Effect::And(xs) => xs.iter().any(has_when),
        Effect::Forall(_, x) => has_when(x),
        Effect::Add(_) | Effect::Del(_) | Effect::IncreaseCost(_) => false,
    }
}

/// How schema `s` is printed, given its ground actions (`mine`) and which of them the
/// constraints touch.
fn form(
    a: &crate::ir::Action,
    g: &Grounded,
    mine: &[usize],
    touched: &[bool],
    opts: Options,
) -> Form {
    if opts.no_conditional_effects && has_when(&a.effect) {
        return Form::Ground;
    }
    let hit: Vec<usize> = mine.iter().copied().filter(|&i| touched[i]).collect();
    if hit.is_empty() {
        return Form::Lifted(Formula::True);
    }
    if a.params.is_empty() {
        return Form::Ground;
    }
    let var = |p: usize| Term::Var(a.params[p].name.clone());
    // One parameter whose values tell the touched groundings apart: the fewest values wins.
    let mut best: Option<(usize, Vec<ObjId>)> = None;
    for p in 0..a.params.len() {
        let mut values: Vec<ObjId> = hit.iter().map(|&i| g.actions[i].args[p]).collect();
        values.sort_unstable();
        values.dedup();
        let separates = mine
            .iter()
            .all(|&i| touched[i] || values.binary_search(&g.actions[i].args[p]).is_err());
        if separates && best.as_ref().is_none_or(|(_, v)| values.len() < v.len()) {
            best = Some((p, values));
        }
    }
    if let Some((p, values)) = best {
        return Form::Lifted(Formula::And(
            values
                .into_iter()
                .map(|o| Formula::Not(Box::new(Formula::Eq(var(p), Term::Obj(o)))))
                .collect(),
        ));
    }
    Form::Marked(
        hit.iter()
            .map(|&i| g.actions[i].args[..a.params.len()].to_vec())
            .collect(),
    )
}

/// `name`, or `name-2`, ... if the domain has a predicate of that name.
fn unique_predicate(d: &Domain, name: &str) -> String {
    let mut names = crate::names::pddl_unique(
        d.predicates
            .iter()
            .map(|p| p.name.clone())
            .chain(std::iter::once(name.to_string())),
    );
    names.pop().unwrap_or_else(|| name.to_string())
}

fn print_lifted(task: &Task, g: &Grounded, c: &Compiled, opts: Options) -> Classical {
    let mut domain = task.domain.clone();
    let mut problem = task.problem.clone();
    domain.constraints = None;
    problem.constraints = None;
    let nf = c.fluents;
    let nowhere = crate::diag::Span::new(crate::diag::FileId(0), 0, 0);
    let mut compiled: Vec<Option<&Action>> = vec![None; g.actions.len()];
    for a in &c.actions {
        compiled[a.ground] = Some(a);
    }
    let touched: Vec<bool> = (0..g.actions.len())
        .map(|i| !unchanged(g, &compiled, i))
        .collect();
    let mut by_schema: Vec<Vec<usize>> = vec![Vec::new(); domain.actions.len()];
    for (i, a) in g.actions.iter().enumerate() {
        by_schema[a.schema.0 as usize].push(i);
    }
    // The monitors: 0-ary predicates after the domain's own.
    let monitor0 = domain.predicates.len();
    let taken: Vec<String> = domain.predicates.iter().map(|p| p.name.clone()).collect();
    let monitor_names = crate::names::pddl_unique(
        taken.iter().cloned().chain(
            c.names[nf..]
                .iter()
                .map(|n| crate::names::pddl_identifier(n)),
        ),
    );
    for name in &monitor_names[taken.len()..] {
        domain.predicates.push(Predicate {
            name: name.clone(),
            params: Vec::new(),
        });
        domain.spans.predicates.push(nowhere);
    }
    // Each schema lifted (with its exclusion) or ground; the specialised ground actions.
    let mut reqs: Vec<Requirement> = Vec::new();
    let mut special: Vec<Action> = Vec::new();
    let mut keep = vec![true; domain.actions.len()];
    let mut names: Vec<(String, usize)> = Vec::new();
    let mut stats = Stats {
        dropped: c.stats.dropped,
        monitors: c.stats.monitors,
        soft_left_out: c.stats.soft_left_out,
        ..Stats::default()
    };
    for (s, mine) in by_schema.iter().enumerate() {
        let form = form(&task.domain.actions[s], g, mine, &touched, opts);
        if !matches!(form, Form::Ground) {
            // Kept lifted: the touched groundings are specialised, the rest map back by name.
            stats.lifted += 1;
            for &i in mine {
                if touched[i] {
                    special.extend(compiled[i].cloned());
                } else {
                    let n = g.actions[i].name.trim_matches(|ch| ch == '(' || ch == ')');
                    names.push((n.to_string(), i));
                }
            }
        }
        match form {
            Form::Lifted(exclusion) => {
                if exclusion != Formula::True {
                    exclusion.requirements(&mut reqs);
                    let a = &mut domain.actions[s];
                    a.precondition = Formula::And(vec![a.precondition.clone(), exclusion]);
                }
            }
            Form::Marked(tuples) => {
                let a = &task.domain.actions[s];
                let marker = unique_predicate(&domain, &format!("castl-special-{}", a.name));
                domain.predicates.push(Predicate {
                    name: marker,
                    params: a.params.clone(),
                });
                domain.spans.predicates.push(nowhere);
                let pred = PredId((domain.predicates.len() - 1) as u32);
                problem
                    .init
                    .extend(tuples.into_iter().map(|args| GroundAtom { pred, args }));
                reqs.push(Requirement::NegativePreconditions);
                let a = &mut domain.actions[s];
                let exclusion = Formula::Not(Box::new(Formula::Atom(Atom {
                    pred,
                    args: a.params.iter().map(|p| Term::Var(p.name.clone())).collect(),
                })));
                a.precondition = Formula::And(vec![a.precondition.clone(), exclusion]);
            }
            Form::Ground => {
                keep[s] = false;
                special.extend(mine.iter().filter_map(|&i| compiled[i].cloned()));
            }
        }
    }
    if opts.no_conditional_effects {
        special = split_conditional(special);
    }
    let total_cost = domain
        .functions
        .iter()
        .position(|f| f.name == "total-cost")
        .map(|i| FuncId(i as u32));
    let mut kept = keep.iter();
    domain
        .actions
        .retain(|_| kept.next().copied().unwrap_or(true));
    let mut kept = keep.iter();
    domain
        .spans
        .actions
        .retain(|_| kept.next().copied().unwrap_or(true));
    let schema_names: Vec<String> = domain.actions.iter().map(|a| a.name.clone()).collect();
    let special_names = crate::names::pddl_unique(
        schema_names.iter().cloned().chain(
            special
                .iter()
                .map(|a| crate::names::pddl_identifier(&g.action_names[a.ground])),
        ),
    );
    for (a, name) in special.iter().zip(&special_names[schema_names.len()..]) {
        let pre = ground_formula(&a.pre, g, monitor0);
        pre.requirements(&mut reqs);
        let mut effects: Vec<Effect> = Vec::new();
        for Eff { cond, fluent, add } in &a.effects {
            let at = ground_atom(*fluent, g, monitor0);
            let lit = if *add {
                Effect::Add(at)
            } else {
                Effect::Del(at)
            };
            if *cond == Prop::True {
                effects.push(lit);
            } else {
                let cf = ground_formula(cond, g, monitor0);
                cf.requirements(&mut reqs);
                reqs.push(Requirement::ConditionalEffects);
                effects.push(Effect::When(cf, Box::new(lit)));
            }
        }
        let cost = g.actions[a.ground].cost;
        if let (Some(_), true) = (total_cost, cost != 0.0) {
            effects.push(Effect::IncreaseCost(NumExpr::Number(cost)));
        }
        domain.actions.push(crate::ir::Action {
            name: name.clone(),
            params: Vec::new(),
            vars: Vec::new(),
            precondition: pre,
            effect: Effect::And(effects),
        });
        domain.spans.actions.push(nowhere);
        names.push((name.clone(), a.ground));
    }
    // Specialised actions and exclusions name objects: the objects become constants.
    if !special.is_empty() || reqs.contains(&Requirement::Equality) {
        for o in problem.objects.drain(..) {
            domain.constants.push(o);
            domain.spans.constants.push(nowhere);
        }
        problem.spans.objects.clear();
    }
    // The problem: the original facts and the monitors that start true; the compiled goal.
    for (m, &on) in c.init[nf..].iter().enumerate() {
        if on {
            problem.init.push(GroundAtom {
                pred: PredId((monitor0 + m) as u32),
                args: Vec::new(),
            });
        }
    }
    // The goal as written, and what the constraints add to it.
    let conjuncts = |p: &Prop| match p {
        Prop::And(xs) => xs.clone(),
        x => vec![x.clone()],
    };
    let own = conjuncts(&g.goal);
    let extra: Vec<Formula> = conjuncts(&c.goal)
        .iter()
        .filter(|x| !own.contains(x))
        .map(|x| ground_formula(x, g, monitor0))
        .collect();
    for x in &extra {
        x.requirements(&mut reqs);
    }
    if !extra.is_empty() {
        problem.goal = Formula::And(std::iter::once(problem.goal.clone()).chain(extra).collect());
    }
    // The constraints are gone, and with them what only they needed.
    for r in [&mut domain.requirements, &mut problem.requirements] {
        r.retain(|r| !matches!(r, Requirement::Constraints | Requirement::Preferences));
        if opts.no_conditional_effects {
            // Every schema with `when` was printed ground and split.
            r.retain(|r| *r != Requirement::ConditionalEffects);
        }
    }
    reqs.sort_unstable();
    reqs.dedup();
    for r in reqs {
        r.declare_in(&mut domain.requirements);
    }
    if domain.requirements.is_empty() {
        domain.requirements.push(Requirement::Strips);
    }
    let dname = format!("{}-castl", crate::names::pddl_identifier(&task.domain.name));
    domain.name = dname.clone();
    problem.domain_name = dname;
    problem.name = format!(
        "{}-castl",
        crate::names::pddl_identifier(&task.problem.name)
    );
    stats.actions = domain.actions.len();
    let mut lits = Vec::new();
    for a in &special {
        a.pre.literals(&mut lits);
    }
    stats.precondition_literals = lits.len();
    let header = format!(
        "; castl {}: the constraints of {} compiled away (lifted: {} of {} schemas kept, {} ground actions specialised, {} monitor fluent(s))\n",
        env!("CARGO_PKG_VERSION"),
        task.domain.name,
        stats.lifted,
        task.domain.actions.len(),
        special.len(),
        stats.monitors
    );
    Classical {
        domain: header + &crate::back::pddl::print_domain(&domain),
        problem: crate::back::pddl::print_problem(&domain, &problem),
        actions: names,
        stats,
    }
}
