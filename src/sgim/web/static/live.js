// The live view of `sgim teach`: requests per teacher, errors (log scale), strategies and teachers chosen, interest
// maps (log colour bar), request history. One colour per teacher everywhere; a strategy takes its teacher's
// colour (mimicry solid, emulation light), autonomous exploration dark grey, random babbling light grey; outcome
// types are drawn in black and grey with their own dashes, so no colour means two things.
"use strict";
window.SgimLive = (() => {
  const $ = (id) => document.getElementById(id);
  // the scene's red, green and blue (goal, outcome, drag) are left out, so no teacher shares them
  const PALETTE = ["#ff7f0e", "#9467bd", "#17becf", "#8c564b", "#e377c2", "#bcbd22", "#1b9e77", "#e6ab02", "#666699"];
  const DASHES = [[], [6, 3], [2, 3], [8, 3, 2, 3], [1, 2]];
  const ratio = () => window.devicePixelRatio || 1;

  function lighter(hex, f) {
    const n = parseInt(hex.slice(1), 16), mix = (c) => Math.round(c + (255 - c) * f);
    return `rgb(${mix(n >> 16)}, ${mix((n >> 8) & 255)}, ${mix(n & 255)})`;
  }
  function teacherColour(state, name) {
    const i = (state.teachers || []).indexOf(name);
    return i < 0 ? "#999" : PALETTE[i % PALETTE.length];
  }
  function strategyColour(state, name) {
    if (name === "autonomous") return "#444";
    if (name === "random") return "#bbb";
    const [kind, teacher] = name.split(":");
    const base = teacherColour(state, teacher);
    return kind === "emulate" ? lighter(base, 0.55) : base;
  }

  function sharp(c, height) {                      // a canvas drawn at the screen's pixel density
    const width = c.clientWidth || c.width;
    c.width = Math.round(width * ratio()); c.height = Math.round(height * ratio());
    const g = c.getContext("2d");
    g.font = `${11 * ratio()}px "Liberation Sans", Arial, sans-serif`;
    return g;
  }

  function cell(row, text, cls) {
    const td = document.createElement(row.parentElement && row.parentElement.tagName === "THEAD" ? "th" : "td");
    td.textContent = text;
    if (cls) td.className = cls;
    row.append(td);
    return td;
  }

  function counts(state) {
    const table = $("counts");
    table.innerHTML = "";
    const head = table.createTHead().insertRow();
    for (const h of ["teacher", "asked", "answered", "declined", "timed out", "no outcome", ""]) cell(head, h);
    const body = table.createTBody();
    const people = new Set(state.people || []);
    const names = [...(state.teachers || [])].sort((a, b) => people.has(b) - people.has(a));
    for (const name of names) {
      const c = (state.requests || {})[name] || {};
      const row = body.insertRow();
      const first = cell(row, name);
      const swatch = document.createElement("i"); swatch.style.background = teacherColour(state, name);
      first.prepend(swatch);
      for (const k of ["asked", "answered", "declined", "timed out", "no outcome"]) cell(row, String(c[k] ?? 0), "n");
      const note = people.has(name) ? (name === state.you ? "you" : "person") : "script";
      const present = state.present && state.present[name];
      cell(row, note + (present === true ? " · here" : present === false ? " · away" : ""), "note");
      row.dataset.teacher = name;
    }
  }

  function errors(state) {
    const c = $("errors"), g = sharp(c, 210), r = ratio();
    const rows = state.errors || [];
    if (!rows.length) return;
    const keys = Object.keys(rows[0]).filter((k) => k !== "movements");
    const values = rows.flatMap((row) => keys.map((k) => row[k])).filter((v) => v !== null && v > 0);
    const low = Math.pow(10, Math.floor(Math.log10(Math.min(1, ...values)))), high = 1;
    const L = 46 * r, R = 96 * r, T = 8 * r, B = 30 * r, W = c.width - L - R, H = c.height - T - B;
    const xmax = Math.max(state.budget || 1, 1);
    const X = (m) => L + W * m / xmax;
    const Y = (v) => T + H * (Math.log10(high) - Math.log10(Math.max(v, low))) / (Math.log10(high) - Math.log10(low));
    g.strokeStyle = "#eee"; g.fillStyle = "#555"; g.textAlign = "right"; g.textBaseline = "middle";
    for (let e = Math.log10(low); e <= 0; e++) {
      const y = Y(Math.pow(10, e));
      g.beginPath(); g.moveTo(L, y); g.lineTo(L + W, y); g.stroke();
      g.fillText(e === 0 ? "1" : `1e${e}`, L - 4 * r, y);
    }
    g.textAlign = "center"; g.textBaseline = "top";
    const step = Math.pow(10, Math.floor(Math.log10(xmax / 2)));
    for (let m = 0; m <= xmax; m += step * (xmax / step > 6 ? 2 : 1)) g.fillText(String(m), X(m), T + H + 3 * r);
    g.strokeStyle = "#999"; g.strokeRect(L, T, W, H);
    g.fillStyle = "#333"; g.fillText("movements", L + W / 2, T + H + 15 * r);
    g.save(); g.translate(10 * r, T + H / 2); g.rotate(-Math.PI / 2); g.textBaseline = "middle";
    g.fillText("error", 0, 0); g.restore();
    const labels = [];
    keys.forEach((k, i) => {
      const points = rows.filter((row) => row[k] !== null);
      if (!points.length) return;
      g.strokeStyle = k === "mean" ? "#000" : "#666"; g.lineWidth = (k === "mean" ? 2.5 : 1.5) * r;
      g.setLineDash(k === "mean" ? [] : DASHES[(i + 1) % DASHES.length].map((d) => d * r));
      g.beginPath();
      points.forEach((row, j) => (j ? g.lineTo(X(row.movements), Y(row[k])) : g.moveTo(X(row.movements), Y(row[k]))));
      g.stroke(); g.setLineDash([]);
      const last = points[points.length - 1];
      labels.push([Y(last[k]), `${k} ${last[k].toPrecision(2)}`]);
    });
    labels.sort((a, b) => a[0] - b[0]);                 // the current values, at their lines, never overlapping
    labels.forEach((label, i) => { if (i) label[0] = Math.max(label[0], labels[i - 1][0] + 12 * r); });
    g.fillStyle = "#222"; g.textAlign = "left"; g.textBaseline = "middle";
    for (const [y, text] of labels) g.fillText(text, L + W + 6 * r, y);
  }

  function shares(id, blocks, names, colour) {
    const c = $(id), g = sharp(c, 90);
    const w = c.width / Math.max(blocks.length, 1);
    blocks.forEach((block, i) => {
      let y = c.height;
      for (const name of names) {
        const h = (block.shares[name] || 0) * c.height;
        g.fillStyle = colour(name); g.fillRect(i * w, y - h, Math.ceil(w), h); y -= h;
      }
    });
  }

  function legend(id, names, colour, label) {
    $(id).innerHTML = "";
    for (const name of names) {
      const span = document.createElement("span"), swatch = document.createElement("i");
      swatch.style.background = colour(name);
      span.append(swatch, document.createTextNode(label ? label(name) : name));
      $(id).append(span);
    }
  }

  // interest → colour: log10 over three decades below the largest, dark blue (low) to yellow (high)
  const STOPS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  function ramp(t) {
    const x = Math.max(0, Math.min(1, t)) * (STOPS.length - 1), i = Math.min(STOPS.length - 2, Math.floor(x)), f = x - i;
    const c = STOPS[i].map((v, k) => Math.round(v + (STOPS[i + 1][k] - v) * f));
    return `rgb(${c[0]}, ${c[1]}, ${c[2]})`;
  }
  const DECADES = 3;

  function interest(state, format) {
    const holder = $("interest");
    const all = Object.values(state.interest || {}).flatMap((leaves) => leaves.map((l) => l.interest)).filter((v) => v > 0);
    const top = all.length ? Math.max(...all) : 1;
    const level = (v) => v > 0 ? 1 + Math.log10(v / top) / DECADES : -1;
    for (const [name, leaves] of Object.entries(state.interest || {})) {
      let c = $("interest-" + name);
      const { low, high } = state.spaces[name];
      const two = low.length > 1;
      if (!c) {
        const div = document.createElement("div");
        div.className = "map";
        c = document.createElement("canvas");
        c.id = "interest-" + name; c.style.width = "210px"; c.style.height = (two ? 170 : 56) + "px";
        const caption = document.createElement("div");
        caption.textContent = name + (low.length > 2 ? ` (dimensions 1 and 2 of ${low.length})` : "");
        div.append(c, caption);
        holder.append(div);
      }
      const g = sharp(c, two ? 170 : 56), r = ratio();
      const L = 34 * r, B = 26 * r, W = c.width - L - 4 * r, H = c.height - B - 4 * r;
      const fx = (v) => L + W * (v - low[0]) / (high[0] - low[0]);
      const fy = two ? (v) => 4 * r + H * (1 - (v - low[1]) / (high[1] - low[1])) : null;
      for (const leaf of leaves) {
        const t = level(leaf.interest);
        g.fillStyle = t < 0 ? "#f2f2f2" : ramp(t);
        const x = fx(leaf.low[0]), w = fx(leaf.high[0]) - x;
        const y = fy ? fy(leaf.high[1]) : 4 * r, h = fy ? fy(leaf.low[1]) - y : H;
        g.fillRect(x, y, w, h); g.strokeStyle = "rgba(255,255,255,0.6)"; g.lineWidth = 1; g.strokeRect(x, y, w, h);
      }
      g.fillStyle = "#555"; g.textBaseline = "top"; g.textAlign = "center";
      const spec = format.spec(name);
      [low[0], (low[0] + high[0]) / 2, high[0]].forEach((v, i) => {     // the end labels inside the canvas
        g.textAlign = ["left", "center", "right"][i];
        g.fillText(format.short(v), i === 0 ? fx(v) - 3 * r : i === 2 ? fx(v) + 3 * r : fx(v), 4 * r + H + 2 * r);
      });
      g.textAlign = "center";
      g.fillText(spec.axis(0), L + W / 2, 4 * r + H + 13 * r);
      if (two) {
        g.textAlign = "right"; g.textBaseline = "middle";
        for (const v of [low[1], high[1]]) g.fillText(format.short(v), L - 3 * r, fy(v));
        g.save(); g.translate(8 * r, 4 * r + H / 2); g.rotate(-Math.PI / 2); g.textAlign = "center";
        g.fillText(spec.axis(1), 0, 0); g.restore();
      }
    }
    colourBar(top);
  }

  function colourBar(top) {
    let c = $("interest-bar");
    if (!c) {
      c = document.createElement("canvas"); c.id = "interest-bar"; c.style.width = "210px"; c.style.height = "44px";
      const div = document.createElement("div"); div.className = "map";
      const caption = document.createElement("div"); caption.textContent = "interest (log scale; grey: none yet)";
      div.append(c, caption); $("interest").append(div);
    }
    const g = sharp(c, 44), r = ratio(), L = 10 * r, W = c.width - 20 * r;
    for (let i = 0; i < W; i++) { g.fillStyle = ramp(i / W); g.fillRect(L + i, 4 * r, 1.5, 14 * r); }
    g.fillStyle = "#555"; g.textAlign = "center"; g.textBaseline = "top";
    for (let d = 0; d <= DECADES; d++) {                       // the end labels inside the canvas
      g.textAlign = d === 0 ? "left" : d === DECADES ? "right" : "center";
      g.fillText((top * Math.pow(10, d - DECADES)).toPrecision(1), L + W * d / DECADES, 20 * r);
    }
  }

  function history(state, format) {
    const table = $("history");
    table.innerHTML = "";
    const head = table.createTHead().insertRow();
    for (const h of ["request", "person", "goal", "status", "waited", "outcome's distance"]) cell(head, h);
    const body = table.createTBody();
    for (const r of state.history || []) {
      const row = body.insertRow();
      row.dataset.request = r.id;
      cell(row, r.id);
      const swatch = document.createElement("i");
      swatch.style.background = teacherColour(state, r.teacher);
      cell(row, r.teacher).prepend(swatch);
      cell(row, format.value(r.space, r.goal));
      const status = r.status === "withdrawn" ? (r.note === "absent" ? "withdrawn (away)" : "timed out") : r.status;
      cell(row, status, "status-" + r.status);
      cell(row, `${Math.round(r.seconds)} s`, "n");
      cell(row, r.error === null || r.error === undefined ? (r.outcome_space && r.outcome_space !== r.space ?
        `a ${r.outcome_space} instead` : "") : format.distance(r.space, r.error), "n");
    }
  }

  function render(state, format) {            // each part from what the state holds (a drill has no learner)
    history(state, format);
    if (!state.errors) return;
    counts(state);
    errors(state);
    const teachers = [...new Set((state.teacher_shares || []).flatMap((b) => Object.keys(b.shares)))].sort();
    const strategies = state.strategies || [];
    shares("strategies", state.strategy_shares || [], strategies, (n) => strategyColour(state, n));
    legend("strategies-legend", strategies, (n) => strategyColour(state, n));
    shares("teachers", state.teacher_shares || [], teachers, (n) => teacherColour(state, n));
    legend("teachers-legend", teachers, (n) => teacherColour(state, n), (n) => n === "(none)" ? "nobody asked" : n);
    interest(state, format);
  }

  return { render, teacherColour, strategyColour };
})();
