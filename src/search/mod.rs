//! Heuristic search on the ground task with its constraints compiled to monitors (the task
//! `--target pddl` prints, held as data: `back::classical::lower`).
//!
//! - [`optimal`]: A* with LM-cut, unit costs: a plan with the fewest actions, the same
//!   answer as the step-optimal SAT search, found without refuting every shorter horizon.
//! - [`satisficing`]: LAMA's first iteration without landmarks (lazy greedy best-first
//!   search with h_FF, preferred operators in a second queue, boosted on progress), then
//!   lazy weighted A* with weights 5, 3, 2, 1, each run only looking for plans shorter than
//!   the best so far; every better plan goes to a callback as it comes.
//!
//! Both honour a deadline and a stop flag (the portfolio's other thread found an answer),
//! and both prune a state only when the delete relaxation says the goal is unreachable from
//! it, so an exhausted search proves that no plan exists. Plans are ground action indices;
//! the caller validates them like any other.

pub mod relaxed;
mod shorten;
pub mod space;

pub use shorten::{Neighbourhood, neighbourhood, shorten};

use crate::back::classical::Compiled;
use crate::ground::Prop;
use crate::ground::bound::{Counted, StateEquation};
use relaxed::Relaxation;
use space::{NONE, Space, Successors};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// When to stop.
#[derive(Debug, Clone, Default)]
pub struct Control {
    pub deadline: Option<Instant>,
    /// Cancelled by someone else: stop now.
    pub stop: Option<crate::stop::Stop>,
    /// Only plans of at most this many actions (`None`: any length).
    pub max_len: Option<usize>,
    /// A* only: stop (as `Stopped`) once this many states are evaluated (`None`: no cap). A
    /// cap in evaluations, unlike a deadline, stops at the same point on every machine.
    pub max_evaluated: Option<usize>,
    /// [`satisficing`] only: plans another searcher found, taken up when shorter than the
    /// search's own best.
    pub offer: Option<Arc<Offer>>,
    /// A* only: the bytes its states and nodes may take (`None`: [`A_STAR_BYTES`]).
    pub max_bytes: Option<usize>,
    /// The search's lane in a race by work ([`crate::stop::Race`]): each state evaluated is
    /// a unit of work, and the search stops once it finished or lost.
    pub lane: Option<crate::stop::Lane>,
}

impl Control {
    fn halted(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
            || self.stop.as_ref().is_some_and(crate::stop::Stop::cancelled)
            || self.lane.as_ref().is_some_and(crate::stop::Lane::over)
    }

    /// Counts a state evaluated, as `units` of work in a race by work ([`work`]).
    fn evaluated(&self, units: u64) {
        if let Some(l) = &self.lane {
            l.spend(units);
        }
    }

    /// The same, stopping at `at` too (or at its own deadline, if sooner).
    fn stopping_at(&self, at: Instant) -> Control {
        Control {
            deadline: Some(self.deadline.map_or(at, |d| d.min(at))),
            ..self.clone()
        }
    }

    /// Whether a plan of fewer than `len` actions is on offer.
    fn offered_below(&self, len: usize) -> bool {
        self.offer.as_ref().is_some_and(|o| o.len() < len)
    }

    /// Whether another searcher is deciding whether a plan of fewer than `len` actions
    /// exists: the only horizon below `len` it checks is `len - 1` ([`Offer::set_checking`]).
    fn decided_elsewhere(&self, len: usize) -> bool {
        self.offer
            .as_ref()
            .is_some_and(|o| o.checking().is_some_and(|h| h.checked_add(1) == Some(len)))
    }
}

/// The best plan another searcher found (ground action indices), offered to the
/// satisficing search. A plan shorter than the search's best stops the round under way
/// and is taken up as if that round had found it: shortened, improved through plan
/// neighbourhoods, and the bound of the weighted A* rounds after it. In the portfolio the
/// SAT side offers its plans, so the heuristic side stops looking for a first plan it may
/// never find (IPC-2014 childsnack from instance-6 on) and works on the SAT side's.
///
/// The other searcher also says which horizons it checks ([`Offer::set_checking`]). When the
/// lowest is one below the search's best plan, it decides the question the search's
/// improvements ask; the search then spends its time on A* bounded by the plan, which asks
/// the same, instead of on plan neighbourhoods and weighted rounds ([`satisficing`]).
#[derive(Debug)]
pub struct Offer {
    len: AtomicUsize,
    plan: Mutex<Option<Vec<usize>>>,
    /// See [`Offer::set_checking`]; `usize::MAX`: nothing.
    checking: AtomicUsize,
}

impl Default for Offer {
    fn default() -> Offer {
        Offer {
            len: AtomicUsize::new(usize::MAX),
            plan: Mutex::new(None),
            checking: AtomicUsize::new(usize::MAX),
        }
    }
}

impl Offer {
    /// Offers `plan`, if it is shorter than the plan on offer.
    pub fn put(&self, plan: &[usize]) {
        let mut held = self.plan.lock().unwrap_or_else(|e| e.into_inner());
        if held.as_ref().is_none_or(|p| plan.len() < p.len()) {
            *held = Some(plan.to_vec());
            self.len.store(plan.len(), Ordering::Relaxed);
        }
    }

    /// Says that the offering searcher checks horizons from `lowest` on (`None`: none, or it
    /// stopped). The portfolio's SAT side: a horizon it refutes bounds every plan (no plan
    /// has that many actions or fewer), and one that holds has a plan of that many steps
    /// (with several actions in a step it may have more actions).
    pub fn set_checking(&self, lowest: Option<usize>) {
        self.checking
            .store(lowest.unwrap_or(usize::MAX), Ordering::Relaxed);
    }

    /// What [`Offer::set_checking`] last said.
    pub fn checking(&self) -> Option<usize> {
        Some(self.checking.load(Ordering::Relaxed)).filter(|&h| h != usize::MAX)
    }

    /// The length of the plan on offer (`usize::MAX`: none).
    fn len(&self) -> usize {
        self.len.load(Ordering::Relaxed)
    }

    /// The plan on offer, if it has fewer than `len` actions.
    fn below(&self, len: usize) -> Option<Vec<usize>> {
        let held = self.plan.lock().unwrap_or_else(|e| e.into_inner());
        held.as_ref().filter(|p| p.len() < len).cloned()
    }
}

/// What a search found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Found {
    /// A plan: ground action indices in order.
    Plan(Vec<usize>),
    /// Every reachable state was seen (or pruned as a dead end): no plan exists.
    Unsolvable,
    /// No plan of at most `Control::max_len` actions exists (states beyond it were pruned).
    NoneWithin,
    /// The deadline passed or the stop flag was set.
    Stopped,
}

