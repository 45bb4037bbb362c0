//! `castl gen`: generated environments, checked by castl's own front end before they are
//! written.

use super::{EXIT_BAD_INPUT, EXIT_OK, Session};
use crate::generate::{self, Class, HouseParams, Params};
use std::path::{Path, PathBuf};

pub fn blocksworld(
    tables: Option<usize>,
    blocks: Option<usize>,
    class: Option<u8>,
    seed: u64,
    out: &Path,
    force: bool,
) -> u8 {
    let base = Params::of_class(Class(class.unwrap_or(1)), seed);
    let p = Params {
        tables: tables.unwrap_or(base.tables),
        blocks: blocks.unwrap_or(base.blocks),
        seed,
    };
    match generate::blocksworld(&p) {
        Ok(g) => write(
            &g,
            out,
            &format!("{} tables, {} blocks", p.tables, p.blocks),
            force,
        ),
        Err(e) => {
            errln!("error: {e}");
            EXIT_BAD_INPUT
        }
    }
}

pub fn housechip(
    rooms: Option<usize>,
    obstacles: Option<usize>,
    class: Option<u8>,
    seed: u64,
    out: &Path,
    force: bool,
) -> u8 {
    let base = HouseParams::of_class(Class(class.unwrap_or(1)), seed);
    let p = HouseParams {
        rooms: rooms.unwrap_or(base.rooms),
        obstacles: obstacles.unwrap_or(base.obstacles),
        seed,
    };
    match generate::housechip(&p) {
        Ok(g) => write(
            &g,
            out,
            &format!("{} rooms, {} obstacles", p.rooms, p.obstacles),
            force,
        ),
        Err(e) => {
            errln!("error: {e}");
            EXIT_BAD_INPUT
        }
    }
}

/// Checks a generated task with castl's own front end and the TAMP checks, then writes it;
/// a file of the same name that holds something else is replaced only with `force`.
fn write(g: &generate::Generated, out: &Path, what: &str, force: bool) -> u8 {
    // What castl writes, castl reads without a complaint.
    let mut s = Session::new();
    let inputs = g.inputs();
    let checked = crate::pipeline::check(&mut s, &inputs);
    let task = checked.task();
    let ok = task.as_ref().is_some_and(|t| {
        !s.diags.has_errors()
            && crate::tamp::check_world(
                t,
                &checked.scene,
                crate::diag::Span::new(crate::diag::FileId(0), 0, 0),
                &mut s.diags,
            )
    });
    if !ok {
        errln!(
            "internal error: the generated task fails castl's own checks; this is a bug in castl, please report it"
        );
        s.print_diagnostics();
        return super::solve::EXIT_INTERNAL;
    }
    if let Err(e) = std::fs::create_dir_all(out) {
        errln!("error[E0901]: cannot create {}: {e}", out.display());
        return EXIT_BAD_INPUT;
    }
    let files: Vec<(PathBuf, &str)> = vec![
        (out.join("domain.pddl"), g.domain),
        (out.join("problem.pddl"), &g.problem),
        (out.join("scene.json"), &g.scene),
    ];
    if !force {
        let differ: Vec<String> = files
            .iter()
            .filter(|(p, text)| std::fs::read(p).is_ok_and(|old| old != text.as_bytes()))
            .map(|(p, _)| crate::pipeline::display_path(p))
            .collect();
        if !differ.is_empty() {
            errln!(
                "error[E0901]: refusing to replace {}: {} something else",
                differ.join(", "),
                if differ.len() == 1 {
                    "it holds"
                } else {
                    "they hold"
                }
            );
            errln!(
                "  = help: give --force to replace them, or -o a new folder; nothing was written"
            );
            return EXIT_BAD_INPUT;
        }
    }
    if !super::write_files(&files, &mut s) {
        s.print_diagnostics();
        return EXIT_BAD_INPUT;
    }
    errln!(
        "wrote {}: {what} (domain.pddl, problem.pddl, scene.json)",
        crate::pipeline::display_path(out)
    );
    EXIT_OK
}
