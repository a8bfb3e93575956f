//! Run parameters: the paper's weights and waits, the readings of the paper that are parameters,
//! and the step budget. Every parameter has a flat name, so `--param gt=22` can set it.

use crate::error::{Error, Result};
use crate::graph::Weights;
use serde::{Deserialize, Serialize};

/// The whole number `value` of parameter `name`, from `lo` to `hi`; else a parameter error
/// saying what was wrong and what is allowed.
pub(crate) fn whole(name: &str, value: &str, lo: u64, hi: u64) -> Result<u64> {
    let v: i128 = value.parse().map_err(|_| {
        Error::param(
            name,
            format!("{value:?} is not a whole number; allowed: {lo} to {hi}"),
        )
    })?;
    if v < lo as i128 || v > hi as i128 {
        return Err(Error::param(
            name,
            format!("{v} is out of range; allowed: {lo} to {hi}"),
        ));
    }
    Ok(v as u64)
}

/// What a robot does when the track it waited for is still occupied after the wait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AfterWait {
    /// The text: "If the move is not possible after this time, the robot stops executing the
    /// current plan and tries to find another path" (retry the move first).
    Retry,
    /// The pseudocode: "wait (random(1-5) cycles); Go to: 1" (always plan again after a wait).
    Replan,
}

/// What `TR` counts: "the average number of moves (cycles) performed in the warehouse by each
/// robot" (see docs/model.md for the evidence behind the default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrCount {
    /// Steps spent executing operations, each operation weighted by its cycles.
    Busy,
    /// Every primary operation once (MOVE, straight, turn, pick, drop).
    Ops,
    /// `MOVE(RA, TB, TC)` only: moves from one track cell to the next.
    Move,
    /// `MOVE`s plus the handling edge traversed twice per pick or drop (out to the shelf node and
    /// back, each edge `(gp + gm)/2`).
    MoveHandling,
}

/// What a plan adds for an occupied track (the paper's `EMPTY(T)` read as a price, not a wall).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OccupiedCost {
    /// Nothing: a fresh plan ignores the other robots; a replan keeps out of the tracks
    /// `replan_avoid` names.
    #[default]
    None,
    /// A fresh plan adds, for every track another robot is on now, the mean of the wait the
    /// robot would take there ("a counter set to random number of cycles that immobilizes
    /// robot": 3 cycles without cargo, 7.5 with); replans as with `None`.
    Plans,
    /// As `Plans`, and a replan too prices the occupied tracks instead of keeping out of them
    /// (it still keeps out of the cell it found blocked).
    All,
}

/// Where robots park: "Robots are parked at the bottom-left side".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parking {
    /// On the parking places of the track itself (they occupy their cells).
    Corridor,
    /// In a depot beside the track, entered and left through the first parking place: a parked
    /// robot occupies no track.
    Depot,
}