/// Counts, for the bench and the progress lines.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub expanded: usize,
    pub evaluated: usize,
    pub generated: usize,
    /// Bytes of states and nodes held at the end.
    pub bytes: usize,
    /// A* only: every plan has at least this many actions (the largest f taken from the
    /// open list; each was the least f there, a bound, when it was taken). In a satisficing
    /// search: the best plan's length once it is proved shortest (by A* bounded by a plan,
    /// in the probe or the last round, or by a neighbourhood that closed); 0 otherwise.
    pub proved: usize,
    /// A* only: whether it estimated by operator counting (an LP per state) rather than
    /// LM-cut alone.
    pub counted: bool,
    /// A* only: it stopped because its states filled `Control::max_bytes`.
    pub full: bool,
}

/// The most memory A*'s states and nodes may take, 4 GiB: past it, A* stops as at its
/// deadline, and a portfolio's SAT side goes on alone. A* holds every state it generates,
/// each as large as the task's fluents; on a task of 1.5 million fluents (190 KB a state) and
/// a million successors a state it filled the machine's 24 GB in a minute, under
/// `--timeout 20`, and the kernel killed castl before the SAT side's plan came.
pub const A_STAR_BYTES: usize = 4 << 30;

/// The work of one state's estimate in a race by work, in units of about a microsecond's
/// work each: a pass over the relaxed task (h_FF, one LM-cut round) walks its actions, and
/// LM-cut takes a round per cut (about its value); the LP of operator counting costs about
/// eight LM-cuts more (docs/performance.md, "The race by work").
pub fn work(c: &Compiled, lmcut: u32, lp: bool) -> u64 {
    let pass = (c.actions.len() as u64).div_ceil(64).max(1);
    let passes = u64::from(lmcut) + 1;
    pass * passes * if lp { 9 } else { 1 }
}

/// What both searches share: the task, its successor index and its relaxation.
struct Problem<'c> {
    c: &'c Compiled,
    succ: Successors,
    relax: Relaxation,
}

impl<'c> Problem<'c> {
    fn new(c: &'c Compiled) -> Self {
        Problem {
            c,
            succ: Successors::new(c),
            relax: Relaxation::new(c),
        }
    }

    fn ground_plan(&self, space: &Space, id: u32) -> Vec<usize> {
        space
            .path(id)
            .into_iter()
            .map(|a| self.c.actions[a as usize].ground)
            .collect()
    }

    fn is_goal(&self, s: &[u64]) -> bool {
        space::is_goal(self.c, s)
    }
}

/// A* with LM-cut: a plan with the fewest actions.
pub fn optimal(c: &Compiled, ctl: &Control) -> (Found, Stats) {
    // Stopped already: the setup (the successor index and the relaxation) and the estimate
    // at the root (LM-cut and the LP) can take a tenth of a second on a large task.
    if ctl.halted() {
        return (Found::Stopped, Stats::default());
    }
    let p = Problem::new(c);
    let mut a = Optimal::new(c);
    let found = a.run(&p, ctl);
    (found, a.stats)
}

/// A* with LM-cut, or operator counting where the LP says clearly more at the start, that
/// can be stopped and resumed: [`Optimal::run`] goes on where the last call stopped, so the
/// satisficing search gives it its share of the time in turns. Each call borrows the task's
/// successor index and relaxation (a [`Problem`]), which the satisficing search shares.
struct Optimal {
    counting: StateEquation,
    /// Whether states are estimated by the LP (set at the root).
    lp: bool,
    /// Whether the LP says at least a quarter more than LM-cut at the root.
    far_above: bool,
    space: Space,
    h_of: Vec<u32>,
    /// Whether a node's estimate is all there is (LM-cut, and the LP with `lp`); a node not
    /// yet taken off the open list has its parent's, less one.
    exact: Vec<bool>,
    /// (f, h, g, node): lowest f first, then lowest h (deepest), then first in.
    open: BinaryHeap<Reverse<(u32, u32, u32, u32)>>,
    /// Whether a state was dropped for `Control::max_len`.
    pruned: bool,
    /// The answer, once there is one: the search is over (every later call gives it again).
    settled: Option<Found>,
    started: bool,
    /// Counts so far, over every call.
    stats: Stats,
}

impl Optimal {
    fn new(c: &Compiled) -> Self {
        Optimal {
            counting: counting(c),
            lp: false,
            far_above: false,
            space: Space::for_task(c),
            h_of: Vec::new(),
            exact: Vec::new(),
            open: BinaryHeap::new(),
            pruned: false,
            settled: None,
            started: false,
            stats: Stats::default(),
        }
    }

    /// The LP's estimate of `s`, given LM-cut's and its landmarks (`None`: a dead end).
    fn count(&self, s: &[u64], lm: u32, landmarks: &[Vec<u32>], ctl: &Control) -> Option<u32> {
        match self
            .counting
            .bound(|f| space::bit(s, f), landmarks, per_state_time(ctl))
        {
            Counted::Infeasible => None,
            Counted::Bound(n) => Some(lm.max(u32::try_from(n).unwrap_or(relaxed::INF - 1))),
            Counted::Unknown => Some(lm),
        }
    }

    /// Estimates the root, once (later calls do nothing): whether the LP estimates states
    /// (`lp`), and the open list's first entry. `Some` when the search is over before it
    /// starts (a dead root).
    fn start(&mut self, p: &Problem, ctl: &Control) -> Option<Found> {
        if self.started {
            return None;
        }
        self.started = true;
        let c = p.c;
        let root = space::initial(c, self.space.words);
        // Operator counting (the state equation with LM-cut's landmarks as constraints,
        // one LP per state) replaces plain LM-cut where it says clearly more at the start
        // (childsnack: 21 against 11); elsewhere its LP per state costs more than it
        // prunes.
        let Some((lm0, landmarks)) = p.relax.lmcut_landmarks(&root, &|| ctl.halted()) else {
            return Some(Found::Unsolvable);
        };
        // Cut short (LM-cut of the 500-block blocksworld's root takes tens of seconds): the
        // next call starts again.
        if ctl.halted() {
            self.started = false;
            return Some(Found::Stopped);
        }
        let Some(h0) = self.count(&root, lm0, &landmarks, ctl) else {
            return Some(Found::Unsolvable);
        };
        // First-achiever landmarks (kitchen with the trays sent back: 22 against 21) are
        // kept where they say more at the start.
        // (Where they add no landmark there, no second LP is needed to say so.)
        let holds = |f| space::bit(&root, f);
        let more = !self
            .counting
            .first_achiever_landmarks(&holds, &landmarks)
            .is_empty();
        self.counting.set_first_achievers(false);
        let plain = more.then(|| self.count(&root, lm0, &landmarks, ctl));
        self.counting
            .set_first_achievers(plain.is_some_and(|plain| plain != Some(h0)));
        self.lp = h0 >= lm0 + (lm0 / 8).max(2);
        self.far_above = 4 * u64::from(h0) >= 5 * u64::from(lm0);
        self.stats.counted = self.lp;
        self.stats.evaluated += 1;
        ctl.evaluated(work(c, lm0, self.lp));
        let id = self
            .space
            .insert(&root, self.space.unseen(&root), NONE, NONE, 0);
        self.h_of.push(h0);
        self.exact.push(true);
        self.open.push(Reverse((h0, h0, 0, id)));
        None
    }

