//! When to stop: one [`Stop`] (a deadline and a cancel flag) handed to every
//! phase that can run long — grounding, encoding, both search sides, motion and grid search,
//! LLM calls — the way OMPL hands one `PlannerTerminationCondition` to a planner.
//!
//! A `Stop` is cheap to clone: clones share the cancel flag, so cancelling one cancels all.
//! [`Stop::child`] makes a stop of its own (a portfolio side's) that also stops when its
//! parent does. Nothing here prints or reads the clock more than a phase asks it to.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Why a [`Stop`] says stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reason {
    /// The deadline passed.
    Deadline,
    /// Someone cancelled (Ctrl-C, a caller, a portfolio's other side).
    Cancelled,
}

/// A deadline and a cancel flag (its own and its parents').
#[derive(Debug, Clone, Default)]
pub struct Stop {
    deadline: Option<Instant>,
    flags: Vec<Arc<AtomicBool>>,
}

impl Stop {
    /// Never stops (but when cancelled).
    pub fn never() -> Stop {
        Stop {
            deadline: None,
            flags: vec![Arc::new(AtomicBool::new(false))],
        }
    }

    /// Stops `secs` seconds from now (`None`, or a limit too large to represent or not a
    /// number: no deadline).
    pub fn within(secs: Option<f64>) -> Stop {
        let deadline = secs
            .and_then(|s| Duration::try_from_secs_f64(s).ok())
            .and_then(|d| Instant::now().checked_add(d));
        Stop::at(deadline)
    }

    /// Stops at `deadline` (`None`: never).
    pub fn at(deadline: Option<Instant>) -> Stop {
        Stop {
            deadline,
            ..Stop::never()
        }
    }

    /// A stop of its own (cancelling it leaves this one running) that stops whenever this
    /// one does, with the same deadline.
    pub fn child(&self) -> Stop {
        let mut flags = self.flags.clone();
        flags.push(Arc::new(AtomicBool::new(false)));
        Stop {
            deadline: self.deadline,
            flags,
        }
    }

    /// Cancels this stop and every clone and child of it.
    pub fn cancel(&self) {
        if let Some(f) = self.flags.last() {
            f.store(true, Ordering::Relaxed);
        }
    }

    /// The deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// Why to stop now, if so: cancelled (by this stop or a parent), or past the deadline.
    pub fn reason(&self) -> Option<Reason> {
        if self.cancelled() {
            return Some(Reason::Cancelled);
        }
        self.deadline
            .is_some_and(|d| Instant::now() >= d)
            .then_some(Reason::Deadline)
    }

    /// Whether this stop or a parent was cancelled (no clock read).
    pub fn cancelled(&self) -> bool {
        self.flags.iter().any(|f| f.load(Ordering::Relaxed))
    }
}

/// A race between two sides decided by work, not by time: each side counts the work it has
/// done in units of its own ([`Lane::spend`]) and says when it has its answer
/// ([`Lane::finish`]); the winner is the side that finished with the least work (side 0 on a
/// tie), whichever finished first on the clock. A side stops once the other has finished
/// with less work than it has done ([`Lane::lost`]), so a side that would win never stops
/// early, and the answer depends on the input alone, not on the load of the machine.
///
/// The units are calibrated (by the caller) so that both sides spend about as many per
/// second: a side that finishes first on the clock then waits little for the other to pass
/// its count.
#[derive(Debug, Default)]
pub struct Race {
    work: [std::sync::atomic::AtomicU64; 2],
    done: [std::sync::atomic::AtomicU64; 2],
}

impl Race {
    /// A race with no work done and no answer.
    pub fn new() -> Arc<Race> {
        let r = Race::default();
        for d in &r.done {
            d.store(u64::MAX, Ordering::Relaxed);
        }
        Arc::new(r)
    }

    /// A lane with a budget of work: it is over once it has done more than `units` (a race
    /// against a side that finished there).
    pub fn budget(units: u64) -> Lane {
        let r = Race::new();
        r.done[0].store(units, Ordering::Release);
        r.lane(1)
    }

