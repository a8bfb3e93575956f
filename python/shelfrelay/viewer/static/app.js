/* shelfrelay viewer, part 4 of 4 (app.js): the page.
 *
 * Its parts live in panels.js (the side panel, the followed robot, the hover tip), form.js (the
 * form and the server) and controls.js (Download HTML, keys and mouse); this file holds the
 * page's state, opening and playing a trace, and the test API, and starts them.
 *
 * The form (run a simulation on the server with any strategy, a mixed fleet and model
 * parameters; open a map or a trace file, which the form then follows), the playback controls
 * (smooth motion between steps), the side panel (the run's state and outcome at the step shown,
 * the robots, the followed robot), hovering a cell, Download HTML, keys and mouse, and the small
 * API the tests use (added to window.shelfrelay). It needs trace.js, replay.js and view.js loaded
 * before it.
 */
(function (sr) {
  "use strict";

  const { TraceError, parseTrace, readStream, isGzip, isInt, PORT_NAMES } = sr.trace;
  const { Replay, C_SHELF } = sr.replay;
  const { View } = sr.view;

  const MAX_UPLOAD = 1000000;

  const $ = (id) => document.getElementById(id);

  // The server's token (shelfrelay view opens the page at ?token=...): sent with every API call
  // as a header, never written into the page.
  const TOKEN = new URLSearchParams(location.search).get("token") || "";
  const api = (path, opts = {}) =>
    fetch(path, { ...opts, headers: { ...(opts.headers || {}), "X-Shelfrelay-Token": TOKEN } });

  // An exported page (see export.py) carries its trace in this element.
  const embedded = document.getElementById("shelfrelay-trace");
  // Captured before anything changes the document: an exported page downloads a copy of itself
  // (with the trace left out here, put back in when the copy is made).
  const INITIAL_HTML = embedded ? (() => {
    const clone = document.documentElement.cloneNode(true);
    clone.querySelector("#shelfrelay-trace").textContent = "";
    return "<!DOCTYPE html>\n" + clone.outerHTML;
  })() : null;

  const ui = {
    canvas: $("world"), placeholder: $("placeholder"), message: $("message"),
    layout: $("layout"), mapFile: $("map-file"), strategy: $("strategy"), robots: $("robots"),
    seed: $("seed"), run: $("run"), form: $("run-form"), traceFile: $("trace-file"),
    download: $("download"), play: $("btn-play"), speed: $("speed"), timeline: $("timeline"),
    stepValue: $("step-value"), stepMax: $("step-max"), fleet: $("fleet"), fleetLabel: $("fleet-label"),
    paramGrid: $("param-grid"), paramCount: $("param-count"), tip: $("hover-tip"),
    detail: $("robot-detail"), follow: $("sel-follow"),
  };
  const view = new View(ui.canvas);
  /**
   * The page's add-ons (heatmap.js, charts.js, ...: loaded before this script, each pushed onto
   * `shelfrelay.addons`): `init(api)` once, then `replay(replay)` for each run shown, `tick(now)`
   * every animation frame (incremental work), `drawn(state, tau)` after each frame is drawn.
   */
  const addons = sr.addons || [];
  const hook = (name, ...args) => {
    for (const a of addons) {
      if (!a[name]) continue;
      try {
        a[name](...args);
      } catch (e) {
        // One add-on's failure must not stop the page (the frame loop goes on).
        console.error(e);
        showMessage("Viewer error (" + name + "): " + (e && e.message), "error");
      }
    }
  };
  const app = {
    // traceData: what Download HTML embeds: {text} (version 1) or {gzip: [chunks]} (version 2).
    replay: null, state: null, traceData: null, name: "run", loading: 0,
    playing: false, acc: 0, lastTime: 0, lastPanel: 0, panelDirty: true, dirty: true,
    layouts: [], uploaded: null, serverLimits: { max_robots: 200 }, params: [],
    // The time shown: the state's step, or up to one step before it while playing (the
    // robots' operations are drawn that far along).
    tau: 0,
    selected: -1, path: null, hover: null,
  };

  /** Shows a message above the map (kind "error" or "info"); an empty text hides it. */
  function showMessage(text, kind) {
    ui.message.textContent = text || "";
    ui.message.className = kind || "error";
    ui.message.hidden = !text;
  }

  /** Shows a replay (complete or still loading) in the page; `data` is kept for Download HTML. */
  function startReplay(replay, data) {
    pause();
    app.replay = replay;
    app.state = replay.seek(null, 0);
    app.tau = 0;
    app.selected = -1;
    app.path = null;
    hideTip();
    app.traceData = data;
    const trace = replay.trace;
    app.name = (trace.layout.name || "run") + "-seed" + trace.seed;
    view.setReplay(replay);
    ui.placeholder.hidden = true;
    ui.timeline.value = "0";
    updateLimit();
    ui.download.disabled = !replay.complete;
    buildPanel();
    setFormFromTrace(trace);
    app.dirty = app.panelDirty = true;
    ui.canvas.dataset.loaded = "1";
    hook("replay", replay);
  }

  /** The timeline's end: the run's last step, or while it loads the last step read. */
  function updateLimit() {
    const limit = String(app.replay.limit());
    if (ui.timeline.max !== limit) ui.timeline.max = limit;
    if (ui.stepMax.textContent !== limit) ui.stepMax.textContent = limit;
  }

  /** Loads a checked version 1 trace (and its text, for Download HTML) into the page. */
  function loadTrace(trace, text, unknown) {
    const replay = Replay.fromTrace(trace);
    startReplay(replay, { text });
    if (unknown) showMessage("skipped " + unknown + " event(s) of a kind this viewer does not know", "info");
    if (isInt(trace.truncated_at)) {
      // docs/trace.md: the recorded part ends there; later steps do not show the run's state.
      showMessage("This trace stops at step " + trace.truncated_at + " of " + replay.maxStep +
        " (a .json trace holds at most 1,000,000 events): the steps after it do not show the run. " +
        "Write the whole run as a .trace.gz: shelfrelay run ... --trace FILE.trace.gz", "info");
    }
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

  /**
   * Reads a version 2 trace from `stream` (its gzip bytes) as they arrive, showing the run from
   * its header on: the first frame is drawn before the rest is read, and the timeline grows as
   * steps come in. `what` says what is read ("Loading" a file, "Simulating" a run of the form).
   * Resolves to the replay once the trace is complete, or null (an error shown, or a newer load).
   * `packed`, when known (a file), is its compressed size: text past 50 times that is refused.
   */
  async function openStream(stream, source, what, packed) {
    const token = ++app.loading;
    const chunks = [];
    const [forReplay, forKeeping] = stream.tee();
    const keeping = (async () => {
      const reader = forKeeping.getReader();
      for (;;) {
        const { value, done } = await reader.read();
        if (done || token !== app.loading) return;
        chunks.push(value);
      }
    })();
    let replay = null, shown = 0;
    const started = performance.now();
    const stale = () => token !== app.loading;
    const sink = {
      header(h) {
        if (stale()) throw new TraceError("superseded");
        replay = new Replay(h);
        startReplay(replay, null);
        showMessage(what + " " + source + "\u2026", "info");
      },
      event(ev) {
        replay.addEvent(ev);
      },
      progress(n, t) {
        if (stale()) throw new TraceError("superseded");
        const now = performance.now();
        if (now - shown < 150) return;
        shown = now;
        updateLimit();
        app.panelDirty = true;
        const secs = ((now - started) / 1000).toFixed(0);
        const budget = replay.trace.params && isInt(replay.trace.params.max_steps) ? " (its budget: " + replay.trace.params.max_steps + " steps)" : "";
        showMessage(what + " " + source + ": step " + t + budget + ", " + n.toLocaleString("en-US") + " events, " + secs + " s so far\u2026", "info");
      },
      end(last) {
        replay.finish(last.result);
      },
    };
    let unknown = 0;
    try {
      unknown = await readStream(forReplay, sink, packed);
    } catch (e) {
      if (stale()) return null;
      if (!(e instanceof TraceError)) throw e;
      showMessage("Cannot open " + source + ": " + e.message + (replay ? " (showing the " + replay.limit() + " steps read)" : ""), "error");
      if (replay) updateLimit();
      return null;
    }
    await keeping;
    if (stale()) return null;
    app.traceData = { gzip: chunks };
    ui.download.disabled = false;
    updateLimit();
    app.dirty = app.panelDirty = true;
    showMessage(unknown ? "skipped " + unknown + " event(s) of a kind this viewer does not know" : "", "info");
    return replay;
  }

  /** Opens trace bytes of either version (a file, the server's trace): by their first bytes. */
  async function openTraceBlob(blob, source) {
    const head = new Uint8Array(await blob.slice(0, 2).arrayBuffer());
    if (isGzip(head)) return openStream(blob.stream(), source, "Loading", blob.size);
    let text;
    try {
      // As the command line reads a trace: UTF-8, a byte order mark allowed, nothing replaced.
      text = new TextDecoder("utf-8", { fatal: true }).decode(await blob.arrayBuffer());
    } catch (e) {
      showMessage("Cannot open " + source + ": it is not UTF-8 text (is it a trace?)", "error");
      return null;
    }
    app.loading++;
    return openTraceText(text, source) ? app.replay : null;
  }

  /** Shows step s (clamped to the run; Infinity is the last step). */
  function seek(s) {
    if (!app.replay) return;
    app.state = app.replay.seek(app.state, s);
    app.tau = app.state.step;
    app.dirty = app.panelDirty = true;
    if (app.state.step >= app.replay.limit() && app.playing && app.replay.complete) pause();
  }

  function play() {
    if (!app.replay) return;
    if (app.replay.complete && app.state.step >= app.replay.maxStep) seek(0);
    app.playing = true;
    app.tau = app.state.step;
    app.lastTime = performance.now();
    ui.play.replaceChildren(ICON_PAUSE);
    ui.play.setAttribute("aria-pressed", "true");
  }

  function pause() {
    if (app.playing) app.dirty = true;
    app.playing = false;
    if (app.state) app.tau = app.state.step;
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

  /** The followed robot's next cells (cached per step). */
  function followedPath() {
    const r = app.replay, st = app.state, i = app.selected;
    if (i < 0) return [];
    if (!app.path || app.path.step !== st.step || app.path.robot !== i) {
      app.path = { step: st.step, robot: i, cells: r.upcomingCells(st, i, 2000) };
    }
    return app.path.cells;
  }

  function frame(now) {
    if (app.playing && app.replay) {
      // Time runs continuously; the state shown is the step being done (ceil of the time), and
      // each robot's operation is drawn as far along as the time is (Replay.pose).
      const dt = Math.min(0.25, (now - app.lastTime) / 1000);
      app.lastTime = now;
      const max = app.replay.limit();
      const tau = Math.min(max, app.tau + dt * stepsPerSecond());
      const target = Math.ceil(tau - 1e-9);
      if (target !== app.state.step) {
        app.state = app.replay.seek(app.state, target);
        app.panelDirty = true;
      }
      app.tau = tau;
      app.dirty = true;
      if (tau >= max && app.replay.complete) pause();
    }
    if (app.dirty && app.replay) {
      const sel = app.selected;
      if (sel >= 0 && ui.follow.checked && !app.state.rdepot[sel]) {
        const p = app.replay.pose(app.state, sel, app.tau);
        view.keepInView(p.x, p.y);
      }
      view.draw(app.state, { tau: app.tau, selected: sel, path: followedPath() });
      hook("drawn", app.state, app.tau);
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
    hook("tick", now);
    requestAnimationFrame(frame);
  }

  // ---- the page's parts: panels.js, form.js, controls.js (loaded before this file) get what
  // they use of it in `ctx`, and give their functions back (to this file and to each other).

  const ctx = {
    $, C_SHELF, INITIAL_HTML, MAX_UPLOAD, PORT_NAMES, api, app, changeSpeed, embedded, followedPath,
    isInt, openStream, openTraceBlob, openTraceText, pause, seek, showMessage, togglePlay, ui, view,
  };
  const panelsPart = sr.appPanels(ctx);
  const formPart = sr.appForm(ctx);
  const controlsPart = sr.appControls(ctx);
  Object.assign(ctx, panelsPart, formPart, controlsPart);
  const { buildPanel, describeCell, hideTip, select, updatePanel } = panelsPart;
  const { errorText, formBody, loadLayouts, setFormFromTrace } = formPart;
  const { download, installInput, standaloneHtml } = controlsPart;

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
      arrived: st.arrived,
      handovers: st.handovers,
      tTotal: m.tTotal,
      tr: m.tr,
      eu: m.eu,
      busy: m.busy,
      scale: view.scale,
      outcome: r.outcomeAt(st),
      tau: st === app.state ? app.tau : st.step,
      selected: app.selected,
      robots: Array.from({ length: r.nr }, (_, i) => {
        // Where it is drawn: its cell, or part of the way there while an operation runs.
        const pose = r.pose(st, i, st === app.state ? app.tau : st.step);
        const [px, py] = view.cellCenter(pose.x, pose.y);
        const b = r.busy(st, i);
        return {
          id: i, x: st.rx[i], y: st.ry[i], port: st.rport[i] >= 0 ? PORT_NAMES[st.rport[i]] : null,
          load: st.rload[i] >= 0 ? st.rload[i] : null, waiting: r.isWaiting(st, i),
          task: st.rtask[i] >= 0 ? r.taskNames[st.rtask[i]] : null,
          moves: st.rmoves[i], waits: st.rwaits[i], busy: b[0], busyEmpty: b[1], px, py,
          drawnX: pose.x, drawnY: pose.y, angle: pose.angle, depot: !!st.rdepot[i],
        };
      }),
      cargo: Array.from({ length: r.nc }, (_, c) => ({
        id: c, where: ["shelf", "robot", "delivered", "pending"][c < st.cstate.length ? st.cstate[c] : 3], x: st.cx[c], y: st.cy[c],
        robot: st.crobot[c] >= 0 ? st.crobot[c] : null, handovers: st.chand[c],
      })),
    };
  }

  Object.assign(sr, {
    state: stateAt,
    seek: (s) => { pause(); seek(s); },
    /** Shows time `tau` (paused): the state of step ceil(tau), operations drawn that far along. */
    seekTime: (tau) => {
      pause();
      seek(Math.ceil(tau));
      if (app.replay) app.tau = Math.max(app.state.step - 1, Math.min(app.state.step, tau));
    },
    play, pause,
    playing: () => app.playing,
    cellCenter: (x, y) => view.cellCenter(x, y),
    /** Follows robot i (-1: none), as a click on it does. */
    select: (i) => select(i),
    /** What the pointer over cell (x, y) is told (the hover text's lines). */
    describeCell: (x, y) => (app.replay ? describeCell(x, y) : null),
    /** The followed robot's next cells and its last n tasks at the shown step. */
    followed: (n) => (app.replay && app.selected >= 0 ? {
      robot: app.selected, path: followedPath(),
      history: app.replay.taskHistory(app.state, app.selected, n || 12).map((ev) => ({ t: ev.t, task: ev.task, x: ev.x, y: ev.y })),
    } : null),
    /** Where the depot is drawn (a cell beside the entrance), or null. */
    depotCell: () => view.depotCell(),
    loaded: () => !!app.replay,
    standaloneHtml: () => (app.traceData ? standaloneHtml(app.traceData) : Promise.resolve(null)),
    /** Whether the loaded trace is complete (a version 2 trace still loading is not). */
    complete: () => !!(app.replay && app.replay.complete),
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
    /** The page's verdict on the lines of a version 2 trace (gzip-compressed here, read as a
     * .trace.gz is): null if it reads them, else the message (tests/stream_corpus.py). */
    checkStreamText: async (text) => {
      const gz = new Blob([text]).stream().pipeThrough(new CompressionStream("gzip"));
      try {
        await readStream(gz, { header() {}, event() {}, end() {} });
        return null;
      } catch (e) {
        if (e instanceof TraceError) return e.message;
        throw e;
      }
    },
    /** Robots by what they did in step `s` (see Replay.stateCounts), for each step of `steps`. */
    stateCountsAt: (steps) => steps.map((s) => app.replay.stateCounts(app.replay.seek(null, s))),
    /** What the loaded replay holds: effects, snapshots and the snapshot interval (in steps). */
    replayInfo: () => (app.replay ? {
      effects: app.replay.nfx, events: app.replay.ne, snapshots: app.replay.snapshots.length,
      interval: app.replay.interval, bytes: app.replay.bytes(), complete: app.replay.complete,
    } : null),
    /** Robot r's events as the loaded replay holds them (as version 1 writes them), for tests. */
    events: () => (app.replay ? Array.from({ length: app.replay.ne }, (_, i) => app.replay.event(i)) : null),
  });

  // ---- start

  window.addEventListener("error", (e) => showMessage("Viewer error: " + (e.message || e.error), "error"));
  window.addEventListener("unhandledrejection", (e) => showMessage("Viewer error: " + (e.reason && e.reason.message || e.reason), "error"));
  installInput();
  hook("init", {
    app, view, ui, showMessage, pause, play, select, updateLimit, errorText, embedded,
    /** fetch() for the server's /api/ (with the token). */
    apiFetch: api,
    /** Shows step s (paused). */
    seek: (s) => { pause(); seek(s); },
    redraw: () => { app.dirty = app.panelDirty = true; },
    formBody,
    /** Shows a complete replay read elsewhere (`data`: what Download HTML embeds). */
    show: (replay, data) => {
      app.loading++;
      startReplay(replay, data);
      ui.download.disabled = !replay.complete;
      updateLimit();
    },
  });
  requestAnimationFrame(frame);
  if (embedded) {
    // No server behind an exported file: only replaying (and opening other trace files) works.
    ui.form.hidden = true;
    if (embedded.dataset.encoding === "gzip-base64") {
      const bin = atob(embedded.textContent.trim()), bytes = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
      openStream(new Blob([bytes]).stream(), "the embedded trace", "Loading");
    } else {
      openTraceText(embedded.textContent, "the embedded trace");
    }
  } else if (location.protocol === "file:") {
    ui.form.querySelectorAll("input, select, button").forEach((el) => { el.disabled = true; });
    showMessage("This page needs its server: run  shelfrelay view  (or open a file made by shelfrelay export-html). You can still open a trace file.", "info");
  } else {
    loadLayouts();
  }
})(window.shelfrelay = window.shelfrelay || {});
