//! Natural language to a checked PDDL goal and constraint spec, in stages (the CaStL paper's
//! front end): resolve references against the scene, classify, write the goal as PDDL, write
//! the orders and prohibitions in castl's DSL, and check both with castl in memory. Errors
//! (and the warnings that mean "this does not say what you think") go back to the model as a
//! corrective prompt, up to `attempts` times. Nothing the model writes is executed: it is
//! text, parsed by castl's own front end and size-limited.

use super::client::{Client, LlmError, Message, Recorder, Usage};
use crate::check::schema;
use crate::diag::{Diagnostics, codes, render_text};
use crate::ir::{Task, words};
use crate::pipeline::{self, Input, Sources, TaskInputs};
use serde_json::Value;

const RESOLVE: &str = include_str!("../../prompts/resolve.txt");
const CLASSIFY: &str = include_str!("../../prompts/classify.txt");
const GOAL: &str = include_str!("../../prompts/goal.txt");
const TRANSLATE: &str = include_str!("../../prompts/translate.txt");
const CORRECT: &str = include_str!("../../prompts/correct.txt");
const TRANSLATE_JSON: &str = include_str!("../../prompts/translate-json.txt");
const ONE_STEP: &str = include_str!("../../prompts/one-step.txt");
const SUBTASK: &str = include_str!("../../prompts/subtask.txt");
const VERIFY: &str = include_str!("../../prompts/verify.txt");
const AGAIN: &str = include_str!("../../prompts/again.txt");

/// The longest stage answer castl reads.
pub const MAX_ANSWER: usize = 64 * 1024;

/// What the translation needs besides the model.
#[derive(Debug, Clone)]
pub struct Request<'a> {
    pub domain: &'a Input,
    pub problem: &'a Input,
    pub scene: Option<&'a Input>,
    pub task: &'a str,
    /// In-context examples, as text.
    pub examples: &'a str,
    /// Corrective rounds per stage (0: no correction).
    pub attempts: usize,
    pub mode: Mode,
}

/// The constraint form the model writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Form {
    /// castl's DSL.
    #[default]
    Dsl,
    /// The JSON form (the paper's JSON ablation); with `structured`, constrained by the
    /// task's JSON Schema.
    Json,
}

impl Form {
    pub fn name(self) -> &'static str {
        match self {
            Form::Dsl => "dsl",
            Form::Json => "json",
        }
    }
}

/// Which pipeline of stages runs (the paper's method and its ablations).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mode {
    pub form: Form,
    /// The paper's "CaStL one-step": goal and constraints in one query, no resolve or classify.
    pub one_step: bool,
    /// The paper's Subtask baseline (DELTA-like): an ordered list of sub-goals, no constraints.
    pub subtask: bool,
    /// Read the result back in words and let the model compare it with the request.
    pub semantic: bool,
    /// With the JSON form, ask for structured output with the task's JSON Schema.
    pub structured: bool,
}

impl Default for Mode {
    fn default() -> Self {
        Mode {
            form: Form::Dsl,
            one_step: false,
            subtask: false,
            semantic: true,
            structured: false,
        }
    }
}

impl Mode {
    /// The method's name in reports: `castl`, `one-step`, `subtask`, `json`.
    pub fn method(&self) -> &'static str {
        match (self.subtask, self.one_step, self.form) {
            (true, _, _) => "subtask",
            (_, true, _) => "one-step",
            (_, _, Form::Json) => "json",
            _ => "castl",
        }
    }
}

/// The outcome of the semantic check.
#[derive(Debug, Clone, PartialEq)]
pub struct Semantic {
    /// The model's last verdict.
    pub matched: bool,
    /// What it said differs (empty when it matched at once).
    pub why: String,
    /// Whether a mismatch sent a stage round again.
    pub retried: bool,
}

/// One stage's account.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    pub name: &'static str,
    pub calls: usize,
    pub ok: bool,
}

/// The result: the goal (a `(:goal ...)` form), the spec, and what it took.
#[derive(Debug, Clone, PartialEq)]
pub struct Translation {
    pub resolved: String,
    pub implication: bool,
    pub global: bool,
    pub goal: String,
    /// The problem with the new goal in place of the old.
    pub problem: String,
    pub spec: String,
    pub form: Form,
    /// The goal and each constraint in castl's words (what the semantic check read).
    pub words: Vec<String>,
    pub semantic: Option<Semantic>,
    /// The Subtask baseline: each sub-goal's problem, in order (empty otherwise).
    pub subproblems: Vec<String>,
    /// Whether the server took the structured-output schema (false when refused or unasked).
    pub structured: bool,
    pub stages: Vec<Stage>,
    pub usage: Usage,
}

