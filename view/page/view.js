// The Formation live view (docs/view.md). One page for a live run (server-sent events from
// /api/stream) and a replay (/api/frames); both draw the same frames.
"use strict";

const state = {
  run: null,          // /api/run
  frame: null,        // the frame on screen
  frames: 0,          // frames received (live) or shown (replay)
  hist: [],           // metric rows [t, formation rms, tracking rms, leader x, leader y]
  bounds: null,       // world box kept so far {x0, x1, y0, y1}
  replay: null,       // {frames: [...], hist: [...], index, playing, last}
  ended: false,
  lastDraw: 0,
};
window.formationView = state;  // read by the browser test

const $ = (id) => document.getElementById(id);

function linkColour(ratio) {
  if (ratio === null || ratio === undefined) return "#9aa3ad";
  const r = Math.max(0, Math.min(1, ratio));
  // red (0) -> amber (0.5) -> green (1)
  const a = r < 0.5 ? [214, 39, 40] : [232, 180, 28];
  const b = r < 0.5 ? [232, 180, 28] : [44, 160, 44];
  const u = r < 0.5 ? r / 0.5 : (r - 0.5) / 0.5;
  const c = a.map((v, i) => Math.round(v + (b[i] - v) * u));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

function fmt(v, digits = 3) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (Math.abs(v) >= 1000 || (Math.abs(v) < 1e-3 && v !== 0)) return v.toExponential(2);
  return Number(v).toPrecision(digits);
}

function grow(b, x, y) {
  if (!Number.isFinite(x) || !Number.isFinite(y)) return b;
  if (!b) return { x0: x, x1: x, y0: y, y1: y };
  return { x0: Math.min(b.x0, x), x1: Math.max(b.x1, x), y0: Math.min(b.y0, y), y1: Math.max(b.y1, y) };
}

// ---- the XY view ----------------------------------------------------------------------------

