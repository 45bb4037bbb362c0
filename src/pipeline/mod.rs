//! The pipeline as a library: files (from paths or from text held in memory) → parsed →
//! checked → ground, each phase's mistakes collected in one [`Sources`]. Nothing here prints
//! or decides an exit code; `cli`, the TAMP loop, the LLM stage and the benchmarks all start
//! here.
//!
//! - [`check`]: load and check a domain, a problem, a spec and a scene ([`Checked`]).
//! - [`prepare`]: the same, then ground ([`Prepared`], what the searches and compilers take).
//! - [`check_spec`]: a spec held in memory, checked against a task already read (the LLM
//!   stage's corrective loop).
//! - [`verify`]: ground actions turned into a plan and passed through the independent
//!   validator, with its IPC text ([`VerifiedPlan`]); every plan castl prints comes from it.
//! - [`summary`]: what `castl check` prints, as text or JSON.

pub mod output;
pub mod summary;

use crate::check::{self, ConstraintReport};
use crate::diag::{self, Diagnostic, Diagnostics, FileId, SourceMap, codes};
use crate::front::{pddl, scene, spec};
use crate::ground::Grounded;
pub use crate::ground::Limits;
use crate::ir::plan::Plan;
use crate::ir::scene::Scene;
use crate::ir::spec::Spec;
use crate::ir::{Task, fmt_number};
use crate::validate::{Options, Verdict, validate};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Where a file's text comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    /// A file on disk, shown in diagnostics as the path was given.
    Path(PathBuf),
    /// Text held in memory (an LLM's answer, a test's fixture), shown under `name`.
    Text { name: String, text: String },
}

impl Input {
    pub fn path(p: impl Into<PathBuf>) -> Input {
        Input::Path(p.into())
    }
    pub fn text(name: impl Into<String>, text: impl Into<String>) -> Input {
        Input::Text {
            name: name.into(),
            text: text.into(),
        }
    }
}

/// The files of one task: a domain (which may hold the problem too), a problem, a
/// constraint spec (DSL or JSON) and a scene (JSON).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TaskInputs {
    pub domain: Input,
    pub problem: Option<Input>,
    pub spec: Option<Input>,
    pub scene: Option<Input>,
}

impl TaskInputs {
    /// A domain and a problem file, with an optional spec and scene file.
    pub fn files(
        domain: &Path,
        problem: Option<&Path>,
        spec: Option<&Path>,
        scene: Option<&Path>,
    ) -> TaskInputs {
        TaskInputs {
            domain: Input::path(domain),
            problem: problem.map(Input::path),
            spec: spec.map(Input::path),
            scene: scene.map(Input::path),
        }
    }
}

/// The texts read so far and every diagnostic about them.
#[derive(Debug, Default)]
pub struct Sources {
    pub map: SourceMap,
    pub diags: Diagnostics,
    /// The files read from disk, so that no output overwrites one.
    pub paths: Vec<PathBuf>,
}

/// A path as the user gave it, with `/` separators, so output is the same on every machine.
pub fn display_path(p: &Path) -> String {
    p.to_string_lossy().replace('\\', "/")
}

impl Sources {
    pub fn new() -> Self {
        Self::default()
    }

    /// Reads an input into the source map; an unreadable file is an E0901 diagnostic.
    pub fn load(&mut self, input: &Input) -> Option<FileId> {
        match input {
            Input::Path(p) => self.load_path(p),
            Input::Text { name, text } => Some(self.map.add(name.clone(), text.clone())),
        }
    }

    /// Reads a file into the source map; an unreadable file is an E0901 diagnostic.
    pub fn load_path(&mut self, path: &Path) -> Option<FileId> {
        self.paths.push(path.to_path_buf());
        match std::fs::read(path) {
            Ok(bytes) => {
                let text = match String::from_utf8(bytes) {
                    Ok(t) => t,
                    Err(e) => {
                        // Keep going with the valid text; say which bytes were replaced.
                        let at = e.utf8_error().valid_up_to();
                        let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
                        let id = self.map.add(display_path(path), text);
                        self.diags.push(
                            Diagnostic::error(
                                codes::IO,
                                diag::Span::new(id, at, at + 1),
                                "this file is not valid UTF-8",
                            )
                            .with_label("invalid byte here"),
                        );
                        return None;
                    }
                };
                Some(self.map.add(display_path(path), text))
            }
            Err(e) => {
                self.diags.push(
                    Diagnostic::error_nowhere(
                        codes::IO,
                        format!("cannot read `{}`: {e}", display_path(path)),
                    )
                    .with_help("check the path"),
                );
                None
            }
        }
    }
}