/// Why there is no translation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TranslateError {
    #[error(transparent)]
    Llm(#[from] LlmError),
    #[error("the {stage} stage gave no usable answer after {calls} call(s): {why}")]
    Stage {
        stage: &'static str,
        calls: usize,
        why: String,
        /// The model's last answer, kept as it came.
        raw: String,
    },
    #[error("the task itself does not load: {0}")]
    Task(String),
}

fn fill(t: &str, slots: &[(&str, &str)]) -> String {
    let mut s = t.to_string();
    for (k, v) in slots {
        s = s.replace(&format!("{{{{{k}}}}}"), v);
    }
    s
}

/// The text of a fenced block in `lang` (or, failing that, of the only fenced block; or the
/// whole answer when it has no fence). Prose around a block is tolerated.
pub fn fenced(answer: &str, lang: &str) -> Option<String> {
    if answer.len() > MAX_ANSWER {
        return None;
    }
    let blocks = blocks(answer);
    if let Some((_, b)) = blocks.iter().find(|(t, _)| t == lang) {
        return Some(b.trim().to_string());
    }
    match blocks.len() {
        1 => Some(blocks[0].1.trim().to_string()),
        0 if !answer.contains("```") => Some(answer.trim().to_string()),
        _ => None,
    }
}

/// The closed fenced blocks of an answer, in order: the tag (lower case) and the body.
fn blocks(answer: &str) -> Vec<(String, &str)> {
    let mut out = Vec::new();
    let mut rest = answer;
    while let Some(i) = rest.find("```") {
        let after = &rest[i + 3..];
        let (tag, body) = after.split_once('\n').unwrap_or((after, ""));
        let Some(end) = body.find("```") else { break };
        out.push((tag.trim().to_lowercase(), &body[..end]));
        rest = &body[end + 3..];
    }
    out
}

/// `(:goal ...)` of a problem text replaced by `goal` (the span found by balancing
/// parentheses outside comments).
pub fn replace_goal(problem: &str, goal: &str) -> Option<String> {
    // The first `(:goal` outside a comment.
    let lower = problem.to_lowercase();
    let mut start = None;
    let mut in_comment = false;
    for (i, c) in lower.char_indices() {
        match c {
            ';' => in_comment = true,
            '\n' => in_comment = false,
            '(' if !in_comment && lower[i..].starts_with("(:goal") => {
                start = Some(i);
                break;
            }
            _ => {}
        }
    }
    let start = start?;
    let mut depth = 0i32;
    let mut in_comment = false;
    for (i, c) in problem[start..].char_indices() {
        match c {
            ';' => in_comment = true,
            '\n' => in_comment = false,
            '(' if !in_comment => depth += 1,
            ')' if !in_comment => {
                depth -= 1;
                if depth == 0 {
                    let end = start + i + 1;
                    return Some(format!(
                        "{}{}{}",
                        &problem[..start],
                        goal.trim(),
                        &problem[end..]
                    ));
                }
            }
            _ => {}
        }
    }
    None
}

fn text_of(src: &mut Sources, i: &Input) -> String {
    match i {
        Input::Text { text, .. } => text.clone(),
        Input::Path(p) => src
            .load_path(p)
            .map(|f| src.map.text(f).to_string())
            .unwrap_or_default(),
    }
}

