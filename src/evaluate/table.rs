//! The paper's evaluation: task suites with ground truth (`domains/<d>/tasks/*.json`), their
//! cases (suite × kind × trial), one record per trial, and Table I printed from the records.
//!
//! A suite names its environment (a bundled problem and scene, or a generator with a fixed
//! seed) and one task per constraint kind: the request in words and its ground truth, a PDDL
//! goal and a spec. BlocksWorld trials place the blocks anew (the same problem, new
//! positions), as the paper varies them; the other domains' trials repeat the environment
//! with a new motion seed.

use super::{Run, execute};
use crate::diag::Diagnostics;
use crate::generate::{self, Class, HouseParams, Params};
use crate::pipeline::{self, Input, Sources, TaskInputs};
use crate::stop::Stop;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The constraint kinds of Table I, in its column order.
pub const KINDS: &[(&str, &str)] = &[
    ("no", "No"),
    ("impl", "Impl"),
    ("glob", "Glob"),
    ("impl-glob", "Impl Glob"),
    ("impl-glob-attr", "Impl Glob Attr"),
];

/// A suite file.
#[derive(Debug, Clone, Deserialize)]
pub struct Suite {
    /// `BW 1`, `HC 2`, `KT 1`, ...
    pub suite: String,
    /// `bw`, `hc` or `kt`.
    pub domain: String,
    pub class: u8,
    pub env: Env,
    /// Place the blocks anew in each trial.
    #[serde(default)]
    pub vary_layout: bool,
    pub tasks: Vec<SuiteTask>,
    #[serde(skip)]
    pub dir: PathBuf,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Env {
    Generated {
        generate: String,
        class: u8,
        seed: u64,
    },
    Files {
        problem: PathBuf,
        scene: PathBuf,
    },
}

#[derive(Debug, Clone, Deserialize)]
pub struct SuiteTask {
    pub kind: String,
    /// The request, as a person would say it.
    pub task: String,
    /// The ground truth: the goal (a `(:goal ...)` form) and the spec (DSL, maybe empty).
    pub goal: String,
    pub spec: String,
}

/// Reads a suite file; the message says what is wrong and where.
pub fn load_suite(path: &Path) -> Result<Suite, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut s: Suite = serde_json::from_str(&text).map_err(|e| {
        format!(
            "{}:{}:{}: not a task suite: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    for t in &s.tasks {
        if !KINDS.iter().any(|(k, _)| *k == t.kind) {
            return Err(format!(
                "{}: unknown kind `{}` (the kinds are {})",
                path.display(),
                t.kind,
                KINDS.iter().map(|k| k.0).collect::<Vec<_>>().join(", ")
            ));
        }
    }
    s.dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    Ok(s)
}

/// One trial of one task, with its inputs as text.
#[derive(Debug, Clone)]
pub struct Case {
    /// `BW 1/impl/3`.
    pub id: String,
    pub suite: String,
    pub kind: String,
    pub trial: u64,
    pub task: String,
    pub domain: String,
    /// The problem with the ground-truth goal.
    pub problem: String,
    /// The environment's problem as generated (what the LLM front end is given).
    pub base_problem: String,
    pub scene: String,
    pub spec: String,
}

/// The environment of trial `trial`: domain, problem and scene texts.
fn environment(s: &Suite, trial: u64) -> Result<(String, String, String), String> {
    match &s.env {
        Env::Files { problem, scene } => {
            let read = |p: &Path| {
                std::fs::read_to_string(s.dir.join(p))
                    .map_err(|e| format!("{}: {e}", s.dir.join(p).display()))
            };
            Ok((
                read(Path::new("../domain.pddl"))?,
                read(problem)?,
                read(scene)?,
            ))
        }
        Env::Generated {
            generate: g,
            class,
            seed,
        } => {
            let out = match g.as_str() {
                "blocksworld" => {
                    let p = Params::of_class(Class(*class), *seed);
                    let t = if s.vary_layout { trial } else { 0 };
                    generate::blocksworld_trial(&p, t)
                }
                "housechip" => generate::housechip(&HouseParams::of_class(Class(*class), *seed)),
                other => {
                    return Err(format!(
                        "unknown generator `{other}` (blocksworld or housechip)"
                    ));
                }
            }
            .map_err(|e| e.to_string())?;
            Ok((out.domain.to_string(), out.problem, out.scene))
        }
    }
}

/// The suite's cases for trials `0..trials`, kinds in Table I's order.
pub fn cases(s: &Suite, trials: u64) -> Result<Vec<Case>, String> {
    let mut out = Vec::new();
    for (kind, _) in KINDS {
        for t in s.tasks.iter().filter(|t| t.kind == *kind) {
            for trial in 0..trials {
                let (domain, base_problem, scene) = environment(s, trial)?;
                let Some(problem) = crate::llm::translate::replace_goal(&base_problem, &t.goal)
                else {
                    return Err(format!("{}: the problem has no goal to replace", s.suite));
                };
                out.push(Case {
                    id: format!("{}/{}/{}", s.suite, t.kind, trial),
                    suite: s.suite.clone(),
                    kind: t.kind.clone(),
                    trial,
                    task: t.task.clone(),
                    domain,
                    problem,
                    base_problem,
                    scene,
                    spec: t.spec.clone(),
                });
            }
        }
    }
    Ok(out)
}

impl Case {
    pub fn inputs(&self) -> TaskInputs {
        TaskInputs {
            domain: Input::text("domain.pddl", self.domain.clone()),
            problem: Some(Input::text(
                format!("{} (trial {})", self.suite, self.trial),
                self.problem.clone(),
            )),
            spec: (!self.spec.trim().is_empty()).then(|| {
                Input::text(
                    format!("{} {}.spec", self.suite, self.kind),
                    self.spec.clone(),
                )
            }),
            scene: Some(Input::text("scene.json", self.scene.clone())),
        }
    }
}

/// One trial's result: a JSON Lines record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    pub case: String,
    pub suite: String,
    pub kind: String,
    pub trial: u64,
    pub method: String,
    /// A task plan that meets the ground truth was found.
    pub logic: Option<bool>,
    /// It was grounded in checked motions (null where the domain has no motion).
    pub motion: Option<bool>,
    /// Where it failed (`check`, `solve`, `motion`) and why.
    pub stage: Option<String>,
    pub reason: Option<String>,
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
    pub llm_seconds: f64,
    pub solver_seconds: f64,
    pub motion_seconds: f64,
    pub attempts: usize,
}

impl Record {
    /// A trial of `case` by `method` that has not succeeded (yet).
    pub fn new(case: &Case, method: &str) -> Record {
        Record {
            case: case.id.clone(),
            suite: case.suite.clone(),
            kind: case.kind.clone(),
            trial: case.trial,
            method: method.to_string(),
            logic: Some(false),
            motion: None,
            stage: None,
            reason: None,
            prompt_tokens: 0,
            completion_tokens: 0,
            llm_seconds: 0.0,
            solver_seconds: 0.0,
            motion_seconds: 0.0,
            attempts: 0,
        }
    }
}

/// Seconds to the microsecond: a grid path of HouseChip is checked in well under a
/// millisecond in a release build, which rounding to milliseconds recorded as no time.
fn micros(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// Oracle mode: the ground truth itself solved (with motion where the domain has it) and
/// validated: the pipeline's upper bound.
pub fn oracle(case: &Case, seed: u64, timeout: f64) -> Record {
    let mut rec = Record::new(case, "oracle");
    let mut src = Sources::new();
    let stop = Stop::within(Some(timeout));
    let Some(p) = pipeline::prepare_within(&mut src, &case.inputs(), &stop) else {
        rec.stage = Some("check".into());
        rec.reason = Some(first_error(&src));
        return rec;
    };
    let mut diags = Diagnostics::default();
    let seed = seed ^ case.trial.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    match execute(&p, seed, &stop, &mut diags) {
        Ok(r) => fill(&mut rec, &r),
        Err(e) => {
            rec.stage = Some("check".into());
            rec.reason = Some(e.to_string());
        }
    }
    rec
}

fn first_error(src: &Sources) -> String {
    src.diags
        .iter()
        .find(|d| d.is_error())
        .map(|d| format!("{}: {}", d.code, d.message))
        .unwrap_or_else(|| "the inputs do not load".into())
}

fn fill(rec: &mut Record, r: &Run) {
    rec.logic = Some(r.logic);
    rec.motion = r.motion.then_some(r.solved);
    rec.solver_seconds = micros(r.task_seconds);
    rec.motion_seconds = micros(r.motion_seconds);
    if !r.solved {
        rec.stage = Some(if r.logic { "motion" } else { "solve" }.into());
        rec.reason = r.failure.clone();
    }
}

/// The records' methods, in the order they first appear.
pub fn methods_of(records: &[Record]) -> Vec<&str> {
    let mut methods: Vec<&str> = Vec::new();
    for r in records {
        if !methods.contains(&r.method.as_str()) {
            methods.push(&r.method);
        }
    }
    methods
}

/// The share of successes as a percentage cell (`–` when nothing was measured).
fn share(vals: impl Iterator<Item = bool>) -> String {
    let (mut yes, mut n) = (0usize, 0usize);
    for v in vals {
        n += 1;
        yes += usize::from(v);
    }
    if n == 0 {
        "–".into()
    } else {
        format!("{:.0}%", 100.0 * yes as f64 / n as f64)
    }
}

/// Table I from the records: per suite and kind, the share of trials with a task plan
/// (Logic) and with checked motions (Motion), and the median solver time.
pub fn table_i(records: &[Record], suites: &[String]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| case | {} |",
        KINDS
            .iter()
            .map(|(_, k)| format!("{k} Logic | {k} Motion"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|---|{}", "---|".repeat(KINDS.len() * 2));
    for suite in suites {
        let mut row = format!("| {suite} |");
        for (kind, _) in KINDS {
            let rs: Vec<&Record> = records
                .iter()
                .filter(|r| &r.suite == suite && r.kind == *kind)
                .collect();
            let _ = write!(
                row,
                " {} | {} |",
                share(rs.iter().filter_map(|r| r.logic)),
                share(rs.iter().filter_map(|r| r.motion))
            );
        }
        let _ = writeln!(s, "{row}");
    }
    let n = records.len();
    let mut times: Vec<f64> = records
        .iter()
        .map(|r| r.solver_seconds + r.motion_seconds)
        .collect();
    times.sort_by(f64::total_cmp);
    let med = times.get(n / 2).copied().unwrap_or(0.0);
    let max = times.last().copied().unwrap_or(0.0);
    let _ = writeln!(
        s,
        "\n{n} trials; solver and motion time per trial: median {med:.3} s, longest {max:.3} s. \
         Logic: a task plan meeting the ground truth; Motion: every step grounded and checked \
         (– where the domain has no motion)."
    );
    s
}

/// The failures, one line each, for the table's notes.
pub fn failures(records: &[Record]) -> Vec<String> {
    records
        .iter()
        .filter(|r| r.logic != Some(true) || r.motion == Some(false))
        .map(|r| {
            format!(
                "{}: {} failed: {}",
                r.case,
                r.stage.as_deref().unwrap_or("?"),
                r.reason.as_deref().unwrap_or("")
            )
        })
        .collect()
}

/// Reads JSON Lines records (skipping blank lines); a broken line is an error naming it.
pub fn read_records(text: &str, name: &str) -> Result<Vec<Record>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str::<Record>(l)
                .map_err(|e| format!("{name}:{}: not a result record: {e}", i + 1))
        })
        .collect()
}

/// A record as one JSON line.
pub fn record_line(r: &Record) -> String {
    serde_json::to_string(r).unwrap_or_else(|_| Value::Null.to_string())
}

/// Live (or replayed) mode: the request translated by the LLM front end with `mode` (the
/// method), solved, and the plan judged against the ground truth, not against the spec the
/// model wrote: a plan that meets the model's spec but breaks the request is a logic failure.
/// How live trials run: the model, the method, the examples and the limits.
#[derive(Debug)]
pub struct Live<'a> {
    pub client: &'a crate::llm::client::Client,
    pub mode: crate::llm::translate::Mode,
    pub examples: &'a str,
    pub attempts: usize,
    pub seed: u64,
    pub timeout: f64,
}

