//! Natural language to a checked PDDL goal and constraint spec, in stages (the CaStL paper's
//! front end): resolve references against the scene, classify, write the goal as PDDL, write
//! the orders and prohibitions in castl's DSL, and check both with castl in memory. Errors
//! (and the warnings that mean "this does not say what you think") go back to the model as a
//! corrective prompt, up to `attempts` times. Nothing the model writes is executed: it is
//! text, parsed by castl's own front end and size-limited.

use super::client::{Client, LlmError, Message, Recorder, Usage};
use crate::diag::{Diagnostics, codes, render_text};
use crate::ir::Task;
use crate::pipeline::{self, Input, Sources, TaskInputs};
use serde_json::Value;

const RESOLVE: &str = include_str!("../../prompts/resolve.txt");
const CLASSIFY: &str = include_str!("../../prompts/classify.txt");
const GOAL: &str = include_str!("../../prompts/goal.txt");
const TRANSLATE: &str = include_str!("../../prompts/translate.txt");
const CORRECT: &str = include_str!("../../prompts/correct.txt");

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
    let mut blocks: Vec<(String, String)> = Vec::new();
    let mut rest = answer;
    while let Some(i) = rest.find("```") {
        let after = &rest[i + 3..];
        let (tag, body) = after.split_once('\n').unwrap_or((after, ""));
        let Some(end) = body.find("```") else { break };
        blocks.push((tag.trim().to_lowercase(), body[..end].to_string()));
        rest = &body[end + 3..];
    }
    if let Some((_, b)) = blocks.iter().find(|(t, _)| t == lang) {
        return Some(b.trim().to_string());
    }
    match blocks.len() {
        1 => Some(blocks[0].1.trim().to_string()),
        0 if !answer.contains("```") => Some(answer.trim().to_string()),
        _ => None,
    }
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
}

impl Talk<'_, '_> {
    fn ask(&mut self, msgs: &[Message]) -> Result<String, LlmError> {
        let rec = self
            .record
            .as_mut()
            .map(|r| &mut **r as &mut dyn FnMut(&Value, &Value));
        let r = self.client.chat(msgs, None, rec)?;
        self.usage += r.usage;
        Ok(r.content)
    }
    /// Asks, parses with `parse`, and corrects with its diagnostics up to `attempts` times.
    fn stage(
        &mut self,
        name: &'static str,
        prompt: String,
        fence: &str,
        attempts: usize,
        parse: &mut dyn FnMut(&str) -> Result<String, String>,
    ) -> Result<String, TranslateError> {
        let mut msgs = vec![
            Message::system(
                "You write precise task specifications for a robot planner. Answer only in the format asked.",
            ),
            Message::user(prompt),
        ];
        let mut calls = 0;
        loop {
            calls += 1;
            let answer = self.ask(&msgs)?;
            let (why, previous) = match fenced(&answer, fence) {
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
                    ("fence", fence),
                ],
            )));
        }
    }
}

/// Runs the stages.
pub fn translate(
    client: &Client,
    req: &Request,
    record: Option<Recorder>,
) -> Result<Translation, TranslateError> {
    let mut src = Sources::new();
    let domain_text = text_of(&mut src, req.domain);
    let problem_text = text_of(&mut src, req.problem);
    let scene_text = req
        .scene
        .map(|s| text_of(&mut src, s))
        .unwrap_or_else(|| "{}".into());
    let base = TaskInputs {
        domain: Input::text("domain.pddl", domain_text.clone()),
        problem: Some(Input::text("problem.pddl", problem_text.clone())),
        spec: None,
        scene: Some(Input::text("scene.json", scene_text.clone())),
    };
    let checked = pipeline::check(&mut src, &base);
    let Some(task) = checked.task().filter(|_| !src.diags.has_errors()) else {
        return Err(TranslateError::Task(render_text(
            &src.map, &src.diags, false,
        )));
    };
    let objs = objects(&task);
    let mut talk = Talk {
        client,
        usage: Usage::default(),
        stages: Vec::new(),
        record,
    };
    let slots = |extra: &[(&str, &str)]| -> Vec<(String, String)> {
        let mut v: Vec<(String, String)> = vec![
            ("domain".into(), domain_text.clone()),
            ("objects".into(), objs.clone()),
            ("scene".into(), scene_text.clone()),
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
    // 1. Resolve.
    let resolved = talk.stage(
        "resolve",
        prompt(RESOLVE, &slots(&[])),
        "text",
        req.attempts,
        &mut |b| {
            if b.trim().is_empty() {
                Err("the resolved task is empty".into())
            } else {
                Ok(b.trim().to_string())
            }
        },
    )?;
    // 2. Classify.
    let mut classes = (false, false);
    talk.stage(
        "classify",
        prompt(CLASSIFY, &slots(&[("resolved", &resolved)])),
        "json",
        req.attempts,
        &mut |b| {
            let v: Value = serde_json::from_str(b).map_err(|e| format!("not JSON: {e}"))?;
            match (v["implication"].as_bool(), v["global"].as_bool()) {
                (Some(i), Some(g)) => {
                    classes = (i, g);
                    Ok(String::new())
                }
                _ => Err("expected {\"implication\": true|false, \"global\": true|false}".into()),
            }
        },
    )?;
    // 3. The goal, checked by loading the problem with it.
    let mut problem = String::new();
    let goal = talk.stage(
        "goal",
        prompt(GOAL, &slots(&[("resolved", &resolved)])),
        "pddl",
        req.attempts,
        &mut |b| {
            if !b.trim_start().to_lowercase().starts_with("(:goal") {
                return Err("the answer must be one `(:goal ...)` form".into());
            }
            let Some(p) = replace_goal(&problem_text, b) else {
                return Err("the problem has no `(:goal ...)` to replace".into());
            };
            let mut s = Sources::new();
            let inputs = TaskInputs {
                domain: Input::text("domain.pddl", domain_text.clone()),
                problem: Some(Input::text("problem.pddl", p.clone())),
                spec: None,
                scene: None,
            };
            let _ = pipeline::check(&mut s, &inputs);
            s.diags.coalesce();
            if s.diags.has_errors() {
                return Err(render_text(&s.map, &s.diags, false));
            }
            problem = p;
            Ok(b.trim().to_string())
        },
    )?;
    // 4. Orders and prohibitions, checked against the task with the new goal.
    let spec = if classes.0 || classes.1 {
        let what = match classes {
            (true, true) => "implication and global constraints",
            (true, false) => "implication constraints",
            _ => "global constraints",
        };
        talk.stage(
            "translate",
            prompt(
                TRANSLATE,
                &slots(&[("resolved", &resolved), ("classes", what)]),
            ),
            "castl",
            req.attempts,
            &mut |b| {
                let mut s = Sources::new();
                let inputs = TaskInputs {
                    domain: Input::text("domain.pddl", domain_text.clone()),
                    problem: Some(Input::text("problem.pddl", problem.clone())),
                    spec: Some(Input::text("spec.castl", b.to_string())),
                    scene: Some(Input::text("scene.json", scene_text.clone())),
                };
                let _ = pipeline::check(&mut s, &inputs);
                s.diags.coalesce();
                if worth(&s.diags) {
                    return Err(render_text(&s.map, &s.diags, false));
                }
                Ok(format!("{}\n", b.trim()))
            },
        )?
    } else {
        String::new()
    };
    Ok(Translation {
        resolved,
        implication: classes.0,
        global: classes.1,
        goal,
        problem,
        spec,
        stages: talk.stages,
        usage: talk.usage,
    })
}