/// All parameters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Params {
    /// The edge weights (`gt`, `gs`, `gf`, `gp`, `gm`).
    #[serde(flatten)]
    pub weights: Weights,
    /// Wait range (inclusive) of a robot without cargo that finds its next track occupied: 1-5.
    pub wait_empty_min: u32,
    pub wait_empty_max: u32,
    /// Wait range of a robot with cargo: 5-10.
    pub wait_loaded_min: u32,
    pub wait_loaded_max: u32,
    /// Number of cells (inclusive range) a `WITHDRAWAL_MOVE` drives away: not given by the paper.
    pub withdraw_min: u32,
    pub withdraw_max: u32,
    /// Replans in one task after which a robot blocked again performs a `WITHDRAWAL_MOVE`
    /// (default 1: the path chosen to resolve a conflict ran into another one).
    pub withdraw_after: u32,
    /// See [`AfterWait`].
    pub after_wait: AfterWait,
    /// Cooperative pick order: `false` takes the "first" cargo of the left table (top-most),
    /// `true` the nearest one to the robot.
    pub coop_pick_nearest: bool,
    /// Steps without progress (no pick, no drop, no robot parked) after which the run ends as
    /// jammed; 0 turns the check off. Not from the paper: a guard so every run ends.
    pub jam_steps: u64,
    /// Cooperative alley holding: `true` ("alley") keeps the alley while cargo is left to pick
    /// there and waits in it while cargo may still come; `false` ("task") chooses the alley again
    /// after every drop, as a literal loop over Algorithm 2.
    pub coop_hold_alley: bool,
    /// Replanning after a blocked wait avoids every occupied track (`true`, "occupied") or only
    /// the cell found blocked (`false`, "blocked").
    pub replan_avoid_occupied: bool,
    /// Beyond the paper: a robot that finds no path keeping out of every occupied track and
    /// cannot drive away either (boxed in) plans the path around the blocked cell alone and
    /// waits on it (`true`, "path"), or waits boxed in and plans again (`false`, "wait").
    pub boxed_replan_path: bool,
    /// Beyond the paper: zone control of one-lane stretches (`true`, "on"): a robot enters a run
    /// of plain track cells only when no robot in it came in by the other end, and a pocket (a
    /// part of the network cut off by one junction or two side by side) only while the working
    /// robots in it are fewer than its places to work at. Release control
    /// (`world/admission.rs`) and handing the order over (`world/handover.rs`) act only with it.
    pub zone_control: bool,
    /// What `TR`, `TRtotal` and `%EU` count (see [`TrCount`]).
    pub tr_count: TrCount,
    /// `true` ("any"): on a turntable a robot handles cargo beside it from any side, as the path
    /// to "(xDm - 1, yDm)" is a track coordinate; `false` ("facing"): it must first turn to face
    /// along y.
    pub turntable_handling_any: bool,
    /// See [`Parking`].
    pub parking: Parking,
    /// `withdrawal = deadlock` (`true`): the text's `WITHDRAWAL_MOVE` ("In case of deadlock,
    /// perform an evasive maneuver"; "each robots drives away from its destination"): a robot
    /// whose wait ends in a deadlock (the robots ahead wait, in a chain, for it) withdraws, and so
    /// does every other robot of that cycle, each away from its own destination. `false`
    /// ("conflict", default): a robot blocked again after `withdraw_after` replans withdraws,
    /// away from the cell it found blocked.
    #[serde(default)]
    pub withdraw_on_deadlock: bool,
    /// `withdraw_away = destination` (`true`): a withdrawal's first step drives onto the free cell
    /// farthest from the robot's own destination ("each robots drives away from its destination"),
    /// whatever the trigger; `false` ("blocked", default): away from the cell it found blocked
    /// (`withdrawal = deadlock` drives away from the destination either way).
    #[serde(default)]
    pub withdraw_from_destination: bool,
    /// `return_to = own` (`true`): with no work left each robot returns to its own parking place
    /// ("robots return to their parking positions"); `false` ("first", default): to the first
    /// free one.
    #[serde(default)]
    pub return_own: bool,
    /// `eu_count = steps` (`true`): `%EU` is the share of the busy steps (each operation weighted
    /// by its cycles) done without cargo ("the percentage of step performed without cargo on
    /// board"); `false` ("tr", default): the share of what `TR` counts.
    #[serde(default)]
    pub eu_steps: bool,
    /// See [`OccupiedCost`].
    #[serde(default)]
    pub occupied_cost: OccupiedCost,
    /// The step budget: a run that has not delivered every cargo and parked every robot by then
    /// ends as "did not finish".
    pub max_steps: u64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            weights: Weights::default(),
            wait_empty_min: 1,
            wait_empty_max: 5,
            wait_loaded_min: 5,
            wait_loaded_max: 10,
            withdraw_min: 1,
            withdraw_max: 10,
            withdraw_after: 1,
            after_wait: AfterWait::Retry,
            coop_pick_nearest: false,
            jam_steps: 50_000,
            coop_hold_alley: true,
            tr_count: TrCount::MoveHandling,
            turntable_handling_any: true,
            parking: Parking::Corridor,
            withdraw_on_deadlock: false,
            withdraw_from_destination: false,
            return_own: false,
            eu_steps: false,
            occupied_cost: OccupiedCost::None,
            replan_avoid_occupied: true,
            boxed_replan_path: true,
            zone_control: true,
            max_steps: 1_000_000,
        }
    }
}

