// The web room of `sgim teach`: shows the learner's request to this person, lets them demonstrate (drag a
// movement, or place the aiming handles the environment offers), previews what the environment's own physics
// makes of it (on the server), submits it, and draws the live view (live.js). No physics here.
"use strict";
(() => {
  const token = new URLSearchParams(location.search).get("token") || "";
  const $ = (id) => document.getElementById(id);
  const MAX_POINTS = 1000, POLL_MS = 400, HIT_PX = 16, NUDGE_PX = 0.25, FETCH_MS = 30000;
  const canvas = $("scene");
  let scene = null, view = null, request = null, trace = null, preview = null, handles = null, grabbed = null;
  let dragging = false, pointer = null, frame = null, playing = 0, animating = false, lastState = null;
  let busy = false, queued = false, known = {}, primed = false, notified = null, audio = null, statusTimer = 0;
  let lastHandle = 1, wanted = 0;
  const done = new Set();

  async function api(path, body) {
    // never wait forever: a request the server never answers would hold the (single) poll, and the page would
    // stop seeing requests; aborted after FETCH_MS, it is an error the next poll recovers from
    const init = { headers: { "X-Sgim-Token": token }, signal: AbortSignal.timeout(FETCH_MS) };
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
    const box = $("status");
    box.textContent = text ? `${new Date().toLocaleTimeString()} — ${text}` : "";
    box.className = error ? "error" : "";
    clearTimeout(statusTimer);
    if (text && !error) statusTimer = setTimeout(() => { box.textContent = ""; }, 30000);
  }

  // -- numbers in the environment's units ------------------------------------------------------------------
  const format = {
    spec(space) {
      const s = (scene && scene.outcomes[space]) || {};
      const labels = s.labels || [], units = s.units || [];
      return { ...s, labels, units, axis: (i) => `${labels[i] || `${space} ${i + 1}`}${units[i] ? ` (${units[i]})` : ""}` };
    },
    number(v, unit) {
      const digits = unit === "rad" ? 3 : Math.abs(v) >= 100 ? 0 : 2;
      return v.toFixed(digits).replace("-", "−") + (unit ? ` ${unit}` : "");
    },
    short(v) { return (Math.abs(v) >= 10 ? v.toFixed(0) : v.toFixed(1)).replace("-", "−"); },
    value(space, values) {
      const s = format.spec(space);
      if (s.path) {
        const n = values.length / s.path, x = values[(n - 1) * s.path], y = values[(n - 1) * s.path + 1];
        return `a path of ${n} points ending at (${format.number(x)}, ${format.number(y)})`;
      }
      return values.map((v, i) => {
        const degrees = s.degrees && s.units[i] === "rad" ? ` (${(v * 180 / Math.PI).toFixed(1)}°)` : "";
        return `${s.labels[i] || ""} ${format.number(v, s.units[i])}${degrees}`.trim();
      }).join(", ");
    },
    distance(space, d) {
      const s = format.spec(space), unit = s.path ? "" : s.units[0] || "";
      const degrees = s.degrees && unit === "rad" ? ` (${(d * 180 / Math.PI).toFixed(1)}°)` : "";
      return format.number(d, unit) + degrees;
    },
  };

  // -- drawing -------------------------------------------------------------------------------------------
  const aimOn = () => !!(scene && scene.aim && optionsNow()[scene.aim.option]);
  const requested = () => request && request.space;

  function shown() {                           // the preview's outcomes to draw: the one asked for, else all
    if (!preview) return [];
    const space = requested();
    return Object.entries(preview.drawing).filter(([k]) => !space || k === space);
  }

  function draw() {
    if (!view) return;
    view.clear();
    view.axes();
    view.clip(() => {
      view.stroke(scene.still, "#999", 2);
      if (preview) view.stroke(preview.trail, "rgba(44,160,44,0.55)", 1.5, [4, 3]);
      if (request) {
        view.stroke(request.drawing, "#d62728", 2.5, [7, 4]);
        const last = request.drawing[request.drawing.length - 1];
        if (last && last.length) view.text(...last[last.length - 1], "goal", "#d62728");
      }
      for (const [, lines] of shown()) view.stroke(lines, "#2ca02c", 2.5);
      if (trace) view.stroke([trace.points], "rgba(31,119,180,0.6)", 2);
      if (aimOn() && handles) drawHandles();
      if (dragging && scene.handle && pointer && !aimOn()) {
        const [px, py] = scene.handle.pivot, a = Math.atan2(pointer[1] - py, pointer[0] - px), L = scene.handle.length;
        view.stroke([[[px, py], [px + L * Math.cos(a), py + L * Math.sin(a)]]], "#1f77b4", 5);
      } else {
        view.stroke(frame || scene.rest, "#222", 4);
      }
    });
  }

  function drawHandles() {
    const [p, q] = handles;
    view.stroke([[p, q]], "#1f77b4", 2.5);
    const ppu = view.pagePerUnit(), a = Math.atan2(q[1] - p[1], q[0] - p[0]), head = 10 / ppu;
    view.stroke([[[q[0] - head * Math.cos(a - 0.4), q[1] - head * Math.sin(a - 0.4)], q,
                  [q[0] - head * Math.cos(a + 0.4), q[1] - head * Math.sin(a + 0.4)]]], "#1f77b4", 2.5);
    if (scene.handle) view.stroke([[scene.handle.pivot, p]], "rgba(31,119,180,0.5)", 4);
    handles.forEach(([x, y], i) => view.dot(x, y, i === grabbed ? 8 : 6.5, i === 0 ? "#fff" : "#1f77b4", "#1f77b4"));
    const names = scene.aim.names || [];
    handles.forEach(([x, y], i) => names[i] && view.text(x, y, names[i], "#1f77b4"));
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

  function refit() {                           // zoom on the arm, the goal and the preview, unless zoomed by hand
    if (!view || view.manual()) return;
    const groups = [];
    if (request) groups.push(request.drawing);
    for (const [, lines] of shown()) groups.push(lines);
    if (preview) groups.push(preview.trail);            // a bounce off the wall stays in view
    if (aimOn() && handles) groups.push([handles]);
    view.fit(groups);
  }

  // -- demonstrating ---------------------------------------------------------------------------------------
  function optionsNow() {
    const out = {};
    for (const box of $("options").querySelectorAll("input")) out[box.name] = box.checked;
    return out;
  }

  function clear() {
    trace = null; preview = null; frame = null; playing++; animating = false;
    $("outcome").innerHTML = "";
    $("submit").disabled = true;
    draw();
  }

  function body() {
    const points = aimOn() ? handles : trace.points, times = aimOn() ? handles.map(() => 0) : trace.times;
    const out = { trace: { points, times }, options: optionsNow() };
    if (request) out.request = request.id;
    return out;
  }

  async function runPreview(final) {
    if (!aimOn() && !trace) return;
    const mine = ++wanted;
    if (busy) { queued = true; return; }
    busy = true;
    try {
      const sent = body();
      const data = await api("/api/preview", sent);
      preview = data;
      preview.sent = sent;                              // what Submit sends: exactly the movement previewed
      const latest = mine === wanted && !queued;        // no newer movement since: its handles may snap
      if (data.handles && grabbed === null && latest) handles = data.handles;     // where the handles really are
      showOutcome();
      $("submit").disabled = !request;
      if (final) { refit(); play(); } else { frame = data.frames[data.frames.length - 1]; draw(); }
    } catch (error) { preview = null; say(error.message, true); draw(); }
    busy = false;
    if (queued) { queued = false; runPreview(final || grabbed === null); }
  }

  function showOutcome() {
    const box = $("outcome");
    box.innerHTML = "";
    const space = requested(), d = preview.distance;
    const order = Object.keys(preview.outcomes).sort((a, b) => (b === space) - (a === space));
    if (space && !(space in preview.outcomes)) {
      const line = document.createElement("div");
      line.className = "miss";
      line.textContent = `This movement produces no "${space}" outcome.`;
      box.append(line);
    }
    for (const k of order) {
      const line = document.createElement("div");
      line.dataset.space = k;
      line.className = k === space ? "asked" : "other";
      const shown = format.value(k, preview.outcomes[k]);
      let text = shown.startsWith(k + " ") ? shown : `${k}: ${shown}`;      // "direction 1.78 rad", not twice
      if (d && d.space === k && d.produced) {
        const s = format.spec(k);
        const parts = s.path ? "" : " (" + d.difference.map((v, i) => `Δ ${s.labels[i] || ""} ${v >= 0 ? "+" : ""}` +
          format.number(v, s.units[i])).join(", ") + ")";
        text += ` — ${format.distance(k, d.value)} from the goal${parts}`;
      }
      line.textContent = text;
      box.append(line);
    }
  }

  function grabAt(event) {                          // the handle under the pointer (within HIT_PX), if any
    if (!handles) return null;
    let best = null, bestGap = HIT_PX;
    handles.forEach(([x, y], i) => {
      const [px, py] = view.toPage(x, y), gap = Math.hypot(px - event.clientX, py - event.clientY);
      if (gap <= bestGap) { best = i; bestGap = gap; }
    });
    return best;
  }

  canvas.addEventListener("pointerdown", (event) => {
    if (!scene) return;
    wake();
    canvas.setPointerCapture(event.pointerId);
    if (aimOn()) {
      grabbed = grabAt(event);
      if (grabbed !== null) { playing++; animating = false; draw(); }
      return;
    }
    clear();
    dragging = true;
    pointer = view.eventWorld(event);
    trace = { points: [pointer], times: [0], t0: performance.now() };
    draw();
  });
  canvas.addEventListener("pointermove", (event) => {
    if (!scene) return;
    const here = view.eventWorld(event);
    $("pointer").textContent = `${scene.axes.x}: ${format.number(here[0])}   ${scene.axes.y}: ${format.number(here[1])}`;
    if (grabbed !== null) {
      handles[grabbed] = here;
      lastHandle = grabbed;
      draw();
      runPreview(false);
      return;
    }
    if (!dragging) return;
    pointer = here;
    if (trace.points.length >= MAX_POINTS) {          // keep every other point: the shape stays, the body stays small
      trace.points = trace.points.filter((_, i) => i % 2 === 0);
      trace.times = trace.times.filter((_, i) => i % 2 === 0);
    }
    trace.points.push(pointer);
    trace.times.push((performance.now() - trace.t0) / 1000);
    draw();
  });
  canvas.addEventListener("pointerup", () => {
    if (grabbed !== null) { grabbed = null; runPreview(true); return; }
    if (!dragging) return;
    dragging = false;
    if (trace.points.length < 2) { clear(); return; }
    runPreview(true);
  });
  canvas.addEventListener("wheel", (event) => {
    event.preventDefault();
    const rect = canvas.getBoundingClientRect();
    view.zoom(event.deltaY < 0 ? 1.25 : 0.8, (event.clientX - rect.left) * canvas.width / rect.width,
              (event.clientY - rect.top) * canvas.height / rect.height);
    draw();
  }, { passive: false });
  document.addEventListener("keydown", (event) => {      // arrow keys nudge the last handle moved, a quarter pixel
    if (!aimOn() || !handles || !event.key.startsWith("Arrow") || event.target.tagName === "INPUT") return;
    event.preventDefault();
    const i = lastHandle, step = (event.shiftKey ? 8 : 1) * NUDGE_PX / view.pagePerUnit();
    const [dx, dy] = { ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step] }[event.key];
    handles[i] = [handles[i][0] + dx, handles[i][1] + dy];
    runPreview(true);
  });
  $("zoom-in").addEventListener("click", () => { view.zoom(1.5); draw(); });
  $("zoom-out").addEventListener("click", () => { view.zoom(1 / 1.5); draw(); });
  $("zoom-fit").addEventListener("click", () => { view.fit([]); refit(); draw(); });

  // a request answered or declined leaves the page at once (the next poll confirms it), and so does the movement
  // submitted for it; but a poll that came back while the answer was on its way may already show the next
  // request: that one, and whatever the person has begun for it, stay
  function settled(id, movement) {
    done.add(id);
    if (!request || request.id === id) { showRequest(null); if (movement) clear(); }
    poll();
  }

  $("submit").addEventListener("click", async () => {
    if (!request || !preview) return;
    try {
      const { trace: drawn, options } = preview.sent;
      const answer = await api("/api/answer", { trace: drawn, options, request: request.id });
      say(`demonstration sent for request ${answer.request}${answer.already ? " (already taken)" : ""}`);
      settled(answer.request, true);
    } catch (error) { say(error.message, true); }
  });
  $("decline").addEventListener("click", async () => {
    if (!request) return;
    try {
      const answer = await api("/api/decline", { request: request.id });
      say(`request ${answer.request} declined`);
      settled(answer.request, false);
    } catch (error) { say(error.message, true); }
  });
  $("clear").addEventListener("click", clear);
  $("options").addEventListener("change", () => {
    if (aimOn()) { trace = null; handles = handles || scene.aim.points.map((p) => p.slice()); runPreview(true); }
    else if (trace) runPreview(true);
    else { preview = null; $("outcome").innerHTML = ""; }
    hint(); refit(); draw();
  });

  function hint() {
    $("hint").textContent = aimOn() ? scene.aim.hint || "" : scene.hint || "Drag a movement and let go.";
  }

  // -- requests, notifications, the live view ------------------------------------------------------------------
  function wake() {                                       // sound needs a gesture on the page first
    if (!audio && window.AudioContext) audio = new AudioContext();
  }
  function chime() {
    if (!audio || !$("sound").checked) return;
    const osc = audio.createOscillator(), gain = audio.createGain();
    osc.frequency.value = 880; gain.gain.setValueAtTime(0.2, audio.currentTime);
    gain.gain.exponentialRampToValueAtTime(0.001, audio.currentTime + 0.4);
    osc.connect(gain).connect(audio.destination); osc.start(); osc.stop(audio.currentTime + 0.4);
  }

  function showRequest(next) {
    if (next && done.has(next.id)) next = null;       // answered or declined here already: a late poll's copy
    const changed = (next && next.id) !== (request && request.id);
    request = next;
    const box = $("request");
    if (!request) {
      box.className = "idle";
      delete box.dataset.request; delete box.dataset.space;
      const other = lastState && lastState.asking && lastState.asking !== lastState.you ? lastState.asking : null;
      $("ask").textContent = other ? `The learner is asking ${other}; nothing for you now.` :
        "No request for you: the learner is exploring on its own.";
      $("goal").textContent = "";
      document.title = "sgim teach";
    } else {
      box.className = "asking" + (changed ? " fresh" : "");
      box.dataset.request = request.id; box.dataset.space = request.space;
      $("ask").textContent = `The learner asks you${lastState && lastState.you ? ` (${lastState.you})` : ""}: show ` +
        `a "${request.space}" outcome near the goal drawn in red. ${Math.ceil(request.seconds_left)} s left.`;
      $("goal").textContent = `goal — ${format.value(request.space, request.goal)}`;
      if (changed) {
        for (const input of $("options").querySelectorAll("input")) input.checked = !!request.options[input.name];
        if (aimOn()) handles = handles || scene.aim.points.map((p) => p.slice());
        hint();
        if (view.manual()) view.fit([]);
        if (notified !== request.id) { notified = request.id; chime(); }
        document.title = `● request: ${request.space} — sgim teach`;
        if (preview) runPreview(true);
      }
    }
    $("decline").disabled = !request;
    $("submit").disabled = !(request && preview);
    if (changed) { refit(); draw(); }
  }

  function announce(history) {                            // say what became of this person's requests
    for (const r of history) {
      if (r.teacher !== (lastState && lastState.you) || known[r.id] === r.status) continue;
      const before = known[r.id];
      known[r.id] = r.status;
      if (!primed) continue;                              // what happened before the page opened is history
      if (r.status === "withdrawn") {
        say(r.note === "absent" ? `request ${r.id} was withdrawn: your page was away` :
          `request ${r.id} timed out: it was not answered within ${r.seconds < 1 ? r.seconds.toFixed(2) : Math.round(r.seconds)} s`, true);
      } else if (r.status === "answered" && before !== "answered") {
        say(`request ${r.id}: your demonstration was taken` + (r.error !== null && r.error !== undefined ?
          ` (its outcome ${format.distance(r.space, r.error)} from the goal)` : ""));
      } else if (r.status === "no-outcome") {
        say(`request ${r.id}: the movement produced no outcome`, true);
      }
    }
  }

  // one poll at a time, in order: two in flight could answer out of order, and an older state would bring back
  // (or take away) a request for a moment, re-zooming the scene under the person's hand
  let polling = null, again = false;
  function poll() {
    if (polling) { again = true; return polling; }
    polling = (async () => {
      do { again = false; await pollOnce(); } while (again);
      polling = null;
    })();
    return polling;
  }

  async function pollOnce() {
    try {
      const state = await api("/api/state");
      lastState = state;
      $("who").textContent = state.you ? `you are ${state.you}` : "watching (this page cannot teach)";
      $("progress").textContent = `${state.condition || ""} · ${state.movements ?? 0} / ${state.budget ?? "?"} ` +
        `movements · ${state.status}`;
      announce(state.history || []);
      primed = true;
      showRequest(state.request);
      window.SgimLive.render(state, format);
    } catch (error) { say(error.message, true); }
  }

  async function start() {
    try {
      scene = await api("/api/scene");
    } catch (error) { say(error.message, true); return; }
    view = window.SgimScene(canvas, scene);
    for (const option of scene.options) {
      const label = document.createElement("label"), input = document.createElement("input");
      input.type = "checkbox"; input.name = option.name;
      label.append(input, document.createTextNode(" " + option.label));
      $("options").append(label);
    }
    hint();
    window.addEventListener("resize", () => { view.resize(); refit(); draw(); });
    window.addEventListener("pagehide", () => {
      fetch("/api/leave", { method: "POST", keepalive: true, body: "{}",
                            headers: { "X-Sgim-Token": token, "Content-Type": "application/json" } });
    });
    document.addEventListener("click", wake);
    draw();
    await poll();
    setInterval(poll, POLL_MS);
  }

  // for tests and scripts: where a point of the scene is on the page, and what the page holds
  window.sgim = {
    toPage: (x, y) => view.toPage(x, y),
    ready: () => scene !== null && lastState !== null,
    preview: () => preview,
    animating: () => animating,
    request: () => request,
    busy: () => busy || queued || grabbed !== null,
    aim: () => aimOn() && handles ? { points: handles.map((p) => p.slice()), scale: scene.aim.scale } : null,
    quiet: () => { playing++; animating = false; },
    view: () => view.box(),
    state: () => lastState,
  };
  start();
})();
