/* shelfrelay viewer, part 2 of 4 (replay.js): the state at any step of a checked trace.
 *
 * Replay turns the events into effects sorted by step and keeps snapshots for fast scrubbing;
 * metrics() gives the paper's T_total, TR and %EU as they stand at a step, outcomeAt() what is
 * known of the run's end there, pose() where a robot is between two steps (for smooth motion),
 * upcomingCells() and taskHistory() a robot's next moves and past tasks. No drawing, no page.
 */
(function (sr) {
  "use strict";

  const { isInt, portCode } = sr.trace;

  // Upper bound of the ints kept in replay snapshots (memory for fast scrubbing).
  const SNAPSHOT_BUDGET = 6000000;
  /** The `tr_count` readings and what one operation of kind `e` adds to TR under each. */
  const TR_COUNTS = ["busy", "ops", "move", "move_handling"];
  function opCount(mode, e) {
    if (mode === "ops") return 1;
    if (mode === "move") return e === "move" ? 1 : 0;
    if (mode === "move_handling") return e === "move" ? 1 : (e === "pick" || e === "drop") ? 2 : 0;
    return 0;
  }

  // Effect kinds: what happens to the state at one step.
  const FX_MOVE = 0, FX_ROTATE = 1, FX_OP = 2, FX_WAIT = 3, FX_TASK = 4, FX_PICKED = 5, FX_DROPPED = 6, FX_ARRIVE = 7;
  // Where a cargo is.
  // C_PENDING: a cargo of a run with arriving orders before its `arrive` event.
  const C_SHELF = 0, C_ROBOT = 1, C_DELIVERED = 2, C_PENDING = 3;
  // The kind of a robot's current operation (what pose() interpolates).
  const OP_NONE = 0, OP_MOVE = 1, OP_TURN = 2, OP_STRAIGHT = 3, OP_HANDLE = 4;
  // The heading marker's angle for each side of a turntable (N, E, S, W; y grows downwards).
  const PORT_ANGLE = [-Math.PI / 2, 0, Math.PI / 2, Math.PI];

  /**
   * The replay of one trace: the start state plus every event, turned into effects sorted by the
   * step they take effect on (a pick's or drop's cargo effect at t + d - 1). `seek(st, s)` gives the
   * state after every effect of step <= s; snapshots every `interval` steps make scrubbing fast.
   */
  class Replay {
    constructor(trace) {
      this.trace = trace;
      // Traces written before `tr_count` existed counted busy steps.
      this.trCount = (trace.params && TR_COUNTS.includes(trace.params.tr_count)) ? trace.params.tr_count : "busy";
      const L = trace.layout;
      this.width = L.width;
      this.height = L.height;
      this.nr = trace.robots.length;
      // Cargo: those on the shelves at step 0, then those that arrive during the run (orders over
      // time; each `arrive` event names its cargo id and destination).
      this.n0 = trace.cargo.length;
      this.nc = this.n0;
      for (const ev of trace.events) if (ev.e === "arrive") this.nc = Math.max(this.nc, ev.c + 1);
      this.lifelong = this.nc > this.n0 || !!trace.orders;
      this.cto = new Int32Array(this.nc);
      trace.cargo.forEach((c, i) => { this.cto[i] = c.to; });
      for (const ev of trace.events) if (ev.e === "arrive") this.cto[ev.c] = ev.to;
      this.nd = L.destinations.length;
      this.destIndex = new Map();
      L.destinations.forEach((d, k) => this.destIndex.set(d[1] * L.width + d[0], k));
      this.taskNames = [];
      this.taskCodes = new Map();
      // parking = depot (docs/model.md): robots wait off the track, beside the entrance cell
      // (their start cell); one enters the depot at its PARKED task and leaves with its next move.
      this.depotRun = trace.robots.some((r) => r.depot === true) || !!(trace.params && trace.params.parking === "depot");
      const d0 = trace.robots.find((r) => r.depot === true) || trace.robots[0];
      this.entrance = [d0.x, d0.y];
      this.buildEffects();
      this.buildRobotEvents();
      this.buildSnapshots();
    }

    /** Each robot's move and task events (indices into trace.events), in order. */
    buildRobotEvents() {
      const events = this.trace.events, count = new Int32Array(this.nr);
      const mine = (ev) => ev && (ev.e === "move" || ev.e === "task");
      for (const ev of events) if (mine(ev)) count[ev.r]++;
      this.robotEvents = Array.from(count, (n) => new Int32Array(n));
      count.fill(0);
      events.forEach((ev, i) => {
        if (mine(ev)) this.robotEvents[ev.r][count[ev.r]++] = i;
      });
    }

    /** The index in robotEvents[r] of robot r's first move/task event after step s. */
    robotEventAfter(r, s) {
      const list = this.robotEvents[r], events = this.trace.events;
      let lo = 0, hi = list.length;
      while (lo < hi) {
        const mid = (lo + hi) >>> 1;
        if (events[list[mid]].t <= s) lo = mid + 1;
        else hi = mid;
      }
      return lo;
    }

    /**
     * The cells robot r will move through after the state's step in its current task: its move
     * events up to its next task event (a new task or a replan), at most `limit` of them. The
     * trace holds no planned path, so this is what the robot actually drives next.
     */
    upcomingCells(st, r, limit) {
      const list = this.robotEvents[r], events = this.trace.events, out = [];
      for (let k = this.robotEventAfter(r, st.step); k < list.length && out.length < limit; k++) {
        const ev = events[list[k]];
        if (ev.e === "task") break;
        out.push([ev.x, ev.y]);
      }
      return out;
    }

    /** Robot r's last `n` task events up to the state's step, newest first. */
    taskHistory(st, r, n) {
      const list = this.robotEvents[r], events = this.trace.events, out = [];
      for (let k = this.robotEventAfter(r, st.step) - 1; k >= 0 && out.length < n; k--) {
        const ev = events[list[k]];
        if (ev.e === "task") out.push(ev);
      }
      return out;
    }

    /** How many task events robot r has had up to the state's step. */
    taskCount(st, r) {
      const list = this.robotEvents[r], events = this.trace.events;
      let n = 0;
      for (let k = this.robotEventAfter(r, st.step) - 1; k >= 0; k--) if (events[list[k]].e === "task") n++;
      return n;
    }

    taskCode(name) {
      let c = this.taskCodes.get(name);
      if (c === undefined) {
        c = this.taskNames.length;
        this.taskNames.push(String(name));
        this.taskCodes.set(name, c);
      }
      return c;
    }

    buildEffects() {
      const events = this.trace.events;
      let maxStep = 0;
      const res = this.trace.result;
      if (res && isInt(res.steps)) maxStep = res.steps;
      // Effects in the order they apply: by step, and within a step in event order with an
      // event's own effect before its cargo effect. The events are in step order already; the
      // cargo effects (at t + d - 1) are sorted apart and merged in. Nothing is allocated per
      // step, so a trace whose last step is 10^12 costs what its events cost.
      const mainT = [], mainI = [], mainK = [], late = [];
      for (let i = 0; i < events.length; i++) {
        const ev = events[i];
        let kind;
        switch (ev.e) {
          case "move": kind = FX_MOVE; break;
          case "straight": case "turn": kind = FX_ROTATE; break;
          case "pick": case "drop": kind = FX_OP; break;
          case "wait": kind = FX_WAIT; break;
          case "task": kind = FX_TASK; this.taskCode(ev.task); break;
          case "arrive": kind = FX_ARRIVE; break;
          default: continue;
        }
        mainT.push(ev.t); mainI.push(i); mainK.push(kind);
        const end = ev.d ? ev.t + ev.d - 1 : ev.t;
        if (end > maxStep) maxStep = end;
        if (ev.e === "pick" || ev.e === "drop") late.push([end, i, ev.e === "pick" ? FX_PICKED : FX_DROPPED]);
      }
      late.sort((a, b) => a[0] - b[0] || a[1] - b[1]);
      this.maxStep = maxStep;
      const na = mainT.length, n = na + late.length;
      this.fxEvent = new Int32Array(n);
      this.fxKind = new Uint8Array(n);
      this.fxTime = new Float64Array(n);
      for (let k = 0, a = 0, b = 0; k < n; k++) {
        const l = late[b];
        if (a < na && (!l || mainT[a] < l[0] || (mainT[a] === l[0] && mainI[a] <= l[1]))) {
          this.fxTime[k] = mainT[a]; this.fxEvent[k] = mainI[a]; this.fxKind[k] = mainK[a]; a++;
        } else {
          this.fxTime[k] = l[0]; this.fxEvent[k] = l[1]; this.fxKind[k] = l[2]; b++;
        }
      }
      this.nfx = n;
    }

    /** The index of the first effect after step s (binary search over the effects' steps). */
    effectsUpTo(s) {
      let lo = 0, hi = this.nfx;
      while (lo < hi) {
        const mid = (lo + hi) >>> 1;
        if (this.fxTime[mid] <= s) lo = mid + 1;
        else hi = mid;
      }
      return lo;
    }

    /** The state before the first step. */
    initialState() {
      const nr = this.nr, nc = this.nc;
      const st = {
        step: 0,
        fx: 0,
        rx: new Int32Array(nr), ry: new Int32Array(nr), rport: new Int8Array(nr),
        // Where the current operation started from (cell and side), and its kind.
        rfx: new Int32Array(nr), rfy: new Int32Array(nr), rfport: new Int8Array(nr),
        ropKind: new Uint8Array(nr), rdepot: new Uint8Array(nr),
        rload: new Int32Array(nr).fill(-1),
        rtask: new Int32Array(nr).fill(-1), rtx: new Int32Array(nr), rty: new Int32Array(nr),
        rreplan: new Uint8Array(nr),
        rmoves: new Int32Array(nr), rwaits: new Int32Array(nr), rwaitSteps: new Float64Array(nr),
        rwaitT: new Float64Array(nr), rwaitEnd: new Float64Array(nr).fill(-1),
        rwx: new Int32Array(nr), rwy: new Int32Array(nr),
        rbusyDone: new Float64Array(nr), remptyDone: new Float64Array(nr),
        ropT: new Float64Array(nr), ropD: new Float64Array(nr), ropEmpty: new Uint8Array(nr),
        rcount: new Float64Array(nr), rcountEmpty: new Float64Array(nr),
        cstate: new Uint8Array(nc), cx: new Int32Array(nc), cy: new Int32Array(nc),
        crobot: new Int32Array(nc).fill(-1), chand: new Int32Array(nc),
        ddelivered: new Int32Array(this.nd),
        delivered: 0, lastDelivery: 0, handovers: 0, arrived: this.n0,
      };
      st.cstate.fill(C_PENDING, this.n0);
      this.trace.robots.forEach((r, i) => {
        st.rx[i] = st.rfx[i] = r.x; st.ry[i] = st.rfy[i] = r.y;
        st.rport[i] = st.rfport[i] = portCode(r.port);
        st.rdepot[i] = r.depot === true ? 1 : 0;
      });
      this.trace.cargo.forEach((c, i) => {
        st.cx[i] = c.x; st.cy[i] = c.y;
      });
      return st;
    }

    copyState(st) {
      const out = {};
      for (const k in st) {
        const v = st[k];
        out[k] = ArrayBuffer.isView(v) ? v.slice() : v;
      }
      return out;
    }

    /** Applies every effect up to and including step `s` to `st` (st.step <= s). */
    advance(st, s) {
      const events = this.trace.events;
      const end = this.effectsUpTo(s);
      for (let k = st.fx; k < end; k++) {
        const ev = events[this.fxEvent[k]];
        const r = ev.r;
        switch (this.fxKind[k]) {
          case FX_MOVE:
            st.rfx[r] = st.rx[r]; st.rfy[r] = st.ry[r]; st.rfport[r] = st.rport[r];
            st.rx[r] = ev.x; st.ry[r] = ev.y;
            st.rport[r] = portCode(ev.port);
            st.rdepot[r] = 0;
            st.ropKind[r] = OP_MOVE;
            this.startOp(st, r, ev);
            break;
          case FX_ROTATE:
            st.rfport[r] = st.rport[r];
            if (portCode(ev.port) >= 0) st.rport[r] = portCode(ev.port);
            st.ropKind[r] = ev.e === "turn" ? OP_TURN : OP_STRAIGHT;
            this.startOp(st, r, ev);
            break;
          case FX_OP:
            st.ropKind[r] = OP_HANDLE;
            this.startOp(st, r, ev);
            break;
          case FX_WAIT:
            st.rwaits[r]++;
            st.rwaitSteps[r] += ev.d;
            st.rwaitT[r] = ev.t;
            st.rwaitEnd[r] = ev.t + ev.d - 1;
            st.rwx[r] = ev.x; st.rwy[r] = ev.y;
            break;
          case FX_TASK:
            st.rtask[r] = this.taskCodes.get(ev.task);
            st.rtx[r] = isInt(ev.x) ? ev.x : -1;
            st.rty[r] = isInt(ev.y) ? ev.y : -1;
            st.rreplan[r] = ev.replan ? 1 : 0;
            if (ev.task === "PARKED" && this.depotRun) st.rdepot[r] = 1;
            break;
          case FX_ARRIVE:
            st.cstate[ev.c] = C_SHELF;
            st.cx[ev.c] = ev.x; st.cy[ev.c] = ev.y;
            st.arrived++;
            break;
          case FX_PICKED:
            st.cstate[ev.c] = C_ROBOT; st.crobot[ev.c] = r;
            st.rload[r] = ev.c;
            break;
          case FX_DROPPED: {
            const c = ev.c;
            st.crobot[c] = -1;
            if (st.rload[r] === c) st.rload[r] = -1;
            st.cx[c] = ev.x; st.cy[c] = ev.y;
            if (ev.into === "destination") {
              st.cstate[c] = C_DELIVERED;
              st.delivered++;
              st.lastDelivery = this.fxTime[k];
              const di = this.destIndex.get(ev.y * this.width + ev.x);
              st.ddelivered[di !== undefined ? di : this.cto[c]]++;
            } else {
              st.cstate[c] = C_SHELF;
              st.chand[c]++;
              st.handovers++;
            }
            break;
          }
        }
      }
      st.fx = end;
      st.step = s;
    }

    /** Starts an operation lasting d steps: the previous one is then complete (ops are sequential). */
    startOp(st, r, ev) {
      st.rmoves[r]++;
      const d = st.ropD[r];
      st.rbusyDone[r] += d;
      if (st.ropEmpty[r]) st.remptyDone[r] += d;
      st.ropT[r] = ev.t;
      st.ropD[r] = ev.d;
      st.ropEmpty[r] = st.rload[r] < 0 ? 1 : 0;
      // What TR counts of this operation (`tr_count`; see docs/model.md), counted when it starts.
      const w = opCount(this.trCount, ev.e);
      st.rcount[r] += w;
      if (st.ropEmpty[r]) st.rcountEmpty[r] += w;
    }

    buildSnapshots() {
      const perState = this.nr * 30 + this.nc * 6 + this.nd + 8;
      const count = Math.max(1, Math.min(2000, Math.floor(SNAPSHOT_BUDGET / perState)));
      this.interval = Math.max(25, Math.ceil(this.maxStep / count));
      this.snapshots = [];
      const st = this.initialState();
      for (let s = 0; s <= this.maxStep; s += this.interval) {
        this.advance(st, s);
        this.snapshots.push(this.copyState(st));
      }
    }

    /** Moves the state `st` to step `s` (forward from st, or from the nearest snapshot). */
    seek(st, s) {
      s = Math.max(0, Math.min(this.maxStep, Math.floor(s) || 0));
      const j = Math.floor(s / this.interval);
      if (st && st.step <= s && st.step >= j * this.interval) {
        this.advance(st, s);
        return st;
      }
      const out = this.copyState(this.snapshots[j]);
      this.advance(out, s);
      return out;
    }

    /** Busy and empty steps of robot r at step s (elapsed part of the current operation included). */
    busy(st, r) {
      const el = Math.max(0, Math.min(st.ropD[r], st.step - st.ropT[r] + 1));
      return [st.rbusyDone[r] + el, st.remptyDone[r] + (st.ropEmpty[r] ? el : 0)];
    }

    /** The paper's metrics as they stand at the state's step. */
    metrics(st) {
      let busy = 0, empty = 0;
      for (let r = 0; r < this.nr; r++) {
        const b = this.trCount === "busy" ? this.busy(st, r) : [st.rcount[r], st.rcountEmpty[r]];
        busy += b[0]; empty += b[1];
      }
      const done = this.nc > 0 && st.delivered === this.nc;
      return {
        busy, empty,
        tTotal: done ? st.lastDelivery : null,
        tr: busy / this.nr,
        eu: busy > 0 ? (100 * empty) / busy : 0,
        done,
      };
    }

    /**
     * Robots by what they did in the state's step, as the core's time series counts them
     * (`RunResult.series()`): moving (a move, turn or crossing covers the step), handling (a pick
     * or drop), waiting, parked (no task since the start, or PARKED the last), idle (else).
     */
    stateCounts(st) {
      const c = { moving: 0, handling: 0, waiting: 0, idle: 0, parked: 0 };
      const s = st.step;
      for (let r = 0; r < this.nr; r++) {
        const inOp = st.ropD[r] > 0 && st.ropT[r] <= s && s <= st.ropT[r] + st.ropD[r] - 1;
        if (inOp) c[st.ropKind[r] === OP_HANDLE ? "handling" : "moving"]++;
        else if (this.isWaiting(st, r)) c.waiting++;
        else if (st.rtask[r] < 0 || this.taskNames[st.rtask[r]] === "PARKED") c.parked++;
        else c.idle++;
      }
      return c;
    }

    isWaiting(st, r) {
      return st.rwaitEnd[r] >= st.step && st.rwaitT[r] <= st.step;
    }

    /** The step the run ended on: result.steps, or the last step of the trace without one. */
    endStep() {
      const res = this.trace.result;
      return res && isInt(res.steps) ? res.steps : this.maxStep;
    }

    /**
     * What is known of the run's end at the state's step: `running` until the run's last step,
     * then how it ended (`finished` with the step, or `unfinished` with the result's reason).
     * `delivered` is the step all cargo was delivered by (null while some is not).
     */
    outcomeAt(st) {
      const res = this.trace.result || {}, end = this.endStep();
      const delivered = this.nc > 0 && st.delivered === this.nc ? st.lastDelivery : null;
      if (st.step < end || (res.finished == null && !res.reason && !res.outcome)) {
        return { kind: "running", end, delivered };
      }
      if (res.finished === true) return { kind: "finished", end, delivered, reason: res.reason || null };
      return { kind: "unfinished", end, delivered, reason: res.reason || res.outcome || null };
    }

    /**
     * Where robot r is drawn at time `tau` (the state's step or up to one step before it, while
     * playing): its current operation, which takes steps ropT .. ropT + d - 1, is done by the
     * fraction (tau - ropT + 1) / d. A move slides from the cell it left, a turn rotates the
     * heading marker, a straight crossing moves it to the opposite side. Returns the cell
     * coordinates [x, y] (fractional while moving), the marker's angle (null: none, on a track)
     * and, crossing straight, the marker's offset from the centre [dx, dy] (radius units).
     */
    pose(st, r, tau) {
      const d = st.ropD[r];
      let p = d > 0 ? (tau - st.ropT[r] + 1) / d : 1;
      p = p < 0 ? 0 : p > 1 ? 1 : p;
      const port = st.rport[r], from = st.rfport[r];
      let x = st.rx[r], y = st.ry[r], angle = port >= 0 ? PORT_ANGLE[port] : null, offset = null;
      switch (st.ropKind[r]) {
        case OP_MOVE:
          x = st.rfx[r] + (x - st.rfx[r]) * p;
          y = st.rfy[r] + (y - st.rfy[r]) * p;
          break;
        case OP_TURN:
          if (from >= 0 && port >= 0 && p < 1) {
            let delta = PORT_ANGLE[port] - PORT_ANGLE[from];
            if (delta > Math.PI) delta -= 2 * Math.PI;
            if (delta < -Math.PI) delta += 2 * Math.PI;
            angle = PORT_ANGLE[from] + delta * p;
          }
          break;
        case OP_STRAIGHT:
          if (from >= 0 && port >= 0 && p < 1) {
            const a0 = PORT_ANGLE[from], a1 = PORT_ANGLE[port];
            offset = [Math.cos(a0) + (Math.cos(a1) - Math.cos(a0)) * p, Math.sin(a0) + (Math.sin(a1) - Math.sin(a0)) * p];
          }
          break;
        default:
          break;
      }
      return { x, y, angle, offset };
    }
  }

  sr.replay = { Replay, C_SHELF, C_ROBOT, C_DELIVERED, C_PENDING, PORT_ANGLE };
})(window.shelfrelay = window.shelfrelay || {});
