// The live view's script: listens to /events (server-sent events: one `layout` per
// plan, then a `frame` per refresh), keeps only the newest frame and draws it on the
// next animation frame, so a slow page skips frames instead of falling behind.
// Every agent's table row carries data-agent, data-events, data-x and data-y, and
// #status carries data-phase, data-frames and data-instant, for scripts and tests,
// and data-frame-ms and data-draw-ms: the longest a frame took to file and to draw.
"use strict";

const $ = (id) => document.getElementById(id);
const canvas = $("canvas");
const ctx = canvas.getContext("2d");
let layout = null;
let frame = null;
let prev = null;
let frames = 0;
let arrivals = [];
let trails = [];
let flashUntil = [];
let bounds = null;
let dirty = true;
let rows = [];
let adjacency = [];
let lastText = 0;
const FLASH_MS = 250;

function fmt(x, digits) {
  if (x === null || x === undefined) return "–";
  if (Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-3 && x !== 0)) return x.toExponential(2);
  return x.toFixed(digits === undefined ? 3 : digits);
}

function grow(b, p) {
  if (!p) return b;
  if (!b) return { x0: p[0], x1: p[0], y0: p[1], y1: p[1] };
  return { x0: Math.min(b.x0, p[0]), x1: Math.max(b.x1, p[0]),
           y0: Math.min(b.y0, p[1]), y1: Math.max(b.y1, p[1]) };
}

function onLayout(l) {
  layout = l;
  frame = null;
  prev = null;
  trails = l.nominal.map(() => []);
  flashUntil = l.nominal.map(() => 0);
  adjacency = l.nominal.map(() => []);
  l.edges.forEach(([a, b], e) => { adjacency[a - 1].push(e); adjacency[b - 1].push(e); });
  bounds = null;
  l.nominal.forEach((p) => { bounds = grow(bounds, p); });
  l.segments.forEach((s) => s.targets.forEach((p) => { bounds = grow(bounds, p); }));
  $("scenario").textContent = l.scenario;
  $("config").textContent = l.config;
  $("mode").textContent = `${l.mode}, ${l.rule} rule, ${l.scheme}-based, dt ${l.dt} s`;
  $("plan").textContent = `${l.plan_index + 1} of ${l.plans.length}: ${l.plans.join(", ")}`;
  $("axes").textContent = `Plane shown: ${l.axes_label}.`;
  $("positions").textContent = l.positions;
  const body = $("agent-rows");
  body.textContent = "";
  rows = l.nominal.map((_, i) => {
    const tr = document.createElement("tr");
    const id = i + 1;
    tr.dataset.agent = String(id);
    tr.dataset.events = "0";
    if (l.leader[i]) tr.className = "leader";
    const paper = l.paper ? String(l.paper[i]) : "–";
    tr.innerHTML = `<td>${id}${l.leader[i] ? " L" : ""}</td><td class="ev">0</td>` +
      `<td>${paper}</td><td class="rate">0</td><td class="alive">–</td>` +
      `<td class="x">–</td><td class="y">–</td>`;
    body.appendChild(tr);
    return { tr, ev: tr.querySelector(".ev"), rate: tr.querySelector(".rate"),
             alive: tr.querySelector(".alive"), x: tr.querySelector(".x"),
             y: tr.querySelector(".y"), last: {} };
  });
  dirty = true;
}

function set(row, key, cell, text) {
  if (row.last[key] !== text) { row.last[key] = text; cell.textContent = text; }
}

