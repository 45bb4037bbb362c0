//! The HouseChip grounding: each step an errand of a mobile robot on the 2-D map (`motion::grid`,
//! A*), its failures turned into lemmas, the paths re-checked by `motion_check::route`.

use super::{Bug, Cause, Form, Grounding, Motions, Namer, Scenery};
use crate::diag::{Diagnostic, Diagnostics, Span, codes};
use crate::ground::{Fact, FluentId, Grounded, Index, Since};
use crate::ir::scene::{RegionKind, Scene};
use crate::ir::trajectory::{Errand, Route};
use crate::ir::{GroundAtom, ObjId, Task};
use crate::motion;
use crate::motion::grid::{Grid, NoRoute};
use crate::motion::rng::Rng;
use std::collections::BTreeSet;
use std::time::Instant;

/// The robot on the map: where it stands, which doors are open.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseState {
    pub at: [f64; 2],
    pub unlocked: BTreeSet<ObjId>,
}

/// The actions castl has errands for, with their parameter counts.
const ACTIONS: &[(&str, usize)] = &[("move", 3), ("pick-up", 2), ("unlock", 3), ("visit", 1)];

/// The errand of a ground action, by the housechip domain's action names.
pub fn errand(task: &Task, g: &Grounded, action: usize) -> Option<Errand> {
    let a = &g.actions[action];
    let name = task.domain.action(a.schema).name.as_str();
    let arg = |i: usize| a.args.get(i).copied();
    Some(match name {
        "move" => Errand::Move {
            from: arg(0)?,
            to: arg(1)?,
            door: arg(2)?,
        },
        "pick-up" => Errand::Fetch { key: arg(0)? },
        "unlock" => Errand::Unlock { door: arg(0)? },
        "visit" => Errand::Visit { room: arg(0)? },
        _ => return None,
    })
}

/// The HouseChip checks: the four errand actions, a map, geometry for every room, door and key,
/// and the map agreeing with `:init` (where the robot starts, which rooms each door joins,
/// where each key lies, which doors are locked).
pub fn check_house(task: &Task, scene: &Scene, scene_file: Span, diags: &mut Diagnostics) -> bool {
    let before = diags.error_count();
    super::actions_have_motion(
        task,
        scene_file,
        &|name, arity| ACTIONS.iter().any(|(n, k)| *n == name && *k == arity),
        &|name| {
            format!(
                "`{name}` has no errand: castl tamp grounds HouseChip's move (3 parameters), pick-up (2), unlock (3) and visit (1)"
            )
        },
        "use domains/housechip/domain.pddl, or `castl solve` for the task alone",
        diags,
    );
    let Some(map) = &scene.map else {
        diags.push(
            Diagnostic::error(codes::GEOMETRY, scene_file, "a HouseChip scene needs a `map`")
                .with_label("no `map` in this scene")
                .with_help("add `\"map\": {\"resolution\": 1, \"wall\": 1, \"start\": [x, y]}` (castl gen housechip writes whole maps)"),
        );
        return false;
    };
    super::objects_have_geometry(
        task,
        scene_file,
        &[("room", "room"), ("door", "door"), ("key", "key")],
        &|o| scene.regions.get(&o).map(|r| (r.kind.name(), r.span)),
        &|kind| {
            format!(
                "give it a `\"geometry\": {{\"kind\": \"{kind}\", ...}}` entry (docs/housechip.md)"
            )
        },
        diags,
    );
    if diags.error_count() > before {
        return false;
    }
    let pred = |n: &str| task.domain.find_pred(n);
    let init = |p: &str| -> Vec<&Vec<ObjId>> {
        let id = pred(p);
        task.problem
            .init
            .iter()
            .filter(|a| Some(a.pred) == id)
            .map(|a| &a.args)
            .collect()
    };
    let room_at = |x: f64, y: f64| {
        scene
            .regions
            .iter()
            .find(|(_, r)| r.kind == RegionKind::Room && r.holds(x, y, 0.0))
            .map(|(o, _)| *o)
    };
    let name = |o: ObjId| task.object(o).name.clone();
    let mismatch = |span: Span, msg: String| {
        Diagnostic::error(codes::SCENE_STATE, span, msg)
            .with_label("disagrees with :init")
            .with_help("make the map and `:init` agree")
    };
    // The start.
    let start_room = room_at(map.start[0], map.start[1]);
    let at: Vec<ObjId> = init("at")
        .iter()
        .filter_map(|a| a.first().copied())
        .collect();
    if at.len() != 1 || Some(at[0]) != start_room {
        diags.push(mismatch(
            map.span,
            format!(
                "the robot starts in {} on the map, but :init puts it {}",
                start_room.map_or("no room".into(), |r| format!("`{}`", name(r))),
                match at.as_slice() {
                    [] => "nowhere".to_string(),
                    [r] => format!("in `{}`", name(*r)),
                    _ => "in several rooms".to_string(),
                }
            ),
        ));
    }
    let connects = init("connects");
    let key_at = init("key-at");
    let locked = init("locked");
    for (&o, r) in &scene.regions {
        match r.kind {
            RegionKind::Door => {
                let mut geo = scene.door_rooms(r);
                geo.sort();
                let mut said: Vec<ObjId> = connects
                    .iter()
                    .filter(|a| a.len() == 3 && a[0] == o)
                    .flat_map(|a| [a[1], a[2]])
                    .collect();
                said.sort();
                said.dedup();
                if geo != said {
                    diags.push(mismatch(
                        r.span,
                        format!(
                            "on the map `{}` joins {}, but :init's `connects` says {}",
                            name(o),
                            list(&geo, &name),
                            list(&said, &name)
                        ),
                    ));
                }
                let is_locked = locked.iter().any(|a| a.first() == Some(&o));
                if r.locked.is_some_and(|l| l != is_locked) {
                    diags.push(mismatch(
                        r.span,
                        format!(
                            "the map says `{}` is {}, :init says it is {}",
                            name(o),
                            if is_locked { "unlocked" } else { "locked" },
                            if is_locked { "locked" } else { "unlocked" }
                        ),
                    ));
                }
            }
            RegionKind::Key => {
                let geo = room_at(r.rect[0], r.rect[1]);
                let said: Vec<ObjId> = key_at
                    .iter()
                    .filter(|a| a.first() == Some(&o))
                    .filter_map(|a| a.get(1).copied())
                    .collect();
                if said.len() != 1 || Some(said[0]) != geo {
                    diags.push(mismatch(
                        r.span,
                        format!(
                            "on the map `{}` lies in {}, but :init's `key-at` says {}",
                            name(o),
                            geo.map_or("no room".into(), |g| format!("`{}`", name(g))),
                            list(&said, &name)
                        ),
                    ));
                }
            }
            RegionKind::Room => {}
        }
    }
    diags.error_count() == before
}

