//! The Python class `View`: what a robot may observe when its Python strategy decides (the
//! core's `Ctx`): the global orders list, its own place and waits, the occupied tracks, and path
//! costs from the core's planner (see `pystrategy` for how it is lent). Uses `errors` and the core.

use crate::errors::{ParameterError, ShelfrelayError};
use pyo3::prelude::*;
use shelfrelay_core as core;
use std::sync::{Arc, Mutex};

use core::env::Env;
use core::graph::planner::Planner;
use core::graph::{Node, Port};
use core::layout::{Cell, Pos};
use core::state::{CargoId, Place, RobotId, State};
use core::strategy::{Ctx, Strategy};

/// A whole number a `View` method takes (a cargo id, a coordinate): Python's `int`, but not a
/// `bool` (Python counts `True` as 1, but an id given as a bool is a mistake: issue 19's WR-4
/// rule for what a strategy returns, applied to what it asks).
#[derive(Clone, Copy)]
pub(crate) struct Whole(pub(crate) i64);

impl<'a, 'py> FromPyObject<'a, 'py> for Whole {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if obj.is_instance_of::<pyo3::types::PyBool>() {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "got {} (a bool) where a whole number (a cargo id or a coordinate) belongs",
                obj.repr()
                    .map(|r| r.to_string())
                    .unwrap_or_else(|_| "a bool".into())
            )));
        }
        Ok(Whole(obj.extract::<i64>()?))
    }
}

/// A cell `(x, y)` a `View` method takes, each coordinate a [`Whole`].
type CellArg = (Whole, Whole);

fn xy(c: CellArg) -> (i64, i64) {
    (c.0 .0, c.1 .0)
}

/// The data of one decision, owned by the view while Python runs.
pub(crate) struct ViewData {
    pub(crate) env: Arc<Env>,
    pub(crate) state: State,
    /// The world's planner, lent for the call ([`View::nearest_free_cargo`] searches with it, as
    /// the built-in `individual` does, so the world reuses that search's path).
    pub(crate) planner: Planner,
    /// The strategy's own planner, for costs that must not disturb the world's planner.
    pub(crate) own: Planner,
    pub(crate) robot: RobotId,
    pub(crate) at: Node,
    pub(crate) avoid: Option<Pos>,
    pub(crate) waits: u64,
}

/// What a robot may observe when it decides (valid during the call it was passed to).
#[pyclass(module = "shelfrelay._core", frozen)]
pub struct View(pub(crate) Mutex<Option<ViewData>>);

fn gone() -> PyErr {
    ShelfrelayError::new_err(
        "this view belongs to a decision that has ended; use the view passed to the current call",
    )
}

/// A cell as Python sees it: `(x, y)`.
pub(crate) fn cell(p: Pos) -> (u32, u32) {
    (p.x, p.y)
}

impl View {
    fn with<T>(&self, f: impl FnOnce(&mut ViewData) -> PyResult<T>) -> PyResult<T> {
        let mut g = self.0.lock().unwrap_or_else(|e| e.into_inner());
        match g.as_mut() {
            Some(d) => f(d),
            None => Err(gone()),
        }
    }
}

impl ViewData {
    fn pos(&self, xy: (i64, i64)) -> PyResult<Pos> {
        self.pos_or(xy).map_err(ParameterError::new_err)
    }

    pub(crate) fn pos_or(&self, xy: (i64, i64)) -> Result<Pos, String> {
        let l = &self.env.layout;
        if xy.0 < 0 || xy.1 < 0 || xy.0 >= l.width() as i64 || xy.1 >= l.height() as i64 {
            return Err(format!(
                "cell ({}, {}) is off the map; allowed: 0 <= x < {}, 0 <= y < {}",
                xy.0,
                xy.1,
                l.width(),
                l.height()
            ));
        }
        Ok(Pos::new(xy.0 as u32, xy.1 as u32))
    }

    fn cargo_id(&self, c: i64) -> PyResult<CargoId> {
        self.cargo_id_or(c).map_err(ParameterError::new_err)
    }

    pub(crate) fn cargo_id_or(&self, c: i64) -> Result<CargoId, String> {
        let n = self.state.cargo_count();
        if c < 0 || c as usize >= n {
            return Err(format!(
                "there is no cargo {c}; allowed: 0 to {}",
                n as i64 - 1
            ));
        }
        if !self.state.has_cargo(CargoId(c as u32)) {
            return Err(format!(
                "cargo {c} was delivered and is no longer kept: a run with arriving orders keeps the orders from {} on (the oldest not delivered)",
                self.state.first_kept()
            ));
        }
        Ok(CargoId(c as u32))
    }