/// The parameter names, with what each is for (for `--help` and error messages).
pub const PARAMS: &[(&str, &str)] = &[
    ("gt", "90-degree turn on a turntable, steps (paper: 22)"),
    ("gs", "straight across a turntable, steps (paper: 1)"),
    ("gf", "forward to the next track, steps (paper: 1)"),
    ("gp", "positioning for a pick or drop, steps (paper: 5)"),
    ("gm", "manipulator operation of a pick or drop, steps (paper: 4)"),
    ("wait_empty_min", "shortest wait of a robot without cargo (paper: 1)"),
    ("wait_empty_max", "longest wait of a robot without cargo (paper: 5)"),
    ("wait_loaded_min", "shortest wait of a robot with cargo (paper: 5)"),
    ("wait_loaded_max", "longest wait of a robot with cargo (paper: 10)"),
    ("withdraw_min", "fewest cells a withdrawal maneuver drives away (default 1)"),
    ("withdraw_max", "most cells a withdrawal maneuver drives away (default 10)"),
    ("withdraw_after", "replans in one task before a robot blocked again withdraws (default 1)"),
    ("after_wait", "retry | replan: after a wait, retry the move first (text) or always replan (pseudocode)"),
    ("coop_pick", "first | nearest: which cargo of its left table a cooperative robot takes"),
    ("replan_avoid", "occupied | blocked: a replan after a blocked wait keeps out of every occupied track, or only the blocked one"),
    ("boxed_replan", "path | wait: with replan_avoid=occupied, a robot boxed in with no path around every occupied track plans around the blocked cell alone and waits on that path, or waits where it is (beyond the paper)"),
    ("zone_control", "on | off: a robot enters a one-lane stretch of plain track only when no robot in it came in by the other end, and a dead-end pocket only while the working robots in it are fewer than its places to work at; with it, release control and handing an order over to the idle robot in the way (beyond the paper)"),
    ("coop_hold", "alley | task: a cooperative robot keeps its alley while there is work for it, or chooses again after every drop"),
    ("tr_count", "busy | ops | move | move_handling: what TR, TRtotal and %EU count (busy steps, operations, MOVEs, MOVEs + 2 per pick or drop)"),
    ("turntable_handling", "facing | any: on a turntable a robot handles cargo only facing along y (turn first), or from any side"),
    ("parking", "corridor | depot: robots park on the track's parking places, or in a depot beside the first one"),
    ("withdrawal", "conflict | deadlock: a robot blocked again after withdraw_after replans withdraws, or every robot of a deadlock withdraws (the text's trigger); where to: withdraw_away"),
    ("withdraw_away", "blocked | destination: a withdrawal drives away from the cell found blocked, or its first step away from the robot's own destination (the text; always so with withdrawal=deadlock)"),
    ("return_to", "first | own: with no work a robot returns to the first free parking place, or to its own (the text)"),
    ("occupied_cost", "none | plans | all: a fresh plan (plans), or every plan (all: replans price instead of avoiding), adds for each track another robot is on the mean of the wait a robot there takes (1-5 or 5-10 cycles)"),
    ("eu_count", "tr | steps: %EU is the share of what TR counts done without cargo, or of the busy steps"),
    ("jam_steps", "steps without progress after which a run ends as jammed, 0 = never (default 50000)"),
    ("max_steps", "step budget of a run (default 1000000)"),
];

/// The words `tr_count` takes.
const TR_COUNTS: &[(&str, TrCount)] = &[
    ("busy", TrCount::Busy),
    ("ops", TrCount::Ops),
    ("move", TrCount::Move),
    ("move_handling", TrCount::MoveHandling),
];

/// The value of a word parameter: `value` must be one of the `choices`' words.
fn word<T: Copy>(name: &str, value: &str, choices: &[(&str, T)]) -> Result<T> {
    choices
        .iter()
        .find(|(w, _)| *w == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let allowed: Vec<&str> = choices.iter().map(|(w, _)| *w).collect();
            Error::param(
                name,
                format!("{value:?} is not allowed; allowed: {}", allowed.join(", ")),
            )
        })
}

/// The order parameters, with what each is for (set on [`crate::orders::OrderSpec`]; kept here
/// beside [`PARAMS`] so that this list and the order settings read one list without a cycle).
pub const ORDER_PARAMS: &[(&str, &str)] = &[
    ("orders", "batch | poisson | FILE.csv: every shelf stocked at step 0 (the paper), a Poisson stream, or an order file (step,shelf,destination)"),
    ("order_rate", "poisson: cargo arriving per 1000 steps (default 10)"),
    ("initial_fill", "poisson: fraction 0-1 of the (inbound) shelves stocked at step 0 (default 0)"),
    ("inbound", "any | x:y;x:y;...: the shelves arriving cargo land on (default any empty shelf)"),
    ("horizon", "steps a run with arriving orders lasts (default 100000)"),
    ("warmup", "steps at the start of a lifelong run its metrics leave out (default horizon/10)"),
];