fn objects(task: &Task) -> String {
    let mut by: std::collections::BTreeMap<String, Vec<&str>> = Default::default();
    for (_, o) in task.objects() {
        let t =
            o.ty.0
                .iter()
                .map(|&t| task.domain.type_name(t))
                .collect::<Vec<_>>()
                .join("|");
        by.entry(t).or_default().push(&o.name);
    }
    by.iter()
        .map(|(t, os)| format!("{t}: {}", os.join(", ")))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The diagnostics worth sending back: errors, and the warnings that mean the text does not
/// say what was meant.
fn worth(d: &Diagnostics) -> bool {
    d.iter().any(|x| {
        x.is_error()
            || [
                codes::TRIVIAL,
                codes::EMPTY_QUANTIFIER,
                codes::NEVER_APPLICABLE,
                codes::UNSOLVABLE,
            ]
            .contains(&x.code)
    })
}

struct Talk<'c, 'r> {
    client: &'c Client,
    usage: Usage,
    stages: Vec<Stage>,
    record: Option<Recorder<'r>>,
    /// The server refused a `response_format`: ask without it from then on.
    schema_refused: bool,
    schema_used: bool,
}

/// The fence that means "the whole answer" to [`Talk::stage`] (a stage that reads several
/// blocks).
const WHOLE: &str = "*";

impl Talk<'_, '_> {
    fn ask(&mut self, msgs: &[Message], schema: Option<&Value>) -> Result<String, LlmError> {
        let schema = schema.filter(|_| !self.schema_refused);
        let r = {
            let rec = self
                .record
                .as_mut()
                .map(|r| &mut **r as &mut dyn FnMut(&Value, &Value));
            self.client.chat(msgs, schema, rec)
        };
        match r {
            Ok(r) => {
                self.usage += r.usage;
                self.schema_used |= schema.is_some();
                Ok(r.content)
            }
            // A server without structured output says 400 (or 422): ask again without it.
            Err(LlmError::Status { status, .. })
                if schema.is_some() && (status == 400 || status == 422) =>
            {
                self.schema_refused = true;
                self.ask(msgs, None)
            }
            Err(e) => Err(e),
        }
    }
    /// Asks, parses with `parse`, and corrects with its diagnostics up to `attempts` times.
    fn stage<T>(
        &mut self,
        name: &'static str,
        prompt: String,
        fence: &str,
        attempts: usize,
        schema: Option<&Value>,
        parse: &mut dyn FnMut(&str) -> Result<T, String>,
    ) -> Result<T, TranslateError> {
        let mut msgs = vec![
            Message::system(
                "You write precise task specifications for a robot planner. Answer only in the format asked.",
            ),
            Message::user(prompt),
        ];
        let mut calls = 0;
        loop {
            calls += 1;
            let answer = self.ask(&msgs, schema)?;
            let block = if fence == WHOLE {
                Some(answer.clone()).filter(|a| a.len() <= MAX_ANSWER)
            } else {
                fenced(&answer, fence)
            };
            let (why, previous) = match block {
                Some(body) => match parse(&body) {
                    Ok(v) => {
                        self.stages.push(Stage {
                            name,
                            calls,
                            ok: true,
                        });
                        return Ok(v);
                    }
                    Err(why) => (why, body),
                },
                None => (
                    format!(
                        "the answer has no ```{fence} block (or is longer than {MAX_ANSWER} bytes)"
                    ),
                    answer.chars().take(4000).collect(),
                ),
            };
            if calls > attempts {
                self.stages.push(Stage {
                    name,
                    calls,
                    ok: false,
                });
                return Err(TranslateError::Stage {
                    stage: name,
                    calls,
                    why,
                    raw: answer,
                });
            }
            msgs.push(Message::assistant(answer));
            msgs.push(Message::user(fill(
                CORRECT,
                &[
                    ("what", name),
                    ("diagnostics", &why),
                    ("previous", &previous),
                    (
                        "fence",
                        if fence == WHOLE {
                            "pddl and castl"
                        } else {
                            fence
                        },
                    ),
                ],
            )));
        }
    }
}

/// The task's texts, and the checks of what the model writes against them.
struct Ctx {
    domain: String,
    problem: String,
    scene: String,
}

impl Ctx {
    fn inputs(&self, problem: &str, spec: Option<(&str, Form)>) -> TaskInputs {
        TaskInputs {
            domain: Input::text("domain.pddl", self.domain.clone()),
            problem: Some(Input::text("problem.pddl", problem.to_string())),
            spec: spec.map(|(s, f)| {
                let name = match f {
                    Form::Dsl => "spec.castl",
                    Form::Json => "spec.json",
                };
                Input::text(name, s.to_string())
            }),
            scene: Some(Input::text("scene.json", self.scene.clone())),
        }
    }

    /// The problem with `goal` in place of its own, when it loads.
    fn goal(&self, goal: &str) -> Result<String, String> {
        if !goal.trim_start().to_lowercase().starts_with("(:goal") {
            return Err("the answer must be one `(:goal ...)` form".into());
        }
        let Some(p) = replace_goal(&self.problem, goal) else {
            return Err("the problem has no `(:goal ...)` to replace".into());
        };
        let mut s = Sources::new();
        let _ = pipeline::check(&mut s, &self.inputs(&p, None));
        s.diags.coalesce();
        if s.diags.has_errors() {
            return Err(render_text(&s.map, &s.diags, false));
        }
        Ok(p)
    }

    /// The spec, checked against the problem; with the goal and the constraints in words.
    fn spec(&self, problem: &str, spec: &str, form: Form) -> Result<Vec<String>, String> {
        let mut s = Sources::new();
        let inputs = self.inputs(problem, (!spec.trim().is_empty()).then_some((spec, form)));
        let checked = pipeline::check(&mut s, &inputs);
        s.diags.coalesce();
        if worth(&s.diags) {
            return Err(render_text(&s.map, &s.diags, false));
        }
        let Some(task) = checked.task() else {
            return Err("the problem does not load with this spec".into());
        };
        let mut words = vec![words::goal_sentence(&task)];
        if let Some(sp) = &checked.spec {
            words.extend(words::spec_sentences(&task, sp));
        }
        Ok(words)
    }
}

/// The semantic check's answer.
fn verdict(b: &str) -> Result<(bool, String, String), String> {
    let v: Value = serde_json::from_str(b).map_err(|e| format!("not JSON: {e}"))?;
    let Some(m) = v["match"].as_bool() else {
        return Err(
            "expected {\"match\": true|false, \"part\": \"goal\"|\"constraints\", \"why\": \"...\"}"
                .into(),
        );
    };
    let part = v["part"].as_str().unwrap_or("constraints").to_string();
    let why = v["why"].as_str().unwrap_or("").chars().take(2000).collect();
    Ok((m, part, why))
}

/// Runs the stages of `req.mode`.
pub fn translate(
    client: &Client,
    req: &Request,
    record: Option<Recorder>,
) -> Result<Translation, TranslateError> {
    let mut src = Sources::new();
    let ctx = Ctx {
        domain: text_of(&mut src, req.domain),
        problem: text_of(&mut src, req.problem),
        scene: req
            .scene
            .map(|s| text_of(&mut src, s))
            .unwrap_or_else(|| "{\"objects\": {}}".into()),
    };
    let checked = pipeline::check(&mut src, &ctx.inputs(&ctx.problem, None));
    let Some(task) = checked.task().filter(|_| !src.diags.has_errors()) else {
        return Err(TranslateError::Task(render_text(
            &src.map, &src.diags, false,
        )));
    };
    let mode = req.mode;
    let schema = (mode.form == Form::Json && mode.structured)
        .then(|| schema::spec_schema(&task, &checked.scene));
    let objs = objects(&task);
    let mut talk = Talk {
        client,
        usage: Usage::default(),
        stages: Vec::new(),
        record,
        schema_refused: false,
        schema_used: false,
    };
    let slots = |extra: &[(&str, &str)]| -> Vec<(String, String)> {
        let mut v: Vec<(String, String)> = vec![
            ("domain".into(), ctx.domain.clone()),
            ("objects".into(), objs.clone()),
            ("scene".into(), ctx.scene.clone()),
            ("examples".into(), req.examples.to_string()),
            ("task".into(), req.task.to_string()),
        ];
        v.extend(extra.iter().map(|(k, x)| (k.to_string(), x.to_string())));
        v
    };
    let prompt = |t: &str, s: &[(String, String)]| {
        let r: Vec<(&str, &str)> = s.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
        fill(t, &r)
    };
    let spec_fence = match mode.form {
        Form::Dsl => "castl",
        Form::Json => "json",
    };
    let mut t = Translation {
        resolved: req.task.to_string(),
        implication: false,
        global: false,
        goal: String::new(),
        problem: String::new(),
        spec: String::new(),
        form: mode.form,
        words: Vec::new(),
        semantic: None,
        subproblems: Vec::new(),
        structured: false,
        stages: Vec::new(),
        usage: Usage::default(),
    };

    if mode.subtask {
        // The baseline: sub-goals in order, each checked as a goal of the problem.
        let goals = talk.stage(
            "subtask",
            prompt(SUBTASK, &slots(&[])),
            "json",
            req.attempts,
            None,
            &mut |b| {
                let v: Value = serde_json::from_str(b).map_err(|e| format!("not JSON: {e}"))?;
                let Some(list) = v.as_array().filter(|l| !l.is_empty() && l.len() <= 32) else {
                    return Err("expected a JSON list of 1 to 32 `(:goal ...)` strings".into());
                };
                let mut out = Vec::new();
                for (i, g) in list.iter().enumerate() {
                    let Some(g) = g.as_str() else {
                        return Err(format!("item {} is not a string", i + 1));
                    };
                    let p = ctx
                        .goal(g)
                        .map_err(|e| format!("sub-goal {}: {e}", i + 1))?;
                    out.push((g.trim().to_string(), p));
                }
                Ok(out)
            },
        )?;
        t.goal = goals.last().map(|g| g.0.clone()).unwrap_or_default();
        t.problem = goals.last().map(|g| g.1.clone()).unwrap_or_default();
        t.words = goals
            .iter()
            .filter_map(|(_, p)| ctx.spec(p, "", Form::Dsl).ok())
            .flatten()
            .collect();
        t.subproblems = goals.into_iter().map(|g| g.1).collect();
        t.stages = talk.stages;
        t.usage = talk.usage;
        return Ok(t);
    }

    // The stage that writes the constraints, as a function of an added instruction (the
    // semantic check's complaint, when it sends the stage round again).
    if mode.one_step {
        let one = |talk: &mut Talk, extra: &str| {
            talk.stage(
                "one-step",
                format!("{}{extra}", prompt(ONE_STEP, &slots(&[]))),
                WHOLE,
                req.attempts,
                None,
                &mut |answer| {
                    let Some(goal) = fenced_lang(answer, "pddl") else {
                        return Err("the answer has no ```pddl block with the goal".into());
                    };
                    let spec = fenced_lang(answer, spec_fence).unwrap_or_default();
                    let problem = ctx.goal(&goal)?;
                    let words = ctx.spec(&problem, &spec, mode.form)?;
                    Ok((goal, problem, spec, words))
                },
            )
        };
        let (g, p, sp, w) = one(&mut talk, "")?;
        (t.goal, t.problem, t.spec, t.words) = (g, p, sp, w);
        if mode.semantic {
            let words = t.words.clone();
            t.semantic = Some(meaning(&mut talk, req, &words, &mut |talk, _, why| {
                let extra = again(why, &t.words, "goal and constraints", "pddl and castl");
                let (g, p, sp, w) = one(talk, &extra)?;
                (t.goal, t.problem, t.spec, t.words) = (g, p, sp, w);
                Ok(t.words.clone())
            })?);
        }
        t.spec = tidy(&t.spec);
        t.implication = t.spec.contains("forbid");
        t.global = t.spec.contains("never") || t.spec.contains("always");
        t.structured = talk.schema_used;
        t.stages = talk.stages;
        t.usage = talk.usage;
        return Ok(t);
    }

    // 1. Resolve.
    t.resolved = talk.stage(
        "resolve",
        prompt(RESOLVE, &slots(&[])),
        "text",
        req.attempts,
        None,
        &mut |b| {
            if b.trim().is_empty() {
                Err("the resolved task is empty".into())
            } else {
                Ok(b.trim().to_string())
            }
        },
    )?;
    let resolved = t.resolved.clone();
    // 2. Classify.
    (t.implication, t.global) = talk.stage(
        "classify",
        prompt(CLASSIFY, &slots(&[("resolved", &resolved)])),
        "json",
        req.attempts,
        None,
        &mut |b| {
            let v: Value = serde_json::from_str(b).map_err(|e| format!("not JSON: {e}"))?;
            match (v["implication"].as_bool(), v["global"].as_bool()) {
                (Some(i), Some(g)) => Ok((i, g)),
                _ => Err("expected {\"implication\": true|false, \"global\": true|false}".into()),
            }
        },
    )?;
    // 3. The goal, checked by loading the problem with it.
    let goal_stage = |talk: &mut Talk, extra: &str| {
        talk.stage(
            "goal",
            format!(
                "{}{extra}",
                prompt(GOAL, &slots(&[("resolved", &resolved)]))
            ),
            "pddl",
            req.attempts,
            None,
            &mut |b| Ok((b.trim().to_string(), ctx.goal(b)?)),
        )
    };
    (t.goal, t.problem) = goal_stage(&mut talk, "")?;
    // 4. Orders and prohibitions, checked against the task with the new goal.
    let translate_stage = |talk: &mut Talk, problem: &str, classes: (bool, bool), extra: &str| {
        let what = match classes {
            (true, true) => "implication and global constraints",
            (true, false) => "implication constraints",
            _ => "global constraints",
        };
        let template = match mode.form {
            Form::Dsl => TRANSLATE,
            Form::Json => TRANSLATE_JSON,
        };
        talk.stage(
            "translate",
            format!(
                "{}{extra}",
                prompt(
                    template,
                    &slots(&[("resolved", &resolved), ("classes", what)])
                )
            ),
            spec_fence,
            req.attempts,
            schema.as_ref(),
            &mut |b| Ok((tidy(b), ctx.spec(problem, b, mode.form)?)),
        )
    };
    let classes = (t.implication, t.global);
    if classes.0 || classes.1 {
        (t.spec, t.words) = translate_stage(&mut talk, &t.problem, classes, "")?;
    } else {
        t.words = ctx
            .spec(&t.problem, "", mode.form)
            .map_err(TranslateError::Task)?;
    }
    // 5. The semantic check: the model compares castl's words with the request; a mismatch
    // sends the goal or the translation round once more.
    if mode.semantic {
        let words = t.words.clone();
        t.semantic = Some(meaning(&mut talk, req, &words, &mut |talk, part, why| {
            if part == "goal" {
                let extra = again(why, &t.words, "goal", "pddl");
                (t.goal, t.problem) = goal_stage(talk, &extra)?;
                // The constraints are checked again against the new goal.
                t.words = ctx
                    .spec(&t.problem, &t.spec, mode.form)
                    .map_err(TranslateError::Task)?;
            } else {
                let extra = again(why, &t.words, "constraints", spec_fence);
                let classes = if classes == (false, false) {
                    (true, true)
                } else {
                    classes
                };
                (t.spec, t.words) = translate_stage(talk, &t.problem, classes, &extra)?;
            }
            Ok(t.words.clone())
        })?);
    }
    t.structured = talk.schema_used;
    t.stages = talk.stages;
    t.usage = talk.usage;
    Ok(t)
}

/// The spec as castl keeps it: trimmed, one final newline (empty stays empty).
fn tidy(spec: &str) -> String {
    let s = spec.trim();
    if s.is_empty() {
        String::new()
    } else {
        format!("{s}\n")
    }
}

fn again(why: &str, words: &[String], what: &str, fence: &str) -> String {
    format!(
        "\n\n{}",
        fill(
            AGAIN,
            &[
                ("why", why),
                ("words", &words.join("\n")),
                ("what", what),
                ("fence", fence),
            ],
        )
    )
}

/// Writes a part (`goal` or `constraints`) again after a complaint; gives its new words.
type Redo<'t, 'c, 'r> =
    dyn FnMut(&mut Talk<'c, 'r>, &str, &str) -> Result<Vec<String>, TranslateError> + 't;

/// The semantic check; on a mismatch, `redo` (given the part and the complaint) writes that
/// part again and gives its new words, which are checked once more and reported as they are.
fn meaning<'c, 'r>(
    talk: &mut Talk<'c, 'r>,
    req: &Request,
    words: &[String],
    redo: &mut Redo<'_, 'c, 'r>,
) -> Result<Semantic, TranslateError> {
    let (m, part, why) = semantic(talk, req, words)?;
    if m {
        return Ok(Semantic {
            matched: true,
            why,
            retried: false,
        });
    }
    let again = redo(talk, &part, &why)?;
    let (m, _, still) = semantic(talk, req, &again)?;
    Ok(Semantic {
        matched: m,
        // What sent it round, or what still differs.
        why: if m { why } else { still },
        retried: true,
    })
}

fn semantic(
    talk: &mut Talk,
    req: &Request,
    words: &[String],
) -> Result<(bool, String, String), TranslateError> {
    let text = words.join("\n");
    talk.stage(
        "semantic-check",
        fill(VERIFY, &[("task", req.task), ("words", &text)]),
        "json",
        req.attempts,
        None,
        &mut verdict,
    )
}

/// The body of the fenced block tagged `lang`, when there is one.
fn fenced_lang(answer: &str, lang: &str) -> Option<String> {
    blocks(answer)
        .into_iter()
        .find(|(t, _)| t == lang)
        .map(|(_, b)| b.trim().to_string())
}
