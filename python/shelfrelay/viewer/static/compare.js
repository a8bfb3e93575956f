/* shelfrelay viewer add-on (compare.js): two runs side by side on one clock.
 *
 * *Compare* runs the form's run (A) and a second one (B: the same layout, robots and seed with
 * another strategy and/or other parameters), or compares the run shown with a second trace file
 * of the same layout. The map then shows both, A on the left and B on the right, at the same
 * step, zoom and pan; play, the timeline, the charts and the heatmap follow the left one, which
 * is the longer run (so the clock reaches both ends; the shorter stays at its last step once it
 * is over). The panel's *Comparison* table gives both runs' metrics at the step shown and their
 * results (RunResult: steps, outcome, T_total, TR, TRtotal, %EU, delivered, waits, handovers).
 */
(function (sr) {
  "use strict";

  const { TraceError, parseTrace, readStream, isGzip } = sr.trace;
  const { Replay } = sr.replay;
  const { View } = sr.view;

  let api = null, cmp = null, viewB = null, stateB = null;
  const $ = (id) => document.getElementById(id);

  /** A name for a run: its strategies (the fleet's pattern) and parameters other than `other`'s. */
  function runName(trace, other) {
    const tags = trace.robots.map((x) => x.strategy).filter(Boolean);
    const uniq = [...new Set(tags)];
    let name = uniq.length === 1 ? uniq[0] : uniq.length ? "mixed (" + uniq.join(", ") + ")" : "run";
    const p = trace.params || {}, q = (other && other.params) || {};
    // Parameters both runs name, with different values (a parameter one trace predates is left out).
    const diff = Object.keys(p).filter((k) => other && k in q && String(p[k]) !== String(q[k])).sort();
    if (diff.length) name += " " + diff.map((k) => k + "=" + p[k]).join(" ");
    return name;
  }

  /** Reads trace bytes (a Blob) of either version into a complete Replay; `data` for Download HTML. */
  async function readReplay(blob, source) {
    const head = new Uint8Array(await blob.slice(0, 2).arrayBuffer());
    if (isGzip(head)) {
      let replay = null;
      await readStream(blob.stream(), {
        header(h) { replay = new Replay(h); },
        event(ev) { replay.addEvent(ev); },
        progress() {},
        end(last) { replay.finish(last.result); },
      }, blob.size);
      return { replay, data: { gzip: [new Uint8Array(await blob.arrayBuffer())] } };
    }
    let text;
    try {
      text = new TextDecoder("utf-8", { fatal: true }).decode(await blob.arrayBuffer());
    } catch (e) {
      throw new TraceError(source + " is not UTF-8 text (is it a trace?)");
    }
    return { replay: Replay.fromTrace(parseTrace(text).trace), data: { text } };
  }

  /** Whether two traces are of the same layout (the same map). */
  function sameLayout(a, b) {
    const m = a.layout.map, n = b.layout.map;
    return m.length === n.length && m.every((row, y) => row === n[y]);
  }

  /**
   * Compares run a with run b ({replay, data, name}); the longer is shown on the left and
   * drives the clock.
   */
  function start(a, b) {
    if (!sameLayout(a.replay.trace, b.replay.trace)) {
      throw new Error("the two runs are not on the same layout (" + (a.replay.trace.layout.name || "?") + ", " + (b.replay.trace.layout.name || "?") + ")");
    }
    const [left, right] = b.replay.endStep() > a.replay.endStep() ? [b, a] : [a, b];
    cmp = { left, right, swapped: left === b };
    api.show(left.replay, left.data);
    viewB = viewB || new View($("world-b"));
    $("canvas-wrap").classList.add("compare");
    $("label-a").textContent = "left: " + left.name;
    $("label-b").textContent = "right: " + right.name;
    viewB.resize();
    api.view.resize();
    api.view.fit();
    viewB.setReplay(right.replay);
    viewB.underlays = api.view.underlays; // the heatmap and trails, of the right run, on it too
    sr.analysis.second(right.replay);
    stateB = right.replay.seek(null, 0);
    $("compare-stop").disabled = false;
    $("compare-box").open = false;
    $("compare-section").hidden = false;
    const seeds = left.replay.trace.seed !== right.replay.trace.seed;
    api.showMessage("Comparing " + left.name + " (left) with " + right.name + " (right)" +
      (seeds ? "; note: their seeds differ (" + left.replay.trace.seed + ", " + right.replay.trace.seed + ")" : ""), "info");
    api.redraw();
  }

  function stop() {
    cmp = null;
    sr.analysis.second(null);
    $("canvas-wrap").classList.remove("compare");
    $("compare-section").hidden = true;
    $("compare-stop").disabled = true;
    api.view.resize();
    if (api.view.fitted) api.view.fit();
    api.redraw();
  }

  /** Draws the right-hand run at the left one's step and time, with the same zoom and pan. */
  function drawB(st, tau) {
    const r = cmp.right.replay, lim = r.limit();
    stateB = r.seek(stateB, Math.min(st.step, lim));
    const v = api.view;
    if (viewB.scale !== v.scale || viewB.ox !== v.ox || viewB.oy !== v.oy || viewB.cssW !== v.cssW) {
      viewB.resize();
      viewB.scale = v.scale; viewB.ox = v.ox; viewB.oy = v.oy;
      viewB.staticDirty = true;
    }
    viewB.draw(stateB, { tau: st.step > lim ? lim : tau });
    $("world-b").dataset.step = String(stateB.step);
  }

  const fmt = (v, d) => (v === null || v === undefined ? "\u2013" : typeof v === "number" ? (d != null ? v.toFixed(d) : String(v)) : String(v));

  /** The rows of the table: [label, left value, right value]. */
  function rows() {
    const out = [], L = cmp.left.replay, R = cmp.right.replay;
    const now = [L.metrics(api.app.state), R.metrics(stateB)];
    const sts = [api.app.state, stateB];
    out.push(["run", cmp.left.name, cmp.right.name]);
    out.push(["at step " + api.app.state.step, "", ""]);
    out.push(["delivered", ...sts.map((s, j) => s.delivered + "/" + [L, R][j].nc)]);
    out.push(["TR", ...now.map((m) => fmt(m.tr, 1))]);
    out.push(["%EU", ...now.map((m) => fmt(m.eu, 1))]);
    out.push(["robots waiting", ...[L, R].map((r, j) => String(r.stateCounts(sts[j]).waiting))]);
    const res = [L, R].map((r) => r.trace.result || {});
    const met = res.map((x) => x.metrics || {});
    out.push(["whole run (result)", "", ""]);
    out.push(["steps", ...res.map((x) => fmt(x.steps))]);
    out.push(["outcome", ...res.map((x) => (x.finished ? "finished" : "did not finish") + (x.reason ? ": " + x.reason : ""))]);
    out.push(["T_total", ...met.map((m) => fmt(m.t_total))]);
    out.push(["TR", ...met.map((m) => fmt(m.tr, 2))]);
    out.push(["TRtotal", ...met.map((m) => fmt(m.tr_total))]);
    out.push(["%EU", ...met.map((m) => fmt(m.eu, 2))]);
    out.push(["delivered", ...res.map((x) => fmt(x.delivered) + "/" + fmt(x.cargo))]);
    out.push(["waits", ...res.map((x) => fmt(Array.isArray(x.robot_stats) ? x.robot_stats.reduce((n, s) => n + (s.waits || 0), 0) : null))]);
    out.push(["handovers", ...met.map((m) => fmt(m.handovers))]);
    out.push(["stranded", ...res.map((x) => fmt(x.stranded))]);
    return out;
  }

  function table() {
    const t = $("compare-table");
    const data = rows();
    t.textContent = "";
    for (const [k, a, b] of data) {
      const tr = t.insertRow();
      const th = document.createElement("th");
      th.textContent = k;
      tr.appendChild(th);
      if (a === "" && b === "") { th.colSpan = 3; tr.className = "sub"; continue; }
      tr.insertCell().textContent = a;
      tr.insertCell().textContent = b;
      tr.dataset.row = k;
    }
  }

  /** Runs the form's run and the second one (strategy and parameters of the Compare box). */
  async function runBoth() {
    let bodyA;
    try {
      bodyA = api.formBody();
    } catch (e) {
      api.showMessage(e.message, "error");
      return;
    }
    const bodyB = { ...bodyA, params: { ...bodyA.params } };
    const sB = $("compare-strategy").value;
    if (sB) bodyB.strategy = sB;
    const text = $("compare-params").value.trim();
    if (text) {
      for (const part of text.split(/[,\s]+/).filter(Boolean)) {
        const m = /^([a-z_0-9]+)=(.+)$/.exec(part);
        if (!m) {
          api.showMessage("Compare: parameters must be name=value separated by commas (gt=10,coop_hold=task), not " + JSON.stringify(part), "error");
          return;
        }
        bodyB.params[m[1]] = /^-?[0-9]+$/.test(m[2]) ? Number(m[2]) : m[2];
      }
    }
    if (JSON.stringify(bodyA) === JSON.stringify(bodyB)) {
      api.showMessage("Compare: the second run is the same as the form's; choose another strategy or parameters", "error");
      return;
    }
    $("compare-run").disabled = true;
    api.showMessage("Running both simulations\u2026", "info");
    try {
      const get = async (body, which) => {
        let resp;
        try {
          resp = await api.apiFetch("api/simulate", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
        } catch (e) {
          throw new Error("cannot reach the server (is shelfrelay view still running?)");
        }
        if (!resp.ok) throw new Error("run " + which + ": " + api.errorText(await resp.text(), resp));
        return readReplay(await resp.blob(), "run " + which);
      };
      const [a, b] = await Promise.all([get(bodyA, "A"), get(bodyB, "B")]);
      a.name = runName(a.replay.trace, b.replay.trace);
      b.name = runName(b.replay.trace, a.replay.trace);
      start(a, b);
    } catch (e) {
      api.showMessage("Compare failed: " + e.message, "error");
    } finally {
      $("compare-run").disabled = false;
    }
  }

  /** Compares the run shown with a trace file. */
  async function openSecond() {
    const f = $("compare-file").files[0];
    if (!f) return;
    try {
      const r = api.app.replay;
      if (!r || !r.complete) throw new Error("open or run the first run before its comparison");
      const b = await readReplay(f, f.name);
      const a = { replay: r, data: api.app.traceData };
      a.name = runName(r.trace, b.replay.trace);
      b.name = runName(b.replay.trace, r.trace) + " (" + f.name + ")";
      start(a, b);
    } catch (e) {
      api.showMessage("Cannot compare with " + f.name + ": " + e.message, "error");
    }
    $("compare-file").value = "";
  }

  sr.addons = sr.addons || [];
  let tableStep = -1;
  sr.addons.push({
    init(a) {
      api = a;
      $("compare-run").addEventListener("click", runBoth);
      $("compare-file").addEventListener("change", openSecond);
      $("compare-stop").addEventListener("click", stop);
      $("compare-end").addEventListener("click", stop);
      if (api.embedded || location.protocol === "file:") $("compare-run").disabled = true;
      // The second run's strategies: the server's, as the form's list has them.
      const sync = () => {
        const sel = $("compare-strategy"), keep = sel.value;
        const names = Array.from(api.ui.strategy.options, (o) => o.value).filter((v) => v !== "mixed");
        sel.textContent = "";
        for (const [v, t] of [["", "the form's"], ...names.map((n) => [n, n])]) {
          const o = document.createElement("option");
          o.value = v;
          o.textContent = t;
          sel.appendChild(o);
        }
        sel.value = names.includes(keep) || keep === "" ? keep : names.includes("individual") ? "individual" : "";
      };
      new MutationObserver(sync).observe(api.ui.strategy, { childList: true });
      sync();
    },
    replay(replay) {
      // Another run shown (not the left of the comparison): comparing ends.
      if (cmp && replay !== cmp.left.replay) stop();
      tableStep = -1;
    },
    drawn(st, tau) {
      if (!cmp) return;
      drawB(st, tau);
      if (st.step !== tableStep) { tableStep = st.step; table(); }
    },
  });

  sr.compare = {
    active: () => !!cmp,
    /** The comparison table as [[label, left, right], ...] and which run is on the left. */
    table: () => (cmp ? { rows: rows(), swapped: cmp.swapped, left: cmp.left.name, right: cmp.right.name } : null),
    /** The right-hand run's state (step, delivered) as drawn. */
    right: () => (cmp ? { step: stateB.step, delivered: stateB.delivered, maxStep: cmp.right.replay.maxStep } : null),
    stop,
  };
})(window.shelfrelay = window.shelfrelay || {});