/// Most steps a horizon (and an order file's step) may have.
pub const MAX_HORIZON: u64 = 1_000_000_000;

/// The text of a two-word parameter.
fn pick(on: bool, yes: &str, no: &str) -> String {
    if on { yes } else { no }.to_string()
}

/// The valid parameter names (the order parameters of [`crate::orders`] last).
pub fn param_names() -> Vec<String> {
    PARAMS
        .iter()
        .chain(ORDER_PARAMS)
        .map(|(n, _)| n.to_string())
        .collect()
}

impl Params {
    /// Sets one parameter from its text form (as given on a command line or in a sweep file).
    ///
    /// Errors: [`Error::UnknownName`] listing the names, [`Error::Parameter`] for a bad value.
    pub fn set(&mut self, name: &str, value: &str) -> Result<()> {
        let value = value.trim();
        let int = |lo: u64, hi: u64| whole(name, value, lo, hi);
        const W: u64 = 1_000_000;
        match name {
            "gt" => self.weights.gt = int(1, W)? as u32,
            "gs" => self.weights.gs = int(1, W)? as u32,
            "gf" => self.weights.gf = int(1, W)? as u32,
            "gp" => self.weights.gp = int(1, W)? as u32,
            "gm" => self.weights.gm = int(1, W)? as u32,
            "wait_empty_min" => self.wait_empty_min = int(1, W)? as u32,
            "wait_empty_max" => self.wait_empty_max = int(1, W)? as u32,
            "wait_loaded_min" => self.wait_loaded_min = int(1, W)? as u32,
            "wait_loaded_max" => self.wait_loaded_max = int(1, W)? as u32,
            "withdraw_min" => self.withdraw_min = int(1, 10_000)? as u32,
            "withdraw_max" => self.withdraw_max = int(1, 10_000)? as u32,
            "withdraw_after" => self.withdraw_after = int(0, 10_000)? as u32,
            "max_steps" => self.max_steps = int(1, 1_000_000_000)?,
            "jam_steps" => self.jam_steps = int(0, 1_000_000_000)?,
            "replan_avoid" => {
                self.replan_avoid_occupied =
                    word(name, value, &[("occupied", true), ("blocked", false)])?
            }
            "boxed_replan" => {
                self.boxed_replan_path = word(name, value, &[("path", true), ("wait", false)])?
            }
            "zone_control" => {
                self.zone_control = word(name, value, &[("on", true), ("off", false)])?
            }
            "coop_hold" => {
                self.coop_hold_alley = word(name, value, &[("alley", true), ("task", false)])?
            }
            "after_wait" => {
                self.after_wait = word(
                    name,
                    value,
                    &[("retry", AfterWait::Retry), ("replan", AfterWait::Replan)],
                )?
            }
            "occupied_cost" => {
                self.occupied_cost = word(
                    name,
                    value,
                    &[
                        ("none", OccupiedCost::None),
                        ("plans", OccupiedCost::Plans),
                        ("all", OccupiedCost::All),
                    ],
                )?
            }
            "coop_pick" => {
                self.coop_pick_nearest = word(name, value, &[("first", false), ("nearest", true)])?
            }
            "tr_count" => self.tr_count = word(name, value, TR_COUNTS)?,
            "turntable_handling" => {
                self.turntable_handling_any =
                    word(name, value, &[("facing", false), ("any", true)])?
            }
            "withdrawal" => {
                self.withdraw_on_deadlock =
                    word(name, value, &[("conflict", false), ("deadlock", true)])?
            }
            "withdraw_away" => {
                self.withdraw_from_destination =
                    word(name, value, &[("blocked", false), ("destination", true)])?
            }
            "return_to" => self.return_own = word(name, value, &[("first", false), ("own", true)])?,
            "eu_count" => self.eu_steps = word(name, value, &[("tr", false), ("steps", true)])?,
            "parking" => {
                self.parking = word(
                    name,
                    value,
                    &[("corridor", Parking::Corridor), ("depot", Parking::Depot)],
                )?
            }
            "adapt_window" | "adapt_up" | "adapt_down" => {
                return Err(Error::param(
                    name,
                    "retired: the adaptive strategy no longer counts its waits \
                     (it chooses by the robots it sees, docs/model.md); remove the setting",
                ))
            }
            _ => {
                return Err(Error::UnknownName {
                    kind: "parameter",
                    name: name.to_string(),
                    valid: param_names(),
                })
            }
        }
        Ok(())
    }

