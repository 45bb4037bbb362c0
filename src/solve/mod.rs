//! Planning's front door: [`solve`] takes a prepared task, a [`Request`] (what is wanted and
//! how) and a [`Stop`], and gives an [`Answer`]: a plan the independent validator accepted,
//! or why there is none. The command line, the evaluation, the benches and the LLM stage
//! call it and only print; the TAMP loop gets its incremental horizon search from
//! [`incremental`], behind the same policy.
//!
//! - [`horizon`]: the horizon search (SAT or Z3 over growing horizons in one incremental
//!   session; lemmas added between runs).
//! - [`portfolio`]: the horizon search and the heuristic search side by side, and how the
//!   two agree on an answer.

pub mod horizon;
pub mod portfolio;

pub use crate::encode::Semantics;
pub use horizon::{
    Backend, Event, HORIZON_SPACING, HorizonSearch, INTERLEAVED_HORIZONS,
    MAX_INTERLEAVED_ASSERTIONS, MAX_SLICE, NoBackend, Options, Outcome, SHARE, SLICE, SLICE_STEP,
    Schedule, outlet, shortest, slice_for, unsupported,
};
pub use portfolio::{
    Answered, Engine, HEAD_START_ACTIONS, HEAD_START_EVALUATIONS, Progress, Side, UNBOUNDED, Want,
    run,
};

use crate::diag::Diagnostic;
use crate::encode::Outlet;
use crate::ground::Grounded;
use crate::pipeline::{Prepared, VerifiedPlan};
use crate::stop::Stop;

/// The horizon bound when neither the request nor a time limit gives one, and only the
/// fewest steps will do.
pub const DEFAULT_MAX_HORIZON: usize = 40;

/// What is wanted and how: the whole policy of a solve, with its defaults here.
#[derive(Clone, Copy)]
pub struct Request<'a> {
    /// The fewest actions, any plan, or any plan then shorter ones until the time limit.
    pub want: Want,
    /// Who searches: both sides (the default), the horizon search alone, or the heuristic
    /// search alone.
    pub engine: Engine,
    /// Sequential steps, or parallel ones (∀-step, ∃-step).
    pub semantics: Semantics,
    /// How the horizon search visits horizons (`None`: linearly for the fewest steps,
    /// interleaved when any plan will do).
    pub schedule: Option<Schedule>,
    /// Break the symmetry of interchangeable objects.
    pub symmetry: bool,
    /// The longest plan to look for (`None`: [`DEFAULT_MAX_HORIZON`] for the fewest steps
    /// without a deadline; otherwise unbounded, the time being the bound).
    pub max_horizon: Option<usize>,
    /// Let work, not the clock, pick between the two sides after the head start
    /// ([`portfolio`]): the answer then does not depend on the machine's load, at the price
    /// of waiting for the slower side to pass the faster one's work. Off, the first answer
    /// wins.
    pub deterministic: bool,
    /// Told of each horizon checked, the symmetry classes and the lower bound.
    pub events: Option<&'a (dyn Fn(Event) + Sync)>,
    /// Told of each better plan of a satisficing run.
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
}

impl Default for Request<'_> {
    fn default() -> Self {
        Request {
            want: Want::Optimal,
            engine: Engine::Portfolio,
            semantics: Semantics::Sequential,
            schedule: None,
            symmetry: true,
            max_horizon: None,
            deterministic: false,
            events: None,
            progress: None,
        }
    }
}

impl std::fmt::Debug for Request<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Request")
            .field("want", &self.want)
            .field("engine", &self.engine)
            .field("semantics", &self.semantics)
            .field("schedule", &self.schedule)
            .field("symmetry", &self.symmetry)
            .field("max_horizon", &self.max_horizon)
            .field("deterministic", &self.deterministic)
            .finish_non_exhaustive()
    }
}

