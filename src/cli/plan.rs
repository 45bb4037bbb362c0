//! `castl plan --planner fd|CMD`: compiles the constraints away, runs an external classical
//! planner on the result, maps its plan back to the original actions and validates it against
//! the original task and constraints before printing it.

use super::plan_task::{plan_of, prepare};
use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, EXIT_OK, Session, TaskArgs, write_output};
use crate::ir::fmt_number;
use crate::validate::{Options, validate};
use std::fmt::Write;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Exit code: the planner's plan fails validation against the original task.
pub const EXIT_INVALID_PLAN: u8 = 3;
/// Exit code: the planner crashed, could not be run, or answered nothing castl can read.
pub const EXIT_PLANNER_FAILED: u8 = 4;
/// Exit code: the planner ran out of time.
pub const EXIT_TIMEOUT: u8 = 5;

#[derive(Debug, Clone)]
pub struct PlanOptions {
    pub planner: String,
    pub planner_args: Option<String>,
    pub python: String,
    pub timeout: Option<f64>,
    pub keep: bool,
}

/// The command line, with the temporary files in place.
fn command(opts: &PlanOptions, dir: &Path) -> Result<(Command, String), String> {
    let (d, p, plan) = (
        dir.join("domain.pddl"),
        dir.join("problem.pddl"),
        dir.join("plan"),
    );
    if opts.planner == "fd" {
        let script = super::bench::fd_script(&opts.python).ok_or_else(|| {
            format!(
                "`{}` has no Fast Downward: install it with `{} -m pip install up-fast-downward` (or pass --python)",
                opts.python, opts.python
            )
        })?;
        let mut c = Command::new(&opts.python);
        c.arg(&script).arg("--plan-file").arg(&plan);
        let args = opts
            .planner_args
            .clone()
            .unwrap_or_else(|| "--alias lama-first".into());
        c.args(args.split_whitespace());
        c.arg(&d).arg(&p);
        let shown = format!(
            "{} {} --plan-file {} {args} {} {}",
            opts.python,
            script.display(),
            plan.display(),
            d.display(),
            p.display()
        );
        Ok((c, shown))
    } else {
        let cmd = opts
            .planner
            .replace("{domain}", &d.to_string_lossy())
            .replace("{problem}", &p.to_string_lossy())
            .replace("{plan}", &plan.to_string_lossy());
        let mut c = Command::new("sh");
        c.arg("-c").arg(&cmd);
        Ok((c, cmd))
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

pub fn run(t: &TaskArgs, opts: &PlanOptions, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
    let p = match prepare(&mut s, t) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let Some(c) = super::compile::classical(&mut s, &p, false) else {
        return EXIT_BAD_INPUT;
    };
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let dir = std::env::temp_dir().join(format!("castl-plan-{}-{nanos}", std::process::id()));
    let code = run_in(&mut s, &p, &c, opts, &dir, output);
    if opts.keep {
        eprintln!("kept {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(&dir);
    }
    code
}

fn run_in(
    s: &mut Session,
    p: &super::plan_task::Prepared,
    c: &crate::back::classical::Classical,
    opts: &PlanOptions,
    dir: &Path,
    output: Option<&Path>,
) -> u8 {
    if let Err(e) = std::fs::create_dir_all(dir)
        .and_then(|_| std::fs::write(dir.join("domain.pddl"), &c.domain))
        .and_then(|_| std::fs::write(dir.join("problem.pddl"), &c.problem))
    {
        eprintln!("error[E0901]: cannot write {}: {e}", dir.display());
        return EXIT_BAD_INPUT;
    }
    let (mut cmd, shown) = match command(opts, dir) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return EXIT_PLANNER_FAILED;
        }
    };
    let log = dir.join("planner.log");
    let Ok(logf) = std::fs::File::create(&log) else {
        eprintln!("error[E0901]: cannot write {}", log.display());
        return EXIT_BAD_INPUT;
    };
    let Ok(logf2) = logf.try_clone() else {
        return EXIT_BAD_INPUT;
    };
    let start = Instant::now();
    let child = cmd
        .current_dir(dir)
        .process_group(0)
        .stdin(Stdio::null())
        .stdout(logf)
        .stderr(logf2)
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: the planner could not be started: {e}\n  command: {shown}");
            return EXIT_PLANNER_FAILED;
        }
    };
    let limit = opts.timeout.map(Duration::from_secs_f64);
    let status = loop {
        match child.try_wait() {
            Ok(Some(st)) => break Some(st),
            Ok(None) if limit.is_some_and(|l| start.elapsed() > l) => {
                super::kill_group(&mut child);
                let _ = child.wait();
                break None;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(_) => break None,
        }
    };
    let secs = start.elapsed().as_secs_f64();
    let tail = || {
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(8)..].join("\n    ")
    };
    let Some(status) = status else {
        eprintln!(
            "no plan: the planner ran out of time after {secs:.1} s (--timeout)\n  command: {shown}"
        );
        return EXIT_TIMEOUT;
    };
    let Some(pf) = plan_file(dir) else {
        let code = status.code();
        // Fast Downward: 10 translator proved unsolvable, 11 search proved unsolvable, 12
        // search found nothing (incomplete).
        let fd = opts.planner == "fd";
        return match code {
            Some(10) | Some(11) if fd => {
                eprintln!(
                    "no plan: the planner proved the compiled task unsolvable, so no plan satisfies the goal and the constraints"
                );
                EXIT_NEGATIVE
            }
            Some(12) if fd => {
                eprintln!("no plan: the planner's (incomplete) search found none");
                EXIT_NEGATIVE
            }
            Some(0) if !fd => {
                eprintln!("no plan: the planner finished without writing one");
                EXIT_NEGATIVE
            }
            _ => {
                eprintln!(
                    "error: the planner failed (exit {}) without a plan\n  command: {shown}\n  last lines of its output:\n    {}",
                    code.map_or("by a signal".to_string(), |c| c.to_string()),
                    tail()
                );
                EXIT_PLANNER_FAILED
            }
        };
    };
    let text = std::fs::read_to_string(&pf).unwrap_or_default();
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
            .trim()
            .to_ascii_lowercase();
        match by_name.get(name.as_str()) {
            Some(&g) => actions.push(g),
            None => {
                eprintln!(
                    "error: the planner's plan names `{l}` (line {}), which is not an action of the compiled task\n  plan file: {}",
                    i + 1,
                    pf.display()
                );
                return EXIT_PLANNER_FAILED;
            }
        }
    }
    let plan = plan_of(p, &actions);
    let v = validate(&p.task, Some(&p.spec), &p.scene, &plan, Options::default());
    if !v.valid {
        eprintln!(
            "error: the planner's plan, mapped back, fails validation against the original task and constraints:"
        );
        for f in &v.failures {
            eprintln!("  step {:?} {:?}: {}", f.step, f.action, f.message);
        }
        return EXIT_INVALID_PLAN;
    }
    let mut out = String::new();
    for st in &plan.steps {
        let _ = writeln!(out, "{}", st.text);
    }
    let cost = if v.unit_cost {
        format!("{} (unit cost)", fmt_number(v.cost))
    } else {
        fmt_number(v.cost)
    };
    let _ = writeln!(out, "; cost = {cost}");
    let _ = writeln!(
        out,
        "; castl: planner `{}` in {secs:.2} s on the compiled task ({} actions, {} monitor fluents), validated: Plan valid",
        opts.planner, c.stats.actions, c.stats.monitors
    );
    if write_output(output, &out, s) {
        EXIT_OK
    } else {
        s.print_diagnostics();
        EXIT_BAD_INPUT
    }
}
