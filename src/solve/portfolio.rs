//! The portfolio: the horizon search (SAT or Z3 over growing horizons) and the heuristic
//! search (A* with LM-cut or operator counting; greedy search with h_FF when any plan will
//! do) side by side in two threads, on one ground task.
//!
//! First the heuristic side runs alone for a fixed number of state evaluations (the head
//! start): a task it solves within them, every small one, gets the same plan on every run and
//! machine. Past it the two sides race on the clock (the first answer wins; an improving run
//! passes plans between them), or, with `Request::deterministic`, by work
//! ([`crate::stop::Race`]): each side counts its work in units meant to take about as long
//! (SAT: CaDiCaL's termination checks, scaled by the clauses, and encoded assertions; search:
//! passes over the relaxed task per estimate), and the side that answers with less work wins,
//! whatever the load. The units are a first calibration: where one side's units go by much
//! faster than the other's, the faster side waits (docs/performance.md).

use super::horizon::{
    Backend, Event, HorizonSearch, NoBackend, Options, Outcome, Schedule, outlet,
};
use crate::back;
use crate::encode::{Core, Outlet, Semantics};
use crate::ground::Grounded;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How many states A* evaluates alone before a step-optimal portfolio starts its SAT side
/// (see [`run`]): the README's example takes 41; on blocksworld 30 the head start costs
/// about 15 ms of LM-cut.
pub const HEAD_START_EVALUATIONS: usize = 256;

/// The same for a run that wants any plan, in estimates of the greedy search (h_FF): the
/// Kitchen tasks take tens; a task that needs more pays for them twice (the greedy search
/// starts anew beside the SAT side), so the budget stays small.
pub const SATISFICING_HEAD_START_EVALUATIONS: usize = 256;

/// The largest compiled task (in actions) that gets the head start. A* sets up per task (its
/// relaxation, the LP of the state equation) and an LM-cut walks every action, so on a large
/// task the head start is long and holds its SAT side back: one of 1.5 million actions spent
/// 17 s in it, and its SAT side, which alone finds the plan in 9 s, answered at 28 s. Every
/// task of the corpus's benchmarks is far below (blocksworld 45: 1,012 actions).
pub const HEAD_START_ACTIONS: usize = 32_768;

/// A `max_horizon` that bounds nothing: the deadline (or a plan) ends the search.
pub const UNBOUNDED: usize = usize::MAX / 2;

/// Who answers `castl solve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// The SAT horizon search and the heuristic search side by side, in two threads: the
    /// first answer of the kind asked for wins.
    #[default]
    Portfolio,
    /// The horizon search alone, over this backend.
    Bounded(Backend),
    /// The heuristic search alone (`crate::search`).
    Heuristic,
}

/// Which side answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The horizon search (SAT or Z3).
    Bounded,
    /// A* with LM-cut, or the greedy search and its improvements.
    Heuristic,
}

impl Side {
    /// The side's name under `engine`: the horizon search by its backend (`sat`, or `z3`
    /// when the engine is Z3's horizon search alone), or `search`.
    pub fn name(self, engine: Engine) -> &'static str {
        match (self, engine) {
            (Side::Bounded, Engine::Bounded(Backend::Z3)) => "z3",
            (Side::Bounded, _) => "sat",
            (Side::Heuristic, _) => "search",
        }
    }
}

/// What one portfolio run says as it goes, besides the horizon search's [`Event`]s.
#[derive(Debug, Clone, Copy)]
pub enum Progress {
    /// A plan of `steps` actions (satisficing runs: each one shorter than the last).
    Plan {
        steps: usize,
        by: Side,
        elapsed: Duration,
    },
}

/// What kind of plan [`run`] looks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Want {
    /// The fewest actions (or, with `Semantics::ForallStep`, the fewest parallel steps).
    #[default]
    Optimal,
    /// Any plan: the first one found ends the run.
    AnyPlan,
    /// Any plan first, then shorter ones until the deadline (or until the greedy search's
    /// schedule of weights ends).
    Improving,
}

/// The answer of [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct Answered {
    pub outcome: Outcome,
    /// Who found the plan or the proof (`None`: nobody, time ran out).
    pub by: Option<Side>,
    /// The heuristic search's counts, when it ran.
    pub search: Option<crate::search::Stats>,
    /// A satisficing run's plan is proved shortest in actions: the run ended on that proof,
    /// not on the time limit.
    pub shortest: bool,
}

