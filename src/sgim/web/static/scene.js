// The scene of `sgim teach`: world coordinates (the environment's units) <-> canvas pixels, a view that zooms on
// what matters (the arm, the goal, the preview) or where the person zooms, axes with units, and the drawing
// primitives. No physics: everything drawn comes from the server.
"use strict";
window.SgimScene = (canvas, scene) => {
  const ctx = canvas.getContext("2d");
  const MARGIN = { left: 52, right: 12, top: 10, bottom: 34 };   // canvas px kept for the axes
  let box = scene.focus.slice(), view = null, manual = false;

  function resize() {
    const ratio = window.devicePixelRatio || 1, width = canvas.clientWidth || 900;
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(Math.min(580, Math.max(320, width * 0.62)) * ratio);
    layout();
  }

  function layout() {
    const w = canvas.width - MARGIN.left - MARGIN.right, h = canvas.height - MARGIN.top - MARGIN.bottom;
    const [x0, y0, x1, y1] = box;
    const s = Math.min(w / (x1 - x0), h / (y1 - y0));
    const mx = (w - s * (x1 - x0)) / 2, my = (h - s * (y1 - y0)) / 2;
    view = { s, ox: MARGIN.left + mx - s * x0, oy: MARGIN.top + h - my + s * y0 };
  }
  const toCanvas = (x, y) => [view.ox + view.s * x, view.oy - view.s * y];
  const toWorld = (cx, cy) => [(cx - view.ox) / view.s, (view.oy - cy) / view.s];

  function bounds(lines) {
    const out = [Infinity, Infinity, -Infinity, -Infinity];
    for (const line of lines) for (const [x, y] of line) {
      out[0] = Math.min(out[0], x); out[1] = Math.min(out[1], y); out[2] = Math.max(out[2], x); out[3] = Math.max(out[3], y);
    }
    return out;
  }

  // Zoom on the focus (the arm's reach) and every given group of polylines, padded, within the scene's view.
  function fit(groups) {
    const b = scene.focus.slice();
    for (const lines of groups) {
      const g = bounds(lines);
      if (!isFinite(g[0])) continue;
      b[0] = Math.min(b[0], g[0]); b[1] = Math.min(b[1], g[1]); b[2] = Math.max(b[2], g[2]); b[3] = Math.max(b[3], g[3]);
    }
    const pad = 0.08 * Math.max(b[2] - b[0], b[3] - b[1]);
    const [v0, w0, v1, w1] = scene.view;
    box = [Math.max(v0, b[0] - pad), Math.max(w0, b[1] - pad), Math.min(v1, b[2] + pad), Math.min(w1, b[3] + pad)];
    manual = false;
    layout();
  }

  // Zoom by `factor` (> 1: in) about a canvas point, the view kept inside twice the scene's.
  function zoom(factor, cx, cy) {
    const [wx, wy] = toWorld(cx ?? canvas.width / 2, cy ?? canvas.height / 2);
    const [v0, w0, v1, w1] = scene.view, span = Math.max(v1 - v0, w1 - w0);
    const width = Math.min(2 * span, Math.max(span / 500, (box[2] - box[0]) / factor));
    const height = Math.min(2 * span, Math.max(span / 500, (box[3] - box[1]) / factor));
    const fx = (wx - box[0]) / (box[2] - box[0]), fy = (wy - box[1]) / (box[3] - box[1]);
    box = [wx - fx * width, wy - fy * height, wx + (1 - fx) * width, wy + (1 - fy) * height];
    manual = true;
    layout();
  }

  function niceStep(span) {
    const raw = span / 7, power = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / power;
    return power * (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10);
  }

  function label(v, step) {
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return (Math.abs(v) < step / 2 ? 0 : v).toFixed(digits).replace("-", "−");
  }

  function axes() {
    const ratio = window.devicePixelRatio || 1;
    const [x0, y0] = toWorld(MARGIN.left, canvas.height - MARGIN.bottom);
    const [x1, y1] = toWorld(canvas.width - MARGIN.right, MARGIN.top);
    ctx.save();
    ctx.font = `${11 * ratio}px "Liberation Sans", Arial, sans-serif`;
    ctx.lineWidth = 1;
    const sx = niceStep(x1 - x0), sy = niceStep(y1 - y0);
    ctx.fillStyle = "#666"; ctx.strokeStyle = "#ebebeb";
    ctx.textAlign = "center"; ctx.textBaseline = "top";
    for (let x = Math.ceil(x0 / sx) * sx; x <= x1; x += sx) {
      const [cx] = toCanvas(x, 0);
      ctx.beginPath(); ctx.moveTo(cx, MARGIN.top); ctx.lineTo(cx, canvas.height - MARGIN.bottom); ctx.stroke();
      ctx.fillText(label(x, sx), cx, canvas.height - MARGIN.bottom + 3 * ratio);
    }
    ctx.textAlign = "right"; ctx.textBaseline = "middle";
    for (let y = Math.ceil(y0 / sy) * sy; y <= y1; y += sy) {
      const [, cy] = toCanvas(0, y);
      ctx.beginPath(); ctx.moveTo(MARGIN.left, cy); ctx.lineTo(canvas.width - MARGIN.right, cy); ctx.stroke();
      ctx.fillText(label(y, sy), MARGIN.left - 4 * ratio, cy);
    }
    ctx.strokeStyle = "#999";
    ctx.strokeRect(MARGIN.left, MARGIN.top, canvas.width - MARGIN.left - MARGIN.right,
                   canvas.height - MARGIN.top - MARGIN.bottom);
    ctx.fillStyle = "#333"; ctx.textAlign = "center"; ctx.textBaseline = "bottom";
    ctx.fillText(scene.axes.x || "x", (MARGIN.left + canvas.width - MARGIN.right) / 2, canvas.height - 1);
    ctx.translate(12 * ratio, (MARGIN.top + canvas.height - MARGIN.bottom) / 2);
    ctx.rotate(-Math.PI / 2); ctx.textBaseline = "middle";
    ctx.fillText(scene.axes.y || "y", 0, 0);
    ctx.restore();
  }

  function stroke(lines, color, width, dash) {
    const ratio = window.devicePixelRatio || 1;
    ctx.strokeStyle = color;
    ctx.lineWidth = width * ratio;
    ctx.setLineDash((dash || []).map((d) => d * ratio));
    for (const line of lines) {
      ctx.beginPath();
      line.forEach(([x, y], i) => { const [cx, cy] = toCanvas(x, y); i ? ctx.lineTo(cx, cy) : ctx.moveTo(cx, cy); });
      ctx.stroke();
    }
    ctx.setLineDash([]);
  }

  function dot(x, y, radius, fill, edge) {
    const ratio = window.devicePixelRatio || 1, [cx, cy] = toCanvas(x, y);
    ctx.beginPath(); ctx.arc(cx, cy, radius * ratio, 0, 2 * Math.PI);
    ctx.fillStyle = fill; ctx.fill();
    if (edge) { ctx.strokeStyle = edge; ctx.lineWidth = 1.5 * ratio; ctx.stroke(); }
  }

  function text(x, y, words, color, align) {
    const ratio = window.devicePixelRatio || 1, [cx, cy] = toCanvas(x, y);
    ctx.font = `bold ${12 * ratio}px "Liberation Sans", Arial, sans-serif`;
    ctx.textAlign = align || "left"; ctx.textBaseline = "bottom";
    ctx.lineWidth = 3 * ratio; ctx.strokeStyle = "rgba(255,255,255,0.85)"; ctx.strokeText(words, cx + 6 * ratio, cy - 4 * ratio);
    ctx.fillStyle = color; ctx.fillText(words, cx + 6 * ratio, cy - 4 * ratio);
  }

  function clip(draw) {
    ctx.save();
    ctx.beginPath();
    ctx.rect(MARGIN.left, MARGIN.top, canvas.width - MARGIN.left - MARGIN.right, canvas.height - MARGIN.top - MARGIN.bottom);
    ctx.clip();
    draw();
    ctx.restore();
  }

  function clear() { ctx.clearRect(0, 0, canvas.width, canvas.height); }

  // Scene point under a pointer event, and page point of a scene point (canvas px may differ from CSS px).
  function eventWorld(event) {
    const rect = canvas.getBoundingClientRect();
    return toWorld((event.clientX - rect.left) * canvas.width / rect.width, (event.clientY - rect.top) * canvas.height / rect.height);
  }
  function toPage(x, y) {
    const [cx, cy] = toCanvas(x, y), rect = canvas.getBoundingClientRect();
    return [rect.left + cx * rect.width / canvas.width, rect.top + cy * rect.height / canvas.height];
  }
  // Pixels per world unit on the page (CSS px), for hit tests.
  const pagePerUnit = () => view.s * canvas.getBoundingClientRect().width / canvas.width;

  resize();
  return { resize, fit, zoom, axes, stroke, dot, text, clip, clear, eventWorld, toPage, toCanvas, pagePerUnit,
           box: () => box.slice(), manual: () => manual };
};