fn list(os: &[ObjId], name: &dyn Fn(ObjId) -> String) -> String {
    if os.is_empty() {
        "none".into()
    } else {
        os.iter()
            .map(|&o| format!("`{}`", name(o)))
            .collect::<Vec<_>>()
            .join(" and ")
    }
}

/// The mobile robot's grounding of a plan.
pub(super) struct House<'a> {
    task: &'a Task,
    g: &'a Grounded,
    ix: Index<'a>,
    scene: &'a Scene,
    grid: Option<Grid>,
    state: BaseState,
    saved: Option<BaseState>,
    routes: Vec<Route>,
    states: Vec<BaseState>,
    deadline: Option<Instant>,
    stats: motion::Stats,
}

impl<'a> House<'a> {
    pub(super) fn new(
        task: &'a Task,
        g: &'a Grounded,
        scene: &'a Scene,
        deadline: Option<Instant>,
    ) -> Self {
        let grid = scene.map.as_ref().map(|m| Grid::new(m, &scene.regions));
        House {
            task,
            g,
            ix: Index::new(task, g),
            scene,
            grid,
            state: initial(scene),
            saved: None,
            routes: Vec::new(),
            states: Vec::new(),
            deadline,
            stats: motion::Stats::default(),
        }
    }
}

impl House<'_> {
    /// The sound form of an errand's failure: a route's existence depends only on the part
    /// of its room the robot stands in (walls and obstacles split a room into parts; errands
    /// other than `move` stay inside the room), on the locks of the doors of that room and of
    /// the room a `move` goes to, and on the static map. The part is pinned by how the robot
    /// last came into the room: through a door whose gap opens onto that part alone (and
    /// that is the only door from the room it came from), or not at all when it started in
    /// that part. `None` when the robot's last entry does not pin its part.
    fn part_blame(&self, n: &Namer, c: &Cause, s: &[bool], prefix: &[usize]) -> Option<Form> {
        let (Cause::Base(f), Some(grid), Some(map)) = (c, &self.grid, &self.scene.map) else {
            return None;
        };
        let (task, g) = (self.task, self.g);
        let at = task.domain.find_pred("at")?;
        let room = g
            .fluents
            .iter()
            .enumerate()
            .find(|(i, a)| s[*i] && a.pred == at)
            .and_then(|(_, a)| a.args.first().copied())?;
        // A route only gains cells as doors open: if the errand fails with every door open,
        // no lock matters, and the parts are those of the open map.
        let all = grid.all_doors();
        let locks_matter = grid.route(self.state.at, f.errand, &all).is_ok();
        let parts = grid.parts(
            room,
            if locks_matter {
                &self.state.unlocked
            } else {
                &all
            },
        );
        let here = grid.part_at(&parts, self.state.at)?;
        let connects = task.domain.find_pred("connects")?;
        let joins: Vec<(ObjId, ObjId, ObjId)> = task
            .problem
            .init
            .iter()
            .filter(|a| a.pred == connects && a.args.len() == 3)
            .map(|a| (a.args[0], a.args[1], a.args[2]))
            .collect();
        let one_way = |x: ObjId| joins.iter().filter(|j| (j.1, j.2) == (x, room)).count() == 1;
        let mut among = Vec::new();
        let mut last = Vec::new();
        let mut doors: Vec<ObjId> = Vec::new();
        for a in 0..g.actions.len() {
            if let Some(Errand::Move { from, to, door }) = errand(task, g, a)
                && to == room
            {
                among.push(a);
                let only = grid.door_parts(&parts, door);
                if one_way(from) && only.len() == 1 && only.contains(&here) {
                    last.push(a);
                    doors.push(door);
                }
            }
        }
        doors.sort();
        doors.dedup();
        let start_here = grid.part_at(&parts, map.start) == Some(here);
        let since = Since {
            among,
            last,
            or_none: start_here,
        };
        if !since.holds_after(prefix) {
            return None;
        }
        // The locks of the doors of this room and, for a move, of the room it goes to.
        let mut rooms = vec![room];
        if let Errand::Move { to, .. } = f.errand {
            rooms.push(to);
        }
        let mut state: Vec<(FluentId, bool)> = joins
            .iter()
            .filter(|_| locks_matter)
            .filter(|j| rooms.contains(&j.1) || rooms.contains(&j.2))
            .filter_map(|j| {
                let atom = GroundAtom {
                    pred: task.domain.find_pred("locked")?,
                    args: vec![j.0],
                };
                match self.ix.fact(&atom) {
                    Fact::Fluent(f) => Some(f),
                    Fact::Fixed(_) => None,
                }
            })
            .map(|l| (l, s[l as usize]))
            .collect();
        state.sort_unstable();
        state.dedup();
        // Every way in leads to this part: the history adds nothing.
        let trivial = since.last.len() == since.among.len()
            && grid.part_at(&parts, map.start).is_none_or(|p| p == here);
        let mut ways: Vec<String> = Vec::new();
        if !doors.is_empty() {
            let or: Vec<String> = doors.iter().map(|&d| format!("`{}`", n.obj(d))).collect();
            ways.push(format!(
                "last came into `{}` through {}",
                n.obj(room),
                or.join(" or ")
            ));
        }
        if start_here {
            ways.push(format!(
                "has not come into `{}` since the start",
                n.obj(room)
            ));
        }
        Some(Form {
            state,
            since: if trivial { Vec::new() } else { vec![since] },
            history: if trivial {
                Vec::new()
            } else {
                vec![format!("the robot {}", ways.join(" or "))]
            },
            sound: true,
            trust: format!(
                "the robot stands in the part of `{}` that way in reaches, and walls, obstacles and the locks fix the rest",
                n.obj(room)
            ),
        })
    }
}

