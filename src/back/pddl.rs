//! The canonical PDDL printer: IR to PDDL text (`castl fmt`). Lower case, two-space indent,
//! sections in a fixed order, and lists broken over lines only when they do not fit in
//! [`WIDTH`] columns. Parsing the output gives back the same IR.

use crate::ir::*;
use std::fmt::Write;

/// Lines longer than this are broken at list boundaries.
pub const WIDTH: usize = 100;

/// Prints a domain.
pub fn print_domain(d: &Domain) -> String {
    let fd = FormulaDisplay::new(d, None);
    let mut out = format!("(define (domain {})\n", d.name);
    if !d.requirements.is_empty() {
        let rs: Vec<&str> = d.requirements.iter().map(|r| r.name()).collect();
        section(&mut out, &format!("(:requirements {})", rs.join(" ")));
    }
    if d.types.len() > 1 {
        let types: Vec<(&str, TypeSpec)> = d.types[1..]
            .iter()
            .map(|t| (t.name.as_str(), TypeSpec(t.parents.clone())))
            .collect();
        // Parents are always written, `- object` included, so the hierarchy reads back the same.
        let mut s = String::from("(:types");
        let mut i = 0;
        while i < types.len() {
            let mut j = i;
            while j < types.len() && types[j].1 == types[i].1 {
                j += 1;
            }
            for t in &types[i..j] {
                let _ = write!(s, " {}", t.0);
            }
            let _ = write!(s, " - {}", d.spec_name(&types[i].1));
            i = j;
        }
        s.push(')');
        section(&mut out, &s);
    }
    if !d.constants.is_empty() {
        let cs = d
            .constants
            .iter()
            .map(|o| (o.name.as_str(), &o.ty))
            .collect();
        section(&mut out, &format!("(:constants {})", fd.typed(cs)));
    }
    if !d.predicates.is_empty() {
        let mut s = String::from("(:predicates");
        for p in &d.predicates {
            let ps = fd.params(&p.params);
            let _ = write!(
                s,
                " ({}{}{})",
                p.name,
                if ps.is_empty() { "" } else { " " },
                ps
            );
        }
        s.push(')');
        section(&mut out, &s);
    }
    if !d.functions.is_empty() {
        let mut s = String::from("(:functions");
        for f in &d.functions {
            let ps = fd.params(&f.params);
            let ty = match &f.ty {
                FunctionType::Number => "number".to_string(),
                FunctionType::Object(t) => d.spec_name(t),
            };
            let _ = write!(
                s,
                " ({}{}{}) - {ty}",
                f.name,
                if ps.is_empty() { "" } else { " " },
                ps
            );
        }
        s.push(')');
        section(&mut out, &s);
    }
    if let Some(c) = &d.constraints {
        section(&mut out, &format!("(:constraints {})", fd.constraint(c)));
    }
    for dv in &d.derived {
        let head = d.pred(dv.pred);
        let ps = fd.params(&dv.params);
        section(
            &mut out,
            &format!(
                "(:derived ({}{}{}) {})",
                head.name,
                if ps.is_empty() { "" } else { " " },
                ps,
                fd.formula(&dv.body)
            ),
        );
    }
    for a in &d.actions {
        let _ = writeln!(out, "  (:action {}", a.name);
        let _ = writeln!(out, "    :parameters ({})", fd.params(&a.params));
        if !a.vars.is_empty() {
            let _ = writeln!(out, "    :vars ({})", fd.params(&a.vars));
        }
        field(&mut out, ":precondition", &fd.formula(&a.precondition));
        field(&mut out, ":effect", &fd.effect(&a.effect));
        out.pop();
        out.push_str(")\n");
    }
    out.push_str(")\n");
    out
}

/// Prints a problem of a domain.
pub fn print_problem(d: &Domain, p: &Problem) -> String {
    let fd = FormulaDisplay::new(d, Some(p));
    let mut out = format!("(define (problem {})\n", p.name);
    section(&mut out, &format!("(:domain {})", p.domain_name));
    if !p.requirements.is_empty() {
        let rs: Vec<&str> = p.requirements.iter().map(|r| r.name()).collect();
        section(&mut out, &format!("(:requirements {})", rs.join(" ")));
    }
    if !p.objects.is_empty() {
        let os = p.objects.iter().map(|o| (o.name.as_str(), &o.ty)).collect();
        section(&mut out, &format!("(:objects {})", fd.typed(os)));
    }
    let mut init = String::from("(:init");
    for a in &p.init {
        let _ = write!(init, " {}", fd.ground_atom(a));
    }
    for n in &p.numeric_init {
        let args: Vec<Term> = n.args.iter().map(|&o| Term::Obj(o)).collect();
        let _ = write!(
            init,
            " (= {} {})",
            fd.num_expr(&NumExpr::Fluent(n.func, args)),
            fmt_number(n.value)
        );
    }
    init.push(')');
    section(&mut out, &init);
    section(&mut out, &format!("(:goal {})", fd.formula(&p.goal)));
    if let Some(c) = &p.constraints {
        section(&mut out, &format!("(:constraints {})", fd.constraint(c)));
    }
    if let Some(m) = &p.metric {
        let o = match m.optimization {
            Optimization::Minimize => "minimize",
            Optimization::Maximize => "maximize",
        };
        section(&mut out, &format!("(:metric {o} {})", fd.num_expr(&m.expr)));
    }
    out.push_str(")\n");
    out
}

