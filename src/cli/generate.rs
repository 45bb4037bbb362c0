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
            &format!("{} rooms, {} obstacles asked", p.rooms, p.obstacles),
        ),
        Err(e) => {
            errln!("error: {e}");
            EXIT_BAD_INPUT
        }
    }
}

/// A generated task as the pipeline reads it: the three texts, named as `-o` writes them.
/// Checks a generated task with castl's own front end and the TAMP checks, then writes it.
fn write(g: &generate::Generated, out: &Path, what: &str) -> u8 {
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
