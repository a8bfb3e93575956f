//! Strategies written in Python: a core [`Strategy`] that holds a Python object and calls its
//! `choose_pick(view)`, `choose_drop(view, cargo)` and (if it has one) `stay(view)` at the
//! robot's decision points only, taking the GIL inside the call. The `view` ([`View`], in `view`) is what the
//! robot may observe (the core's [`Ctx`]): the global orders list, its own place and waits, the
//! occupied tracks, and path costs from the core's planner. It owns a copy of the orders list and
//! borrows the world's planner for the call (moved in and back, no `unsafe`), so a Python copy of
//! a built-in strategy searches exactly as the built-in does.
//!
//! A Python exception or a bad answer (a cargo that is taken, not free or not on the map, a drop
//! onto a full shelf, ...) is recorded in the world's [`Failure`] slot; the strategy answers as a
//! robot with no work would (no pick; deliver to the cargo's destination), so the step ends with
//! every invariant intact, and the binding's step loop stops there and raises `StrategyError`.

use pyo3::prelude::*;
use shelfrelay_core as core;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use core::env::Env;
use core::graph::planner::Planner;
use core::layout::Cell;
use core::state::{CargoId, Place};
use core::strategy::{Ctx, DropTarget, PickChoice, Strategy};

use crate::view::{cell, View, ViewData};

/// The first failure of a Python strategy in one world: what went wrong, and the Python exception
/// (its traceback) when one was raised.
pub struct Failure {
    pub message: String,
    pub cause: Option<PyErr>,
    /// The strategy was stopped by Ctrl-C (its cause a `KeyboardInterrupt`), not wrong.
    pub interrupt: bool,
}

/// Shared by a world's Python strategies and its step loop.
#[derive(Default)]
pub struct Shared {
    failed: AtomicBool,
    failure: Mutex<Option<Failure>>,
}

impl Shared {
    /// Whether a strategy of this world has failed (checked after every step).
    pub fn failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    /// The failure's message and cause (the cause is handed out once).
    pub fn take(&self) -> Option<Failure> {
        let mut f = self.failure.lock().unwrap_or_else(|e| e.into_inner());
        f.as_mut().map(|f| Failure {
            message: f.message.clone(),
            cause: f.cause.take(),
            interrupt: f.interrupt,
        })
    }

    fn record(&self, message: String, cause: Option<PyErr>, interrupt: bool) {
        let mut f = self.failure.lock().unwrap_or_else(|e| e.into_inner());
        if f.is_none() {
            *f = Some(Failure {
                message,
                cause,
                interrupt,
            });
        }
        self.failed.store(true, Ordering::Relaxed);
    }
}

/// A robot's strategy written in Python (see the module's doc).
pub struct PyStrategy {
    obj: Py<PyAny>,
    label: String,
    has_stay: bool,
    env: Arc<Env>,
    /// The strategy's own planner (behind a mutex: `stay` has only `&self`).
    own: Mutex<Option<Planner>>,
    shared: Arc<Shared>,
}

impl PyStrategy {
    /// The strategy `obj` (already checked to have `choose_pick` and `choose_drop`) labelled
    /// `label`, in the world of `env`, reporting failures to `shared`.
    pub fn new(
        obj: Py<PyAny>,
        label: String,
        has_stay: bool,
        env: Arc<Env>,
        shared: Arc<Shared>,
    ) -> PyStrategy {
        let own = Mutex::new(Some(Planner::new(env.graph.node_slots())));
        PyStrategy {
            obj,
            label,
            has_stay,
            env,
            own,
            shared,
        }
    }

