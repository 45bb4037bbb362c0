//! The `castl` command line: argument parsing, file loading, output and exit codes.
//!
//! Exit codes for the whole tool: 0 success, 1 a negative verdict (an invalid plan, no plan),
//! 2 bad input or usage.

/// `print!` for the CLI: a closed stdout (`castl ... | head`) ends the program quietly with
/// status 141, as Unix tools do, instead of a panic.
macro_rules! out {
    ($($t:tt)*) => { $crate::cli::emit(&format!($($t)*)) };
}
/// `eprint!` for the CLI: a closed stderr is ignored (the exit code still says how it went)
/// instead of a panic.
macro_rules! errout {
    ($($t:tt)*) => { $crate::cli::emit_err(&format!($($t)*)) };
}
macro_rules! errln {
    ($($t:tt)*) => { $crate::cli::emit_err(&format!("{}\n", format!($($t)*))) };
}
macro_rules! outln {
    ($($t:tt)*) => { $crate::cli::emit(&format!("{}\n", format!($($t)*))) };
}

mod bench;
mod check;
mod compile;
mod fmt;
mod generate;
mod plan;
mod run;
mod solve;
mod tamp;
mod translate;
mod validate;

use crate::diag::{self, FileId};
use crate::pipeline::Sources;
use clap::{Parser, Subcommand, ValueEnum};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit code: success.
pub const EXIT_OK: u8 = 0;
/// Exit code: a negative verdict (an invalid plan, no plan within the bound).
pub const EXIT_NEGATIVE: u8 = 1;
/// Exit code: bad input or usage.
pub const EXIT_BAD_INPUT: u8 = 2;

#[derive(Debug, Parser)]
#[command(
    name = "castl",
    version,
    about = "Compile task constraints for planning to solver input, and check plans.",
    long_about = "castl reads a PDDL domain and problem, a constraint spec and a scene, checks them, \
lowers them to solver input (SMT-LIB, PDDL3, classical PDDL), plans, and validates plans.\n\n\
Exit codes: 0 success, 1 a negative verdict (an invalid plan, no plan), 2 bad input or usage, \
3 an internal error (castl found a plan its own validator rejects; for `plan`, the planner's plan \
fails validation), 4 the external planner failed (`plan`), 5 the external planner ran out of time \
(`plan`), 130 interrupted (`plan`).",
    after_help = "Examples:\n  castl check domains/blocksworld/domain.pddl domains/blocksworld/p01.pddl\n  castl check domains/blocksworld/domain.pddl domains/blocksworld/p04.pddl --spec domains/blocksworld/specs/p04-impl.spec\n  castl fmt domains/blocksworld/domain.pddl\n\nThe constraint language: docs/constraints.md"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Format {
    /// Human-readable text; diagnostics rendered like rustc's.
    #[default]
    Text,
    /// One JSON object on stdout.
    Json,
}

#[derive(Debug, Subcommand)]
pub enum GenCommand {
    /// A BlocksWorld-on-tables problem and its scene (tables, block poses, colours) from a
    /// seed: DIR/domain.pddl, DIR/problem.pddl, DIR/scene.json.
    #[command(
        after_help = "Examples:\n  castl gen blocksworld --class 1 --seed 3 -o env1\n  \
castl gen blocksworld --tables 3 --blocks 10 --seed 7 -o env2\n\n\
Class 1 is 2 tables and 4-6 blocks, class 2 is 3 tables and 8-12 blocks (the CaStL paper's\n\
environments); --tables and --blocks override. The same arguments give the same bytes."
    )]
    Blocksworld {
        /// The number of tables (1 to 4).
        #[arg(long)]
        tables: Option<usize>,
        /// The number of blocks (1 to 40).
        #[arg(long)]
        blocks: Option<usize>,
        /// The environment class: 1 (2 tables, 4-6 blocks) or 2 (3 tables, 8-12 blocks).
        #[arg(long, value_parser = clap::value_parser!(u8).range(1..=2))]
        class: Option<u8>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// The directory to write into.
        #[arg(short, long)]
        output: PathBuf,
        /// Replace files of the same names that hold something else.
        #[arg(long)]
        force: bool,
    },
    /// A HouseChip problem and its map (rooms, locked doors, keys, obstacles) from a seed:
    /// DIR/domain.pddl, DIR/problem.pddl, DIR/scene.json.
    #[command(
        after_help = "Examples:\n  castl gen housechip --class 1 --seed 3 -o house1\n  \
castl gen housechip --rooms 10 --obstacles 2 --seed 7 -o house2\n\n\
Class 1 is 4-6 rooms with one blocking obstacle, class 2 is 8-12 rooms with two (the CaStL\n\
paper's environments); --rooms and --obstacles override. Obstacles stand behind doors the\n\
task can do without, so a shortest plan may fail in motion and a detour exists."
    )]
    Housechip {
        /// The number of rooms (2 to 30).
        #[arg(long)]
        rooms: Option<usize>,
        /// Wardrobes that block extra doors (extra doors are added for them when the draw gave
        /// too few).
        #[arg(long)]
        obstacles: Option<usize>,
        /// The environment class: 1 (4-6 rooms) or 2 (8-12 rooms).
        #[arg(long, value_parser = clap::value_parser!(u8).range(1..=2))]
        class: Option<u8>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// The directory to write into.
        #[arg(short, long)]
        output: PathBuf,
        /// Replace files of the same names that hold something else.
        #[arg(long)]
        force: bool,
    },
}

