//! The JSON form of a spec to the spec AST. Every value is located by its JSON pointer; spans
//! come from [`locate`], which finds the bytes a pointer names in the original text.
//!
//! ```json
//! {"constraints": [
//!   {"label": "no-orange", "never": {"exists": {"vars": [{"var": "?b", "type": "block"}],
//!                                              "where": {"=": [{"attr": ["color", "?b"]}, "orange"]},
//!                                              "body": {"atom": ["holding", "?b"]}}}},
//!   {"forbid": {"action": ["pick-up", "?b"], "where": {"atom": ["blue", "?b"]}, "unless": {"atom": ["clear", "?b"]}}}
//! ]}
//! ```

use super::ast::*;
use crate::diag::{Diagnostic, Diagnostics, FileId, Span, codes, did_you_mean};
use serde_json::Value;

/// The statement keys, each naming a class.
pub const CLASSES: &[&str] = &[
    "goal",
    "always",
    "never",
    "forbid",
    "sometime",
    "at-most-once",
    "sometime-before",
    "sometime-after",
    "at-end",
    "within",
    "always-within",
    "hold-during",
    "hold-after",
];
/// The formula keys.
pub const FORMULA_KEYS: &[&str] = &[
    "atom", "not", "and", "or", "implies", "forall", "exists", "=", "!=", "<", "<=", ">", ">=",
];

/// Parses the JSON form.
pub fn parse(file: FileId, text: &str, diags: &mut Diagnostics) -> Option<SpecAst> {
    if serde_json::from_str::<serde::de::IgnoredAny>(text).is_ok()
        && let Some(d) = duplicate_key_error(file, text, codes::SPEC_JSON)
    {
        diags.push(d);
        return None;
    }
    let value: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            let at = offset_of(text, e.line(), e.column());
            diags.push(
                Diagnostic::error(
                    codes::SPEC_JSON,
                    Span::new(file, at, (at + 1).min(text.len())),
                    format!("this is not valid JSON: {e}"),
                )
                .with_label("here"),
            );
            return None;
        }
    };
    let mut r = Reader {
        file,
        text,
        diags,
        ok: true,
        spans: std::cell::OnceCell::new(),
    };
    let list = match &value {
        Value::Object(m) => match m.get("constraints") {
            Some(Value::Array(a)) => {
                for k in m.keys().filter(|k| *k != "constraints") {
                    r.err(
                        &format!("/{}", escape(k)),
                        format!("unknown field `{k}` in a spec"),
                        Some("a spec is `{\"constraints\": [...]}`".into()),
                    );
                }
                a
            }
            _ => {
                r.err(
                    "",
                    "a spec needs a `constraints` array",
                    Some("write `{\"constraints\": [ ... ]}`".into()),
                );
                return None;
            }
        },
        Value::Array(a) => a,
        _ => {
            r.err(
                "",
                "a spec is a JSON object `{\"constraints\": [...]}`",
                None,
            );
            return None;
        }
    };
    let base = if value.is_array() {
        String::new()
    } else {
        "/constraints".to_string()
    };
    let statements: Vec<Statement> = list
        .iter()
        .enumerate()
        .filter_map(|(i, c)| r.statement(&format!("{base}/{i}"), c))
        .collect();
    r.ok.then_some(SpecAst { statements })
}

fn escape(k: &str) -> String {
    k.replace('~', "~0").replace('/', "~1")
}

fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return (off + col.saturating_sub(1)).min(text.len());
        }
        off += l.len();
    }
    text.len()
}

struct Reader<'a> {
    file: FileId,
    text: &'a str,
    diags: &'a mut Diagnostics,
    ok: bool,
    /// Every value's byte range by pointer, made on first use (one pass over the text).
    spans: std::cell::OnceCell<rustc_hash::FxHashMap<String, (usize, usize)>>,
}

