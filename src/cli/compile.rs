//! `castl compile --target smtlib`: the planning encoding as SMT-LIB 2.6 text.

use super::{Session, TaskArgs, prepare};
use crate::back::smtlib::TextOutlet;
use crate::encode::Encoder;
use std::path::Path;

#[derive(Debug, Clone, Copy)]
pub struct Options {
    pub horizon: usize,
    pub incremental: bool,
}

pub fn run_smtlib(t: &TaskArgs, opts: Options, output: Option<&Path>) -> u8 {
    let mut s = Session::new();
    let p = match prepare(&mut s, t) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let title = format!(
        "castl {}: {} / {}, {} fluents, {} ground actions, {} constraints; {} up to horizon {}",
        env!("CARGO_PKG_VERSION"),
        p.task.domain.name,
        p.task.problem.name,
        p.grounded.fluents.len(),
        p.grounded.actions.len(),
        p.grounded.constraints.len(),
        if opts.incremental {
            "every horizon"
        } else {
            "one check"
        },
        opts.horizon
    );
    // Streamed: a long horizon never sits in memory whole. To a file through a temporary,
    // renamed into place at the end.
    let (sink, pending): (Box<dyn std::io::Write>, _) = match output {
        Some(path) => {
            let inputs = s.paths.clone();
            match crate::pipeline::output::create(path, &inputs) {
                Ok((f, pending)) => (Box::new(std::io::BufWriter::new(f)), Some(pending)),
                Err(d) => {
                    s.diags.push(*d);
                    s.print_diagnostics();
                    return super::EXIT_BAD_INPUT;
                }
            }
        }
        None => (Box::new(std::io::BufWriter::new(std::io::stdout())), None),
    };
    s.print_diagnostics();
    let mut e = Encoder::new(&p.grounded, TextOutlet::streaming(&title, sink));
    if opts.incremental {
        for h in 0..=opts.horizon {
            e.check(h);
        }
    } else {
        e.check(opts.horizon);
    }
    let written = e.out.finish();
    drop(e);
    match (written, pending) {
        (Err(e), _) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(141),
        (Err(e), _) => {
            errln!("error[E0901]: cannot write the SMT-LIB text: {e}");
            super::EXIT_BAD_INPUT
        }
        (Ok(()), Some(pending)) => match pending.commit() {
            Ok(()) => super::EXIT_OK,
            Err(d) => {
                s.diags.push(*d);
                s.print_diagnostics();
                super::EXIT_BAD_INPUT
            }
        },
        (Ok(()), None) => super::EXIT_OK,
    }
}

/// The task with its constraints compiled away, or the diagnostics of what cannot be.
pub fn classical(
    s: &mut Session,
    p: &crate::pipeline::Prepared,
    opts: crate::back::classical::Options,
) -> Option<crate::back::classical::Classical> {
    use crate::back::classical::{compile, compile_lifted};
    use crate::diag::{Diagnostic, codes};
    let compiled = if opts.ground {
        compile(&p.grounded, &p.task.domain.name, &p.task.problem.name, opts)
    } else {
        compile_lifted(&p.task, &p.grounded, opts)
    };
    match compiled {
        Ok(c) => {
            if c.stats.soft_left_out > 0 {
                errln!(
                    "note: {} soft constraint(s) (preferences) left out: classical PDDL has no preferences",
                    c.stats.soft_left_out
                );
            }
            Some(c)
        }
        Err(bad) => {
            for b in bad {
                let gc = &p.grounded.constraints[b.constraint];
                let c = &p.spec.constraints[gc.index];
                let msg = format!(
                    "unsupported in classical PDDL: `{}` counts steps, which needs a counter the compilation does not build",
                    b.what
                );
                let d = match c.loc.0 {
                    Some(sp) => {
                        Diagnostic::error(codes::UNSUPPORTED, sp, msg).with_label("this constraint")
                    }
                    None => Diagnostic::error_nowhere(codes::UNSUPPORTED, msg),
                };
                s.diags.push(d.with_help(
                    "`castl solve` handles step-counting constraints; or compile without this one",
                ));
            }
            s.print_diagnostics();
            None
        }
    }
}

/// `castl compile --target pddl -o DIR`.
pub fn run_pddl(t: &TaskArgs, opts: crate::back::classical::Options, dir: &Path) -> u8 {
    let mut s = Session::new();
    let p = match prepare(&mut s, t) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let Some(c) = classical(&mut s, &p, opts) else {
        return super::EXIT_BAD_INPUT;
    };
    if !write_pair(&mut s, dir, &c.domain, &c.problem) {
        return super::EXIT_BAD_INPUT;
    }
    let form = if opts.ground {
        "ground".to_string()
    } else {
        format!("{} lifted", c.stats.lifted)
    };
    errln!(
        "wrote {}/domain.pddl and problem.pddl: {} actions ({form}; {} dropped), {} monitor fluents, {} precondition literals",
        dir.display(),
        c.stats.actions,
        c.stats.dropped,
        c.stats.monitors,
        c.stats.precondition_literals
    );
    super::EXIT_OK
}

/// `castl compile --target pddl3 -o DIR`.
pub fn run_pddl3(t: &TaskArgs, dir: &Path) -> u8 {
    use crate::back::pddl::{print_domain, print_problem};
    use crate::diag::{Diagnostic, codes};
    let mut s = Session::new();
    let p = match prepare(&mut s, t) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let out = match crate::back::pddl3::lower(&p.task, &p.spec, &p.scene, &p.grounded) {
        Ok(o) => o,
        Err(bad) => {
            for b in bad {
                let c = &p.spec.constraints[b.constraint];
                let msg = format!("unsupported in PDDL3: {}", b.what);
                let d = match c.loc.0 {
                    Some(sp) => {
                        Diagnostic::error(codes::UNSUPPORTED, sp, msg).with_label("this constraint")
                    }
                    None => Diagnostic::error_nowhere(codes::UNSUPPORTED, msg),
                };
                s.diags
                    .push(d.with_help("make it hard (drop `prefer`), or solve with `castl solve`"));
            }
            s.print_diagnostics();
            return super::EXIT_BAD_INPUT;
        }
    };
    let domain = print_domain(&out.domain);
    let problem = print_problem(&out.domain, &out.problem);
    if !write_pair(&mut s, dir, &domain, &problem) {
        return super::EXIT_BAD_INPUT;
    }
    errln!(
        "wrote {}/domain.pddl and problem.pddl (PDDL3)",
        dir.display()
    );
    super::EXIT_OK
}

/// `DIR/domain.pddl` and `DIR/problem.pddl`, both or neither, never over an input.
fn write_pair(s: &mut Session, dir: &Path, domain: &str, problem: &str) -> bool {
    if let Err(e) = std::fs::create_dir_all(dir) {
        errln!("error[E0901]: cannot create {}: {e}", dir.display());
        return false;
    }
    let files = [
        (dir.join("domain.pddl"), domain),
        (dir.join("problem.pddl"), problem),
    ];
    if super::write_files(&files, s) {
        true
    } else {
        s.print_diagnostics();
        false
    }
}