pub fn live(case: &Case, how: &Live, record: Option<crate::llm::client::Recorder>) -> Record {
    let Live {
        client,
        mode,
        examples,
        attempts,
        seed,
        timeout,
    } = *how;
    use crate::llm::translate::{Request, TranslateError, translate};
    let mut rec = Record::new(case, mode.method());
    let domain = Input::text("domain.pddl", case.domain.clone());
    let problem = Input::text("problem.pddl", case.base_problem.clone());
    let scene = Input::text("scene.json", case.scene.clone());
    let req = Request {
        domain: &domain,
        problem: &problem,
        scene: Some(&scene),
        task: &case.task,
        examples,
        attempts,
        mode,
    };
    let t = match translate(client, &req, record) {
        Ok(t) => t,
        Err(e) => {
            rec.stage = Some("translate".into());
            rec.reason = Some(match &e {
                TranslateError::Stage { stage, why, .. } => {
                    format!("{stage}: {}", why.lines().next().unwrap_or(""))
                }
                other => other.to_string(),
            });
            return rec;
        }
    };
    rec.prompt_tokens = t.usage.prompt_tokens;
    rec.completion_tokens = t.usage.completion_tokens;
    rec.llm_seconds = micros(t.usage.latency.as_secs_f64());
    rec.attempts = t.stages.iter().map(|s| s.calls).sum();
    let stop = Stop::within(Some(timeout));
    let mut diags = Diagnostics::default();
    let seed = seed ^ case.trial.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    let run = if t.subproblems.is_empty() {
        let inputs = TaskInputs {
            domain: domain.clone(),
            problem: Some(Input::text("translated.pddl", t.problem.clone())),
            spec: (!t.spec.trim().is_empty())
                .then(|| Input::text("translated.spec", t.spec.clone())),
            scene: Some(scene.clone()),
        };
        let mut src = Sources::new();
        match pipeline::prepare_within(&mut src, &inputs, &stop) {
            Some(p) => execute(&p, seed, &stop, &mut diags),
            None => {
                rec.stage = Some("translate".into());
                rec.reason = Some(first_error(&src));
                return rec;
            }
        }
    } else {
        super::execute_subtasks(
            &domain,
            Some(&scene),
            &t.subproblems,
            &t.problem,
            seed,
            &stop,
            &mut diags,
        )
    };
    let r = match run {
        Ok(r) => r,
        Err(e) => {
            rec.stage = Some("solve".into());
            rec.reason = Some(e.to_string());
            return rec;
        }
    };
    fill(&mut rec, &r);
    // The judge: the plan against the ground truth.
    if r.logic {
        let mut src = Sources::new();
        let truth = pipeline::prepare(&mut src, &case.inputs());
        if !truth.is_some_and(|g| super::meets(&g, &r.plan)) {
            rec.logic = Some(false);
            rec.motion = rec.motion.map(|_| false);
            rec.stage = Some("judge".into());
            rec.reason = Some("the plan breaks the ground truth (goal or constraints)".into());
        }
    }
    rec
}

