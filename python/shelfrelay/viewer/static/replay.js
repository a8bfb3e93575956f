/* shelfrelay viewer, part 2 of 4 (replay.js): the state at any step of a checked trace.
 *
 * Replay turns the events, as they arrive, into columns of numbers and effects sorted by step,
 * and keeps keyframes (snapshots) for fast scrubbing;
 * metrics() gives the paper's T_total, TR and %EU as they stand at a step, outcomeAt() what is
 * known of the run's end there, pose() where a robot is between two steps (for smooth motion),
 * upcomingCells() and taskHistory() a robot's next moves and past tasks. No drawing, no page.
 * Its event columns are columns.js's (loaded before it).
 */
(function (sr) {
  "use strict";

  const { isInt, portCode } = sr.trace;
  const { Column, IntList } = sr.columns;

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

  // Event kinds as the replay stores them (by name: a version 2 trace's own numbering may differ).
  const EV = new Map([["move", 0], ["straight", 1], ["turn", 2], ["pick", 3], ["drop", 4], ["wait", 5], ["task", 6], ["arrive", 7]]);
  const EV_MOVE = 0, EV_STRAIGHT = 1, EV_TURN = 2, EV_PICK = 3, EV_DROP = 4, EV_WAIT = 5, EV_TASK = 6, EV_ARRIVE = 7;
  const EV_NAMES = ["move", "straight", "turn", "pick", "drop", "wait", "task", "arrive"];
  // Flags of an event: its side (port code + 1) in bits 0-2, a drop into a destination, a replan.
  const F_DEST = 8, F_REPLAN = 16;

  /**
   * The replay of one trace, built as its events arrive (addEvent, then finish): the start state
   * plus every event, turned into effects sorted by the step they take effect on (a pick's or
   * drop's cargo effect at t + d - 1). The events are kept as columns of numbers, not objects.
   * `seek(st, s)` gives the state after every effect of step <= s; snapshots (keyframes) every
   * `interval` steps make scrubbing fast. While events still arrive, only the steps up to
   * `readyStep` are complete; seek goes no further.
   */
  class Replay {
    /** `trace`: a checked trace header (a version 1 trace's fields but its events). */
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
      // time; each `arrive` event names its cargo id, the next one, and destination). `cto`: each
      // cargo's destination index; the state's cargo columns grow as cargo arrive (growCargo).
      this.n0 = trace.cargo.length;
      this.nc = this.n0;
      this.lifelong = !!trace.orders;
      this.cto = trace.cargo.map((c) => c.to);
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
      // The events, a column per field: step, robot, kind, cell, duration, cargo or task, flags.
      this.ne = 0;
      this.eT = new Column(Uint32Array); this.eR = new Column(Uint16Array); this.eK = new Column(Uint8Array);
      this.eX = new Column(Int16Array); this.eY = new Column(Int16Array); this.eD = new Column(Uint16Array);
      this.eA = new Column(Uint16Array); this.eF = new Column(Uint8Array);
      // The effects, in the order they apply: event and kind (the step is the event's: its start,
      // or for a cargo effect its end, t + d - 1).
      this.nfx = 0;
      this.fxEvent = new Column(Uint32Array); this.fxKind = new Column(Uint8Array);
      // Cargo effects not yet placed: [step, event, kind], sorted (at most one per robot).
      this.late = [];
      this.robotEvents = Array.from({ length: this.nr }, () => new IntList());
      const res = trace.result;
      this.maxStep = res && isInt(res.steps) ? res.steps : 0;
      this.lastT = 0;
      this.readyStep = 0;
      this.complete = false;
      // Keyframes: the state at steps 0, interval, 2 interval, ...; `builder` is the state at
      // the last one, advanced as steps become complete. Over the budget, every other one goes.
      const perState = this.nr * 30 + this.nc * 6 + this.nd + 8;
      this.maxSnapshots = Math.max(2, Math.min(2000, Math.floor(SNAPSHOT_BUDGET / perState)));
      this.interval = 25;
      this.snapshots = [];
      this.builder = this.initialState();
      this.snapshots.push(this.copyState(this.builder));
    }

    /** A replay of a whole version 1 trace (its events are not kept as objects). */
    static fromTrace(trace) {
      const { events, ...head } = trace;
      const r = new Replay(head);
      // The run's length is known: keyframes spread over it from the start.
      let end = r.maxStep;
      for (const ev of events) if (ev && isInt(ev.t)) end = Math.max(end, ev.d ? ev.t + ev.d - 1 : ev.t);
      r.interval = Math.max(25, Math.ceil(end / r.maxSnapshots));
      for (const ev of events) r.addEvent(ev);
      r.finish(trace.result);
      return r;
    }

    /** Adds the next event (checked, in step order); events of unknown kinds are skipped. */
    addEvent(ev) {
      const kind = EV.get(ev.e);
      if (kind === undefined) return;
      const i = this.ne++, t = ev.t;
      this.flushLate(t);
      this.eT.set(i, t); this.eR.set(i, kind === EV_ARRIVE ? 0 : ev.r); this.eK.set(i, kind);
      this.eX.set(i, isInt(ev.x) ? ev.x : -1); this.eY.set(i, isInt(ev.y) ? ev.y : -1);
      this.eD.set(i, isInt(ev.d) ? ev.d : 0);
      let a = 0, f = portCode(ev.port) + 1;
      if (kind === EV_PICK || kind === EV_DROP || kind === EV_ARRIVE) a = ev.c;
      if (kind === EV_ARRIVE) {
        // A new cargo (no robot: `r` stays 0 in its column and is never read).
        this.cto[ev.c] = ev.to;
        this.nc = Math.max(this.nc, ev.c + 1);
        this.lifelong = true;
      }
      if (kind === EV_TASK) a = this.taskCode(ev.task);
      if (kind === EV_DROP && ev.into === "destination") f |= F_DEST;
      if (ev.replan) f |= F_REPLAN;
      this.eA.set(i, a); this.eF.set(i, f);
      if (kind === EV_MOVE || kind === EV_TASK) this.robotEvents[ev.r].push(i);
      const fx = kind === EV_MOVE ? FX_MOVE : kind === EV_STRAIGHT || kind === EV_TURN ? FX_ROTATE
        : kind === EV_WAIT ? FX_WAIT : kind === EV_TASK ? FX_TASK : kind === EV_ARRIVE ? FX_ARRIVE : FX_OP;
      this.pushEffect(i, fx);
      const end = ev.d ? t + ev.d - 1 : t;
      if (end > this.maxStep) this.maxStep = end;
      if (kind === EV_PICK || kind === EV_DROP) {
        const l = [end, i, kind === EV_PICK ? FX_PICKED : FX_DROPPED];
        let k = this.late.length;
        while (k > 0 && (this.late[k - 1][0] > end)) k--;
        this.late.splice(k, 0, l);
      }
      if (t > this.lastT) {
        this.lastT = t;
        this.ready(t - 1);
      }
    }

    pushEffect(i, kind) {
      const k = this.nfx++;
      this.fxEvent.set(k, i); this.fxKind.set(k, kind);
    }

    /** The step effect k takes effect on. */
    fxTime(k) {
      const i = this.fxEvent.get(k), t = this.eT.get(i);
      if (this.fxKind.get(k) < FX_PICKED) return t;
      const d = this.eD.get(i);
      return d ? t + d - 1 : t;
    }

    /** Places the cargo effects due by step t (before the events of step t that come after them). */
    flushLate(t) {
      let k = 0;
      while (k < this.late.length && this.late[k][0] <= t) {
        const l = this.late[k++];
        this.pushEffect(l[1], l[2]);
      }
      if (k) this.late.splice(0, k);
    }

    /** The trace is complete: its last line's result (if any) and every effect placed. */
    finish(result) {
      this.flushLate(Infinity);
      if (result !== undefined) this.trace.result = result;
      const res = this.trace.result;
      if (res && isInt(res.steps) && res.steps > this.maxStep) this.maxStep = res.steps;
      this.complete = true;
      this.ready(this.maxStep);
    }

    /** Every effect of the steps up to `s` is in: keyframes up to there. */
    ready(s) {
      this.readyStep = s;
      let next = this.snapshots.length * this.interval;
      while (next <= s) {
        this.advance(this.builder, next);
        this.snapshots.push(this.copyState(this.builder));
        if (this.snapshots.length > this.maxSnapshots) {
          this.snapshots = this.snapshots.filter((_, j) => j % 2 === 0);
          this.interval *= 2;
        }
        next = this.snapshots.length * this.interval;
      }
    }

    /** The last step that can be shown: the end, or while events arrive the last complete step. */
    limit() {
      return this.complete ? this.maxStep : this.readyStep;
    }

    /** Bytes the replay's event and effect columns hold (for the tests of memory). */
    bytes() {
      const cols = [this.eT, this.eR, this.eK, this.eX, this.eY, this.eD, this.eA, this.eF, this.fxEvent, this.fxKind];
      return cols.reduce((n, c) => n + c.bytes(), 0);
    }

    /** Event i as version 1 writes it (an object), for the panel and the tests. */
    event(i) {
      const k = this.eK.get(i), f = this.eF.get(i), x = this.eX.get(i), y = this.eY.get(i);
      if (k === EV_ARRIVE) {
        const c = this.eA.get(i);
        return { e: "arrive", t: this.eT.get(i), c, x, y, to: this.cto[c] };
      }
      const ev = { e: EV_NAMES[k], t: this.eT.get(i), r: this.eR.get(i) };
      if (x >= 0) { ev.x = x; ev.y = y; }
      if (k !== EV_TASK) ev.d = this.eD.get(i);
      if (k === EV_MOVE || k === EV_STRAIGHT || k === EV_TURN) ev.port = (f & 7) ? sr.trace.PORT_NAMES[(f & 7) - 1] : null;
      if (k === EV_PICK || k === EV_DROP) ev.c = this.eA.get(i);
      if (k === EV_DROP) ev.into = f & F_DEST ? "destination" : "shelf";
      if (k === EV_TASK) {
        ev.task = this.taskNames[this.eA.get(i)];
        if (x < 0) { ev.x = null; ev.y = null; }
        ev.replan = !!(f & F_REPLAN);
      }
      return ev;
    }

    /** The index in robotEvents[r] of robot r's first move/task event after step s. */
    robotEventAfter(r, s) {
      const list = this.robotEvents[r].a;
      let lo = 0, hi = this.robotEvents[r].length;
      while (lo < hi) {
        const mid = (lo + hi) >>> 1;
        if (this.eT.get(list[mid]) <= s) lo = mid + 1;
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
      const list = this.robotEvents[r], out = [];
      for (let k = this.robotEventAfter(r, st.step); k < list.length && out.length < limit; k++) {
        const i = list.a[k];
        if (this.eK.get(i) === EV_TASK) break;
        out.push([this.eX.get(i), this.eY.get(i)]);
      }
      return out;
    }

    /** Robot r's last `n` task events up to the state's step, newest first. */
    taskHistory(st, r, n) {
      const list = this.robotEvents[r], out = [];
      for (let k = this.robotEventAfter(r, st.step) - 1; k >= 0 && out.length < n; k--) {
        const i = list.a[k];
        if (this.eK.get(i) === EV_TASK) out.push(this.event(i));
      }
      return out;
    }

    /** How many task events robot r has had up to the state's step. */
    taskCount(st, r) {
      const list = this.robotEvents[r];
      let n = 0;
      for (let k = this.robotEventAfter(r, st.step) - 1; k >= 0; k--) if (this.eK.get(list.a[k]) === EV_TASK) n++;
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

    /** The index of the first effect after step s (binary search over the effects' steps). */
    effectsUpTo(s) {
      let lo = 0, hi = this.nfx;
      while (lo < hi) {
        const mid = (lo + hi) >>> 1;
        if (this.fxTime(mid) <= s) lo = mid + 1;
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

    /** Makes room in `st`'s cargo columns for `n` cargo (those not arrived yet are pending). */
    growCargo(st, n) {
      const len = Math.max(n, 2 * st.cstate.length);
      const grow = (a, fill) => {
        const b = new a.constructor(len);
        if (fill) b.fill(fill);
        b.set(a);
        return b;
      };
      st.cstate = grow(st.cstate, C_PENDING);
      st.cx = grow(st.cx, 0); st.cy = grow(st.cy, 0);
      st.crobot = grow(st.crobot, -1); st.chand = grow(st.chand, 0);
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
      const end = this.effectsUpTo(s);
      for (let k = st.fx; k < end; k++) {
        const i = this.fxEvent.get(k);
        const r = this.eR.get(i), port = (this.eF.get(i) & 7) - 1;
        switch (this.fxKind.get(k)) {
          case FX_MOVE:
            st.rfx[r] = st.rx[r]; st.rfy[r] = st.ry[r]; st.rfport[r] = st.rport[r];
            st.rx[r] = this.eX.get(i); st.ry[r] = this.eY.get(i);
            st.rport[r] = port;
            st.rdepot[r] = 0;
            st.ropKind[r] = OP_MOVE;
            this.startOp(st, r, i, EV_MOVE);
            break;
          case FX_ROTATE: {
            const kind = this.eK.get(i);
            st.rfport[r] = st.rport[r];
            if (port >= 0) st.rport[r] = port;
            st.ropKind[r] = kind === EV_TURN ? OP_TURN : OP_STRAIGHT;
            this.startOp(st, r, i, kind);
            break;
          }
          case FX_OP:
            st.ropKind[r] = OP_HANDLE;
            this.startOp(st, r, i, this.eK.get(i));
            break;
          case FX_WAIT: {
            const t = this.eT.get(i), d = this.eD.get(i);
            st.rwaits[r]++;
            st.rwaitSteps[r] += d;
            st.rwaitT[r] = t;
            st.rwaitEnd[r] = t + d - 1;
            st.rwx[r] = this.eX.get(i); st.rwy[r] = this.eY.get(i);
            break;
          }
          case FX_TASK: {
            const code = this.eA.get(i);
            st.rtask[r] = code;
            st.rtx[r] = this.eX.get(i);
            st.rty[r] = this.eX.get(i) >= 0 ? this.eY.get(i) : -1;
            st.rreplan[r] = this.eF.get(i) & F_REPLAN ? 1 : 0;
            if (this.depotRun && this.taskNames[code] === "PARKED") st.rdepot[r] = 1;
            break;
          }
          case FX_ARRIVE: {
            const c = this.eA.get(i);
            if (c >= st.cstate.length) this.growCargo(st, c + 1);
            st.cstate[c] = C_SHELF;
            st.cx[c] = this.eX.get(i); st.cy[c] = this.eY.get(i);
            st.arrived++;
            break;
          }
          case FX_PICKED: {
            const c = this.eA.get(i);
            st.cstate[c] = C_ROBOT; st.crobot[c] = r;
            st.rload[r] = c;
            break;
          }
          case FX_DROPPED: {
            const c = this.eA.get(i), x = this.eX.get(i), y = this.eY.get(i);
            st.crobot[c] = -1;
            if (st.rload[r] === c) st.rload[r] = -1;
            st.cx[c] = x; st.cy[c] = y;
            if (this.eF.get(i) & F_DEST) {
              st.cstate[c] = C_DELIVERED;
              st.delivered++;
              st.lastDelivery = this.fxTime(k);
              const di = this.destIndex.get(y * this.width + x);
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

    /** Starts operation (event i, of kind `kind`) of robot r: the previous one is then complete. */
    startOp(st, r, i, kind) {
      st.rmoves[r]++;
      const d = st.ropD[r];
      st.rbusyDone[r] += d;
      if (st.ropEmpty[r]) st.remptyDone[r] += d;
      st.ropT[r] = this.eT.get(i);
      st.ropD[r] = this.eD.get(i);
      st.ropEmpty[r] = st.rload[r] < 0 ? 1 : 0;
      // What TR counts of this operation (`tr_count`; see docs/model.md), counted when it starts.
      const w = opCount(this.trCount, EV_NAMES[kind]);
      st.rcount[r] += w;
      if (st.ropEmpty[r]) st.rcountEmpty[r] += w;
    }

    /** Moves the state `st` to step `s` (forward from st, or from the nearest keyframe). */
    seek(st, s) {
      s = Math.max(0, Math.min(this.limit(), Math.floor(s) || 0));
      const j = Math.min(this.snapshots.length - 1, Math.floor(s / this.interval));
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
