/* shelfrelay viewer, part 4 of 4 (app.js): the page.
 *
 * The form (run a simulation on the server, open a map or a trace file), the playback controls,
 * the side panel, Download HTML, keys and mouse, and the small API the tests use (added to
 * window.shelfrelay). It needs trace.js, replay.js and view.js loaded before it.
 */
(function (sr) {
  "use strict";

  const { TraceError, parseTrace, isInt, PORT_NAMES } = sr.trace;
  const { Replay } = sr.replay;
  const { View } = sr.view;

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
    // The page's scripts in their order, each on its own line of the template (static/index.html).
    const srcs = Array.from(document.querySelectorAll("script[src]"), (el) => el.getAttribute("src"));
    const [tpl, css, ...scripts] = await Promise.all([get("static/index.html"), get("static/style.css"), ...srcs.map(get)]);
    const js = scripts.join("\n");
    const parts = {
      '<link rel="stylesheet" href="static/style.css">': '<style id="sr-style">\n' + css.replace(/<\/style/gi, "<\\/style") + "\n</style>",
      "<!-- shelfrelay:trace -->": dataTag,
      [srcs.map((src) => '<script src="' + src + '"></script>').join("\n")]:
        '<script id="sr-script">\n' + js.replace(/<\/script/gi, "<\\/script") + "\n</" + "script>",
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

  Object.assign(sr, {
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
  });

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
})(window.shelfrelay = window.shelfrelay || {});
