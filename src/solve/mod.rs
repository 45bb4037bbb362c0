//! The search: bounded planning with growing horizons over one incremental encoder.
//!
//! [`solve`] is the whole of `castl solve`'s search in one call: prime the encoder (symmetry
//! classes, the LM-cut lower bound), grow the horizon until a plan appears, the bound is
//! reached or the deadline passes, and say why when there is no plan (a minimal core of
//! constraints and lemmas, and whether the goal alone is reachable). Events (the classes, the
//! bound, each horizon's answer) go to a callback, so the caller decides what to show.
//!
//! [`Search`] keeps the encoder between searches, for the TAMP loop: add a lemma (or retract
//! one) and search again from the horizon reached, with every learned clause kept.

use crate::back;
use crate::diag::{Diagnostic, codes};
pub use crate::encode::Semantics;
use crate::encode::{Answer, Core, Encoder, Outlet, Size};
use crate::ground::Grounded;
use crate::ir::ObjId;
use crate::ir::spec::Spec;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The solver behind the encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// The embedded SAT solver (CaDiCaL), incremental under assumptions.
    #[default]
    Sat,
    /// Z3, in process and incremental (cargo feature `z3`).
    Z3,
}

/// This build has no Z3 backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("this castl was built without the Z3 backend")]
pub struct NoBackend;

/// A live outlet for a backend, with the deadline (or time limit) it honours.
pub fn outlet(backend: Backend, deadline: Option<Instant>) -> Result<Box<dyn Outlet>, NoBackend> {
    match backend {
        Backend::Sat => Ok(Box::new(back::sat::SatOutlet::new(deadline))),
        Backend::Z3 => {
            #[cfg(feature = "z3")]
            {
                let ms = deadline.map(|d| {
                    let left = d.saturating_duration_since(Instant::now());
                    u32::try_from(left.as_millis()).unwrap_or(u32::MAX)
                });
                Ok(Box::new(back::z3::Z3Outlet::new(ms)))
            }
            #[cfg(not(feature = "z3"))]
            {
                let _ = deadline;
                Err(NoBackend)
            }
        }
    }
}

/// How to search.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Sequential (step-optimal) or ∀-step parallel plans.
    pub semantics: Semantics,
    /// Break the symmetry of interchangeable objects (changes no horizon's answer; the
    /// portfolio's satisficing SAT side ignores it, see [`run`]).
    pub symmetry: bool,
    /// The longest plan to look for, in steps.
    pub max_horizon: usize,
    /// When to give up.
    pub deadline: Option<Instant>,
    /// How horizons are visited; `None`: linearly for the fewest steps, interleaved when
    /// any plan will do ([`run`] with a satisficing [`Want`]).
    pub schedule: Option<Schedule>,
}

/// How the horizon search visits horizons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Schedule {
    /// One after the other from the lower bound: the first plan has the fewest steps.
    #[default]
    Linear,
    /// Rintanen's algorithm B ("Evaluation strategies for planning as satisfiability",
    /// 2004): [`INTERLEAVED_HORIZONS`] horizons [`HORIZON_SPACING`] apart at once, the k-th
    /// of them given [`SHARE`]^k of the first one's share of solver conflicts. A refuted
    /// horizon (and every one below it) makes room for the next. The first plan need not
    /// have the fewest steps, but long plans come much sooner. Outlets without conflict
    /// budgets (Z3, text) search linearly.
    Interleaved,
}

/// Algorithm B's parameters, Madagascar's defaults: 20 horizons at once, 5 apart, each
/// given 0.9 of the share of the one below it.
pub const INTERLEAVED_HORIZONS: usize = 20;
pub const HORIZON_SPACING: usize = 5;
pub const SHARE: f64 = 0.9;
/// Conflicts per turn of one horizon in the interleaved schedule, for steps of up to
/// `SLICE_STEP` assertions; larger steps get as many more, up to `MAX_SLICE`
/// (`slice_for`).
pub const SLICE: u32 = 1_000;
pub const SLICE_STEP: usize = 25_000;
pub const MAX_SLICE: u32 = 8_000;