fn initial(scene: &Scene) -> BaseState {
    BaseState {
        at: scene.map.as_ref().map_or([0.0, 0.0], |m| m.start),
        unlocked: scene
            .regions
            .iter()
            .filter(|(_, r)| r.kind == RegionKind::Door && r.locked == Some(false))
            .map(|(o, _)| *o)
            .collect(),
    }
}

/// The failure in words; `obstacles` are the map's, to say where the blocking ones stand.
pub(super) fn describe(n: &Namer, f: &NoRoute, obstacles: &[[f64; 4]]) -> String {
    let what = match f.errand {
        Errand::Move { from, to, door } => format!(
            "from `{}` through `{}` into `{}`",
            n.obj(from),
            n.obj(door),
            n.obj(to)
        ),
        Errand::Fetch { key } => format!("to the key `{}`", n.obj(key)),
        Errand::Unlock { door } => format!("to the door `{}`", n.obj(door)),
        Errand::Visit { room } => format!("to the centre of `{}`", n.obj(room)),
    };
    if f.walled {
        format!("no path {what}: walls and locked doors close it off")
    } else {
        let obs: Vec<String> = f
            .obstacles
            .iter()
            .map(|&i| match obstacles.get(i) {
                Some(o) => format!("#{} at [{}, {}, {}, {}]", i + 1, o[0], o[1], o[2], o[3]),
                None => format!("#{}", i + 1),
            })
            .collect();
        let verb = if obs.len() == 1 { "blocks" } else { "block" };
        format!("no path {what}: obstacle {} {verb} the way", obs.join(", "))
    }
}