function onFrame(f) {
  if (!layout) return;
  const now = performance.now();
  frames += 1;
  arrivals.push(now);
  while (arrivals.length && now - arrivals[0] > 1000) arrivals.shift();
  const n = layout.nominal.length;
  const keep = Math.max(8, Math.min(400, Math.floor(10000 / n)));
  // The table's text: every frame up to 200 agents, at most once a second above
  // (and always the final one); the data-* attributes follow every frame.
  const showText = n <= 200 || f.phase !== "running" || now - lastText > 1000;
  if (showText) lastText = now;
  for (let i = 0; i < n; i++) {
    const x = f.x[i], y = f.y[i];
    if (x !== null && y !== null) {
      const t = trails[i];
      const last = t[t.length - 1];
      if (!last || last[0] !== x || last[1] !== y) {
        t.push([x, y]);
        if (t.length > keep) t.splice(0, t.length - keep);
      }
      bounds = grow(bounds, [x, y]);
    }
    if (prev && f.samples[i] > prev.samples[i]) flashUntil[i] = now + FLASH_MS;
    const r = rows[i];
    const ev = String(f.events[i]);
    if (r.tr.dataset.events !== ev) r.tr.dataset.events = ev;
    const xs = x === null ? "" : String(x), ys = y === null ? "" : String(y);
    if (r.tr.dataset.x !== xs) { r.tr.dataset.x = xs; r.tr.dataset.y = ys; }
    if (showText) {
      set(r, "ev", r.ev, ev);
      set(r, "rate", r.rate, f.rate[i].toFixed(0));
      set(r, "alive", r.alive, f.alive[i] ? "yes" : "no");
      set(r, "x", r.x, fmt(x, 2));
      set(r, "y", r.y, fmt(y, 2));
    }
    const dead = f.phase === "running" && !f.alive[i];
    if (r.dead !== dead) { r.dead = dead; r.tr.classList.toggle("dead", dead); }
  }
  const st = $("status");
  st.dataset.phase = f.phase;
  st.dataset.frames = String(frames);
  st.dataset.instant = String(f.instant);
  $("phase").textContent = f.phase;
  $("clock").textContent = `t = ${(f.instant * layout.dt).toFixed(2)} s`;
  $("instants").textContent = `${f.instant} of ${f.steps}`;
  $("targets").innerHTML = layout.segments.map((s, i) =>
    `<span class="${i === f.segment ? "cur" : ""}">${s.scenario} from ` +
    `${(s.start_step * layout.dt).toFixed(2)} s</span>`).join(" → ");
  $("errors").textContent = f.errors
    ? `leaders ${fmt(f.errors.leader)}, followers ${fmt(f.errors.follower)}` : "–";
  $("final").textContent = f.final_errors
    ? `leaders ${fmt(f.final_errors.leader)}, followers ${fmt(f.final_errors.follower)} (report.json)`
    : "–";
  const age = f.phase === "running" ? `, ${Date.now() - f.built_unix_ms} ms old` : "";
  $("frames").textContent = `${arrivals.length}/s (server every ${f.period_ms} ms), ` +
    `#${f.seq}${age}`;
  const notes = $("notes");
  const text = f.notes.concat(f.rejected ? [`${f.rejected} samples rejected`] : []);
  if (notes.dataset.text !== text.join("\n")) {
    notes.dataset.text = text.join("\n");
    notes.innerHTML = "";
    text.forEach((t) => { const li = document.createElement("li"); li.textContent = t; notes.appendChild(li); });
  }
  prev = f;
  frame = f;
  dirty = true;
  const took = performance.now() - now;
  st.dataset.frameMs = Math.max(took, Number(st.dataset.frameMs || 0)).toFixed(1);
}

