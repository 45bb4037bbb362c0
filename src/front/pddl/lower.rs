//! Reads `(define (domain ...))` and `(define (problem ...))` forms into the IR.
//!
//! Declarations are read first (requirements, types, constants, predicates, functions,
//! whatever order the file gives them in), then the bodies that refer to them (actions,
//! derived predicates, constraints). Every mistake is collected; a form with a mistake is
//! left out or replaced by a neutral one so that reading can go on.

use super::forms::{Features, FormReader, Names, Place};
use super::sexp_parts::*;
use crate::diag::{Diagnostic, Diagnostics, Span, codes, did_you_mean};
use crate::front::pddl::sexpr::{AtomKind, Sexp};
use crate::ir::*;

const DOMAIN_SECTIONS: &[&str] = &[
    ":requirements",
    ":types",
    ":constants",
    ":predicates",
    ":functions",
    ":action",
    ":derived",
    ":constraints",
    ":durative-action",
    ":process",
    ":event",
    ":timeless",
    ":extends",
    ":domain-variables",
];
const PROBLEM_SECTIONS: &[&str] = &[
    ":domain",
    ":requirements",
    ":objects",
    ":init",
    ":goal",
    ":constraints",
    ":metric",
    ":length",
    ":situation",
];

/// The name in `(domain NAME)` / `(problem NAME)`.
fn define_name(head: &Sexp, kind: &str, diags: &mut Diagnostics) -> Option<(String, Span)> {
    let xs = head.as_list()?;
    match xs {
        [_, n] if n.name().is_some() => Some((n.name().unwrap_or_default().to_string(), n.span)),
        _ => {
            diags.push(
                Diagnostic::error(
                    codes::MALFORMED,
                    head.span,
                    format!("expected `({kind} NAME)`"),
                )
                .with_label(format!("the {kind} needs exactly one name")),
            );
            None
        }
    }
}

/// The sections of a define form: every item after the header, each a `(:keyword ...)` list.
fn sections<'s>(
    items: &'s [Sexp],
    allowed: &[&str],
    what: &str,
    diags: &mut Diagnostics,
) -> Vec<(&'s str, &'s Sexp)> {
    let mut out = Vec::new();
    for s in items {
        let kw = s
            .as_list()
            .and_then(|xs| xs.first())
            .and_then(Sexp::keyword);
        match kw {
            Some(k) if allowed.contains(&k) => out.push((k, s)),
            Some(k) => {
                let key_span = s.as_list().map_or(s.span, |xs| xs[0].span);
                let help = did_you_mean(k, allowed.iter().copied()).unwrap_or_else(|| {
                    format!("the sections of a {what} are: {}", allowed.join(" "))
                });
                diags.push(
                    Diagnostic::error(
                        codes::UNKNOWN_SECTION,
                        key_span,
                        format!("unknown {what} section `{k}`"),
                    )
                    .with_label("not a section keyword")
                    .with_help(help),
                );
            }
            None => diags.push(
                Diagnostic::error(
                    codes::MALFORMED,
                    s.span,
                    format!(
                        "expected a {what} section `(:keyword ...)`, found {}",
                        s.describe()
                    ),
                )
                .with_label("not a section")
                .with_help(format!(
                    "the sections of a {what} are: {}",
                    allowed.join(" ")
                )),
            ),
        }
    }
    out
}

fn unique<'s>(secs: &[(&str, &'s Sexp)], key: &str, diags: &mut Diagnostics) -> Option<&'s Sexp> {
    let mut found: Option<&Sexp> = None;
    for (k, s) in secs {
        if *k != key {
            continue;
        }
        match found {
            None => found = Some(s),
            Some(first) => diags.push(
                Diagnostic::error(
                    codes::DUPLICATE_SECTION,
                    s.span,
                    format!("`{key}` is given twice"),
                )
                .with_label("second one here")
                .with_secondary(first.span, "first one here")
                .with_help("merge the two sections into one"),
            ),
        }
    }
    found
}