#[derive(Debug, Subcommand)]
pub enum TableCommand {
    /// Join the JSON Lines of several shards (`bench table --shard I/N --out DIR`) and print the table.
    Merge {
        /// The shards' result folders (each holding results.jsonl).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Write the joined results.jsonl and table.md here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Ground growing blocksworld tasks; ground and solve IPC and ICAPS-2021 constraint tasks.
    #[command(
        after_help = "Example:\n  python3 -m venv /tmp/fd && /tmp/fd/bin/pip install up-fast-downward\n  \
cargo run --release --features z3 -- bench solve --timeout 60 --python /tmp/fd/bin/python"
    )]
    Solve {
        /// The benchmark corpus (default: $CASTL_CORPUS or ../shared/corpus).
        #[arg(long)]
        corpus: Option<PathBuf>,
        /// Seconds per task and solver.
        #[arg(long, default_value_t = 60.0, value_parser = seconds)]
        timeout: f64,
        /// A Python interpreter with `pip install up-fast-downward`, to race Fast Downward.
        #[arg(long)]
        python: Option<String>,
        /// Madagascar's `M` binary (built by hand from Rintanen's sources), for the table
        /// of plans by time: castl's best plan at the moment Madagascar and lama-first
        /// give their first.
        #[arg(long)]
        madagascar: Option<PathBuf>,
    },
    /// Peak memory, whole processes side by side: `castl solve --satisficing --timeout`
    /// against Madagascar's first plan, on blocksworld, childsnack and constraint tasks.
    #[command(
        after_help = "Example:\n  cargo build --release && target/release/castl bench memory --madagascar /tmp/mada/M"
    )]
    Memory {
        /// The benchmark corpus (default: $CASTL_CORPUS or ../shared/corpus).
        #[arg(long)]
        corpus: Option<PathBuf>,
        /// Seconds per task and planner.
        #[arg(long, default_value_t = 10.0, value_parser = seconds)]
        timeout: f64,
        /// Madagascar's `M` binary (built by hand from Rintanen's sources).
        #[arg(long)]
        madagascar: Option<PathBuf>,
    },
    /// Ground growing blocksworld tasks with castl and, in the same run, with Fast Downward's
    /// translator (which grounds too): median times over several runs.
    #[command(
        after_help = "Example:\n  python3 -m venv /tmp/fd && /tmp/fd/bin/pip install up-fast-downward\n  \
cargo run --release -- bench ground --python /tmp/fd/bin/python"
    )]
    Ground {
        /// The benchmark corpus (default: $CASTL_CORPUS or ../shared/corpus).
        #[arg(long)]
        corpus: Option<PathBuf>,
        /// Runs per problem (the median is reported).
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// A Python interpreter with `pip install up-fast-downward`, to time FD's translator.
        #[arg(long)]
        python: Option<String>,
    },
    /// Compile the ICAPS-2021 constraint problems to classical PDDL with castl and with
    /// unified-planning's TrajectoryConstraintsRemover: time and output size.
    #[command(
        after_help = "Example:\n  python3 -m venv /tmp/up && /tmp/up/bin/pip install unified-planning==1.3.0\n  \
cargo run --release -- bench compile --python /tmp/up/bin/python"
    )]
    Compile {
        /// The benchmark corpus (default: $CASTL_CORPUS or ../shared/corpus).
        #[arg(long)]
        corpus: Option<PathBuf>,
        /// A Python interpreter with `pip install unified-planning`.
        #[arg(long)]
        python: Option<String>,
    },
    /// The front end (`check`) on growing generated inputs: time per item and growth, and
    /// Fast Downward's translator on the same PDDL.
    #[command(
        after_help = "Example:\n  cargo run --release -- bench frontend --python /tmp/fd/bin/python"
    )]
    Frontend {
        /// Runs per size (the median is reported).
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// A Python interpreter with `pip install up-fast-downward`, to time FD's parser.
        #[arg(long)]
        python: Option<String>,
    },
    /// The paper's evaluation: task suites with ground truth (domains/*/tasks), solved per trial; Table I.
    #[command(
        after_help = "Examples:\n  cargo run --release -- bench table --mode oracle --out results/\n  \
castl bench table --domains kt --classes 1 --trials 1\n  \
castl bench table --shard 1/4 --out shard1/   (then: castl bench table merge shard1 shard2 shard3 shard4)"
    )]
    #[command(args_conflicts_with_subcommands = true)]
    Table {
        #[command(subcommand)]
        merge: Option<TableCommand>,
        #[command(flatten)]
        args: Box<bench::table::TableArgs>,
    },
    /// The TAMP loop's recall: BlocksWorld layouts feasible by construction (a random walk of
    /// arm steps, grounded in motion and passed by the independent check, sets the goal),
    /// the share the loop solves, with times and lemma counts, per class.
    #[command(
        after_help = "Example:\n  cargo run --release -- bench recall --layouts 20 --timeout 60"
    )]
    Recall {
        /// Classes: 1 (2 tables, 4-6 blocks), 2 (3 tables, 8-12 blocks).
        #[arg(long, num_args = 1.., default_values_t = [1u8, 2])]
        classes: Vec<u8>,
        /// Layouts per class (seeds 1..=N).
        #[arg(long, default_value_t = 20)]
        layouts: u64,
        /// Seconds for the loop per layout.
        #[arg(long, default_value_t = 60.0, value_parser = seconds)]
        timeout: f64,
    },
    /// Motion planning: castl's RRT-Connect and collision checks against OMPL's RRTConnect
    /// with pybullet's, on the same generated scenes and queries; castl's TAMP loop per case.
    #[command(
        after_help = "Example:\n  python3 -m venv /tmp/mp && /tmp/mp/bin/pip install ompl pybullet\n  \
cargo run --release -- bench motion --python /tmp/mp/bin/python"
    )]
    Motion {
        /// Generated environments per class (seeds 1..=N).
        #[arg(long, default_value_t = 6)]
        seeds: u64,
        /// Runs per query (medians are reported).
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Seconds per query for the peer.
        #[arg(long, default_value_t = 10.0, value_parser = seconds)]
        timeout: f64,
        /// A Python interpreter with `pip install ompl pybullet`, to run the peer.
        #[arg(long)]
        python: Option<String>,
    },
    /// Validate the corpus's longest plans with castl and with unified-planning's validator.
    #[command(
        after_help = "Example:\n  python3 -m venv /tmp/up && /tmp/up/bin/pip install unified-planning\n  \
cargo run --release -- bench validate --python /tmp/up/bin/python"
    )]
    Validate {
        /// The benchmark corpus (default: $CASTL_CORPUS or ../shared/corpus).
        #[arg(long)]
        corpus: Option<PathBuf>,
        /// Runs per plan (the median is reported).
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// A Python interpreter with `unified-planning` installed, to time it too.
        #[arg(long)]
        python: Option<String>,
        /// VAL's `Validate` binary (built by hand from KCL-Planning/VAL), to time whole
        /// processes against it: castl's `validate` and VAL's on the same files.
        #[arg(long)]
        val: Option<PathBuf>,
    },
}

