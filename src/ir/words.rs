//! The checked spec in plain words: one sentence per constraint, deterministic, for people and
//! for the LLM front end's semantic check (the model compares these sentences with what the
//! user asked). The wording is mechanical on purpose: predicates and actions keep their PDDL
//! names (dashes and underscores read as spaces), objects are named with their type, and each
//! operator has one fixed phrase that says its PDDL3 meaning.

use super::spec::{AttrTest, Body, CmpOp, Operand, Quant, Reading, SFormula, Spec, SpecConstraint};
use super::{Atom, Formula, Param, Task, Term};

/// Reads a spec's constraints as sentences, one per constraint.
pub fn spec_sentences(task: &Task, spec: &Spec) -> Vec<String> {
    let w = Words { task };
    spec.constraints.iter().map(|c| w.constraint(c)).collect()
}

/// Reads the problem's goal as one sentence.
pub fn goal_sentence(task: &Task) -> String {
    let w = Words { task };
    format!("At the end, {}.", w.pddl(&task.problem.goal, false))
}

struct Words<'a> {
    task: &'a Task,
}

fn spaced(name: &str) -> String {
    name.replace(['-', '_'], " ")
}

fn cmp_words(op: CmpOp) -> &'static str {
    match op {
        CmpOp::Eq => "is",
        CmpOp::Ne => "is not",
        CmpOp::Lt => "is less than",
        CmpOp::Le => "is at most",
        CmpOp::Gt => "is greater than",
        CmpOp::Ge => "is at least",
    }
}