/// Everything [`check`] read and checked.
#[derive(Debug, Default)]
pub struct Checked {
    pub parsed: pddl::Parsed,
    /// The problem's PDDL3 constraints followed by the spec's, when there is a problem.
    pub spec: Option<Spec>,
    pub scene: Scene,
    pub reports: Vec<ConstraintReport>,
}

impl Checked {
    /// The domain and its only problem, when there is exactly one of each.
    pub fn task(&self) -> Option<Task> {
        match (&self.parsed.domain, self.parsed.problems.as_slice()) {
            (Some(d), [pr]) => Some(Task {
                domain: d.clone(),
                problem: pr.clone(),
            }),
            _ => None,
        }
    }
}

/// Loads and checks a domain, a problem, a spec and a scene; every mistake goes to `src`.
pub fn check(src: &mut Sources, inputs: &TaskInputs) -> Checked {
    let mut files = Vec::new();
    files.extend(src.load(&inputs.domain));
    if let Some(p) = &inputs.problem {
        files.extend(src.load(p));
    }
    let spec_file = inputs.spec.as_ref().and_then(|p| src.load(p));
    let scene_file = inputs.scene.as_ref().and_then(|p| src.load(p));
    let mut out = Checked::default();
    if src.diags.has_errors() {
        return out;
    }
    out.parsed = pddl::parse(&src.map, &files, &mut src.diags);
    // The spec's syntax is checked even when the PDDL has errors.
    let ast = spec_file.and_then(|f| spec::parse(&src.map, f, &mut src.diags));
    let Some(task) = (!src.diags.has_errors()).then(|| out.task()).flatten() else {
        if (inputs.spec.is_some() || inputs.scene.is_some())
            && out.parsed.problems.is_empty()
            && !src.diags.has_errors()
        {
            src.diags.push(
                Diagnostic::error_nowhere(
                    codes::NO_DEFINE,
                    "a spec or a scene is checked against a problem, and none was given",
                )
                .with_help("pass the problem: `castl check DOMAIN PROBLEM --spec SPEC`"),
            );
        }
        return out;
    };
    if let Some(f) = scene_file {
        match scene::parse(f, src.map.text(f), &task, &mut src.diags) {
            Some(sc) => out.scene = sc,
            None => return out,
        }
    }
    let mut constraints = check::from_pddl3(&task);
    if let Some(ast) = &ast {
        match checked_spec(src, &task, &out.scene, ast, spec_file) {
            Some(sp) => constraints.extend(sp.constraints),
            None => return out,
        }
    } else if spec_file.is_some() {
        return out;
    }
    let spec = Spec { constraints };
    out.reports = check::report(&task, &out.scene, &spec);
    out.spec = Some(spec);
    out
}

/// Checks a parsed spec against a task and scene; JSON diagnostics get their pointers.
fn checked_spec(
    src: &mut Sources,
    task: &Task,
    scene: &Scene,
    ast: &spec::SpecAst,
    file: Option<FileId>,
) -> Option<Spec> {
    let errs = src.diags.error_count();
    let mut local = Diagnostics::new();
    let checked = check::check_spec(task, scene, ast, &mut local);
    if let Some(f) = file.filter(|&f| spec::form_of(src.map.text(f)) == spec::Form::Json) {
        spec::json::attach_pointers(f, src.map.text(f), &mut local);
    }
    src.diags.extend(local);
    checked.filter(|_| src.diags.error_count() == errs)
}

/// Parses and checks a spec (DSL or JSON, told apart by its first character) against a
/// task already read: the spec's constraints only, without the problem's PDDL3 ones.
/// `None` when it has errors, which are in `src.diags` with their places in `input`.
pub fn check_spec(src: &mut Sources, task: &Task, scene: &Scene, input: &Input) -> Option<Spec> {
    let f = src.load(input)?;
    let ast = spec::parse(&src.map, f, &mut src.diags)?;
    checked_spec(src, task, scene, &ast, Some(f))
}

/// A task ready to encode: checked, with its constraints and scene, and ground.
#[derive(Debug)]
pub struct Prepared {
    pub task: Task,
    pub spec: Spec,
    pub scene: Scene,
    pub grounded: Grounded,
}

impl Prepared {
    /// Ground actions (indices into `grounded.actions`) as the plan the validator reads.
    pub fn plan(&self, actions: &[usize]) -> Plan {
        self.grounded.plan(&self.task, actions)
    }
}