/// The task of `validate`, `solve` and `compile`: a domain, a problem, and optionally a
/// constraint spec and a scene.
#[derive(Debug, Clone, clap::Args)]
pub struct TaskArgs {
    /// The domain file.
    pub domain: PathBuf,
    /// The problem file.
    pub problem: PathBuf,
    /// A constraint spec (DSL or JSON); for `validate`, the plan must satisfy it too.
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// A scene: static attributes of the problem's objects (JSON).
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

impl TaskArgs {
    /// The files, as the pipeline takes them.
    pub fn inputs(&self) -> crate::pipeline::TaskInputs {
        crate::pipeline::TaskInputs::files(
            &self.domain,
            Some(&self.problem),
            self.spec.as_deref(),
            self.scene.as_deref(),
        )
    }
}

/// Loads, checks and grounds a task; on a mistake prints the diagnostics and gives the exit
/// code.
pub(crate) fn prepare(s: &mut Session, t: &TaskArgs) -> Result<crate::pipeline::Prepared, u8> {
    prepare_until(s, t, None)
}

/// [`prepare`] with grounding stopped at a deadline: then "no plan found" and exit 1, as when
/// the search runs out of time.
pub(crate) fn prepare_until(
    s: &mut Session,
    t: &TaskArgs,
    deadline: Option<std::time::Instant>,
) -> Result<crate::pipeline::Prepared, u8> {
    let stop = crate::stop::Stop::at(deadline);
    crate::pipeline::prepare_within(s, &t.inputs(), &stop).ok_or_else(|| grounding_failed(s))
}

/// Preparing a task failed: a time limit while grounding ("no plan found", exit 1), or
/// errors in the input (printed, exit 2).
pub(crate) fn grounding_failed(s: &mut Session) -> u8 {
    let timed_out = s
        .diags
        .sorted()
        .iter()
        .any(|d| d.code == diag::codes::TIME_LIMIT);
    if timed_out {
        errln!("no plan found: the time limit ran out while grounding (before any horizon)");
        EXIT_NEGATIVE
    } else {
        s.print_diagnostics();
        EXIT_BAD_INPUT
    }
}

/// Who found a plan: castl's own search (a rejection is a bug in castl) or an external
/// planner (a rejection is the planner's).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PlanFrom {
    Castl,
    Planner,
}

/// The end of every command that prints a plan castl found or was given: the plan passes
/// the independent validator (else exit 3, the failures on stderr under a headline that says
/// whose plan it was), then its text and `trailer` go to the file or stdout.
pub(crate) fn print_verified(
    s: &mut Session,
    p: &crate::pipeline::Prepared,
    actions: &[usize],
    trailer: &str,
    output: Option<&Path>,
    from: PlanFrom,
) -> u8 {
    match crate::pipeline::verify(p, actions) {
        Err(v) => print_rejected(&v, from),
        Ok(vp) => print_plan(s, &vp, trailer, output),
    }
}

/// Prints a plan the validator rejected, with every failure; the exit code is whose fault
/// it is.
pub(crate) fn print_rejected(v: &crate::validate::Verdict, from: PlanFrom) -> u8 {
    let (rejected, headline) = match from {
        PlanFrom::Castl => (
            solve::EXIT_INTERNAL,
            "internal error: castl found a plan that its own validator rejects; this is a bug in castl, please report it",
        ),
        PlanFrom::Planner => (
            plan::EXIT_INVALID_PLAN,
            "error: the planner's plan, mapped back, fails validation against the original task and constraints:",
        ),
    };
    errln!("{headline}");
    for f in &v.failures {
        match (f.step, &f.action) {
            (Some(i), Some(a)) => errln!("  step {i}, {a}: {}", f.message),
            (Some(i), None) => errln!("  step {i}: {}", f.message),
            _ => errln!("  end of plan: {}", f.message),
        }
    }
    rejected
}

/// Prints a validated plan with its trailer, to stdout or `output`.
pub(crate) fn print_plan(
    s: &mut Session,
    vp: &crate::pipeline::VerifiedPlan,
    trailer: &str,
    output: Option<&Path>,
) -> u8 {
    let text = format!("{}{trailer}", vp.text);
    if write_output(output, &text, s) {
        if output.is_some() {
            errln!("Plan valid: {} steps, cost {}", vp.verdict.steps, vp.cost);
        }
        EXIT_OK
    } else {
        s.print_diagnostics();
        EXIT_BAD_INPUT
    }
}

