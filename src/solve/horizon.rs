//! The horizon search: bounded planning with growing horizons over one incremental encoder.
//!
//! [`shortest`] is the whole horizon search in one call: prime the encoder (symmetry
//! classes, the LM-cut lower bound), grow the horizon until a plan appears, the bound is
//! reached or the deadline passes, and say why when there is no plan (a minimal core of
//! constraints and lemmas, and whether the goal alone is reachable). Events (the classes, the
//! bound, each horizon's answer) go to a callback, so the caller decides what to show.
//!
//! [`HorizonSearch`] keeps the encoder between searches, for the TAMP loop: add a lemma (or retract
//! one) and search again from the horizon reached, with every learned clause kept.

use crate::back;
use crate::diag::{Diagnostic, codes};
use crate::encode::Semantics;
use crate::encode::{Answer, Core, Encoder, Outlet, Size};
use crate::ground::Grounded;
use crate::ir::ObjId;
use crate::ir::spec::Spec;
use crate::stop::{Lane, Stop};
use std::sync::Arc;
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
    /// portfolio's satisficing SAT side ignores it, see [`super::run`]).
    pub symmetry: bool,
    /// The longest plan to look for, in steps.
    pub max_horizon: usize,
    /// When to give up.
    pub deadline: Option<Instant>,
    /// How horizons are visited; `None`: linearly for the fewest steps, interleaved when
    /// any plan will do (a portfolio run with a satisficing [`super::Want`]).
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
/// the plans were, had each had a few turns.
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
            max_horizon: super::DEFAULT_MAX_HORIZON,
            deadline: None,
            schedule: None,
        }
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
pub struct HorizonSearch<'g, O: Outlet> {
    pub encoder: Encoder<'g, O>,
    pub classes: Vec<Vec<ObjId>>,
    /// LM-cut's bound (0 for parallel plans, whose steps it does not bound; `None`: the
    /// goal is unreachable even ignoring deletes).
    pub lower_bound: Option<usize>,
    opts: Options,
    start: Instant,
    /// Cancelled by the portfolio's other side (or the caller): stop between horizons.
    stop: Option<Stop>,
    /// The search's lane in a race by work: encoded assertions count as work
    /// ([`super::portfolio::ASSERTIONS_PER_UNIT`]), and it stops once it finished or lost.
    lane: Option<Lane>,
    /// No horizon up to this one has a plan (see [`HorizonSearch::refuted`]).
    refuted: Option<usize>,
    /// Told the lowest horizon the interleaved schedule checks ([`HorizonSearch::set_offer`]).
    offer: Option<Arc<crate::search::Offer>>,
}

impl<O: Outlet> std::fmt::Debug for HorizonSearch<'_, O> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HorizonSearch")
            .field("encoder", &self.encoder)
            .field("lower_bound", &self.lower_bound)
            .finish_non_exhaustive()
    }
}

impl<'g, O: Outlet> HorizonSearch<'g, O> {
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
        HorizonSearch {
            encoder: e,
            classes,
            lower_bound,
            opts: opts.clone(),
            start,
            stop: None,
            lane: None,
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

    /// Stops the search (between steps and horizons) once `stop` is cancelled; the outlet
    /// should watch the same stop (`SatOutlet::with_stop`) to stop inside a check.
    pub fn set_stop(&mut self, stop: Stop) {
        self.stop = Some(stop);
    }

    /// Counts the encoding's work in `lane` and stops once the lane is over; the outlet
    /// counts its checks in the same lane (`SatOutlet::racing`).
    pub fn set_lane(&mut self, lane: Lane) {
        self.lane = Some(lane);
    }

    /// Adds a step to the encoding, counting its assertions as work.
    fn add_step(&mut self) {
        let before = self.encoder.size.assertions;
        self.encoder.add_step();
        if let Some(l) = &self.lane {
            let added = self.encoder.size.assertions.saturating_sub(before) as u64;
            l.spend(added / super::portfolio::ASSERTIONS_PER_UNIT + 1);
        }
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
            || self.stop.as_ref().is_some_and(Stop::cancelled)
            || self.lane.as_ref().is_some_and(Lane::over)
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
            if !self.encode_to(h) {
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

impl<O: Outlet> HorizonSearch<'_, O> {
    /// Encodes up to horizon h step by step, so that a deadline also stops a long
    /// encoding; `false` when time ran out first.
    fn encode_to(&mut self, h: usize) -> bool {
        while self.encoder.steps() < h {
            if self.expired() {
                return false;
            }
            self.add_step();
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
/// ([`HorizonSearch::run_scheduled`]).
struct Checked(Arc<crate::search::Offer>);

impl Drop for Checked {
    fn drop(&mut self) {
        self.0.set_checking(None);
    }
}

/// Finds the shortest plan (in steps, or in parallel steps) of a ground task: primes the
/// encoder and grows the horizon from the lower bound.
pub fn shortest<O: Outlet>(
    g: &Grounded,
    outlet: O,
    opts: &Options,
    on: &mut dyn FnMut(Event),
) -> Outcome {
    let mut s = HorizonSearch::new(g, outlet, opts, on);
    let from = s.first_horizon();
    s.run(from, on)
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