/// The conflicts of one turn for steps of `per_step` assertions: `SLICE` per `SLICE_STEP`
/// (rounded up), from `SLICE` to `MAX_SLICE`. Encoding a horizon's steps and rebuilding
/// the solver's trail at each turn cost in proportion to the steps' size, and a turn's
/// conflicts must outweigh them: with 1,000 conflicts per turn, childsnack's steps (90,000
/// assertions) took the schedule through 43 horizons' encoding while the small ones, where
/// the plans were, had each had a few turns (docs/performance.md).
pub fn slice_for(per_step: usize) -> u32 {
    let k = per_step.div_ceil(SLICE_STEP).max(1);
    u32::try_from(k)
        .map_or(MAX_SLICE, |k| SLICE.saturating_mul(k))
        .min(MAX_SLICE)
}
/// The interleaved schedule adds no horizon whose steps would take the encoding past this
/// many assertions (about 150 bytes of solver memory each): on tasks that large, the
/// horizons it could still reach are rarely satisfiable in time, and the heuristic side
/// plans within its own memory.
pub const MAX_INTERLEAVED_ASSERTIONS: usize = 4_000_000;

impl Default for Options {
    fn default() -> Self {
        Options {
            semantics: Semantics::Sequential,
            symmetry: true,
            max_horizon: 40,
            deadline: None,
            schedule: None,
        }
    }
}

impl Options {
    /// A deadline `secs` from now (`None`: no limit).
    /// A limit too large to represent (or not a number) means no limit.
    pub fn deadline_in(secs: Option<f64>) -> Option<Instant> {
        let d = Duration::try_from_secs_f64(secs?).ok()?;
        Instant::now().checked_add(d)
    }
}

/// What the search tells as it goes.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// The classes of interchangeable objects used in order (empty: none).
    Classes(&'a [Vec<ObjId>]),
    /// The LM-cut lower bound on plan length (sequential plans only): `Some(n)`, or `None`
    /// when the goal is unreachable even ignoring deletes.
    Bound(Option<usize>),
    /// A horizon was checked.
    Horizon {
        horizon: usize,
        answer: Answer,
        size: Size,
        elapsed: Duration,
    },
}

/// The outcome of a search.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A plan of `horizon` steps: ground actions in order (for parallel plans, the steps
    /// flattened in a valid order).
    Plan { horizon: usize, actions: Vec<usize> },
    /// No plan up to the bound: whether the goal alone (no constraint, no lemma) is
    /// reachable within it, and a minimal set of constraints and lemmas that rules every
    /// plan out (empty when the goal alone is unreachable). `lower_bound` is LM-cut's.
    NoPlan {
        bound: usize,
        goal_reachable: Option<bool>,
        core: Core,
        lower_bound: Option<usize>,
    },
    /// Time ran out: no plan of `reached` steps or fewer exists.
    Timeout { reached: usize },
    /// No plan of any length: the heuristic search saw every reachable state (pruning
    /// only states from which even the delete relaxation cannot reach the goal).
    Unsolvable,
}

/// The constraints that `opts` cannot handle, as diagnostics: with parallel steps, the ones
/// that count steps.
pub fn unsupported(spec: &Spec, g: &Grounded, opts: &Options) -> Vec<Diagnostic> {
    if !opts.semantics.parallel() {
        return Vec::new();
    }
    let msg = "unsupported with --parallel: a constraint that counts steps (`within`, `always-within`, `hold-during`, `hold-after`)";
    g.constraints
        .iter()
        .filter(|c| c.counts_steps())
        .map(|c| {
            let d = match spec.constraints[c.index].loc.0 {
                Some(sp) => Diagnostic::error(codes::UNSUPPORTED, sp, msg)
                    .with_label("counts steps, and a parallel step holds several actions"),
                None => Diagnostic::error_nowhere(codes::UNSUPPORTED, msg),
            };
            d.with_help("solve without --parallel for step-counting constraints")
        })
        .collect()
}

/// A search that keeps its encoder: lemmas added between runs hold in every later one.
pub struct Search<'g, O: Outlet> {
    pub encoder: Encoder<'g, O>,
    pub classes: Vec<Vec<ObjId>>,
    /// LM-cut's bound (0 for parallel plans, whose steps it does not bound; `None`: the
    /// goal is unreachable even ignoring deletes).
    pub lower_bound: Option<usize>,
    opts: Options,
    start: Instant,
    /// Set by the portfolio's other side: stop between horizons.
    stop: Option<Arc<AtomicBool>>,
    /// No horizon up to this one has a plan (see [`Search::refuted`]).
    refuted: Option<usize>,
    /// Told the lowest horizon the interleaved schedule checks ([`Search::set_offer`]).
    offer: Option<Arc<crate::search::Offer>>,
}

