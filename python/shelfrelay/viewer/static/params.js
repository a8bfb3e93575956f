/* shelfrelay viewer add-on (params.js): which model parameters a run uses, and what differs.
 *
 * The side panel's Parameters table lists the run's layout, seed, robots, cargo and
 * destinations, then the parameters its strategies use, each differing from its default in bold
 * with the default beside it; "show all" lists the others too. The form's Parameters panel
 * shows only the parameters the chosen strategy (or fleet) and order model use, and marks the
 * fields set to something other than the default.
 */
(function (sr) {
  "use strict";

  /**
   * The parameters only some runs use (docs/model.md): the cooperative rules (an adaptive robot
   * turns cooperative, so it uses them too);
   * the order model's settings (a Poisson stream's rate and fill; any arriving orders' inbound
   * shelves, horizon and warm-up). Every other parameter is used by every run.
   */
  const USED_BY = {
    coop_pick: { strategies: ["cooperative", "adaptive"] },
    coop_hold: { strategies: ["cooperative", "adaptive"] },
    order_rate: { orders: ["poisson"] },
    initial_fill: { orders: ["poisson"] },
    inbound: { orders: "lifelong" },
    horizon: { orders: "lifelong" },
    warmup: { orders: "lifelong" },
  };

  /** Whether a run with `strategies` (names) and order model `orders` uses parameter `name`. */
  function used(name, strategies, orders) {
    const u = USED_BY[name];
    if (!u) return true;
    if (u.strategies) return strategies.some((s) => u.strategies.includes(s));
    const model = orders || "batch";
    if (u.orders === "lifelong") return model !== "batch";
    return u.orders.includes(model);
  }

  let api = null, showAll = false;

  /** The defaults the server gave ({name: text}), empty in an exported page. */
  function defaults() {
    const out = {};
    for (const p of api.app.params || []) out[p.name] = String(p.default);
    return out;
  }

  /** The side panel's table for the replay shown. */
  function buildTable(replay) {
    const t = replay.trace, table = document.getElementById("params");
    table.textContent = "";
    const addRow = (k, v, cls, title) => {
      const row = table.insertRow();
      const th = document.createElement("th");
      th.textContent = k;
      row.appendChild(th);
      const td = row.insertCell();
      td.textContent = v;
      if (cls) row.className = cls;
      if (title) row.title = title;
      return row;
    };
    const L = t.layout;
    addRow("layout", (L.name || "?") + " (" + L.width + " \u00d7 " + L.height + ")");
    addRow("seed", t.seed != null ? String(t.seed) : "\u2013");
    const strategies = [...new Set(t.robots.map((x) => x.strategy).filter(Boolean))];
    addRow("robots", replay.nr + (strategies.length ? " (" + strategies.join(", ") + ")" : ""));
    addRow("cargo", replay.lifelong ? replay.n0 + " at the start, more arriving" : String(replay.nc));
    addRow("destinations", String(replay.nd));
    const p = t.params || {}, def = defaults();
    const orders = t.orders ? t.orders.model : p.orders;
    let hidden = 0, changed = 0;
    for (const k of Object.keys(p).sort()) {
      // A trace without strategies (an old one) hides nothing.
      const isUsed = !strategies.length || used(k, strategies, orders);
      if (!isUsed) hidden++;
      if (!isUsed && !showAll) continue;
      const differs = k in def && String(p[k]) !== def[k];
      if (differs) changed++;
      const row = addRow(k, String(p[k]), (differs ? "changed" : "") + (isUsed ? "" : " unused"),
        isUsed ? (differs ? "the default is " + def[k] : "") : "not used by this run's strategies or order model");
      row.dataset.param = k;
      // The default is shown after the value (by the style sheet), the cell's text stays the value.
      if (differs) row.cells[0].dataset.default = def[k];
    }
    const note = document.getElementById("params-note");
    note.textContent = "";
    if (Object.keys(def).length) note.append(changed ? changed + " differ from the default (bold). " : "all at their defaults. ");
    if (hidden) {
      const b = document.createElement("button");
      b.type = "button";
      b.className = "link";
      b.id = "params-all";
      b.textContent = showAll ? "hide the " + hidden + " unused" : "show " + hidden + " unused";
      b.addEventListener("click", () => { showAll = !showAll; buildTable(replay); });
      note.append(b);
    }
  }

  /** The strategies the form would run: one, or the fleet's list. */
  function formStrategies() {
    const ui = api.ui;
    if (ui.strategy.value !== "mixed") return [ui.strategy.value];
    return ui.fleet.value.split(",").map((s) => s.trim()).filter(Boolean);
  }

  /** Hides the form's parameters the chosen strategies and order model do not use; marks set ones. */
  function updateForm() {
    const grid = api.ui.paramGrid, strategies = formStrategies();
    const ordersEl = grid.querySelector('[data-param="orders"]');
    const orders = ordersEl && ordersEl.value.trim() ? ordersEl.value.trim() : (ordersEl ? ordersEl.dataset.default : "batch");
    const model = /\.csv$/i.test(orders) ? "file" : orders;
    for (const el of grid.querySelectorAll("[data-param]")) {
      const label = el.closest(".param"), v = el.value.trim();
      label.hidden = !used(el.dataset.param, strategies, model) && v === "";
      label.classList.toggle("changed", v !== "" && v !== el.dataset.default);
    }
  }

  sr.addons = sr.addons || [];
  sr.addons.push({
    init(a) {
      api = a;
      const ui = api.ui;
      for (const el of [ui.strategy, ui.fleet, ui.paramGrid]) {
        el.addEventListener("input", updateForm);
        el.addEventListener("change", updateForm);
      }
      // The grid is built when the server's list arrives, and set when a trace is loaded.
      new MutationObserver(updateForm).observe(ui.paramGrid, { childList: true });
      document.getElementById("param-box").addEventListener("toggle", updateForm);
    },
    replay(replay) {
      buildTable(replay);
      updateForm();
    },
  });
  sr.params = { used, USED_BY };
})(window.shelfrelay = window.shelfrelay || {});