fn requirements(sec: Option<&Sexp>, diags: &mut Diagnostics) -> Vec<Requirement> {
    let mut out = Vec::new();
    let Some(xs) = sec.and_then(Sexp::as_list) else {
        return out;
    };
    for x in &xs[1..] {
        let Some(k) = x.keyword() else {
            diags.push(
                Diagnostic::error(
                    codes::MALFORMED,
                    x.span,
                    format!(
                        "expected a requirement such as `:strips`, found {}",
                        x.describe()
                    ),
                )
                .with_label("not a requirement flag"),
            );
            continue;
        };
        match Requirement::from_name(k) {
            Some(r) if !out.contains(&r) => out.push(r),
            Some(_) => {}
            None => {
                let names = Requirement::ALL.iter().map(|(_, n)| *n);
                let help = did_you_mean(k, names).unwrap_or_else(|| {
                    format!(
                        "the known requirements are: {}",
                        Requirement::ALL
                            .iter()
                            .map(|(_, n)| *n)
                            .collect::<Vec<_>>()
                            .join(" ")
                    )
                });
                diags.push(
                    Diagnostic::error(
                        codes::UNKNOWN_REQUIREMENT,
                        x.span,
                        format!("unknown requirement `{k}`"),
                    )
                    .with_label("not a PDDL requirement")
                    .with_help(help),
                );
            }
        }
    }
    out
}

fn unsupported(diags: &mut Diagnostics, span: Span, what: &str, help: &str) {
    diags.push(
        Diagnostic::error(codes::UNSUPPORTED, span, format!("unsupported: {what}"))
            .with_label("castl parses this but cannot plan with it")
            .with_help(help.to_string()),
    );
}

/// Reads a domain from its `(define ...)` items (after `define`).
pub fn lower_domain(define: &Sexp, diags: &mut Diagnostics) -> Option<Domain> {
    let xs = define.as_list()?;
    let header = xs.get(1)?;
    let (name, name_span) =
        define_name(header, "domain", diags).unwrap_or_else(|| (String::new(), header.span));
    let secs = sections(&xs[2..], DOMAIN_SECTIONS, "domain", diags);
    let req_sec = unique(&secs, ":requirements", diags);
    let mut features = Features::default();
    let mut dom = Domain {
        name,
        requirements: requirements(req_sec, diags),
        types: vec![Type {
            name: "object".into(),
            parents: vec![],
        }],
        constants: vec![],
        predicates: vec![],
        functions: vec![],
        actions: vec![],
        derived: vec![],
        constraints: None,
        spans: DomainSpans {
            name: Some(name_span),
            types: vec![name_span],
            ..Default::default()
        },
    };

    for (k, s) in &secs {
        match *k {
            ":durative-action" => {
                features.note(Requirement::DurativeActions, s.span);
                let at = s.as_list().map_or(s.span, |l| l[0].span);
                unsupported(
                    diags,
                    at,
                    ":durative-actions",
                    "castl plans with instantaneous `:action`s only",
                );
            }
            ":process" | ":event" => {
                features.note(Requirement::Time, s.span);
                let at = s.as_list().map_or(s.span, |l| l[0].span);
                unsupported(
                    diags,
                    at,
                    &format!("processes and events ({k}, :time)"),
                    "castl plans with discrete `:action`s only",
                );
            }
            ":timeless" | ":extends" | ":domain-variables" => {
                let at = s.as_list().map_or(s.span, |l| l[0].span);
                unsupported(
                    diags,
                    at,
                    &format!("the PDDL 1.2 section `{k}`"),
                    "remove it; PDDL 2.1 and later dropped it",
                );
            }
            _ => {}
        }
    }

    if let Some(sec) = unique(&secs, ":types", diags) {
        read_types(
            &mut dom,
            &sec.as_list().unwrap_or(&[])[1..],
            &mut features,
            diags,
        );
    }
    if let Some(sec) = unique(&secs, ":constants", diags) {
        let items = &sec.as_list().unwrap_or(&[])[1..];
        let consts = read_objects(&dom, &[], items, "constant", &mut features, diags);
        for (o, span) in consts {
            dom.constants.push(o);
            dom.spans.constants.push(span);
        }
    }
    if let Some(sec) = unique(&secs, ":predicates", diags) {
        for p in &sec.as_list().unwrap_or(&[])[1..] {
            if let Some((pred, span)) = read_signature(&dom, p, "predicate", &mut features, diags) {
                if let Some(i) = dom.find_pred(&pred.0) {
                    diags.push(duplicate(
                        "predicate",
                        &pred.0,
                        span,
                        dom.spans.predicates[i.0 as usize],
                    ));
                    continue;
                }
                dom.predicates.push(Predicate {
                    name: pred.0,
                    params: pred.1,
                });
                dom.spans.predicates.push(span);
            }
        }
    }
    if let Some(sec) = unique(&secs, ":functions", diags) {
        read_functions(
            &mut dom,
            &sec.as_list().unwrap_or(&[])[1..],
            &mut features,
            diags,
        );
    }

    // Bodies, against the now complete tables.
    let mut actions = Vec::new();
    let mut action_spans: Vec<Span> = Vec::new();
    let mut derived = Vec::new();
    let mut derived_spans = Vec::new();
    let mut constraints = None;
    let mut constraint_spans = Vec::new();
    {
        // Names seen so far, so that a repeat is found in constant time (80,000 actions).
        let mut action_index: std::collections::HashMap<String, usize> = Default::default();
        let names = Names::domain_only(&dom);
        let mut r = FormReader::new(names, diags, &mut features);
        for (k, s) in &secs {
            match *k {
                ":action" => {
                    if let Some((a, name_span)) = read_action(&mut r, s) {
                        if let Some(&i) = action_index.get(&a.name) {
                            r.err(duplicate("action", &a.name, name_span, action_spans[i]));
                            continue;
                        }
                        action_index.insert(a.name.clone(), actions.len());
                        actions.push(a);
                        action_spans.push(name_span);
                    }
                }
                ":derived" => {
                    if let Some(d) = read_derived(&mut r, s) {
                        derived.push(d);
                        derived_spans.push(s.span);
                    }
                }
                ":constraints" => {
                    let items = s.as_list().unwrap_or(&[]);
                    if let Some(c) = items.get(1)
                        && let Some(con) = r.constraint(c, false)
                    {
                        constraint_spans = con.conjuncts().iter().map(|_| c.span).collect();
                        if let (Some(l), Constraint::And(_)) = (c.as_list(), &con) {
                            let spans: Vec<Span> = l[1..].iter().map(|x| x.span).collect();
                            if spans.len() == constraint_spans.len() {
                                constraint_spans = spans;
                            }
                        }
                        constraints = Some(con);
                    }
                }
                _ => {}
            }
        }
    }
    dom.actions = actions;
    dom.spans.actions = action_spans;
    dom.derived = derived;
    dom.spans.derived = derived_spans;
    dom.constraints = constraints;
    dom.spans.constraints = constraint_spans;
    features.check(&dom.requirements, req_sec.map(|s| s.span), diags);
    Some(dom)
}