impl Reader<'_> {
    fn span(&self, ptr: &str) -> Span {
        let spans = self.spans.get_or_init(|| {
            pointer_index(self.text)
                .into_iter()
                .map(|(a, b, p)| (p, (a, b)))
                .collect()
        });
        let (a, b) = spans.get(ptr).copied().unwrap_or((0, 0));
        Span::new(self.file, a, b)
    }

    fn err(&mut self, ptr: &str, msg: impl Into<String>, help: Option<String>) {
        self.ok = false;
        let mut d = Diagnostic::error(codes::SPEC_JSON, self.span(ptr), msg)
            .with_label("here")
            .with_help_opt(help);
        d.pointer = Some(ptr.to_string());
        self.diags.push(d);
    }

    fn ident(&self, ptr: &str, s: &str) -> Ident {
        Ident {
            name: s.to_lowercase(),
            span: self.span(ptr),
        }
    }

    fn string(&mut self, ptr: &str, v: &Value, what: &str) -> Option<Ident> {
        match v.as_str() {
            Some(s) if !s.is_empty() => Some(self.ident(ptr, s)),
            _ => {
                self.err(ptr, format!("expected {what} as a string"), None);
                None
            }
        }
    }

    fn statement(&mut self, ptr: &str, v: &Value) -> Option<Statement> {
        let Some(m) = v.as_object() else {
            self.err(
                ptr,
                "a constraint is a JSON object",
                Some(format!(
                    "write `{{\"always\": ...}}`; the classes are: {}",
                    CLASSES.join(", ")
                )),
            );
            return None;
        };
        let mut label = None;
        let mut prefix = Vec::new();
        let mut class: Option<(&str, &Value)> = None;
        for (k, x) in m {
            let p = format!("{ptr}/{}", escape(k));
            match k.as_str() {
                "label" => label = self.string(&p, x, "a label"),
                "prefix" => match x.as_array() {
                    Some(qs) => {
                        for (i, q) in qs.iter().enumerate() {
                            prefix.extend(self.quant(&format!("{p}/{i}"), q, false));
                        }
                    }
                    None => self.err(
                        &p,
                        "`prefix` is an array of `{\"vars\": [...], \"where\": ...}`",
                        None,
                    ),
                },
                c if CLASSES.contains(&c) => {
                    if let Some((first, _)) = class {
                        self.err(
                            &p,
                            format!(
                                "a constraint has one class, but this one has `{first}` and `{c}`"
                            ),
                            Some("split it into two constraints".into()),
                        );
                    } else {
                        class = Some((
                            CLASSES[CLASSES.iter().position(|x| *x == c).unwrap_or(0)],
                            x,
                        ));
                    }
                }
                other => {
                    let mut keys: Vec<&str> = CLASSES.to_vec();
                    keys.extend(["label", "prefix"]);
                    let help = did_you_mean(other, keys.iter().copied())
                        .unwrap_or_else(|| format!("the classes are: {}", CLASSES.join(", ")));
                    self.err(
                        &p,
                        format!("unknown field `{other}` in a constraint"),
                        Some(help),
                    );
                }
            }
        }
        let Some((class, x)) = class else {
            self.err(
                ptr,
                "this constraint has no class",
                Some(format!("add one of: {}", CLASSES.join(", "))),
            );
            return None;
        };
        let p = format!("{ptr}/{}", escape(class));
        let body = self.body(&p, class, x)?;
        Some(Statement {
            label,
            prefix,
            body,
            span: self.span(ptr),
            pointer: Some(ptr.to_string()),
        })
    }

    fn number(&mut self, ptr: &str, v: &Value) -> Option<Number> {
        match v.as_f64() {
            Some(x) => Some(Number {
                value: x,
                int: v.as_u64(),
                span: self.span(ptr),
            }),
            None => {
                self.err(ptr, "expected a number", None);
                None
            }
        }
    }

    /// `[n..., φ...]` arguments of the PDDL3 operators with several.
    fn args<'v>(
        &mut self,
        ptr: &str,
        v: &'v Value,
        n: usize,
        shape: &str,
    ) -> Option<&'v Vec<Value>> {
        match v.as_array() {
            Some(a) if a.len() == n => Some(a),
            _ => {
                self.err(ptr, format!("expected an array of {n}: {shape}"), None);
                None
            }
        }
    }

    fn body(&mut self, p: &str, class: &str, x: &Value) -> Option<Body> {
        let f = |r: &mut Self, i: usize, a: &Vec<Value>| r.formula(&format!("{p}/{i}"), &a[i]);
        Some(match class {
            "goal" => Body::Goal(self.formula(p, x)?),
            "always" => Body::Always(self.formula(p, x)?),
            "never" => Body::Never(self.formula(p, x)?),
            "sometime" => Body::Sometime(self.formula(p, x)?),
            "at-most-once" => Body::AtMostOnce(self.formula(p, x)?),
            "at-end" => Body::AtEnd(self.formula(p, x)?),
            "sometime-before" | "sometime-after" => {
                let a = self.args(p, x, 2, "[φ, ψ]")?;
                let (l, r) = (f(self, 0, a), f(self, 1, a));
                if class == "sometime-before" {
                    Body::SometimeBefore(l?, r?)
                } else {
                    Body::SometimeAfter(l?, r?)
                }
            }
            "within" => {
                let a = self.args(p, x, 2, "[n, φ]")?;
                let n = self.number(&format!("{p}/0"), &a[0]);
                Body::Within(n?, f(self, 1, a)?)
            }
            "always-within" => {
                let a = self.args(p, x, 3, "[n, φ, ψ]")?;
                let n = self.number(&format!("{p}/0"), &a[0]);
                let (l, r) = (f(self, 1, a), f(self, 2, a));
                Body::AlwaysWithin(n?, l?, r?)
            }
            "hold-during" => {
                let a = self.args(p, x, 3, "[n1, n2, φ]")?;
                let n1 = self.number(&format!("{p}/0"), &a[0]);
                let n2 = self.number(&format!("{p}/1"), &a[1]);
                Body::HoldDuring(n1?, n2?, f(self, 2, a)?)
            }
            "hold-after" => {
                let a = self.args(p, x, 2, "[n, φ]")?;
                let n = self.number(&format!("{p}/0"), &a[0]);
                Body::HoldAfter(n?, f(self, 1, a)?)
            }
            _ => {
                let Some(m) = x.as_object() else {
                    self.err(p, "`forbid` takes `{\"action\": [name, args...], \"where\": φ, \"unless\" | \"until\": φ}`", None);
                    return None;
                };
                let mut action = None;
                let mut filter = None;
                let mut condition = None;
                for (k, v) in m {
                    let q = format!("{p}/{}", escape(k));
                    match k.as_str() {
                        "action" => action = self.app(&q, v, "an action"),
                        "where" => filter = self.formula(&q, v),
                        "unless" | "until" => {
                            if condition.is_some() {
                                self.err(
                                    &q,
                                    "a `forbid` has one condition: `unless` or `until`",
                                    None,
                                );
                            }
                            let reading = if k == "unless" {
                                Reading::State
                            } else {
                                Reading::Latched
                            };
                            condition = self.formula(&q, v).map(|f| (reading, f));
                        }
                        other => {
                            let help = did_you_mean(other, ["action", "where", "unless", "until"]);
                            self.err(
                                &q,
                                format!("unknown field `{other}` in `forbid`"),
                                help.or(Some(
                                    "the fields are: action, where, unless, until".into(),
                                )),
                            );
                        }
                    }
                }
                let Some(action) = action else {
                    self.err(
                        p,
                        "`forbid` needs an `action`",
                        Some("write `\"action\": [\"pick-up\", \"?b\"]`".into()),
                    );
                    return None;
                };
                Body::Forbid {
                    action,
                    filter,
                    condition,
                }
            }
        })
    }

    /// `[name, arg, ...]`
    fn app(&mut self, ptr: &str, v: &Value, what: &str) -> Option<App> {
        let Some(a) = v.as_array().filter(|a| !a.is_empty()) else {
            self.err(ptr, format!("expected {what} as `[name, arg, ...]`"), None);
            return None;
        };
        let name = self.string(&format!("{ptr}/0"), &a[0], "a name")?;
        let args: Option<Vec<Term>> = a[1..]
            .iter()
            .enumerate()
            .map(|(i, t)| self.term(&format!("{ptr}/{}", i + 1), t))
            .collect();
        Some(App {
            name,
            args: args?,
            span: self.span(ptr),
        })
    }

    fn term(&mut self, ptr: &str, v: &Value) -> Option<Term> {
        match v {
            Value::String(s) if s.starts_with('?') => Some(Term::Var(self.ident(ptr, s))),
            Value::String(s) if is_name(s) => Some(Term::Name(self.ident(ptr, s))),
            Value::String(s) => Some(Term::Str(s.clone(), self.span(ptr))),
            Value::Number(n) => Some(Term::Number(Number {
                value: n.as_f64().unwrap_or(0.0),
                int: n.as_u64(),
                span: self.span(ptr),
            })),
            Value::Object(m) if m.len() == 1 && m.contains_key("attr") => self
                .app(
                    &format!("{ptr}/attr"),
                    &m["attr"],
                    "an attribute application",
                )
                .map(Term::App),
            _ => {
                self.err(ptr, "expected a term: \"?var\", \"object\", a number, or {\"attr\": [name, \"?var\"]}", None);
                None
            }
        }
    }

    fn quant(&mut self, ptr: &str, v: &Value, with_body: bool) -> Option<Quant> {
        let Some(m) = v.as_object() else {
            self.err(
                ptr,
                "a quantifier is `{\"vars\": [{\"var\": \"?x\", \"type\": \"t\"}], \"where\": φ}`",
                None,
            );
            return None;
        };
        let mut binders = Vec::new();
        let mut filter = None;
        for (k, x) in m {
            let q = format!("{ptr}/{}", escape(k));
            match k.as_str() {
                "vars" => match x.as_array() {
                    Some(vs) => {
                        for (i, b) in vs.iter().enumerate() {
                            let bp = format!("{q}/{i}");
                            let var = b
                                .get("var")
                                .and_then(|s| s.as_str())
                                .filter(|s| s.starts_with('?'));
                            let extra = b
                                .as_object()
                                .is_some_and(|o| o.keys().any(|k| k != "var" && k != "type"));
                            match (var, extra) {
                                (Some(var), false) => {
                                    let ty = b
                                        .get("type")
                                        .and_then(|t| t.as_str())
                                        .map(|t| self.ident(&format!("{bp}/type"), t));
                                    binders.push(Binder {
                                        var: self.ident(&format!("{bp}/var"), var),
                                        ty,
                                    });
                                }
                                _ => self.err(
                                    &bp,
                                    "a variable is `{\"var\": \"?x\", \"type\": \"block\"}`",
                                    None,
                                ),
                            }
                        }
                    }
                    None => self.err(&q, "`vars` is an array", None),
                },
                "where" => filter = self.formula(&q, x).map(Box::new),
                "body" if with_body => {}
                other => self.err(
                    &q,
                    format!("unknown field `{other}` in a quantifier"),
                    Some("the fields are: vars, where, body".into()),
                ),
            }
        }
        if binders.is_empty() {
            self.err(ptr, "a quantifier needs `vars`", None);
            return None;
        }
        Some(Quant {
            binders,
            filter,
            span: self.span(ptr),
        })
    }

    fn formula(&mut self, ptr: &str, v: &Value) -> Option<Formula> {
        let span = self.span(ptr);
        let kind = match v {
            Value::Bool(true) => FormulaKind::True,
            Value::Bool(false) => FormulaKind::False,
            Value::Object(m) if m.len() == 1 => {
                let (k, x) = m.iter().next()?;
                let p = format!("{ptr}/{}", escape(k));
                let list = |r: &mut Self| -> Option<Vec<Formula>> {
                    match x.as_array() {
                        Some(a) => a
                            .iter()
                            .enumerate()
                            .map(|(i, f)| r.formula(&format!("{p}/{i}"), f))
                            .collect(),
                        None => {
                            r.err(&p, format!("`{k}` takes an array of formulas"), None);
                            None
                        }
                    }
                };
                match k.as_str() {
                    "atom" => FormulaKind::Atom(self.app(&p, x, "an atom")?),
                    "not" => FormulaKind::Not(Box::new(self.formula(&p, x)?)),
                    "and" => FormulaKind::And(list(self)?),
                    "or" => FormulaKind::Or(list(self)?),
                    "implies" => {
                        let mut fs = list(self)?;
                        if fs.len() != 2 {
                            self.err(&p, "`implies` takes [φ, ψ]", None);
                            return None;
                        }
                        let b = fs.pop()?;
                        let a = fs.pop()?;
                        FormulaKind::Implies(Box::new(a), Box::new(b))
                    }
                    "forall" | "exists" => {
                        let q = self.quant(&p, x, true)?;
                        let Some(body) = x.get("body") else {
                            self.err(&p, format!("`{k}` needs a `body`"), None);
                            return None;
                        };
                        let body = Box::new(self.formula(&format!("{p}/body"), body)?);
                        if k == "forall" {
                            FormulaKind::Forall(q, body)
                        } else {
                            FormulaKind::Exists(q, body)
                        }
                    }
                    op if CmpOp::from_symbol(op).is_some() => {
                        let Some(a) = x.as_array().filter(|a| a.len() == 2) else {
                            self.err(&p, format!("`{op}` takes [left, right]"), None);
                            return None;
                        };
                        let l = self.term(&format!("{p}/0"), &a[0]);
                        let r = self.term(&format!("{p}/1"), &a[1]);
                        FormulaKind::Cmp(l?, CmpOp::from_symbol(op).unwrap_or(CmpOp::Eq), r?)
                    }
                    other => {
                        let help = did_you_mean(other, FORMULA_KEYS.iter().copied())
                            .unwrap_or_else(|| {
                                format!(
                                    "a formula is one of: true, false, {}",
                                    FORMULA_KEYS
                                        .iter()
                                        .map(|k| format!("{{\"{k}\": ...}}"))
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                )
                            });
                        self.err(&p, format!("unknown formula `{other}`"), Some(help));
                        return None;
                    }
                }
            }
            _ => {
                self.err(ptr, "a formula is `true`, `false` or an object with one key such as `atom`, `and`, `not`, `forall`, `=`", None);
                return None;
            }
        };
        Some(Formula { kind, span })
    }
}