function drawXY() {
  const cv = $("xy");
  const g = cv.getContext("2d");
  g.clearRect(0, 0, cv.width, cv.height);
  const f = state.frame;
  if (!f) return;
  // the box of everything seen so far (a steady view), or of this frame only (follow)
  const follow = $("follow").checked;
  let b = follow ? null : state.bounds;
  for (const p of f.p) b = grow(b, p[0], p[1]);
  for (const d of f.d) b = grow(b, d[0], d[1]);
  b = grow(b, f.leader[0], f.leader[1]);
  if (!follow) state.bounds = b;
  const pad = 40;
  const w = Math.max(b.x1 - b.x0, 1.0), h = Math.max(b.y1 - b.y0, 1.0);
  const s = Math.min((cv.width - 2 * pad) / w, (cv.height - 2 * pad) / h);
  const cx = (b.x0 + b.x1) / 2, cy = (b.y0 + b.y1) / 2;
  const X = (x) => cv.width / 2 + (x - cx) * s;
  const Y = (y) => cv.height / 2 - (y - cy) * s;

  // grid: 1, 2 or 5 times a power of ten, about 8 lines across
  const raw = Math.max(w, h) / 8, p10 = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * p10).find((v) => v >= raw);
  g.strokeStyle = "#eceef1"; g.fillStyle = "#8a939c"; g.lineWidth = 1; g.font = "11px system-ui";
  const xs = cx - cv.width / 2 / s, xe = cx + cv.width / 2 / s;
  const ys = cy - cv.height / 2 / s, ye = cy + cv.height / 2 / s;
  for (let x = Math.ceil(xs / step) * step; x <= xe; x += step) {
    g.beginPath(); g.moveTo(X(x), 0); g.lineTo(X(x), cv.height); g.stroke();
    g.fillText(`${+x.toFixed(6)} m`, X(x) + 2, cv.height - 4);
  }
  for (let y = Math.ceil(ys / step) * step; y <= ye; y += step) {
    g.beginPath(); g.moveTo(0, Y(y)); g.lineTo(cv.width, Y(y)); g.stroke();
    g.fillText(`${+y.toFixed(6)}`, 2, Y(y) - 2);
  }

  // the leader's path so far
  const upto = f.t;
  g.strokeStyle = "#888"; g.setLineDash([6, 4]); g.lineWidth = 1.5; g.beginPath();
  let first = true;
  for (const r of state.hist) {
    if (r[0] > upto + 1e-9) break;
    if (first) { g.moveTo(X(r[3]), Y(r[4])); first = false; } else g.lineTo(X(r[3]), Y(r[4]));
  }
  g.lineTo(X(f.leader[0]), Y(f.leader[1]));
  g.stroke(); g.setLineDash([]);

  // links: sender -> receiver, coloured by delivery, dotted when the information is stale
  const edges = state.run.edges;
  const live = f.links || state.run.link_totals || [];
  const stale = state.run.stale_s;
  // the failing links last and thicker, so that none hides under a healthy one
  const isBad = (l) => (l[0] !== null && l[0] < 0.9) || (l[1] !== null && l[1] > stale);
  const order = edges.map((_, e) => e).sort((x, y) =>
    Number(isBad(live[x] || [null, null])) - Number(isBad(live[y] || [null, null])));
  for (const e of order) {
    const [from, to] = edges[e];
    const a = f.p[from], c = f.p[to];
    if (!a || !c) continue;
    const l = live[e] || [null, null];
    g.strokeStyle = linkColour(l[0]);
    g.lineWidth = isBad(l) ? 4 : 2.2;
    g.setLineDash(l[1] !== null && l[1] > stale ? [3, 4] : []);
    // offset each direction a little so that i->j and j->i are both visible
    const dx = X(c[0]) - X(a[0]), dy = Y(c[1]) - Y(a[1]), len = Math.hypot(dx, dy) || 1;
    const ox = (-dy / len) * 2.5, oy = (dx / len) * 2.5;
    const x0 = X(a[0]) + ox, y0 = Y(a[1]) + oy, x1 = X(c[0]) + ox, y1 = Y(c[1]) + oy;
    g.beginPath(); g.moveTo(x0, y0); g.lineTo(x1, y1); g.stroke();
    // arrow head at 70 % of the way
    const mx = x0 + 0.7 * (x1 - x0), my = y0 + 0.7 * (y1 - y0), ux = dx / len, uy = dy / len;
    g.setLineDash([]); g.beginPath();
    g.moveTo(mx, my); g.lineTo(mx - 7 * ux - 4 * uy, my - 7 * uy + 4 * ux);
    g.moveTo(mx, my); g.lineTo(mx - 7 * ux + 4 * uy, my - 7 * uy - 4 * ux); g.stroke();
  }
  g.setLineDash([]);

  // desired positions, the error to them, the robots
  const halted = new Set(f.halted || []);
  for (let i = 0; i < f.p.length; ++i) {
    const p = f.p[i], d = f.d[i];
    g.strokeStyle = "#2161b0"; g.lineWidth = 1;
    g.beginPath(); g.arc(X(d[0]), Y(d[1]), f.p.length > 12 ? 4 : 6, 0, 2 * Math.PI); g.stroke();
    g.strokeStyle = "rgba(33,97,176,0.35)";
    g.beginPath(); g.moveTo(X(d[0]), Y(d[1])); g.lineTo(X(p[0]), Y(p[1])); g.stroke();
  }
  const dead = new Set(f.dead || []);
  const radius = f.p.length > 12 ? 4.5 : 7;
  for (let i = 0; i < f.p.length; ++i) {
    const p = f.p[i];
    const gone = dead.has(`agent${i}`) || dead.has(`plant${i}`);
    g.fillStyle = gone ? "#777" : halted.has(i) ? "#d62728" : "#2161b0";
    g.beginPath(); g.arc(X(p[0]), Y(p[1]), radius, 0, 2 * Math.PI); g.fill();
    if (p.length > 2 && p[2] !== null) {  // heading
      g.strokeStyle = "#fff"; g.lineWidth = 2; g.beginPath();
      g.moveTo(X(p[0]), Y(p[1])); g.lineTo(X(p[0]) + radius * Math.cos(p[2]), Y(p[1]) - radius * Math.sin(p[2])); g.stroke();
    }
    g.fillStyle = "#1d2228"; g.font = "11px system-ui";
    g.fillText(String(i), X(p[0]) + 8, Y(p[1]) - 8);
  }
  // the leader
  g.fillStyle = "#333"; g.beginPath();
  const lx = X(f.leader[0]), ly = Y(f.leader[1]);
  g.moveTo(lx, ly - 8); g.lineTo(lx + 6, ly); g.lineTo(lx, ly + 8); g.lineTo(lx - 6, ly); g.closePath(); g.fill();
}

