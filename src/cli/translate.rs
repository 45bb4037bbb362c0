//! `castl translate`: a task in natural language to a checked PDDL goal and constraint spec,
//! through an OpenAI-compatible LLM (or a replayed recording).

use super::{EXIT_BAD_INPUT, EXIT_OK, Format, Session};
use crate::llm::client::{ApiKey, Client, Config};
use crate::llm::server::{ReplayError, Server, recording};
use crate::llm::translate::{Form, Mode, Request, Translation, translate};
use crate::pipeline::{Input, display_path};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// The arguments of `translate` and `run`.
#[derive(Debug, Clone, clap::Args)]
pub struct TranslateArgs {
    /// The domain file.
    pub domain: PathBuf,
    /// The problem file (its objects and initial state; the goal is written anew).
    pub problem: PathBuf,
    /// The scene (attributes the task may refer to).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// The task, in natural language.
    #[arg(long)]
    pub task: String,
    /// In-context examples (a folder of .md files; default: examples/ beside the domain).
    #[arg(long)]
    pub examples: Option<PathBuf>,
    /// In-context examples of another domain (the cross-domain study): its domain file or
    /// folder, whose examples/ are used.
    #[arg(long, conflicts_with = "examples")]
    pub examples_from: Option<PathBuf>,
    /// Corrective rounds per stage.
    #[arg(long, default_value_t = 3)]
    pub attempts: usize,
    /// No corrective rounds (the same as `--attempts 0`).
    #[arg(long)]
    pub no_correction: bool,
    /// The constraint form the model writes: castl's DSL, or JSON (the paper's ablation).
    #[arg(long, value_enum, default_value_t = FormArg::Dsl)]
    pub form: FormArg,
    /// With `--form json`, ask for structured output constrained by the task's JSON Schema
    /// (`castl schema`); a server that refuses it is asked again without.
    #[arg(long)]
    pub structured: bool,
    /// The paper's "one-step" ablation: goal and constraints in one query.
    #[arg(long, conflicts_with = "subtask")]
    pub one_step: bool,
    /// The paper's Subtask baseline: the task split into sub-goals solved one after another,
    /// with no constraints.
    #[arg(long)]
    pub subtask: bool,
    /// Skip the semantic check (castl's words compared with the request by the model).
    #[arg(long)]
    pub no_semantic_check: bool,
    #[command(flatten)]
    pub llm: LlmArgs,
    /// Save every request and response here (no key).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Answer from a recording instead of a server.
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// Write the spec to this file.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write the problem with its new goal to this file.
    #[arg(long)]
    pub problem_out: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
}

/// Which LLM server and model (`translate`, `run`, `bench table --mode live`).
#[derive(Debug, Clone, clap::Args)]
pub struct LlmArgs {
    /// The server (`.../v1`), instead of $CASTL_LLM_BASE_URL.
    #[arg(long)]
    pub base_url: Option<String>,
    /// The model, instead of $CASTL_LLM_MODEL.
    #[arg(long)]
    pub model: Option<String>,
}

/// Why there is no client.
#[derive(Debug)]
pub enum Connect {
    Replay(ReplayError),
    Client(crate::llm::client::LlmError),
}

impl LlmArgs {
    /// A client for the configured server, or, with `replay`, for a loopback server that
    /// answers with that recording (kept alive by the returned handle).
    pub fn connect(&self, replay: Option<&Path>) -> Result<(Client, Option<Server>), Connect> {
        let mut config = Config::from_env();
        if let Some(u) = &self.base_url {
            config.base_url = u.clone();
        }
        if let Some(m) = &self.model {
            config.model = m.clone();
        }
        let server = match replay {
            Some(dir) => {
                let s = Server::replay(dir).map_err(Connect::Replay)?;
                config.base_url = s.url.clone();
                config.key = Some(ApiKey::new("replay"));
                Some(s)
            }
            None => None,
        };
        let client = Client::new(config).map_err(Connect::Client)?;
        Ok((client, server))
    }
}