fn duplicate(what: &str, name: &str, span: Span, first: Span) -> Diagnostic {
    Diagnostic::error(
        codes::DUPLICATE,
        span,
        format!("the {what} `{name}` is defined twice"),
    )
    .with_label("defined again here")
    .with_secondary(first, "first defined here")
    .with_help(format!("rename one of them, or remove the second {what}"))
}

fn read_types(dom: &mut Domain, items: &[Sexp], features: &mut Features, diags: &mut Diagnostics) {
    let entries = typed_list(items, AtomKind::Name, diags);
    if !entries.is_empty() {
        features.note(Requirement::Typing, items[0].span);
    }
    // Declare every name first (declared or used as a supertype), then link parents.
    let declare = |dom: &mut Domain, name: &str, span: Span| -> TypeId {
        if let Some(t) = dom.find_type(name) {
            return t;
        }
        dom.types.push(Type {
            name: name.to_string(),
            parents: vec![],
        });
        dom.spans.types.push(span);
        TypeId(dom.types.len() as u32 - 1)
    };
    let mut declared_at: std::collections::HashMap<String, Span> = Default::default();
    for e in &entries {
        if matches!(e.name.as_str(), "object") {
            continue;
        }
        if let Some(&first) = declared_at.get(&e.name) {
            // `a - t1 a - t2` declares two parents in some IPC files; the same parent twice is a slip.
            diags.push(
                Diagnostic::warning(
                    codes::REDECLARED,
                    e.span,
                    format!("the type `{}` is declared twice", e.name),
                )
                .with_label("declared again here")
                .with_secondary(first, "first declared here"),
            );
        } else {
            declared_at.entry(e.name.clone()).or_insert(e.span);
        }
        declare(dom, &e.name, e.span);
    }
    for e in &entries {
        let Some(r) = &e.ty else { continue };
        let parents: Vec<(String, Span)> = match r {
            TypeRef::Name(n, s) => vec![(n.clone(), *s)],
            TypeRef::Either(ns, _) => ns.clone(),
        };
        let parent_ids: Vec<TypeId> = parents.iter().map(|(n, s)| declare(dom, n, *s)).collect();
        if e.name == "object" {
            continue;
        }
        let Some(t) = dom.find_type(&e.name) else {
            continue;
        };
        for p in parent_ids {
            if p != t && !dom.types[t.0 as usize].parents.contains(&p) {
                dom.types[t.0 as usize].parents.push(p);
            } else if p == t {
                diags.push(
                    Diagnostic::error(
                        codes::CYCLIC_TYPES,
                        e.span,
                        format!("the type `{}` is declared a subtype of itself", e.name),
                    )
                    .with_label("cycle here"),
                );
            }
        }
    }
    // Types whose only parent is implicit get `object`.
    for t in dom.types.iter_mut().skip(1) {
        if t.parents.is_empty() {
            t.parents.push(TypeId::OBJECT);
        }
    }
    // Cycles: a type reachable from its own parents.
    for i in 1..dom.types.len() {
        let t = TypeId(i as u32);
        let parents = dom.types[i].parents.clone();
        if parents.iter().any(|&p| p != t && dom.is_subtype(p, t)) {
            diags.push(
                Diagnostic::error(
                    codes::CYCLIC_TYPES,
                    dom.spans.types[i],
                    format!("the type `{}` is its own ancestor", dom.types[i].name),
                )
                .with_label("part of a cycle in `:types`")
                .with_help("a type hierarchy must be a tree (or a DAG with `either`)"),
            );
            dom.types[i].parents = vec![TypeId::OBJECT];
        }
    }
}