// ---- the error plot ---------------------------------------------------------------------------

function drawPlot() {
  const cv = $("plot");
  const g = cv.getContext("2d");
  g.clearRect(0, 0, cv.width, cv.height);
  const upto = state.frame ? state.frame.t : Infinity;
  // the rows up to the frame's time (binary search), at most about 1500 of them drawn
  let lo_i = 0, hi_i = state.hist.length;
  while (lo_i < hi_i) { const m = (lo_i + hi_i) >> 1; if (state.hist[m][0] <= upto + 1e-9) lo_i = m + 1; else hi_i = m; }
  state.plotted = lo_i;
  const stride = Math.max(1, Math.ceil(lo_i / 1500));
  const rows = [];
  for (let i = 0; i < lo_i; i += stride) rows.push(state.hist[i]);
  if (lo_i > 0 && (lo_i - 1) % stride) rows.push(state.hist[lo_i - 1]);
  const L = 56, R = 10, T = 10, B = 28;
  const log = $("logy").checked;
  const T1 = state.run ? state.run.duration_s : 1;
  let lo = Infinity, hi = -Infinity;
  for (const r of rows) for (const v of [r[1], r[2]]) {
    if (!Number.isFinite(v) || (log && v <= 0)) continue;
    lo = Math.min(lo, v); hi = Math.max(hi, v);
  }
  if (!Number.isFinite(lo)) { lo = log ? 1e-3 : 0; hi = 1; }
  if (log) { lo = Math.pow(10, Math.floor(Math.log10(lo))); hi = Math.pow(10, Math.ceil(Math.log10(hi))); if (hi <= lo) hi = lo * 10; }
  else { lo = 0; hi = hi > 0 ? hi * 1.1 : 1; }
  const fy = (v) => log ? Math.log10(Math.max(v, lo)) : v;
  const X = (t) => L + (t / T1) * (cv.width - L - R);
  const Y = (v) => cv.height - B - ((fy(v) - fy(lo)) / (fy(hi) - fy(lo))) * (cv.height - T - B);
  g.strokeStyle = "#ccc"; g.fillStyle = "#666"; g.font = "11px system-ui"; g.lineWidth = 1;
  g.strokeRect(L, T, cv.width - L - R, cv.height - T - B);
  const ticks = log ? [] : [0, 0.25, 0.5, 0.75, 1].map((u) => lo + u * (hi - lo));
  if (log) for (let e = Math.log10(lo); e <= Math.log10(hi) + 1e-9; ++e) ticks.push(Math.pow(10, e));
  for (const v of ticks) {
    g.beginPath(); g.moveTo(L, Y(v)); g.lineTo(cv.width - R, Y(v)); g.strokeStyle = "#eee"; g.stroke();
    g.fillText(log ? v.toExponential(0) : fmt(v, 2), 4, Y(v) + 4);
  }
  for (let i = 0; i <= 5; ++i) {
    const t = (i / 5) * T1;
    g.fillText(`${+t.toFixed(2)} s`, X(t) - 12, cv.height - 10);
  }
  for (const [col, colour] of [[1, "#2161b0"], [2, "#d9822b"]]) {
    g.strokeStyle = colour; g.lineWidth = 1.6; g.beginPath();
    let first = true;
    for (const r of rows) {
      if (!Number.isFinite(r[col])) continue;
      if (first) { g.moveTo(X(r[0]), Y(r[col])); first = false; } else g.lineTo(X(r[0]), Y(r[col]));
    }
    g.stroke();
  }
}

// ---- counters and links -------------------------------------------------------------------------