impl Grounding for House<'_> {
    fn begin(&mut self) {
        self.state = initial(self.scene);
        self.routes.clear();
        self.states = vec![self.state.clone()];
    }
    fn save(&mut self) {
        self.saved = Some(self.state.clone());
    }
    fn restore(&mut self) {
        if let Some(s) = self.saved.take() {
            self.state = s;
        }
    }
    fn step(&mut self, i: usize, action: usize, _rng: &mut Rng) -> Result<(), Cause> {
        let (Some(grid), Some(e)) = (&self.grid, errand(self.task, self.g, action)) else {
            return Err(Cause::Base(NoRoute {
                errand: Errand::Visit { room: ObjId(0) },
                obstacles: Vec::new(),
                walled: true,
            }));
        };
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return Err(Cause::Base(NoRoute {
                errand: e,
                obstacles: Vec::new(),
                walled: false,
            }));
        }
        self.stats.queries += 1;
        let points = grid
            .route(self.state.at, e, &self.state.unlocked)
            .map_err(Cause::Base)?;
        self.state.at = *points.last().unwrap_or(&self.state.at);
        if let Errand::Unlock { door } = e {
            self.state.unlocked.insert(door);
        }
        self.routes.push(Route {
            step: i,
            errand: e,
            points,
        });
        self.states.push(self.state.clone());
        Ok(())
    }
    fn sampled(&self, _: &Cause) -> bool {
        // A* is exact: another try finds the same.
        false
    }
    fn random(&self) -> bool {
        // A* is exact: the same plan fails the same way with any seed or budget.
        false
    }
    fn set_level(&mut self, _: u32) {}
    fn blame(&self, n: &Namer, c: &Cause, s: &[bool], prefix: &[usize]) -> Form {
        self.part_blame(n, c, s, prefix).unwrap_or_else(|| {
            Form::heuristic(
                Vec::new(),
                "where in the room the robot stands is not a fluent: another way in may reach it",
            )
        })
    }
    fn whole(&self, s: &[bool]) -> Vec<FluentId> {
        (0..self.g.fluents.len())
            .filter(|&f| s[f])
            .map(|f| f as FluentId)
            .collect()
    }
    fn describe(&self, n: &Namer, c: &Cause) -> String {
        match c {
            Cause::Base(f) => describe(
                n,
                f,
                self.scene
                    .map
                    .as_ref()
                    .map_or(&[][..], |m| &m.obstacles[..]),
            ),
            Cause::Arm(_) => String::new(),
        }
    }
    fn scenery(&self) -> Scenery {
        Scenery::Base(self.state.clone())
    }
    fn stats(&self) -> motion::Stats {
        self.stats
    }
    fn end_attempt(&mut self) {}
    fn finish(&mut self, _last: &[bool]) -> Result<Motions, Bug> {
        let names: Vec<String> = self.task.objects().map(|(_, o)| o.name.clone()).collect();
        crate::motion_check::route::check(self.scene, &self.routes, &names).map_err(|e| {
            Bug::BadMotion {
                step: e.step,
                why: e.why,
            }
        })?;
        Ok(Motions::Base {
            routes: std::mem::take(&mut self.routes),
            states: std::mem::take(&mut self.states),
        })
    }
}