/// Encoded assertions per unit of SAT work in a race by work.
pub const ASSERTIONS_PER_UNIT: u64 = 64;

/// The race's lanes: the horizon search is lane 0 (it wins ties, as it did on the clock),
/// the heuristic search lane 1.
const BOUNDED: usize = 0;
const HEURISTIC: usize = 1;

/// What a run is set to do, worked out once from the task and the request.
struct Plan<'g> {
    g: &'g Grounded,
    satisficing: bool,
    keep_improving: bool,
    /// The heuristic side runs.
    heuristic_side: bool,
    /// The task with its constraints compiled to monitors: the heuristic side plans on it,
    /// and a satisficing run shortens every plan on it (greedy action elimination).
    compiled: Option<back::classical::Compiled>,
    /// The horizon search's backend (`None`: no horizon search).
    backend: Option<Backend>,
    /// The horizon search's options, derived from the request's.
    bounded_opts: Options,
    /// The horizon search plans on the compiled task ([`Plan::flat`]).
    flat: Option<Grounded>,
    bounded_horizon: bool,
    max_horizon: usize,
    /// Who wins: the least work (`None`: the clock, the first answer).
    race: Option<Arc<crate::stop::Race>>,
}

impl<'g> Plan<'g> {
    fn new(g: &'g Grounded, req: &super::Request, stop: &crate::stop::Stop) -> Plan<'g> {
        let opts = req.options(stop);
        let satisficing = req.want != Want::Optimal;
        let optimal_parallel = opts.semantics.parallel() && !satisficing;
        let heuristic_side = !matches!(req.engine, Engine::Bounded(_)) && !optimal_parallel;
        let compiled = (heuristic_side || satisficing).then(|| back::classical::lower(g));
        let backend = match req.engine {
            Engine::Bounded(b) => Some(b),
            Engine::Portfolio => Some(Backend::Sat),
            Engine::Heuristic if !heuristic_side => Some(Backend::Sat),
            Engine::Heuristic => None,
        };
        // The bounded side of a satisficing run looks for parallel plans (∃-step unless asked
        // for ∀-step: long plans in few horizons) over interleaved horizons, unless a
        // constraint counts steps (a parallel step holds several actions).
        let counts_steps = g.constraints.iter().any(|c| c.counts_steps());
        let schedule = match (opts.schedule, satisficing) {
            (Some(s), _) => s,
            (None, true) => Schedule::Interleaved,
            (None, false) => Schedule::Linear,
        };
        // Symmetry breaking speeds refutations but slows finding plans (a model must be the
        // canonical one of its class): on childsnack's interchangeable sandwiches and trays,
        // the ∃-step horizon 4 of instance-5 takes CaDiCaL over 7,000 conflicts with it and
        // under 1,000 without. A satisficing run wants plans first, so its SAT side goes
        // without.
        let bounded_opts = Options {
            semantics: match (satisficing, counts_steps, opts.semantics) {
                (true, true, _) => Semantics::Sequential,
                (true, false, Semantics::Sequential) => Semantics::ExistsStep,
                (_, _, s) => s,
            },
            schedule: Some(schedule),
            symmetry: opts.symmetry && !satisficing,
            ..opts.clone()
        };
        let bounded_horizon = opts.max_horizon < UNBOUNDED;
        // With constraints (none counting steps) and no bound but time, the satisficing SAT
        // side plans on the compiled task, as Madagascar does on `--target pddl`'s output:
        // there the monitors are fluents, so actions that touch what a constraint reads may
        // share an ∃-step step (on the task itself they go one per step, last). Its plans are
        // mapped back. Without a horizon bound it never answers "no plan", so no core of
        // constraints is lost.
        let flat = match (&compiled, satisficing && !counts_steps && !bounded_horizon) {
            (Some(c), true) if !g.constraints.is_empty() => Some(c.as_task(g)),
            _ => None,
        };
        let both = heuristic_side && backend.is_some();
        Plan {
            g,
            satisficing,
            keep_improving: req.want == Want::Improving,
            heuristic_side,
            compiled,
            backend,
            bounded_opts,
            flat,
            bounded_horizon,
            max_horizon: opts.max_horizon,
            race: (both && !req.races()).then(crate::stop::Race::new),
        }
    }

    /// The horizon search's plan as ground actions of `g`.
    fn to_ground(&self, plan: &[usize]) -> Vec<usize> {
        match (&self.flat, &self.compiled) {
            (Some(_), Some(c)) => plan.iter().map(|&i| c.actions[i].ground).collect(),
            _ => plan.to_vec(),
        }
    }

    /// A satisficing plan, shortened on the compiled task (a detour such as picking a block
    /// up and putting it back is cut, unless a constraint needs it).
    fn shortened(&self, plan: &[usize]) -> Vec<usize> {
        match (self.satisficing, &self.compiled) {
            (true, Some(c)) => {
                // Shortening needs no deadline of its own: it is quadratic in the plan.
                let quiet = crate::search::Control::default();
                crate::search::shorten(c, plan, &quiet).unwrap_or_else(|| plan.to_vec())
            }
            _ => plan.to_vec(),
        }
    }

    fn lane(&self, side: usize) -> Option<crate::stop::Lane> {
        self.race.as_ref().map(|r| r.lane(side))
    }
}

/// What the two sides share while they run.
struct Shared<'a> {
    /// Cancelled when the run is decided on the clock (a child of the caller's stop).
    stop: crate::stop::Stop,
    /// The best plan's length so far (satisficing runs on the clock).
    best_len: AtomicUsize,
    /// The best plan so far, shortened, and who found it (satisficing runs on the clock).
    best: std::sync::Mutex<Option<(Vec<usize>, Side)>>,
    /// A satisficing run's best plan is known to be shortest.
    shortest: AtomicBool,
    /// An improving run's SAT side offers its plans to the heuristic side.
    offer: Option<Arc<crate::search::Offer>>,
    ctl: crate::search::Control,
    start: Instant,
    progress: &'a (dyn Fn(Progress) + Sync),
    on: &'a (dyn Fn(Event) + Sync),
}