/// Compilation targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    /// SMT-LIB 2.6 (QF_UF), read by z3, cvc5 and yices.
    Smtlib,
    /// Classical PDDL with every constraint compiled away, for any classical planner.
    Pddl,
    /// PDDL3: the constraints in a `(:constraints ...)` section, implications in the domain.
    Pddl3,
}

/// The solver behind `castl solve`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// The SAT horizon search and castl's heuristic search (A* with LM-cut; with
    /// --satisficing, greedy search with h_FF) in two threads; the first answer wins.
    Portfolio,
    /// The horizon search on the embedded SAT solver (CaDiCaL), incremental under assumptions.
    Sat,
    /// The heuristic search alone, on the task with its constraints compiled to monitors.
    Search,
    /// The horizon search on Z3, in-process and incremental (cargo feature `z3`).
    Z3,
}

/// What a parallel step may hold (`castl solve --parallel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Parallel {
    /// ∀-step: pairwise non-interfering actions, valid in every order.
    Forall,
    /// ∃-step: actions valid in one fixed order (more actions per step).
    Exists,
}

/// How the SAT search visits horizons (`castl solve --horizons`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Horizons {
    /// One after the other, from the lower bound.
    Linear,
    /// Twenty at once, five apart, sharing the solver (Rintanen's algorithm B).
    Interleaved,
}