/// The constraint form on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormArg {
    Dsl,
    Json,
}

impl TranslateArgs {
    /// The stages these flags ask for.
    pub fn mode(&self) -> Mode {
        Mode {
            form: match self.form {
                FormArg::Dsl => Form::Dsl,
                FormArg::Json => Form::Json,
            },
            one_step: self.one_step,
            subtask: self.subtask,
            semantic: !self.no_semantic_check && !self.subtask,
            structured: self.structured,
        }
    }
}

/// Exit code: the LLM server could not be used (unreachable, refused, no key).
pub const EXIT_LLM: u8 = 4;

pub(super) fn examples(dir: &Path) -> String {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "md") && !p.ends_with("README.md"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
        .iter()
        .filter_map(|f| std::fs::read_to_string(f).ok())
        .collect::<Vec<_>>()
        .join("\n---\n")
}

/// Translates (recording or replaying as asked); on failure, the exit code, the message printed.
pub(super) fn translated(a: &TranslateArgs) -> Result<Translation, u8> {
    if a.structured && a.form != FormArg::Json {
        errln!(
            "error: --structured constrains the JSON form\n  = help: add --form json (the DSL has no JSON Schema)"
        );
        return Err(EXIT_BAD_INPUT);
    }
    let (client, _server) = match a.llm.connect(a.replay.as_deref()) {
        Ok(c) => c,
        Err(Connect::Replay(e)) => {
            errln!("error[E0901]: {e}");
            return Err(if matches!(e, ReplayError::Start(_)) {
                EXIT_LLM
            } else {
                EXIT_BAD_INPUT
            });
        }
        Err(Connect::Client(e)) => {
            errln!("error: {e}");
            return Err(EXIT_LLM);
        }
    };
    let beside = |p: &Path| {
        if p.is_dir() {
            p.join("examples")
        } else {
            p.parent().unwrap_or(Path::new(".")).join("examples")
        }
    };
    let ex_dir = match (&a.examples, &a.examples_from) {
        (Some(e), _) => e.clone(),
        (None, Some(d)) => beside(d),
        (None, None) => beside(&a.domain),
    };
    if (a.examples.is_some() || a.examples_from.is_some()) && !ex_dir.is_dir() {
        errln!(
            "error[E0901]: no examples folder at {}\n  = help: give a folder of .md examples (--examples) or a domain beside an examples/ folder (--examples-from)",
            display_path(&ex_dir)
        );
        return Err(EXIT_BAD_INPUT);
    }
    let ex = examples(&ex_dir);
    let (d, p) = (Input::path(&a.domain), Input::path(&a.problem));
    let sc = a.scene.as_ref().map(Input::path);
    let req = Request {
        domain: &d,
        problem: &p,
        scene: sc.as_ref(),
        task: &a.task,
        examples: &ex,
        attempts: if a.no_correction { 0 } else { a.attempts },
        mode: a.mode(),
    };
    let mut log: Vec<(Value, Value)> = Vec::new();
    let mut rec = |q: &Value, r: &Value| log.push((q.clone(), r.clone()));
    let result = translate(&client, &req, Some(&mut rec));
    let mut s = Session::new();
    if let Some(dir) = &a.record {
        if let Err(e) = std::fs::create_dir_all(dir) {
            errln!("error[E0901]: cannot create {}: {e}", display_path(dir));
            return Err(EXIT_BAD_INPUT);
        }
        let texts: Vec<(PathBuf, String)> = recording(&log)
            .into_iter()
            .map(|(name, text)| (dir.join(name), text))
            .collect();
        let files: Vec<(PathBuf, &str)> =
            texts.iter().map(|(p, t)| (p.clone(), t.as_str())).collect();
        if !super::write_files(&files, &mut s) {
            s.print_diagnostics();
            return Err(EXIT_BAD_INPUT);
        }
    }
    match result {
        Ok(t) => Ok(t),
        Err(crate::llm::translate::TranslateError::Llm(e)) => {
            errln!("error: {e}");
            Err(EXIT_LLM)
        }
        Err(crate::llm::translate::TranslateError::Stage {
            stage,
            calls,
            why,
            raw,
        }) => {
            errln!(
                "error: the model gave no checkable {stage} after {calls} call(s); castl's last complaint:\n{why}"
            );
            errln!(
                "the model's last answer, as it came:\n{}",
                raw.chars().take(2000).collect::<String>()
            );
            Err(super::EXIT_NEGATIVE)
        }
        Err(e) => {
            errln!("error: {e}");
            Err(EXIT_BAD_INPUT)
        }
    }
}

