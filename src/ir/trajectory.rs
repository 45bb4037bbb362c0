//! Arm motions as data: what motion grounding returns and the independent motion checker
//! re-checks, so that neither needs the other's code.

use super::ObjId;

/// What a segment of motion does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Free motion between two pre-poses (10 cm above a grasp or a placement).
    Transit,
    /// The straight move down to a grasp or a placement; the hand closes (a pick) or opens
    /// (a placement) at its end.
    Approach,
    /// The straight move back up.
    Retreat,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Transit => "transit",
            Phase::Approach => "approach",
            Phase::Retreat => "retreat",
        }
    }
}

/// Joint waypoints, traversed by straight lines in joint space.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub phase: Phase,
    /// The gap between the finger pads (metres).
    pub opening: f64,
    /// The block in the hand during the segment.
    pub holding: Option<ObjId>,
    pub waypoints: Vec<[f64; 7]>,
}

/// A grasp or a placement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grip {
    /// Pick `block` up (from a table or a block).
    Pick,
    /// Set `block` down on `onto` (a table or a block).
    Place,
}

/// The motion of one plan step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepMotion {
    /// The plan step's index (0-based).
    pub step: usize,
    pub grip: Grip,
    pub block: ObjId,
    pub onto: Option<ObjId>,
    pub segments: Vec<Segment>,
}

/// What a HouseChip step does on the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Errand {
    /// Through `door` from one room into the other.
    Move { from: ObjId, to: ObjId, door: ObjId },
    /// To the key, and pick it up.
    Fetch { key: ObjId },
    /// To the door, on this side, and unlock it.
    Unlock { door: ObjId },
    /// To within the visit radius of the room's centre.
    Visit { room: ObjId },
}

/// The path of one HouseChip step: map points (cell centres), traversed by straight lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub step: usize,
    pub errand: Errand,
    pub points: Vec<[f64; 2]>,
}