impl Shared<'_> {
    /// A plan found by `by`: kept when it is the shortest so far (satisficing runs), and told.
    fn announce(&self, plan: &Plan, found: &[usize], by: Side) {
        let found = plan.shortened(found);
        let mut b = self.best.lock().unwrap_or_else(|e| e.into_inner());
        if b.as_ref().is_none_or(|(p, _)| found.len() < p.len()) {
            self.best_len.store(found.len(), Ordering::Relaxed);
            if let (Side::Bounded, Some(o)) = (by, &self.offer) {
                o.put(&found);
            }
            (self.progress)(Progress::Plan {
                steps: found.len(),
                by,
                elapsed: self.start.elapsed(),
            });
            *b = Some((found, by));
        }
    }

    /// The run is decided: on the clock, the other side stops now; in a race by work, this
    /// side's answer stands at the work it has done.
    fn decided(&self, lane: &Option<crate::stop::Lane>) {
        match lane {
            Some(l) => l.finish(),
            None => self.stop.cancel(),
        }
    }
}

/// A plan for `g` as `req` asks, within `stop`. Parallel step-optimal plans are the horizon
/// search's alone.
pub fn run(
    g: &Grounded,
    req: &super::Request,
    stop: &crate::stop::Stop,
) -> Result<Answered, NoBackend> {
    let plan = Plan::new(g, req, stop);
    let flag = stop.child();
    let offer = (plan.satisficing && plan.keep_improving)
        .then(|| Arc::new(crate::search::Offer::default()));
    let shared = Shared {
        ctl: crate::search::Control {
            deadline: stop.deadline(),
            stop: Some(flag.clone()),
            max_len: plan.bounded_horizon.then_some(plan.max_horizon),
            max_evaluated: None,
            offer: offer.clone(),
            max_bytes: None,
            lane: None,
        },
        stop: flag,
        best_len: AtomicUsize::new(usize::MAX),
        best: std::sync::Mutex::new(None),
        shortest: AtomicBool::new(false),
        offer,
        start: Instant::now(),
        progress: req.progress.unwrap_or(&|_| {}),
        on: req.events.unwrap_or(&|_| {}),
    };
    if let Some(r) = head_start(&plan, &shared) {
        return Ok(merge(&plan, &shared, None, Some(r)));
    }
    // The SAT session is made only once the head start has not answered.
    let outlet = match plan.backend {
        Some(Backend::Sat) => Some(Box::new(back::sat::SatOutlet::racing(
            stop.deadline(),
            Some(shared.stop.clone()),
            match plan.bounded_opts.schedule {
                Some(Schedule::Interleaved) => back::sat::Profile::Interleaved,
                _ => back::sat::Profile::Default,
            },
            plan.lane(BOUNDED),
        )) as Box<dyn Outlet>),
        Some(b) => Some(outlet(b, stop.deadline())?),
        None => None,
    };
    let has_bounded = outlet.is_some();
    let (bounded, heuristic) = std::thread::scope(|sc| {
        let heuristic = plan
            .compiled
            .as_ref()
            .filter(|_| plan.heuristic_side)
            .map(|c| {
                let (plan, shared) = (&plan, &shared);
                sc.spawn(move || heuristic_run(plan, shared, c, has_bounded))
            });
        let bounded = outlet.map(|o| bounded_run(&plan, &shared, o));
        let heuristic = heuristic.map(|h| match h.join() {
            Ok(r) => r,
            Err(e) => std::panic::resume_unwind(e),
        });
        (bounded, heuristic)
    });
    Ok(merge(&plan, &shared, bounded, heuristic))
}

