//! The order settings of a run ([`OrderSpec`]): the order model (`batch`, the paper's; `poisson`;
//! an order file), its rate, fill, inbound shelves, horizon and warm-up, set by the flat names of
//! [`ORDER_PARAMS`] (kept in `config`, beside the model's parameters, so that both read one list)
//! and checked against the layout. Uses `config`, `env`, `layout` and the order file's syntax
//! (`orders/file.rs`).

use super::file::{parse_cell, quoted, read_order_file, OrderFile};
use crate::config::{whole, Params, MAX_HORIZON, ORDER_PARAMS};
use crate::env::Env;
use crate::error::{Error, Result};
use crate::layout::{Cell, Pos};
use std::sync::Arc;

/// Where the cargo of a run come from.
#[derive(Debug, Clone, PartialEq)]
pub enum OrderModel {
    /// The paper's: every stocked shelf has a cargo at step 0; the run ends when all are delivered.
    Batch,
    /// A Poisson stream of `order_rate` cargo per 1000 steps.
    Poisson,
    /// The orders of a file, replayed at their steps.
    File(Arc<OrderFile>),
}

/// The order settings of a run, set by flat names (see [`ORDER_PARAMS`]).
#[derive(Debug, Clone, PartialEq)]
pub struct OrderSpec {
    pub model: OrderModel,
    /// `poisson`: cargo arriving per 1000 steps.
    pub rate: f64,
    /// `poisson`: the fraction of shelves (of the inbound ones, if given) stocked at step 0.
    pub initial_fill: f64,
    /// The shelves arriving cargo land on (empty: any shelf).
    pub inbound: Vec<Pos>,
    /// Steps a run with arriving orders lasts.
    pub horizon: u64,
    /// Steps at the start not measured by the lifelong metrics (`None`: a tenth of the horizon).
    pub warmup: Option<u64>,
}

impl Default for OrderSpec {
    fn default() -> Self {
        OrderSpec {
            model: OrderModel::Batch,
            rate: 10.0,
            initial_fill: 0.0,
            inbound: Vec::new(),
            horizon: 100_000,
            warmup: None,
        }
    }
}

/// Whether `name` is an order parameter (set on [`OrderSpec`], not [`Params`]).
pub fn is_order_param(name: &str) -> bool {
    ORDER_PARAMS.iter().any(|(n, _)| *n == name)
}

/// Sets a model or order parameter by its flat name: the one entry point the bindings use.
///
/// Errors: [`Error::UnknownName`] listing every name, [`Error::Parameter`] for a bad value,
/// an order file's errors.
pub fn set_param(
    params: &mut Params,
    orders: &mut OrderSpec,
    name: &str,
    value: &str,
) -> Result<()> {
    if is_order_param(name) {
        orders.set(name, value)
    } else {
        params.set(name, value)
    }
}

fn number(name: &str, value: &str, lo: f64, hi: f64) -> Result<f64> {
    let v: f64 = value.parse().map_err(|_| {
        Error::param(
            name,
            format!("{value:?} is not a number; allowed: {lo} to {hi}"),
        )
    })?;
    if !(lo..=hi).contains(&v) {
        return Err(Error::param(
            name,
            format!("{v} is out of range; allowed: {lo} to {hi}"),
        ));
    }
    Ok(v)
}

impl OrderSpec {
    /// Whether cargo arrive during the run (any model but `batch`).
    pub fn is_lifelong(&self) -> bool {
        self.model != OrderModel::Batch
    }

    /// The warm-up in steps (a tenth of the horizon unless set).
    pub fn warmup_steps(&self) -> u64 {
        self.warmup.unwrap_or(self.horizon / 10)
    }