impl<O: Outlet> std::fmt::Debug for Search<'_, O> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Search")
            .field("encoder", &self.encoder)
            .field("lower_bound", &self.lower_bound)
            .finish_non_exhaustive()
    }
}

impl<'g, O: Outlet> Search<'g, O> {
    /// An encoder for `g` over `outlet`, primed: symmetry classes (when asked) and, for
    /// sequential plans, the LM-cut bound (a partial bound at the deadline).
    pub fn new(g: &'g Grounded, outlet: O, opts: &Options, on: &mut dyn FnMut(Event)) -> Self {
        let start = Instant::now();
        let mut e = Encoder::new_until(g, outlet, opts.deadline);
        e.set_semantics(opts.semantics);
        let classes = if opts.symmetry {
            crate::ground::symmetry::classes(g)
        } else {
            Vec::new()
        };
        e.set_symmetry(&classes);
        on(Event::Classes(&classes));
        let lower_bound = match opts.semantics {
            Semantics::Sequential => {
                let lb = crate::ground::bound::lower_bound_until(g, opts.deadline);
                on(Event::Bound(lb));
                lb
            }
            Semantics::ForallStep | Semantics::ExistsStep => Some(0),
        };
        Search {
            encoder: e,
            classes,
            lower_bound,
            opts: opts.clone(),
            start,
            stop: None,
            refuted: None,
            offer: None,
        }
    }

    /// The largest horizon known to have no plan, with every horizon below it: checked and
    /// refuted, or below the horizon a search started from (a lower bound). `None`: nothing
    /// is known. A sequential plan is a parallel one too, so no plan at all has this many
    /// actions or fewer.
    pub fn refuted(&self) -> Option<usize> {
        self.refuted
    }

    fn note_refuted(&mut self, h: usize) {
        self.refuted = Some(self.refuted.map_or(h, |r| r.max(h)));
    }

    /// Notes that the horizons below `from` have no plan (the caller's lower bound).
    fn note_start(&mut self, from: usize) {
        if let Some(below) = from.checked_sub(1) {
            self.note_refuted(below);
        }
    }

    /// Stops the search (between steps and horizons) once `stop` is set; the outlet should
    /// watch the same flag (`SatOutlet::with_stop`) to stop inside a check.
    pub fn set_stop(&mut self, stop: Arc<AtomicBool>) {
        self.stop = Some(stop);
    }

    /// Tells `offer` the lowest horizon the interleaved schedule checks
    /// ([`crate::search::Offer::set_checking`]): when that is one below the limit, it
    /// decides whether a plan of fewer actions than the limit exists.
    pub fn set_offer(&mut self, offer: Arc<crate::search::Offer>) {
        self.offer = Some(offer);
    }

    /// The first horizon worth checking: the lower bound (past the maximum when there is
    /// none).
    pub fn first_horizon(&self) -> usize {
        self.lower_bound
            .unwrap_or(usize::MAX)
            .min(self.opts.max_horizon.saturating_add(1))
    }