/// The portfolio gives the heuristic side a head start, alone, of a fixed number of state
/// evaluations (A* for the fewest actions, the greedy search for any plan): a task it solves
/// within them (every small one, the README's example and the paper's suites among them)
/// gets its plan with no SAT side started, the same on every run and machine. A large task
/// goes without (`HEAD_START_ACTIONS`), and so does a run that improves until its time limit.
fn head_start(
    plan: &Plan,
    shared: &Shared,
) -> Option<(crate::search::Found, crate::search::Stats)> {
    let c = plan.compiled.as_ref()?;
    if plan.keep_improving
        || !plan.heuristic_side
        || plan.backend.is_none()
        || c.actions.len() > HEAD_START_ACTIONS
    {
        return None;
    }
    if plan.satisficing {
        // No deadline: with one, the greedy search runs in slices of time and gives A*
        // turns between them, which the clock decides. A budget in the units of a race by
        // work bounds it instead (as many as that many estimates take, whatever the search
        // does with them), and the first plan ends it (`Lane::finish`).
        let lane = crate::stop::Race::budget(
            crate::search::work(c, 0, false) * SATISFICING_HEAD_START_EVALUATIONS as u64,
        );
        let head = crate::search::Control {
            deadline: None,
            lane: Some(lane.clone()),
            ..shared.ctl.clone()
        };
        // The first plan is announced (shortened) as any other; `merge` answers with it.
        let mut first = None;
        let (_, stats) = crate::search::satisficing(c, &head, &mut |found, _| {
            if first.is_none() {
                shared.announce(plan, found, Side::Heuristic);
                first = Some(found.to_vec());
                lane.finish();
            }
        });
        return first.map(|p| (crate::search::Found::Plan(p), stats));
    }
    let head = crate::search::Control {
        max_evaluated: Some(HEAD_START_EVALUATIONS),
        ..shared.ctl.clone()
    };
    match crate::search::optimal(c, &head) {
        r @ (crate::search::Found::Plan(_), _) => Some(r),
        _ => None,
    }
}

