/* shelfrelay viewer, part 1 of 4 (trace.js): checking a trace (docs/trace.md).
 *
 * checkTrace and parseTrace refuse what the page cannot read, saying what and where, by the same
 * rules as check_trace in shelfrelay/viewer/__init__.py; readStream reads a version 2 trace
 * (gzip-compressed lines) as it arrives, checking each event by the same rules. The viewer is four classic scripts that
 * share the object window.shelfrelay, loaded in this order: trace.js, replay.js, view.js, app.js
 * (static/index.html); `shelfrelay export-html` inlines them, in that order, into one script. No
 * build step and nothing loaded from the internet, so an exported page also works from file://.
 */
(function (sr) {
  "use strict";
  const TRACE_FORMAT = "shelfrelay-trace";
  const TRACE_VERSION = 1;
  // The streamed trace: gzip-compressed lines of JSON (docs/trace.md).
  const STREAM_VERSION = 2;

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
  // What a page reads of one streamed trace, as the command line's page reader does
  // (MAX_LINE, MAX_PAGE_EVENTS, MAX_RATIO in shelfrelay/viewer/__init__.py): a gzip bomb is
  // refused as it unpacks, before it fills the tab's memory.
  const MAX_LINE = 64000000;
  const MAX_PAGE_EVENTS = 100000000;
  const MAX_RATIO = 50, RATIO_FREE = 64000000;
  // Cargo ids are 32-bit in the core.
  const MAX_CARGO = 4294967296;
  const SEED_MAX = 18446744073709551615;
  const STRATEGIES = ["individual", "cooperative", "adaptive", "relay"];
  const MAX_LABEL = 4096;
  const MAP_ROW = /^[-|+<>^vSsDP. ]*$/;
  const TASK_NAME = /^[A-Z][A-Z0-9_]{0,39}$/;
  const PORTS = new Map([["N", 0], ["E", 1], ["S", 2], ["W", 3]]);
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
    // A run with arriving orders: cargo c appears on shelf (x, y) for destination `to`; no robot.
    ["arrive", ["c", "x", "y", "to"]],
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
    checkHeader(t, TRACE_VERSION);
    const check = eventChecker(t);
    const events = t.events;
    for (let i = 0; i < events.length; i++) check(events[i], i);
    return check.unknown();
  }

  /**
   * Checks everything of a trace but its events: of a version 1 trace, or the header line of a
   * version 2 one (`version` 2: no events or result, a table of event `kinds` instead).
   */
  function checkHeader(t, version) {
    const bad = (m) => new TraceError(m);
    const stream = version === STREAM_VERSION;
    if (!isObj(t)) {
      throw bad("not a shelfrelay trace: expected a JSON object, found " +
        (Array.isArray(t) ? "an array" : t === null ? "null" : typeof t));
    }
    if (t.format !== TRACE_FORMAT) {
      throw bad("not a shelfrelay trace: format is " + show(t.format) + ', expected "' + TRACE_FORMAT + '"');
    }
    if (t.version !== version) {
      throw bad("unsupported trace version " + show(t.version) + ": this viewer reads version 1 (one JSON object, .json) " +
        "and version 2 (gzip-compressed lines, .trace.gz), and this " + (stream ? "gzip-compressed" : "JSON") +
        " trace must be version " + version);
    }
    for (const k of ["layout", "robots", "cargo", stream ? "kinds" : "events"]) {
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
          " characters of the map legend (- | < > ^ v + S s D P . space), found " + show(row));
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
    for (const k of ["robots", "cargo", stream ? "kinds" : "events"]) {
      if (!Array.isArray(t[k])) throw bad('"' + k + '" is not a list');
    }
    if (stream) {
      t.kinds.forEach((kind, k) => {
        if (!Array.isArray(kind) || !kind.length || !kind.every((f) => typeof f === "string")) {
          throw bad("kinds[" + k + "] must be a list of strings (an event kind and its fields), found " + show(kind));
        }
        // A field may not stand for what every event has (its kind, step and robot), nor twice.
        const fields = kind.slice(1);
        if (fields.some((f, i) => f === "e" || f === "t" || f === "r" || fields.indexOf(f) !== i)) {
          throw bad("kinds[" + k + "] " + show(kind) + ": a field may not be named e, t or r, nor be given twice");
        }
      });
    }
    if (t.robots.length === 0) throw bad("the trace has no robots");
    t.robots.forEach((r, i) => {
      if (!isObj(r) || !cell(r.x, r.y)) throw bad("robots[" + i + "] has no start cell inside the layout: " + show(r));
      if (r.port != null && portCode(r.port) < 0) throw bad("robots[" + i + "].port must be N, E, S, W or null, found " + show(r.port));
      if (r.depot != null && typeof r.depot !== "boolean") throw bad("robots[" + i + "].depot must be true or false, found " + show(r.depot));
      // A built-in tag, or a strategy written in Python by its name (shown as text, never markup).
      if (r.strategy != null && !(typeof r.strategy === "string" && r.strategy.length >= 1 && r.strategy.length <= MAX_LABEL)) {
        throw bad("robots[" + i + "].strategy must be a strategy's name (" + STRATEGIES.join(", ") +
          ", or a Python strategy's, at most " + MAX_LABEL + " characters), found " + show(r.strategy));
      }
    });
    const nd = L.destinations.length;
    t.cargo.forEach((c, i) => {
      if (!isObj(c) || !cell(c.x, c.y) || !whole(c.to, 0, nd - 1)) {
        throw bad("cargo[" + i + "] needs a shelf cell x, y and a destination 'to' from 0 to " + (nd - 1) + ": " + show(c));
      }
    });
  }

  /**
   * A function check(ev, i) that checks event i of a trace whose header is checked (robots, cargo
   * and cells of that trace; events in step order), with check.unknown() the number of events of
   * kinds this viewer does not know (skipped), so far.
   */
  function eventChecker(t) {
    const bad = (m) => new TraceError(m);
    const w = t.layout.width, h = t.layout.height;
    const cell = (x, y) => whole(x, 0, w - 1) && whole(y, 0, h - 1);
    const nr = t.robots.length, nd = t.layout.destinations.length;
    // Cargo that arrive during the run (an `arrive` event each, orders over time) follow the
    // initial ones: a cargo exists once it has arrived.
    let nc = t.cargo.length;
    let last = 1, unknown = 0;
    function check(ev, i) {
      const where = () => "event " + i + " " + show(ev);
      if (!isObj(ev)) throw bad(where() + " is not an object");
      if (!whole(ev.t, 1, MAX_STEP)) throw bad(where() + ': "t" must be a step from 1 to ' + MAX_STEP);
      if (ev.e !== "arrive" && !whole(ev.r, 0, nr - 1)) throw bad(where() + ': "r" must be a robot from 0 to ' + (nr - 1));
      if (ev.t < last) throw bad(where() + " is out of order: step " + ev.t + " after step " + last);
      last = ev.t;
      if (typeof ev.e !== "string") throw bad(where() + ': "e" (the event kind) must be a string');
      const need = EVENT_FIELDS.get(ev.e);
      if (!need) {
        unknown++;
        return false;
      }
      for (const f of need) {
        if (ev[f] == null) throw bad(where() + ': a "' + ev.e + '" event needs "' + f + '"');
      }
      if (need.includes("d") && !whole(ev.d, 0, MAX_STEP)) throw bad(where() + ': "d" must be a whole number of steps');
      if (need.includes("x") && !cell(ev.x, ev.y)) throw bad(where() + ": cell is outside the layout");
      if (ev.e === "arrive") {
        if (!whole(ev.c, nc, MAX_CARGO - 1)) throw bad(where() + ': "c" must be a new cargo from ' + nc + " to " + (MAX_CARGO - 1));
        nc = ev.c + 1;
      }
      if (need.includes("c") && !whole(ev.c, 0, nc - 1)) throw bad(where() + ': "c" must be a cargo from 0 to ' + (nc - 1));
      if (ev.e === "arrive" && !whole(ev.to, 0, nd - 1)) throw bad(where() + ': "to" must be a destination from 0 to ' + (nd - 1));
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
      return true;
    }
    check.unknown = () => unknown;
    return check;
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

  /** Whether bytes begin as a gzip file does (a version 2 trace). */
  const isGzip = (bytes) => bytes.length >= 2 && bytes[0] === 0x1f && bytes[1] === 0x8b;

  /**
   * Reads a version 2 trace from `stream` (a ReadableStream of its gzip bytes) as it arrives:
   * `sink.header(h)` with the checked header line, then `sink.event(ev, i)` for each checked event
   * of a kind this viewer knows (as version 1 writes it: {e, t, r, fields...}, decoded by the
   * header's kinds), `sink.progress(n, t)` after each piece read (events so far, the last step),
   * and `sink.end(last)` with the last line ({result, events}). Resolves to the number of skipped
   * events of unknown kinds; rejects with a TraceError saying what was wrong (a file cut off
   * before its last line, a line that is not JSON, an event against the rules). `packed` is the
   * compressed size when it is known (a file): text past MAX_RATIO times it is taken for a gzip
   * bomb; lines and events are bounded whatever the source.
   */
  async function readStream(stream, sink, packed) {
    let text;
    try {
      text = stream.pipeThrough(new DecompressionStream("gzip")).pipeThrough(new TextDecoderStream("utf-8", { fatal: true }));
    } catch (e) {
      throw new TraceError("this browser cannot read gzip-compressed traces (no DecompressionStream): " + e.message);
    }
    const reader = text.getReader();
    let rest = "", head = null, kinds = null, check = null, n = 0, line = 0, t = 0, ended = null, unpacked = 0;
    const handle = (block) => {
      let items;
      try {
        items = JSON.parse("[" + block.replace(/\n/g, ",") + "]");
      } catch (e) {
        throw new TraceError("line " + (line + 1) + " or one of the " + block.split("\n").length + " after it is not valid JSON: " + e.message);
      }
      for (const a of items) {
        line++;
        if (ended) throw new TraceError("line " + line + " comes after the last line (the result)");
        if (!head) {
          if (tooDeep(a)) throw new TraceError("the header line is nested too deeply");
          checkHeader(a, STREAM_VERSION);
          head = a;
          kinds = a.kinds.map((k) => [k[0], k.slice(1)]);
          check = eventChecker(a);
          sink.header(a);
          continue;
        }
        if (!Array.isArray(a)) {
          if (!isObj(a) || !has(a, "result")) throw new TraceError("line " + line + ": an object line must be the last one, with the result");
          if (a.events !== n) throw new TraceError("the last line says " + show(a.events) + " events, the trace holds " + n);
          ended = a;
          continue;
        }
        if (a.length < 3 || !whole(a[0], 0, kinds.length - 1) || !whole(a[1], 0, MAX_STEP)) {
          throw new TraceError("line " + line + " " + show(a) + ": an event line is [kind, steps since the event before, robot, ...] with a kind from 0 to " + (kinds.length - 1));
        }
        t += a[1];
        const [name, fields] = kinds[a[0]];
        const ev = { e: name, t, r: a[2] };
        for (let f = 0; f < fields.length && f + 3 < a.length; f++) ev[fields[f]] = a[f + 3];
        if (check(ev, n)) sink.event(ev, n);
        n++;
        if (n > MAX_PAGE_EVENTS) throw new TraceError("it holds more than " + MAX_PAGE_EVENTS + " events, more than a page reads");
      }
    };
    try {
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        unpacked += value.length;
        if (packed > 0 && unpacked > RATIO_FREE && unpacked > MAX_RATIO * packed) {
          throw new TraceError("it unpacks to more than " + MAX_RATIO + " times its " + packed + " bytes (a real trace is about 5 times): not read further, it looks like a gzip bomb");
        }
        // Only the new piece is searched for the last line break, so a long line costs its
        // length once, not once per piece.
        const cut = value.lastIndexOf("\n");
        if (cut < 0) {
          rest += value;
          if (rest.length > MAX_LINE) throw new TraceError("line " + (line + 1) + " is longer than " + MAX_LINE + " characters (is it a trace?)");
          continue;
        }
        const block = rest + value.slice(0, cut);
        rest = value.slice(cut + 1);
        if (block) handle(block);
        if (sink.progress) sink.progress(n, t);
      }
    } catch (e) {
      if (e instanceof TraceError) throw e;
      throw new TraceError("cannot read the gzip-compressed trace (cut off or damaged?): " + (e && e.message || e));
    }
    if (!head) throw new TraceError("the trace is empty: no header line");
    if (!ended || rest.trim()) {
      throw new TraceError("the trace ends after " + n + " events (step " + t + ") without its last line: it was cut off " +
        "while it was written; run the simulation again");
    }
    sink.end(ended);
    return check.unknown();
  }

  sr.trace = {
    TraceError, checkTrace, checkHeader, eventChecker, parseTrace, readStream, isGzip, isInt, portCode, PORT_NAMES,
  };
})(window.shelfrelay = window.shelfrelay || {});