/// Whether a string is a plain name (it then stands for an object or a value written bare).
pub fn is_name(s: &str) -> bool {
    let mut cs = s.chars();
    cs.next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && cs.all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// Every value of a JSON document with its byte range and pointer, outermost first: one
/// pass over the text (a document of 100,000 values is indexed in milliseconds).
pub fn pointer_index(text: &str) -> Vec<(usize, usize, String)> {
    fn scan(
        b: &[u8],
        text: &str,
        p: usize,
        ptr: &mut String,
        out: &mut Vec<(usize, usize, String)>,
        depth: usize,
    ) -> Option<usize> {
        if depth > 256 {
            return None;
        }
        let mut p = skip_ws(b, p);
        let start = p;
        let me = out.len();
        out.push((start, start, ptr.clone()));
        let end = match b.get(p)? {
            b'{' => {
                p = skip_ws(b, p + 1);
                if b.get(p) == Some(&b'}') {
                    p + 1
                } else {
                    loop {
                        let key_end = string_end(b, p)?;
                        let key: String = serde_json::from_str(&text[p..key_end]).ok()?;
                        p = skip_ws(b, key_end);
                        if b.get(p)? != &b':' {
                            return None;
                        }
                        let n = ptr.len();
                        ptr.push('/');
                        ptr.push_str(&escape(&key));
                        let v_end = scan(b, text, p + 1, ptr, out, depth + 1)?;
                        ptr.truncate(n);
                        p = skip_ws(b, v_end);
                        match b.get(p)? {
                            b',' => p = skip_ws(b, p + 1),
                            b'}' => break p + 1,
                            _ => return None,
                        }
                    }
                }
            }
            b'[' => {
                p = skip_ws(b, p + 1);
                if b.get(p) == Some(&b']') {
                    p + 1
                } else {
                    let mut i = 0usize;
                    loop {
                        let n = ptr.len();
                        ptr.push('/');
                        ptr.push_str(&i.to_string());
                        let v_end = scan(b, text, p, ptr, out, depth + 1)?;
                        ptr.truncate(n);
                        i += 1;
                        p = skip_ws(b, v_end);
                        match b.get(p)? {
                            b',' => p = skip_ws(b, p + 1),
                            b']' => break p + 1,
                            _ => return None,
                        }
                    }
                }
            }
            _ => value_end(b, p)?,
        };
        out[me].1 = end;
        Some(end)
    }
    let mut out = Vec::new();
    let mut ptr = String::new();
    if scan(text.as_bytes(), text, 0, &mut ptr, &mut out, 0).is_none() {
        // Not a whole JSON document: keep what was indexed whole.
        out.retain(|(a, b, _)| b > a);
    }
    out
}

/// Gives every diagnostic in `file` (a JSON input) the pointer of the innermost value holding it.
pub fn attach_pointers(file: FileId, text: &str, diags: &mut Diagnostics) {
    if !diags
        .iter_mut()
        .any(|d| d.pointer.is_none() && d.span.is_some_and(|s| s.file == file))
    {
        return;
    }
    let index = pointer_index(text);
    // Pre-order, so sorted by start with parents first: the innermost value holding a span
    // is the last one starting at or before it, or one of that one's ancestors.
    let mut parent: Vec<Option<usize>> = vec![None; index.len()];
    let mut open: Vec<usize> = Vec::new();
    for (i, (s, e, _)) in index.iter().enumerate() {
        while open.last().is_some_and(|&j| index[j].1 <= *s) {
            open.pop();
        }
        parent[i] = open.last().copied();
        if e > s {
            open.push(i);
        }
    }
    for d in diags.iter_mut() {
        let Some(span) = d.span.filter(|s| s.file == file) else {
            continue;
        };
        if d.pointer.is_some() {
            continue;
        }
        let (a, b) = (span.start as usize, span.end as usize);
        let mut k = index.partition_point(|(s, _, _)| *s <= a).checked_sub(1);
        while let Some(i) = k {
            if index[i].0 <= a && b <= index[i].1 {
                break;
            }
            k = parent[i];
        }
        d.pointer = k.map(|i| index[i].2.clone());
    }
}

/// The byte range of the value a JSON pointer names in `text` (RFC 6901), if it is there.
pub fn locate(text: &str, pointer: &str) -> Option<(usize, usize)> {
    let b = text.as_bytes();
    let mut pos = skip_ws(b, 0);
    if pointer.is_empty() {
        return Some((pos, value_end(b, pos)?));
    }
    for raw in pointer.split('/').skip(1) {
        let tok = raw.replace("~1", "/").replace("~0", "~");
        pos = skip_ws(b, pos);
        match b.get(pos)? {
            b'{' => {
                let mut p = skip_ws(b, pos + 1);
                loop {
                    if b.get(p)? == &b'}' {
                        return None;
                    }
                    let key_end = string_end(b, p)?;
                    let key: String = serde_json::from_str(&text[p..key_end]).ok()?;
                    p = skip_ws(b, key_end);
                    if b.get(p)? != &b':' {
                        return None;
                    }
                    p = skip_ws(b, p + 1);
                    if key == tok {
                        pos = p;
                        break;
                    }
                    p = skip_ws(b, value_end(b, p)?);
                    if b.get(p)? == &b',' {
                        p = skip_ws(b, p + 1);
                    }
                }
            }
            b'[' => {
                let want: usize = tok.parse().ok()?;
                let mut p = skip_ws(b, pos + 1);
                for _ in 0..want {
                    if b.get(p)? == &b']' {
                        return None;
                    }
                    p = skip_ws(b, value_end(b, p)?);
                    if b.get(p)? == &b',' {
                        p = skip_ws(b, p + 1);
                    }
                }
                if b.get(p)? == &b']' {
                    return None;
                }
                pos = p;
            }
            _ => return None,
        }
    }
    Some((pos, value_end(b, pos)?))
}

fn skip_ws(b: &[u8], mut p: usize) -> usize {
    while p < b.len() && b[p].is_ascii_whitespace() {
        p += 1;
    }
    p
}

fn string_end(b: &[u8], p: usize) -> Option<usize> {
    if b.get(p)? != &b'"' {
        return None;
    }
    let mut i = p + 1;
    while i < b.len() {
        match b[i] {
            b'\\' => i += 2,
            b'"' => return Some(i + 1),
            _ => i += 1,
        }
    }
    None
}

fn value_end(b: &[u8], p: usize) -> Option<usize> {
    match b.get(p)? {
        b'"' => string_end(b, p),
        b'{' | b'[' => {
            let mut depth = 0usize;
            let mut i = p;
            while i < b.len() {
                match b[i] {
                    b'"' => {
                        i = string_end(b, i)?;
                        continue;
                    }
                    b'{' | b'[' => depth += 1,
                    b'}' | b']' => {
                        depth -= 1;
                        if depth == 0 {
                            return Some(i + 1);
                        }
                    }
                    _ => {}
                }
                i += 1;
            }
            None
        }
        _ => {
            let mut i = p;
            while i < b.len() && !matches!(b[i], b',' | b'}' | b']') && !b[i].is_ascii_whitespace()
            {
                i += 1;
            }
            Some(i)
        }
    }
}

/// A key given twice in one object: the byte ranges of both, quotes included.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DuplicateKey {
    pub first: (usize, usize),
    pub again: (usize, usize),
    pub key: String,
}

