//! Static attributes of objects (from a scene file), read by constraint filters at compile time,
//! and the scene's geometry (boxes with poses, the robot's base), read by motion grounding.

use super::ObjId;
use crate::diag::Span;
use std::collections::BTreeMap;

/// An attribute's value.
#[derive(Debug, Clone, PartialEq)]
pub enum AttrValue {
    Str(String),
    Num(f64),
    Bool(bool),
    List(Vec<AttrValue>),
}

impl AttrValue {
    pub fn kind(&self) -> &'static str {
        match self {
            AttrValue::Str(_) => "a string",
            AttrValue::Num(_) => "a number",
            AttrValue::Bool(_) => "a boolean",
            AttrValue::List(_) => "a list",
        }
    }
    /// The value as the DSL writes it.
    pub fn show(&self) -> String {
        match self {
            AttrValue::Str(s) if super::is_plain_name(s) => s.clone(),
            AttrValue::Str(s) => format!("{s:?}"),
            AttrValue::Num(x) => super::fmt_number(*x),
            AttrValue::Bool(b) => b.to_string(),
            AttrValue::List(xs) => format!(
                "[{}]",
                xs.iter()
                    .map(AttrValue::show)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// The attributes of each object, by object id then attribute name, and the geometry when the
/// scene file has one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    pub attrs: BTreeMap<ObjId, BTreeMap<String, AttrValue>>,
    /// Boxes of the objects that have a `"geometry"` entry.
    pub bodies: BTreeMap<ObjId, Body>,
    /// The robot's mounting, when the scene has a `"robot"` entry.
    pub robot: Option<Robot>,
    /// Rooms, doors and keys on a 2-D map (HouseChip), by object.
    pub regions: BTreeMap<ObjId, Region>,
    /// The 2-D map's settings, when the scene has a `"map"` entry.
    pub map: Option<Map>,
}

/// What a region of a 2-D map is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RegionKind {
    /// A rectangle `[x0, y0, x1, y1]`, walled all round.
    Room,
    /// A gap `[x0, y0, x1, y1]` (a horizontal or vertical segment) in the wall two rooms share.
    Door,
    /// A point `[x, y]` in a room.
    Key,
}

impl RegionKind {
    pub const ALL: &[(RegionKind, &str)] = &[
        (RegionKind::Room, "room"),
        (RegionKind::Door, "door"),
        (RegionKind::Key, "key"),
    ];
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(k, _)| *k == self)
            .map_or("room", |(_, s)| s)
    }
}

/// A room, a door or a key on the map. Points are `[x0, y0, x1, y1]` (a key's twice).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub kind: RegionKind,
    pub rect: [f64; 4],
    /// For a door, the scene's `"locked"` flag if it gives one.
    pub locked: Option<bool>,
    pub span: Span,
}

/// The box around the rooms among `regions`, `[x0, y0, x1, y1]` (the unit box when there are
/// none): the extent of a HouseChip map.
pub fn room_bounds(regions: &BTreeMap<ObjId, Region>) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for r in regions.values().filter(|r| r.kind == RegionKind::Room) {
        b = [
            b[0].min(r.rect[0]),
            b[1].min(r.rect[1]),
            b[2].max(r.rect[2]),
            b[3].max(r.rect[3]),
        ];
    }
    if b[0].is_finite() {
        b
    } else {
        [0.0, 0.0, 1.0, 1.0]
    }
}

impl Region {
    pub fn centre(&self) -> (f64, f64) {
        (
            (self.rect[0] + self.rect[2]) / 2.0,
            (self.rect[1] + self.rect[3]) / 2.0,
        )
    }
    /// Whether a point lies in the rectangle, `margin` inside its edges.
    pub fn holds(&self, x: f64, y: f64, margin: f64) -> bool {
        x >= self.rect[0] + margin
            && x <= self.rect[2] - margin
            && y >= self.rect[1] + margin
            && y <= self.rect[3] - margin
    }
}

/// A 2-D map's settings: the grid's cell size, the walls' thickness, the robot's start and
/// the obstacles the symbolic model does not know (furniture, rectangles `[x0, y0, x1, y1]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    pub resolution: f64,
    pub wall: f64,
    pub start: [f64; 2],
    pub obstacles: Vec<[f64; 4]>,
    /// How close to a room's centre a visit must come (the paper's 5 units).
    pub visit_radius: f64,
    pub span: Span,
}

/// What a body is to motion grounding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BodyKind {
    /// Stands on the floor; blocks stand on it.
    Table,
    /// Can be grasped; stands on a table or on another block.
    Block,
    /// Fixed geometry the symbolic model does not know (a wall, a lamp): never moves.
    Obstacle,
}