/// Reads `:objects` / `:constants`. `earlier` are objects that names may not repeat (the
/// domain's constants, when reading a problem's objects).
fn read_objects(
    dom: &Domain,
    earlier: &[Object],
    items: &[Sexp],
    what: &str,
    features: &mut Features,
    diags: &mut Diagnostics,
) -> Vec<(Object, Span)> {
    let entries = typed_list(items, AtomKind::Name, diags);
    let mut out: Vec<(Object, Span)> = Vec::new();
    // Names seen so far and names taken before, found in constant time (80,000 objects).
    let mut seen: std::collections::HashMap<String, usize> = Default::default();
    let mut taken: std::collections::HashMap<&str, &Object> = Default::default();
    for o in dom.constants.iter().chain(earlier) {
        taken.entry(o.name.as_str()).or_insert(o);
    }
    let mut fr_diags = Diagnostics::new();
    for e in entries {
        let ty = match &e.ty {
            Some(r) => {
                features.note(Requirement::Typing, r.span());
                let names = Names::domain_only(dom);
                let mut tmp = Features::default();
                FormReader::new(names, &mut fr_diags, &mut tmp).type_spec(r)
            }
            None => TypeSpec::object(),
        };
        if let Some((prev, first)) = seen.get(&e.name).map(|&i| &out[i]) {
            if prev.ty == ty {
                diags.push(
                    Diagnostic::warning(
                        codes::REDECLARED,
                        e.span,
                        format!("the {what} `{}` is declared twice", e.name),
                    )
                    .with_label("declared again here")
                    .with_secondary(*first, "first declared here"),
                );
            } else {
                diags.push(
                    duplicate(what, &e.name, e.span, *first)
                        .with_help("an object has one type; remove one of the declarations"),
                );
            }
            continue;
        }
        if let Some(c) = taken.get(e.name.as_str()) {
            if c.ty == ty || e.ty.is_none() {
                diags.push(
                    Diagnostic::warning(
                        codes::REDECLARED,
                        e.span,
                        format!("`{}` is already a constant of the domain", e.name),
                    )
                    .with_label("declared again here")
                    .with_help("remove it from `:objects`; constants are objects of every problem"),
                );
            } else {
                diags.push(
                    Diagnostic::error(
                        codes::DUPLICATE,
                        e.span,
                        format!(
                            "`{}` is a constant of the domain of type `{}`",
                            e.name,
                            dom.spec_name(&c.ty)
                        ),
                    )
                    .with_label(format!("declared here with type `{}`", dom.spec_name(&ty)))
                    .with_help("remove it from `:objects` or rename it"),
                );
            }
            continue;
        }
        seen.insert(e.name.clone(), out.len());
        out.push((Object { name: e.name, ty }, e.span));
    }
    diags.extend(fr_diags);
    out
}

/// Reads `(name ?x - t ...)` of a predicate or function declaration.
fn read_signature(
    dom: &Domain,
    s: &Sexp,
    what: &str,
    features: &mut Features,
    diags: &mut Diagnostics,
) -> Option<((String, Vec<Param>), Span)> {
    let Some(xs) = s
        .as_list()
        .filter(|xs| xs.first().and_then(Sexp::name).is_some())
    else {
        diags.push(
            Diagnostic::error(
                codes::MALFORMED,
                s.span,
                format!(
                    "expected a {what} declaration `(name ?x - type ...)`, found {}",
                    s.describe()
                ),
            )
            .with_label(format!("not a {what} declaration")),
        );
        return None;
    };
    let name = xs[0].name().unwrap_or_default().to_string();
    let names = Names::domain_only(dom);
    let mut r = FormReader::new(names, diags, features);
    let params = r.params(&xs[1..]);
    Some(((name, params), xs[0].span))
}