/// The surface forms of a constraint spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SpecForm {
    Dsl,
    Json,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check a PDDL domain (and problem) and print a summary of what castl understood.
    #[command(
        after_help = "Examples:\n  castl check domains/blocksworld/domain.pddl domains/blocksworld/p01.pddl\n  \
castl check domain.pddl problem.pddl --format json\n  castl check both-in-one-file.pddl\n  \
castl check domains/blocksworld/domain.pddl domains/blocksworld/p04.pddl \\\n      --spec domains/blocksworld/specs/p04-impl-glob-attr.spec --scene domains/blocksworld/scene-p04.json\n\n\
Exit codes: 0 no errors (warnings allowed), 2 errors in the input."
    )]
    Check {
        /// The domain file (it may hold the problem too).
        domain: PathBuf,
        /// The problem file.
        problem: Option<PathBuf>,
        /// A constraint spec (DSL or JSON) to check against the problem.
        #[arg(long)]
        spec: Option<PathBuf>,
        /// A scene: static attributes of the problem's objects (JSON).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Also print the goal and each constraint in plain words (what the LLM front end's
        /// semantic check reads back).
        #[arg(long)]
        words: bool,
        /// Output format.
        #[arg(long, value_enum, default_value_t)]
        format: Format,
    },
    /// Validate a plan against a task, its PDDL3 constraints and a spec: `Plan valid` or the first failure.
    #[command(
        after_help = "Examples:\n  castl validate domains/blocksworld/domain.pddl domains/blocksworld/p01.pddl domains/blocksworld/p01.plan\n  \
castl validate domains/blocksworld/domain.pddl domains/blocksworld/p04.pddl domains/blocksworld/p04.plan \\\n      \
--spec domains/blocksworld/specs/p04-impl.spec --format json --all\n\n\
Plans: one `(action arg ...)` per line, `;` comments, or `TIME: (action ...) [DUR]` lines.\n\
Exit codes: 0 valid, 1 invalid, 2 bad input (an unknown action or object, a malformed line)."
    )]
    Validate {
        #[command(flatten)]
        task: TaskArgs,
        /// The plan file.
        plan: PathBuf,
        /// Report every failure, not only the first.
        #[arg(long)]
        all: bool,
        /// Output format.
        #[arg(long, value_enum, default_value_t)]
        format: Format,
    },
    /// Find the shortest plan that satisfies the goal and every constraint (bounded planning).
    #[command(
        after_help = "Examples:\n  castl solve domains/blocksworld/domain.pddl domains/blocksworld/p04.pddl\n  \
castl solve domains/blocksworld/domain.pddl domains/blocksworld/p04.pddl \\\n      \
--spec domains/blocksworld/specs/p04-impl-glob.spec --max-horizon 30 -o plan.txt\n  \
castl solve domains/blocksworld/domain.pddl domains/blocksworld/p10.pddl --parallel\n  \
castl solve domains/blocksworld/domain.pddl domains/blocksworld/p10.pddl --satisficing --timeout 10\n\n\
Prints the plan in IPC format with `; cost = N`, after validating it. With no plan up to the\n\
bound it says whether the goal alone is reachable and which constraints rule every plan out.\n\
By default two searches run side by side (--backend portfolio): SAT over growing horizons and\n\
A* with LM-cut on the task with its constraints compiled to monitors; the trailer says which\n\
answered. --satisficing takes any plan first (greedy search with h_FF; ∃-step SAT over\n\
interleaved horizons), shortened by action elimination, then,\n\
with --timeout, shorter ones until time runs out, each announced on stderr as it comes.\n\
Exit codes: 0 plan, 1 no plan (or time out), 2 bad input, 3 an internal error."
    )]
    Solve {
        #[command(flatten)]
        task: TaskArgs,
        /// Who searches: SAT and heuristic search side by side, or one of them.
        #[arg(long, value_enum, default_value_t = Backend::Portfolio)]
        backend: Backend,
        /// Any plan, not the shortest: the first one found, then (with --timeout) shorter
        /// ones while time remains. The SAT side looks for ∃-step parallel plans over
        /// interleaved horizons; every plan is shortened by greedy action elimination.
        #[arg(long)]
        satisficing: bool,
        /// Parallel plans: several actions per step, fewer horizons on long plans; printed
        /// as a sequential plan. Alone: the fewest parallel steps (not the fewest actions).
        /// With --satisficing: what the SAT side's steps may hold (default exists).
        #[arg(long, value_enum, num_args = 0..=1, require_equals = true, default_missing_value = "forall")]
        parallel: Option<Parallel>,
        /// How the SAT side visits horizons when any plan will do (default interleaved).
        #[arg(long, value_enum, requires = "satisficing")]
        horizons: Option<Horizons>,
        /// Do not break the symmetry of interchangeable objects (on by default when the
        /// shortest plan is asked for; it changes no horizon's answer, only how fast a
        /// horizon without a plan is refuted; --satisficing goes without, as it slows
        /// finding plans).
        #[arg(long)]
        no_symmetry: bool,
        /// The longest plan to look for, in steps (default: 40 without --timeout or
        /// --satisficing; with either, no bound but the time).
        #[arg(long)]
        max_horizon: Option<usize>,
        /// Give up after this many seconds.
        #[arg(long, value_parser = seconds)]
        timeout: Option<f64>,
        /// The two sides of the portfolio race by work, not by the clock: the same input
        /// gives the same plan whatever the machine's load (it may take longer: the faster
        /// side waits for the slower to pass its work). Without it, past the head start the
        /// first answer wins.
        #[arg(long)]
        deterministic: bool,
        /// Write the plan to this file instead of stdout.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Write solver input: the bounded-planning encoding as SMT-LIB 2.6.
    #[command(
        after_help = "Examples:\n  castl compile domains/blocksworld/domain.pddl domains/blocksworld/p01.pddl --target smtlib --horizon 6 -o p01.smt2\n  \
castl compile domains/blocksworld/domain.pddl domains/blocksworld/p01.pddl --target smtlib --horizon 6 --incremental\n\n\
--horizon N means N steps (states 0..N, at most one action per step): satisfiable exactly when\n\
a plan of at most N actions exists. --incremental checks every horizon 0..N in one script.\n\
--target pddl writes DIR/domain.pddl and DIR/problem.pddl (-o DIR): the task with its\n\
constraints compiled away, solvable by any classical planner; every plan of it satisfies them.\n\
--target pddl3 writes the same pair with the constraints as PDDL3 (:constraints).\n\
Exit codes: 0 written, 2 bad input (or a constraint the target cannot express)."
    )]
    Compile {
        #[command(flatten)]
        task: TaskArgs,
        /// What to write.
        #[arg(long, value_enum)]
        target: Target,
        /// The number of steps (smtlib).
        #[arg(long, required_if_eq("target", "smtlib"))]
        horizon: Option<usize>,
        /// Check every horizon 0..N in one script (smtlib).
        #[arg(long)]
        incremental: bool,
        /// Compile conditional effects out too, for planners without them (pddl): one action
        /// per combination of an action's effect conditions, 2^k for k conditions.
        #[arg(long)]
        no_conditional_effects: bool,
        /// Print every action ground (pddl), as 0-ary actions named after the ground actions,
        /// instead of keeping the schemas the constraints leave alone as the domain wrote them.
        #[arg(long)]
        ground: bool,
        /// Write to this file (smtlib; default stdout) or into this directory (pddl).
        #[arg(short, long, required_if_eq_any([("target", "pddl"), ("target", "pddl3")]))]
        output: Option<PathBuf>,
    },
    /// Plan with an external classical planner: compile the constraints away, run it, map its
    /// plan back and validate it against the original task and constraints.
    #[command(
        after_help = "Examples:\n  castl plan domains/blocksworld/domain.pddl domains/blocksworld/p04.pddl \\\n      \
--spec domains/blocksworld/specs/p04-impl-glob.spec --planner fd\n  \
castl plan D P --spec S --planner 'my-planner {domain} {problem} {plan}'\n\n\
--planner fd runs Fast Downward from `pip install up-fast-downward` (with --python PY, default\n\
python3), lama-first unless --planner-args says otherwise. Any other command has {domain},\n\
{problem} and {plan} replaced by paths in a temporary directory (kept with --keep).\n\
Exit codes: 0 plan (validated), 1 no plan (the planner proved there is none), 2 bad input,\n\
3 the planner's plan fails validation, 4 the planner crashed or gave no answer, 5 time out."
    )]
    Plan {
        #[command(flatten)]
        task: TaskArgs,
        /// `fd` (Fast Downward), or a command with {domain}, {problem}, {plan}.
        #[arg(long)]
        planner: String,
        /// Arguments for the fd preset, instead of `--alias lama-first`.
        #[arg(long, allow_hyphen_values = true)]
        planner_args: Option<String>,
        /// The Python with up-fast-downward, for --planner fd.
        #[arg(long, default_value = "python3")]
        python: String,
        /// Give the planner this many seconds.
        #[arg(long, value_parser = seconds)]
        timeout: Option<f64>,
        /// Keep the temporary directory (its path goes to stderr).
        #[arg(long)]
        keep: bool,
        /// Give the planner the task ground (every action 0-ary), as `compile --ground` writes it.
        #[arg(long)]
        ground: bool,
        /// Write the plan to this file instead of stdout.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Task and motion planning: solve the task with its constraints, ground every step in
    /// Panda arm motions, and turn motion failures into lemmas for the task planner.
    #[command(
        after_help = "Examples:\n  castl tamp domains/blocksworld-tables/domain.pddl domains/blocksworld-tables/fig1.pddl \\\n      \
--scene domains/blocksworld-tables/fig1.json --spec domains/blocksworld-tables/fig1.spec\n  \
castl tamp D P --scene S --spec C --format json --out run/\n\n\
Prints the plan (IPC format) and `;` lines: counts, times and each lemma with its cause.\n\
--out DIR writes trajectory.json (joint waypoints per step) and SVG pictures: a top view and a\n\
side view per table for each step with the gripper's path and the arm at the grasp, and one\n\
per lemma with the blocked grasp marked.\n\
Exit codes: 0 plan with checked motions, 1 infeasible (constraints and sound lemmas rule out\n\
every plan up to the bound), 5 not found within the limits (heuristic lemmas named), 2 bad\n\
input, 3 an internal error (a plan or motion castl's own checks reject)."
    )]
    Tamp {
        #[command(flatten)]
        task: TaskArgs,
        /// The seed of every random draw (sampling, IK restarts, RRT-Connect).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Give up after this many seconds (the CaStL paper's limit is 60).
        #[arg(long, value_parser = seconds, default_value_t = 60.0)]
        timeout: f64,
        /// Motion attempts with fresh seeds before a sampling failure becomes a lemma.
        #[arg(long, default_value_t = 2)]
        retries: usize,
        /// The longest task plan to try, in steps.
        #[arg(long, default_value_t = 60)]
        max_horizon: usize,
        /// Output format.
        #[arg(long, value_enum, default_value_t)]
        format: Format,
        /// Write trajectories (JSON) and pictures (SVG) into this directory.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Translate a task in natural language into a checked PDDL goal and constraint spec with
    /// an OpenAI-compatible LLM (stages: resolve, classify, goal, translate; castl's diagnostics
    /// go back to the model until the result checks).
    #[command(
        after_help = "Examples:\n  OPENAI_API_KEY=... castl translate domains/housechip/domain.pddl domains/housechip/house1.pddl \\\n      \
--scene domains/housechip/house1.json --task \"Visit the bedrooms, room1 first. Never enter the kitchen.\"\n  \
CASTL_LLM_BASE_URL=http://localhost:11434/v1 CASTL_LLM_MODEL=llama3 castl translate D P --scene S --task \"...\"\n  \
castl translate D P --scene S --task \"...\" --record run/   (then --replay run/ answers offline)\n\n\
The server, model and key come from CASTL_LLM_BASE_URL, CASTL_LLM_MODEL and OPENAI_API_KEY\n\
(--base-url and --model override); the key is never printed or recorded. Examples for the\n\
prompts come from the domain's examples/ folder (--examples DIR).\n\
Exit codes: 0 translated and checked, 1 the model gave nothing checkable within --attempts,\n\
2 bad input, 4 the LLM server could not be used."
    )]
    Translate {
        #[command(flatten)]
        args: translate::TranslateArgs,
    },
    /// Translate a task in natural language (as `translate` does), then solve it (with motion
    /// where the domain has it: `tamp`), validate the plan, and report each part's cost.
    #[command(
        after_help = "Example:\n  castl run domains/blocksworld-tables/domain.pddl domains/blocksworld-tables/fig1.pddl \\\n      \
--scene domains/blocksworld-tables/fig1.json --task \"Move the red block to another table. Do not move the orange blocks.\"\n\n\
Exit codes: 0 a plan (validated; with motion, checked), 1 no plan or nothing checkable from the\n\
model, 2 bad input, 3 an internal error, 4 the LLM server could not be used."
    )]
    Run {
        #[command(flatten)]
        args: translate::TranslateArgs,
        /// The seed of motion planning.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Seconds for solving (and motion).
        #[arg(long, value_parser = seconds, default_value_t = 60.0)]
        timeout: f64,
    },
    /// Print a JSON Schema of the constraint JSON for one task: its predicates and actions with
    /// their arities, its objects per type, its scene's attributes (for structured LLM output).
    #[command(
        after_help = "Example:\n  castl schema domains/blocksworld/domain.pddl domains/blocksworld/p04.pddl --scene domains/blocksworld/scene-p04.json"
    )]
    Schema {
        /// The domain file.
        domain: PathBuf,
        /// The problem file.
        problem: PathBuf,
        /// The scene (attributes).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Write the schema to this file.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Explain a diagnostic code (`castl explain E0105`), or list them all.
    Explain {
        /// The code, such as E0105 or W0202; none lists every code.
        code: Option<String>,
    },
    /// Benchmarks: time castl against a peer on the same files, in one run.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Generate environments (problems with their scenes).
    #[command(subcommand)]
    Gen(GenCommand),
    /// Print a PDDL file or a constraint spec in canonical form; convert specs between DSL and JSON.
    #[command(
        after_help = "Examples:\n  castl fmt domains/blocksworld/domain.pddl\n  \
castl fmt domains/blocksworld/p01.pddl --domain domains/blocksworld/domain.pddl\n  \
castl fmt domains/blocksworld/specs/p04-impl.spec --to json\n\n\
A problem is read against its domain, so a problem file alone needs --domain. A spec is\n\
converted as written (no domain needed); check it with `castl check ... --spec`.\n\
Exit codes: 0 printed, 2 errors in the input."
    )]
    Fmt {
        /// The file to print: a domain, a problem (with --domain), both in one file, or a spec.
        file: PathBuf,
        /// Print a spec in this form (by default, in its own form).
        #[arg(long, value_enum)]
        to: Option<SpecForm>,
        /// The domain a problem file belongs to.
        #[arg(long)]
        domain: Option<PathBuf>,
        /// Write to this file instead of stdout.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

/// A number of seconds for `--timeout`: finite, not negative, at most 10^9 (31 years).
fn seconds(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds (write e.g. 30 or 2.5)"))?;
    if !x.is_finite() || !(0.0..=1e9).contains(&x) {
        return Err(format!(
            "`{s}` is not a time limit castl can keep: give 0 to 1000000000 seconds, or leave --timeout out for no limit"
        ));
    }
    Ok(x)
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() {
                EXIT_BAD_INPUT
            } else {
                EXIT_OK
            });
        }
    };
    ExitCode::from(run(cli))
}

