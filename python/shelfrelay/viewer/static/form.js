/* shelfrelay viewer (form.js): the form: the layouts, strategies, fleet and model parameters from
 * the server, a map or trace file opened (the form then follows a trace), and running a simulation
 * on the server.
 *
 * A part of the page (app.js), loaded before it: app.js calls `shelfrelay.appForm(ctx)` once
 * with what this part uses of the page (`ctx`: its elements, state and functions) and gets
 * this part's functions back. It needs trace.js, replay.js and view.js loaded before it.
 */
(function (sr) {
  "use strict";

  /** This part of the page over the page's `ctx` (see app.js); returns its functions. */
  sr.appForm = function (ctx) {
    const { $, MAX_UPLOAD, api, app, embedded, ui } = ctx;
    const openStream = (...args) => ctx.openStream(...args);
    const openTraceBlob = (...args) => ctx.openTraceBlob(...args);
    const openTraceText = (...args) => ctx.openTraceText(...args);
    const showMessage = (...args) => ctx.showMessage(...args);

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
      onRobotsChange();
    }

    /**
     * The server's step budget for a run of the form (docs/viewer.md): its max_steps default. The
     * form's runs are streamed, so the fleet does not bound it (an older server's JSON answer did).
     */
    function stepBudget(robots) {
      const L = app.serverLimits;
      if (L.max_stream_steps) return L.max_stream_steps;
      if (!L.max_steps || !L.max_robot_steps) return null;
      return Math.min(L.max_steps, Math.floor(L.max_robot_steps / Math.max(1, robots)));
    }

    function onRobotsChange() {
      const input = ui.paramGrid.querySelector('[data-param="max_steps"]');
      const budget = stepBudget(Number(ui.robots.value) || 1);
      if (!input || budget === null) return;
      input.placeholder = String(budget);
      input.max = String(budget);
      input.closest(".param").querySelector(".pnote").textContent =
        "default " + input.dataset.default + "; this server: at most " + budget + " for " + (Number(ui.robots.value) || 1) + " robot(s)";
    }

    function onStrategyChange() {
      ui.fleetLabel.hidden = ui.strategy.value !== "mixed";
      if (!ui.fleetLabel.hidden && !ui.fleet.value) ui.fleet.value = "individual,cooperative";
    }

    /** The strategy select: the server's strategies and "mixed fleet". */
    function buildStrategies(names) {
      const keep = ui.strategy.value;
      ui.strategy.textContent = "";
      for (const n of [...names, "mixed"]) {
        const o = document.createElement("option");
        o.value = n;
        o.textContent = n === "mixed" ? "mixed fleet\u2026" : n;
        ui.strategy.appendChild(o);
      }
      ui.strategy.value = [...names, "mixed"].includes(keep) ? keep : names.includes("cooperative") ? "cooperative" : names[0];
      onStrategyChange();
    }

    /** One input per model parameter (empty: the default), with its default and the paper's value. */
    function buildParams(params) {
      app.params = params;
      ui.paramGrid.textContent = "";
      for (const p of params) {
        const label = document.createElement("label");
        label.className = "param";
        label.title = p.help;
        const name = document.createElement("span");
        name.className = "pname";
        name.textContent = p.name;
        let input;
        if (p.choices) {
          input = document.createElement("select");
          const def = document.createElement("option");
          def.value = "";
          def.textContent = "default (" + p.default + ")";
          input.appendChild(def);
          for (const c of p.choices) {
            const o = document.createElement("option");
            o.value = c;
            o.textContent = c;
            input.appendChild(o);
          }
        } else {
          input = document.createElement("input");
          input.type = "number";
          input.step = "1";
          input.min = "0";
          input.placeholder = p.default;
        }
        input.dataset.param = p.name;
        input.dataset.default = p.default;
        input.addEventListener("input", countParams);
        input.addEventListener("change", countParams);
        const note = document.createElement("span");
        note.className = "pnote";
        note.textContent = "default " + p.default + (p.paper != null ? " \u00b7 paper " + p.paper : "");
        const help = document.createElement("span");
        help.className = "phelp";
        help.textContent = p.help.replace(/\s*\((paper|default)[^)]*\)/g, "");
        label.append(name, input, note, help);
        ui.paramGrid.appendChild(label);
      }
      onRobotsChange();
      countParams();
    }

    function paramInputs() {
      return Array.from(ui.paramGrid.querySelectorAll("[data-param]"));
    }

    function countParams() {
      const n = paramInputs().filter((el) => el.value !== "").length;
      ui.paramCount.textContent = n ? "(" + n + " set)" : "";
    }

    /** The parameters given in the form: {name: value} (numbers as numbers). */
    function formParams() {
      const out = {};
      for (const el of paramInputs()) {
        const v = el.value.trim();
        if (v !== "") out[el.dataset.param] = /^-?[0-9]+$/.test(v) ? Number(v) : v;
      }
      return out;
    }

    /** The fleet text as one strategy per robot: the list repeated over `robots` robots. */
    function fleetList(text, robots) {
      const tags = text.split(",").map((t) => t.trim());
      if (!tags.length || tags.some((t) => !t)) throw new Error("the fleet must be strategies separated by commas, e.g. individual,cooperative");
      return Array.from({ length: robots }, (_, i) => tags[i % tags.length]);
    }

    /** The shortest list that repeated gives `tags` (individual,cooperative for I,C,I,C). */
    function fleetPattern(tags) {
      for (let n = 1; n < tags.length; n++) {
        if (tags.length % n === 0 && tags.every((t, i) => t === tags[i % n])) return tags.slice(0, n);
      }
      return tags;
    }

    /** Sets the form from a loaded trace: its layout, strategies, robots, seed and parameters. */
    function setFormFromTrace(trace) {
      if (embedded) return;
      const L = trace.layout, same = (m) => Array.isArray(m) && m.length === L.map.length && m.every((row, y) => row === L.map[y]);
      const shipped = app.layouts.find((l) => l.name === L.name && same(l.map)) || app.layouts.find((l) => same(l.map));
      if (shipped) {
        ui.layout.value = shipped.name;
      } else if (!(ui.layout.value === "__upload__" && app.uploaded && app.uploaded.name === L.name)) {
        // A layout not shipped: run the trace's own map.
        const name = L.name || "trace";
        app.uploaded = { text: L.map.join("\n") + "\n", fmt: "map", name };
        let o = ui.layout.querySelector('option[value="__upload__"]');
        if (!o) {
          o = document.createElement("option");
          o.value = "__upload__";
          ui.layout.appendChild(o);
        }
        o.textContent = "trace: " + name + " (" + L.width + "\u00d7" + L.height + ")";
        ui.layout.value = "__upload__";
      }
      const nr = trace.robots.length;
      ui.robots.value = String(nr);
      const tags = trace.robots.map((r) => r.strategy);
      if (tags.every((t) => t && t === tags[0]) && Array.from(ui.strategy.options, (o) => o.value).includes(tags[0])) {
        ui.strategy.value = tags[0];
      } else if (tags.every(Boolean)) {
        ui.strategy.value = "mixed";
        ui.fleet.value = fleetPattern(tags).join(",");
      }
      onStrategyChange();
      if (trace.seed != null) ui.seed.value = String(trace.seed);
      const tp = trace.params || {}, budget = stepBudget(nr);
      for (const el of paramInputs()) {
        const name = el.dataset.param, v = tp[name];
        let text = v == null || String(v) === el.dataset.default ? "" : String(v);
        // The server runs at most its budget; a longer run's max_steps is left to it.
        if (name === "max_steps" && budget !== null && Number(v) >= budget) text = "";
        if (el.tagName === "SELECT" && text && !Array.from(el.options, (o) => o.value).includes(text)) text = "";
        el.value = text;
      }
      onLayoutChange();
      countParams();
    }

    async function loadLayouts() {
      let info;
      try {
        const resp = await api("api/layouts");
        info = await resp.json();
        if (!resp.ok) throw new Error(info.error || resp.statusText);
      } catch (e) {
        showMessage("Cannot get the layout list from the server: " + e.message, "error");
        return;
      }
      app.layouts = info.layouts || [];
      app.serverLimits = info.limits || app.serverLimits;
      if (Array.isArray(info.strategies) && info.strategies.length) buildStrategies(info.strategies);
      if (Array.isArray(info.params)) buildParams(info.params);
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
          const resp = await api("api/trace");
          if (!resp.ok) throw new Error(errorText(await resp.text(), resp));
          const source = info.trace_name || "the trace";
          if ((resp.headers.get("Content-Type") || "").startsWith("application/gzip")) await openStream(resp.body, source, "Loading");
          else openTraceText(await resp.text(), source);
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

    /** The simulate request the form describes; throws an Error saying what is wrong in it. */
    function formBody() {
      const robots = Number(ui.robots.value), seed = Number(ui.seed.value);
      if (!Number.isInteger(robots) || robots < 1) {
        throw new Error("Robots must be a whole number from 1");
      }
      if (!Number.isInteger(seed) || seed < 0) {
        throw new Error("Seed must be a whole number from 0");
      }
      let strategy = ui.strategy.value;
      if (strategy === "mixed") {
        try {
          strategy = fleetList(ui.fleet.value, robots);
        } catch (e) {
          throw new Error("Fleet: " + e.message);
        }
      }
      // stream: the trace comes back as it is simulated (version 2), however long the run.
      const body = { strategy, robots, seed, params: formParams(), stream: true };
      if (ui.layout.value === "__upload__" && app.uploaded) {
        body.map = app.uploaded.text;
        body.fmt = app.uploaded.fmt;
        body.name = app.uploaded.name;
      } else {
        body.layout = ui.layout.value;
      }
      return body;
    }

    async function runSimulation(ev) {
      ev.preventDefault();
      if (embedded || location.protocol === "file:") {
        showMessage("Running a simulation needs the server: start it with  shelfrelay view", "error");
        return;
      }
      let body;
      try {
        body = formBody();
      } catch (e) {
        showMessage(e.message, "error");
        return;
      }
      ui.run.disabled = true;
      showMessage("Running the simulation\u2026", "info");
      try {
        let resp;
        try {
          resp = await api("api/simulate", {
            method: "POST",
            headers: { "Content-Type": "application/json" },
            body: JSON.stringify(body),
          });
        } catch (e) {
          throw new Error("cannot reach the server (is shelfrelay view still running?)");
        }
        if (!resp.ok) throw new Error(errorText(await resp.text(), resp));
        ui.canvas.focus();
        const replay = await openStream(resp.body, "the run", "Simulating");
        if (replay) {
          const res = replay.trace.result || {};
          if (res.finished === false) showMessage(res.reason ? "Run: " + res.reason : "The run did not finish (step budget used up)", "info");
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
        await openTraceBlob(f, f.name);
      } catch (e) {
        showMessage("Cannot open " + f.name + ": " + e.message, "error");
      }
      ui.traceFile.value = "";
    }

    return { buildParams, buildStrategies, countParams, errorText, fleetList, fleetPattern, formBody, formParams, loadLayouts, onLayoutChange, onMapFile, onRobotsChange, onStrategyChange, onTraceFile, paramInputs, readFile, robotsLimit, runSimulation, setFormFromTrace, stepBudget };
  };
})(window.shelfrelay = window.shelfrelay || {});