fn read_functions(
    dom: &mut Domain,
    items: &[Sexp],
    features: &mut Features,
    diags: &mut Diagnostics,
) {
    // `(f ?x) (g) - number (h ?y) - t`: a `- type` applies to the declarations before it.
    let mut pending: Vec<((String, Vec<Param>), Span)> = Vec::new();
    let mut i = 0;
    let flush = |dom: &mut Domain,
                 pending: &mut Vec<((String, Vec<Param>), Span)>,
                 ty: FunctionType,
                 diags: &mut Diagnostics| {
        for ((name, params), span) in pending.drain(..) {
            if let Some(f) = dom.find_func(&name) {
                diags.push(duplicate(
                    "function",
                    &name,
                    span,
                    dom.spans.functions[f.0 as usize],
                ));
                continue;
            }
            dom.functions.push(Function {
                name,
                params,
                ty: ty.clone(),
            });
            dom.spans.functions.push(span);
        }
    };
    while i < items.len() {
        let it = &items[i];
        if it.name() == Some("-") {
            let ty = match items.get(i + 1) {
                Some(t) if t.name() == Some("number") => FunctionType::Number,
                Some(t) => {
                    let r = type_ref(t, diags);
                    features.note(Requirement::ObjectFluents, t.span);
                    match r {
                        Some(r) => {
                            let names = Names::domain_only(dom);
                            let mut tmp = Features::default();
                            FunctionType::Object(
                                FormReader::new(names, diags, &mut tmp).type_spec(&r),
                            )
                        }
                        None => FunctionType::Number,
                    }
                }
                None => {
                    diags.push(
                        Diagnostic::error(
                            codes::MALFORMED,
                            it.span,
                            "a `-` must be followed by a type",
                        )
                        .with_label("no type after this `-`"),
                    );
                    FunctionType::Number
                }
            };
            flush(dom, &mut pending, ty, diags);
            i += 2;
            continue;
        }
        // Declaring a function needs no flag by itself: a static function used as an action
        // cost is `:action-costs`, one that actions change or test is `:numeric-fluents`, and
        // those are noted where they are used.
        if let Some(sig) = read_signature(dom, it, "function", features, diags) {
            pending.push(sig);
        }
        i += 1;
    }
    flush(dom, &mut pending, FunctionType::Number, diags);
}