/// Loads, checks and grounds a task (a problem is required). `None` on any error, which is
/// in `src.diags`.
pub fn prepare(src: &mut Sources, inputs: &TaskInputs) -> Option<Prepared> {
    prepare_with(src, inputs, Limits::default())
}

/// [`prepare`] within grounding limits (a deadline, a work budget): a deadline that passes
/// is an E0903 in `src.diags`.
pub fn prepare_with(src: &mut Sources, inputs: &TaskInputs, limits: Limits) -> Option<Prepared> {
    let checked = check(src, inputs);
    if src.diags.has_errors() {
        return None;
    }
    let task = one_task(src, &checked)?;
    let spec = checked.spec.unwrap_or(Spec {
        constraints: vec![],
    });
    ground_task(src, task, spec, checked.scene, limits)
}

/// [`prepare`] within `stop`: its deadline bounds grounding (an E0903 when it passes), and
/// the default work budget holds.
pub fn prepare_within(
    src: &mut Sources,
    inputs: &TaskInputs,
    stop: &crate::stop::Stop,
) -> Option<Prepared> {
    let limits = Limits {
        deadline: stop.deadline(),
        ..Limits::default()
    };
    prepare_with(src, inputs, limits)
}

/// The task of a check that read exactly one domain and one problem; otherwise an E0008
/// at the second problem (or a note that there is none).
pub fn one_task(src: &mut Sources, checked: &Checked) -> Option<Task> {
    if let Some(t) = checked.task() {
        return Some(t);
    }
    let problems = &checked.parsed.problems;
    let d = match problems.get(1) {
        Some(second) => {
            let msg = format!(
                "{} problems were given (`{}`, `{}`{}); this command takes exactly one",
                problems.len(),
                problems[0].name,
                second.name,
                if problems.len() > 2 { ", ..." } else { "" }
            );
            let help = "keep one `(define (problem ...))` per file, or pass the file that holds both the domain and the problem alone";
            match second.spans.name {
                Some(sp) => Diagnostic::error(codes::NO_DEFINE, sp, msg)
                    .with_label("another problem")
                    .with_help(help),
                None => Diagnostic::error_nowhere(codes::NO_DEFINE, msg).with_help(help),
            }
        }
        None if checked.parsed.domain.is_none() => {
            Diagnostic::error_nowhere(codes::NO_DEFINE, "no domain was given")
                .with_help("pass the domain file first: `castl COMMAND DOMAIN PROBLEM`")
        }
        None => Diagnostic::error_nowhere(codes::NO_DEFINE, "no problem was given")
            .with_help("pass the problem file after the domain: `castl COMMAND DOMAIN PROBLEM`"),
    };
    src.diags.push(d);
    None
}

/// Grounds a checked task with its constraints and scene, within `limits`.
pub fn ground_task(
    src: &mut Sources,
    task: Task,
    spec: Spec,
    scene: Scene,
    limits: Limits,
) -> Option<Prepared> {
    let grounded = crate::ground::ground_with(&task, Some(&spec), &scene, limits, &mut src.diags)?;
    Some(Prepared {
        task,
        spec,
        scene,
        grounded,
    })
}

/// A plan that passed the independent validator, with its text in IPC format.
#[derive(Debug, Clone)]
pub struct VerifiedPlan {
    pub plan: Plan,
    pub verdict: Verdict,
    /// The cost as printed: `6 (unit cost)` or `12.5`.
    pub cost: String,
    /// One `(action args)` line per step, then `; cost = ...`.
    pub text: String,
}

/// Validates ground actions against the prepared task and every constraint. `Err` with the
/// verdict when the validator rejects them (for a plan castl found itself, a bug).
pub fn verify(p: &Prepared, actions: &[usize]) -> Result<VerifiedPlan, Verdict> {
    let plan = p.plan(actions);
    let v = validate(&p.task, Some(&p.spec), &p.scene, &plan, Options::default());
    if !v.valid {
        return Err(v);
    }
    let mut text = String::new();
    for st in &plan.steps {
        let _ = writeln!(text, "{}", st.text);
    }
    let cost = if v.unit_cost {
        format!("{} (unit cost)", fmt_number(v.cost))
    } else {
        fmt_number(v.cost)
    };
    let _ = writeln!(text, "; cost = {cost}");
    Ok(VerifiedPlan {
        plan,
        verdict: v,
        cost,
        text,
    })
}
