/* shelfrelay viewer: replays a shelfrelay-trace (docs/trace.md) step by step on a canvas.
 *
 * One classic script, no build step and nothing loaded from the internet, so that
 * `shelfrelay export-html` can inline it into a single file that also works from file://.
 * Parts: checkTrace (refuse what we cannot read, saying why), Replay (the state at any step from
 * the events, with snapshots for fast scrubbing), View (canvas drawing, zoom and pan), the page
 * (form, controls, side panel) and window.shelfrelay (a small API the tests use).
 */
(function () {
  "use strict";

  const TRACE_FORMAT = "shelfrelay-trace";
  const TRACE_VERSION = 1;
  const COLORS = {
    bg: "#f6f6f2",
    track: "#111111",
    turntableHub: "#f6f6f2",
    shelf: "#f5c518",
    cargo: "#d7263d",
    dest: "#7b2cbf",
    parking: "#c9ccd3",
    robot: "#1f5bd8",
    robotLoaded: "#ff5fb4",
    waiting: "#ff8c00",
    handover: "#ffffff",
  };
  // Upper bound of the ints kept in replay snapshots (memory for fast scrubbing).
  const SNAPSHOT_BUDGET = 6000000;
  const MAX_UPLOAD = 1000000;

  const $ = (id) => document.getElementById(id);

  // An exported page (see export.py) carries its trace in this element.
  const embedded = document.getElementById("shelfrelay-trace");
  // Captured before anything changes the document: an exported page downloads a copy of itself
  // (with the trace left out here, put back in when the copy is made).
  const INITIAL_HTML = embedded ? (() => {
    const clone = document.documentElement.cloneNode(true);
    clone.querySelector("#shelfrelay-trace").textContent = "";
    return "<!DOCTYPE html>\n" + clone.outerHTML;
  })() : null;

  // ------------------------------------------------------------------ checking a trace
  //
  // The same rules as check_trace in shelfrelay/viewer/__init__.py (tests/test_viewer_traces.py
  // runs one corpus through both): every field the page uses or shows is checked before anything
  // is drawn, and every string the page shows goes into the document as text, never as HTML.

  /** An error in a trace's content; its message says what and where. */
  class TraceError extends Error {}

  // Deepest nesting of lists and objects (a real trace has 4 levels).
  const MAX_DEPTH = 32;
  // Largest step a trace may name (t, d, result.steps): sums stay exact in a double.
  const MAX_STEP = 1e15;
  // Largest layout, in cells (the simulator's own limit).
  const MAX_CELLS = 4000000;
  const SEED_MAX = 18446744073709551615;
  const STRATEGIES = ["individual", "cooperative", "adaptive"];
  const MAP_ROW = /^[-|+SsDP. ]*$/;
  const TASK_NAME = /^[A-Z][A-Z0-9_]{0,39}$/;
  const PORTS = new Map([["N", 0], ["E", 1], ["S", 2], ["W", 3]]);
  /** The `tr_count` readings and what one operation of kind `e` adds to TR under each. */
  const TR_COUNTS = ["busy", "ops", "move", "move_handling"];
  function opCount(mode, e) {
    if (mode === "ops") return 1;
    if (mode === "move") return e === "move" ? 1 : 0;
    if (mode === "move_handling") return e === "move" ? 1 : (e === "pick" || e === "drop") ? 2 : 0;
    return 0;
  }
  const PORT_NAMES = ["N", "E", "S", "W"];
  // The fields every event kind needs (besides e, t, r).
  const EVENT_FIELDS = new Map([
    ["move", ["x", "y", "d"]],
    ["straight", ["d"]],
    ["turn", ["d"]],
    ["pick", ["c", "x", "y", "d"]],
    ["drop", ["c", "x", "y", "d", "into"]],
    ["wait", ["x", "y", "d"]],
    ["task", ["task"]],
  ]);

  const isObj = (v) => v !== null && typeof v === "object" && !Array.isArray(v);
  const has = (o, k) => Object.prototype.hasOwnProperty.call(o, k);
  const isInt = (v) => typeof v === "number" && Number.isInteger(v);
  const whole = (v, lo, hi) => isInt(v) && v >= lo && v <= hi;
  const portCode = (p) => (typeof p === "string" && PORTS.has(p) ? PORTS.get(p) : -1);
  const show = (v) => {
    const s = JSON.stringify(v);
    return s === undefined ? String(v) : s.length <= 120 ? s : s.slice(0, 120) + "...";
  };

  /** Whether lists/objects nest more than MAX_DEPTH levels (the top one is level 1). */
  function tooDeep(data) {
    const stack = data !== null && typeof data === "object" ? [[data, 1]] : [];
    while (stack.length) {
      const [v, depth] = stack.pop();
      if (depth > MAX_DEPTH) return true;
      for (const c of Array.isArray(v) ? v : Object.values(v)) {
        if (c !== null && typeof c === "object") stack.push([c, depth + 1]);
      }
    }
    return false;
  }

  /**
   * Checks a parsed trace (format, version, layout, robots, cargo, every event, and the seed,
   * parameters and result shown in the panel) and throws a TraceError naming the first problem.
   * Returns the number of events of unknown kinds (skipped).
   */
  function checkTrace(t) {
    const bad = (m) => new TraceError(m);
    if (!isObj(t)) {
      throw bad("not a shelfrelay trace: expected a JSON object, found " +
        (Array.isArray(t) ? "an array" : t === null ? "null" : typeof t));
    }
    if (t.format !== TRACE_FORMAT) {
      throw bad("not a shelfrelay trace: format is " + show(t.format) + ', expected "' + TRACE_FORMAT + '"');
    }
    if (t.version !== TRACE_VERSION) {
      throw bad("unsupported trace version " + show(t.version) + ": this viewer reads version " + TRACE_VERSION + " only");
    }
    for (const k of ["layout", "robots", "cargo", "events"]) {
      if (!has(t, k)) throw bad('the trace is incomplete: missing key "' + k + '"');
    }
    if (t.truncated_at !== undefined && t.truncated_at !== null && !whole(t.truncated_at, 0, MAX_STEP)) {
      throw bad("truncated_at must be a step from 0 to " + MAX_STEP + ", found " + show(t.truncated_at));
    }
    const L = t.layout;
    if (!isObj(L)) throw bad('"layout" is not an object');
    for (const k of ["width", "height", "map", "destinations"]) {
      if (!has(L, k)) throw bad('the trace is incomplete: layout is missing "' + k + '"');
    }
    const w = L.width, h = L.height;
    if (!whole(w, 1, MAX_CELLS) || !whole(h, 1, MAX_CELLS) || w * h > MAX_CELLS) {
      throw bad("layout width and height must be whole numbers from 1 with at most " + MAX_CELLS +
        " cells, found " + show(w) + " x " + show(h));
    }
    if (L.name != null && typeof L.name !== "string") throw bad("layout.name must be a string, found " + show(L.name));
    if (!Array.isArray(L.map) || L.map.length !== h) {
      throw bad("layout.map must be a list of " + h + " rows, found " + show(L.map).slice(0, 40));
    }
    L.map.forEach((row, y) => {
      if (typeof row !== "string" || row.length !== w || !MAP_ROW.test(row)) {
        throw bad("layout.map row " + y + " must be " + w +
          " characters of the map legend (- | + S s D P . space), found " + show(row));
      }
    });
    const cell = (x, y) => whole(x, 0, w - 1) && whole(y, 0, h - 1);
    if (!Array.isArray(L.destinations)) throw bad("layout.destinations is not a list");
    L.destinations.forEach((d, k) => {
      if (!Array.isArray(d) || d.length !== 2 || !cell(d[0], d[1])) {
        throw bad("layout.destinations[" + k + "] is not a cell [x, y] of the layout: " + show(d));
      }
    });
    if (t.seed != null && !whole(t.seed, 0, SEED_MAX)) {
      throw bad("seed must be a whole number from 0 to 2^64 - 1, found " + show(t.seed));
    }
    if (t.params != null) {
      if (!isObj(t.params)) throw bad("params is not an object");
      for (const [k, v] of Object.entries(t.params)) {
        if (!(typeof v === "string" || typeof v === "boolean" || (typeof v === "number" && Number.isFinite(v)))) {
          throw bad("params." + k + " must be a number, a string or true/false, found " + show(v));
        }
      }
    }
    const res = t.result;
    if (res != null) {
      if (!isObj(res)) throw bad("result is not an object");
      if (res.steps != null && !whole(res.steps, 0, MAX_STEP)) {
        throw bad("result.steps must be a whole number from 0 to " + MAX_STEP + ", found " + show(res.steps));
      }
      for (const k of ["reason", "outcome"]) {
        if (res[k] != null && typeof res[k] !== "string") throw bad("result." + k + " must be a string, found " + show(res[k]));
      }
      if (res.finished != null && typeof res.finished !== "boolean") {
        throw bad("result.finished must be true or false, found " + show(res.finished));
      }
    }
    for (const k of ["robots", "cargo", "events"]) {
      if (!Array.isArray(t[k])) throw bad('"' + k + '" is not a list');
    }
    if (t.robots.length === 0) throw bad("the trace has no robots");
    t.robots.forEach((r, i) => {
      if (!isObj(r) || !cell(r.x, r.y)) throw bad("robots[" + i + "] has no start cell inside the layout: " + show(r));
      if (r.port != null && portCode(r.port) < 0) throw bad("robots[" + i + "].port must be N, E, S, W or null, found " + show(r.port));
      if (r.strategy != null && !STRATEGIES.includes(r.strategy)) {
        throw bad("robots[" + i + "].strategy must be one of " + STRATEGIES.join(", ") + ", found " + show(r.strategy));
      }
    });
    const nr = t.robots.length, nc = t.cargo.length, nd = L.destinations.length;
    t.cargo.forEach((c, i) => {
      if (!isObj(c) || !cell(c.x, c.y) || !whole(c.to, 0, nd - 1)) {
        throw bad("cargo[" + i + "] needs a shelf cell x, y and a destination 'to' from 0 to " + (nd - 1) + ": " + show(c));
      }
    });
    let last = 1, unknown = 0;
    const events = t.events;
    for (let i = 0; i < events.length; i++) {
      const ev = events[i];
      const where = () => "event " + i + " " + show(ev);
      if (!isObj(ev)) throw bad(where() + " is not an object");
      if (!whole(ev.t, 1, MAX_STEP)) throw bad(where() + ': "t" must be a step from 1 to ' + MAX_STEP);
      if (!whole(ev.r, 0, nr - 1)) throw bad(where() + ': "r" must be a robot from 0 to ' + (nr - 1));
      if (ev.t < last) throw bad(where() + " is out of order: step " + ev.t + " after step " + last);
      last = ev.t;
      if (typeof ev.e !== "string") throw bad(where() + ': "e" (the event kind) must be a string');
      const need = EVENT_FIELDS.get(ev.e);
      if (!need) {
        unknown++;
        continue;
      }
      for (const f of need) {
        if (ev[f] == null) throw bad(where() + ': a "' + ev.e + '" event needs "' + f + '"');
      }
      if (need.includes("d") && !whole(ev.d, 0, MAX_STEP)) throw bad(where() + ': "d" must be a whole number of steps');
      if (need.includes("x") && !cell(ev.x, ev.y)) throw bad(where() + ": cell is outside the layout");
      if (need.includes("c") && !whole(ev.c, 0, nc - 1)) throw bad(where() + ': "c" must be a cargo from 0 to ' + (nc - 1));
      if (ev.e === "drop" && ev.into !== "shelf" && ev.into !== "destination") {
        throw bad(where() + ': "into" must be "shelf" or "destination"');
      }
      if ((ev.e === "move" || ev.e === "straight" || ev.e === "turn") && ev.port != null && portCode(ev.port) < 0) {
        throw bad(where() + ': "port" must be N, E, S, W or null');
      }
      if (ev.e === "task") {
        if (typeof ev.task !== "string" || !TASK_NAME.test(ev.task)) throw bad(where() + ': "task" must be a task name such as GOTO_PICK');
        if (!(ev.x == null && ev.y == null) && !cell(ev.x, ev.y)) throw bad(where() + ": the task's cell is outside the layout");
        if (ev.replan != null && typeof ev.replan !== "boolean") throw bad(where() + ': "replan" must be true or false');
      }
    }
    return unknown;
  }

  /** Parses trace text and checks it; throws a TraceError that says what was wrong. */
  function parseTrace(text) {
    let t;
    try {
      t = JSON.parse(text);
    } catch (e) {
      throw new TraceError("not valid JSON (a truncated file?): " + e.message);
    }
    if (tooDeep(t)) throw new TraceError("nested too deeply: more than " + MAX_DEPTH + " levels of lists and objects");
    const unknown = checkTrace(t);
    return { trace: t, unknown };
  }

  // ------------------------------------------------------------------ replay

  // Effect kinds: what happens to the state at one step.
  const FX_MOVE = 0, FX_ROTATE = 1, FX_OP = 2, FX_WAIT = 3, FX_TASK = 4, FX_PICKED = 5, FX_DROPPED = 6;
  // Where a cargo is.
  const C_SHELF = 0, C_ROBOT = 1, C_DELIVERED = 2;

  /**
   * The replay of one trace: the start state plus every event, turned into effects sorted by the
   * step they take effect on (a pick's or drop's cargo effect at t + d - 1). `stateAt(s)` gives the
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
      this.nc = trace.cargo.length;
      this.nd = L.destinations.length;
      this.destIndex = new Map();
      L.destinations.forEach((d, k) => this.destIndex.set(d[1] * L.width + d[0], k));
      this.taskNames = [];
      this.taskCodes = new Map();
      this.buildEffects();
      this.buildSnapshots();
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
        delivered: 0, lastDelivery: 0, handovers: 0,
      };
      this.trace.robots.forEach((r, i) => {
        st.rx[i] = r.x; st.ry[i] = r.y;
        st.rport[i] = portCode(r.port);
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
            st.rx[r] = ev.x; st.ry[r] = ev.y;
            st.rport[r] = portCode(ev.port);
            this.startOp(st, r, ev);
            break;
          case FX_ROTATE:
            if (portCode(ev.port) >= 0) st.rport[r] = portCode(ev.port);
            this.startOp(st, r, ev);
            break;
          case FX_OP:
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
              st.ddelivered[di !== undefined ? di : this.trace.cargo[c].to]++;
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
      const perState = this.nr * 24 + this.nc * 6 + this.nd + 8;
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

    isWaiting(st, r) {
      return st.rwaitEnd[r] >= st.step && st.rwaitT[r] <= st.step;
    }
  }

  // ------------------------------------------------------------------ drawing

  /** The canvas, its zoom/pan transform (CSS px per cell, offset) and the drawing of a state. */
  class View {
    constructor(canvas) {
      this.canvas = canvas;
      this.ctx = canvas.getContext("2d");
      this.scale = 20;
      this.ox = 0;
      this.oy = 0;
      this.replay = null;
      this.base = null; // layout at one pixel per cell, for far zoomed-out views
      this.staticLayer = document.createElement("canvas");
      this.staticDirty = true;
      this.cssW = 1;
      this.cssH = 1;
      this.dpr = 1;
      this.fitted = true;
      this.resize();
    }

    setReplay(replay) {
      this.replay = replay;
      this.buildBase();
      this.fit();
    }

    resize() {
      const rect = this.canvas.getBoundingClientRect();
      this.dpr = window.devicePixelRatio || 1;
      this.cssW = Math.max(1, rect.width);
      this.cssH = Math.max(1, rect.height);
      const w = Math.round(this.cssW * this.dpr), h = Math.round(this.cssH * this.dpr);
      if (this.canvas.width !== w || this.canvas.height !== h) {
        this.canvas.width = w; this.canvas.height = h;
        this.staticLayer.width = w; this.staticLayer.height = h;
      }
      this.staticDirty = true;
    }

    /** Scales the warehouse to fit the canvas and centres it. */
    fit() {
      if (!this.replay) return;
      const pad = 12;
      const s = Math.min((this.cssW - 2 * pad) / this.replay.width, (this.cssH - 2 * pad) / this.replay.height);
      this.scale = Math.max(0.05, s);
      this.minScale = this.scale / 4;
      this.ox = (this.cssW - this.scale * this.replay.width) / 2;
      this.oy = (this.cssH - this.scale * this.replay.height) / 2;
      this.fitted = true;
      this.staticDirty = true;
    }

    /** Zooms by `factor` keeping the canvas point (px, py) still. */
    zoom(factor, px, py) {
      const s = Math.max(this.minScale || 0.05, Math.min(160, this.scale * factor));
      const f = s / this.scale;
      this.ox = px - (px - this.ox) * f;
      this.oy = py - (py - this.oy) * f;
      this.scale = s;
      this.fitted = false;
      this.clamp();
      this.staticDirty = true;
    }

    pan(dx, dy) {
      this.ox += dx; this.oy += dy;
      this.fitted = false;
      this.clamp();
      this.staticDirty = true;
    }

    /** Keeps part of the warehouse in view, so zooming or dragging cannot lose it. */
    clamp() {
      if (!this.replay) return;
      const w = this.replay.width * this.scale, h = this.replay.height * this.scale;
      const mx = Math.min(60, w / 2), my = Math.min(60, h / 2);
      this.ox = Math.min(this.cssW - mx, Math.max(mx - w, this.ox));
      this.oy = Math.min(this.cssH - my, Math.max(my - h, this.oy));
    }

    /** The canvas point (CSS px) at the centre of cell (x, y). */
    cellCenter(x, y) {
      return [this.ox + (x + 0.5) * this.scale, this.oy + (y + 0.5) * this.scale];
    }

    visibleRange() {
      const r = this.replay, s = this.scale;
      return [
        Math.max(0, Math.floor(-this.ox / s)), Math.max(0, Math.floor(-this.oy / s)),
        Math.min(r.width - 1, Math.ceil((this.cssW - this.ox) / s)),
        Math.min(r.height - 1, Math.ceil((this.cssH - this.oy) / s)),
      ];
    }

    /** The layout at one pixel per cell (used when cells are smaller than 3 px). */
    buildBase() {
      const r = this.replay, map = r.trace.layout.map;
      this.base = null;
      // A canvas side is at most 32,767 px in Chromium; a longer layout is drawn without it.
      if (r.width > 16384 || r.height > 16384) return;
      const c = document.createElement("canvas");
      c.width = r.width; c.height = r.height;
      const g = c.getContext("2d");
      const img = g.createImageData(r.width, r.height);
      const rgb = (hex) => [parseInt(hex.slice(1, 3), 16), parseInt(hex.slice(3, 5), 16), parseInt(hex.slice(5, 7), 16)];
      const col = {
        "-": rgb(COLORS.track), "|": rgb(COLORS.track), "+": rgb(COLORS.track),
        S: rgb(COLORS.shelf), s: rgb(COLORS.shelf), D: rgb(COLORS.dest), P: rgb(COLORS.parking),
      };
      const bg = rgb(COLORS.bg);
      for (let y = 0; y < r.height; y++) {
        const row = map[y];
        for (let x = 0; x < r.width; x++) {
          const v = col[row[x]] || bg, o = 4 * (y * r.width + x);
          img.data[o] = v[0]; img.data[o + 1] = v[1]; img.data[o + 2] = v[2]; img.data[o + 3] = 255;
        }
      }
      g.putImageData(img, 0, 0);
      this.base = c;
    }

    /** Draws tracks, turntables, shelves, destinations and parking (redrawn on zoom/pan). */
    drawStatic() {
      const g = this.staticLayer.getContext("2d");
      const r = this.replay, s = this.scale, map = r.trace.layout.map;
      g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
      g.fillStyle = "#e9e9e4";
      g.fillRect(0, 0, this.cssW, this.cssH);
      g.fillStyle = COLORS.bg;
      g.fillRect(this.ox, this.oy, r.width * s, r.height * s);
      if (s < 3) {
        g.imageSmoothingEnabled = false;
        if (this.base) g.drawImage(this.base, this.ox, this.oy, r.width * s, r.height * s);
        this.staticDirty = false;
        return;
      }
      const [x0, y0, x1, y1] = this.visibleRange();
      const tw = Math.max(1, s * 0.16);
      const at = (x, y) => (x >= 0 && y >= 0 && x < r.width && y < r.height ? map[y][x] : ".");
      const connH = (ch) => ch === "-" || ch === "+" || ch === "P";
      const connV = (ch) => ch === "|" || ch === "+" || ch === "P";
      g.textAlign = "center";
      g.textBaseline = "middle";
      for (let y = y0; y <= y1; y++) {
        const row = map[y];
        for (let x = x0; x <= x1; x++) {
          const ch = row[x];
          const px = this.ox + x * s, py = this.oy + y * s, cx = px + s / 2, cy = py + s / 2;
          switch (ch) {
            case "-":
              g.fillStyle = COLORS.track;
              g.fillRect(px - 0.5, cy - tw / 2, s + 1, tw);
              break;
            case "|":
              g.fillStyle = COLORS.track;
              g.fillRect(cx - tw / 2, py - 0.5, tw, s + 1);
              break;
            case "+":
            case "P": {
              if (ch === "P") {
                g.fillStyle = COLORS.parking;
                g.fillRect(px + 0.5, py + 0.5, s - 1, s - 1);
              }
              g.fillStyle = COLORS.track;
              if (connH(at(x - 1, y))) g.fillRect(px, cy - tw / 2, s / 2, tw);
              if (connH(at(x + 1, y))) g.fillRect(cx, cy - tw / 2, s / 2, tw);
              if (connV(at(x, y - 1))) g.fillRect(cx - tw / 2, py, tw, s / 2);
              if (connV(at(x, y + 1))) g.fillRect(cx - tw / 2, cy, tw, s / 2);
              if (ch === "+") {
                g.beginPath();
                g.arc(cx, cy, s * 0.36, 0, 2 * Math.PI);
                g.fill();
                if (s >= 6) {
                  g.fillStyle = COLORS.turntableHub;
                  g.beginPath();
                  g.arc(cx, cy, s * 0.2, 0, 2 * Math.PI);
                  g.fill();
                }
              } else if (s >= 16) {
                g.fillStyle = "#7d818b";
                g.font = Math.round(s * 0.26) + "px sans-serif";
                g.fillText("P", px + s * 0.2, py + s * 0.22);
              }
              break;
            }
            case "S":
            case "s":
              g.fillStyle = COLORS.shelf;
              g.fillRect(px + s * 0.05, py + s * 0.05, s * 0.9, s * 0.9);
              break;
            case "D": {
              g.fillStyle = COLORS.dest;
              g.fillRect(px + s * 0.05, py + s * 0.05, s * 0.9, s * 0.9);
              const k = r.destIndex.get(y * r.width + x);
              if (s >= 11 && k !== undefined) {
                g.fillStyle = "#fff";
                g.font = "bold " + Math.round(s * (k >= 9 ? 0.34 : 0.42)) + "px sans-serif";
                g.fillText("D" + (k + 1), cx, s >= 26 ? cy - s * 0.12 : cy);
              }
              break;
            }
            default:
              break;
          }
        }
      }
      this.staticDirty = false;
    }

    /** Draws the state: the static layer, then cargo, delivered counts and robots. */
    draw(st) {
      const g = this.ctx;
      g.setTransform(1, 0, 0, 1, 0, 0);
      if (!this.replay) {
        g.clearRect(0, 0, this.canvas.width, this.canvas.height);
        return;
      }
      if (this.staticDirty) this.drawStatic();
      g.drawImage(this.staticLayer, 0, 0);
      g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
      const r = this.replay, s = this.scale;
      const [x0, y0, x1, y1] = this.visibleRange();
      const cargo = r.trace.cargo;
      g.textAlign = "center";
      g.textBaseline = "middle";
      // Cargo on shelves: red with its destination number; a hand-over gets a white frame and corner.
      const inset = s >= 6 ? s * 0.16 : 0;
      const fontPx = Math.round(s * 0.42);
      if (s >= 12) g.font = "bold " + fontPx + "px sans-serif";
      for (let c = 0; c < r.nc; c++) {
        if (st.cstate[c] !== C_SHELF) continue;
        const x = st.cx[c], y = st.cy[c];
        if (x < x0 || x > x1 || y < y0 || y > y1) continue;
        const px = this.ox + x * s, py = this.oy + y * s;
        g.fillStyle = COLORS.cargo;
        g.fillRect(px + inset, py + inset, s - 2 * inset, s - 2 * inset);
        if (st.chand[c] > 0) {
          if (s >= 6) {
            g.strokeStyle = COLORS.handover;
            g.lineWidth = Math.max(1.5, s * 0.08);
            g.strokeRect(px + inset, py + inset, s - 2 * inset, s - 2 * inset);
            g.fillStyle = "#111";
            g.beginPath();
            g.moveTo(px + inset, py + inset);
            g.lineTo(px + inset + s * 0.28, py + inset);
            g.lineTo(px + inset, py + inset + s * 0.28);
            g.closePath();
            g.fill();
          } else {
            g.fillStyle = COLORS.handover;
            g.fillRect(px + s * 0.3, py + s * 0.3, s * 0.4, s * 0.4);
          }
        }
        if (s >= 12) {
          g.fillStyle = "#fff";
          g.fillText(String(cargo[c].to + 1), px + s / 2, py + s / 2 + 0.5);
        }
      }
      // Delivered cargo counted on each destination.
      if (s >= 26) {
        g.font = Math.round(s * 0.26) + "px sans-serif";
        g.fillStyle = "#fff";
        r.trace.layout.destinations.forEach((d, k) => {
          if (d[0] < x0 || d[0] > x1 || d[1] < y0 || d[1] > y1) return;
          const [cx, cy] = this.cellCenter(d[0], d[1]);
          g.fillText("\u00d7" + st.ddelivered[k], cx, cy + s * 0.24);
        });
      }
      // Robots: blue, pink with cargo, an orange ring while waiting, their id, the side they face.
      const rad = Math.max(2.5, s * 0.42);
      for (let i = 0; i < r.nr; i++) {
        const x = st.rx[i], y = st.ry[i];
        if (x < x0 - 1 || x > x1 + 1 || y < y0 - 1 || y > y1 + 1) continue;
        const [cx, cy] = this.cellCenter(x, y);
        const loaded = st.rload[i] >= 0;
        if (r.isWaiting(st, i)) {
          g.strokeStyle = COLORS.waiting;
          g.lineWidth = Math.max(2, s * 0.12);
          g.beginPath();
          g.arc(cx, cy, rad + g.lineWidth / 2, 0, 2 * Math.PI);
          g.stroke();
        }
        g.fillStyle = loaded ? COLORS.robotLoaded : COLORS.robot;
        g.beginPath();
        g.arc(cx, cy, rad, 0, 2 * Math.PI);
        g.fill();
        if (s >= 12 && st.rport[i] >= 0) {
          const a = [-Math.PI / 2, 0, Math.PI / 2, Math.PI][st.rport[i]];
          g.fillStyle = loaded ? "#5a0630" : "#fff";
          g.beginPath();
          g.arc(cx + Math.cos(a) * rad * 0.72, cy + Math.sin(a) * rad * 0.72, Math.max(1.5, s * 0.06), 0, 2 * Math.PI);
          g.fill();
        }
        if (s >= 14) {
          const label = "R" + (i + 1);
          g.font = "bold " + Math.round(s * (label.length > 3 ? 0.24 : 0.3)) + "px sans-serif";
          g.fillStyle = loaded ? "#3a0020" : "#fff";
          g.fillText(label, cx, cy + 0.5);
        }
        if (loaded && s >= 20) {
          // The carried cargo as a small red badge with its destination number.
          const b = s * 0.3, bx = cx + rad * 0.45, by = cy - rad - b * 0.25;
          g.fillStyle = COLORS.cargo;
          g.fillRect(bx, by, b, b);
          g.fillStyle = "#fff";
          g.font = "bold " + Math.round(b * 0.8) + "px sans-serif";
          g.fillText(String(cargo[st.rload[i]].to + 1), bx + b / 2, by + b / 2 + 0.5);
        }
      }
    }
  }

  // ------------------------------------------------------------------ the page

  const ui = {
    canvas: $("world"), placeholder: $("placeholder"), message: $("message"),
    layout: $("layout"), mapFile: $("map-file"), strategy: $("strategy"), robots: $("robots"),
    seed: $("seed"), run: $("run"), form: $("run-form"), traceFile: $("trace-file"),
    download: $("download"), play: $("btn-play"), speed: $("speed"), timeline: $("timeline"),
    stepValue: $("step-value"), stepMax: $("step-max"),
  };
  const view = new View(ui.canvas);
  const app = {
    replay: null, state: null, traceText: null, name: "run",
    playing: false, acc: 0, lastTime: 0, lastPanel: 0, panelDirty: true, dirty: true,
    layouts: [], uploaded: null, serverLimits: { max_robots: 200 },
  };

  /** Shows a message above the map (kind "error" or "info"); an empty text hides it. */
  function showMessage(text, kind) {
    ui.message.textContent = text || "";
    ui.message.className = kind || "error";
    ui.message.hidden = !text;
  }

  /** Loads a checked trace (and its text, for Download HTML) into the replay and the page. */
  function loadTrace(trace, text, unknown) {
    const replay = new Replay(trace);
    pause();
    app.replay = replay;
    app.state = replay.seek(null, 0);
    app.traceText = text;
    app.name = (trace.layout.name || "run") + "-seed" + trace.seed;
    view.setReplay(replay);
    ui.placeholder.hidden = true;
    ui.timeline.max = String(replay.maxStep);
    ui.timeline.value = "0";
    ui.stepMax.textContent = String(replay.maxStep);
    ui.download.disabled = false;
    buildPanel();
    app.dirty = app.panelDirty = true;
    if (unknown) showMessage("skipped " + unknown + " event(s) of a kind this viewer does not know", "info");
    if (isInt(trace.truncated_at)) {
      // docs/trace.md: the recorded part ends there; later steps do not show the run's state.
      showMessage("This trace stops at step " + trace.truncated_at + " of " + replay.maxStep +
        " (a trace holds at most 1,000,000 events): the steps after it do not show the run.", "info");
    }
    ui.canvas.dataset.loaded = "1";
  }

  /** Parses, checks and loads trace text; on failure shows what was wrong and keeps the old run. */
  function openTraceText(text, source) {
    let parsed;
    try {
      parsed = parseTrace(text);
    } catch (e) {
      if (!(e instanceof TraceError)) throw e;
      showMessage("Cannot open " + source + ": " + e.message, "error");
      return false;
    }
    showMessage("");
    loadTrace(parsed.trace, text, parsed.unknown);
    return true;
  }

  function seek(s) {
    if (!app.replay) return;
    app.state = app.replay.seek(app.state, s);
    app.dirty = app.panelDirty = true;
    if (app.state.step >= app.replay.maxStep && app.playing) pause();
  }

  function play() {
    if (!app.replay) return;
    if (app.state.step >= app.replay.maxStep) seek(0);
    app.playing = true;
    app.acc = 0;
    app.lastTime = performance.now();
    ui.play.replaceChildren(ICON_PAUSE);
    ui.play.setAttribute("aria-pressed", "true");
  }

  function pause() {
    app.playing = false;
    ui.play.replaceChildren(ICON_PLAY);
    ui.play.setAttribute("aria-pressed", "false");
    app.panelDirty = true;
  }

  // The play button's icons: the page's own play icon, and a copy of it drawn as a pause icon
  // (elements, not HTML strings: the page never parses HTML).
  const ICON_PLAY = ui.play.querySelector("svg");
  const ICON_PAUSE = ICON_PLAY.cloneNode(true);
  ICON_PAUSE.querySelector("path").setAttribute("d", "M3 2h4v12H3zM9 2h4v12H9z");
  const togglePlay = () => (app.playing ? pause() : play());

  /** Steps per second of the speed control ("max" plays the whole run in about 3 s). */
  function stepsPerSecond() {
    const v = ui.speed.value;
    if (v === "max") return Math.max(2000, (app.replay ? app.replay.maxStep : 0) / 3);
    return Number(v);
  }

  function changeSpeed(delta) {
    const i = Math.max(0, Math.min(ui.speed.options.length - 1, ui.speed.selectedIndex + delta));
    ui.speed.selectedIndex = i;
  }

  function frame(now) {
    if (app.playing && app.replay) {
      const dt = Math.min(0.25, (now - app.lastTime) / 1000);
      app.lastTime = now;
      app.acc += dt * stepsPerSecond();
      const n = Math.floor(app.acc);
      if (n > 0) {
        app.acc -= n;
        seek(app.state.step + n);
      }
    }
    if (app.dirty && app.replay) {
      view.draw(app.state);
      ui.canvas.dataset.step = String(app.state.step);
      ui.stepValue.textContent = String(app.state.step);
      ui.timeline.value = String(app.state.step);
      app.dirty = false;
    }
    if (app.panelDirty && app.replay && (!app.playing || now - app.lastPanel > 100)) {
      updatePanel();
      app.lastPanel = now;
      app.panelDirty = false;
    }
    requestAnimationFrame(frame);
  }

  // ---- side panel

  function fmtNum(v, digits) {
    return v.toLocaleString("en-US", { maximumFractionDigits: digits, minimumFractionDigits: digits, useGrouping: false });
  }

  function buildPanel() {
    const r = app.replay, t = r.trace;
    const tbody = document.querySelector("#robot-table tbody");
    tbody.textContent = "";
    app.rows = [];
    for (let i = 0; i < r.nr; i++) {
      const tr = document.createElement("tr");
      const cells = ["", "task", "", "num", "num"].map((cls) => {
        const td = tr.insertCell();
        if (cls) td.className = cls;
        return td;
      });
      const dot = document.createElement("i");
      dot.className = "dot";
      cells[0].append(dot, "R" + (i + 1));
      cells[0].title = t.robots[i].strategy || "";
      tbody.appendChild(tr);
      app.rows.push({ tr, dot, cells });
    }
    const params = $("params");
    params.textContent = "";
    const addRow = (k, v) => {
      const row = params.insertRow();
      const th = document.createElement("th");
      th.textContent = k;
      row.appendChild(th);
      row.insertCell().textContent = v;
    };
    const L = t.layout;
    addRow("layout", (L.name || "?") + " (" + L.width + " \u00d7 " + L.height + ")");
    addRow("seed", t.seed != null ? String(t.seed) : "\u2013");
    const strategies = [...new Set(t.robots.map((x) => x.strategy).filter(Boolean))];
    addRow("robots", r.nr + (strategies.length ? " (" + strategies.join(", ") + ")" : ""));
    addRow("cargo", String(r.nc));
    addRow("destinations", String(r.nd));
    const p = t.params || {};
    for (const k of Object.keys(p).sort()) addRow(k, String(p[k]));
    const res = t.result || {};
    $("stat-outcome").textContent = res.reason ? String(res.reason) : res.outcome ? String(res.outcome) : "\u2013";
  }

  function updatePanel() {
    const r = app.replay, st = app.state, m = r.metrics(st);
    $("stat-step").textContent = st.step + " / " + r.maxStep;
    $("delivered-value").textContent = st.delivered + "/" + r.nc;
    $("stat-ttotal").textContent = m.tTotal !== null ? String(m.tTotal) : st.step + " (running)";
    $("stat-tr").textContent = fmtNum(m.tr, 1);
    $("stat-eu").textContent = fmtNum(m.eu, 1);
    const cargo = r.trace.cargo;
    for (let i = 0; i < r.nr; i++) {
      const row = app.rows[i], c = row.cells;
      const waiting = r.isWaiting(st, i);
      row.tr.classList.toggle("waiting", waiting);
      row.dot.classList.toggle("loaded", st.rload[i] >= 0);
      let task = st.rtask[i] >= 0 ? r.taskNames[st.rtask[i]] : "\u2013";
      if (st.rtask[i] >= 0 && st.rtx[i] >= 0) task += " (" + st.rtx[i] + "," + st.rty[i] + ")";
      if (waiting) task += " \u00b7 waiting for (" + st.rwx[i] + "," + st.rwy[i] + ")";
      if (c[1].textContent !== task) c[1].textContent = task;
      const load = st.rload[i] >= 0 ? "C" + (st.rload[i] + 1) + "\u2192D" + (cargo[st.rload[i]].to + 1) : "\u2013";
      if (c[2].textContent !== load) c[2].textContent = load;
      c[3].textContent = String(st.rmoves[i]);
      c[4].textContent = String(st.rwaits[i]);
    }
  }

  // ---- form and server

  function robotsLimit() {
    let max = app.serverLimits.max_robots || 200;
    const lay = app.layouts.find((l) => l.name === ui.layout.value);
    if (lay && lay.parking) max = Math.min(max, lay.parking);
    return max;
  }

  function onLayoutChange() {
    const max = robotsLimit();
    ui.robots.max = String(max);
    if (Number(ui.robots.value) > max) ui.robots.value = String(max);
  }

  async function loadLayouts() {
    let info;
    try {
      const resp = await fetch("api/layouts");
      info = await resp.json();
      if (!resp.ok) throw new Error(info.error || resp.statusText);
    } catch (e) {
      showMessage("Cannot get the layout list from the server: " + e.message, "error");
      return;
    }
    app.layouts = info.layouts || [];
    app.serverLimits = info.limits || app.serverLimits;
    ui.layout.textContent = "";
    for (const l of app.layouts) {
      const o = document.createElement("option");
      o.value = l.name;
      o.textContent = l.name + " (" + l.width + "\u00d7" + l.height + ")";
      o.title = l.description || "";
      ui.layout.appendChild(o);
    }
    onLayoutChange();
    if (info.trace) {
      try {
        const resp = await fetch("api/trace");
        const text = await resp.text();
        if (!resp.ok) throw new Error(errorText(text, resp));
        openTraceText(text, info.trace_name || "the trace");
      } catch (e) {
        showMessage("Cannot load the trace from the server: " + e.message, "error");
      }
    }
  }

  function errorText(text, resp) {
    try {
      const j = JSON.parse(text);
      if (j && j.error) return String(j.error);
    } catch (e) {
      /* not JSON: fall through */
    }
    return resp.status + " " + resp.statusText;
  }

  async function runSimulation(ev) {
    ev.preventDefault();
    if (embedded || location.protocol === "file:") {
      showMessage("Running a simulation needs the server: start it with  shelfrelay view", "error");
      return;
    }
    const robots = Number(ui.robots.value), seed = Number(ui.seed.value);
    if (!Number.isInteger(robots) || robots < 1) {
      showMessage("Robots must be a whole number from 1", "error");
      return;
    }
    if (!Number.isInteger(seed) || seed < 0) {
      showMessage("Seed must be a whole number from 0", "error");
      return;
    }
    const body = { strategy: ui.strategy.value, robots, seed };
    if (ui.layout.value === "__upload__" && app.uploaded) {
      body.map = app.uploaded.text;
      body.fmt = app.uploaded.fmt;
      body.name = app.uploaded.name;
    } else {
      body.layout = ui.layout.value;
    }
    ui.run.disabled = true;
    showMessage("Running the simulation\u2026", "info");
    try {
      let resp;
      try {
        resp = await fetch("api/simulate", {
          method: "POST",
          headers: { "Content-Type": "application/json" },
          body: JSON.stringify(body),
        });
      } catch (e) {
        throw new Error("cannot reach the server (is shelfrelay view still running?)");
      }
      const text = await resp.text();
      if (!resp.ok) throw new Error(errorText(text, resp));
      if (openTraceText(text, "the simulation's trace")) {
        const res = app.replay.trace.result || {};
        if (res.finished === false) showMessage(res.reason ? "Run: " + res.reason : "The run did not finish (step budget used up)", "info");
        ui.canvas.focus();
      }
    } catch (e) {
      showMessage("Simulation failed: " + e.message, "error");
    } finally {
      ui.run.disabled = false;
    }
  }

  function readFile(file) {
    return new Promise((resolve, reject) => {
      const fr = new FileReader();
      fr.onload = () => resolve(String(fr.result));
      fr.onerror = () => reject(new Error("cannot read " + file.name));
      fr.readAsText(file);
    });
  }

  async function onMapFile() {
    const f = ui.mapFile.files[0];
    if (!f) return;
    if (f.size > MAX_UPLOAD) {
      showMessage("The map file " + f.name + " is too big (" + f.size + " bytes; the limit is " + MAX_UPLOAD + ")", "error");
      return;
    }
    try {
      const text = await readFile(f);
      const fmt = /\.toml$/i.test(f.name) ? "toml" : "map";
      app.uploaded = { text, fmt, name: f.name.replace(/\.[^.]*$/, "") || "uploaded" };
      let o = ui.layout.querySelector('option[value="__upload__"]');
      if (!o) {
        o = document.createElement("option");
        o.value = "__upload__";
        ui.layout.appendChild(o);
      }
      o.textContent = "file: " + f.name;
      ui.layout.value = "__upload__";
      onLayoutChange();
      showMessage("Using the layout of " + f.name + " (" + fmt + "); press Run", "info");
    } catch (e) {
      showMessage(e.message, "error");
    }
  }

  async function onTraceFile() {
    const f = ui.traceFile.files[0];
    if (!f) return;
    try {
      let text;
      try {
        // As the command line reads a trace: UTF-8, a byte order mark allowed, nothing replaced.
        text = new TextDecoder("utf-8", { fatal: true }).decode(await f.arrayBuffer());
      } catch (e) {
        throw new Error("it is not UTF-8 text (is it a trace?)");
      }
      openTraceText(text, f.name);
    } catch (e) {
      showMessage("Cannot open " + f.name + ": " + e.message, "error");
    }
    ui.traceFile.value = "";
  }

  // ---- Download HTML

  /** Text for a <script type="application/json"> element: '<' escaped so no tag can end early. */
  function traceForHtml(text) {
    return text.replace(/</g, "\\u003c");
  }

  /** One self-contained page playing `traceText`: the same rules as shelfrelay/viewer/export.py. */
  async function standaloneHtml(traceText) {
    const dataTag = '<script type="application/json" id="shelfrelay-trace">' + traceForHtml(traceText) + "</" + "script>";
    if (embedded) {
      const doc = new DOMParser().parseFromString(INITIAL_HTML, "text/html");
      doc.getElementById("shelfrelay-trace").textContent = traceForHtml(traceText);
      return "<!DOCTYPE html>\n" + doc.documentElement.outerHTML;
    }
    const get = async (path) => {
      const resp = await fetch(path);
      if (!resp.ok) throw new Error("cannot fetch " + path + " (" + resp.status + ")");
      return resp.text();
    };
    const [tpl, css, js] = await Promise.all([get("static/index.html"), get("static/style.css"), get("static/app.js")]);
    const parts = {
      '<link rel="stylesheet" href="static/style.css">': '<style id="sr-style">\n' + css.replace(/<\/style/gi, "<\\/style") + "\n</style>",
      "<!-- shelfrelay:trace -->": dataTag,
      '<script src="static/app.js"></script>': '<script id="sr-script">\n' + js.replace(/<\/script/gi, "<\\/script") + "\n</" + "script>",
    };
    let out = tpl;
    for (const [marker, repl] of Object.entries(parts)) {
      if (!out.includes(marker)) throw new Error("the page template has no " + marker);
      out = out.replace(marker, () => repl);
    }
    return out;
  }

  async function download() {
    if (!app.traceText) return;
    try {
      const html = await standaloneHtml(app.traceText);
      const url = URL.createObjectURL(new Blob([html], { type: "text/html" }));
      const a = document.createElement("a");
      a.href = url;
      a.download = "shelfrelay-" + app.name.replace(/[^\w.-]+/g, "_") + ".html";
      document.body.appendChild(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(url), 10000);
    } catch (e) {
      showMessage("Download HTML failed: " + e.message, "error");
    }
  }

  // ---- input: keys, wheel, drag

  function onKey(e) {
    const tag = e.target && e.target.tagName;
    if (tag === "INPUT" && e.target.type !== "range" || tag === "SELECT" || tag === "TEXTAREA") return;
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    const big = e.shiftKey ? 10 : 1;
    let handled = true;
    switch (e.key) {
      case " ": case "Spacebar": togglePlay(); break;
      case "ArrowRight": pause(); seek((app.state ? app.state.step : 0) + big); break;
      case "ArrowLeft": pause(); seek((app.state ? app.state.step : 0) - big); break;
      case "Home": pause(); seek(0); break;
      case "End": pause(); seek(Infinity); break;
      case "+": case "=": changeSpeed(1); break;
      case "-": case "_": changeSpeed(-1); break;
      case "f": case "F": view.fit(); app.dirty = true; break;
      default: handled = false;
    }
    if (handled) e.preventDefault();
  }

  function installInput() {
    ui.form.addEventListener("submit", runSimulation);
    ui.layout.addEventListener("change", onLayoutChange);
    ui.mapFile.addEventListener("change", onMapFile);
    ui.traceFile.addEventListener("change", onTraceFile);
    ui.download.addEventListener("click", download);
    ui.play.addEventListener("click", togglePlay);
    $("btn-start").addEventListener("click", () => { pause(); seek(0); });
    $("btn-end").addEventListener("click", () => { pause(); seek(Infinity); });
    $("btn-back").addEventListener("click", () => { pause(); seek(app.state.step - 1); });
    $("btn-fwd").addEventListener("click", () => { pause(); seek(app.state.step + 1); });
    $("btn-fit").addEventListener("click", () => { view.fit(); app.dirty = true; });
    ui.timeline.addEventListener("input", () => seek(Number(ui.timeline.value)));
    document.addEventListener("keydown", onKey);
    ui.canvas.addEventListener("wheel", (e) => {
      if (!app.replay) return;
      e.preventDefault();
      const rect = ui.canvas.getBoundingClientRect();
      const unit = e.deltaMode === 1 ? 33 : e.deltaMode === 2 ? 400 : 1;
      view.zoom(Math.pow(1.0015, -e.deltaY * unit), e.clientX - rect.left, e.clientY - rect.top);
      app.dirty = true;
    }, { passive: false });
    let drag = null;
    ui.canvas.addEventListener("pointerdown", (e) => {
      if (e.button !== 0) return;
      drag = { x: e.clientX, y: e.clientY, id: e.pointerId };
      ui.canvas.setPointerCapture(e.pointerId);
      ui.canvas.classList.add("dragging");
    });
    ui.canvas.addEventListener("pointermove", (e) => {
      if (!drag || e.pointerId !== drag.id) return;
      view.pan(e.clientX - drag.x, e.clientY - drag.y);
      drag.x = e.clientX; drag.y = e.clientY;
      app.dirty = true;
    });
    const endDrag = () => { drag = null; ui.canvas.classList.remove("dragging"); };
    ui.canvas.addEventListener("pointerup", endDrag);
    ui.canvas.addEventListener("pointercancel", endDrag);
    ui.canvas.addEventListener("dblclick", () => { view.fit(); app.dirty = true; });
    const refit = () => {
      view.resize();
      if (view.fitted) view.fit();
      app.dirty = true;
    };
    if (window.ResizeObserver) new ResizeObserver(refit).observe($("canvas-wrap"));
    else window.addEventListener("resize", refit);
  }

  // ---- the test / scripting API

  /** The state at `step` (default: the shown step) as plain data, with robots' pixel centres. */
  function stateAt(step) {
    const r = app.replay;
    if (!r) return null;
    const st = step === undefined || step === null ? app.state : r.seek(null, step);
    const m = r.metrics(st);
    return {
      step: st.step,
      maxStep: r.maxStep,
      delivered: st.delivered,
      total: r.nc,
      handovers: st.handovers,
      tTotal: m.tTotal,
      tr: m.tr,
      eu: m.eu,
      busy: m.busy,
      scale: view.scale,
      robots: Array.from({ length: r.nr }, (_, i) => {
        const [px, py] = view.cellCenter(st.rx[i], st.ry[i]);
        const b = r.busy(st, i);
        return {
          id: i, x: st.rx[i], y: st.ry[i], port: st.rport[i] >= 0 ? PORT_NAMES[st.rport[i]] : null,
          load: st.rload[i] >= 0 ? st.rload[i] : null, waiting: r.isWaiting(st, i),
          task: st.rtask[i] >= 0 ? r.taskNames[st.rtask[i]] : null,
          moves: st.rmoves[i], waits: st.rwaits[i], busy: b[0], busyEmpty: b[1], px, py,
        };
      }),
      cargo: Array.from({ length: r.nc }, (_, c) => ({
        id: c, where: ["shelf", "robot", "delivered"][st.cstate[c]], x: st.cx[c], y: st.cy[c],
        robot: st.crobot[c] >= 0 ? st.crobot[c] : null, handovers: st.chand[c],
      })),
    };
  }

  window.shelfrelay = {
    state: stateAt,
    seek: (s) => { pause(); seek(s); },
    play, pause,
    playing: () => app.playing,
    cellCenter: (x, y) => view.cellCenter(x, y),
    loaded: () => !!app.replay,
    standaloneHtml: () => (app.traceText ? standaloneHtml(app.traceText) : Promise.resolve(null)),
    /** null if the page would play trace `text`, else the message saying why not. */
    checkTraceText: (text) => {
      try {
        parseTrace(text);
        return null;
      } catch (e) {
        if (e instanceof TraceError) return e.message;
        throw e;
      }
    },
    /** What the loaded replay holds: effects, snapshots and the snapshot interval (in steps). */
    replayInfo: () => (app.replay ? { effects: app.replay.nfx, snapshots: app.replay.snapshots.length, interval: app.replay.interval } : null),
  };

  // ---- start

  window.addEventListener("error", (e) => showMessage("Viewer error: " + (e.message || e.error), "error"));
  window.addEventListener("unhandledrejection", (e) => showMessage("Viewer error: " + (e.reason && e.reason.message || e.reason), "error"));
  installInput();
  requestAnimationFrame(frame);
  if (embedded) {
    // No server behind an exported file: only replaying (and opening other trace files) works.
    ui.form.hidden = true;
    openTraceText(embedded.textContent, "the embedded trace");
  } else if (location.protocol === "file:") {
    ui.form.querySelectorAll("input, select, button").forEach((el) => { el.disabled = true; });
    showMessage("This page needs its server: run  shelfrelay view  (or open a file made by shelfrelay export-html). You can still open a trace file.", "info");
  } else {
    loadLayouts();
  }
})();