fn section(out: &mut String, one_line: &str) {
    layout(out, one_line, 2);
    out.push('\n');
}

fn field(out: &mut String, key: &str, value: &str) {
    let _ = write!(out, "    {key} ");
    let mut v = String::new();
    layout(&mut v, value, 4 + key.len() + 1);
    out.push_str(v.trim_start());
    out.push('\n');
}

/// A token tree of printed text, for layout only.
enum Tree<'a> {
    Atom(&'a str),
    List(Vec<Tree<'a>>),
}

fn tree(text: &str) -> Vec<Tree<'_>> {
    fn list<'a>(toks: &mut std::iter::Peekable<impl Iterator<Item = &'a str>>) -> Vec<Tree<'a>> {
        let mut out = Vec::new();
        while let Some(t) = toks.next() {
            match t {
                "(" => out.push(Tree::List(list(toks))),
                ")" => return out,
                a => out.push(Tree::Atom(a)),
            }
        }
        out
    }
    let mut toks: Vec<&str> = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        match c {
            '(' | ')' | ' ' | '\n' => {
                if let Some(s) = start.take() {
                    toks.push(&text[s..i]);
                }
                if c == '(' || c == ')' {
                    toks.push(&text[i..i + 1]);
                }
            }
            _ => {
                if start.is_none() {
                    start = Some(i);
                }
            }
        }
    }
    if let Some(s) = start {
        toks.push(&text[s..]);
    }
    list(&mut toks.into_iter().peekable())
}

fn flat(t: &Tree<'_>, out: &mut String) {
    match t {
        Tree::Atom(a) => out.push_str(a),
        Tree::List(xs) => {
            out.push('(');
            for (i, x) in xs.iter().enumerate() {
                if i > 0 {
                    out.push(' ');
                }
                flat(x, out);
            }
            out.push(')');
        }
    }
}

/// Writes `text` at `indent`: on one line if it fits, else each element of a too-long list on
/// its own line. Heads stay with their first atoms (`(:action name`, `(forall (?x - t)`).
fn layout(out: &mut String, text: &str, indent: usize) {
    for t in tree(text) {
        out.push_str(&" ".repeat(indent));
        write_tree(out, &t, indent);
    }
}

fn write_tree(out: &mut String, t: &Tree<'_>, indent: usize) {
    let mut one = String::new();
    flat(t, &mut one);
    let Tree::List(xs) = t else {
        out.push_str(&one);
        return;
    };
    if indent + one.len() <= WIDTH || xs.len() <= 1 {
        out.push_str(&one);
        return;
    }
    // A typed list of atoms (`a b - t c - u`): one type group per line.
    if xs.iter().all(|x| matches!(x, Tree::Atom(_)))
        && xs.iter().any(|x| matches!(x, Tree::Atom("-")))
    {
        let Tree::Atom(head) = &xs[0] else { return };
        out.push('(');
        out.push_str(head);
        let mut line = String::new();
        let mut k = 1;
        while k < xs.len() {
            let Tree::Atom(a) = &xs[k] else { break };
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(a);
            if *a == "-" && k + 1 < xs.len() {
                if let Tree::Atom(t) = &xs[k + 1] {
                    line.push(' ');
                    line.push_str(t);
                }
                k += 1;
                out.push('\n');
                out.push_str(&" ".repeat(indent + 2));
                out.push_str(&std::mem::take(&mut line));
            }
            k += 1;
        }
        if !line.is_empty() {
            out.push('\n');
            out.push_str(&" ".repeat(indent + 2));
            out.push_str(&line);
        }
        out.push(')');
        return;
    }
    // Keep the head and the atoms (and a quantifier's variable list) that follow it on the first line.
    out.push('(');
    let mut i = 0;
    while i < xs.len() {
        let keep = match &xs[i] {
            Tree::Atom(_) => i == 0 || matches!(xs[i - 1], Tree::Atom(_)),
            Tree::List(_) => {
                i == 1 && matches!(&xs[0], Tree::Atom(h) if matches!(*h, "forall" | "exists"))
            }
        };
        if !keep {
            break;
        }
        if i > 0 {
            out.push(' ');
        }
        let mut s = String::new();
        flat(&xs[i], &mut s);
        out.push_str(&s);
        i += 1;
    }
    for x in &xs[i..] {
        out.push('\n');
        out.push_str(&" ".repeat(indent + 2));
        write_tree(out, x, indent + 2);
    }
    out.push(')');
}
