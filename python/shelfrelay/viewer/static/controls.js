/* shelfrelay viewer (controls.js): the controls: Download HTML (the page with its trace in one
 * file) and the keys, wheel and drag on the map.
 *
 * A part of the page (app.js), loaded before it: app.js calls `shelfrelay.appControls(ctx)` once
 * with what this part uses of the page (`ctx`: its elements, state and functions) and gets
 * this part's functions back. It needs trace.js, replay.js and view.js loaded before it.
 */
(function (sr) {
  "use strict";

  /** This part of the page over the page's `ctx` (see app.js); returns its functions. */
  sr.appControls = function (ctx) {
    const { $, INITIAL_HTML, app, embedded, togglePlay, ui, view } = ctx;
    const changeSpeed = (...args) => ctx.changeSpeed(...args);
    const countParams = (...args) => ctx.countParams(...args);
    const hideTip = (...args) => ctx.hideTip(...args);
    const onLayoutChange = (...args) => ctx.onLayoutChange(...args);
    const onMapFile = (...args) => ctx.onMapFile(...args);
    const onRobotsChange = (...args) => ctx.onRobotsChange(...args);
    const onStrategyChange = (...args) => ctx.onStrategyChange(...args);
    const onTraceFile = (...args) => ctx.onTraceFile(...args);
    const paramInputs = (...args) => ctx.paramInputs(...args);
    const pause = (...args) => ctx.pause(...args);
    const runSimulation = (...args) => ctx.runSimulation(...args);
    const seek = (...args) => ctx.seek(...args);
    const select = (...args) => ctx.select(...args);
    const showMessage = (...args) => ctx.showMessage(...args);
    const showTip = (...args) => ctx.showTip(...args);

    // ---- Download HTML

    /** Text for a <script type="application/json"> element: '<' escaped so no tag can end early. */
    function traceForHtml(text) {
      return text.replace(/</g, "\\u003c");
    }

    /** Base64 of bytes given as chunks (a version 2 trace for an exported page). */
    function base64(chunks) {
      const n = chunks.reduce((k, c) => k + c.length, 0), all = new Uint8Array(n);
      let at = 0;
      for (const c of chunks) { all.set(c, at); at += c.length; }
      const parts = [], step = 3 * 16384;
      for (let i = 0; i < n; i += step) parts.push(btoa(String.fromCharCode.apply(null, all.subarray(i, i + step))));
      return parts.join("");
    }

    /**
     * One self-contained page playing `data` ({text}: a version 1 trace; {gzip}: a version 2
     * trace's bytes, embedded as base64): the same rules as shelfrelay/viewer/export.py.
     */
    async function standaloneHtml(data) {
      const gz = !!data.gzip, payload = gz ? base64(data.gzip) : traceForHtml(data.text);
      const dataTag = gz
        ? '<script type="application/octet-stream" id="shelfrelay-trace" data-encoding="gzip-base64">' + payload + "</" + "script>"
        : '<script type="application/json" id="shelfrelay-trace">' + payload + "</" + "script>";
      if (embedded) {
        const doc = new DOMParser().parseFromString(INITIAL_HTML, "text/html");
        const el = doc.getElementById("shelfrelay-trace");
        el.textContent = payload;
        el.setAttribute("type", gz ? "application/octet-stream" : "application/json");
        if (gz) el.setAttribute("data-encoding", "gzip-base64");
        else el.removeAttribute("data-encoding");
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
      if (!app.traceData) return;
      try {
        const html = await standaloneHtml(app.traceData);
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
        case "Escape": select(-1); break;
        default: handled = false;
      }
      if (handled) e.preventDefault();
    }

    function installInput() {
      ui.form.addEventListener("submit", runSimulation);
      ui.layout.addEventListener("change", onLayoutChange);
      ui.strategy.addEventListener("change", onStrategyChange);
      ui.robots.addEventListener("input", onRobotsChange);
      $("param-defaults").addEventListener("click", () => {
        for (const el of paramInputs()) el.value = "";
        countParams();
      });
      $("sel-close").addEventListener("click", () => select(-1));
      ui.follow.addEventListener("change", () => { app.dirty = true; });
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
      // A press that moves less than a few pixels is a click: it follows the robot there (or
      // stops following on an empty spot); a longer one pans (and stops keeping the robot in view).
      let drag = null;
      const local = (e) => {
        const rect = ui.canvas.getBoundingClientRect();
        return [e.clientX - rect.left, e.clientY - rect.top];
      };
      ui.canvas.addEventListener("pointerdown", (e) => {
        if (e.button !== 0) return;
        drag = { x: e.clientX, y: e.clientY, x0: e.clientX, y0: e.clientY, id: e.pointerId, moved: false };
        ui.canvas.setPointerCapture(e.pointerId);
      });
      ui.canvas.addEventListener("pointermove", (e) => {
        if (!drag || e.pointerId !== drag.id) {
          if (!drag && app.replay) showTip(...local(e));
          return;
        }
        if (!drag.moved && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) < 5) return;
        if (!drag.moved) {
          drag.moved = true;
          ui.canvas.classList.add("dragging");
          hideTip();
          if (app.selected >= 0) ui.follow.checked = false;
        }
        view.pan(e.clientX - drag.x, e.clientY - drag.y);
        drag.x = e.clientX; drag.y = e.clientY;
        app.dirty = true;
      });
      ui.canvas.addEventListener("pointerup", (e) => {
        if (drag && !drag.moved && app.replay) {
          const [px, py] = local(e);
          select(view.robotAt(app.state, app.tau, px, py));
        }
        drag = null;
        ui.canvas.classList.remove("dragging");
      });
      ui.canvas.addEventListener("pointercancel", () => { drag = null; ui.canvas.classList.remove("dragging"); });
      ui.canvas.addEventListener("pointerleave", () => { if (!drag) hideTip(); });
      ui.canvas.addEventListener("dblclick", () => { view.fit(); app.dirty = true; });
      const refit = () => {
        view.resize();
        if (view.fitted) view.fit();
        app.dirty = true;
      };
      if (window.ResizeObserver) new ResizeObserver(refit).observe($("canvas-wrap"));
      else window.addEventListener("resize", refit);
    }

    return { base64, download, installInput, onKey, standaloneHtml, traceForHtml };
  };
})(window.shelfrelay = window.shelfrelay || {});