    /// Cost of a shortest path from the robot to one of `goals`, around what it avoids.
    fn cost(&mut self, goals: &[Node]) -> Option<u32> {
        let blocked = core::strategy::avoids(&self.env, &self.state, self.robot, self.avoid);
        self.own
            .astar(&self.env.graph, self.at, goals, blocked)
            .map(|p| p.cost)
    }
}

#[pymethods]
impl View {
    /// The deciding robot's id.
    #[getter]
    fn robot(&self) -> PyResult<u32> {
        self.with(|d| Ok(d.robot.0))
    }

    /// The current step.
    #[getter]
    fn step(&self) -> PyResult<u64> {
        self.with(|d| Ok(d.state.t))
    }

    /// The robot's cell `(x, y)`.
    #[getter]
    fn position(&self) -> PyResult<(u32, u32)> {
        self.with(|d| Ok(cell(d.env.graph.cell_of(d.at))))
    }

    /// The side of the turntable the robot is on (`"N"`, `"E"`, `"S"`, `"W"`), or `None` on a
    /// plain track.
    #[getter]
    fn port(&self) -> PyResult<Option<String>> {
        self.with(|d| {
            let p = d.env.graph.cell_of(d.at);
            Ok((d.env.layout.cell(p) == Cell::Turntable)
                .then(|| format!("{:?}", d.env.graph.port_of(d.at))))
        })
    }

    /// How many times so far the robot found its next track occupied and waited.
    #[getter]
    fn waits(&self) -> PyResult<u64> {
        self.with(|d| Ok(d.waits))
    }

    /// The cell the robot just found blocked and avoids in this plan (a replan after a wait),
    /// or `None`.
    #[getter]
    fn avoid(&self) -> PyResult<Option<(u32, u32)>> {
        self.with(|d| Ok(d.avoid.map(cell)))
    }

    /// The map's size `(width, height)`.
    #[getter]
    fn size(&self) -> PyResult<(u32, u32)> {
        self.with(|d| Ok((d.env.layout.width(), d.env.layout.height())))
    }

    /// The destinations' cells, by index (a cargo's `to`).
    #[getter]
    fn destinations(&self) -> PyResult<Vec<(u32, u32)>> {
        self.with(|d| {
            Ok(d.env
                .layout
                .destinations()
                .iter()
                .map(|&p| cell(p))
                .collect())
        })
    }

    /// The free cargo (on a shelf, taken by no robot), by id, smallest first.
    fn free_cargo(&self) -> PyResult<Vec<u32>> {
        self.with(|d| {
            let mut v: Vec<u32> = d.state.free_cargo().iter().map(|c| c.0).collect();
            v.sort_unstable();
            Ok(v)
        })
    }

    /// How many cargo there are in all, and how many are delivered.
    fn cargo_count(&self) -> PyResult<(usize, usize)> {
        self.with(|d| Ok((d.state.cargo_count(), d.state.delivered())))
    }