impl Request<'_> {
    /// The longest plan this request looks for under `stop`.
    pub fn bound(&self, stop: &Stop) -> usize {
        match (self.max_horizon, stop.deadline(), self.want) {
            (Some(m), _, _) => m,
            (None, Some(_), _) | (None, None, Want::AnyPlan | Want::Improving) => UNBOUNDED,
            (None, None, Want::Optimal) => DEFAULT_MAX_HORIZON,
        }
    }

    /// The horizon search's options under `stop`.
    pub fn options(&self, stop: &Stop) -> Options {
        Options {
            semantics: self.semantics,
            symmetry: self.symmetry,
            max_horizon: self.bound(stop),
            deadline: stop.deadline(),
            schedule: self.schedule,
        }
    }

    /// Whether the answer may depend on timing past the head start: not asked to be
    /// deterministic, or a run that improves its plan until the time limit.
    pub fn races(&self) -> bool {
        !self.deterministic || self.want == Want::Improving
    }
}

/// What a solve gives: a validated plan, or why there is none.
#[derive(Debug, Clone)]
pub struct Answer {
    /// The plan (ground action ids) or the reason there is none: no plan within the bound
    /// (with a core), none at all, or stopped (with how far the proof got).
    pub outcome: Outcome,
    /// The plan as the independent validator accepted it, when there is one.
    pub plan: Option<VerifiedPlan>,
    /// Who found the plan or the proof (`None`: nobody; the stop came first).
    pub by: Option<Side>,
    /// The heuristic search's counts, when it ran.
    pub search: Option<crate::search::Stats>,
    /// A satisficing plan is proved shortest in actions (the run ended on that proof).
    pub shortest: bool,
}

/// Why [`solve`] could not answer.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The request asks for what this build or this task cannot do.
    #[error("the request is not supported here")]
    Unsupported(Vec<Diagnostic>),
    /// This build has no Z3 backend.
    #[error(transparent)]
    NoBackend(#[from] NoBackend),
    /// castl found a plan its own validator rejects: a bug in castl.
    #[error("castl found a plan that its own validator rejects")]
    Rejected {
        actions: Vec<usize>,
        verdict: Box<crate::validate::Verdict>,
    },
}

/// Solves `p` as `req` asks within `stop`: the plan is validated by the independent
/// validator before it is returned.
pub fn solve(p: &Prepared, req: &Request, stop: &Stop) -> Result<Answer, SolveError> {
    let bad = unsupported_request(p, req);
    if !bad.is_empty() {
        return Err(SolveError::Unsupported(bad));
    }
    let a = portfolio::run(&p.grounded, req, stop)?;
    let plan = match &a.outcome {
        Outcome::Plan { actions, .. } => Some(crate::pipeline::verify(p, actions).map_err(
            |v| SolveError::Rejected {
                actions: actions.clone(),
                verdict: Box::new(v),
            },
        )?),
        _ => None,
    };
    Ok(Answer {
        outcome: a.outcome,
        plan,
        by: a.by,
        search: a.search,
        shortest: a.shortest,
    })
}

/// What `req` cannot do on `p`, as diagnostics: step-counting constraints with parallel
/// steps, and the fewest parallel steps from the heuristic search.
pub fn unsupported_request(p: &Prepared, req: &Request) -> Vec<Diagnostic> {
    let opts = Options {
        semantics: req.semantics,
        ..Options::default()
    };
    let mut bad = unsupported(&p.spec, &p.grounded, &opts);
    if req.engine == Engine::Heuristic && req.semantics.parallel() && req.want == Want::Optimal {
        bad.push(
            Diagnostic::error_nowhere(
                crate::diag::codes::UNSUPPORTED,
                "--backend search finds sequential plans: the fewest parallel steps are the SAT search's",
            )
            .with_help("drop --parallel, or use --backend sat"),
        );
    }
    bad
}

/// The horizon search that keeps its encoder between runs, for loops that add lemmas and
/// search again (the TAMP loop), primed as `req` asks under `stop`.
pub fn incremental<'g>(
    g: &'g Grounded,
    backend: Backend,
    req: &Request,
    stop: &Stop,
) -> Result<HorizonSearch<'g, Box<dyn Outlet>>, NoBackend> {
    let opts = req.options(stop);
    let o = outlet(backend, stop.deadline())?;
    let mut s = HorizonSearch::new(g, o, &opts, &mut |e| {
        if let Some(on) = req.events {
            on(e)
        }
    });
    s.set_stop(stop.clone());
    Ok(s)
}
