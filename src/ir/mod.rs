//! The typed task IR: a resolved PDDL domain and problem.
//!
//! Names are lower case; every reference is resolved to an index (`TypeId`, `PredId`, `ObjId`,
//! ...), so a later phase never looks a name up again. Spans live beside the IR in [`Spans`],
//! whose equality is always true: two IRs are equal when they mean the same, wherever they came
//! from. Invariants (checked by the front end, relied on everywhere after it):
//! - every index is in range; type 0 is `object`; the type hierarchy is acyclic;
//! - every variable in a formula or effect is bound by a parameter or an enclosing quantifier;
//! - every atom has its predicate's arity; init atoms are ground.

mod display;
pub mod plan;
pub mod scene;
pub mod spec;
pub mod trajectory;
pub mod words;

pub use display::{FormulaDisplay, fmt_number};

/// Whether a string is a plain name (printed bare; otherwise quoted).
pub fn is_plain_name(s: &str) -> bool {
    let mut cs = s.chars();
    cs.next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && cs.all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

use crate::diag::Span;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TypeId(pub u32);
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PredId(pub u32);
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FuncId(pub u32);
/// An object: the domain's constants come first, then the problem's objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjId(pub u32);
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ActionId(pub u32);

impl TypeId {
    pub const OBJECT: TypeId = TypeId(0);
}

/// A requirement flag, as declared (`:strips`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Requirement {
    Strips,
    Typing,
    NegativePreconditions,
    DisjunctivePreconditions,
    Equality,
    ExistentialPreconditions,
    UniversalPreconditions,
    QuantifiedPreconditions,
    ConditionalEffects,
    Fluents,
    NumericFluents,
    ObjectFluents,
    Adl,
    DurativeActions,
    DurationInequalities,
    ContinuousEffects,
    DerivedPredicates,
    TimedInitialLiterals,
    Preferences,
    Constraints,
    ActionCosts,
    GoalUtilities,
    Time,
}