    /// One order of the global orders list: `{"id", "to", "place", "cell", "robot",
    /// "taken_by"}` (`place` is `"shelf"`, `"robot"` or `"delivered"`; `cell` its shelf or
    /// destination, `None` on a robot).
    fn cargo<'py>(&self, py: Python<'py>, c: Whole) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        self.with(|d| {
            let id = d.cargo_id(c.0)?;
            let k = d.state.cargo(id);
            let out = pyo3::types::PyDict::new(py);
            out.set_item("id", k.id.0)?;
            out.set_item("to", k.to)?;
            out.set_item("taken_by", k.taken_by.map(|r| r.0))?;
            let (place, at, robot) = match k.place {
                Place::Shelf(p) => ("shelf", Some(cell(p)), None),
                Place::Robot(r) => ("robot", None, Some(r.0)),
                Place::Delivered(t) => (
                    "delivered",
                    Some(cell(d.env.layout.destinations()[t as usize])),
                    None,
                ),
            };
            out.set_item("place", place)?;
            out.set_item("cell", at)?;
            out.set_item("robot", robot)?;
            Ok(out)
        })
    }

    /// The cell of cargo `c`'s destination (what `choose_drop` returns to deliver it).
    fn destination_of(&self, c: Whole) -> PyResult<(u32, u32)> {
        self.with(|d| {
            let id = d.cargo_id(c.0)?;
            Ok(cell(
                d.env.layout.destinations()[d.state.cargo(id).to as usize],
            ))
        })
    }

    /// The cargo on the shelf at `cell`, if any.
    fn on_shelf(&self, cell: CellArg) -> PyResult<Option<u32>> {
        self.with(|d| {
            let p = d.pos(xy(cell))?;
            Ok(d.state.on_shelf(&d.env, p).map(|c| c.0))
        })
    }

    /// The alleys, left to right: `{"x", "left", "right", "holder", "on_left", "on_right",
    /// "free_left"}` (`left`/`right` the shelf cells at `x - 1`/`x + 1`; the counts are cargo on
    /// them, and free cargo on the left). An alley is named by its index in this list.
    fn alleys<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
        self.with(|d| {
            d.env
                .alleys
                .iter()
                .enumerate()
                .map(|(a, al)| {
                    let out = pyo3::types::PyDict::new(py);
                    let (l, r, f) = d.state.alley_counts(a);
                    out.set_item("x", al.x)?;
                    out.set_item("left", al.left.iter().map(|&p| cell(p)).collect::<Vec<_>>())?;
                    out.set_item(
                        "right",
                        al.right.iter().map(|&p| cell(p)).collect::<Vec<_>>(),
                    )?;
                    out.set_item("holder", d.state.alley_holder(a).map(|r| r.0))?;
                    out.set_item("on_left", l)?;
                    out.set_item("on_right", r)?;
                    out.set_item("free_left", f)?;
                    Ok(out)
                })
                .collect()
        })
    }

    /// The robot on the track cell `cell`, or `None` (`EMPTY(T)`).
    fn occupant(&self, cell: CellArg) -> PyResult<Option<u32>> {
        self.with(|d| {
            let p = d.pos(xy(cell))?;
            Ok(d.env
                .layout
                .cell(p)
                .is_track()
                .then(|| d.state.occupant(&d.env, p).map(|r| r.0))
                .flatten())
        })
    }

    /// The track cells other robots are on now.
    fn occupied(&self) -> PyResult<Vec<(u32, u32)>> {
        self.with(|d| {
            let l = &d.env.layout;
            Ok((0..l.len())
                .map(|i| l.pos(i))
                .filter(|&p| {
                    l.cell(p).is_track()
                        && d.state.occupant(&d.env, p).is_some_and(|r| r != d.robot)
                })
                .map(cell)
                .collect())
        })
    }

    /// The cost (in steps) of the core planner's shortest path from the robot to the track cell
    /// `cell`, around the cells it avoids; `None` if it cannot get there.
    fn cost_to(&self, cell: CellArg) -> PyResult<Option<u32>> {
        self.with(|d| {
            let p = d.pos(xy(cell))?;
            if !d.env.layout.cell(p).is_track() {
                return Err(ParameterError::new_err(format!(
                    "cell ({}, {}) is not a track; cost_to takes a track cell (pick_cost and drop_cost take cargo and shelves)",
                    p.x, p.y
                )));
            }
            let goals = Port::ALL.map(|s| d.env.graph.node(&d.env.layout, p, s));
            Ok(d.cost(&goals))
        })
    }

    /// The cost of a shortest path to where the robot picks cargo `c` (the track right of its
    /// shelf); `None` if it cannot get there or the cargo is not on a shelf.
    fn pick_cost(&self, c: Whole) -> PyResult<Option<u32>> {
        self.with(|d| {
            let id = d.cargo_id(c.0)?;
            let Place::Shelf(p) = d.state.cargo(id).place else {
                return Ok(None);
            };
            let goals = d.env.pick_nodes(p);
            Ok(d.cost(&goals))
        })
    }

    /// The cost of a shortest path to where the robot drops onto the shelf or into the
    /// destination at `cell` (the track left of it); `None` if it cannot get there.
    fn drop_cost(&self, cell: CellArg) -> PyResult<Option<u32>> {
        self.with(|d| {
            let p = d.pos(xy(cell))?;
            let goals = d.env.handling_nodes(p, -1);
            Ok(d.cost(&goals))
        })
    }

    /// The free cargo nearest to the robot along the graph, as the built-in `individual`
    /// strategy finds it (Algorithm 1's "Cm closest to Rn", same search and tie-breaking), or
    /// `None`.
    fn nearest_free_cargo(&self) -> PyResult<Option<u32>> {
        self.with(|d| {
            let mut ctx = Ctx {
                env: &d.env,
                state: &d.state,
                planner: &mut d.planner,
                robot: d.robot,
                at: d.at,
                avoid: d.avoid,
                waits: d.waits,
            };
            Ok(core::strategy::individual::Individual
                .choose_pick(&mut ctx)
                .map(|c| c.cargo.0))
        })
    }

    fn __repr__(&self) -> String {
        self.with(|d| {
            let p = d.env.graph.cell_of(d.at);
            Ok(format!(
                "View(robot={}, step={}, position=({}, {}))",
                d.robot.0, d.state.t, p.x, p.y
            ))
        })
        .unwrap_or_else(|_| "View(<ended>)".into())
    }
}