/// The first key given twice in one JSON object: the byte ranges of its first and its
/// second occurrence (quotes included), and the key. serde_json keeps the last silently; an
/// LLM that writes a key twice means something, so castl refuses to guess. Iterative, so any
/// nesting is safe; keys compare by their text as written.
pub fn duplicate_key(text: &str) -> Option<DuplicateKey> {
    enum Frame<'t> {
        Object {
            keys: rustc_hash::FxHashMap<&'t str, (usize, usize)>,
            want_key: bool,
        },
        Array,
    }
    let bytes = text.as_bytes();
    let mut stack: Vec<Frame<'_>> = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' => stack.push(Frame::Object {
                keys: Default::default(),
                want_key: true,
            }),
            b'[' => stack.push(Frame::Array),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => {
                if let Some(Frame::Object { want_key, .. }) = stack.last_mut() {
                    *want_key = true;
                }
            }
            b'"' => {
                let start = i;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                let end = (i + 1).min(bytes.len());
                if let Some(Frame::Object { keys, want_key }) = stack.last_mut()
                    && *want_key
                {
                    *want_key = false;
                    let key = text.get(start + 1..end.saturating_sub(1)).unwrap_or("");
                    if let Some(&first) = keys.get(key) {
                        return Some(DuplicateKey {
                            first,
                            again: (start, end),
                            key: key.to_string(),
                        });
                    }
                    keys.insert(key, (start, end));
                }
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// The E0202 (or scene E0206) error for a key given twice.
pub(crate) fn duplicate_key_error(
    file: FileId,
    text: &str,
    code: crate::diag::Code,
) -> Option<Diagnostic> {
    let DuplicateKey { first, again, key } = duplicate_key(text)?;
    Some(
        Diagnostic::error(
            code,
            Span::new(file, again.0, again.1),
            format!("`{key}` is given twice in one object"),
        )
        .with_label("given again here")
        .with_secondary(Span::new(file, first.0, first.1), "first given here")
        .with_help("keep one of them: JSON readers disagree on which one counts"),
    )
}