    /// Search on, for a plan of at most `ctl.max_len` actions, until there is an answer or
    /// `ctl` halts (then [`Found::Stopped`], and the next call goes on from there). A later
    /// call's `max_len` may be smaller, never larger: what was dropped for it is gone.
    fn run(&mut self, p: &Problem, ctl: &Control) -> Found {
        if let Some(found) = &self.settled {
            return found.clone();
        }
        let found = self.search(p, ctl);
        self.stats.bytes = self.space.bytes();
        if found != Found::Stopped {
            self.settled = Some(found.clone());
        }
        found
    }

    /// Whether the states held have reached `ctl.max_bytes` (noted in the counts).
    fn full(&mut self, ctl: &Control) -> bool {
        self.stats.full = self.space.bytes() >= ctl.max_bytes.unwrap_or(A_STAR_BYTES);
        self.stats.full
    }

    fn search(&mut self, p: &Problem, ctl: &Control) -> Found {
        let c = p.c;
        if c.goal == Prop::False {
            return Found::Unsolvable;
        }
        if ctl.halted() {
            return Found::Stopped;
        }
        let max = ctl
            .max_len
            .map_or(u32::MAX, |m| u32::try_from(m).unwrap_or(u32::MAX));
        if let Some(found) = self.start(p, ctl) {
            return found;
        }
        // Lazy evaluation (Tolpin et al. 2013): a generated state's estimate is its parent's
        // minus one (pathmax: admissible, since an action brings the goal at most one action
        // closer), and it is estimated only when it comes off the open list with that: LM-cut,
        // then, if that leaves its f where it was, the LP. Most generated states never come
        // off the list (IPC-2014 satisficing childsnack instance-2: 33 expansions, 5,419
        // states generated, 52 estimated; its 5,325 LM-cuts at generation, 1,985 actions
        // each, had been nearly all of the search's 1.3 s, now 0.1 s).
        let lp = self.lp;
        let mut apps = Vec::new();
        let mut child = Vec::new();
        // The state expanded, copied out of the arena, which its children are added to.
        let mut s = Vec::new();
        while let Some(Reverse(entry)) = self.open.pop() {
            let (f, _, g, id) = entry;
            let i = id as usize;
            if self.space.nodes[i].g < g || self.h_of[i] == relaxed::INF {
                continue; // reached more cheaply since, or found a dead end
            }
            if f > max {
                // The least f is above the bound (a smaller one than a call before had).
                self.pruned = true;
                self.open.clear();
                break;
            }
            // The clock is read at every expansion: one can take a second on a large task
            // (an LM-cut of 10 ms for each of its children on blocksworld with 39 blocks), so
            // that a check every 64 of them kept a one-second limit waiting for minutes.
            if ctl.halted()
                || ctl.max_evaluated.is_some_and(|m| self.stats.evaluated >= m)
                || self.full(ctl)
            {
                self.open.push(Reverse(entry)); // for the next call
                return Found::Stopped;
            }
            self.stats.proved = self.stats.proved.max(f as usize);
            s.clear();
            s.extend_from_slice(self.space.state(id));
            if p.is_goal(&s) {
                return Found::Plan(p.ground_plan(&self.space, id));
            }
            // Estimate it now: LM-cut, then the LP if LM-cut leaves its f the least on the
            // list (when LM-cut put it back on the list, it does so when it comes off again).
            if !self.exact[i] {
                self.stats.evaluated += 1;
                let Some((lm, landmarks)) = p.relax.lmcut_landmarks(&s, &|| ctl.halted()) else {
                    ctl.evaluated(work(p.c, 0, false));
                    self.h_of[i] = relaxed::INF; // a dead end
                    continue;
                };
                ctl.evaluated(work(p.c, lm, lp && g + lm.max(self.h_of[i]) <= f));
                if ctl.halted() {
                    // Cut short: estimated again on the next call.
                    self.stats.evaluated -= 1;
                    self.open.push(Reverse(entry));
                    return Found::Stopped;
                }
                let mut h = lm.max(self.h_of[i]);
                self.exact[i] = !lp;
                if lp && g + h <= f {
                    self.exact[i] = true;
                    let Some(n) = self.count(&s, lm, &landmarks, ctl) else {
                        self.h_of[i] = relaxed::INF;
                        continue;
                    };
                    h = h.max(n);
                }
                self.h_of[i] = h;
                if g + h > f {
                    if g.saturating_add(h) > max {
                        self.pruned = true;
                    } else {
                        self.open.push(Reverse((g + h, h, g, id)));
                    }
                    continue;
                }
            }
            self.stats.expanded += 1;
            // Pathmax: a child is at most one action closer to the goal than its parent, so
            // `h(parent) − 1` bounds it too; f then never falls along a path, and a plateau
            // the parent's estimate has already ruled out is not searched again under its
            // children.
            let floor = self.h_of[i].saturating_sub(1);
            p.succ.applicable(c, &s, &mut apps);
            for (k, &a) in apps.iter().enumerate() {
                // A state can have a million children (a schema with three free parameters
                // over 115 objects), each as large as the task's fluents: the clock and the
                // memory are read within an expansion too. Stopped in one, the node goes
                // back on the list and is expanded again (its children held are found again).
                if k % 1024 == 1023 && (ctl.halted() || self.full(ctl)) {
                    self.open.push(Reverse(entry));
                    return Found::Stopped;
                }
                self.stats.generated += 1;
                if !space::step(c, &c.actions[a as usize], &s, &mut child) {
                    continue; // it breaks a constraint that counts steps
                }
                let g2 = g + 1;
                let cid = match self.space.find(&child) {
                    Ok(cid) => {
                        let hc = &mut self.h_of[cid as usize];
                        if *hc == relaxed::INF {
                            continue;
                        }
                        *hc = (*hc).max(floor);
                        if g2 >= self.space.nodes[cid as usize].g {
                            continue;
                        }
                        // The state as reached now: with its step count, if that is not a
                        // part of its identity (`Space::for_task`).
                        self.space.reopen(cid, &child, id, a, g2);
                        cid
                    }
                    Err(at) => {
                        self.h_of.push(floor);
                        self.exact.push(false);
                        self.space.insert(&child, at, id, a, g2)
                    }
                };
                let hc = self.h_of[cid as usize];
                if g2.saturating_add(hc) > max {
                    self.pruned = true;
                } else {
                    self.open.push(Reverse((g2 + hc, hc, g2, cid)));
                }
            }
        }
        if self.pruned {
            Found::NoneWithin
        } else {
            Found::Unsolvable
        }
    }
}