/// An SVG bar chart of success by constraint kind and method: for each kind, one bar per
/// method for Logic (solid) and one for Motion (light), averaged over the records' trials.
pub fn plot(records: &[Record]) -> String {
    let methods = methods_of(records);
    const COLOURS: &[&str] = &[
        "#3465a4", "#cc0000", "#4e9a06", "#c4a000", "#75507b", "#ce5c00",
    ];
    let (w, h, left, top, bottom) = (760.0, 320.0, 50.0, 30.0, 60.0);
    let group = (w - left - 20.0) / KINDS.len() as f64;
    let bars = (methods.len() * 2).max(1) as f64;
    let bw = (group - 16.0) / bars;
    let ph = h - top - bottom;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">"
    );
    let _ = writeln!(s, "<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
    let _ = writeln!(
        s,
        "<text x=\"{left}\" y=\"18\" font-size=\"13\">Success by constraint kind and method (solid: Logic, light: Motion)</text>"
    );
    for pct in [0, 25, 50, 75, 100] {
        let y = top + ph * (1.0 - pct as f64 / 100.0);
        let _ = writeln!(
            s,
            "<line x1=\"{left}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{pct}%</text>",
            w - 20.0,
            left - 4.0,
            y + 4.0
        );
    }
    for (g, (kind, label)) in KINDS.iter().enumerate() {
        let x0 = left + g as f64 * group + 8.0;
        for (mi, m) in methods.iter().enumerate() {
            let rs: Vec<&Record> = records
                .iter()
                .filter(|r| r.kind == *kind && r.method == *m)
                .collect();
            for (j, f) in [
                (&|r: &Record| r.logic) as &dyn Fn(&Record) -> Option<bool>,
                &|r: &Record| r.motion,
            ]
            .iter()
            .enumerate()
            {
                let vals: Vec<bool> = rs.iter().filter_map(|r| f(r)).collect();
                if vals.is_empty() {
                    continue;
                }
                let frac = vals.iter().filter(|v| **v).count() as f64 / vals.len() as f64;
                let x = x0 + (mi * 2 + j) as f64 * bw;
                let bh = ph * frac;
                let _ = writeln!(
                    s,
                    "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"{}\" fill-opacity=\"{}\"><title>{m} {label} {}: {:.0}%</title></rect>",
                    top + ph - bh,
                    (bw - 2.0).max(1.0),
                    COLOURS[mi % COLOURS.len()],
                    if j == 0 { "1" } else { "0.45" },
                    if j == 0 { "Logic" } else { "Motion" },
                    frac * 100.0
                );
            }
        }
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{label}</text>",
            x0 + (group - 16.0) / 2.0,
            top + ph + 16.0
        );
    }
    for (mi, m) in methods.iter().enumerate() {
        let x = left + mi as f64 * 150.0;
        let y = h - 18.0;
        let _ = writeln!(
            s,
            "<rect x=\"{x:.1}\" y=\"{:.1}\" width=\"12\" height=\"12\" fill=\"{}\"/><text x=\"{:.1}\" y=\"{y:.1}\">{m}</text>",
            y - 10.0,
            COLOURS[mi % COLOURS.len()],
            x + 16.0
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The methods side by side (the paper's Tables II and III): per suite, each method's share
/// of trials with Logic and Motion success over every kind, and its average input tokens.
pub fn methods_table(records: &[Record], suites: &[String]) -> String {
    let methods = methods_of(records);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| case | {} |",
        methods
            .iter()
            .map(|m| format!("{m} Logic | {m} Motion | {m} tokens"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|---|{}", "---|".repeat(methods.len() * 3));
    for suite in suites {
        let mut row = format!("| {suite} |");
        for m in &methods {
            let rs: Vec<&Record> = records
                .iter()
                .filter(|r| &r.suite == suite && r.method == *m)
                .collect();
            let tokens = if rs.is_empty() {
                "–".to_string()
            } else {
                format!(
                    "{:.0}",
                    rs.iter().map(|r| r.prompt_tokens).sum::<u64>() as f64 / rs.len() as f64
                )
            };
            let _ = write!(
                row,
                " {} | {} | {tokens} |",
                share(rs.iter().filter_map(|r| r.logic)),
                share(rs.iter().filter_map(|r| r.motion))
            );
        }
        let _ = writeln!(s, "{row}");
    }
    s
}