fn read_action(r: &mut FormReader<'_, '_>, s: &Sexp) -> Option<(Action, Span)> {
    let xs = s.as_list()?;
    let Some(name_sexp) = xs.get(1).filter(|n| n.name().is_some()) else {
        r.err(
            Diagnostic::error(codes::MALFORMED, xs[0].span, "an action needs a name").with_label(
                "expected `(:action NAME :parameters (...) :precondition ... :effect ...)`",
            ),
        );
        return None;
    };
    let name = name_sexp.name().unwrap_or_default().to_string();
    const KEYS: &[&str] = &[":parameters", ":precondition", ":effect", ":vars"];
    let mut params_s: Option<&Sexp> = None;
    let mut vars_s: Option<&Sexp> = None;
    let mut pre_s: Option<&Sexp> = None;
    let mut eff_s: Option<&Sexp> = None;
    let mut i = 2;
    let mut ok = true;
    while i < xs.len() {
        let k = &xs[i];
        let Some(kw) = k.keyword() else {
            r.err(
                Diagnostic::error(
                    codes::MALFORMED,
                    k.span,
                    format!(
                        "expected `:parameters`, `:precondition` or `:effect`, found {}",
                        k.describe()
                    ),
                )
                .with_label("expected a keyword"),
            );
            ok = false;
            i += 1;
            continue;
        };
        let value = xs.get(i + 1);
        let slot = match kw {
            ":parameters" => &mut params_s,
            ":precondition" => &mut pre_s,
            ":effect" => &mut eff_s,
            ":vars" => &mut vars_s,
            ":duration" | ":condition" => {
                unsupported(
                    r.diags,
                    k.span,
                    &format!("`{kw}` in an action (:durative-actions)"),
                    "castl plans with instantaneous actions only",
                );
                ok = false;
                i += 2;
                continue;
            }
            _ => {
                let help = did_you_mean(kw, KEYS.iter().copied()).unwrap_or_else(|| {
                    "an action has `:parameters`, `:precondition` and `:effect`".to_string()
                });
                r.err(
                    Diagnostic::error(
                        codes::UNKNOWN_SECTION,
                        k.span,
                        format!("unknown action field `{kw}`"),
                    )
                    .with_label("not an action field")
                    .with_help(help),
                );
                ok = false;
                i += 2;
                continue;
            }
        };
        match value {
            Some(v) => {
                if slot.is_some() {
                    r.err(
                        Diagnostic::error(
                            codes::DUPLICATE_SECTION,
                            k.span,
                            format!("`{kw}` is given twice in `{name}`"),
                        )
                        .with_label("second one here"),
                    );
                    ok = false;
                }
                *slot = Some(v);
            }
            None => {
                r.err(
                    Diagnostic::error(codes::MALFORMED, k.span, format!("`{kw}` has no value"))
                        .with_label("nothing follows this keyword"),
                );
                ok = false;
            }
        }
        i += 2;
    }
    let mut var_list = |r: &mut FormReader<'_, '_>, s: Option<&Sexp>, key: &str| match s {
        Some(p) => match p.as_list() {
            Some(items) => r.params(items),
            None => {
                r.err(
                    Diagnostic::error(
                        codes::MALFORMED,
                        p.span,
                        format!("`{key}` must be a list, found {}", p.describe()),
                    )
                    .with_label("expected `(?x - type ...)`"),
                );
                ok = false;
                vec![]
            }
        },
        None => vec![],
    };
    let params = var_list(r, params_s, ":parameters");
    let vars = var_list(r, vars_s, ":vars");
    if let Some(v) = vars
        .iter()
        .find(|v| params.iter().any(|p| p.name == v.name))
    {
        r.err(
            Diagnostic::error(
                codes::DUPLICATE,
                vars_s.map_or(xs[0].span, |s| s.span),
                format!("`{}` is both a parameter and a `:vars` variable", v.name),
            )
            .with_label("declared again here"),
        );
        ok = false;
    }
    let scope: Vec<Param> = params.iter().chain(&vars).cloned().collect();
    let (precondition, effect) = r.scoped(&scope, |r| {
        let pre = pre_s.map_or(Formula::True, |p| r.formula(p, Place::Precondition));
        let eff = eff_s.map_or(Effect::And(vec![]), |e| r.effect(e));
        (pre, eff)
    });
    ok.then_some((
        Action {
            name,
            params,
            vars,
            precondition,
            effect,
        },
        name_sexp.span,
    ))
}

fn read_derived(r: &mut FormReader<'_, '_>, s: &Sexp) -> Option<Derived> {
    let xs = s.as_list()?;
    r.features.note(Requirement::DerivedPredicates, xs[0].span);
    if xs.len() != 3 {
        r.err(
            Diagnostic::error(
                codes::MALFORMED,
                s.span,
                "a derived predicate is written `(:derived (p ?x - t) formula)`",
            )
            .with_label("malformed `:derived`"),
        );
        return None;
    }
    let head = xs[1]
        .as_list()
        .filter(|h| h.first().and_then(Sexp::name).is_some())?;
    let name = head[0].name().unwrap_or_default();
    let Some(pred) = r.names.domain.find_pred(name) else {
        let names: Vec<&str> = r
            .names
            .domain
            .predicates
            .iter()
            .map(|p| p.name.as_str())
            .collect();
        let help = did_you_mean(name, names.iter().copied())
            .unwrap_or_else(|| "declare the derived predicate in `:predicates` too".to_string());
        r.err(
            Diagnostic::error(
                codes::UNDEFINED_PREDICATE,
                head[0].span,
                format!("undefined predicate `{name}`"),
            )
            .with_label("a derived predicate must be declared in `:predicates`")
            .with_help(help),
        );
        return None;
    };
    let params = r.params(&head[1..]);
    let declared = r.names.domain.pred(pred).params.len();
    if params.len() != declared {
        r.err(
            Diagnostic::error(
                codes::WRONG_ARITY,
                xs[1].span,
                format!(
                    "`{name}` is declared with {declared} parameters, but derived with {}",
                    params.len()
                ),
            )
            .with_label("wrong number of parameters"),
        );
        return None;
    }
    let body = r.scoped(&params, |r| r.formula(&xs[2], Place::Condition));
    Some(Derived { pred, params, body })
}