/// The state equation of the compiled task (its monitors included).
fn counting(c: &Compiled) -> StateEquation {
    let actions = c.actions.iter().map(|a| {
        let effects = a.effects.iter();
        (
            a.pre.required(),
            effects
                .map(|e| (e.fluent, e.add, e.cond == Prop::True))
                .collect(),
        )
    });
    StateEquation::new(c.names.len(), actions, &c.goal.required())
}

/// How long one state's LP may take: a second, or what is left before the deadline.
fn per_state_time(ctl: &Control) -> std::time::Duration {
    let second = std::time::Duration::from_secs(1);
    ctl.deadline.map_or(second, |d| {
        d.saturating_duration_since(Instant::now()).min(second)
    })
}

/// The largest neighbourhood [`satisficing`] builds around a plan, in bytes its states
/// would take held in full (their words, a node and a slot in the table each). The time to
/// grow a neighbourhood grows with that (every state is made, hashed and expanded); its
/// memory is less, since the states are held as links (about 60 bytes each; `shorten.rs`).
/// A cap on the links alone (a million states at any size) gave no shorter plan by 10 s on
/// blocksworld 35 to 60 and took more memory.
pub const NEIGHBOURHOOD_BYTES: usize = 64 << 20;

/// The most states a plan neighbourhood of `c` holds: [`NEIGHBOURHOOD_BYTES`] of states,
/// and at least 1,024.
fn neighbourhood_states(c: &Compiled) -> usize {
    let per_state = space::words(c.names.len()) * 8 + 48;
    (NEIGHBOURHOOD_BYTES / per_state).max(1024)
}

/// The successors of one expanded state not yet taken from an open list: one entry for all
/// of them, since they share the parent's key. Taking them one by one from the entry, left
/// in place until its last is taken, gives the order one entry per successor gave (key,
/// then order of generation): no other entry was generated between two of them. On
/// childsnack (IPC-2014 satisficing instance-15: 1,700 successors per expanded state) that
/// is 4 bytes per pending successor instead of 16 to 24, and no heap operation per successor.
#[derive(Debug)]
struct Pending {
    parent: u32,
    /// Compiled actions, in the order they were generated (`NONE` for the root).
    acts: Vec<u32>,
    next: usize,
}

/// A lazy best-first search, GBFS (`weight` `None`) or weighted A*, only for plans of fewer
/// than `bound` actions, that can be stopped and resumed: [`Lazy::run`] goes on where the
/// last call stopped (the satisficing search's rounds, while A* takes turns beside them).
struct Lazy {
    weight: Option<u32>,
    bound: u32,
    space: Space,
    root: Vec<u64>,
    /// Queues of (key, pending entry); the root is evaluated first.
    pending: Vec<Pending>,
    queues: [BinaryHeap<Reverse<(u32, u32)>>; 2],
    /// Preferred successors' queue first; each pick lowers the picked queue's priority, and
    /// progress (a new best h) raises the preferred one by 1000, as in LAMA.
    priority: [i64; 2],
    best_h: u32,
    tick: u32,
    pruned: bool,
    skipped_sooner: bool,
}

impl Lazy {
    fn new(c: &Compiled, weight: Option<u32>, bound: u32) -> Lazy {
        let space = Space::for_task(c);
        let root = space::initial(c, space.words);
        let mut queues: [BinaryHeap<Reverse<(u32, u32)>>; 2] =
            [BinaryHeap::new(), BinaryHeap::new()];
        queues[0].push(Reverse((0, 0)));
        Lazy {
            weight,
            bound,
            space,
            root,
            pending: vec![Pending {
                parent: NONE,
                acts: vec![NONE],
                next: 0,
            }],
            queues,
            priority: [0, 0],
            best_h: u32::MAX,
            tick: 0,
            pruned: false,
            skipped_sooner: false,
        }
    }

    /// Search on until a plan, the end of the search, or `ctl` halts or offers a plan shorter
    /// than the bound (then [`Found::Stopped`], and the next call goes on from there).
    fn run(
        &mut self,
        p: &mut Problem,
        ctl: &Control,
        stats: &mut Stats,
        progress: &mut Instant,
    ) -> Found {
        let c = p.c;
        let bound = self.bound;
        let mut apps = Vec::new();
        let mut state = Vec::new();
        loop {
            // Checked before an entry is taken, so that a search stopped here resumes with
            // nothing lost.
            self.tick = self.tick.wrapping_add(1);
            if self.tick.is_multiple_of(64) && (ctl.halted() || ctl.offered_below(bound as usize)) {
                stats.bytes = stats.bytes.max(self.space.bytes());
                return Found::Stopped;
            }
            let queues = &mut self.queues;
            let q = match (queues[0].is_empty(), queues[1].is_empty()) {
                // A state was left as first reached when another way had fewer steps: A*,
                // which reopens it, says whether a plan shorter than the bound exists.
                (true, true) if self.skipped_sooner => {
                    return Turns::default().turn(p, ctl, bound as usize, None, stats);
                }
                (true, true) if self.pruned => return Found::NoneWithin,
                (true, true) => return Found::Unsolvable,
                (false, true) => 0,
                (true, false) => 1,
                (false, false) => {
                    if self.priority[1] >= self.priority[0] {
                        1
                    } else {
                        0
                    }
                }
            };
            self.priority[q] -= 1;
            let Some(&Reverse((_, e))) = queues[q].peek() else {
                continue;
            };
            let entry = &mut self.pending[e as usize];
            let (parent, action) = (entry.parent, entry.acts[entry.next]);
            entry.next += 1;
            if entry.next == entry.acts.len() {
                entry.acts = Vec::new();
                queues[q].pop();
            }
            let space = &mut self.space;
            let g = if parent == NONE {
                state.clear();
                state.extend_from_slice(&self.root);
                0
            } else {
                let a = &c.actions[action as usize];
                if !space::step(c, a, space.state(parent), &mut state) {
                    continue; // it breaks a constraint that counts steps
                }
                space.nodes[parent as usize].g + 1
            };
            if g >= bound {
                self.pruned = true;
                continue;
            }
            let id = match space.find(&state) {
                Err(at) => space.insert(&state, at, parent, action, g),
                // Seen, but in more steps, where step counts are not a part of a state: this
                // way keeps more deadlines. Not searched again (reopening slows the greedy
                // search down: kitchen p01 with `within 40`, 27 actions at 6.5 s against 22 at
                // 8 s), so running out of states no longer proves anything (see above).
                Ok(id) => {
                    self.skipped_sooner |= space.reached_sooner(id, g);
                    continue;
                }
            };
            if p.is_goal(&state) {
                stats.bytes = stats.bytes.max(space.bytes());
                return Found::Plan(p.ground_plan(space, id));
            }
            let est = p.relax.ff(&state);
            stats.evaluated += 1;
            ctl.evaluated(work(p.c, 0, false));
            // An estimate can take a tenth of a second on a task of a million actions: the
            // clock is read before the next entry, not 64 entries on.
            self.tick |= 63;
            let Some(h) = est.h else {
                continue; // a dead end
            };
            if h < self.best_h {
                self.best_h = h;
                self.priority[1] += 1000;
                *progress = Instant::now();
            }
            stats.expanded += 1;
            p.succ.applicable(c, &state, &mut apps);
            if apps.is_empty() {
                continue;
            }
            stats.generated += apps.len();
            let key = match self.weight {
                None => h,
                Some(w) => (g + 1).saturating_add(w.saturating_mul(h)),
            };
            let preferred: Vec<u32> = apps
                .iter()
                .copied()
                .filter(|a| est.preferred.contains(a))
                .collect();
            for (k, acts) in [(0, apps.clone()), (1, preferred)] {
                if acts.is_empty() {
                    continue;
                }
                let e = self.pending.len() as u32;
                self.pending.push(Pending {
                    parent: id,
                    acts,
                    next: 0,
                });
                self.queues[k].push(Reverse((key, e)));
            }
        }
    }
}