impl Requirement {
    /// Every requirement with its PDDL spelling.
    pub const ALL: &[(Requirement, &str)] = &[
        (Requirement::Strips, ":strips"),
        (Requirement::Typing, ":typing"),
        (
            Requirement::NegativePreconditions,
            ":negative-preconditions",
        ),
        (
            Requirement::DisjunctivePreconditions,
            ":disjunctive-preconditions",
        ),
        (Requirement::Equality, ":equality"),
        (
            Requirement::ExistentialPreconditions,
            ":existential-preconditions",
        ),
        (
            Requirement::UniversalPreconditions,
            ":universal-preconditions",
        ),
        (
            Requirement::QuantifiedPreconditions,
            ":quantified-preconditions",
        ),
        (Requirement::ConditionalEffects, ":conditional-effects"),
        (Requirement::Fluents, ":fluents"),
        (Requirement::NumericFluents, ":numeric-fluents"),
        (Requirement::ObjectFluents, ":object-fluents"),
        (Requirement::Adl, ":adl"),
        (Requirement::DurativeActions, ":durative-actions"),
        (Requirement::DurationInequalities, ":duration-inequalities"),
        (Requirement::ContinuousEffects, ":continuous-effects"),
        (Requirement::DerivedPredicates, ":derived-predicates"),
        (Requirement::TimedInitialLiterals, ":timed-initial-literals"),
        (Requirement::Preferences, ":preferences"),
        (Requirement::Constraints, ":constraints"),
        (Requirement::ActionCosts, ":action-costs"),
        (Requirement::GoalUtilities, ":goal-utilities"),
        (Requirement::Time, ":time"),
    ];

    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(r, _)| *r == self)
            .map_or("", |(_, n)| n)
    }

    pub fn from_name(s: &str) -> Option<Requirement> {
        Self::ALL.iter().find(|(_, n)| *n == s).map(|(r, _)| *r)
    }

    /// The requirements a declared one implies (PDDL 3.1: `:adl` implies, among others,
    /// `:typing` and `:conditional-effects`), itself included.
    pub fn implied(self) -> &'static [Requirement] {
        use Requirement::*;
        match self {
            Adl => &[
                Adl,
                Strips,
                Typing,
                NegativePreconditions,
                DisjunctivePreconditions,
                Equality,
                QuantifiedPreconditions,
                ExistentialPreconditions,
                UniversalPreconditions,
                ConditionalEffects,
            ],
            QuantifiedPreconditions => &[
                QuantifiedPreconditions,
                ExistentialPreconditions,
                UniversalPreconditions,
            ],
            Fluents => &[Fluents, NumericFluents, ObjectFluents],
            TimedInitialLiterals => &[TimedInitialLiterals, DurativeActions],
            Strips => &[Strips],
            Typing => &[Typing],
            NegativePreconditions => &[NegativePreconditions],
            DisjunctivePreconditions => &[DisjunctivePreconditions],
            Equality => &[Equality],
            ExistentialPreconditions => &[ExistentialPreconditions],
            UniversalPreconditions => &[UniversalPreconditions],
            ConditionalEffects => &[ConditionalEffects],
            NumericFluents => &[NumericFluents],
            ObjectFluents => &[ObjectFluents],
            DurativeActions => &[DurativeActions],
            DurationInequalities => &[DurationInequalities],
            ContinuousEffects => &[ContinuousEffects],
            DerivedPredicates => &[DerivedPredicates],
            Preferences => &[Preferences],
            Constraints => &[Constraints],
            ActionCosts => &[ActionCosts],
            GoalUtilities => &[GoalUtilities],
            Time => &[Time],
        }
    }

    /// Adds the requirement to a declared list unless one there already implies it.
    pub fn declare_in(self, reqs: &mut Vec<Requirement>) {
        if !reqs.iter().any(|d| d.implied().contains(&self)) {
            reqs.push(self);
        }
    }
}

impl Formula {
    /// The requirement flags the formula needs beyond STRIPS (with repeats): a negated
    /// compound, like a disjunction, needs `:disjunctive-preconditions` too.
    pub fn requirements(&self, out: &mut Vec<Requirement>) {
        match self {
            Formula::True | Formula::Atom(_) => {}
            Formula::Eq(..) => out.push(Requirement::Equality),
            Formula::Not(x) => {
                if !matches!(**x, Formula::Atom(_) | Formula::Eq(..)) {
                    out.push(Requirement::DisjunctivePreconditions);
                }
                out.push(Requirement::NegativePreconditions);
                x.requirements(out);
            }
            Formula::Or(xs) => {
                out.push(Requirement::DisjunctivePreconditions);
                xs.iter().for_each(|x| x.requirements(out));
            }
            Formula::And(xs) => xs.iter().for_each(|x| x.requirements(out)),
            Formula::Imply(a, b) => {
                out.push(Requirement::DisjunctivePreconditions);
                a.requirements(out);
                b.requirements(out);
            }
            Formula::Forall(_, x) => {
                out.push(Requirement::UniversalPreconditions);
                x.requirements(out);
            }
            Formula::Exists(_, x) => {
                out.push(Requirement::ExistentialPreconditions);
                x.requirements(out);
            }
            Formula::Preference(_, x) => x.requirements(out),
        }
    }
}

/// A declared type. `object` is type 0 and has no parents.
#[derive(Debug, Clone, PartialEq)]
pub struct Type {
    pub name: String,
    /// Direct supertypes (more than one only through `(either ...)` in `:types`).
    pub parents: Vec<TypeId>,
}

/// A type as written at a parameter or object: one type, or `(either t1 t2 ...)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TypeSpec(pub Vec<TypeId>);