/// Reads a problem against its domain.
pub fn lower_problem(define: &Sexp, dom: &Domain, diags: &mut Diagnostics) -> Option<Problem> {
    let xs = define.as_list()?;
    let header = xs.get(1)?;
    let (name, name_span) =
        define_name(header, "problem", diags).unwrap_or_else(|| (String::new(), header.span));
    let secs = sections(&xs[2..], PROBLEM_SECTIONS, "problem", diags);
    let mut features = Features::default();
    let mut spans = ProblemSpans {
        name: Some(name_span),
        ..Default::default()
    };

    let mut domain_name = String::new();
    match unique(&secs, ":domain", diags) {
        Some(d) => {
            let l = d.as_list().unwrap_or(&[]);
            match l.get(1).and_then(|n| n.name().map(|s| (s, n.span))) {
                Some((n, span)) if l.len() == 2 => {
                    domain_name = n.to_string();
                    spans.domain_name = Some(span);
                    if n != dom.name {
                        let mut w = Diagnostic::warning(
                            codes::DOMAIN_MISMATCH,
                            span,
                            format!(
                                "the problem is for the domain `{n}`, but the domain given is `{}`",
                                dom.name
                            ),
                        )
                        .with_label(format!("expected `{}`", dom.name))
                        .with_help("check that this problem belongs to this domain");
                        if let Some(ds) = dom.spans.name {
                            w = w.with_secondary(ds, "the domain's name");
                        }
                        diags.push(w);
                    }
                }
                _ => diags.push(
                    Diagnostic::error(codes::MALFORMED, d.span, "expected `(:domain NAME)`")
                        .with_label("malformed `:domain`"),
                ),
            }
        }
        None => diags.push(
            Diagnostic::error(
                codes::MALFORMED,
                header.span,
                "the problem does not say which domain it is for",
            )
            .with_label("no `(:domain NAME)` after this")
            .with_help(format!("add `(:domain {})`", dom.name)),
        ),
    }
    let req_sec = unique(&secs, ":requirements", diags);
    let requirements = requirements(req_sec, diags);

    let mut objects = Vec::new();
    if let Some(sec) = unique(&secs, ":objects", diags) {
        for (o, span) in read_objects(
            dom,
            &[],
            &sec.as_list().unwrap_or(&[])[1..],
            "object",
            &mut features,
            diags,
        ) {
            objects.push(o);
            spans.objects.push(span);
        }
    }

    let mut init = Vec::new();
    let mut numeric_init = Vec::new();
    let mut goal = Formula::True;
    let mut constraints = None;
    let mut metric = None;
    {
        let names = Names::new(dom, &objects);
        let mut r = FormReader::new(names, diags, &mut features);
        if let Some(sec) = unique(&secs, ":init", r.diags) {
            for x in &sec.as_list().unwrap_or(&[])[1..] {
                read_init(&mut r, x, &mut init, &mut numeric_init, &mut spans.init);
            }
        }
        match unique(&secs, ":goal", r.diags) {
            Some(g) => {
                let l = g.as_list().unwrap_or(&[]);
                if l.len() == 2 {
                    goal = r.formula(&l[1], Place::Goal);
                    spans.goal = Some(l[1].span);
                } else {
                    r.err(
                        Diagnostic::error(codes::MALFORMED, g.span, "`:goal` takes one formula")
                            .with_label("expected `(:goal φ)`")
                            .with_help("join several goals with `(and ...)`"),
                    );
                }
            }
            None => r.err(
                Diagnostic::error(codes::MALFORMED, header.span, "the problem has no `:goal`")
                    .with_label("no `(:goal ...)` in this problem")
                    .with_help("add `(:goal (and ...))`"),
            ),
        }
        if let Some(c) = unique(&secs, ":constraints", r.diags) {
            let l = c.as_list().unwrap_or(&[]);
            if let Some(body) = l.get(1)
                && let Some(con) = r.constraint(body, false)
            {
                let n = con.conjuncts().len();
                spans.constraints = conjunct_spans(body, n);
                constraints = Some(con);
            }
        }
        if let Some(m) = unique(&secs, ":metric", r.diags) {
            metric = read_metric(&mut r, m);
        }
        for (k, s) in &secs {
            if matches!(*k, ":length" | ":situation") {
                let at = s.as_list().map_or(s.span, |l| l[0].span);
                unsupported(
                    r.diags,
                    at,
                    &format!("the PDDL 1.2 section `{k}`"),
                    "remove it; PDDL 2.1 and later dropped it",
                );
            }
        }
    }
    let mut declared = dom.requirements.clone();
    declared.extend(requirements.iter().copied());
    features.check(&declared, req_sec.or(None).map(|s| s.span), diags);
    Some(Problem {
        name,
        domain_name,
        requirements,
        objects,
        init,
        numeric_init,
        goal,
        constraints,
        metric,
        spans,
    })
}