    fn expired(&self) -> bool {
        self.opts.deadline.is_some_and(|d| Instant::now() >= d)
            || self
                .stop
                .as_ref()
                .is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// Grows the horizon from `from` (a lower bound on every plan's length under the
    /// current lemmas: no shorter horizon is checked) until a plan appears, the bound is
    /// reached or time runs out.
    pub fn run(&mut self, from: usize, on: &mut dyn FnMut(Event)) -> Outcome {
        let max = self.opts.max_horizon;
        if from > max {
            // The bound holds for the goal alone: no need to encode anything to say so.
            return Outcome::NoPlan {
                bound: max,
                goal_reachable: Some(false),
                core: Core::default(),
                lower_bound: self.lower_bound,
            };
        }
        self.note_start(from);
        for h in from..=max {
            // Steps are added one by one so that a deadline also stops a long first
            // encoding (the search may start at a large bound).
            while self.encoder.steps() < h {
                if self.expired() {
                    return Outcome::Timeout {
                        reached: h.saturating_sub(1),
                    };
                }
                self.encoder.add_step();
                if self.encoder.expired() {
                    return Outcome::Timeout {
                        reached: h.saturating_sub(1),
                    };
                }
            }
            if self.expired() || self.encoder.expired() {
                return Outcome::Timeout {
                    reached: h.saturating_sub(1),
                };
            }
            let answer = self.encoder.check(h);
            self.tell(h, answer, on);
            match answer {
                Answer::Sat => {
                    return Outcome::Plan {
                        horizon: h,
                        actions: self.encoder.plan(h),
                    };
                }
                Answer::Unsat => self.note_refuted(h),
                Answer::Unknown => {
                    return Outcome::Timeout {
                        reached: h.saturating_sub(1),
                    };
                }
            }
        }
        self.no_plan()
    }

    /// Tells `on` how horizon h was answered.
    fn tell(&self, h: usize, answer: Answer, on: &mut dyn FnMut(Event)) {
        on(Event::Horizon {
            horizon: h,
            answer,
            size: self.encoder.size,
            elapsed: self.start.elapsed(),
        });
    }

    /// No plan up to the bound: why (a minimal core at the bound, and whether the goal
    /// alone is reachable there).
    fn no_plan(&mut self) -> Outcome {
        let max = self.opts.max_horizon;
        let goal = match self.encoder.check_goal_only(max) {
            Answer::Sat => Some(true),
            Answer::Unsat => Some(false),
            Answer::Unknown => None,
        };
        let core = match goal {
            Some(false) => Core::default(),
            _ => self.encoder.minimal_core(max).unwrap_or_default(),
        };
        Outcome::NoPlan {
            bound: max,
            goal_reachable: goal,
            core,
            lower_bound: self.lower_bound,
        }
    }
}

impl<O: Outlet> Search<'_, O> {
    /// Encodes up to horizon h step by step, so that a deadline also stops a long
    /// encoding; `false` when time ran out first.
    fn encode_to(&mut self, h: usize) -> bool {
        while self.encoder.steps() < h {
            if self.expired() {
                return false;
            }
            self.encoder.add_step();
            if self.encoder.expired() {
                return false;
            }
        }
        !(self.expired() || self.encoder.expired())
    }