/// A* with the admissible estimate for a plan of fewer than `len` actions, its counts added
/// to `stats`, and `stats.proved` set when it decides: the shortest plan's length, or `len`
/// when there is none shorter.
pub fn shortest_below(c: &Compiled, ctl: &Control, len: usize, stats: &mut Stats) -> Found {
    // Stopped already: no successor index and relaxation to build (as `optimal`).
    if ctl.halted() {
        return Found::Stopped;
    }
    Turns::default().turn(&Problem::new(c), ctl, len, None, stats)
}

/// The satisficing search's A* (the admissible estimate, bounded by the best plan), run in
/// turns: one search, resumed where it stopped, whose time is kept to a share of the whole.
#[derive(Default)]
struct Turns {
    a: Option<Optimal>,
    /// The time its turns took.
    spent: std::time::Duration,
}

impl Turns {
    /// A* on, for a plan of fewer than `len` actions, until `until` (or `ctl` halts); its
    /// counts added to `stats`, and `stats.proved` set when it decides, as
    /// [`shortest_below`].
    fn turn(
        &mut self,
        p: &Problem,
        ctl: &Control,
        len: usize,
        until: Option<Instant>,
        stats: &mut Stats,
    ) -> Found {
        let t = Instant::now();
        let within = Control {
            max_len: Some(len.saturating_sub(1)),
            ..until.map_or_else(|| ctl.clone(), |u| ctl.stopping_at(u))
        };
        // Stopped already: a new search's setup (its LP and its estimate at the root) is not
        // worth making.
        if within.halted() {
            return Found::Stopped;
        }
        let a = self.a.get_or_insert_with(|| Optimal::new(p.c));
        let before = a.stats;
        let found = a.run(p, &within);
        self.spent += t.elapsed();
        stats.expanded += a.stats.expanded - before.expanded;
        stats.evaluated += a.stats.evaluated - before.evaluated;
        stats.generated += a.stats.generated - before.generated;
        stats.bytes = stats.bytes.max(a.stats.bytes);
        stats.full |= a.stats.full;
        match &found {
            Found::Plan(q) => stats.proved = q.len(),
            Found::NoneWithin | Found::Unsolvable => stats.proved = len,
            Found::Stopped => {}
        }
        found
    }

    /// Whether A* estimates states with the LP, which says at least a quarter more than
    /// LM-cut at the start (IPC-2014 childsnack and kitchen: about twice as much; blocksworld
    /// 45: 42, less than a quarter more); the root is estimated now, once.
    fn counts_far_above(&mut self, p: &Problem, ctl: &Control) -> bool {
        let t = Instant::now();
        let a = self.a.get_or_insert_with(|| Optimal::new(p.c));
        // A dead root is the answer of A*'s first turn.
        let _ = a.start(p, ctl);
        self.spent += t.elapsed();
        a.lp && a.far_above
    }

    /// Whether A* has ruled out no plan as short as its estimate at the start. Where that
    /// estimate is the optimum (IPC-2014 childsnack, kitchen), A* finds the plan without
    /// going past it; where it has to, each bound more costs it more.
    fn at_root_estimate(&self) -> bool {
        self.a.as_ref().is_some_and(|a| {
            a.h_of
                .first()
                .is_none_or(|&h0| a.stats.proved <= h0 as usize)
        })
    }

    /// Whether the LP says a quarter more than LM-cut at the start and A* has not gone past
    /// that estimate: then A* is owed three quarters of the time ([`Turns::share`]).
    fn promising(&self) -> bool {
        self.a.as_ref().is_some_and(|a| a.lp && a.far_above) && self.at_root_estimate()
    }

    /// A*'s share of the time, as (numerator, denominator): three quarters while
    /// [`Turns::promising`], else a quarter ([`A_STAR_SHARE`]).
    fn fraction(&self) -> (u32, u32) {
        if self.promising() {
            (3, 4)
        } else {
            (1, A_STAR_SHARE)
        }
    }

    /// What A* is owed of `elapsed` ([`Turns::fraction`] of it).
    fn share(&self, elapsed: std::time::Duration) -> std::time::Duration {
        let (n, d) = self.fraction();
        elapsed * n / d
    }

    /// What A* is owed at `started.elapsed()`, less what its turns took.
    fn owed(&self, started: Instant) -> std::time::Duration {
        self.share(started.elapsed()).saturating_sub(self.spent)
    }

    /// A* goes on for what it is owed at `started.elapsed()` ([`Turns::share`] of it, less
    /// what its turns took), if it has started (the probe, with a time limit), is owed at
    /// least a tenth of [`PROBE`], and its bound is close to `best`: the shortest plan it
    /// has not ruled out is at most a quarter shorter. The search's answer, when A* decided
    /// it.
    ///
    /// A wider gap costs A* more to close, and its turns slow the rounds that shorten the
    /// plan: on blocksworld 45 to 60 and IPC-2023 medium p01 its bound is 40 to 50 % below
    /// the plans, and with turns there, instance-60 had 118 actions by 10 s instead of 114.
    /// On IPC-2014 satisficing childsnack (operator counting) the gap is 10 to 15 %, and
    /// the turns find the shortest plan: instance-6 42 actions at 2.6 s instead of 6.7 s,
    /// instance-7 45 proved at 2.9 s instead of 50 by 10 s.
    fn owed_turn(
        &mut self,
        p: &Problem,
        ctl: &Control,
        started: Instant,
        best: &[usize],
        on_plan: &mut dyn FnMut(&[usize], &Stats),
        stats: &mut Stats,
    ) -> Option<Found> {
        let owed = self.owed(started);
        if owed < PROBE / 10 || !self.close_to(best) {
            return None;
        }
        let found = self.turn(p, ctl, best.len(), Some(Instant::now() + owed), stats);
        settle(found, best, on_plan, stats)
    }