    /// Calls `method(view, *extra)` with a view of `ctx`; the answer goes to `convert` (with the
    /// view's data, given back afterwards). `None` when the call or the conversion failed (the
    /// failure recorded).
    ///
    /// `planner` is the world's planner to lend (`None` in `stay`, whose `Ctx` is shared: the
    /// view then searches with a planner of its own).
    fn call<T>(
        &self,
        ctx: &Ctx,
        planner: Option<&mut Planner>,
        method: &str,
        cargo: Option<CargoId>,
        convert: impl FnOnce(&ViewData, &Bound<'_, PyAny>) -> Result<T, String>,
    ) -> Option<T> {
        if self.shared.failed() {
            return None;
        }
        let slots = self.env.graph.node_slots();
        let own = self.own.lock().unwrap_or_else(|e| e.into_inner()).take();
        let data = ViewData {
            env: self.env.clone(),
            state: ctx.state.clone(),
            planner: match &planner {
                Some(_) => Planner::new(0),
                None => Planner::new(slots),
            },
            own: own.unwrap_or_else(|| Planner::new(slots)),
            robot: ctx.robot,
            at: ctx.at,
            avoid: ctx.avoid,
            waits: ctx.waits,
        };
        let mut data = data;
        let mut planner = planner;
        if let Some(p) = planner.as_deref_mut() {
            std::mem::swap(p, &mut data.planner);
        }
        let (t, robot) = (ctx.state.t, ctx.robot.0);
        let (out, data) = Python::attach(|py| {
            let view = match Py::new(py, View(Mutex::new(Some(data)))) {
                Ok(v) => v,
                Err(e) => {
                    return (
                        Err((format!("could not make its view: {e}"), Some(e), false)),
                        None,
                    )
                }
            };
            let answer = match cargo {
                Some(c) => self.obj.call_method1(py, method, (view.clone_ref(py), c.0)),
                None => self.obj.call_method1(py, method, (view.clone_ref(py),)),
            };
            let data = view
                .get()
                .0
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .take();
            let out = match (answer, &data) {
                (Err(e), _) => {
                    let what = e.to_string();
                    let stop = e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py);
                    Err((format!("raised {what}"), Some(e), stop))
                }
                (Ok(a), Some(d)) => convert(d, a.bind(py)).map_err(|m| (m, None, false)),
                (Ok(_), None) => Err(("its view was lost".to_string(), None, false)),
            };
            (out, data)
        });
        if let Some(d) = data {
            if let Some(p) = planner {
                *p = d.planner;
            }
            *self.own.lock().unwrap_or_else(|e| e.into_inner()) = Some(d.own);
        }
        match out {
            Ok(v) => Some(v),
            Err((msg, cause, interrupt)) => {
                self.shared.record(
                    format!(
                        "strategy {} of robot {robot} failed at step {t} in {method}: {msg}",
                        self.label
                    ),
                    cause,
                    interrupt,
                );
                None
            }
        }
    }
}

/// A whole number a strategy answered (`None`: not a whole number); `True`/`False` are refused
/// (Python counts them as 1 and 0, but an id given as a bool is a mistake).
fn whole(a: &Bound<'_, PyAny>) -> Result<Option<i64>, String> {
    if a.is_instance_of::<pyo3::types::PyBool>() {
        return Err(format!(
            "it returned {} (a bool) where a whole number (an id or an index) belongs",
            shown(a)
        ));
    }
    Ok(a.extract::<i64>().ok())
}

fn shown(a: &Bound<'_, PyAny>) -> String {
    a.repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "an object".into())
}

/// `c` as a cargo a robot may pick now, or why not.
fn free_cargo(d: &ViewData, c: i64) -> Result<CargoId, String> {
    let id = d.cargo_id_or(c)?;
    let k = d.state.cargo(id);
    match (k.place, k.taken_by) {
        (Place::Shelf(_), None) => Ok(id),
        (Place::Shelf(_), Some(r)) => {
            Err(format!("cargo {c} is not free: robot {} has taken it", r.0))
        }
        (Place::Robot(r), _) => Err(format!("cargo {c} is not free: robot {} carries it", r.0)),
        (Place::Delivered(_), _) => Err(format!("cargo {c} is not free: it is delivered")),
    }
}

/// `a` as an alley robot `d.robot` may hold, or why not.
fn alley(d: &ViewData, a: i64) -> Result<usize, String> {
    let n = d.env.alleys.len();
    if a < 0 || a as usize >= n {
        return Err(format!(
            "there is no alley {a}; allowed: 0 to {} (view.alleys())",
            n as i64 - 1
        ));
    }
    match d.state.alley_holder(a as usize) {
        Some(r) if r != d.robot => Err(format!("alley {a} is held by robot {}", r.0)),
        _ => Ok(a as usize),
    }
}

const PICK_ALLOWED: &str =
    "allowed: a free cargo id (view.free_cargo()), (cargo, alley) to hold an alley too, or None for no work";