pub fn run(a: &TranslateArgs) -> u8 {
    let t = match translated(a) {
        Ok(t) => t,
        Err(code) => return code,
    };
    let mut s = Session::new();
    if !write_translation(a, &t, &mut s) {
        return EXIT_BAD_INPUT;
    }
    match a.format {
        Format::Json => {
            let v = json!({
                "resolved": t.resolved,
                "classes": {"implication": t.implication, "global": t.global},
                "goal": t.goal,
                "spec": t.spec,
                "form": t.form.name(),
                "structured": t.structured,
                "words": t.words,
                "semantic": semantic_json(&t),
                "subgoals": t.subproblems.len(),
                "stages": t.stages.iter().map(|s| json!({"stage": s.name, "calls": s.calls, "ok": s.ok})).collect::<Vec<_>>(),
                "usage": {
                    "prompt_tokens": t.usage.prompt_tokens,
                    "completion_tokens": t.usage.completion_tokens,
                    "http_attempts": t.usage.attempts,
                    "llm_s": (t.usage.latency.as_secs_f64() * 1000.0).round() / 1000.0,
                },
            });
            outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
        Format::Text => {
            outln!("; resolved: {}", t.resolved.replace('\n', " "));
            for w in &t.words {
                outln!("; in words: {w}");
            }
            if let Some(sem) = &t.semantic {
                outln!("; semantic check: {}", semantic_line(sem));
            }
            outln!("{}", t.goal);
            if a.output.is_none() {
                out!("{}", t.spec);
            }
            let calls: usize = t.stages.iter().map(|s| s.calls).sum();
            errln!(
                "translated in {calls} LLM calls ({} prompt + {} completion tokens, {:.2} s)",
                t.usage.prompt_tokens,
                t.usage.completion_tokens,
                t.usage.latency.as_secs_f64()
            );
        }
    }
    EXIT_OK
}

/// Writes the spec (`-o`) and the problem with its new goal (`--problem-out`), both or
/// neither; `false` (diagnostics printed) when that fails.
pub(super) fn write_translation(a: &TranslateArgs, t: &Translation, s: &mut Session) -> bool {
    let mut files: Vec<(PathBuf, &str)> = Vec::new();
    if let Some(o) = &a.output {
        files.push((o.clone(), &t.spec));
    }
    if let Some(o) = &a.problem_out {
        files.push((o.clone(), &t.problem));
    }
    if !files.is_empty() && !super::write_files(&files, s) {
        s.print_diagnostics();
        return false;
    }
    true
}

/// The semantic check in one line.
pub(super) fn semantic_line(s: &crate::llm::translate::Semantic) -> String {
    match (s.matched, s.retried) {
        (true, false) => "the model found that castl's reading matches the request".into(),
        (true, true) => format!("matched after one more round (it first said: {})", s.why),
        (false, _) => format!("still differs after one more round: {}", s.why),
    }
}

pub(super) fn semantic_json(t: &Translation) -> Value {
    match &t.semantic {
        None => Value::Null,
        Some(s) => json!({"matched": s.matched, "retried": s.retried, "why": s.why}),
    }
}