/// `castl explain [CODE]`.
fn explain(code: Option<&str>) -> u8 {
    use crate::diag::codes::ALL;
    let Some(want) = code else {
        for (c, what) in ALL {
            outln!("{c}  {what}");
        }
        return EXIT_OK;
    };
    let want = want.trim().to_ascii_uppercase();
    match ALL.iter().find(|(c, _)| c.as_str() == want) {
        Some((c, what)) => {
            let kind = if c.as_str().starts_with('W') {
                "warning"
            } else {
                "error"
            };
            outln!("{c} ({kind}): {what}.");
            if let Some(fix) = c.fix() {
                outln!("\nWhat fixes it: {fix}.");
            }
            let area = match &c.as_str()[1..3] {
                "00" => "PDDL syntax",
                "01" => "PDDL meaning (names, types, arities)",
                "02" => "constraint specs and scenes (docs/constraints.md)",
                "03" => "plan files",
                _ => "input and output",
            };
            outln!(
                "\nArea: {area}. `castl check --format json` gives every diagnostic with its code, place and help."
            );
            EXIT_OK
        }
        None => {
            let codes: Vec<&str> = ALL.iter().map(|(c, _)| c.as_str()).collect();
            let dym = diag::did_you_mean(&want, codes.iter().copied())
                .map(|s| format!("{s} "))
                .unwrap_or_default();
            errln!(
                "error: `{want}` is not a castl diagnostic code\n  = help: {dym}`castl explain` lists them all"
            );
            EXIT_BAD_INPUT
        }
    }
}