    /// The horizon search in the order `opts.schedule` says, from `from`. With `improving`
    /// (interleaved only), a plan does not end the search: `on_plan` hears of it, horizons
    /// from its own on are dropped and the smaller ones go on, until none is left, the
    /// bound is refuted or time runs out; the outcome is then the plan with the fewest
    /// actions. `limit` gives, at any moment, a length no plan worth finding reaches (the
    /// portfolio's best so far): horizons from it on are dropped (a parallel step holds at
    /// least one action in every step up to the last taken).
    pub fn run_scheduled(
        &mut self,
        from: usize,
        improving: bool,
        limit: &dyn Fn() -> usize,
        on: &mut dyn FnMut(Event),
        on_plan: &mut dyn FnMut(&[usize]),
    ) -> Outcome {
        // The offer hears that nothing is checked once this returns, whichever way.
        let _checked = self.offer.clone().map(Checked);
        if self.opts.schedule != Some(Schedule::Interleaved) || !self.encoder.budgets() {
            let out = self.run(from, on);
            if let Outcome::Plan { ref actions, .. } = out {
                on_plan(actions);
            }
            return out;
        }
        let max = self.opts.max_horizon;
        if from > max {
            return self.run(from, on);
        }
        self.note_start(from);
        // The largest horizon the schedule may add (the bound, or less past the size cap).
        let mut max_h = max;
        // Horizons up to `self.refuted` have no plan (from `from - 1` on: `note_start`);
        // candidates are below `cap`.
        let mut cap = usize::MAX;
        let mut next = from;
        let mut spacing = HORIZON_SPACING;
        let mut active: Vec<(usize, u64)> = Vec::new();
        let mut best: Option<(usize, Vec<usize>)> = None;
        let reached = |r: Option<usize>| r.unwrap_or(from.saturating_sub(1));
        // The search stops short (time, or nothing left below the limit): the best plan so
        // far, or how far the refutations got.
        let stopped = |best: Option<(usize, Vec<usize>)>, refuted: Option<usize>| match best {
            Some((h, actions)) => Outcome::Plan {
                horizon: h,
                actions,
            },
            None => Outcome::Timeout {
                reached: reached(refuted),
            },
        };
        loop {
            let bound = cap.min(limit());
            active.retain(|&(h, _)| h < bound);
            let low = self.refuted.map_or(from, |r| r + 1);
            if active.is_empty() && best.is_some() && next >= bound && low < bound {
                // Improving: spread a new round over the horizons between the refuted
                // one and the best plan's, the highest just below the plan.
                let gap = bound - low;
                spacing = gap.div_ceil(INTERLEAVED_HORIZONS).max(1);
                next = low + (gap - 1) % spacing;
            }
            // The grid of horizons, then the largest one worth adding (the bound, or just
            // below the best plan's length), so that it is checked: a proof needs it.
            let last = max_h.min(bound.saturating_sub(1));
            let refuted = self.refuted;
            let covered =
                |active: &Vec<(usize, u64)>| active.last().map_or(refuted, |&(x, _)| Some(x));
            while active.len() < INTERLEAVED_HORIZONS && next <= last && bound > 0 {
                if covered(&active).is_none_or(|t| t < next) {
                    active.push((next, 0));
                }
                next = next.saturating_add(spacing);
            }
            if active.len() < INTERLEAVED_HORIZONS
                && next > last
                && bound > 0
                && last >= from
                && covered(&active).is_none_or(|t| t < last)
            {
                active.push((last, 0));
            }
            if active.is_empty() {
                if best.is_none() && refuted.is_some_and(|r| r >= max) {
                    return self.no_plan();
                }
                // The best plan, or: every horizon left reaches the limit (another side has
                // a plan as short).
                return stopped(best, refuted);
            }
            // The horizon furthest behind its share: rank k is owed SHARE^k of rank 0's.
            let mut k = 0;
            let mut owed = f64::INFINITY;
            let mut weight = 1.0;
            for (i, &(_, used)) in active.iter().enumerate() {
                let r = used as f64 / weight;
                if r < owed {
                    owed = r;
                    k = i;
                }
                weight *= SHARE;
            }
            let h = active[k].0;
            // The heuristic side leaves shorter plans to this side while the lowest horizon
            // checked is one below its best plan (`search::Offer::set_checking`).
            if let Some(o) = &self.offer {
                o.set_checking(active.iter().map(|a| a.0).min());
            }
            let steps = self.encoder.steps();
            if h > steps && steps > 0 {
                let per_step = self.encoder.size.assertions / steps;
                let need = self.encoder.size.assertions + (h - steps) * per_step;
                if need > MAX_INTERLEAVED_ASSERTIONS {
                    // Too large: this horizon and every later one are left out.
                    let room =
                        MAX_INTERLEAVED_ASSERTIONS.saturating_sub(self.encoder.size.assertions);
                    max_h = max_h.min(steps + room / per_step.max(1)).min(h - 1);
                    active.retain(|&(x, _)| x <= max_h);
                    continue;
                }
            }
            if !self.encode_to(h) {
                return stopped(best, self.refuted);
            }
            let steps = self.encoder.steps();
            let slice = slice_for(self.encoder.size.assertions / steps.max(1));
            let answer = self.encoder.check_within(h, slice);
            active[k].1 += u64::from(slice);
            if answer != Answer::Unknown {
                self.tell(h, answer, on);
            }
            match answer {
                Answer::Sat => {
                    let actions = self.encoder.plan(h);
                    if !improving {
                        on_plan(&actions);
                        return Outcome::Plan {
                            horizon: h,
                            actions,
                        };
                    }
                    if best.as_ref().is_none_or(|(_, b)| actions.len() < b.len()) {
                        on_plan(&actions);
                        best = Some((h, actions));
                    }
                    cap = h;
                    active.retain(|&(x, _)| x < h);
                }
                Answer::Unsat => {
                    self.note_refuted(h);
                    active.retain(|&(x, _)| x > h);
                    next = next.max(h + 1);
                }
                Answer::Unknown => {
                    if self.expired() {
                        return stopped(best, self.refuted);
                    }
                }
            }
        }
    }
}

/// Tells its offer, when dropped, that the interleaved schedule checks nothing
/// ([`Search::run_scheduled`]).
struct Checked(Arc<crate::search::Offer>);

impl Drop for Checked {
    fn drop(&mut self) {
        self.0.set_checking(None);
    }
}

/// Finds the shortest plan (in steps, or in parallel steps) of a ground task: primes the
/// encoder and grows the horizon from the lower bound.
pub fn solve<O: Outlet>(
    g: &Grounded,
    outlet: O,
    opts: &Options,
    on: &mut dyn FnMut(Event),
) -> Outcome {
    let mut s = Search::new(g, outlet, opts, on);
    let from = s.first_horizon();
    s.run(from, on)
}