/// The heuristic side: A* for the fewest actions, or the greedy search and its improvements.
fn heuristic_run(
    plan: &Plan,
    shared: &Shared,
    c: &back::classical::Compiled,
    has_bounded: bool,
) -> (crate::search::Found, crate::search::Stats) {
    use crate::search::Found;
    let lane = plan.lane(HEURISTIC);
    let ctl = crate::search::Control {
        lane: lane.clone(),
        ..shared.ctl.clone()
    };
    let r = if plan.satisficing {
        let mut first = None;
        let r = crate::search::satisficing(c, &ctl, &mut |found, _| {
            if let Some(l) = &lane {
                // Any plan will do: this side's answer stands at the work done, and the
                // search stops (`Lane::over`). The race decides, and the plan is announced
                // once it has won (`merge`).
                if first.is_none() {
                    first = Some(found.to_vec());
                    l.finish();
                }
                return;
            }
            shared.announce(plan, found, Side::Heuristic);
            if !plan.keep_improving {
                shared.stop.cancel();
            }
        });
        // Told to stop by `own`, the search says `Stopped`: the plan it had is the answer.
        let r = match (first, r) {
            (Some(p), (_, st)) => (Found::Plan(p), st),
            (None, r) => r,
        };
        if let (Found::Plan(p), st) = &r
            && plan.keep_improving
            && st.proved >= p.len()
        {
            shared.shortest.store(true, Ordering::Relaxed);
        }
        r
    } else {
        crate::search::optimal(c, &ctl)
    };
    // A plan ends the run. A proof that there is none (within the bound, or at all) leaves a
    // bounded SAT side to finish: it says why (whether the goal alone is reachable, and a
    // minimal core of constraints).
    let decisive = match r.0 {
        Found::Plan(_) => true,
        Found::Unsolvable => !has_bounded || !plan.bounded_horizon,
        Found::NoneWithin => !has_bounded,
        Found::Stopped => false,
    };
    if decisive && !lane.as_ref().is_some_and(|l| l.lost()) {
        shared.decided(&lane);
    }
    r
}

/// The horizon side: SAT (or Z3) over growing horizons.
fn bounded_run(plan: &Plan, shared: &Shared, o: Box<dyn Outlet>) -> Outcome {
    let lane = plan.lane(BOUNDED);
    let task = plan.flat.as_ref().unwrap_or(plan.g);
    let mut on = |e: Event| (shared.on)(e);
    let mut s = HorizonSearch::new(task, o, &plan.bounded_opts, &mut on);
    s.set_stop(shared.stop.clone());
    if let Some(l) = &lane {
        s.set_lane(l.clone());
    }
    if let Some(o) = &shared.offer {
        s.set_offer(o.clone());
    }
    let from = s.first_horizon();
    // Horizons a plan found elsewhere already matches are not worth a check (on the clock:
    // in a race by work neither side reads the other's plans).
    let limit = || {
        if plan.satisficing && lane.is_none() {
            shared.best_len.load(Ordering::Relaxed)
        } else {
            usize::MAX
        }
    };
    let out = s.run_scheduled(from, plan.keep_improving, &limit, &mut on, &mut |found| {
        if plan.satisficing && lane.is_none() {
            shared.announce(plan, &plan.to_ground(found), Side::Bounded);
        }
    });
    let out = match out {
        Outcome::Plan { horizon, actions } => Outcome::Plan {
            horizon,
            actions: plan.to_ground(&actions),
        },
        out => out,
    };
    let proved = plan.keep_improving && improve_to_proof(plan, shared, &s, &out);
    if proved && plan.satisficing {
        shared.shortest.store(true, Ordering::Relaxed);
    }
    // A plan ends an optimal run, and a satisficing one unless it improves while time
    // allows. A proof of no plan ends both, and so does a proof that the best plan is the
    // shortest.
    if (matches!(out, Outcome::NoPlan { .. })
        || proved
        || (matches!(out, Outcome::Plan { .. }) && !plan.keep_improving))
        && !lane.as_ref().is_some_and(|l| l.lost())
    {
        shared.decided(&lane);
    }
    out
}

/// An improving run: whether the best plan is proved shortest, by the SAT side's refutations
/// or, once it has no horizon left, by A* bounded by the best plan on this thread.
fn improve_to_proof<O: Outlet>(
    plan: &Plan,
    shared: &Shared,
    s: &HorizonSearch<O>,
    out: &Outcome,
) -> bool {
    // Every horizon below the best plan's length refuted (a sequential plan is a parallel
    // one too, so a refuted horizon bounds plans in actions), whether the schedule ended on
    // the SAT side's own plan or at the other side's.
    let stopped_short = matches!(out, Outcome::Plan { .. } | Outcome::Timeout { .. });
    let len = shared.best_len.load(Ordering::Relaxed);
    if stopped_short && s.refuted().is_some_and(|r| r.saturating_add(1) >= len) {
        return true;
    }
    // Every horizon below its best plan refuted or taken: a core to spare proves the best
    // plan shortest, or finds the shortest, by A* with the admissible estimate bounded by the
    // best plan (refuted ∃-step horizons bound plans in steps, not in actions). On kitchen
    // p03 that ends the run at 0.1 s instead of the time limit. (A* stopped already, by the
    // other side or the deadline, returns at once.)
    let (true, Some(c), true) = (plan.heuristic_side, &plan.compiled, stopped_short) else {
        return false;
    };
    if len == usize::MAX {
        return false;
    }
    let mut counts = crate::search::Stats::default();
    match crate::search::shortest_below(c, &shared.ctl, len, &mut counts) {
        crate::search::Found::Plan(found) => {
            shared.announce(plan, &found, Side::Heuristic);
            true
        }
        crate::search::Found::NoneWithin | crate::search::Found::Unsolvable => true,
        crate::search::Found::Stopped => false,
    }
}

