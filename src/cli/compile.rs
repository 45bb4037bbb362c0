//! `castl compile --target smtlib`: the planning encoding as SMT-LIB 2.6 text.

use super::plan_task::prepare;
use super::{Session, TaskArgs, finish};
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
    let mut e = Encoder::new(&p.grounded, TextOutlet::new(&title));
    if opts.incremental {
        for h in 0..=opts.horizon {
            e.check(h);
        }
    } else {
        e.check(opts.horizon);
    }
    let text = std::mem::take(&mut e.out.text);
    finish(s, output, &text)
}