function showCounters() {
  const f = state.frame;
  if (!f) return;
  $("c-step").textContent = f.k;
  $("c-time").textContent = `${f.t.toFixed(2)} / ${state.run.duration_s} s`;
  $("c-ef").textContent = `${fmt(f.ef)} m`;
  $("c-et").textContent = `${fmt(f.et)} m`;
  // live: the counters now; replay: the run's totals (summary.json)
  const c = f.c || state.run.totals || {};
  const suffix = f.c ? "" : " (run total)";
  $("c-deadline").textContent = c.deadline_misses === undefined || c.deadline_misses === null ? "–" : c.deadline_misses + suffix;
  $("c-drops").textContent = c.link_dropped === undefined || c.link_dropped === null ? "–" : c.link_dropped + suffix;
  $("c-halted").textContent = f.halted ? f.halted.length : "–";  // a replay does not know
  $("c-dead").textContent = (f.dead || []).length ? f.dead.join(", ") : "0";

  const edges = state.run.edges;
  const live = f.links || state.run.link_totals || [];
  $("links-note").textContent = f.links ? "(last second)" : state.run.link_totals ? "(whole run, links.csv)" : "";
  const rows = edges.map((e, i) => ({ e, l: live[i] || [null, null] }))
    .sort((a, b) => (a.l[0] ?? 2) - (b.l[0] ?? 2) || (b.l[1] ?? 0) - (a.l[1] ?? 0)).slice(0, 8);
  const body = $("links").querySelector("tbody");
  body.textContent = "";
  for (const { e, l } of rows) {
    const tr = document.createElement("tr");
    const bad = l[0] !== null && l[0] < 0.9;
    tr.innerHTML = `<td>${e[0]} → ${e[1]}</td><td class="${bad ? "bad" : ""}">${l[0] === null ? "–" : (100 * l[0]).toFixed(0) + " %"}</td>` +
      `<td>${l[1] === null ? "–" : (1000 * l[1]).toFixed(l[1] < 0.01 ? 1 : 0) + " ms"}</td>`;
    body.appendChild(tr);
  }
}

function showFaultLog() {
  const faults = state.run.faults;
  if (!faults) return;
  const list = $("fault-log-list");
  list.textContent = "";
  for (const f of faults) {
    const li = document.createElement("li");
    li.textContent = `t = ${Number(f.t_s).toFixed(2)} s · ${f.source || "?"} · ${f.command}`;
    if (state.frame && f.t_s <= state.frame.t) li.className = "past";
    list.appendChild(li);
  }
}

function render() {
  const t0 = performance.now();
  drawXY();
  drawPlot();
  showCounters();
  showFaultLog();
  const ms = performance.now() - t0;
  state.renderMs = state.renderMs ? 0.9 * state.renderMs + 0.1 * ms : ms;  // moving average
  state.renderMaxMs = Math.max(state.renderMaxMs || 0, ms);
}

// ---- live -------------------------------------------------------------------------------------

function connect() {
  const es = new EventSource("/api/stream");
  es.addEventListener("hist", (ev) => { for (const r of JSON.parse(ev.data)) state.hist.push(r); });
  es.onmessage = (ev) => {
    state.frame = JSON.parse(ev.data);
    state.frames += 1;
    $("status").textContent = `live · ${state.frames} frames`;
    render();
  };
  es.addEventListener("end", () => {
    state.ended = true;
    es.close();
    $("mode").textContent = "ENDED"; $("mode").className = "badge ended";
    $("status").textContent = "the run has ended: its directory holds every output (formation view RUN_DIR replays it)";
    for (const b of document.querySelectorAll("#faults button")) b.disabled = true;
  });
  es.onerror = () => { if (!state.ended) $("status").textContent = "connection lost: retrying…"; };
}

