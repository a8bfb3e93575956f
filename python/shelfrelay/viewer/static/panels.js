/* shelfrelay viewer (panels.js): the side panel (the run's state and outcome at the step shown,
 * the robots), the followed robot's detail, and what a hovered cell is (the tip).
 *
 * A part of the page (app.js), loaded before it: app.js calls `shelfrelay.appPanels(ctx)` once
 * with what this part uses of the page (`ctx`: its elements, state and functions) and gets
 * this part's functions back. It needs trace.js, replay.js and view.js loaded before it.
 */
(function (sr) {
  "use strict";

  /** This part of the page over the page's `ctx` (see app.js); returns its functions. */
  sr.appPanels = function (ctx) {
    const { $, C_SHELF, PORT_NAMES, app, isInt, ui, view } = ctx;
    const followedPath = (...args) => ctx.followedPath(...args);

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
        tr.title = "follow R" + (i + 1);
        tr.addEventListener("click", () => select(app.selected === i ? -1 : i));
        tbody.appendChild(tr);
        app.rows.push({ tr, dot, cells });
      }
    }

    /** The T_total and outcome known at the state's step (nothing of the run's end before it). */
    function outcomeTexts(r, st, m) {
      const o = r.outcomeAt(st), res = r.trace.result || {};
      let tTotal, outcome;
      if (m.tTotal !== null) tTotal = String(m.tTotal);
      else if (o.kind === "finished" && res.metrics && isInt(res.metrics.t_total)) tTotal = String(res.metrics.t_total);
      else if (o.kind === "unfinished") tTotal = "\u2013 (did not finish)";
      else if (o.kind === "unknown") tTotal = "\u2013";
      else tTotal = "\u2013 (running)";
      if (o.kind === "finished") {
        outcome = "finished at step " + o.end + (o.reason ? ": " + o.reason : "");
      } else if (o.kind === "unfinished") {
        const why = o.reason ? String(o.reason) : "did not finish";
        outcome = (why.startsWith("did not finish") ? why : "did not finish: " + why) + " (at step " + o.end + ")";
      } else if (o.kind === "unknown") {
        outcome = "end of the trace (it records no result)";
      } else {
        outcome = o.delivered !== null ? "running: all cargo delivered at step " + o.delivered + ", robots going to park" : "running";
      }
      return { tTotal, outcome };
    }

    function taskText(r, st, i) {
      if (st.rdepot[i]) return "in depot";
      let task = st.rtask[i] >= 0 ? r.taskNames[st.rtask[i]] : "\u2013";
      if (st.rtask[i] >= 0 && st.rtx[i] >= 0) task += " (" + st.rtx[i] + "," + st.rty[i] + ")";
      return task;
    }

    function loadText(r, st, i) {
      return st.rload[i] >= 0 ? "C" + (st.rload[i] + 1) + "\u2192D" + (r.cto[st.rload[i]] + 1) : "\u2013";
    }

    function updatePanel() {
      const r = app.replay, st = app.state, m = r.metrics(st);
      $("stat-step").textContent = st.step + " / " + r.limit() + (r.complete ? "" : " (loading)");
      // Orders over time: delivered of those arrived so far, and the backlog (arrived, not delivered).
      $("delivered-value").textContent = r.lifelong
        ? st.delivered + "/" + st.arrived + " arrived, backlog " + (st.arrived - st.delivered)
        : st.delivered + "/" + r.nc;
      const o = outcomeTexts(r, st, m);
      $("stat-ttotal").textContent = o.tTotal;
      $("stat-outcome").textContent = o.outcome;
      $("stat-tr").textContent = fmtNum(m.tr, 1);
      $("stat-eu").textContent = fmtNum(m.eu, 1);
      const sc = r.stateCounts(app.state);
      $("stat-states").textContent = sc.moving + " moving, " + sc.handling + " handling, " + sc.waiting +
        " waiting, " + sc.idle + " idle, " + sc.parked + " parked";
      for (let i = 0; i < r.nr; i++) {
        const row = app.rows[i], c = row.cells;
        const waiting = r.isWaiting(st, i);
        row.tr.classList.toggle("waiting", waiting);
        row.tr.classList.toggle("selected", i === app.selected);
        row.dot.classList.toggle("loaded", st.rload[i] >= 0);
        let task = taskText(r, st, i);
        if (waiting) task += " \u00b7 waiting for (" + st.rwx[i] + "," + st.rwy[i] + ")";
        if (c[1].textContent !== task) setBreakable(c[1], task);
        const load = loadText(r, st, i);
        if (c[2].textContent !== load) c[2].textContent = load;
        c[3].textContent = String(st.rmoves[i]);
        c[4].textContent = String(st.rwaits[i]);
      }
      updateDetail();
      if (app.hover) showTip(app.hover.px, app.hover.py);
    }

    /** Sets an element's text with line-break chances after each "_" (long task names wrap). */
    function setBreakable(el, text) {
      const parts = text.split("_");
      el.textContent = "";
      parts.forEach((part, k) => {
        el.append(k < parts.length - 1 ? part + "_" : part);
        if (k < parts.length - 1) el.appendChild(document.createElement("wbr"));
      });
    }

    // ---- the followed robot

    /** Follows robot i (highlighted, its goal and next cells drawn, its details shown); -1: none. */
    function select(i) {
      const r = app.replay;
      app.selected = r && i >= 0 && i < r.nr ? i : -1;
      app.path = null;
      ui.follow.checked = true;
      app.dirty = app.panelDirty = true;
    }

    function updateDetail() {
      const r = app.replay, st = app.state, i = app.selected;
      ui.detail.hidden = i < 0;
      if (i < 0) return;
      const table = $("sel-table");
      table.textContent = "";
      const add = (k, v) => {
        const row = table.insertRow();
        const th = document.createElement("th");
        th.textContent = k;
        row.appendChild(th);
        row.insertCell().textContent = v;
      };
      const strategy = r.trace.robots[i].strategy;
      add("robot", "R" + (i + 1) + (strategy ? " (" + strategy + ")" : ""));
      add("cell", st.rdepot[i] ? "in the depot" : "(" + st.rx[i] + "," + st.ry[i] + ")" +
        (st.rport[i] >= 0 ? ", on the " + PORT_NAMES[st.rport[i]] + " side" : ""));
      add("task", st.rtask[i] >= 0 ? r.taskNames[st.rtask[i]] + (st.rreplan[i] ? " (replanned)" : "") : "\u2013");
      add("goal", st.rtask[i] >= 0 && st.rtx[i] >= 0 ? "(" + st.rtx[i] + "," + st.rty[i] + ")" + cellWhat(st.rtx[i], st.rty[i]) : "\u2013");
      const path = followedPath();
      add("next cells", path.length ? path.length + " until its next task: " +
        path.slice(0, 6).map(([x, y]) => "(" + x + "," + y + ")").join(" ") + (path.length > 6 ? " \u2026" : "") : "none in this task");
      add("load", loadText(r, st, i));
      add("moves / waits", st.rmoves[i] + " / " + st.rwaits[i] + (r.isWaiting(st, i) ? " (waiting for (" + st.rwx[i] + "," + st.rwy[i] + "))" : ""));
      const hist = r.taskHistory(st, i, 12), n = r.taskCount(st, i);
      $("sel-count").textContent = "(" + n + " so far" + (n > hist.length ? ", the last " + hist.length : "") + ")";
      const ol = $("sel-history");
      ol.textContent = "";
      for (const ev of hist) {
        const li = document.createElement("li");
        li.textContent = "step " + ev.t + ": " + ev.task + (isInt(ev.x) ? " (" + ev.x + "," + ev.y + ")" : "") + (ev.replan ? " replan" : "");
        if (ev.replan) li.className = "re";
        ol.appendChild(li);
      }
    }

    // ---- what a cell is (hover)

    /** " (what is there)" for a goal cell: a shelf, destination or parking place. */
    function cellWhat(x, y) {
      const ch = app.replay.trace.layout.map[y][x];
      if (ch === "S" || ch === "s") return ", a shelf";
      if (ch === "D") return ", destination D" + (app.replay.destIndex.get(y * app.replay.width + x) + 1);
      if (ch === "P") return ", a parking place";
      return "";
    }

    /** What cell (x, y) is at the state shown, as lines of text (empty outside the layout). */
    function describeCell(x, y) {
      const r = app.replay, st = app.state;
      const lines = [];
      const dc = view.depotCell();
      if (dc && x === dc[0] && y === dc[1]) {
        const inside = [];
        for (let i = 0; i < r.nr; i++) if (st.rdepot[i]) inside.push("R" + (i + 1));
        return ["depot (entered and left through (" + r.entrance[0] + "," + r.entrance[1] + ")): " +
          (inside.length ? inside.length + " robot(s): " + inside.join(", ") : "empty")];
      }
      if (x < 0 || y < 0 || x >= r.width || y >= r.height) return lines;
      const ch = r.trace.layout.map[y][x], at = "(" + x + "," + y + ")";
      switch (ch) {
        case "-": case "|": lines.push("track " + at); break;
        case ">": case "<": case "v": case "^":
          lines.push("one-way track " + at + ", driven " + { ">": "right", "<": "left", v: "down", "^": "up" }[ch] + " only");
          break;
        case "+": lines.push("turntable " + at); break;
        case "P": lines.push("parking place " + at + (dc && x === r.entrance[0] && y === r.entrance[1] ? ", the depot's entrance" : "")); break;
        case "D": {
          const k = r.destIndex.get(y * r.width + x);
          lines.push("destination D" + (k + 1) + " " + at + ": " + st.ddelivered[k] + " delivered");
          break;
        }
        case "S": case "s": {
          const here = [];
          for (let c = 0; c < r.nc; c++) {
            if (st.cstate[c] === C_SHELF && st.cx[c] === x && st.cy[c] === y) {
              here.push("cargo C" + (c + 1) + " \u2192 destination D" + (r.cto[c] + 1) + (st.chand[c] ? " (handed over)" : ""));
            }
          }
          lines.push("shelf " + at + (here.length ? " with " + here.join(", ") : ", empty"));
          break;
        }
        default: lines.push("floor " + at);
      }
      for (let i = 0; i < r.nr; i++) {
        if (st.rdepot[i] || st.rx[i] !== x || st.ry[i] !== y) continue;
        let t = "R" + (i + 1) + ": " + taskText(r, st, i);
        if (st.rload[i] >= 0) t += ", carrying C" + (st.rload[i] + 1) + " \u2192 D" + (r.cto[st.rload[i]] + 1);
        lines.push(t);
      }
      // The heatmap's count of the cell, while it is shown (heatmap.js).
      const heat = sr.heatmap && sr.heatmap.describe(x, y);
      if (heat) lines.push(heat);
      return lines;
    }

    function showTip(px, py) {
      if (!app.replay) return hideTip();
      const [x, y] = view.cellAt(px, py);
      const lines = describeCell(x, y);
      app.hover = { px, py, x, y };
      if (!lines.length) {
        ui.tip.hidden = true;
        return;
      }
      const text = lines.join("\n");
      if (ui.tip.textContent !== text) ui.tip.textContent = text;
      ui.tip.hidden = false;
      const wrap = $("canvas-wrap"), w = wrap.clientWidth, h = wrap.clientHeight;
      const tw = ui.tip.offsetWidth, th = ui.tip.offsetHeight;
      ui.tip.style.left = Math.max(0, Math.min(w - tw, px + 14)) + "px";
      ui.tip.style.top = Math.max(0, py + 16 + th > h ? py - 12 - th : py + 16) + "px";
    }

    function hideTip() {
      app.hover = null;
      ui.tip.hidden = true;
    }

    return { buildPanel, cellWhat, describeCell, fmtNum, hideTip, loadText, outcomeTexts, select, setBreakable, showTip, taskText, updateDetail, updatePanel };
  };
})(window.shelfrelay = window.shelfrelay || {});