    /// The text value of one parameter (the inverse of [`Params::set`]).
    pub fn get(&self, name: &str) -> Option<String> {
        Some(match name {
            "gt" => self.weights.gt.to_string(),
            "gs" => self.weights.gs.to_string(),
            "gf" => self.weights.gf.to_string(),
            "gp" => self.weights.gp.to_string(),
            "gm" => self.weights.gm.to_string(),
            "wait_empty_min" => self.wait_empty_min.to_string(),
            "wait_empty_max" => self.wait_empty_max.to_string(),
            "wait_loaded_min" => self.wait_loaded_min.to_string(),
            "wait_loaded_max" => self.wait_loaded_max.to_string(),
            "withdraw_min" => self.withdraw_min.to_string(),
            "withdraw_max" => self.withdraw_max.to_string(),
            "withdraw_after" => self.withdraw_after.to_string(),
            "max_steps" => self.max_steps.to_string(),
            "jam_steps" => self.jam_steps.to_string(),
            "replan_avoid" => pick(self.replan_avoid_occupied, "occupied", "blocked"),
            "boxed_replan" => pick(self.boxed_replan_path, "path", "wait"),
            "zone_control" => pick(self.zone_control, "on", "off"),
            "coop_hold" => pick(self.coop_hold_alley, "alley", "task"),
            "after_wait" => pick(self.after_wait == AfterWait::Replan, "replan", "retry"),
            "coop_pick" => pick(self.coop_pick_nearest, "nearest", "first"),
            "tr_count" => TR_COUNTS
                .iter()
                .find(|(_, v)| *v == self.tr_count)
                .map(|(n, _)| n.to_string())?,
            "turntable_handling" => pick(self.turntable_handling_any, "any", "facing"),
            "parking" => pick(self.parking == Parking::Depot, "depot", "corridor"),
            "withdrawal" => pick(self.withdraw_on_deadlock, "deadlock", "conflict"),
            "withdraw_away" => pick(self.withdraw_from_destination, "destination", "blocked"),
            "return_to" => pick(self.return_own, "own", "first"),
            "eu_count" => pick(self.eu_steps, "steps", "tr"),
            "occupied_cost" => match self.occupied_cost {
                OccupiedCost::None => "none",
                OccupiedCost::Plans => "plans",
                OccupiedCost::All => "all",
            }
            .to_string(),
            _ => return None,
        })
    }

    /// Every parameter by its flat name (numbers as JSON numbers, words as strings).
    pub fn to_map(&self) -> serde_json::Map<String, serde_json::Value> {
        PARAMS
            .iter()
            .map(|(n, _)| {
                let v = self.get(n).unwrap_or_default();
                let json = v
                    .parse::<u64>()
                    .map(serde_json::Value::from)
                    .unwrap_or(serde_json::Value::String(v));
                (n.to_string(), json)
            })
            .collect()
    }

    /// The steps without progress after which a run ends as jammed: `jam_steps`, or the time of
    /// 20 of the run's longest operation if that is longer (so that a run whose turns or
    /// handlings last very long is not taken for a jammed one); 0 when the check is off.
    pub fn jam_window(&self) -> u64 {
        if self.jam_steps == 0 {
            return 0;
        }
        let w = self.weights;
        let longest = [w.gt, w.gs, w.gf, w.handling()]
            .into_iter()
            .max()
            .unwrap_or(1) as u64;
        self.jam_steps.max(20 * longest)
    }

    /// Checks the ranges that involve two parameters (a minimum above its maximum).
    pub fn check(&self) -> Result<()> {
        self.weights.check()?;
        for (lo, hi, a, b) in [
            (
                self.wait_empty_min,
                self.wait_empty_max,
                "wait_empty_min",
                "wait_empty_max",
            ),
            (
                self.wait_loaded_min,
                self.wait_loaded_max,
                "wait_loaded_min",
                "wait_loaded_max",
            ),
            (
                self.withdraw_min,
                self.withdraw_max,
                "withdraw_min",
                "withdraw_max",
            ),
        ] {
            if lo > hi {
                return Err(Error::param(a, format!("{lo} is above {b} = {hi}")));
            }
        }
        if self.max_steps == 0 {
            return Err(Error::param(
                "max_steps",
                "0 is out of range; allowed: 1 to 1000000000",
            ));
        }
        Ok(())
    }
}