/// Runs a parsed command; returns the exit code.
pub fn run(cli: Cli) -> u8 {
    match cli.command {
        Command::Check {
            domain,
            problem,
            spec,
            scene,
            words,
            format,
        } => check::run(
            &domain,
            problem.as_deref(),
            spec.as_deref(),
            scene.as_deref(),
            words,
            format,
        ),
        Command::Validate {
            task,
            plan,
            all,
            format,
        } => validate::run(&task, &plan, format, all),
        Command::Gen(GenCommand::Blocksworld {
            tables,
            blocks,
            class,
            seed,
            output,
            force,
        }) => generate::blocksworld(tables, blocks, class, seed, &output, force),
        Command::Gen(GenCommand::Housechip {
            rooms,
            obstacles,
            class,
            seed,
            output,
            force,
        }) => generate::housechip(rooms, obstacles, class, seed, &output, force),
        Command::Run {
            args,
            seed,
            timeout,
        } => run::run(&args, seed, timeout),
        Command::Translate { args } => translate::run(&args),
        Command::Tamp {
            task,
            seed,
            timeout,
            retries,
            max_horizon,
            format,
            out,
        } => tamp::run(
            &task,
            &tamp::TampArgs {
                seed,
                timeout: Some(timeout),
                retries,
                max_horizon,
                format,
                out,
            },
        ),
        Command::Solve {
            task,
            backend,
            satisficing,
            parallel,
            horizons,
            no_symmetry,
            max_horizon,
            timeout,
            deterministic,
            output,
        } => solve::run(
            &task,
            solve::SolveOptions {
                engine: match backend {
                    Backend::Portfolio => crate::solve::Engine::Portfolio,
                    Backend::Sat => crate::solve::Engine::Bounded(crate::solve::Backend::Sat),
                    Backend::Search => crate::solve::Engine::Heuristic,
                    Backend::Z3 => crate::solve::Engine::Bounded(crate::solve::Backend::Z3),
                },
                satisficing,
                parallel: parallel.map(|p| match p {
                    Parallel::Forall => crate::solve::Semantics::ForallStep,
                    Parallel::Exists => crate::solve::Semantics::ExistsStep,
                }),
                horizons: horizons.map(|h| match h {
                    Horizons::Linear => crate::solve::Schedule::Linear,
                    Horizons::Interleaved => crate::solve::Schedule::Interleaved,
                }),
                symmetry: !no_symmetry,
                max_horizon,
                timeout,
                deterministic,
            },
            output.as_deref(),
        ),
        Command::Compile {
            target: Target::Pddl | Target::Pddl3,
            horizon,
            incremental,
            ..
        } if horizon.is_some() || incremental => {
            errln!(
                "error: --horizon and --incremental are for --target smtlib; the PDDL targets have no horizon"
            );
            EXIT_BAD_INPUT
        }
        Command::Compile {
            target: Target::Smtlib | Target::Pddl3,
            no_conditional_effects: true,
            ..
        } => {
            errln!("error: --no-conditional-effects is for --target pddl");
            EXIT_BAD_INPUT
        }
        Command::Compile {
            target: Target::Smtlib | Target::Pddl3,
            ground: true,
            ..
        } => {
            errln!("error: --ground is for --target pddl");
            EXIT_BAD_INPUT
        }
        Command::Compile {
            task,
            target: Target::Smtlib,
            horizon,
            incremental,
            output,
            ..
        } => compile::run_smtlib(
            &task,
            compile::Options {
                horizon: horizon.unwrap_or(0),
                incremental,
            },
            output.as_deref(),
        ),
        Command::Compile {
            task,
            target: Target::Pddl,
            no_conditional_effects,
            ground,
            output,
            ..
        } => compile::run_pddl(
            &task,
            crate::back::classical::Options {
                no_conditional_effects,
                ground,
            },
            output.as_deref().unwrap_or(Path::new(".")),
        ),
        Command::Compile {
            task,
            target: Target::Pddl3,
            output,
            ..
        } => compile::run_pddl3(&task, output.as_deref().unwrap_or(Path::new("."))),
        Command::Plan {
            task,
            planner,
            planner_args,
            python,
            timeout,
            keep,
            ground,
            output,
        } => plan::run(
            &task,
            &plan::PlanOptions {
                planner,
                planner_args,
                python,
                timeout,
                keep,
                ground,
            },
            output.as_deref(),
        ),
        Command::Bench(BenchCommand::Solve {
            corpus,
            timeout,
            python,
            madagascar,
        }) => bench::run_solve(
            &corpus_dir(corpus),
            timeout,
            python.as_deref(),
            madagascar.as_deref(),
        ),
        Command::Bench(BenchCommand::Memory {
            corpus,
            timeout,
            madagascar,
        }) => bench::run_memory(&corpus_dir(corpus), timeout, madagascar.as_deref()),
        Command::Bench(BenchCommand::Ground {
            corpus,
            runs,
            python,
        }) => bench::run_ground(&corpus_dir(corpus), runs, python.as_deref()),
        Command::Bench(BenchCommand::Table { merge: None, args }) => bench::table::run(&args),
        Command::Bench(BenchCommand::Table {
            merge: Some(TableCommand::Merge { dirs, out }),
            ..
        }) => bench::table::merge(&dirs, out.as_deref()),
        Command::Bench(BenchCommand::Recall {
            classes,
            layouts,
            timeout,
        }) => bench::recall::run(&classes, layouts, timeout),
        Command::Bench(BenchCommand::Motion {
            seeds,
            runs,
            timeout,
            python,
        }) => bench::run_motion(seeds, runs, timeout, python.as_deref()),
        Command::Bench(BenchCommand::Frontend { runs, python }) => {
            bench::run_frontend(runs, python.as_deref())
        }
        Command::Bench(BenchCommand::Compile { corpus, python }) => {
            bench::run_compile(&corpus_dir(corpus), python.as_deref())
        }
        Command::Bench(BenchCommand::Validate {
            corpus,
            runs,
            python,
            val,
        }) => bench::run(&corpus_dir(corpus), runs, python.as_deref(), val.as_deref()),
        Command::Fmt {
            file,
            to,
            domain,
            output,
        } => fmt::run(&file, to, domain.as_deref(), output.as_deref()),
        Command::Explain { code } => explain(code.as_deref()),
        Command::Schema {
            domain,
            problem,
            scene,
            output,
        } => check::schema(&domain, &problem, scene.as_deref(), output.as_deref()),
    }
}