    /// Side `side`'s lane (0 or 1; 0 wins ties).
    pub fn lane(self: &Arc<Race>, side: usize) -> Lane {
        assert!(side < 2, "a race has two sides");
        Lane {
            race: self.clone(),
            me: side,
        }
    }

    /// The work at which each side finished (`None`: it has not).
    pub fn finished(&self) -> [Option<u64>; 2] {
        [0, 1].map(|k| Some(self.done[k].load(Ordering::Acquire)).filter(|&d| d != u64::MAX))
    }

    /// The winner so far: the side that finished with less work (side 0 on a tie).
    pub fn winner(&self) -> Option<usize> {
        match self.finished() {
            [Some(a), Some(b)] => Some(usize::from(b < a)),
            [Some(_), None] => Some(0),
            [None, Some(_)] => Some(1),
            [None, None] => None,
        }
    }
}

/// One side's place in a [`Race`].
#[derive(Debug, Clone)]
pub struct Lane {
    race: Arc<Race>,
    me: usize,
}

impl Lane {
    /// Counts `units` of work done.
    pub fn spend(&self, units: u64) {
        self.race.work[self.me].fetch_add(units, Ordering::AcqRel);
    }

    /// The work done so far.
    pub fn work(&self) -> u64 {
        self.race.work[self.me].load(Ordering::Acquire)
    }

    /// This side has its answer, at the work done so far (once: a later call changes
    /// nothing).
    pub fn finish(&self) {
        let _ = self.race.done[self.me].compare_exchange(
            u64::MAX,
            self.work(),
            Ordering::AcqRel,
            Ordering::Acquire,
        );
    }

    /// Whether this side has nothing more to do: it finished, or it lost.
    pub fn over(&self) -> bool {
        self.race.done[self.me].load(Ordering::Acquire) != u64::MAX || self.lost()
    }

    /// Whether the other side finished with less work than this one has done (or as much,
    /// when the other side wins ties): whatever this side finds now, it would lose.
    pub fn lost(&self) -> bool {
        let other = 1 - self.me;
        let theirs = self.race.done[other].load(Ordering::Acquire);
        if theirs == u64::MAX {
            return false;
        }
        let mine = self.work();
        theirs < mine || (theirs == mine && other == 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_child_stops_with_its_parent_and_not_the_reverse() {
        let parent = Stop::never();
        let child = parent.child();
        child.cancel();
        assert_eq!(child.reason(), Some(Reason::Cancelled));
        assert_eq!(parent.reason(), None);
        let other = parent.child();
        parent.cancel();
        assert_eq!(other.reason(), Some(Reason::Cancelled));
    }

    #[test]
    fn the_race_goes_to_the_least_work_not_the_first_on_the_clock() {
        let race = Race::new();
        let (a, b) = (race.lane(0), race.lane(1));
        b.spend(10);
        b.finish();
        // Side 0 is behind: it goes on, and wins if it finishes with less work.
        a.spend(9);
        assert!(!a.lost());
        a.finish();
        assert_eq!(race.winner(), Some(0));
        let race = Race::new();
        let (a, b) = (race.lane(0), race.lane(1));
        a.spend(5);
        a.finish();
        b.spend(5);
        // A tie goes to side 0.
        assert!(b.lost());
        b.spend(1);
        assert!(b.lost());
        assert_eq!(race.winner(), Some(0));
        let race = Race::new();
        let (a, b) = (race.lane(0), race.lane(1));
        b.spend(5);
        b.finish();
        a.spend(5);
        assert!(!a.lost(), "side 0 may still finish at a tie");
        a.spend(1);
        assert!(a.lost());
    }

    #[test]
    fn a_deadline_in_the_past_has_passed_and_none_never_does() {
        assert_eq!(Stop::within(Some(0.0)).reason(), Some(Reason::Deadline));
        assert_eq!(Stop::within(None).reason(), None);
        assert_eq!(Stop::within(Some(f64::NAN)).reason(), None);
        assert_eq!(Stop::within(Some(1e300)).reason(), None);
        assert_eq!(
            Stop::at(Some(Instant::now())).reason(),
            Some(Reason::Deadline)
        );
    }
}