/// The spans of the top-level conjuncts of a constraint, flattening nested `and`s.
fn conjunct_spans(s: &Sexp, expected: usize) -> Vec<Span> {
    fn walk(s: &Sexp, out: &mut Vec<Span>) {
        match s.as_list() {
            Some(l) if s.head() == Some("and") => l[1..].iter().for_each(|x| walk(x, out)),
            _ => out.push(s.span),
        }
    }
    let mut out = Vec::new();
    walk(s, &mut out);
    if out.len() != expected {
        out = vec![s.span; expected];
    }
    out
}

fn read_init(
    r: &mut FormReader<'_, '_>,
    x: &Sexp,
    init: &mut Vec<GroundAtom>,
    numeric: &mut Vec<NumericInit>,
    spans: &mut Vec<Span>,
) {
    let Some(l) = x.as_list().filter(|l| !l.is_empty()) else {
        r.err(
            Diagnostic::error(
                codes::MALFORMED,
                x.span,
                format!("expected a ground atom `(p a b)`, found {}", x.describe()),
            )
            .with_label("not an initial fact"),
        );
        return;
    };
    match x.head() {
        Some("=") => {
            let target = l.get(1).and_then(Sexp::as_list).filter(|t| !t.is_empty());
            let (Some(t), Some(v), 3) = (target, l.get(2), l.len()) else {
                r.err(
                    Diagnostic::error(codes::MALFORMED, x.span, "expected `(= (f a b) value)`")
                        .with_label("malformed numeric initial value"),
                );
                return;
            };
            let Some((func, args)) = r.fluent(&l[1], t) else {
                return;
            };
            match v.as_atom() {
                Some((AtomKind::Number, n)) => {
                    let args: Vec<ObjId> = args
                        .iter()
                        .filter_map(|a| if let Term::Obj(o) = a { Some(*o) } else { None })
                        .collect();
                    match n.parse::<f64>() {
                        Ok(value) => numeric.push(NumericInit { func, args, value }),
                        Err(_) => r.err(
                            Diagnostic::error(
                                codes::MALFORMED,
                                v.span,
                                format!("`{n}` is not a number"),
                            )
                            .with_label("not a number"),
                        ),
                    }
                }
                _ => {
                    r.features.note(Requirement::ObjectFluents, v.span);
                    unsupported(
                        r.diags,
                        x.span,
                        "object fluents (:object-fluents)",
                        "castl's functions are numeric; model the value with a predicate",
                    );
                }
            }
        }
        Some("at") if l.len() == 3 && matches!(l[1].as_atom(), Some((AtomKind::Number, _))) => {
            r.features
                .note(Requirement::TimedInitialLiterals, l[0].span);
            unsupported(
                r.diags,
                l[0].span,
                "timed initial literals (:timed-initial-literals)",
                "castl plans without time",
            );
        }
        Some("not") => {
            r.diags.push(
                Diagnostic::warning(
                    codes::NO_EFFECT,
                    x.span,
                    "a negative literal in `:init` has no effect",
                )
                .with_label("the initial state is closed-world: what is not listed is false")
                .with_help("remove it"),
            );
            if let Some(inner) = l.get(1) {
                r.atom(inner);
            }
        }
        _ => {
            if let Some(a) = r.atom(x) {
                let args: Vec<ObjId> = a
                    .args
                    .iter()
                    .filter_map(|t| if let Term::Obj(o) = t { Some(*o) } else { None })
                    .collect();
                if args.len() == a.args.len() {
                    init.push(GroundAtom { pred: a.pred, args });
                    spans.push(x.span);
                }
            }
        }
    }
}

fn read_metric(r: &mut FormReader<'_, '_>, m: &Sexp) -> Option<Metric> {
    let l = m.as_list()?;
    let optimization = match l.get(1).and_then(Sexp::name) {
        Some("minimize") => Optimization::Minimize,
        Some("maximize") => Optimization::Maximize,
        _ => {
            r.err(
                Diagnostic::error(
                    codes::MALFORMED,
                    m.span,
                    "expected `(:metric minimize|maximize expression)`",
                )
                .with_label("malformed metric"),
            );
            return None;
        }
    };
    let Some(e) = l.get(2).filter(|_| l.len() == 3) else {
        r.err(
            Diagnostic::error(codes::MALFORMED, m.span, "a metric takes one expression")
                .with_label("expected `(:metric minimize (total-cost))`"),
        );
        return None;
    };
    let expr = r.num_expr(e)?;
    Some(Metric { optimization, expr })
}
