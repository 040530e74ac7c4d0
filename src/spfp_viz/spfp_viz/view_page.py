# ruff: noqa: E501 - the page is HTML and JavaScript, kept as written
"""The page of `./spfp view`: plain HTML and canvas 2-D drawing (no WebGL, no download), polling
/state.json ten times a second. Left: the scene in 3-D (drag to turn it; it turns slowly by itself), the
unicycle on its path in the plane z = 0 and the arm drawn through its joint origins to the wrist, on its
curve; right: eta1_a against eta1_b with the active constraint's zero set, G and e_v over time. The
body's data attributes (frames, t-first, t-last) say what the page has drawn, for the browser test."""

PAGE = r"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>spfp view</title>
<style>
 body { font: 13px sans-serif; margin: 8px; background: #fafafa; color: #222; }
 #wrap { display: flex; gap: 10px; } .col { display: flex; flex-direction: column; gap: 6px; }
 canvas { background: #fff; border: 1px solid #ccc; } pre { margin: 4px 0; }
</style></head>
<body data-frames="0">
<div id="wrap">
 <canvas id="scene" width="640" height="520"></canvas>
 <div class="col">
  <canvas id="phase" width="320" height="300"></canvas>
  <canvas id="gplot" width="320" height="100"></canvas>
  <canvas id="evplot" width="320" height="100"></canvas>
 </div>
</div>
<pre id="status">waiting for the robots' topics ...</pre>
<script>
"use strict";
let scene = null, sceneRev = -1, state = null, az = 0.6, el = 0.55, drag = null, trail = [], frames = 0;
const $ = id => document.getElementById(id);
async function getJSON(u) { const r = await fetch(u, {cache: "no-store"}); return r.json(); }
function project(p, c, w, h, scale) {
  const x = p[0] - c[0], y = p[1] - c[1], z = (p[2] || 0) - c[2];
  const xr = Math.cos(az) * x + Math.sin(az) * y, yr = -Math.sin(az) * x + Math.cos(az) * y;
  const depth = Math.cos(el) * yr + Math.sin(el) * z, up = -Math.sin(el) * yr + Math.cos(el) * z;
  const f = 1.2 / (1.2 + depth);
  return [w / 2 + scale * f * xr, h / 2 - scale * f * up];
}
function polyline(ctx, pts, close) {
  if (!pts.length) return; ctx.beginPath(); ctx.moveTo(pts[0][0], pts[0][1]);
  for (const p of pts.slice(1)) ctx.lineTo(p[0], p[1]); if (close) ctx.closePath(); ctx.stroke();
}
function drawScene() {
  const cv = $("scene"), ctx = cv.getContext("2d"), w = cv.width, h = cv.height;
  ctx.clearRect(0, 0, w, h);
  const base = state.arm ? [state.arm[0], [state.arm[0][0], state.arm[0][1], 0]] : [];
  const all = scene.curve_a.concat(scene.curve_b, base);  // the frame holds both curves and the arm's base
  if (!all.length) return;
  const lo = [0, 1, 2].map(i => Math.min(...all.map(p => p[i]))), hi = [0, 1, 2].map(i => Math.max(...all.map(p => p[i])));
  const c = [0, 1, 2].map(i => (lo[i] + hi[i]) / 2), span = Math.max(...[0, 1, 2].map(i => hi[i] - lo[i]), 0.05);
  const P = p => project(p, c, w, h, 0.8 * Math.min(w, h) / span);
  ctx.strokeStyle = "#ddd"; ctx.lineWidth = 1;  // the floor z = 0 under the unicycle
  for (let k = -4; k <= 4; k++) {
    const d = k * span / 8;
    polyline(ctx, [P([c[0] + d, c[1] - span / 2, 0]), P([c[0] + d, c[1] + span / 2, 0])]);
    polyline(ctx, [P([c[0] - span / 2, c[1] + d, 0]), P([c[0] + span / 2, c[1] + d, 0])]);
  }
  ctx.setLineDash([5, 4]); ctx.strokeStyle = "#666";
  polyline(ctx, scene.curve_a.map(P), true); polyline(ctx, scene.curve_b.map(P), true); ctx.setLineDash([]);
  ctx.strokeStyle = "#1f5fd6"; ctx.lineWidth = 1.5; polyline(ctx, trail.map(P));
  if (state.unicycle) {
    const [x, y, th] = state.unicycle, L = span / 18;
    const tri = [[x + L * Math.cos(th), y + L * Math.sin(th), 0], [x + 0.5 * L * Math.cos(th + 2.4), y + 0.5 * L * Math.sin(th + 2.4), 0],
                 [x + 0.5 * L * Math.cos(th - 2.4), y + 0.5 * L * Math.sin(th - 2.4), 0]].map(P);
    ctx.fillStyle = "#1f5fd6"; ctx.beginPath(); ctx.moveTo(...tri[0]); ctx.lineTo(...tri[1]); ctx.lineTo(...tri[2]); ctx.fill();
  }
  if (state.arm) {
    const pts = [[state.arm[0][0], state.arm[0][1], 0]].concat(state.arm).map(P);
    ctx.strokeStyle = "#e07b00"; ctx.lineWidth = 5; polyline(ctx, pts);
    ctx.fillStyle = "#333"; for (const p of pts.slice(0, -1)) { ctx.beginPath(); ctx.arc(p[0], p[1], 4, 0, 7); ctx.fill(); }
    const q = pts[pts.length - 1]; ctx.fillStyle = "#d62020"; ctx.beginPath(); ctx.arc(q[0], q[1], 5, 0, 7); ctx.fill();
  }
}
function axes(ctx, w, h, label) { ctx.clearRect(0, 0, w, h); ctx.fillStyle = "#222"; ctx.fillText(label, 6, 12); }
function drawPhase() {
  const cv = $("phase"), ctx = cv.getContext("2d"), w = cv.width, h = cv.height, m = 24;
  axes(ctx, w, h, "eta1_a vs eta1_b; zero set of " + (scene.constraint || "?"));
  if (!scene.la || !scene.lb) return;
  const X = a => m + (w - 2 * m) * a / scene.la, Y = b => h - m - (h - 2 * m) * b / scene.lb;
  ctx.strokeStyle = "#999"; ctx.strokeRect(m, m, w - 2 * m, h - 2 * m);
  ctx.fillStyle = "#2a9d2a"; for (const [a, b] of scene.zero_set) ctx.fillRect(X(a) - 1, Y(b) - 1, 2, 2);
  const [ea, eb] = state.eta;
  if (ea !== null && eb !== null) { ctx.fillStyle = "#d62020"; ctx.beginPath(); ctx.arc(X(ea), Y(eb), 5, 0, 7); ctx.fill(); }
}
function drawSeries(id, k, label) {
  const cv = $(id), ctx = cv.getContext("2d"), w = cv.width, h = cv.height, H = state.history;
  axes(ctx, w, h, label);
  if (H.length < 2) return;
  const t0 = H[0][0], t1 = H[H.length - 1][0], vmax = Math.max(1e-12, ...H.map(r => Math.abs(r[k])));
  ctx.strokeStyle = "#bbb"; polyline(ctx, [[0, h / 2], [w, h / 2]]);
  ctx.strokeStyle = k === 1 ? "#6a3d9a" : "#1f5fd6"; ctx.lineWidth = 1.2;
  polyline(ctx, H.map(r => [w * (r[0] - t0) / Math.max(t1 - t0, 1e-9), h / 2 - 0.45 * h * r[k] / vmax]));
  ctx.fillStyle = "#222"; ctx.fillText("max |.| " + vmax.toExponential(2), w - 110, 12);
}
async function tick() {
  try {
    state = await getJSON("state.json");
    if (!scene || state.scene_rev !== sceneRev) { scene = await getJSON("scene.json"); sceneRev = state.scene_rev;
      document.body.dataset.zeroSet = scene.constraint || ""; }
    if (state.t !== null && state.unicycle) {
      frames += 1;
      const b = document.body.dataset;
      b.frames = frames; b.tLast = state.t; if (!b.tFirst) b.tFirst = state.t;
      b.unicycle = state.unicycle.slice(0, 2).map(v => v.toFixed(5)).join(",");
      trail.push([state.unicycle[0], state.unicycle[1], 0]); if (trail.length > 600) trail.shift();
      const st = state.status || {};
      $("status").textContent = "t = " + state.t.toFixed(3) + " s   constraint " + (st.constraint || "?") +
        "   G = " + (st.g ?? NaN).toExponential(3) + "   e_v = " + (1e3 * (st.e_v ?? NaN)).toFixed(4) + " mm/s" +
        "   team " + ["synchronized", "peer lost", "plant lost"][st.team ?? 0] + "   frames " + frames;
    }
    drawScene(); drawPhase(); drawSeries("gplot", 1, "G(t)"); drawSeries("evplot", 2, "e_v(t) [m/s]");
  } catch (err) { $("status").textContent = "no data yet (" + err + ")"; }
  if (!drag) az += 0.002;
  setTimeout(tick, 100);
}
$("scene").addEventListener("mousedown", e => drag = [e.clientX, e.clientY, az, el]);
window.addEventListener("mouseup", () => drag = null);
window.addEventListener("mousemove", e => { if (drag) { az = drag[2] - 0.01 * (e.clientX - drag[0]);
  el = Math.max(0.05, Math.min(1.5, drag[3] + 0.01 * (e.clientY - drag[1]))); } });
tick();
</script></body></html>
"""