    /// Sets one order parameter from its text form. `orders` names a file to read unless it is
    /// `batch` or `poisson`.
    ///
    /// Errors: [`Error::Parameter`] for a bad value, [`Error::Io`] for an unreadable order file,
    /// [`Error::OrderFile`] for a bad line in it.
    pub fn set(&mut self, name: &str, value: &str) -> Result<()> {
        let value = value.trim();
        match name {
            "orders" => {
                self.model = match value {
                    "batch" => OrderModel::Batch,
                    "poisson" => OrderModel::Poisson,
                    "" => {
                        return Err(Error::param(
                            name,
                            "empty; allowed: batch, poisson or the path of an order file (CSV)",
                        ))
                    }
                    path => OrderModel::File(Arc::new(read_order_file(path)?)),
                }
            }
            "order_rate" => self.rate = number(name, value, 0.0, 1_000_000.0)?,
            "initial_fill" => self.initial_fill = number(name, value, 0.0, 1.0)?,
            "horizon" => self.horizon = whole(name, value, 1, MAX_HORIZON)?,
            "warmup" => self.warmup = Some(whole(name, value, 0, MAX_HORIZON)?),
            "inbound" => {
                self.inbound = if value == "any" {
                    Vec::new()
                } else {
                    value
                        .split(';')
                        .filter(|s| !s.trim().is_empty())
                        .map(|s| {
                            parse_cell(s).ok_or_else(|| {
                                Error::param(
                                    name,
                                    format!("{} is not a cell; allowed: any, or cells x:y separated by ';'", quoted(s.trim())),
                                )
                            })
                        })
                        .collect::<Result<_>>()?
                }
            }
            _ => {
                return Err(Error::UnknownName {
                    kind: "parameter",
                    name: name.to_string(),
                    valid: ORDER_PARAMS.iter().map(|(n, _)| n.to_string()).collect(),
                })
            }
        }
        Ok(())
    }

    /// The text value of one order parameter (the inverse of [`OrderSpec::set`]).
    pub fn get(&self, name: &str) -> Option<String> {
        Some(match name {
            "orders" => match &self.model {
                OrderModel::Batch => "batch".into(),
                OrderModel::Poisson => "poisson".into(),
                OrderModel::File(f) => f.name.clone(),
            },
            "order_rate" => self.rate.to_string(),
            "initial_fill" => self.initial_fill.to_string(),
            "horizon" => self.horizon.to_string(),
            "warmup" => match self.warmup {
                Some(w) => w.to_string(),
                None => "horizon/10".into(),
            },
            "inbound" if self.inbound.is_empty() => "any".into(),
            "inbound" => self
                .inbound
                .iter()
                .map(|p| format!("{}:{}", p.x, p.y))
                .collect::<Vec<_>>()
                .join(";"),
            _ => return None,
        })
    }

    /// Checks the settings against each other and the layout: the warm-up within the horizon,
    /// inbound cells that are shelves, an order file's shelves and destinations.
    ///
    /// Errors: [`Error::Parameter`], or [`Error::OrderFile`] naming the file and line.
    pub fn check(&self, env: &Env) -> Result<()> {
        if !self.is_lifelong() {
            return Ok(());
        }
        let layout = &env.layout;
        if self.warmup_steps() >= self.horizon {
            return Err(Error::param(
                "warmup",
                format!(
                    "{} is not below horizon = {}; nothing would be measured",
                    self.warmup_steps(),
                    self.horizon
                ),
            ));
        }
        let is_shelf = |p: Pos| {
            p.x < layout.width()
                && p.y < layout.height()
                && matches!(layout.cell(p), Cell::Shelf { .. })
        };
        for &p in &self.inbound {
            if !is_shelf(p) {
                return Err(Error::param(
                    "inbound",
                    format!(
                        "cell {}:{} of layout {:?} is not a shelf",
                        p.x, p.y, layout.name
                    ),
                ));
            }
        }
        if layout.shelves().is_empty() {
            return Err(Error::param(
                "orders",
                format!(
                    "layout {:?} has no shelves for cargo to arrive on",
                    layout.name
                ),
            ));
        }
        if let OrderModel::File(f) = &self.model {
            let n_dest = layout.destinations().len() as u32;
            for o in &f.orders {
                let bad = |message: String| Error::OrderFile {
                    file: f.name.clone(),
                    line: o.line,
                    message,
                };
                if let Some(p) = o.shelf {
                    if !is_shelf(p) {
                        return Err(bad(format!(
                            "cell {}:{} is not a shelf of layout {:?}",
                            p.x, p.y, layout.name
                        )));
                    }
                }
                if o.to >= n_dest {
                    return Err(bad(format!(
                        "destination {} does not exist; layout {:?} has destinations 1 to {n_dest}",
                        o.to + 1,
                        layout.name
                    )));
                }
            }
        }
        Ok(())
    }
}