// Redraws: on every new frame, and while edges fade after a sample (at most every
// 40 ms; not at all for large swarms, whose flashes hold until the next frame).
// Everything of one style is one path, so a 1000-agent frame is a few strokes.
let lastDraw = 0;
function draw() {
  requestAnimationFrame(draw);
  const now = performance.now();
  if (!layout || !bounds) return;
  const n = layout.nominal.length;
  const fading = n <= 200 && flashUntil.some((t) => t > now) && now - lastDraw > 40;
  if (!dirty && !fading) return;
  dirty = false;
  lastDraw = now;
  const W = canvas.width, H = canvas.height, pad = 30;
  const spanX = Math.max(bounds.x1 - bounds.x0, 1e-9), spanY = Math.max(bounds.y1 - bounds.y0, 1e-9);
  const s = Math.min((W - 2 * pad) / spanX, (H - 2 * pad) / spanY);
  const ox = (W - s * spanX) / 2, oy = (H - s * spanY) / 2;
  const X = (x) => ox + (x - bounds.x0) * s;
  const Y = (y) => H - (oy + (y - bounds.y0) * s);
  ctx.clearRect(0, 0, W, H);
  const r = n > 200 ? 2 : n > 50 ? 3 : 6;
  const edgePath = (points, edges) => {
    ctx.beginPath();
    edges.forEach(([a, b]) => {
      const p = points(a - 1), q = points(b - 1);
      if (p && q) { ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); }
    });
    ctx.stroke();
  };
  // Nominal formation: dashed grey.
  ctx.setLineDash([3, 3]);
  ctx.strokeStyle = "#bdbdbd";
  ctx.lineWidth = 1;
  edgePath((i) => [X(layout.nominal[i][0]), Y(layout.nominal[i][1])], layout.edges);
  ctx.setLineDash([]);
  // Target formation in force: green rings.
  const seg = layout.segments[frame ? frame.segment : 0];
  ctx.strokeStyle = "#43a047";
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  seg.targets.forEach((p) => {
    ctx.moveTo(X(p[0]) + r + 3, Y(p[1]));
    ctx.arc(X(p[0]), Y(p[1]), r + 3, 0, 2 * Math.PI);
  });
  ctx.stroke();
  if (!frame) return;
  const pos = (i) => (frame.x[i] === null ? null : [X(frame.x[i]), Y(frame.y[i])]);
  // Trails.
  ctx.strokeStyle = "rgba(30,136,229,0.35)";
  ctx.lineWidth = 1;
  ctx.beginPath();
  trails.forEach((t) => {
    if (t.length < 2) return;
    ctx.moveTo(X(t[0][0]), Y(t[0][1]));
    for (let k = 1; k < t.length; k++) ctx.lineTo(X(t[k][0]), Y(t[k][1]));
  });
  ctx.stroke();
  // The graph between the agents now; an agent's edges flash after its sample
  // (four shades of fading, one path each).
  ctx.strokeStyle = "rgba(120,144,156,0.5)";
  edgePath(pos, layout.edges);
  const shades = [[], [], [], []];
  for (let i = 0; i < n; i++) {
    const left = n <= 200 ? (flashUntil[i] - now) / FLASH_MS : (flashUntil[i] > now ? 1 : 0);
    if (left <= 0) continue;
    const bucket = shades[Math.min(3, Math.floor(left * 4))];
    adjacency[i].forEach((e) => bucket.push(layout.edges[e]));
  }
  ctx.lineWidth = n > 200 ? 1.5 : 2.5;
  shades.forEach((edges, k) => {
    if (!edges.length) return;
    ctx.strokeStyle = `rgba(255,152,0,${((k + 1) / 4).toFixed(2)})`;
    edgePath(pos, edges);
  });
  // Agents: leaders as red squares, followers as blue dots; the dead hollow.
  for (const leader of [false, true]) {
    for (const alive of [true, false]) {
      ctx.fillStyle = ctx.strokeStyle = leader ? "#e53935" : "#1e88e5";
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (let i = 0; i < n; i++) {
        const p = pos(i);
        if (!p || layout.leader[i] !== leader || frame.alive[i] !== alive) continue;
        if (leader) ctx.rect(p[0] - r, p[1] - r, 2 * r, 2 * r);
        else { ctx.moveTo(p[0] + r, p[1]); ctx.arc(p[0], p[1], r, 0, 2 * Math.PI); }
      }
      if (alive) ctx.fill(); else ctx.stroke();
    }
  }
  const st = $("status");
  st.dataset.drawMs = Math.max(performance.now() - now, Number(st.dataset.drawMs || 0)).toFixed(1);
  if (n <= 50) {
    ctx.font = "11px sans-serif";
    ctx.fillStyle = "#263238";
    for (let i = 0; i < n; i++) {
      const p = pos(i);
      if (p) ctx.fillText(`${i + 1}${layout.leader[i] ? "L" : ""}`, p[0] + r + 2, p[1] - r - 1);
    }
  }
}

function connect() {
  const es = new EventSource("/events");
  es.addEventListener("layout", (e) => onLayout(JSON.parse(e.data)));
  es.addEventListener("frame", (e) => onFrame(JSON.parse(e.data)));
  es.onopen = () => { $("conn").textContent = "connected"; };
  es.onerror = () => {
    // The server went away (the run ended and the coordinator exited): keep the
    // final state on the page; EventSource retries by itself.
    $("conn").textContent = "disconnected (the page keeps the last state)";
  };
}

connect();
requestAnimationFrame(draw);
