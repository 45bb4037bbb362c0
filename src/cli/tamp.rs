//! `castl tamp`: the task plan, grounded in arm motions, with the lemmas that motion failures
//! added on the way.

use super::{EXIT_BAD_INPUT, EXIT_NEGATIVE, EXIT_OK, Format, Session, TaskArgs};
use crate::diag::Span;
use crate::pipeline::display_path;
use crate::tamp::{self, Bug, Report, Verdict};
use std::path::PathBuf;

#[derive(Debug, Clone)]
pub struct TampArgs {
    pub seed: u64,
    pub timeout: Option<f64>,
    pub retries: usize,
    pub max_horizon: usize,
    pub format: Format,
    pub out: Option<PathBuf>,
}

pub fn run(t: &TaskArgs, a: &TampArgs) -> u8 {
    let mut s = Session::new();
    let Some(scene_path) = t.scene.as_deref() else {
        errln!(
            "error: castl tamp needs the scene's geometry: give it with --scene (castl gen blocksworld writes one)"
        );
        return EXIT_BAD_INPUT;
    };
    let stop = crate::stop::Stop::within(a.timeout);
    let p = match super::prepare_until(&mut s, t, stop.deadline()) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let file = s.map.find(&display_path(scene_path));
    let scene_span = file.map_or_else(
        || Span::new(crate::diag::FileId(0), 0, 0),
        |f| Span::new(f, 0, 0),
    );
    if !tamp::check_world(&p.task, &p.scene, scene_span, &mut s.diags) {
        s.print_diagnostics();
        return EXIT_BAD_INPUT;
    }
    let opts = tamp::Options {
        seed: a.seed,
        timeout: a.timeout,
        retries: a.retries,
        max_horizon: a.max_horizon,
        ..tamp::Options::default()
    };
    let report = match tamp::tamp_within(&p, &opts, &stop) {
        Ok(r) => r,
        Err(bug) => return internal(&bug),
    };
    if let Some(dir) = &a.out {
        let files = tamp::picture::files(&p.task, &p.scene, &report);
        let files: Vec<(PathBuf, &str)> = files
            .iter()
            .map(|(n, t)| (dir.join(n), t.as_str()))
            .collect();
        if let Err(e) = std::fs::create_dir_all(dir) {
            errln!("error[E0901]: cannot create {}: {e}", display_path(dir));
            return EXIT_BAD_INPUT;
        }
        if !super::write_files(&files, &mut s) {
            s.print_diagnostics();
            return EXIT_BAD_INPUT;
        }
    }
    let code = match report.verdict {
        Verdict::Solved { .. } => EXIT_OK,
        Verdict::Infeasible { .. } | Verdict::MotionFailed { .. } => EXIT_NEGATIVE,
        Verdict::NotFound { .. } => super::plan::EXIT_TIMEOUT,
    };
    match a.format {
        Format::Json => {
            let v = tamp::picture::json(&p.task, &report);
            outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }
        Format::Text => text(&report, a),
    }
    code
}

fn internal(bug: &Bug) -> u8 {
    errln!("internal error: {bug}; this is a bug in castl, please report it");
    super::solve::EXIT_INTERNAL
}

fn text(r: &Report, a: &TampArgs) {
    let summary = tamp::picture::summary(r);
    match &r.verdict {
        Verdict::Solved { text, .. } => {
            out!("{text}");
            for line in summary.lines() {
                outln!("; {line}");
            }
        }
        Verdict::Infeasible { .. } | Verdict::NotFound { .. } | Verdict::MotionFailed { .. } => {
            errout!("{summary}");
        }
    }
    errln!("{}", tamp::picture::times(r));
    if let Some(d) = &a.out {
        errln!("wrote trajectories and pictures to {}", display_path(d));
    }
}
