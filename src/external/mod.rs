//! External planners: Fast Downward (from `pip install up-fast-downward`) or any command
//! line, run on castl's classical compilation in a directory of their own and their own
//! process group (killed whole past the time limit: Fast Downward's driver runs the search
//! as a child), and their plan read back as ground actions of the original task.
//!
//! Errors here are process-level, not located in an input: one [`PlanError`] each
//! (`thiserror`), which `cli` turns into a message and an exit code.

use crate::back::classical::Classical;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Which planner to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Planner {
    /// Fast Downward through `python`, with these arguments (default `--alias lama-first`).
    FastDownward {
        python: String,
        args: Option<String>,
    },
    /// A shell command with `{domain}`, `{problem}` and `{plan}` replaced by paths.
    Command(String),
}

impl Planner {
    /// `fd` is Fast Downward; anything else is a command template.
    pub fn from_name(name: &str, python: &str, args: Option<String>) -> Planner {
        if name == "fd" {
            Planner::FastDownward {
                python: python.to_string(),
                args,
            }
        } else {
            Planner::Command(name.to_string())
        }
    }
}

/// Why an external planner gave no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error(
        "`{python}` has no Fast Downward: install it with `{python} -m pip install up-fast-downward` (or pass --python)"
    )]
    NoFastDownward { python: String },
    #[error("cannot write {path}: {why}")]
    CannotWrite { path: String, why: String },
    #[error("the planner could not be started: {why}\n  command: {command}")]
    CannotStart { why: String, command: String },
    #[error("the planner ran out of time after {secs:.1} s (--timeout)\n  command: {command}")]
    Timeout { secs: f64, command: String },
    #[error("the planner wrote a plan file that is not text (binary or not UTF-8): {file}")]
    Unreadable { file: String },
    #[error("interrupted: the planner was stopped")]
    Interrupted,
    #[error(
        "the planner proved the compiled task unsolvable, so no plan satisfies the goal and the constraints"
    )]
    Unsolvable,
    #[error("the planner's (incomplete) search found none")]
    NoneFound,
    #[error("the planner finished without writing one")]
    NoPlanWritten,
    #[error(
        "the planner failed (exit {code}) without a plan\n  command: {command}\n  last lines of its output:\n    {tail}"
    )]
    Failed {
        code: String,
        command: String,
        tail: String,
    },
    #[error(
        "the planner's plan names `{step}` (line {line}), which is not an action of the compiled task\n  plan file: {file}"
    )]
    UnknownAction {
        step: String,
        line: usize,
        file: String,
    },
}

impl PlanError {
    /// Whether this is a verdict (no plan exists, or the search found none) rather than a
    /// failure of the planner or of its surroundings.
    pub fn is_verdict(&self) -> bool {
        matches!(
            self,
            PlanError::Unsolvable | PlanError::NoneFound | PlanError::NoPlanWritten
        )
    }
}

/// A plan from an external planner, as ground actions of the original task.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalPlan {
    pub actions: Vec<usize>,
    /// The planner's wall time.
    pub secs: f64,
}

/// Where up-fast-downward keeps `fast-downward.py`, asked of the interpreter.
pub fn fd_script(python: &str) -> Option<PathBuf> {
    let o = Command::new(python)
        .args([
            "-c",
            // find_spec, not import: the package's __init__ needs unified-planning, which
            // `pip install up-fast-downward` does not bring; the planner itself does not.
            "import os, importlib.util as u; s = u.find_spec('up_fast_downward'); print(os.path.join(os.path.dirname(s.origin), 'downward', 'fast-downward.py') if s else '')",
        ])
        .output()
        .ok()?;
    let path = PathBuf::from(String::from_utf8_lossy(&o.stdout).trim());
    path.is_file().then_some(path)
}

/// Set when the user asks castl to stop (SIGINT, SIGTERM; see [`stop_on_signals`]): the
/// planner's whole process group is killed at the next poll and `run` returns
/// [`PlanError::Interrupted`], so the caller can clean up.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Turns SIGINT and SIGTERM into a request to stop the planner (once per process; later
/// calls do nothing).
pub fn stop_on_signals() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst));
    });
}

fn interrupted() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst)
}

/// Ends a process started in its own process group (`process_group(0)`), with everything
/// it started.
pub fn kill_group(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-KILL", "--", &format!("-{}", child.id())])
        .status();
    let _ = child.kill();
}

/// Waits for a child started in its own process group, killing the group past `limit`.
/// Gives the exit status (`None`: killed at the limit, or lost) and the wall time.
pub fn wait_limited(
    child: &mut Child,
    start: Instant,
    limit: Option<Duration>,
) -> (Option<ExitStatus>, f64) {
    wait_watching(child, start, limit, Duration::from_millis(5), &mut |_| {})
}

/// The same, polling every `every` and calling `watch` with the child's pid before each
/// poll while it runs (the memory bench samples its high-water mark there).
pub fn wait_watching(
    child: &mut Child,
    start: Instant,
    limit: Option<Duration>,
    every: Duration,
    watch: &mut dyn FnMut(u32),
) -> (Option<ExitStatus>, f64) {
    let status = loop {
        watch(child.id());
        match child.try_wait() {
            Ok(Some(st)) => break Some(st),
            Ok(None) if interrupted() || limit.is_some_and(|l| start.elapsed() > l) => {
                kill_group(child);
                let _ = child.wait();
                break None;
            }
            Ok(None) => std::thread::sleep(every),
            Err(_) => break None,
        }
    };
    (status, start.elapsed().as_secs_f64())
}