    /// While another searcher decides whether a plan shorter than `best` exists
    /// ([`Control::decided_elsewhere`]), A* bounded by `best` takes every turn, in slices of
    /// [`DECIDED_SLICE`] (until its states fill their memory; then it waits): it decides the
    /// same, where plan neighbourhoods and weighted rounds could only find a plan that
    /// decision holds too, and they hold the most memory (a neighbourhood doubles each time
    /// it finds nothing). Ends, as [`Turns::owed_turn`] does, on a plan or a proof; `None`
    /// when the other searcher is done deciding, offers a shorter plan or the search halts.
    fn while_decided_elsewhere(
        &mut self,
        p: &Problem,
        ctl: &Control,
        best: &[usize],
        on_plan: &mut dyn FnMut(&[usize], &Stats),
        stats: &mut Stats,
    ) -> Option<Found> {
        let n = best.len();
        while ctl.decided_elsewhere(n) && !ctl.offered_below(n) && !ctl.halted() {
            if self.a.as_ref().is_some_and(|a| a.stats.full) {
                std::thread::sleep(std::time::Duration::from_millis(1));
                continue;
            }
            let found = self.turn(p, ctl, n, Some(Instant::now() + DECIDED_SLICE), stats);
            if found != Found::Stopped {
                return settle(found, best, on_plan, stats);
            }
        }
        None
    }

    /// Whether A* has started and its bound is close to `best`: the shortest plan it has not
    /// ruled out is at most a quarter shorter ([`Turns::owed_turn`] says why).
    fn close_to(&self, best: &[usize]) -> bool {
        self.a
            .as_ref()
            .is_some_and(|a| best.len().saturating_sub(1 + a.stats.proved) <= best.len() / 4)
    }

    /// When A* is owed a turn of [`PROBE`], while it takes turns between the steps that
    /// shorten `best` ([`Turns::owed_turn`]); `None` when it takes none. A plan neighbourhood
    /// is stopped then: otherwise one neighbourhood holds A* off for as long as it takes,
    /// whatever A*'s share. On IPC-2014 satisficing childsnack, where every state has
    /// hundreds of successors, a neighbourhood of 4,096 states took 351 ms on instance-6 and
    /// 876 ms on instance-13, while A* was owed three quarters of the time and found the
    /// shortest plan in its next turn.
    fn due(&self, started: Instant, best: &[usize]) -> Option<Instant> {
        if !self.close_to(best) {
            return None;
        }
        // The time e from the start where share(e) - spent = PROBE.
        let (n, d) = self.fraction();
        Some(started + (self.spent + PROBE) * d / n)
    }
}

/// What a turn of A* bounded by `best` says for the satisficing search: a shorter plan (the
/// shortest, which `on_plan` hears), or `best` proved shortest; `None` when it stopped first.
fn settle(
    found: Found,
    best: &[usize],
    on_plan: &mut dyn FnMut(&[usize], &Stats),
    stats: &Stats,
) -> Option<Found> {
    match found {
        Found::Plan(q) => {
            on_plan(&q, stats);
            Some(Found::Plan(q))
        }
        Found::NoneWithin | Found::Unsolvable => Some(Found::Plan(best.to_vec())),
        Found::Stopped => None,
    }
}

/// A* gets a quarter of a satisficing search's time once there is a plan (1 / this).
const A_STAR_SHARE: u32 = 4;

/// The least time the A* probe after a satisficing search's first plan gets.
pub const PROBE: std::time::Duration = std::time::Duration::from_millis(100);

/// The greedy round's first slice of time, when A* may take turns before a first plan
/// ([`satisficing`]).
const FIRST_SLICE: std::time::Duration = std::time::Duration::from_millis(20);

/// A*'s turns while another searcher decides whether a shorter plan exists
/// ([`Turns::while_decided_elsewhere`]): each ends to see whether it still does.
const DECIDED_SLICE: std::time::Duration = std::time::Duration::from_millis(20);