/// The run's answer from what each side gave.
fn merge(
    plan: &Plan,
    shared: &Shared,
    mut bounded: Option<Outcome>,
    heuristic: Option<(crate::search::Found, crate::search::Stats)>,
) -> Answered {
    let stats = heuristic.as_ref().map(|h| h.1);
    let mut from_search = heuristic.map(|h| match h.0 {
        crate::search::Found::Plan(actions) => Outcome::Plan {
            horizon: actions.len(),
            actions,
        },
        crate::search::Found::Unsolvable => Outcome::Unsolvable,
        crate::search::Found::NoneWithin => Outcome::NoPlan {
            bound: plan.max_horizon,
            goal_reachable: None,
            core: Core::default(),
            lower_bound: None,
        },
        crate::search::Found::Stopped => Outcome::Timeout {
            reached: h.1.proved.saturating_sub(1),
        },
    });
    let answered = |outcome, by| Answered {
        outcome,
        by,
        search: stats,
        shortest: shared.shortest.load(Ordering::Relaxed),
    };
    // A race by work: the side that finished with less work.
    if let Some(w) = plan.race.as_ref().and_then(|r| r.winner()) {
        let (out, by) = match w {
            BOUNDED => (bounded.take(), Side::Bounded),
            _ => (from_search.take(), Side::Heuristic),
        };
        if let Some(out) = out {
            let out = match out {
                Outcome::Plan { actions, .. } if plan.satisficing => {
                    let found = plan.shortened(&actions);
                    shared.announce(plan, &found, by);
                    Outcome::Plan {
                        horizon: found.len(),
                        actions: found,
                    }
                }
                out => out,
            };
            return answered(out, Some(by));
        }
    }
    if plan.satisficing
        && let Some((actions, by)) = shared.best.lock().unwrap_or_else(|e| e.into_inner()).take()
    {
        return answered(
            Outcome::Plan {
                horizon: actions.len(),
                actions,
            },
            Some(by),
        );
    }
    let steps = |o: &Outcome| match o {
        Outcome::Plan { actions, .. } => Some(actions.len()),
        _ => None,
    };
    match (bounded, from_search) {
        (Some(b), None) => {
            let by = (!matches!(b, Outcome::Timeout { .. })).then_some(Side::Bounded);
            answered(b, by)
        }
        (None, Some(h)) => {
            let by = (!matches!(h, Outcome::Timeout { .. })).then_some(Side::Heuristic);
            answered(h, by)
        }
        (Some(b), Some(h)) => match (steps(&b), steps(&h)) {
            // Both have plans: the shorter (a satisficing run), the bounded one on a tie.
            (Some(x), Some(y)) if y < x => answered(h, Some(Side::Heuristic)),
            (Some(_), _) => answered(b, Some(Side::Bounded)),
            (None, Some(_)) => answered(h, Some(Side::Heuristic)),
            (None, None) => match (b, h) {
                (b @ Outcome::NoPlan { .. }, _) => answered(b, Some(Side::Bounded)),
                (_, Outcome::Unsolvable) => answered(Outcome::Unsolvable, Some(Side::Heuristic)),
                (Outcome::Timeout { reached: x }, Outcome::Timeout { reached: y }) => {
                    answered(Outcome::Timeout { reached: x.max(y) }, None)
                }
                (b, _) => answered(b, None),
            },
        },
        // Not reached: a run has at least one side.
        (None, None) => answered(Outcome::Timeout { reached: 0 }, None),
    }
}