impl TypeSpec {
    pub fn object() -> TypeSpec {
        TypeSpec(vec![TypeId::OBJECT])
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    pub name: String,
    pub ty: TypeSpec,
}

/// A typed parameter or quantified variable; the name keeps its `?`.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: String,
    pub ty: TypeSpec,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Predicate {
    pub name: String,
    pub params: Vec<Param>,
}

/// A function's value type: a number, or (object fluents) an object of a type.
#[derive(Debug, Clone, PartialEq)]
pub enum FunctionType {
    Number,
    Object(TypeSpec),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Function {
    pub name: String,
    pub params: Vec<Param>,
    pub ty: FunctionType,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Term {
    /// A variable, with its `?`.
    Var(String),
    Obj(ObjId),
}

#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Atom {
    pub pred: PredId,
    pub args: Vec<Term>,
}

/// A ground atom of `:init`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GroundAtom {
    pub pred: PredId,
    pub args: Vec<ObjId>,
}

/// A condition: a precondition, a goal, a derived predicate's body, a constraint's formula.
#[derive(Debug, Clone, PartialEq)]
pub enum Formula {
    /// `(and)`.
    True,
    Atom(Atom),
    Eq(Term, Term),
    Not(Box<Formula>),
    And(Vec<Formula>),
    Or(Vec<Formula>),
    Imply(Box<Formula>, Box<Formula>),
    Forall(Vec<Param>, Box<Formula>),
    Exists(Vec<Param>, Box<Formula>),
    /// `(preference name φ)` in a goal or precondition: soft, reported, never enforced.
    Preference(Option<String>, Box<Formula>),
}

/// A numeric expression: action costs and metrics.
#[derive(Debug, Clone, PartialEq)]
pub enum NumExpr {
    Number(f64),
    /// `(f a b)`, `(total-cost)`.
    Fluent(FuncId, Vec<Term>),
    /// `(is-violated name)` in a metric.
    IsViolated(String),
    /// `(total-time)` in a metric.
    TotalTime,
    Add(Vec<NumExpr>),
    Sub(Box<NumExpr>, Box<NumExpr>),
    Neg(Box<NumExpr>),
    Mul(Vec<NumExpr>),
    Div(Box<NumExpr>, Box<NumExpr>),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    Add(Atom),
    Del(Atom),
    And(Vec<Effect>),
    Forall(Vec<Param>, Box<Effect>),
    When(Formula, Box<Effect>),
    /// `(increase (total-cost) e)`: the only numeric effect castl supports.
    IncreaseCost(NumExpr),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    pub name: String,
    pub params: Vec<Param>,
    /// PDDL 1.2 `:vars`: more variables, bound like parameters but chosen by the planner; a
    /// plan step names only `params`. Empty in PDDL 2.1 and later.
    pub vars: Vec<Param>,
    pub precondition: Formula,
    pub effect: Effect,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Derived {
    pub pred: PredId,
    pub params: Vec<Param>,
    pub body: Formula,
}

/// A PDDL3 state-trajectory constraint (`:constraints`). Times in `within`, `always-within`,
/// `hold-during` and `hold-after` count plan steps in castl's classical setting.
#[derive(Debug, Clone, PartialEq)]
pub enum Constraint {
    And(Vec<Constraint>),
    Forall(Vec<Param>, Box<Constraint>),
    Preference(Option<String>, Box<Constraint>),
    AtEnd(Formula),
    Always(Formula),
    Sometime(Formula),
    Within(f64, Formula),
    AtMostOnce(Formula),
    SometimeAfter(Formula, Formula),
    SometimeBefore(Formula, Formula),
    AlwaysWithin(f64, Formula, Formula),
    HoldDuring(f64, f64, Formula),
    HoldAfter(f64, Formula),
}

impl Constraint {
    /// The PDDL3 keyword of the operator (`always`, `sometime-before`, `at end`, ...).
    pub fn keyword(&self) -> &'static str {
        match self {
            Constraint::And(_) => "and",
            Constraint::Forall(..) => "forall",
            Constraint::Preference(..) => "preference",
            Constraint::AtEnd(_) => "at end",
            Constraint::Always(_) => "always",
            Constraint::Sometime(_) => "sometime",
            Constraint::Within(..) => "within",
            Constraint::AtMostOnce(_) => "at-most-once",
            Constraint::SometimeAfter(..) => "sometime-after",
            Constraint::SometimeBefore(..) => "sometime-before",
            Constraint::AlwaysWithin(..) => "always-within",
            Constraint::HoldDuring(..) => "hold-during",
            Constraint::HoldAfter(..) => "hold-after",
        }
    }