/// A plan quickly, then shorter ones while time remains: `on_plan` hears each better plan
/// (ground action indices). Returns the best plan (or why there is none).
///
/// - Greedy search finds the first plan. With a deadline it runs in slices; after a slice
///   without progress, A* takes a turn where operator counting says a quarter more than
///   LM-cut at the start, and a plan A* finds is the answer (the shortest).
/// - With a deadline, the first plan gets a probe: A* bounded by it looks for a shorter one
///   or a proof, for its share of the time the plan took (at least [`PROBE`]; a quarter, or
///   three quarters while A*'s bound is its estimate at the start: `Turns::share`).
/// - Every plan found is shortened by action elimination ([`shorten`]), then by plan
///   neighbourhood graph search ([`neighbourhood`]) with a neighbourhood that doubles each
///   time it gives nothing shorter, up to [`NEIGHBOURHOOD_BYTES`].
/// - Then weighted A* (w = 5, 3, 2) looks for plans shorter than the best, each improved the
///   same way; then A* with the optimal search's admissible estimate, bounded by the best
///   plan.
/// - With a deadline, the probe's A* goes on between these steps (after each neighbourhood,
///   before each round), resumed where it stopped and bounded by the best plan so far, for
///   its share of the time elapsed; the last round resumes it too. While it does, those
///   steps are stopped when it is owed a turn ([`Turns::due`]): a neighbourhood is
///   dropped, a weighted round resumes after the turn.
/// - While another searcher decides whether a plan shorter than the best exists (the
///   portfolio's SAT side, the lowest horizon it checks just below it: [`Offer::set_checking`]),
///   A* bounded by the best plan takes all the time instead of the steps above: they could
///   only find a plan that check finds too, and a neighbourhood that doubles while it finds
///   nothing held most of the search's memory (blocksworld instance-30, while the SAT side
///   refuted 35 steps under a plan of 36: the portfolio peaked at 52 MiB instead of 42).
///
/// The search ends early, with [`Stats::proved`] the plan's length, when a plan is known to
/// be shortest: an A* turn, the probe or the last round ended, or a neighbourhood closed (it
/// held every reachable state).
pub fn satisficing(
    c: &Compiled,
    ctl: &Control,
    on_plan: &mut dyn FnMut(&[usize], &Stats),
) -> (Found, Stats) {
    let mut stats = Stats::default();
    if c.goal == Prop::False {
        return (Found::Unsolvable, stats);
    }
    let mut p = Problem::new(c);
    let mut best: Option<Vec<usize>> = None;
    // Plans shorter than `bound`.
    let limit = ctl.max_len.map_or(u32::MAX, |m| {
        u32::try_from(m.saturating_add(1)).unwrap_or(u32::MAX)
    });
    let max_states = neighbourhood_states(c);
    // Plan neighbourhoods look for shorter plans on the task without its deadlines when
    // fewer steps never make one harder to keep: a neighbourhood holds a state as the way it
    // was first reached, not the shortest, so with the step count every count would be a
    // state of its own (kitchen p01 with `within 40`: no shorter plan in 10 s). A plan
    // found there counts only if it keeps the deadlines.
    let untimed = c
        .clock
        .as_ref()
        .filter(|k| k.fewer_steps_dominate())
        .map(|_| Compiled {
            clock: None,
            ..c.clone()
        });
    let near = untimed.as_ref().unwrap_or(c);
    let started = Instant::now();
    let mut turns = Turns::default();
    // With a time limit, the greedy round runs in slices of time, each twice as long as the
    // one before, until it has a plan. After a slice in which its estimate did not get
    // better, A* takes a turn three times as long, where it estimates with the LP (operator
    // counting says a quarter more than LM-cut) and until its bound passes its estimate at
    // the start; otherwise the greedy round goes on unsliced. There, greedy search with h_FF
    // often finds nothing at all (IPC-2014 satisficing childsnack from instance 6 on),
    // where A* alone finds the shortest plan in under a second. The greedy round resumes
    // where it stopped.
    let mut slice = ctl.deadline.is_some().then_some(FIRST_SLICE);
    // The round's search, kept while A* takes turns (it resumes where it stopped).
    let mut running: Option<Lazy> = None;
    let mut progress = started;
    let rounds = [None, Some(5), Some(3), Some(2), Some(1)];
    let mut round = 0;
    while let Some(&weight) = rounds.get(round) {
        if let Some(b) = &best
            && let Some(found) = turns
                .while_decided_elsewhere(&p, ctl, b, on_plan, &mut stats)
                .or_else(|| turns.owed_turn(&p, ctl, started, b, on_plan, &mut stats))
        {
            return (found, stats);
        }
        let bound = best.as_ref().map_or(limit, |b| b.len() as u32);
        // A plan on offer shorter than the best is taken up as this round's. The round runs
        // again, bounded by it, unless it was the greedy one (a first plan is what it is for).
        let offered = ctl.offer.as_ref().and_then(|o| o.below(bound as usize));
        let adopted = offered.as_ref().map(Vec::len);
        if adopted.is_none() || weight.is_none() {
            round += 1;
        }
        let found = match (offered, weight, &best) {
            (Some(plan), _, _) => Found::Plan(plan),
            (None, Some(1), Some(b)) => {
                // The last round is A* with the optimal search's admissible estimate,
                // bounded by the best plan: it finds the shortest plan or proves the best one
                // shortest. Its pruning on g + h ends where weighted A* with h_FF
                // (inadmissible, so pruned on g alone) searches every state closer than the
                // plan: on kitchen p03, 190 states against 500,000.
                if let Found::Plan(plan) = turns.turn(&p, ctl, b.len(), None, &mut stats) {
                    on_plan(&plan, &stats);
                    best = Some(plan);
                }
                break;
            }
            (None, None, None) => {
                let g = running.get_or_insert_with(|| Lazy::new(c, None, bound));
                // (A slice is there only with a deadline.)
                let sliced = slice.map(|t| ctl.stopping_at(Instant::now() + t));
                g.run(
                    &mut p,
                    sliced.as_ref().unwrap_or(ctl),
                    &mut stats,
                    &mut progress,
                )
            }
            (None, _, b) => {
                // Stopped when A* is owed a turn, as a plan neighbourhood is.
                let until = b
                    .as_ref()
                    .and_then(|b| turns.due(started, b))
                    .map(|d| ctl.stopping_at(d));
                let w = running.get_or_insert_with(|| Lazy::new(c, weight, bound));
                w.run(
                    &mut p,
                    until.as_ref().unwrap_or(ctl),
                    &mut stats,
                    &mut progress,
                )
            }
        };
        // Stopped by a plan on offer (taken up above, and the round runs again), or at the
        // end of the greedy round's slice (it goes on).
        if found == Found::Stopped && !ctl.halted() && adopted.is_none() {
            if let Some(t) = slice.filter(|_| best.is_none() && !ctl.offered_below(bound as usize))
            {
                slice = Some(t * 2);
                if progress.elapsed() > t {
                    if !turns.counts_far_above(&p, ctl) {
                        slice = None;
                    } else {
                        let until = Some(Instant::now() + t * 3);
                        match turns.turn(&p, ctl, bound as usize, until, &mut stats) {
                            Found::Plan(plan) => {
                                on_plan(&plan, &stats);
                                return (Found::Plan(plan), stats);
                            }
                            Found::Stopped if !turns.at_root_estimate() => slice = None,
                            Found::Stopped => {}
                            found => return (found, stats),
                        }
                    }
                }
            }
            round -= 1;
            continue;
        }
        slice = None;
        running = None;
        match found {
            Found::Plan(plan) => {
                let mut plan = shorten(c, &plan, ctl).unwrap_or(plan);
                // The search's own plans are heard; one taken up only once it is improved.
                if adopted.is_none_or(|n| plan.len() < n) {
                    on_plan(&plan, &stats);
                }
                // With a time limit, the first plan gets a probe: A* bounded by it, for a
                // quarter of the time the plan took (at least PROBE). On a small task it
                // proves the plan shortest or finds the shortest (openstacks p01: 30
                // actions, proved at 0.01 s, where the rounds below took 9 s to reach that
                // A*; childsnack instance-1: 21 actions at 0.05 s, search alone). Where it
                // does not decide, the same A* goes on in turns between the steps below,
                // kept to a quarter of the time (`Turns`).
                if weight.is_none() && ctl.deadline.is_some() {
                    let until = Instant::now() + turns.owed(started).max(PROBE);
                    let found = turns.turn(&p, ctl, plan.len(), Some(until), &mut stats);
                    if let Some(found) = settle(found, &plan, on_plan, &stats) {
                        return (found, stats);
                    }
                }
                let mut budget = 4096.min(max_states);
                while !ctl.halted() {
                    if let Some(found) =
                        turns.while_decided_elsewhere(&p, ctl, &plan, on_plan, &mut stats)
                    {
                        return (found, stats);
                    }
                    // Stopped when A* is owed a turn (`Turns::due`): it takes the turn, and the
                    // rounds go on (a neighbourhood cut short says nothing).
                    let until = turns.due(started, &plan).map(|d| ctl.stopping_at(d));
                    let ctl_n = until.as_ref().unwrap_or(ctl);
                    match shorten::neighbourhood_with(near, &p.succ, &plan, budget, ctl_n) {
                        Some(n) if untimed.is_some() && !shorten::runs(c, &n.plan) => break,
                        // The neighbourhood closed: it is every reachable state, and its
                        // plan a shortest one. Nothing is left to improve.
                        Some(n) if n.whole => {
                            if n.plan.len() < plan.len() {
                                on_plan(&n.plan, &stats);
                            }
                            stats.proved = n.plan.len();
                            return (Found::Plan(n.plan), stats);
                        }
                        Some(n) if n.plan.len() < plan.len() => {
                            plan = shorten(c, &n.plan, ctl).unwrap_or(n.plan);
                            on_plan(&plan, &stats);
                        }
                        Some(_) if budget < max_states => budget = (budget * 2).min(max_states),
                        _ => break,
                    }
                    if let Some(found) =
                        turns.owed_turn(&p, ctl, started, &plan, on_plan, &mut stats)
                    {
                        return (found, stats);
                    }
                }
                best = Some(plan);
            }
            found @ (Found::Unsolvable | Found::NoneWithin) if best.is_none() => {
                return (found, stats);
            }
            Found::Unsolvable | Found::NoneWithin => {}
            Found::Stopped => break,
        }
        if best.as_ref().is_some_and(|b| b.is_empty()) {
            break;
        }
    }
    match best {
        Some(plan) => (Found::Plan(plan), stats),
        None => (Found::Stopped, stats),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compiled(domain: &str, problem: &str) -> Compiled {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("domains");
        let mut sources = crate::pipeline::Sources::default();
        let inputs = crate::pipeline::TaskInputs::files(
            &root.join(domain),
            Some(&root.join(problem)),
            None,
            None,
        );
        let Some(p) = crate::pipeline::prepare(&mut sources, &inputs) else {
            panic!("{problem} does not prepare")
        };
        crate::back::classical::lower(&p.grounded)
    }

    fn capped(evaluations: usize, max_len: Option<usize>) -> Control {
        Control {
            max_evaluated: Some(evaluations),
            max_len,
            ..Control::default()
        }
    }

    /// A* stopped every three estimates and resumed takes the same steps as one run: the
    /// same plan, the same counts. With operator counting (kitchen) and LM-cut alone
    /// (blocksworld p10).
    #[test]
    fn a_star_resumed_in_turns_is_the_search_run_at_once() {
        for (d, p, lp) in [
            ("kitchen/domain.pddl", "kitchen/p01.pddl", true),
            ("blocksworld/domain.pddl", "blocksworld/p10.pddl", false),
        ] {
            let c = compiled(d, p);
            let (whole, stats) = optimal(&c, &Control::default());
            assert!(matches!(whole, Found::Plan(_)), "{p}: {whole:?}");
            assert_eq!(stats.counted, lp, "{p}");
            let problem = Problem::new(&c);
            let mut a = Optimal::new(&c);
            let mut turns = 0;
            let found = loop {
                match a.run(&problem, &capped(a.stats.evaluated + 3, None)) {
                    Found::Stopped => turns += 1,
                    found => break found,
                }
            };
            assert_eq!(found, whole, "{p}");
            assert_eq!(a.stats, stats, "{p}");
            assert!(
                turns * 3 >= stats.evaluated.saturating_sub(3),
                "{p}: {turns} turns, {stats:?}"
            );
            // Over, it gives its answer again.
            assert_eq!(a.run(&problem, &Control::default()), whole, "{p}");
        }
    }

    /// A round stopped (at a deadline already past, so at every 64th entry) and resumed takes
    /// the same steps as one run, greedy or weighted: the satisficing search's rounds stop
    /// when A* is owed a turn and go on after it. On kitchen medium (two trays sent back).
    #[test]
    fn a_round_resumed_is_the_round_run_at_once() {
        let c = compiled("kitchen/domain.pddl", "kitchen/medium.pddl");
        let mut problem = Problem::new(&c);
        let mut progress = Instant::now();
        let counts = |s: &Stats| (s.expanded, s.evaluated, s.generated);
        for weight in [None, Some(5), Some(2)] {
            let mut once = Stats::default();
            let whole = Lazy::new(&c, weight, u32::MAX).run(
                &mut problem,
                &Control::default(),
                &mut once,
                &mut progress,
            );
            assert!(matches!(whole, Found::Plan(_)), "{weight:?}: {whole:?}");
            let past = Control {
                deadline: Some(Instant::now()),
                ..Control::default()
            };
            let mut round = Lazy::new(&c, weight, u32::MAX);
            let mut sliced = Stats::default();
            let mut stops = 0;
            let found = loop {
                match round.run(&mut problem, &past, &mut sliced, &mut progress) {
                    Found::Stopped => stops += 1,
                    found => break found,
                }
            };
            assert_eq!(found, whole, "{weight:?}");
            assert!(stops > 0, "{weight:?}: never stopped, {once:?}");
            assert_eq!(counts(&sliced), counts(&once), "{weight:?}");
        }
    }

    /// While A* takes turns beside the steps that shorten a plan, those steps stop when it is
    /// owed a turn of PROBE: when its share (three quarters where operator counting is
    /// promising, kitchen p01; a quarter with LM-cut, blocksworld p10) less what its turns
    /// took reaches PROBE. None while its bound is more than a quarter below the plan.
    #[test]
    fn a_star_is_due_a_turn_by_its_share() {
        use std::time::Duration;
        for (d, p, promising) in [
            ("kitchen/domain.pddl", "kitchen/p01.pddl", true),
            ("blocksworld/domain.pddl", "blocksworld/p10.pddl", false),
        ] {
            let c = compiled(d, p);
            let problem = Problem::new(&c);
            let mut turns = Turns::default();
            assert_eq!(
                turns.counts_far_above(&problem, &Control::default()),
                promising,
                "{p}"
            );
            let mut stats = Stats::default();
            let _ = turns.turn(&problem, &capped(2, None), 1000, None, &mut stats);
            let bound = turns.a.as_ref().map_or(0, |a| a.stats.proved);
            assert!(bound > 0, "{p}: no bound after a turn");
            assert_eq!(turns.promising(), promising, "{p}");
            turns.spent = Duration::from_millis(300);
            let started = Instant::now();
            let close = vec![0; bound + 2];
            let owed_at = Duration::from_millis(400);
            let share = if promising {
                owed_at * 4 / 3
            } else {
                owed_at * 4
            };
            assert_eq!(turns.due(started, &close), Some(started + share), "{p}");
            let far = vec![0; bound * 2 + 2];
            assert_eq!(turns.due(started, &far), None, "{p}");
        }
    }

    /// A later turn may bound plans more tightly than the one before (the satisficing
    /// search's best plan only gets shorter): kitchen p01's 21 actions are found under a
    /// bound of 21 after turns under 30, and ruled out under 20.
    #[test]
    fn a_later_turn_can_tighten_the_bound() {
        let c = compiled("kitchen/domain.pddl", "kitchen/p01.pddl");
        let problem = Problem::new(&c);
        for (tight, expect) in [(21, Some(21)), (20, None)] {
            let mut a = Optimal::new(&c);
            for _ in 0..4 {
                let cap = a.stats.evaluated + 3;
                assert_eq!(a.run(&problem, &capped(cap, Some(30))), Found::Stopped);
            }
            let found = a.run(
                &problem,
                &Control {
                    max_len: Some(tight),
                    ..Control::default()
                },
            );
            match (found, expect) {
                (Found::Plan(plan), Some(n)) => assert_eq!(plan.len(), n),
                (Found::NoneWithin, None) => {}
                (found, _) => panic!("bound {tight}: {found:?}"),
            }
        }
    }
}