/// The sources of one run (see [`crate::pipeline::Sources`]), and their printing.
#[derive(Debug, Default)]
pub struct Session {
    pub src: Sources,
}

impl std::ops::Deref for Session {
    type Target = Sources;
    fn deref(&self) -> &Sources {
        &self.src
    }
}

impl std::ops::DerefMut for Session {
    fn deref_mut(&mut self) -> &mut Sources {
        &mut self.src
    }
}

impl Session {
    pub fn new() -> Self {
        Self::default()
    }

    /// Reads a file into the source map; an unreadable file is an E0901 diagnostic.
    pub fn load(&mut self, path: &Path) -> Option<FileId> {
        self.src.load_path(path)
    }

    /// Writes the diagnostics to stderr as text (colour only on a terminal, never with NO_COLOR).
    pub fn print_diagnostics(&mut self) {
        self.diags.coalesce();
        if self.diags.is_empty() {
            return;
        }
        let color = std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
        errout!("{}", diag::render_text(&self.map, &self.diags, color));
    }

    pub fn diagnostics_json(&mut self) -> serde_json::Value {
        self.diags.coalesce();
        diag::render_json(&self.map, &self.diags)
    }
}

/// Writes to stderr, ignoring a closed one; see [`errln!`].
pub fn emit_err(text: &str) {
    use std::io::Write;
    let mut e = std::io::stderr().lock();
    let _ = e.write_all(text.as_bytes()).and_then(|()| e.flush());
}

/// Writes to stdout; see [`out!`].
pub fn emit(text: &str) {
    use std::io::Write;
    let mut o = std::io::stdout().lock();
    if let Err(e) = o.write_all(text.as_bytes()).and_then(|()| o.flush())
        && e.kind() == std::io::ErrorKind::BrokenPipe
    {
        std::process::exit(141);
    }
}

pub use crate::pipeline::display_path;

/// The end of a command that prints one text: the diagnostics so far, then the text to a file
/// or stdout; exit 0, or 2 when it cannot be written.
pub fn finish(mut s: Session, output: Option<&Path>, text: &str) -> u8 {
    s.print_diagnostics();
    if write_output(output, text, &mut s) {
        EXIT_OK
    } else {
        s.print_diagnostics();
        EXIT_BAD_INPUT
    }
}

/// The benchmark corpus: the one given, else `$CASTL_CORPUS`, else `../shared/corpus`.
fn corpus_dir(given: Option<PathBuf>) -> PathBuf {
    given
        .or_else(|| std::env::var_os("CASTL_CORPUS").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("../shared/corpus"))
}

/// Writes files all or none, never over an input (`pipeline::output`); a failure is a
/// diagnostic in the session.
pub fn write_files(files: &[(PathBuf, &str)], session: &mut Session) -> bool {
    let inputs = session.paths.clone();
    match crate::pipeline::output::write_all(files, &inputs) {
        Ok(()) => true,
        Err(d) => {
            session.diags.push(*d);
            false
        }
    }
}

/// Writes a string to a file or stdout.
pub fn write_output(path: Option<&Path>, text: &str, session: &mut Session) -> bool {
    match path {
        Some(p) => write_files(&[(p.to_path_buf(), text)], session),
        None => {
            out!("{text}");
            true
        }
    }
}