impl BodyKind {
    pub const ALL: &[(BodyKind, &str)] = &[
        (BodyKind::Table, "table"),
        (BodyKind::Block, "block"),
        (BodyKind::Obstacle, "obstacle"),
    ];
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(k, _)| *k == self)
            .map_or("obstacle", |(_, s)| s)
    }
}

/// A pose on the floor plane: the box's centre and its rotation about the vertical axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Radians, counter-clockwise seen from above.
    pub yaw: f64,
}

/// A box: its kind, the pose of its centre and its full extents along its own axes (metres).
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub kind: BodyKind,
    pub pose: Pose,
    pub size: [f64; 3],
    /// The body's `"geometry"` entry in the scene file.
    pub span: Span,
}

impl Body {
    pub fn bottom(&self) -> f64 {
        self.pose.z - self.size[2] / 2.0
    }
    pub fn top(&self) -> f64 {
        self.pose.z + self.size[2] / 2.0
    }
}

/// The robot's base pose and its home configuration (joint angles, radians), as the scene gives
/// them; `None` fields take the motion planner's defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    pub base: Pose,
    pub home: Option<Vec<f64>>,
    pub span: Span,
}

impl Scene {
    /// The rooms a door's gap lies on the wall of (two, in a well-formed map).
    pub fn door_rooms(&self, door: &Region) -> Vec<ObjId> {
        let [x0, y0, x1, y1] = door.rect;
        let on = |r: &Region| {
            let [a0, b0, a1, b1] = r.rect;
            if x0 == x1 {
                (x0 == a0 || x0 == a1) && y0 >= b0 && y1 <= b1
            } else {
                (y0 == b0 || y0 == b1) && x0 >= a0 && x1 <= a1
            }
        };
        self.regions
            .iter()
            .filter(|(_, r)| r.kind == RegionKind::Room && on(r))
            .map(|(o, _)| *o)
            .collect()
    }
    pub fn get(&self, o: ObjId, attr: &str) -> Option<&AttrValue> {
        self.attrs.get(&o).and_then(|m| m.get(attr))
    }
    /// Every attribute name, sorted.
    pub fn attribute_names(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self
            .attrs
            .values()
            .flat_map(|m| m.keys().map(String::as_str))
            .collect();
        v.sort();
        v.dedup();
        v
    }
    /// The values an attribute takes over all objects (list members counted one by one), sorted.
    pub fn values_of(&self, attr: &str) -> Vec<&AttrValue> {
        let mut v: Vec<&AttrValue> = Vec::new();
        for m in self.attrs.values() {
            match m.get(attr) {
                Some(AttrValue::List(xs)) => v.extend(xs.iter()),
                Some(x) => v.push(x),
                None => {}
            }
        }
        v.sort_by_key(|a| a.show());
        v.dedup();
        v
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CmpOp {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

impl CmpOp {
    pub const ALL: &[(CmpOp, &str)] = &[
        (CmpOp::Eq, "="),
        (CmpOp::Ne, "!="),
        (CmpOp::Lt, "<"),
        (CmpOp::Le, "<="),
        (CmpOp::Gt, ">"),
        (CmpOp::Ge, ">="),
    ];
    pub fn symbol(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(o, _)| *o == self)
            .map_or("=", |(_, s)| s)
    }
    pub fn from_symbol(s: &str) -> Option<CmpOp> {
        Self::ALL.iter().find(|(_, x)| *x == s).map(|(o, _)| *o)
    }
}

/// Compares two attribute values (numbers by value, strings by text; lists by membership for `=`).
pub fn compare(a: &AttrValue, op: CmpOp, b: &AttrValue) -> bool {
    use std::cmp::Ordering;
    let ord = match (a, b) {
        (AttrValue::Num(x), AttrValue::Num(y)) => x.partial_cmp(y),
        (AttrValue::Str(x), AttrValue::Str(y)) => Some(x.cmp(y)),
        (AttrValue::Bool(x), AttrValue::Bool(y)) => Some(x.cmp(y)),
        (AttrValue::List(xs), y) | (y, AttrValue::List(xs))
            if matches!(op, CmpOp::Eq | CmpOp::Ne) =>
        {
            let has = xs.contains(y);
            return if op == CmpOp::Eq { has } else { !has };
        }
        _ => None,
    };
    match (ord, op) {
        (None, CmpOp::Ne) => true,
        (None, _) => false,
        (Some(o), CmpOp::Eq) => o == Ordering::Equal,
        (Some(o), CmpOp::Ne) => o != Ordering::Equal,
        (Some(o), CmpOp::Lt) => o == Ordering::Less,
        (Some(o), CmpOp::Le) => o != Ordering::Greater,
        (Some(o), CmpOp::Gt) => o == Ordering::Greater,
        (Some(o), CmpOp::Ge) => o != Ordering::Less,
    }
}