/// The command line, with the temporary files in place, and how to show it.
fn command(planner: &Planner, dir: &Path) -> Result<(Command, String), PlanError> {
    let (d, p, plan) = (
        dir.join("domain.pddl"),
        dir.join("problem.pddl"),
        dir.join("plan"),
    );
    match planner {
        Planner::FastDownward { python, args } => {
            let script = fd_script(python).ok_or_else(|| PlanError::NoFastDownward {
                python: python.clone(),
            })?;
            let mut c = Command::new(python);
            c.arg(&script).arg("--plan-file").arg(&plan);
            let args = args.clone().unwrap_or_else(|| "--alias lama-first".into());
            c.args(args.split_whitespace());
            c.arg(&d).arg(&p);
            let shown = format!(
                "{python} {} --plan-file {} {args} {} {}",
                script.display(),
                plan.display(),
                d.display(),
                p.display()
            );
            Ok((c, shown))
        }
        Planner::Command(template) => {
            let cmd = template
                .replace("{domain}", &d.to_string_lossy())
                .replace("{problem}", &p.to_string_lossy())
                .replace("{plan}", &plan.to_string_lossy());
            let mut c = Command::new("sh");
            c.arg("-c").arg(&cmd);
            Ok((c, cmd))
        }
    }
}

/// The plan file the planner wrote: `plan`, or the last of `plan.1`, `plan.2`, ... (anytime
/// configurations write one per improvement).
fn plan_file(dir: &Path) -> Option<PathBuf> {
    let one = dir.join("plan");
    if one.is_file() {
        return Some(one);
    }
    (1..1000)
        .map(|i| dir.join(format!("plan.{i}")))
        .take_while(|p| p.is_file())
        .last()
}

/// Writes the compiled task into `dir`, runs the planner there (its output in
/// `dir/planner.log`) and maps its plan back by name to the original ground actions.
pub fn run(
    c: &Classical,
    planner: &Planner,
    dir: &Path,
    timeout: Option<f64>,
) -> Result<ExternalPlan, PlanError> {
    let cannot_write = |path: &Path, e: std::io::Error| PlanError::CannotWrite {
        path: path.display().to_string(),
        why: e.to_string(),
    };
    std::fs::create_dir_all(dir)
        .and_then(|_| std::fs::write(dir.join("domain.pddl"), &c.domain))
        .and_then(|_| std::fs::write(dir.join("problem.pddl"), &c.problem))
        .map_err(|e| cannot_write(dir, e))?;
    let (mut cmd, shown) = command(planner, dir)?;
    let log = dir.join("planner.log");
    let logf = std::fs::File::create(&log).map_err(|e| cannot_write(&log, e))?;
    let logf2 = logf.try_clone().map_err(|e| cannot_write(&log, e))?;
    let start = Instant::now();
    let mut child = cmd
        .current_dir(dir)
        .process_group(0)
        .stdin(Stdio::null())
        .stdout(logf)
        .stderr(logf2)
        .spawn()
        .map_err(|e| PlanError::CannotStart {
            why: e.to_string(),
            command: shown.clone(),
        })?;
    // A limit too large to represent (or not a number) means no limit.
    let limit = timeout.and_then(|t| Duration::try_from_secs_f64(t).ok());
    let (status, secs) = wait_limited(&mut child, start, limit);
    if interrupted() {
        return Err(PlanError::Interrupted);
    }
    let Some(status) = status else {
        return Err(PlanError::Timeout {
            secs,
            command: shown,
        });
    };
    let Some(pf) = plan_file(dir) else {
        let code = status.code();
        // Fast Downward: 10 translator proved unsolvable, 11 search proved unsolvable, 12
        // search found nothing (incomplete).
        let fd = matches!(planner, Planner::FastDownward { .. });
        return Err(match code {
            Some(10) | Some(11) if fd => PlanError::Unsolvable,
            Some(12) if fd => PlanError::NoneFound,
            Some(0) if !fd => PlanError::NoPlanWritten,
            _ => {
                let text = std::fs::read_to_string(&log).unwrap_or_default();
                let lines: Vec<&str> = text.lines().collect();
                PlanError::Failed {
                    code: code.map_or("by a signal".to_string(), |c| c.to_string()),
                    command: shown,
                    tail: lines[lines.len().saturating_sub(8)..].join("\n    "),
                }
            }
        });
    };
    let text = match std::fs::read(&pf).map(String::from_utf8) {
        Ok(Ok(t)) if !t.contains('\0') => t,
        _ => {
            return Err(PlanError::Unreadable {
                file: pf.display().to_string(),
            });
        }
    };
    let by_name: std::collections::HashMap<&str, usize> =
        c.actions.iter().map(|(n, g)| (n.as_str(), *g)).collect();
    let mut actions = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.split(';').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        let name = l
            .trim_start_matches('(')
            .trim_end_matches(')')
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
            .to_ascii_lowercase();
        match by_name.get(name.as_str()) {
            Some(&g) => actions.push(g),
            None => {
                return Err(PlanError::UnknownAction {
                    step: l.to_string(),
                    line: i + 1,
                    file: pf.display().to_string(),
                });
            }
        }
    }
    Ok(ExternalPlan { actions, secs })
}
