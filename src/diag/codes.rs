//! The registry of diagnostic codes. Each phase owns a range:
//! `E00xx` syntax, `E01xx` PDDL meaning, `E02xx` constraint specs and scenes,
//! `E03xx` plans, `E09xx` input/output; warnings are `W` with the same ranges.
//! A code, once given out, keeps its meaning: scripts and the LLM loop match on it.

use std::fmt;

/// A stable diagnostic code such as `E0102`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Code(&'static str);

impl Code {
    pub const fn as_str(self) -> &'static str {
        self.0
    }
    /// The one-line explanation of a code, from [`ALL`].
    pub fn explain(self) -> &'static str {
        ALL.iter().find(|(c, _)| *c == self).map_or("", |(_, e)| e)
    }
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }
}

macro_rules! codes {
    ($($name:ident = $code:literal : $what:literal;)*) => {
        $(#[doc = $what] pub const $name: Code = Code($code);)*
        /// Every code with its explanation, in order.
        pub const ALL: &[(Code, &str)] = &[$(($name, $what)),*];
    };
}

codes! {
    // Syntax.
    UNCLOSED = "E0001": "a `(` is never closed";
    UNEXPECTED_CLOSE = "E0002": "a `)` closes nothing";
    SYNTAX = "E0003": "text that is not an s-expression, or a token in the wrong place";
    MALFORMED = "E0004": "a form does not have the shape its keyword requires";
    UNKNOWN_SECTION = "E0005": "an unknown section or field keyword (`:typs`)";
    UNKNOWN_REQUIREMENT = "E0006": "an unknown requirement flag";
    DUPLICATE_SECTION = "E0007": "a section given twice";
    NO_DEFINE = "E0008": "a file without a domain or problem, or with one too many";
    UNSUPPORTED = "E0010": "a PDDL feature castl parses but does not support (durative actions, numeric conditions)";
    TOO_LARGE = "E0011": "a task too large to ground within castl's work budget (too many objects, parameters or nested quantifiers), or a hard constraint with more than two million instances";
    // Meaning.
    UNDEFINED_TYPE = "E0101": "a type that is not declared";
    UNDEFINED_PREDICATE = "E0102": "a predicate that is not declared";
    UNDEFINED_OBJECT = "E0103": "an object or constant that is not declared";
    UNDEFINED_VARIABLE = "E0104": "a variable that no parameter or quantifier binds";
    WRONG_ARITY = "E0105": "a predicate, function or action given the wrong number of arguments";
    WRONG_TYPE = "E0106": "an argument whose type can never match the parameter's";
    DUPLICATE = "E0107": "a name defined twice";
    UNDEFINED_FUNCTION = "E0108": "a function that is not declared";
    UNDEFINED_ACTION = "E0109": "an action that is not declared";
    CYCLIC_TYPES = "E0110": "a type hierarchy with a cycle";
    DOMAIN_MISMATCH = "W0101": "a problem names another domain than the one given";
    MISSING_REQUIREMENT = "W0102": "a feature used whose requirement is not declared";
    REDECLARED = "W0103": "a name declared again with the same meaning (harmless, but likely a slip)";
    NO_EFFECT = "W0104": "something that has no effect (a negative literal in `:init`)";
    // Constraint specs and scenes.
    SPEC_SYNTAX = "E0201": "text that is not the constraint language";
    SPEC_JSON = "E0202": "JSON that is not a constraint spec or a scene (a missing, unknown or mistyped field)";
    UNKNOWN_ATTRIBUTE = "E0203": "an attribute that no object of the scene has";
    ATTRIBUTE_VALUE = "E0204": "a value that an attribute never takes, or of the wrong kind";
    UNSOLVABLE = "E0205": "a constraint that no plan can satisfy (`always φ` false in the initial state)";
    SCENE = "E0206": "a scene that names an unknown object or gives a value of no supported kind";
    AMBIGUOUS = "E0207": "a name that is both a predicate and an attribute";
    NOT_STATIC = "E0208": "a `where` filter that tests something the plan changes (filters are evaluated at compile time)";
    GEOMETRY = "E0209": "scene geometry that cannot stand (a size that is not positive, overlapping bodies, a floating block, a number that is not finite)";
    SCENE_STATE = "E0210": "scene geometry that disagrees with the problem's initial state (a block `on-table` one table but standing on another)";
    EMPTY_QUANTIFIER = "W0201": "a quantifier over no object, after filters";
    TRIVIAL = "W0202": "a constraint that is always true or always false once attributes are evaluated";
    UNUSED_VARIABLE = "W0203": "a variable bound by a quantifier that the constraint never uses";
    LOOKALIKE_VARIABLE = "W0204": "a new pattern variable (any object) whose name is close to a bound one";
    NEVER_APPLICABLE = "W0205": "a `forbid` pattern whose every match the static facts of `:init` make inapplicable (it forbids steps no plan can take)";
    // Plans.
    PLAN_SYNTAX = "E0301": "a plan line that is not `(action arg ...)` (optionally time-stamped)";
    PLAN_ACTION = "E0302": "a plan step naming an action the domain does not have";
    PLAN_ARITY = "E0303": "a plan step with the wrong number of arguments";
    PLAN_OBJECT = "E0304": "a plan step naming an object the problem does not have";
    // Input and output.
    IO = "E0901": "a file that cannot be read or written";
    NO_BACKEND = "E0902": "a solver backend this build of castl does not have";
    TIME_LIMIT = "E0903": "the time limit (--timeout) ran out before the search began";
}

/// What usually fixes each code: the help line of a diagnostic that carries none of its own,
/// and the last paragraph of `castl explain CODE`.
pub const FIXES: &[(Code, &str)] = &[
    (
        UNCLOSED,
        "add the missing `)`; the list the message points at is the one left open",
    ),
    (
        UNEXPECTED_CLOSE,
        "remove the `)`, or add the `(` it was meant to close",
    ),
    (
        SYNTAX,
        "PDDL is `(keyword ...)` lists of names, `?variables` and numbers; check the text at the mark",
    ),
    (
        MALFORMED,
        "write the form as its keyword requires: see the PDDL reference for sections, docs/constraints.md for specs",
    ),
    (
        UNKNOWN_SECTION,
        "use a section PDDL defines (`:types`, `:predicates`, `:action`, `:objects`, `:init`, `:goal`, ...)",
    ),
    (
        UNKNOWN_REQUIREMENT,
        "use a PDDL requirement flag (`:strips`, `:typing`, `:negative-preconditions`, ...), or drop it",
    ),
    (DUPLICATE_SECTION, "merge the two sections into one"),
    (
        NO_DEFINE,
        "give each file one `(define (domain ...))` or `(define (problem ...))`, and pass the domain then the problem",
    ),
    (
        UNSUPPORTED,
        "castl plans classical tasks: compile the feature away first, or use `castl validate`, which reads more",
    ),
    (
        TOO_LARGE,
        "ground a smaller task: fewer objects, fewer parameters per action, or fewer nested quantifiers",
    ),
    (
        UNDEFINED_TYPE,
        "declare the type in `:types`, or use one that is declared",
    ),
    (
        UNDEFINED_PREDICATE,
        "declare the predicate in `:predicates`, or use one that is declared (with its arity)",
    ),
    (
        UNDEFINED_OBJECT,
        "declare the object in `:objects` (or as a domain constant), or use one that exists",
    ),
    (
        UNDEFINED_VARIABLE,
        "bind the variable in `:parameters` or a quantifier, or use a bound one",
    ),
    (
        WRONG_ARITY,
        "give as many arguments as the declaration has parameters; the message shows the declaration",
    ),
    (
        WRONG_TYPE,
        "pass an object of the parameter's type, or change the declaration",
    ),
    (DUPLICATE, "rename one of the two, or remove the repeat"),
    (
        UNDEFINED_FUNCTION,
        "declare the function in `:functions`, or use one that is declared",
    ),
    (
        UNDEFINED_ACTION,
        "use an action of the domain; the message lists them",
    ),
    (
        CYCLIC_TYPES,
        "make the type hierarchy a tree: no type may be its own ancestor",
    ),
    (
        DOMAIN_MISMATCH,
        "make the problem's `(:domain NAME)` the domain's name",
    ),
    (MISSING_REQUIREMENT, "add the flag to `:requirements`"),
    (REDECLARED, "remove the second declaration"),
    (
        NO_EFFECT,
        "remove it: the initial state lists what is true, everything else is false",
    ),
    (
        SPEC_SYNTAX,
        "write the constraint as docs/constraints.md shows: `never on(a, b)`, `forbid pick-up(?b) until clear(?b)`",
    ),
    (
        SPEC_JSON,
        "write the JSON as docs/constraints.md's JSON form shows, each key once",
    ),
    (
        UNKNOWN_ATTRIBUTE,
        "use an attribute the scene gives its objects; the message lists them",
    ),
    (
        ATTRIBUTE_VALUE,
        "compare with a value the attribute takes; the message lists them",
    ),
    (
        UNSOLVABLE,
        "the initial state breaks the constraint: change the constraint or the initial state",
    ),
    (
        SCENE,
        "name only the problem's objects in the scene, with string, number, boolean or list values, each key once",
    ),
    (
        AMBIGUOUS,
        "rename the attribute or the predicate, so that each name means one thing",
    ),
    (
        NOT_STATIC,
        "test only attributes and static predicates in `where`; move fluent tests into the body",
    ),
    (
        GEOMETRY,
        "give every box positive finite sizes, rest each block on a table or a block and each table on the floor (z = 0), and keep boxes apart",
    ),
    (
        SCENE_STATE,
        "make the scene agree with `:init`: a block `on-table` a table stands on it, a block `on` another stands on that one",
    ),
    (
        EMPTY_QUANTIFIER,
        "check the quantifier's type and filter: as written it ranges over nothing",
    ),
    (
        TRIVIAL,
        "as written it constrains nothing or everything: check the attribute values, filters and condition",
    ),
    (
        UNUSED_VARIABLE,
        "use the variable in the constraint, or drop it from the quantifier",
    ),
    (
        LOOKALIKE_VARIABLE,
        "write the bound variable's name if that is what is meant",
    ),
    (
        NEVER_APPLICABLE,
        "match the action the constraint is about: as written, the actions it forbids could never be taken anyway",
    ),
    (
        PLAN_SYNTAX,
        "write one step per line as `(action arg ...)`, optionally `TIME: (action ...) [DURATION]`",
    ),
    (
        PLAN_ACTION,
        "use an action of the domain; the message lists the close ones",
    ),
    (
        PLAN_ARITY,
        "give the step as many objects as the action has parameters",
    ),
    (PLAN_OBJECT, "use an object of the problem"),
    (
        IO,
        "check the path, that the file exists and is readable, and that the output folder is writable",
    ),
    (
        NO_BACKEND,
        "rebuild with the feature (`cargo build --features z3`), or use the default backend",
    ),
    (TIME_LIMIT, "give more time (--timeout), or a smaller task"),
];

impl Code {
    /// What usually fixes it (see [`FIXES`]).
    pub fn fix(self) -> Option<&'static str> {
        FIXES.iter().find(|(c, _)| *c == self).map(|(_, f)| *f)
    }
}
