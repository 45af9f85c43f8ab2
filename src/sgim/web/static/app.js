// The web room of `sgim teach`: shows the learner's request, lets a person drag a movement, previews what the
// environment's own physics makes of it (on the server), submits it, and draws the learner's live view.
// No physics here: the server fits the trace, executes the policy and returns the animation.
"use strict";
(() => {
  const token = new URLSearchParams(location.search).get("token") || "";
  const $ = (id) => document.getElementById(id);
  const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                   "#bcbd22", "#17becf"];
  const MAX_POINTS = 1000;
  const canvas = $("scene");
  const ctx = canvas.getContext("2d");
  let scene = null, view = null, request = null, trace = null, dragging = false, pointer = null;
  let preview = null, frame = null, playing = 0, animating = false, lastState = null;

  async function api(path, body) {
    const init = { headers: { "X-Sgim-Token": token } };
    if (body !== undefined) {
      init.method = "POST";
      init.headers["Content-Type"] = "application/json";
      init.body = JSON.stringify(body);
    }
    const response = await fetch(path, init);
    let data;
    try { data = await response.json(); } catch (e) { data = { error: response.statusText }; }
    if (!response.ok) throw new Error(data.error || response.statusText);
    return data;
  }

  function say(text, error) {
    $("status").textContent = text;
    $("status").className = error ? "error" : "";
  }

  // -- the scene: world coordinates (metres) <-> canvas pixels, the view box kept in proportion -------------
  function layout() {
    const [x0, y0, x1, y1] = scene.view;
    const s = Math.min(canvas.width / (x1 - x0), canvas.height / (y1 - y0));
    const mx = (canvas.width - s * (x1 - x0)) / 2, my = (canvas.height - s * (y1 - y0)) / 2;
    view = { s, ox: mx - s * x0, oy: canvas.height - my + s * y0 };
  }
  const toCanvas = (x, y) => [view.ox + view.s * x, view.oy - view.s * y];
  const toWorld = (cx, cy) => [(cx - view.ox) / view.s, (view.oy - cy) / view.s];

  function eventWorld(event) {
    const box = canvas.getBoundingClientRect();
    return toWorld((event.clientX - box.left) * canvas.width / box.width,
                   (event.clientY - box.top) * canvas.height / box.height);
  }

  function stroke(lines, color, width, dash) {
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.setLineDash(dash || []);
    for (const line of lines) {
      ctx.beginPath();
      line.forEach(([x, y], i) => { const [cx, cy] = toCanvas(x, y); i ? ctx.lineTo(cx, cy) : ctx.moveTo(cx, cy); });
      ctx.stroke();
    }
    ctx.setLineDash([]);
  }

  function draw() {
    if (!scene) return;
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    stroke(scene.still, "#999", 2);
    if (request) stroke(request.drawing, "#d62728", 2.5, [6, 4]);
    if (preview) for (const lines of Object.values(preview.drawing)) stroke(lines, "#2ca02c", 2.5);
    if (trace) stroke([trace.points], "rgba(31,119,180,0.55)", 2);
    if (dragging && scene.handle && pointer) {
      const [px, py] = scene.handle.pivot, a = Math.atan2(pointer[1] - py, pointer[0] - px);
      stroke([[[px, py], [px + scene.handle.length * Math.cos(a), py + scene.handle.length * Math.sin(a)]]], "#1f77b4", 5);
    } else {
      stroke(frame || scene.rest, "#222", 5);
    }
  }

  function play() {
    const frames = preview.frames, started = performance.now(), id = ++playing;
    animating = true;
    const step = (now) => {
      if (id !== playing) return;
      const i = Math.min(frames.length - 1, Math.floor((now - started) / (1000 / 30)));
      frame = frames[i];
      draw();
      if (i < frames.length - 1) requestAnimationFrame(step); else animating = false;
    };
    requestAnimationFrame(step);
  }

  // -- demonstrating ---------------------------------------------------------------------------------------
  function options() {
    const out = {};
    for (const box of $("options").querySelectorAll("input")) out[box.name] = box.checked;
    return out;
  }

  function clear() {
    trace = null; preview = null; frame = null; playing++;
    $("result").textContent = "";
    $("submit").disabled = true;
    draw();
  }

  canvas.addEventListener("pointerdown", (event) => {
    if (!scene) return;
    canvas.setPointerCapture(event.pointerId);
    clear();
    dragging = true;
    pointer = eventWorld(event);
    trace = { points: [pointer], times: [0], t0: performance.now() };
    draw();
  });
  canvas.addEventListener("pointermove", (event) => {
    if (!dragging) return;
    pointer = eventWorld(event);
    if (trace.points.length >= MAX_POINTS) {          // keep every other point: the shape stays, the body stays small
      trace.points = trace.points.filter((_, i) => i % 2 === 0);
      trace.times = trace.times.filter((_, i) => i % 2 === 0);
    }
    trace.points.push(pointer);
    trace.times.push((performance.now() - trace.t0) / 1000);
    draw();
  });
  canvas.addEventListener("pointerup", () => {
    if (!dragging) return;
    dragging = false;
    if (trace.points.length < 2) { clear(); return; }
    runPreview();
  });

  function body() { return { trace: { points: trace.points, times: trace.times }, options: options() }; }

  async function runPreview() {
    if (!trace) return;
    try {
      preview = await api("/api/preview", body());
      const text = Object.entries(preview.outcomes).map(([k, v]) => `${k} ${v.map((x) => x.toFixed(2)).join(", ")}`);
      $("result").textContent = "this movement: " + (text.join("; ") || "no outcome");
      $("submit").disabled = !request;
      say("");
      play();
    } catch (error) { preview = null; say(error.message, true); draw(); }
  }

  $("submit").addEventListener("click", async () => {
    if (!request || !trace) return;
    try {
      const answer = await api("/api/answer", { request: request.id, ...body() });
      say(`demonstration ${answer.status} for request ${answer.request}${answer.already ? " (already)" : ""}`);
      clear();
      poll();
    } catch (error) { say(error.message, true); }
  });
  $("decline").addEventListener("click", async () => {
    if (!request) return;
    try {
      const answer = await api("/api/decline", { request: request.id });
      say(`request ${answer.request} declined`);
      poll();
    } catch (error) { say(error.message, true); }
  });
  $("clear").addEventListener("click", clear);
  $("options").addEventListener("change", runPreview);

  // -- the request and the live view, polled ----------------------------------------------------------------
  function showRequest(next) {
    const changed = (next && next.id) !== (request && request.id);
    request = next;
    const box = $("request");
    if (!request) {
      box.className = "idle";
      box.textContent = "No request: the learner is exploring on its own.";
    } else {
      box.className = "asking";
      box.dataset.request = request.id;
      box.textContent = `The learner asks ${request.teacher}: show a "${request.space}" outcome near ` +
        `(${request.goal.map((x) => x.toFixed(2)).join(", ")}), drawn in red. ` +
        `${Math.ceil(request.seconds_left)} s left.`;
      if (changed) for (const input of $("options").querySelectorAll("input")) input.checked = !!request.options[input.name];
    }
    if (!request) delete box.dataset.request;
    $("decline").disabled = !request;
    $("submit").disabled = !(request && preview);
    if (changed) draw();
  }

  function colorOf(names, name) { return PALETTE[Math.max(0, names.indexOf(name)) % PALETTE.length]; }

  function legend(id, names) {
    $(id).innerHTML = "";
    for (const name of names) {
      const span = document.createElement("span"), swatch = document.createElement("i");
      swatch.style.background = colorOf(names, name);
      span.append(swatch, document.createTextNode(name));
      $(id).append(span);
    }
  }

  function errorsChart(rows) {
    const c = $("errors"), g = c.getContext("2d");
    g.clearRect(0, 0, c.width, c.height);
    if (!rows.length) return;
    const keys = Object.keys(rows[0]).filter((k) => k !== "movements");
    const xmax = Math.max(lastState.budget, 1);
    const ymax = Math.max(1e-9, ...rows.flatMap((r) => keys.map((k) => r[k] ?? 0)));
    const X = (m) => 40 + (c.width - 50) * m / xmax, Y = (v) => c.height - 20 - (c.height - 30) * v / ymax;
    g.strokeStyle = "#999"; g.beginPath(); g.moveTo(40, 10); g.lineTo(40, c.height - 20); g.lineTo(c.width - 10, c.height - 20); g.stroke();
    g.fillStyle = "#555"; g.font = "10px sans-serif";
    g.fillText(ymax.toPrecision(2), 2, 14); g.fillText("0", 28, c.height - 20); g.fillText(String(xmax), c.width - 40, c.height - 6);
    keys.forEach((k, i) => {
      g.strokeStyle = PALETTE[i % PALETTE.length]; g.lineWidth = k === "mean" ? 2.5 : 1.5; g.beginPath();
      rows.filter((r) => r[k] !== null).forEach((r, j) => (j ? g.lineTo(X(r.movements), Y(r[k])) : g.moveTo(X(r.movements), Y(r[k]))));
      g.stroke(); g.fillStyle = PALETTE[i % PALETTE.length]; g.fillText(k, 50 + 60 * i, 12);
    });
  }

  function sharesChart(id, blocks, names) {
    const c = $(id), g = c.getContext("2d");
    g.clearRect(0, 0, c.width, c.height);
    const w = c.width / Math.max(blocks.length, 1);
    blocks.forEach((block, i) => {
      let y = c.height;
      for (const name of names) {
        const h = (block.shares[name] || 0) * c.height;
        g.fillStyle = colorOf(names, name); g.fillRect(i * w, y - h, Math.ceil(w), h); y -= h;
      }
    });
  }

  function interestMaps(maps, spaces) {
    const holder = $("interest");
    // one colour scale for every map: the learner compares all regions of all spaces
    const top = Math.max(1e-12, ...Object.values(maps).flatMap((leaves) => leaves.map((l) => l.interest)));
    for (const [name, leaves] of Object.entries(maps)) {
      let c = $("interest-" + name);
      if (!c) {
        const div = document.createElement("div");
        div.className = "map";
        c = document.createElement("canvas");
        c.id = "interest-" + name; c.width = 200; c.height = spaces[name].low.length > 1 ? 160 : 40;
        div.append(c, document.createTextNode(name));
        holder.append(div);
      }
      const g = c.getContext("2d"), { low, high } = spaces[name];
      g.clearRect(0, 0, c.width, c.height);
      for (const leaf of leaves) {
        const t = Math.sqrt(Math.max(0, leaf.interest) / top);
        g.fillStyle = `rgb(${Math.round(250 - 200 * t)}, ${Math.round(250 - 130 * t)}, ${Math.round(255 - 60 * t)})`;
        const fx = (v) => c.width * (v - low[0]) / (high[0] - low[0]);
        const fy = low.length > 1 ? (v) => c.height * (1 - (v - low[1]) / (high[1] - low[1])) : null;
        const x = fx(leaf.low[0]), w = fx(leaf.high[0]) - x;
        const y = fy ? fy(leaf.high[1]) : 0, h = fy ? fy(leaf.low[1]) - y : c.height;
        g.fillRect(x, y, w, h); g.strokeStyle = "#bbb"; g.strokeRect(x, y, w, h);
      }
    }
  }

  async function poll() {
    try {
      const state = await api("/api/state");
      lastState = state;
      const asked = Object.entries(state.requests || {}).map(([name, c]) =>
        `${name}: ${c.asked} asked, ${c.answered} answered, ${c.declined} declined, ${c["timed out"]} timed out`);
      $("progress").textContent = [`${state.condition || ""} · ${state.movements ?? 0} / ${state.budget ?? "?"} movements · ${state.status}`, ...asked].join(" · ");
      showRequest(state.request);
      if (state.errors) {
        errorsChart(state.errors);
        const teachers = [...new Set(state.teacher_shares.flatMap((b) => Object.keys(b.shares)))].sort();
        sharesChart("strategies", state.strategy_shares, state.strategies); legend("strategies-legend", state.strategies);
        sharesChart("teachers", state.teacher_shares, teachers); legend("teachers-legend", teachers);
        interestMaps(state.interest, state.spaces);
      }
    } catch (error) { say(error.message, true); }
  }

  async function start() {
    try {
      scene = await api("/api/scene");
    } catch (error) { say(error.message, true); return; }
    layout();
    for (const option of scene.options) {
      const label = document.createElement("label"), input = document.createElement("input");
      input.type = "checkbox"; input.name = option.name;
      label.append(input, document.createTextNode(" " + option.label));
      $("options").append(label);
    }
    draw();
    await poll();
    setInterval(poll, 400);
  }

  // for tests and scripts: where a point of the scene is on the page, and what the page holds
  window.sgim = {
    toPage(x, y) {
      const [cx, cy] = toCanvas(x, y), box = canvas.getBoundingClientRect();
      return [box.left + cx * box.width / canvas.width, box.top + cy * box.height / canvas.height];
    },
    ready: () => scene !== null && lastState !== null,
    preview: () => preview,
    animating: () => animating,
    request: () => request,
  };
  start();
})();