impl Words<'_> {
    fn term(&self, t: &Term) -> String {
        match t {
            Term::Var(v) => v.clone(),
            Term::Obj(o) => {
                let obj = self.task.object(*o);
                let ty = obj
                    .ty
                    .0
                    .first()
                    .map(|&t| self.task.domain.type_name(t))
                    .unwrap_or("object");
                // `room02` needs no "room" before it; `object` says nothing.
                if ty == "object" || obj.name.to_lowercase().starts_with(&ty.to_lowercase()) {
                    obj.name.clone()
                } else {
                    format!("{} {}", spaced(ty), obj.name)
                }
            }
        }
    }

    fn params(&self, ps: &[Param]) -> String {
        ps.iter()
            .map(|p| {
                let ty =
                    p.ty.0
                        .iter()
                        .map(|&t| spaced(self.task.domain.type_name(t)))
                        .collect::<Vec<_>>()
                        .join(" or ");
                format!("{ty} {}", p.name)
            })
            .collect::<Vec<_>>()
            .join(" and every ")
    }

    fn quant(&self, q: &Quant, every: bool) -> String {
        let mut s = format!(
            "{} {}",
            if every { "every" } else { "some" },
            self.params(&q.params)
        );
        if !every {
            s = s.replace(" and every ", " and some ");
        }
        if let Some(f) = &q.filter {
            s.push_str(" such that ");
            s.push_str(&self.formula(f, false));
        }
        s
    }

    /// `a is on b`, `b is clear`, `the robot is holding c`, negated with "not" after "is".
    fn atom(&self, pred: &str, args: &[String], neg: bool) -> String {
        let not = if neg { "not " } else { "" };
        let p = spaced(pred);
        match args {
            [] => format!("{p} is {}true", if neg { "not " } else { "" }),
            // `holding ?b`, `carrying ?k`: the robot's own state;
            // `at ?r`, `in ?r`: where the robot is.
            [a] if pred.ends_with("ing") || ["at", "in", "inside", "near"].contains(&pred) => {
                format!("the robot is {not}{p} {a}")
            }
            [a] => format!("{a} is {not}{p}"),
            [a, rest @ ..] => format!("{a} is {not}{p} {}", rest.join(" and ")),
        }
    }

    fn ir_atom(&self, a: &Atom, neg: bool) -> String {
        let args: Vec<String> = a.args.iter().map(|t| self.term(t)).collect();
        self.atom(&self.task.domain.pred(a.pred).name, &args, neg)
    }

    fn operand(&self, o: &Operand) -> String {
        match o {
            Operand::Attr { attr, of } => format!("the {} of {}", spaced(attr), self.term(of)),
            Operand::Value(v) => v.show(),
        }
    }

    fn attr(&self, t: &AttrTest, neg: bool) -> String {
        let not = if neg { "not " } else { "" };
        match t {
            AttrTest::Flag { attr, of } => format!("{} is {not}{}", self.term(of), spaced(attr)),
            AttrTest::Has { attr, of, value } => format!(
                "the {} of {} {}",
                spaced(attr),
                self.term(of),
                if neg {
                    format!("does not include {}", value.show())
                } else {
                    format!("includes {}", value.show())
                }
            ),
            AttrTest::Compare { left, op, right } => {
                let op = if neg {
                    match op {
                        CmpOp::Eq => CmpOp::Ne,
                        CmpOp::Ne => CmpOp::Eq,
                        CmpOp::Lt => CmpOp::Ge,
                        CmpOp::Le => CmpOp::Gt,
                        CmpOp::Gt => CmpOp::Le,
                        CmpOp::Ge => CmpOp::Lt,
                    }
                } else {
                    *op
                };
                format!(
                    "{} {} {}",
                    self.operand(left),
                    cmp_words(op),
                    self.operand(right)
                )
            }
        }
    }

    /// A part of a compound: compounds inside compounds are bracketed, so the reading is one.
    fn part(&self, f: &SFormula) -> String {
        let s = self.formula(f, false);
        match f {
            SFormula::And(_) | SFormula::Or(_) | SFormula::Imply(..) => format!("({s})"),
            _ => s,
        }
    }

    fn formula(&self, f: &SFormula, neg: bool) -> String {
        match f {
            SFormula::True => (if neg { "false" } else { "true" }).into(),
            SFormula::False => (if neg { "true" } else { "false" }).into(),
            SFormula::Atom(a) => self.ir_atom(a, neg),
            SFormula::Eq(a, b) => format!(
                "{} is {}{}",
                self.term(a),
                if neg { "not " } else { "" },
                self.term(b)
            ),
            SFormula::Attr(t) => self.attr(t, neg),
            SFormula::Not(g) => self.formula(g, !neg),
            _ if neg => format!("it is not the case that {}", self.formula(f, false)),
            SFormula::And(fs) => fs
                .iter()
                .map(|g| self.part(g))
                .collect::<Vec<_>>()
                .join(" and "),
            SFormula::Or(fs) => format!(
                "either {}",
                fs.iter()
                    .map(|g| self.part(g))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
            SFormula::Imply(a, b) => format!("if {} then {}", self.part(a), self.part(b)),
            SFormula::Forall(q, b) => format!("for {}, {}", self.quant(q, true), self.part(b)),
            SFormula::Exists(q, b) => {
                format!("for {}, {}", self.quant(q, false), self.part(b))
            }
        }
    }

    /// A PDDL formula (the goal), in the same words.
    fn pddl(&self, f: &Formula, neg: bool) -> String {
        let part = |g: &Formula| {
            let s = self.pddl(g, false);
            match g {
                Formula::And(_) | Formula::Or(_) | Formula::Imply(..) => format!("({s})"),
                _ => s,
            }
        };
        match f {
            Formula::True => (if neg { "false" } else { "true" }).into(),
            Formula::Atom(a) => self.ir_atom(a, neg),
            Formula::Eq(a, b) => format!(
                "{} is {}{}",
                self.term(a),
                if neg { "not " } else { "" },
                self.term(b)
            ),
            Formula::Not(g) => self.pddl(g, !neg),
            Formula::Preference(_, g) => format!("preferably {}", self.pddl(g, neg)),
            _ if neg => format!("it is not the case that {}", self.pddl(f, false)),
            Formula::And(fs) => fs.iter().map(part).collect::<Vec<_>>().join(" and "),
            Formula::Or(fs) => format!(
                "either {}",
                fs.iter().map(part).collect::<Vec<_>>().join(" or ")
            ),
            Formula::Imply(a, b) => format!("if {} then {}", part(a), part(b)),
            Formula::Forall(ps, b) => format!("for every {}, {}", self.params(ps), part(b)),
            Formula::Exists(ps, b) => format!(
                "for some {}, {}",
                self.params(ps).replace(" and every ", " and some "),
                part(b)
            ),
        }
    }

    fn constraint(&self, c: &SpecConstraint) -> String {
        let body = self.body(&c.body);
        let mut s = String::new();
        if let Some(l) = &c.label {
            s.push_str(&format!("[{l}] "));
        }
        if c.prefix.is_empty() {
            s.push_str(&capital(&body));
        } else {
            let q = c
                .prefix
                .iter()
                .map(|q| self.quant(q, true))
                .collect::<Vec<_>>()
                .join(", and for ");
            s.push_str(&format!("For {q}: {body}"));
        }
        if c.soft {
            s.push_str(" (a preference: reported, not enforced)");
        }
        s.push('.');
        s
    }

    fn body(&self, b: &Body) -> String {
        let f = |x: &SFormula| self.formula(x, false);
        match b {
            Body::Goal(x) | Body::AtEnd(x) => format!("at the end, {}", f(x)),
            Body::Always(x) => format!("in every state of the plan, {}", f(x)),
            Body::Never(x) => format!("in no state of the plan, {}", f(x)),
            Body::Sometime(x) => format!("at some point of the plan, {}", f(x)),
            Body::AtMostOnce(x) => format!(
                "\"{}\" becomes true at most once (once it stops holding, it never holds again)",
                f(x)
            ),
            Body::SometimeBefore(a, b) => format!(
                "whenever {}, it must be that earlier (in a strictly earlier state) {}",
                f(a),
                f(b)
            ),
            Body::SometimeAfter(a, b) => {
                format!("whenever {}, then or at some later point {}", f(a), f(b))
            }
            Body::Within(n, x) => format!("within the first {n} steps, {}", f(x)),
            Body::AlwaysWithin(n, a, b) => {
                format!("whenever {}, within {n} steps {}", f(a), f(b))
            }
            Body::HoldDuring(a, z, x) => {
                format!("from step {a} up to (not including) step {z}, {}", f(x))
            }
            Body::HoldAfter(n, x) => format!("from step {n} on, {}", f(x)),
            Body::Implication {
                action,
                args,
                params,
                filter,
                condition,
            } => {
                let a = self.task.domain.action(*action);
                let mut act = format!("the robot may not {}", spaced(&a.name));
                for t in args {
                    act.push(' ');
                    act.push_str(&self.term(t));
                }
                let mut s = String::new();
                if !params.is_empty() {
                    s.push_str(&format!("for every {}", self.params(params)));
                    if let Some(x) = filter {
                        s.push_str(&format!(" such that {}", f(x)));
                    }
                    s.push_str(", ");
                } else if let Some(x) = filter {
                    s.push_str(&format!("if {}, ", f(x)));
                }
                s.push_str(&act);
                match condition {
                    None => s.push_str(" at any point"),
                    Some((Reading::State, c)) => {
                        s.push_str(&format!(" unless, in that state, {}", f(c)))
                    }
                    Some((Reading::Latched, c)) => s.push_str(&format!(
                        " until {} (once that has held, the action is allowed from then on)",
                        f(c)
                    )),
                }
                s
            }
        }
    }
}

fn capital(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}