/// How many states A* evaluates alone before a step-optimal portfolio starts its SAT side
/// (see [`run`]): the README's example takes 41; on blocksworld 30 the head start costs
/// about 15 ms of LM-cut.
pub const HEAD_START_EVALUATIONS: usize = 256;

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

/// A plan for `g`, by `engine`, of the kind `want` asks for. Parallel step-optimal plans
/// are the horizon search's alone.
pub fn run(
    g: &Grounded,
    engine: Engine,
    opts: &Options,
    want: Want,
    on: &(dyn Fn(Event) + Sync),
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Answered, NoBackend> {
    let start = Instant::now();
    let satisficing = want != Want::Optimal;
    let optimal_parallel = opts.semantics.parallel() && !satisficing;
    // The compiled task: the heuristic side plans on it, and a satisficing run shortens
    // every plan on it (greedy action elimination), whoever found it.
    let heuristic_side = !matches!(engine, Engine::Bounded(_)) && !optimal_parallel;
    let compiled = (heuristic_side || satisficing).then(|| back::classical::lower(g));
    let backend = match engine {
        Engine::Bounded(b) => Some(b),
        Engine::Portfolio => Some(Backend::Sat),
        Engine::Heuristic if !heuristic_side => Some(Backend::Sat),
        Engine::Heuristic => None,
    };
    // The bounded side of a satisficing run looks for parallel plans (∃-step unless asked
    // for ∀-step: long plans in few horizons) over interleaved horizons, unless a
    // constraint counts steps (a parallel step holds several actions).
    let counts_steps = g.constraints.iter().any(|c| c.counts_steps());
    let bounded_opts = Options {
        semantics: match (satisficing, counts_steps, opts.semantics) {
            (true, true, _) => Semantics::Sequential,
            (true, false, Semantics::Sequential) => Semantics::ExistsStep,
            (_, _, s) => s,
        },
        schedule: Some(match (opts.schedule, satisficing) {
            (Some(s), _) => s,
            (None, true) => Schedule::Interleaved,
            (None, false) => Schedule::Linear,
        }),
        ..opts.clone()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let best_len = Arc::new(AtomicUsize::new(usize::MAX));
    // A satisficing run's best plan is known to be shortest (the run ended on a proof).
    let shortest = AtomicBool::new(false);
    let keep_improving = want == Want::Improving;
    // An improving run's SAT side offers its plans to the heuristic side, which takes up one
    // shorter than its own (`search::Offer`).
    let offer = (satisficing && keep_improving).then(|| Arc::new(crate::search::Offer::default()));
    let ctl = crate::search::Control {
        deadline: opts.deadline,
        stop: Some(stop.clone()),
        max_len: (opts.max_horizon < UNBOUNDED).then_some(opts.max_horizon),
        max_evaluated: None,
        offer: offer.clone(),
        max_bytes: None,
    };
    let outlet = match backend {
        Some(Backend::Sat) => Some(Box::new(back::sat::SatOutlet::with_profile(
            opts.deadline,
            Some(stop.clone()),
            match bounded_opts.schedule {
                Some(Schedule::Interleaved) => back::sat::Profile::Interleaved,
                _ => back::sat::Profile::Default,
            },
        )) as Box<dyn Outlet>),
        Some(b) => Some(outlet(b, opts.deadline)?),
        None => None,
    };
    let has_bounded = outlet.is_some();
    let bounded_horizon = opts.max_horizon < UNBOUNDED;
    // With constraints (none counting steps) and no bound but time, the satisficing SAT side
    // plans on the compiled task, as Madagascar does on `--target pddl`'s output: there the
    // monitors are fluents, so actions that touch what a constraint reads may share an ∃-step
    // step (on the task itself they go one per step, last). Its plans are mapped back.
    // Without a horizon bound it never answers "no plan", so no core of constraints is lost.
    let flat = match (&compiled, satisficing && !counts_steps && !bounded_horizon) {
        (Some(c), true) if !g.constraints.is_empty() => Some(c.as_task(g)),
        _ => None,
    };
    let bounded_task = flat.as_ref().unwrap_or(g);
    // Symmetry breaking speeds refutations but slows finding plans (a model must be the
    // canonical one of its class): on childsnack's interchangeable sandwiches and trays, the
    // ∃-step horizon 4 of instance-5 takes CaDiCaL over 7,000 conflicts with it and under
    // 1,000 without. A satisficing run wants plans first, so its SAT side goes without.
    let bounded_opts = Options {
        symmetry: bounded_opts.symmetry && !satisficing,
        ..bounded_opts
    };
    let to_ground = |plan: &[usize]| -> Vec<usize> {
        match (&flat, &compiled) {
            (Some(_), Some(c)) => plan.iter().map(|&i| c.actions[i].ground).collect(),
            _ => plan.to_vec(),
        }
    };
    // The best plan so far (satisficing runs), shortened, and who found it.
    let best = std::sync::Mutex::new(None::<(Vec<usize>, Side)>);
    let announce = |plan: &[usize], by: Side| {
        let plan = match (satisficing, &compiled) {
            (true, Some(c)) => {
                // Shortening needs no deadline of its own: it is quadratic in the plan.
                let quiet = crate::search::Control::default();
                crate::search::shorten(c, plan, &quiet).unwrap_or_else(|| plan.to_vec())
            }
            _ => plan.to_vec(),
        };
        let mut b = best.lock().unwrap_or_else(|e| e.into_inner());
        if b.as_ref().is_none_or(|(p, _)| plan.len() < p.len()) {
            best_len.store(plan.len(), Ordering::Relaxed);
            if let (Side::Bounded, Some(o)) = (by, &offer) {
                o.put(&plan);
            }
            progress(Progress::Plan {
                steps: plan.len(),
                by,
                elapsed: start.elapsed(),
            });
            *b = Some((plan, by));
        }
    };
    // A step-optimal portfolio gives A* a head start, alone, of a fixed number of state
    // evaluations: a task it solves within them (every small one, the README's example
    // among them) gets the same plan on every run and machine, with no race between the
    // sides. The SAT side then starts with A* anew beside it. A large task goes without
    // (`HEAD_START_ACTIONS`).
    let head_start = match (&compiled, satisficing) {
        (Some(c), false)
            if heuristic_side && has_bounded && c.actions.len() <= HEAD_START_ACTIONS =>
        {
            let head = crate::search::Control {
                max_evaluated: Some(HEAD_START_EVALUATIONS),
                ..ctl.clone()
            };
            match crate::search::optimal(c, &head) {
                r @ (crate::search::Found::Plan(_), _) => Some(r),
                _ => None,
            }
        }
        _ => None,
    };
    let (bounded, heuristic) = std::thread::scope(|sc| {
        if let Some(r) = head_start {
            return (None, Some(r));
        }
        let heuristic = compiled.as_ref().filter(|_| heuristic_side).map(|c| {
            let ctl = &ctl;
            let stop = &stop;
            let announce = &announce;
            let shortest = &shortest;
            sc.spawn(move || {
                let r = if satisficing {
                    let r = crate::search::satisficing(c, ctl, &mut |plan, _| {
                        announce(plan, Side::Heuristic);
                        if !keep_improving {
                            stop.store(true, Ordering::Relaxed);
                        }
                    });
                    if let (crate::search::Found::Plan(p), st) = &r
                        && keep_improving
                        && st.proved >= p.len()
                    {
                        shortest.store(true, Ordering::Relaxed);
                    }
                    r
                } else {
                    crate::search::optimal(c, ctl)
                };
                // A plan ends the run. A proof that there is none (within the bound, or
                // at all) leaves a bounded SAT side to finish: it says why (whether the
                // goal alone is reachable, and a minimal core of constraints).
                let decisive = match r.0 {
                    crate::search::Found::Plan(_) => true,
                    crate::search::Found::Unsolvable => !has_bounded || !bounded_horizon,
                    crate::search::Found::NoneWithin => !has_bounded,
                    crate::search::Found::Stopped => false,
                };
                if decisive {
                    stop.store(true, Ordering::Relaxed);
                }
                r
            })
        });
        let bounded = outlet.map(|o| {
            let mut on = |e: Event| on(e);
            let mut s = Search::new(bounded_task, o, &bounded_opts, &mut on);
            s.set_stop(stop.clone());
            if let Some(o) = &offer {
                s.set_offer(o.clone());
            }
            let from = s.first_horizon();
            // Horizons a plan found elsewhere already matches are not worth a check.
            let limit = || {
                if satisficing {
                    best_len.load(Ordering::Relaxed)
                } else {
                    usize::MAX
                }
            };
            let out = s.run_scheduled(from, keep_improving, &limit, &mut on, &mut |plan| {
                if satisficing {
                    announce(&to_ground(plan), Side::Bounded);
                }
            });
            let out = match out {
                Outcome::Plan { horizon, actions } => Outcome::Plan {
                    horizon,
                    actions: to_ground(&actions),
                },
                out => out,
            };
            // A plan ends an optimal run, and a satisficing one unless it improves while
            // time allows. A proof of no plan ends both, and so does a proof that the best
            // plan is the shortest: every horizon below its length refuted (a sequential
            // plan is a parallel one too, so a refuted horizon bounds plans in actions),
            // whether the schedule ended on the SAT side's own plan or at the other side's.
            let mut proved = matches!(out, Outcome::Plan { .. } | Outcome::Timeout { .. })
                && s.refuted()
                    .is_some_and(|r| r.saturating_add(1) >= best_len.load(Ordering::Relaxed));
            // An improving run whose SAT side has no horizon left (every one below its best
            // plan refuted or taken) has a core to spare: there it proves the best plan
            // shortest, or finds the shortest, by A* with the admissible estimate bounded by
            // the best plan (refuted ∃-step horizons bound plans in steps, not in actions).
            // On kitchen p03 that ends the run at 0.1 s instead of the time limit. (A* stopped
            // already, by the other side or the deadline, returns at once.)
            let len = best_len.load(Ordering::Relaxed);
            if let (true, Some(c), Outcome::Plan { .. } | Outcome::Timeout { .. }) =
                (keep_improving && heuristic_side, &compiled, &out)
                && !proved
                && len < usize::MAX
            {
                let mut counts = crate::search::Stats::default();
                match crate::search::shortest_below(c, &ctl, len, &mut counts) {
                    crate::search::Found::Plan(plan) => {
                        announce(&plan, Side::Heuristic);
                        proved = true;
                    }
                    crate::search::Found::NoneWithin | crate::search::Found::Unsolvable => {
                        proved = true;
                    }
                    crate::search::Found::Stopped => {}
                }
            }
            if proved && satisficing {
                shortest.store(true, Ordering::Relaxed);
            }
            if matches!(out, Outcome::NoPlan { .. })
                || proved
                || (matches!(out, Outcome::Plan { .. }) && !keep_improving)
            {
                stop.store(true, Ordering::Relaxed);
            }
            // Freed at exit (see `castl solve`): the solver's clauses are many.
            std::mem::forget(s);
            out
        });
        let heuristic = heuristic.map(|h| match h.join() {
            Ok(r) => r,
            Err(e) => std::panic::resume_unwind(e),
        });
        (bounded, heuristic)
    });
    let stats = heuristic.as_ref().map(|h| h.1);
    let from_search = heuristic.map(|h| match h.0 {
        crate::search::Found::Plan(actions) => Outcome::Plan {
            horizon: actions.len(),
            actions,
        },
        crate::search::Found::Unsolvable => Outcome::Unsolvable,
        crate::search::Found::NoneWithin => Outcome::NoPlan {
            bound: opts.max_horizon,
            goal_reachable: None,
            core: Core::default(),
            lower_bound: None,
        },
        crate::search::Found::Stopped => Outcome::Timeout {
            reached: h.1.proved.saturating_sub(1),
        },
    });
    let steps = |o: &Outcome| match o {
        Outcome::Plan { actions, .. } => Some(actions.len()),
        _ => None,
    };
    let answered = |outcome, by| Answered {
        outcome,
        by,
        search: stats,
        shortest: shortest.load(Ordering::Relaxed),
    };
    if satisficing && let Some((actions, by)) = best.into_inner().unwrap_or_else(|e| e.into_inner())
    {
        return Ok(answered(
            Outcome::Plan {
                horizon: actions.len(),
                actions,
            },
            Some(by),
        ));
    }
    Ok(match (bounded, from_search) {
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
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A turn's conflicts follow the step size: 1,000 up to 25,000 assertions a step, one
    /// more thousand per 25,000 after, never past `MAX_SLICE`.
    #[test]
    fn turns_grow_with_the_steps() {
        assert_eq!(slice_for(0), SLICE);
        assert_eq!(slice_for(SLICE_STEP), SLICE);
        assert_eq!(slice_for(SLICE_STEP + 1), 2 * SLICE);
        // Childsnack satisficing instance-11: 92,753 assertions a step.
        assert_eq!(slice_for(92_753), 4 * SLICE);
        assert_eq!(slice_for(usize::MAX), MAX_SLICE);
        assert_eq!(slice_for(20 * SLICE_STEP), MAX_SLICE);
    }
}