    /// The top-level conjuncts: `(and c1 c2)` gives `[c1, c2]`, nested `and`s flattened.
    pub fn conjuncts(&self) -> Vec<&Constraint> {
        match self {
            Constraint::And(cs) => cs.iter().flat_map(Constraint::conjuncts).collect(),
            c => vec![c],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Optimization {
    Minimize,
    Maximize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    pub optimization: Optimization,
    pub expr: NumExpr,
}

/// A numeric fluent's initial value: `(= (road-length a b) 5)`.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericInit {
    pub func: FuncId,
    pub args: Vec<ObjId>,
    pub value: f64,
}

/// Where the parts of a domain came from. Equality ignores it (see the module comment).
#[derive(Debug, Clone, Default)]
pub struct DomainSpans {
    pub name: Option<Span>,
    pub types: Vec<Span>,
    pub constants: Vec<Span>,
    pub predicates: Vec<Span>,
    pub functions: Vec<Span>,
    pub actions: Vec<Span>,
    pub derived: Vec<Span>,
    pub constraints: Vec<Span>,
}

impl PartialEq for DomainSpans {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

#[derive(Debug, Clone, Default)]
pub struct ProblemSpans {
    pub name: Option<Span>,
    pub domain_name: Option<Span>,
    pub objects: Vec<Span>,
    pub init: Vec<Span>,
    pub goal: Option<Span>,
    /// One per top-level conjunct of `:constraints`, in [`Constraint::conjuncts`] order.
    pub constraints: Vec<Span>,
}

impl PartialEq for ProblemSpans {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    pub name: String,
    pub requirements: Vec<Requirement>,
    pub types: Vec<Type>,
    pub constants: Vec<Object>,
    pub predicates: Vec<Predicate>,
    pub functions: Vec<Function>,
    pub actions: Vec<Action>,
    pub derived: Vec<Derived>,
    /// Domain-level `:constraints` (IPC-2006 uses them), hard for every problem.
    pub constraints: Option<Constraint>,
    pub spans: DomainSpans,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub name: String,
    /// The domain name the problem declares, as written.
    pub domain_name: String,
    pub requirements: Vec<Requirement>,
    /// The problem's own objects; their ids follow the domain's constants.
    pub objects: Vec<Object>,
    pub init: Vec<GroundAtom>,
    pub numeric_init: Vec<NumericInit>,
    pub goal: Formula,
    pub constraints: Option<Constraint>,
    pub metric: Option<Metric>,
    pub spans: ProblemSpans,
}

/// A domain with one of its problems: what everything after the front end works on.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub domain: Domain,
    pub problem: Problem,
}

impl Domain {
    pub fn type_name(&self, t: TypeId) -> &str {
        &self.types[t.0 as usize].name
    }
    pub fn pred(&self, p: PredId) -> &Predicate {
        &self.predicates[p.0 as usize]
    }
    pub fn func(&self, f: FuncId) -> &Function {
        &self.functions[f.0 as usize]
    }
    pub fn find_type(&self, name: &str) -> Option<TypeId> {
        self.types
            .iter()
            .position(|t| t.name == name)
            .map(|i| TypeId(i as u32))
    }
    pub fn find_pred(&self, name: &str) -> Option<PredId> {
        self.predicates
            .iter()
            .position(|p| p.name == name)
            .map(|i| PredId(i as u32))
    }
    pub fn find_func(&self, name: &str) -> Option<FuncId> {
        self.functions
            .iter()
            .position(|p| p.name == name)
            .map(|i| FuncId(i as u32))
    }
    pub fn find_action(&self, name: &str) -> Option<ActionId> {
        self.actions
            .iter()
            .position(|a| a.name == name)
            .map(|i| ActionId(i as u32))
    }
    pub fn action(&self, a: ActionId) -> &Action {
        &self.actions[a.0 as usize]
    }

    /// Whether `sub` is `sup` or one of its descendants.
    pub fn is_subtype(&self, sub: TypeId, sup: TypeId) -> bool {
        if sub == sup || sup == TypeId::OBJECT {
            return true;
        }
        let mut stack = vec![sub];
        let mut seen = vec![false; self.types.len()];
        while let Some(t) = stack.pop() {
            if t == sup {
                return true;
            }
            if !std::mem::replace(&mut seen[t.0 as usize], true) {
                stack.extend(self.types[t.0 as usize].parents.iter().copied());
            }
        }
        false
    }

    /// Whether every value of `sub` is a value of `sup`.
    pub fn spec_within(&self, sub: &TypeSpec, sup: &TypeSpec) -> bool {
        sub.0
            .iter()
            .all(|&s| sup.0.iter().any(|&t| self.is_subtype(s, t)))
    }

    /// Whether some object could have both types (one is a subtype of the other, or they share
    /// a subtype).
    pub fn specs_overlap(&self, a: &TypeSpec, b: &TypeSpec) -> bool {
        a.0.iter().any(|&x| {
            b.0.iter().any(|&y| {
                self.is_subtype(x, y)
                    || self.is_subtype(y, x)
                    || (0..self.types.len() as u32)
                        .map(TypeId)
                        .any(|z| self.is_subtype(z, x) && self.is_subtype(z, y))
            })
        })
    }

    pub fn has_requirement(&self, r: Requirement) -> bool {
        self.requirements.iter().any(|d| d.implied().contains(&r))
    }

    /// The printed form of a type spec: `block` or `(either a b)`.
    pub fn spec_name(&self, s: &TypeSpec) -> String {
        if s.0.len() == 1 {
            self.type_name(s.0[0]).to_string()
        } else {
            let names: Vec<&str> = s.0.iter().map(|&t| self.type_name(t)).collect();
            format!("(either {})", names.join(" "))
        }
    }
}

impl Task {
    /// An object's name: a constant of the domain or an object of the problem.
    pub fn object(&self, o: ObjId) -> &Object {
        let i = o.0 as usize;
        let k = self.domain.constants.len();
        if i < k {
            &self.domain.constants[i]
        } else {
            &self.problem.objects[i - k]
        }
    }
    pub fn object_count(&self) -> usize {
        self.domain.constants.len() + self.problem.objects.len()
    }
    pub fn objects(&self) -> impl Iterator<Item = (ObjId, &Object)> {
        self.domain
            .constants
            .iter()
            .chain(&self.problem.objects)
            .enumerate()
            .map(|(i, o)| (ObjId(i as u32), o))
    }
    pub fn find_object(&self, name: &str) -> Option<ObjId> {
        self.objects().find(|(_, o)| o.name == name).map(|(i, _)| i)
    }
    /// Whether an object belongs to a type spec.
    pub fn is_instance(&self, o: ObjId, spec: &TypeSpec) -> bool {
        self.domain.spec_within(&self.object(o).ty, spec)
    }
    /// The objects of a type spec, in id order.
    pub fn objects_of<'a>(&'a self, spec: &'a TypeSpec) -> impl Iterator<Item = ObjId> + 'a {
        self.objects()
            .filter(move |(i, _)| self.is_instance(*i, spec))
            .map(|(i, _)| i)
    }
}