async function post(path, body) {
  const out = $("f-result");
  out.className = ""; out.textContent = "sending…";
  try {
    const res = await fetch(path, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const j = await res.json();
    out.className = j.ok ? "" : "error";
    out.textContent = j.ok ? j.message : j.error;
  } catch (e) {
    out.className = "error"; out.textContent = `no answer: ${e}`;
  }
}

function faultBody(extra) {
  const link = $("f-link").value;
  const body = { kind: "neighbour" };
  if (link !== "all") { const [a, b] = link.split("-").map(Number); body.from = a; body.to = b; }
  return Object.assign(body, extra);
}

function setupControls() {
  const run = state.run;
  for (const [from, to] of run.edges) {
    const o = document.createElement("option");
    o.value = `${from}-${to}`; o.textContent = `${from} → ${to}`;
    $("f-link").appendChild(o);
  }
  for (const name of run.processes || []) {
    const o = document.createElement("option");
    o.value = name; o.textContent = name;
    $("p-name").appendChild(o);
  }
  $("f-apply").onclick = () => {
    const extra = {};
    const loss = $("f-loss").value, delay = $("f-delay").value, jitter = $("f-jitter").value;
    if (loss !== "") extra.loss_p = Number(loss);
    if (delay !== "") extra.delay_s = Number(delay) / 1000;
    if (jitter !== "") extra.jitter_s = Number(jitter) / 1000;
    if (!Object.keys(extra).length) { $("f-result").className = "error"; $("f-result").textContent = "give a loss, a delay or a jitter"; return; }
    post("/api/fault", faultBody(extra));
  };
  $("f-down").onclick = () => post("/api/fault", faultBody({ down: true }));
  $("f-up").onclick = () => post("/api/fault", faultBody({ down: false }));
  $("f-clear").onclick = () => post("/api/fault", faultBody({ clear: true }));
  $("p-kill").onclick = () => post("/api/process", { action: "kill", process: $("p-name").value });
  $("p-restart").onclick = () => post("/api/process", { action: "restart", process: $("p-name").value });
  if (!run.controls) for (const b of document.querySelectorAll("#faults button")) b.disabled = true;
  if (!run.actions) {
    $("p-kill").disabled = true; $("p-restart").disabled = true;
    $("p-kill").title = $("p-restart").title = run.actions_note || "";
  }
  if (!run.controls) $("faults").hidden = true;
}

// ---- replay -----------------------------------------------------------------------------------

function showReplay(i, playing = false) {
  const r = state.replay;
  r.index = Math.max(0, Math.min(r.frames.length - 1, i));
  state.frame = r.frames[r.index];
  if (!playing) r.clock = state.frame.t;
  state.frames += 1;
  $("slider").value = r.index;
  $("replay-time").textContent = `t = ${state.frame.t.toFixed(2)} s`;
  render();
}

function tick(now) {
  const r = state.replay;
  if (r.playing) {
    r.clock += ((now - r.last) / 1000) * Number($("speed").value);  // simulated seconds
    r.last = now;
    let i = r.index;
    while (i + 1 < r.frames.length && r.frames[i + 1].t <= r.clock) ++i;
    if (i !== r.index) showReplay(i, true);
    if (i + 1 >= r.frames.length) { r.playing = false; $("play").textContent = "▶ play"; }
  }
  requestAnimationFrame(tick);
}

async function startReplay() {
  const data = await (await fetch("/api/frames")).json();
  state.hist = data.hist;
  state.replay = { frames: data.frames, index: 0, playing: false, last: 0, clock: 0 };
  for (const f of data.frames) {  // a steady view: the box of the whole run
    for (const p of f.p) state.bounds = grow(state.bounds, p[0], p[1]);
    state.bounds = grow(state.bounds, f.leader[0], f.leader[1]);
  }
  $("replay").hidden = false;
  $("slider").max = data.frames.length - 1;
  $("slider").oninput = () => showReplay(Number($("slider").value));
  $("play").onclick = () => {
    const r = state.replay;
    if (!r.playing && r.index + 1 >= r.frames.length) showReplay(0);
    r.playing = !r.playing;
    r.last = performance.now();
    $("play").textContent = r.playing ? "❚❚ pause" : "▶ play";
  };
  $("status").textContent = `replay · ${data.frames.length} frames of ${state.run.run_dir}`;
  $("fault-log").hidden = false;
  if (!state.run.faults.length) $("fault-log-list").textContent = "none (faults.csv is empty or absent)";
  showReplay(0);
  requestAnimationFrame(tick);
}

async function main() {
  state.run = await (await fetch("/api/run")).json();
  const run = state.run;
  document.title = `Formation view: ${run.name}`;
  $("run-name").textContent = `${run.name} · ${run.robots} robots · ${run.time_mode}`;
  $("stale-ms").textContent = (1000 * run.stale_s).toFixed(0);
  $("mode").textContent = run.source === "replay" ? "REPLAY" : "LIVE";
  if (run.source === "replay") $("mode").className = "badge replay";
  $("logy").onchange = render;
  $("follow").onchange = render;
  setupControls();
  if (run.source === "replay") await startReplay(); else connect();
}

main().catch((e) => { $("status").textContent = `error: ${e}`; });