impl Strategy for PyStrategy {
    fn name(&self) -> &'static str {
        "python"
    }

    /// A robot of a Python strategy has work while any cargo is free (as `individual`): the core
    /// asks this every step of an idle robot, so it does not call Python.
    fn has_work(&self, ctx: &Ctx) -> bool {
        ctx.state.free_on_shelves() > 0 && !self.shared.failed()
    }

    fn choose_pick(&mut self, ctx: &mut Ctx) -> Option<PickChoice> {
        let planner = std::mem::replace(ctx.planner, Planner::new(0));
        let mut planner = planner;
        let out = self.call(ctx, Some(&mut planner), "choose_pick", None, |d, a| {
            if a.is_none() {
                return Ok(None);
            }
            if let Some(c) = whole(a)? {
                return free_cargo(d, c).map(|cargo| Some(PickChoice { cargo, hold: None }));
            }
            if let Ok((c, h)) = a.extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>() {
                if let Some(c) = whole(&c)? {
                    let hold = if h.is_none() { None } else { whole(&h)? };
                    if hold.is_some() || h.is_none() {
                        let cargo = free_cargo(d, c)?;
                        let hold = hold.map(|h| alley(d, h)).transpose()?;
                        return Ok(Some(PickChoice { cargo, hold }));
                    }
                }
            }
            Err(format!("it returned {}; {PICK_ALLOWED}", shown(a)))
        });
        *ctx.planner = planner;
        out.flatten()
    }

    /// Asks the object's `stay(view)` if it has one: `None` (return to parking) or the index of
    /// the alley to keep holding. (The core's `stay` has a shared `Ctx`, so this view searches
    /// with a planner of its own.)
    fn stay(&self, ctx: &Ctx) -> Option<usize> {
        if !self.has_stay {
            return None;
        }
        self.call(ctx, None, "stay", None, |d, a| {
            if a.is_none() {
                return Ok(None);
            }
            match whole(a)? {
                Some(h) => alley(d, h).map(Some),
                None => Err(format!(
                    "it returned {}; allowed: an alley index to keep holding (view.alleys()) or None",
                    shown(a)
                )),
            }
        })
        .flatten()
    }

    fn choose_drop(&mut self, ctx: &mut Ctx, cargo: CargoId, _held: Option<usize>) -> DropTarget {
        let to = ctx.state.cargo(cargo).to;
        let mut planner = std::mem::replace(ctx.planner, Planner::new(0));
        let out = self.call(ctx, Some(&mut planner), "choose_drop", Some(cargo), |d, a| {
            let xy = a
                .extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>()
                .ok()
                .map(|(x, y)| Ok::<_, String>((whole(&x)?, whole(&y)?)))
                .transpose()?;
            let Some((Some(x), Some(y))) = xy else {
                return Err(format!(
                    "it returned {}; allowed: a cell (x, y): the cargo's destination {:?} (view.destination_of(cargo)) or an empty shelf",
                    shown(a),
                    cell(d.env.layout.destinations()[to as usize])
                ));
            };
            let p = d.pos_or((x, y))?;
            match d.env.layout.cell(p) {
                Cell::Destination(k) if k == to => Ok(DropTarget::Destination(k)),
                Cell::Destination(k) => Err(format!(
                    "({x}, {y}) is destination {k}, but cargo {} goes to destination {to} at {:?}",
                    cargo.0,
                    cell(d.env.layout.destinations()[to as usize])
                )),
                Cell::Shelf { .. } => {
                    if let Some(c) = d.state.on_shelf(&d.env, p) {
                        Err(format!("the shelf at ({x}, {y}) is full (cargo {} is on it); allowed: an empty shelf or the cargo's destination", c.0))
                    } else if d.env.handling_nodes(p, -1).is_empty() {
                        Err(format!("the shelf at ({x}, {y}) has no track on its left to drop from"))
                    } else {
                        Ok(DropTarget::Shelf(p))
                    }
                }
                other => Err(format!(
                    "({x}, {y}) is a {other:?} cell; allowed: the cargo's destination or an empty shelf"
                )),
            }
        });
        *ctx.planner = planner;
        out.unwrap_or(DropTarget::Destination(to))
    }
}
