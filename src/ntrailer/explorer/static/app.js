// ntrailer explorer: the page only draws; every number comes from the Python API on the server.
"use strict";
const $ = (id) => document.getElementById(id);
const VEHICLE = ["n", "M", "J0", "a", "m", "J", "ell"];
let run = null, frame = 0, timer = null;

function num(id) {
  const s = $(id).value.trim();
  if (s === "") return null;
  const v = Number(s);
  return Number.isNaN(v) ? s : v;  // pass text through: the server names the field and the value
}

const BODY = ["mass", "inertia", "com", "drawbar", "hitch_offset"];

function cell(field, k) {  // a per-body value: text passes through, so the server names it
  const s = $(`${field}_${k}`).value.trim(); const v = Number(s);
  return s === "" || Number.isNaN(v) ? s : v;
}

function bodyTable() {  // one row per body B0..Bn; drawbar and hitch from B1 on
  const n = Number($("n").value); if (!Number.isInteger(n) || n < 0 || n > 100) return;
  const old = {}; document.querySelectorAll("#body-table input").forEach((e) => (old[e.id] = e.value));
  const def = { mass: [$("M").value, $("m").value], inertia: [$("J0").value, $("J").value], com: [$("a").value, "0"],
                drawbar: [null, $("ell").value], hitch_offset: [null, "0"] };
  const rows = [];
  for (let k = 0; k <= n; k++) {
    const cells = BODY.map((f) => (k === 0 && (f === "drawbar" || f === "hitch_offset")) ? "<td></td>" :
      `<td><input id="${f}_${k}" type="text" value="${old[`${f}_${k}`] ?? def[f][k === 0 ? 0 : 1]}"></td>`);
    rows.push(`<tr><th>B${k}</th>${cells.join("")}</tr>`);
  }
  document.querySelector("#body-table tbody").innerHTML = rows.join("");
}

function payload() {
  const vehicle = {};
  if ($("per-body").checked) {
    const n = Number($("n").value);
    BODY.forEach((f) => { const from = (f === "drawbar" || f === "hitch_offset") ? 1 : 0;
      vehicle[f] = Array.from({ length: n + 1 - from }, (_, i) => cell(f, i + from)); });
  } else VEHICLE.forEach((k) => { const v = num(k); if (v !== null) vehicle[k] = v; });
  ["wheelbase", "steer_max"].forEach((k) => { const v = num(k); if (v !== null) vehicle[k] = v; });  // a steered B0
  const applies = (id) => !$(id).closest(".na");  // a field hidden as not applying is not sent
  const inputs = {}; ["force", "torque", "steer"].forEach((k) => { const v = num(k); if (v !== null && applies(k)) inputs[k] = v; });
  const drag = $("axle_drag").value.trim();
  if (drag !== "") inputs.axle_drag = drag.includes(",") ? drag.split(",").map((x) => Number(x.trim())) : num("axle_drag");
  const initial = { alpha: $("alpha").value };
  if ($("mode").value === "torus") { initial.energy = num("energy"); initial.beta = num("beta"); }
  else { initial.u = num("u"); if (vehicle.wheelbase === undefined) initial.omega = num("omega"); }  // steered: ω follows
  const runTable = { t_final: num("t_final") }; const dt = num("dt"); if (dt !== null) runTable.dt = dt;
  return { vehicle, initial, run: runTable, inputs };
}

function clearErrors() {
  document.querySelectorAll(".err").forEach((e) => (e.textContent = ""));
  document.querySelectorAll("input.bad").forEach((e) => e.classList.remove("bad"));
  $("form-error").textContent = "";
}

function showError(res) {  // every bad field the server found, each next to its field
  (res.errors || [res]).forEach((e) => {
    const text = String(e.error).replaceAll("`", "");  // the library's message, without its code marks
    const slot = e.field && document.querySelector(`.err[data-for="${e.field}"]`);
    if (slot) { slot.textContent = text; if ($(e.field)) $(e.field).classList.add("bad"); }
    else $("form-error").textContent = text;
  });
  $("status").textContent = (res.errors && res.errors.length > 1) ? `${res.errors.length} errors` : "error";
}

// The per-launch token from the address `ntrailer explore` printed; the server refuses the API without it.
const TOKEN = new URLSearchParams(location.search).get("token") || "";
const CLIENT = Math.random().toString(36).slice(2);  // a newer run of this page cancels the older one

async function post(url, body) {
  const r = await fetch(url, { method: "POST", body: JSON.stringify(body),
    headers: { "Content-Type": "application/json", "X-Ntrailer-Token": TOKEN, "X-Ntrailer-Client": CLIENT } });
  return { ok: r.ok, body: await r.json() };
}

function fmt(x) { return Number(x).toPrecision(12); }

async function start(ev) {
  ev.preventDefault();
  clearErrors();
  if (timer) cancelAnimationFrame(timer);
  $("status").textContent = "running…";
  const p = payload();
  const res = await post("/api/simulate", p);
  if (!res.ok) { showError(res.body); return; }
  run = res.body; frame = 0;
  const s = run.summary;
  $("engine").textContent = s.engine; $("steps").textContent = s.steps;
  $("energy-initial").textContent = fmt(s.energy_initial); $("energy-final").textContent = fmt(s.energy_final);
  const balance = s.max_rel_energy_balance_error;
  $("max-error").textContent = Number(balance ?? s.max_rel_energy_error).toExponential(3);
  $("energy-title").textContent = run.forced ? "energy balance (E − E(0) − work) / max E" : "energy error E/E(0) − 1";
  $("status").textContent = `done: n = ${s.n}, ${s.samples} samples, ${s.wall_s.toFixed(3)} s`;
  extras(p);
  playbackStart();
}

async function extras(p) {
  $("equilibria").textContent = ""; $("circles").textContent = "";
  const coasting = !run.forced && !run.steer;  // the theory's equilibria and circles hold where energy is conserved
  $("theory").classList.toggle("na", !coasting); $("theory-off").hidden = coasting;
  if (!coasting) return;
  if ($("show-eq").checked) {
    const r = await post("/api/equilibria", { vehicle: run.vehicle, energy: run.summary.energy_initial });
    $("equilibria").innerHTML = r.ok ? table(["σ", "u", "kind"], r.body.equilibria.map((e) =>
      [e.sigma.map((s) => (s > 0 ? "+" : "−")).join(""), e.u.toFixed(4), e.kind])) : r.body.error;
  }
  if ($("show-circles").checked) {
    if (run.bodies.com[0] !== 0) { $("circles").textContent = "circles need a = 0"; return; }
    const r = await post("/api/circles", { vehicle: run.vehicle, u0: run.u[0], omega0: run.omega[0] });
    if (!r.ok) { $("circles").textContent = r.body.error; return; }
    $("circles").innerHTML = !r.body.exists ? `none: least speed ${r.body.min_speed.toFixed(4)}` :
      table(["cos signs", "radius", "stability"], r.body.circles.map((c) =>
        [c.cos_sign.map((s) => (s > 0 ? "+" : s < 0 ? "−" : "0")).join(""), c.radius.toFixed(4), c.stability]));
  }
}

function table(head, rows) {
  return "<table><tr>" + head.map((h) => `<th>${h}</th>`).join("") + "</tr>" +
    rows.map((r) => "<tr>" + r.map((c) => `<td>${c}</td>`).join("") + "</tr>").join("") + "</table>";
}

function fit(canvas) {
  const r = canvas.getBoundingClientRect();
  canvas.width = Math.max(10, r.width * devicePixelRatio); canvas.height = Math.max(10, r.height * devicePixelRatio);
  return canvas.getContext("2d");
}

function view(c, x0, x1, y0, y1) {  // world -> canvas, the box [x0, x1] x [y0, y1] fitted and centred
  const s = Math.min(c.width / (x1 - x0), c.height / (y1 - y0));
  const ox = (c.width - (x1 - x0) * s) / 2, oy = (c.height - (y1 - y0) * s) / 2;
  const px = (x) => (x - x0) * s + ox, py = (y) => c.height - ((y - y0) * s + oy);
  px.inverse = (X) => (X - ox) / s + x0; py.inverse = (Y) => (c.height - Y - oy) / s + y0;  // canvas -> world
  return [px, py];
}

const COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];

function drawConvoy(g, B, X, Y, H, px, py, ell, steer) {  // one instant: X, Y, H per body (steer: B0's wheels)
  const nb = X.length;
  if (B.wheelbase !== undefined) {  // a steered tractor: its front wheels, turned by the steering angle
    const e = [Math.cos(H[0]), Math.sin(H[0])], l = [-e[1], e[0]], w = 0.25 * ell, L = B.wheelbase;
    const hw = H[0] + (steer || 0), f = [Math.cos(hw), Math.sin(hw)], fl = [-f[1], f[0]], r = 0.14 * ell, t = 0.05 * ell;
    [-1, 1].forEach((side) => {
      const cx = X[0] + L * e[0] + side * w * l[0], cy = Y[0] + L * e[1] + side * w * l[1];
      const pts = [[-r, -t], [r, -t], [r, t], [-r, t]].map(([p, q]) => [cx + p * f[0] + q * fl[0], cy + p * f[1] + q * fl[1]]);
      g.fillStyle = "#111"; g.beginPath(); pts.forEach(([p, q], i) => (i ? g.lineTo(px(p), py(q)) : g.moveTo(px(p), py(q))));
      g.closePath(); g.fill();
    });
  }
  for (let k = 0; k < nb; k++) {  // bodies as boxes on their axles, drawbars to the hitch (b_k behind the front axle)
    const x = X[k], y = Y[k], h = H[k], e = [Math.cos(h), Math.sin(h)], l = [-e[1], e[0]];
    const a = B.com[k];
    const [front, back, width] = B.footprints[k], w = width / 2;  // the vehicle's footprint (server: Vehicle.footprints)
    const pts = [[-back, -w], [front, -w], [front, w], [-back, w]].map(([p, q]) => [x + p * e[0] + q * l[0], y + p * e[1] + q * l[1]]);
    g.fillStyle = COLORS[k % 8] + "99"; g.strokeStyle = "#000"; g.beginPath();
    pts.forEach(([p, q], i) => (i ? g.lineTo(px(p), py(q)) : g.moveTo(px(p), py(q)))); g.closePath(); g.fill(); g.stroke();
    if (k > 0) {
      const hb = B.hitch_offset[k - 1], hf = H[k - 1];
      const hx = X[k - 1] - hb * Math.cos(hf), hy = Y[k - 1] - hb * Math.sin(hf);
      g.lineWidth = 2; g.beginPath(); g.moveTo(px(x), py(y)); g.lineTo(px(hx), py(hy));
      g.lineTo(px(X[k - 1]), py(Y[k - 1])); g.stroke(); g.lineWidth = 1;
    }
    g.fillStyle = "#d62728"; g.beginPath();  // every body's centre of mass
    g.arc(px(x + a * e[0]), py(y + a * e[1]), k === 0 ? 4 : 3, 0, 7); g.fill();
  }
}

function meanDrawbar(B) { return B.drawbar.length ? B.drawbar.reduce((p, q) => p + q, 0) / B.drawbar.length : 1; }

function convoyLength(B) {  // the convoy's length from its footprints: what the follow camera keeps in view
  return B.footprints.reduce((p, [f, r]) => p + f + r, 0) + B.drawbar.reduce((p, q) => p + q, 0);
}

function camera(c, X, Y, B, fitBox) {  // the view box: following B0 (the convoy's length across) or the whole run
  let x0, x1, y0, y1;
  if ($("camera").value === "follow") {
    const half = 0.75 * convoyLength(B);
    [x0, x1, y0, y1] = [X[0] - half, X[0] + half, Y[0] - half, Y[0] + half];
  } else [x0, x1, y0, y1] = fitBox;
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, z = plane.zoom;
  return view(c, cx - (cx - x0) / z, cx + (x1 - cx) / z, cy - (cy - y0) / z, cy + (y1 - cy) / z);
}

function grid(g, c, px, py) {  // grid lines at a round spacing, and the scale they give
  const x0 = px.inverse(0), x1 = px.inverse(c.width), y0 = py.inverse(c.height), y1 = py.inverse(0);
  const xt = niceTicks(x0, x1, 8), step = xt.length > 1 ? xt[1] - xt[0] : x1 - x0;
  g.strokeStyle = "#e6e6e6"; g.lineWidth = 1;
  xt.forEach((x) => { g.beginPath(); g.moveTo(px(x), 0); g.lineTo(px(x), c.height); g.stroke(); });
  for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
    g.beginPath(); g.moveTo(0, py(y)); g.lineTo(c.width, py(y)); g.stroke();
  }
  const bx = 14 * devicePixelRatio, by = c.height - 70 * devicePixelRatio;  // a scale bar one grid step long
  g.strokeStyle = "#222"; g.lineWidth = 3; g.beginPath(); g.moveTo(bx, by); g.lineTo(bx + px(step) - px(0), by); g.stroke();
  g.lineWidth = 1;
  $("scale").textContent = `grid ${Number(step.toPrecision(3))} (${unit("length")})`;
  document.body.dataset.gridStep = String(step);
}

function drawPlane() {
  const B = run.bodies, c = $("plane"), g = fit(c), X = run.axle_x, Y = run.axle_y, H = run.heading;
  const ell = meanDrawbar(B);
  let xs = X.flat(), ys = Y.flat();
  if (run.obstacles) { run.obstacles.forEach((o) => o.forEach(([x, y]) => { xs.push(x); ys.push(y); })); }
  if (run.goal) { xs.push(run.goal[0]); ys.push(run.goal[1]); }
  const [px, py] = camera(c, X[frame], Y[frame], B,
                          [Math.min(...xs) - 2 * ell, Math.max(...xs) + 2 * ell, Math.min(...ys) - 2 * ell, Math.max(...ys) + 2 * ell]);
  plane.px = px; plane.py = py;
  g.clearRect(0, 0, c.width, c.height);
  grid(g, c, px, py);
  (run.obstacles || []).forEach((o) => {  // an optimal plan's walls and obstacles
    g.fillStyle = "#bbb"; g.strokeStyle = "#666"; g.beginPath();
    o.forEach(([x, y], i) => (i ? g.lineTo(px(x), py(y)) : g.moveTo(px(x), py(y)))); g.closePath(); g.fill(); g.stroke();
  });
  if (run.goal) drawGoal(g, plane.goal || run.goal, px, py, ell);
  if (run.path) {  // a plan: the last axle's path, dashed
    g.setLineDash([6, 4]); g.strokeStyle = "#444"; g.beginPath();
    run.path.x.forEach((x, i) => (i ? g.lineTo(px(x), py(run.path.y[i])) : g.moveTo(px(x), py(run.path.y[i])))); g.stroke(); g.setLineDash([]);
  }
  const nb = X[0].length;
  for (let k = 0; k < nb; k++) {  // fading traces
    for (let i = Math.max(1, frame - 200); i <= frame; i++) {
      g.strokeStyle = COLORS[k % 8]; g.globalAlpha = 0.1 + 0.9 * (1 - (frame - i) / 200);
      g.beginPath(); g.moveTo(px(X[i - 1][k]), py(Y[i - 1][k])); g.lineTo(px(X[i][k]), py(Y[i][k])); g.stroke();
    }
  }
  g.globalAlpha = 1;
  drawConvoy(g, B, X[frame], Y[frame], H[frame], px, py, ell, run.steer ? run.steer[frame] : 0);
}

const plane = { px: null, py: null, goal: null, dragging: false, zoom: 1 };  // the transform; a goal being dragged

function drawGoal(g, [x, y, h], px, py, ell) {  // the last axle's goal pose: a red arrow
  const e = [Math.cos(h), Math.sin(h)], r = 0.6 * ell;
  g.strokeStyle = "#d62728"; g.fillStyle = "#d62728"; g.lineWidth = 3; g.beginPath();
  g.moveTo(px(x - r * e[0]), py(y - r * e[1])); g.lineTo(px(x + r * e[0]), py(y + r * e[1])); g.stroke();
  g.beginPath(); g.arc(px(x), py(y), 7 * devicePixelRatio, 0, 7); g.fill(); g.lineWidth = 1;
  const c = $("plane").getBoundingClientRect();  // where a test (or a user) grabs it, in page pixels
  document.body.dataset.goalAt = JSON.stringify([c.left + px(x) / devicePixelRatio, c.top + py(y) / devicePixelRatio]);
}

function niceTicks(lo, hi, count) {  // round values covering [lo, hi] (the plane's grid)
  const span = hi - lo, raw = span / Math.max(count, 1), mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const out = []; for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-12 * span; v += step) out.push(v);
  return out;
}

// -- the side plots: plotly.js (axes, ticks, units, legends); a run's whole series with a cursor at the frame --
const PLOT_CONFIG = { displayModeBar: false, responsive: true };
const PLOTS = ["plot-alpha", "plot-uw", "plot-energy"];
function layout(ytitle, xtitle = "time") {
  return { margin: { l: 52, r: 8, t: 6, b: 34 }, height: 170, font: { size: 10 },
           xaxis: { title: { text: xtitle, standoff: 2 }, zeroline: false, exponentformat: "e" },
           yaxis: { title: { text: ytitle, standoff: 2 }, exponentformat: "e" },
           legend: { orientation: "h", x: 0, y: 1.02, yanchor: "bottom", font: { size: 10 } }, showlegend: true };
}
function plotSeries(id, series, ytitle, t = run.time, y2title = null) {  // y2title: series with axis 2 on the right
  const lay = layout(ytitle);
  if (y2title) {
    lay.yaxis2 = { title: { text: y2title, standoff: 2 }, overlaying: "y", side: "right", exponentformat: "e",
                   zeroline: false };
    lay.margin.r = 52;
  }
  Plotly.react(id, series.map((s) => ({ x: t.slice(), y: s.values, name: s.label, mode: "lines", type: "scatter",
                                        yaxis: s.axis === 2 ? "y2" : "y", line: { color: s.color, width: 1.4 } })),
               lay, PLOT_CONFIG);
}
// units that follow the vehicle (ntrailer.units): an SI vehicle's (every preset's) say m/s, N; a unit-free one's words
const UNITS = { length: ["length", "m"], speed: ["length/time", "m/s"], rate: ["rad/time", "rad/s"], force: ["force", "N"], torque: ["torque", "N m"],
                time: ["time", "s"] };
function unit(q) { return UNITS[q][run && run.vehicle && run.vehicle.units === "SI" ? 1 : 0]; }
function clearPlots() { PLOTS.forEach((id) => Plotly.purge(id)); }
let cursorShown = 0;
function cursor(force) {  // the time cursor on every plot (at most ten times a second while playing)
  const now = performance.now();
  if (!force && now - cursorShown < 100) return;
  cursorShown = now;
  const t = run.time[frame];
  PLOTS.forEach((id) => { if ($(id).data) Plotly.relayout(id, { shapes: [{ type: "line", x0: t, x1: t, yref: "paper",
    y0: 0, y1: 1, line: { color: "#555", width: 1, dash: "dot" } }] }); });
}
const COLORS5 = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd"];
function drawPlots() {  // a run's or a plan's series, once per run
  const k = run.alpha[0].length;
  plotSeries("plot-alpha", Array.from({ length: k }, (_, j) => ({ values: run.alpha.map((a) => a[j]),
                                                               color: COLORS5[j % 5], label: `α${j + 1}` })), "α (rad)");
  plotSeries("plot-uw", [{ values: run.u, color: "#1f77b4", label: `u (${unit("speed")})` },
                         { values: run.omega, color: "#d62728", label: `ω (${unit("rate")})` }], "u, ω");
  if (run.force) plotSeries("plot-energy", [{ values: run.force, color: "#1f77b4", label: `F (${unit("force")})` },
                                            run.steer ? { values: run.steer, color: "#ff7f0e", label: "δ (rad)", axis: 2 }
                                                      : { values: run.torque, color: "#ff7f0e", label: `τ (${unit("torque")})`,
                                                          axis: 2 }],
                            `F (${unit("force")})`, run.time, run.steer ? "δ (rad)" : `τ (${unit("torque")})`);
  else plotSeries("plot-energy", [{ values: run.energy_error, color: "#d62728",
                                    label: run.forced ? "(E − E(0) − work) / max E" : "E/E(0) − 1" }], "energy error");
  cursor(true);
}

// -- playback: play / pause, a time slider, a speed (the whole run in 10 s, or a multiple of real time) --
const play = { on: false, simT: 0, last: 0 };
function playbackStart() {  // a new run or plan: from its start, playing
  $("hint").hidden = true;
  drawPlots();
  frame = 0; play.simT = run.time[0]; play.on = true; play.last = performance.now();
  const sl = $("scrub"); sl.max = run.time.length - 1; sl.value = 0;
  $("play").textContent = "pause";
  $("decimated").textContent = run.samples_total && run.samples_total > run.time.length
    ? `showing ${run.time.length} of ${run.samples_total} samples, evenly picked` : "";
  if (timer) cancelAnimationFrame(timer);
  timer = requestAnimationFrame(tick);
}
function speedNow() {  // simulated time per real second
  const v = $("speed").value, T = run.time[run.time.length - 1] - run.time[0];
  return v === "fit" ? Math.max(T, 1e-9) / 10 : Number(v);
}
$("play").addEventListener("click", () => {
  if (!run) return;
  play.on = !play.on; play.last = performance.now();
  if (play.on && frame >= run.time.length - 1) { frame = 0; play.simT = run.time[0]; }
  $("play").textContent = play.on ? "pause" : "play";
  if (play.on) timer = requestAnimationFrame(tick);
});
$("scrub").addEventListener("input", () => {
  if (!run) return;
  frame = Number($("scrub").value); play.simT = run.time[frame]; draw();
});

function tick(now) {  // advance by simulated time at the chosen speed, then draw
  if (!run) return;
  now = now || performance.now();
  if (play.on) {
    play.simT += Math.min(0.25, (now - play.last) / 1000) * speedNow(); play.last = now;
    while (frame < run.time.length - 1 && run.time[frame + 1] <= play.simT) frame += 1;
    if (frame >= run.time.length - 1) { play.on = false; $("play").textContent = "play"; }
  }
  draw();
  if (play.on) timer = requestAnimationFrame(tick);
}

function draw() {
  drawPlane();
  cursor(!play.on);
  $("frame").textContent = frame; $("time").textContent = run.time[frame].toFixed(3);
  $("u-now").textContent = run.u[frame].toFixed(4); $("omega-now").textContent = run.omega[frame].toFixed(4);
  $("scrub").value = frame;
}

$("mode").addEventListener("change", () => {
  const torus = $("mode").value === "torus";
  document.querySelectorAll(".torus").forEach((e) => (e.hidden = !torus));
  document.querySelectorAll(".velocity").forEach((e) => (e.hidden = torus));
});
$("n").addEventListener("change", () => {  // keep one shape angle per trailer when n changes
  const n = Number($("n").value); if (!Number.isInteger(n) || n < 0 || n > 50) return;
  const cur = $("alpha").value.split(",").map((s) => s.trim()).filter((s) => s !== "");
  $("alpha").value = Array.from({ length: n }, (_, i) => cur[i] ?? (i % 2 ? "-0.2" : "0.3")).join(", ");
});
$("per-body").addEventListener("change", () => {
  $("bodies").hidden = !$("per-body").checked;
  ["M", "J0", "a", "m", "J", "ell"].forEach((k) => ($(k).disabled = $("per-body").checked));
  if ($("per-body").checked) bodyTable();
});
$("n").addEventListener("change", () => { if ($("per-body").checked) bodyTable(); });
$("form").addEventListener("submit", start);

// -- modes: simulate (above), drive (arrow keys, chunks simulated on the server), plan (a maneuver played) --
function mode() { return document.querySelector("input[name=mode-pick]:checked").value; }
document.querySelectorAll("input[name=mode-pick]").forEach((r) => r.addEventListener("change", () => {
  const m = mode();
  document.querySelectorAll(".sim-only").forEach((e) => (e.hidden = m !== "simulate"));
  document.querySelectorAll(".drive-only").forEach((e) => (e.hidden = m !== "drive"));
  document.querySelectorAll(".plan-only").forEach((e) => (e.hidden = m !== "plan"));
  $("drive-readout").hidden = m !== "drive"; $("readout").hidden = m === "drive";
  $("playback").hidden = m === "drive";
  if (m !== "drive") stopDrive();
  // the panels belong to the mode: nothing of another mode's run stays on them
  if (timer) cancelAnimationFrame(timer);
  run = null; clearPlots(); $("status").textContent = "ready";
  const c = $("plane"); fit(c).clearRect(0, 0, c.width, c.height);
  const TITLES = { simulate: ["shape angles α(t)", "speed u(t) and yaw rate ω(t)", "energy error E/E(0) − 1"],
                   drive: ["shape angles α (live)", "speed u and yaw rate ω (live)", "traction F and steering (live)"],
                   plan: ["the plan's shape angles α(t)", "the plan's speed u(t) and yaw rate ω(t)", "the plan's inputs"] };
  ["title-alpha", "title-uw", "energy-title"].forEach((id, i) => ($(id).textContent = TITLES[m][i]));
}));

const keys = { ArrowUp: false, ArrowDown: false, ArrowLeft: false, ArrowRight: false };
let drive = null;

function setKey(key, on) {
  if (!(key in keys)) return false;
  keys[key] = on; document.querySelector(`#pad button[data-key=${key}]`).classList.toggle("on", on);
  return true;
}
document.addEventListener("keydown", (e) => { if (drive && setKey(e.key, true)) e.preventDefault(); });
document.addEventListener("keyup", (e) => { if (setKey(e.key, false)) e.preventDefault(); });
document.querySelectorAll("#pad button").forEach((b) => {
  b.addEventListener("pointerdown", () => setKey(b.dataset.key, true));
  ["pointerup", "pointerleave", "pointercancel"].forEach((ev) => b.addEventListener(ev, () => setKey(b.dataset.key, false)));
});

function inputsNow(d) {  // traction and torque (a steered tractor: the steering rate) the keys held now ask for
  const F = Number($("drive-force").value) || 0, T = Number($("drive-torque").value) || 0;
  const force = F * (keys.ArrowUp - keys.ArrowDown), turn = keys.ArrowLeft - keys.ArrowRight;
  return d && d.steered ? { force, steer_rate: d.rateMax * turn } : { force, torque: T * turn };
}

function stopDrive() { if (drive) drive.running = false; drive = null; }

async function startDrive() {
  clearErrors(); stopDrive(); if (timer) cancelAnimationFrame(timer);
  const p = payload(), inputs = {};
  if (p.inputs.axle_drag !== undefined) inputs.axle_drag = p.inputs.axle_drag;
  const r = await post("/api/drive/start", { vehicle: p.vehicle, inputs });
  if (!r.ok) { showError(r.body); return; }
  const f = r.body.frame;
  const B = r.body.bodies;
  drive = { B, queue: [], trail: [], running: true, clock: 0, last: performance.now(), pace: [],
            steered: B.wheelbase !== undefined, rateMax: B.steer_rate_max, steerMax: B.steer_max,
            shown: { t: 0, u: f.u, omega: f.omega, alpha: f.alpha, X: f.axle_x, Y: f.axle_y, H: f.heading, F: 0, T: 0,
                     D: f.steer || 0 } };
  $("drive-second").textContent = drive.steered ? "steering" : "τ";
  $("status").textContent = "driving: hold the arrow keys";
  const n = f.alpha.length, none = () => [];
  plotSeries("plot-alpha", Array.from({ length: n }, (_, j) => ({ values: none(), color: COLORS5[j % 5], label: `α${j + 1}` })),
             "α (rad)", []);
  plotSeries("plot-uw", [{ values: [], color: "#1f77b4", label: "u (length/time)" },
                         { values: [], color: "#d62728", label: "ω (rad/time)" }], "u, ω", []);
  plotSeries("plot-energy", [{ values: [], color: "#1f77b4", label: "F (force)" },
                             { values: [], color: "#ff7f0e", label: drive.steered ? "δ (rad)" : "τ (torque)", axis: 2 }],
             "F (force)", [], drive.steered ? "δ (rad)" : "τ (torque)");
  $("hint").hidden = true;
  drive.live = []; drive.plotted = 0;
  pump(drive); requestAnimationFrame((now) => driveTick(drive, now));
}

async function pump(d) {  // keep about two chunks of frames ahead of the display, the chunk sized to keep real time
  d.chunk = d.chunk || 0.1;
  while (d.running) {
    const ahead = d.queue.length ? d.queue[d.queue.length - 1].t - d.clock : 0;
    if (ahead > Math.max(0.2, 2 * d.chunk)) { await new Promise((ok) => requestAnimationFrame(ok)); continue; }
    const inp = { ...inputsNow(d), duration: d.chunk }, sent = performance.now();
    const r = await post("/api/drive/step", inp);
    if (!d.running) return;
    if (!r.ok) { showError(r.body); d.running = false; return; }
    // a chunk that took longer than 80 % of its simulated time cannot keep real time: the next is longer (fewer
    // requests, fewer frames a second); one that took under 30 % lets the next be shorter (smoother)
    const took = (performance.now() - sent) / 1000;
    if (took > 0.8 * d.chunk) d.chunk = Math.min(1.0, d.chunk * 1.5);
    else if (took < 0.3 * d.chunk) d.chunk = Math.max(0.1, d.chunk / 1.25);
    document.body.dataset.driveChunk = String(d.chunk);
    const f = r.body;
    for (let i = 1; i < f.time.length; i++)
      d.queue.push({ t: f.time[i], u: f.u[i], omega: f.omega[i], alpha: f.alpha[i], X: f.axle_x[i], Y: f.axle_y[i],
                     H: f.heading[i], F: inp.force, T: d.steered ? inp.steer_rate : inp.torque,
                     D: f.steer ? f.steer[i] : 0 });
  }
}

function driveTick(d, now) {  // show the frame of the simulated time that has passed in real time
  if (!d.running) return;
  d.clock += Math.min(0.1, (now - d.last) / 1000); d.last = now;
  while (d.queue.length && d.queue[0].t <= d.clock + 1e-9) {
    d.shown = d.queue.shift(); d.trail.push(d.shown); d.live.push(d.shown);
  }
  if (d.live.length && now - d.plotted > 150) livePlots(d, now);
  if (d.trail.length > 400) d.trail.splice(0, d.trail.length - 400);
  if (!d.queue.length) d.clock = Math.min(d.clock, d.shown.t);  // the server is behind: wait for it
  d.pace.push([now, d.shown.t]); while (d.pace.length > 2 && now - d.pace[0][0] > 3000) d.pace.shift();
  drawDrive(d);
  requestAnimationFrame((t) => driveTick(d, t));
}

function livePlots(d, now) {  // append the frames shown since the last call (the last 3000 kept)
  const f = d.live; d.live = []; d.plotted = now;
  const t = f.map((s) => s.t), keep = 3000, n = f[0].alpha.length;
  Plotly.extendTraces("plot-alpha", { x: Array.from({ length: n }, () => t),
                                      y: Array.from({ length: n }, (_, j) => f.map((s) => s.alpha[j])) },
                      Array.from({ length: n }, (_, j) => j), keep);
  Plotly.extendTraces("plot-uw", { x: [t, t], y: [f.map((s) => s.u), f.map((s) => s.omega)] }, [0, 1], keep);
  Plotly.extendTraces("plot-energy", { x: [t, t], y: [f.map((s) => s.F), f.map((s) => (d.steered ? s.D : s.T))] },
                      [0, 1], keep);
}

function drawDrive(d) {  // the camera follows B0
  const c = $("plane"), g = fit(c), s = d.shown, ell = meanDrawbar(d.B), n = s.X.length - 1;
  const half = Math.max(8, 2.2 * (n + 1) * ell) / plane.zoom;  // the camera follows B0 (the wheel zooms)
  const [px, py] = view(c, s.X[0] - half, s.X[0] + half, s.Y[0] - half, s.Y[0] + half);
  g.clearRect(0, 0, c.width, c.height);
  grid(g, c, px, py);  // so that motion shows when the camera follows
  for (let k = 0; k <= n; k++) {
    g.strokeStyle = COLORS[k % 8]; g.beginPath();
    d.trail.forEach((f, i) => (i ? g.lineTo(px(f.X[k]), py(f.Y[k])) : g.moveTo(px(f.X[k]), py(f.Y[k])))); g.stroke();
  }
  drawConvoy(g, d.B, s.X, s.Y, s.H, px, py, ell, s.D);
  const [t0, sim0] = d.pace[0] || [0, 0], span = (performance.now() - t0) / 1000;
  const rtf = span > 0.5 ? (s.t - sim0) / span : null;  // simulated time per real second, over the last 3 s
  $("drive-rtf").textContent = (rtf === null ? "–" : rtf.toFixed(2)) + `  (chunks of ${(d.chunk || 0.1).toFixed(2)})`;
  const warn = Number($("drive-warn").value) || Infinity, worst = Math.max(0, ...s.alpha.map(Math.abs));
  $("drive-time").textContent = s.t.toFixed(2); $("drive-u").textContent = s.u.toFixed(4);
  $("drive-omega").textContent = s.omega.toFixed(4);
  $("drive-alpha").textContent = s.alpha.map((a) => a.toFixed(3)).join(", ");
  $("drive-F").textContent = s.F.toFixed(3);
  $("drive-T").textContent = d.steered ? `${(s.D * 180 / Math.PI).toFixed(1)}°` : s.T.toFixed(3);
  $("jackknife").hidden = !(worst > warn);
  document.body.dataset.driveState = JSON.stringify({ t: s.t, u: s.u, omega: s.omega, alpha: s.alpha, steer: s.D,
                                                      x: s.X[0], y: s.Y[0], rtf });
}

$("drive-start").addEventListener("click", startDrive);
$("drive-stop").addEventListener("click", () => { stopDrive(); $("status").textContent = "stopped"; });

async function startPlan() {
  clearErrors(); stopDrive(); if (timer) cancelAnimationFrame(timer);
  const p = payload(), body = { vehicle: p.vehicle, maneuver: $("maneuver").value };
  if (p.inputs.axle_drag !== undefined) body.inputs = { axle_drag: p.inputs.axle_drag };
  // only the fields the chosen maneuver takes (the server refuses the others rather than ignore them)
  const SHAPE = { "lane-change": ["width", "length"], "u-turn": ["radius"], "reverse-into-bay": ["radius"] };
  (SHAPE[body.maneuver] || []).forEach((k) => { const v = num(k); if (v !== null) body[k] = v; });
  const v = num("plan-speed"); if (v !== null) body.speed = v;
  $("status").textContent = "planning…";
  const r = await post("/api/plan", body);
  if (!r.ok) { showError(r.body); return; }
  run = r.body;
  const s = run.summary;
  $("energy-title").textContent = "F(t) (blue), τ(t) (orange): the inputs found by inverse dynamics";
  $("status").textContent = `plan: ${s.direction}, ${s.path_length.toFixed(2)} long in ${s.duration.toFixed(2)}; ` +
    `max |F| ${s.max_abs_force.toPrecision(4)}, max |τ| ${s.max_abs_torque.toPrecision(4)}`;
  playbackStart();
}
$("plan-run").addEventListener("click", startPlan);

// -- optimal plans: a built-in scene sized from the vehicle, its goal dragged on the plane and solved again --
async function startOptimal(goal) {
  clearErrors(); stopDrive(); if (timer) cancelAnimationFrame(timer);
  const preset = $("opt-vehicle").value, body = { vehicle: preset ? { preset } : payload().vehicle, scene: $("scene").value };
  if (goal) body.goal = goal;
  if ($("opt-loop").checked) {  // the plan driven through a truck's sensors and actuators too
    body.loop = {};
    [["position", "loop-position"], ["heading", "loop-heading"], ["articulation", "loop-articulation"],
     ["delay", "loop-delay"], ["steer_lag", "loop-lag"]].forEach(([k, id]) => {
      const v = num(id); if (v !== null) body.loop[k] = v; });
  }
  $("status").textContent = body.loop ? "planning (IPOPT), then driving it…" : "planning (IPOPT)…";
  const r = await post("/api/plan/optimal", body);
  plane.goal = null;
  if (!r.ok) { showError(r.body); if (run) drawPlane(); return; }
  run = r.body;
  const f = run.followed;
  if (f) {  // play the convoy as it was driven; the plan stays as its path (dashed)
    ["u", "omega", "alpha", "heading", "axle_x", "axle_y", "time", "force", "torque", "steer", "steer_rate",
     "samples_total"]
      .forEach((k) => { if (f[k] !== undefined) run[k] = f[k]; else delete run[k]; });
  }
  if (preset) showVehicle(run.bodies);  // the form follows the preset the plan used
  $("camera").value = "fit"; plane.zoom = 1;  // the scene is the point: walls, goal and the whole path
  const s = run.summary;
  $("energy-title").textContent = `F(t) (blue) and ${run.steer ? "the steering angle δ" : "the torque τ"} (orange): ` +
    (f ? "as the truck was driven (the controller through its actuators)" : "the inputs the optimizer found");
  $("status").textContent = `optimal plan: ${run.scene}, ${s.duration.toFixed(2)} time units on ${s.intervals} intervals ` +
    `(${s.iterations} IPOPT iterations, ${s.solve_s.toFixed(1)} s), collocation error ${s.accuracy.toExponential(1)}` +
    (run.feasible ? "" : " — INFEASIBLE") +
    (f ? `; driven through the loop (${f.follower}): strays at most ${f.summary.max_path_deviation.toPrecision(3)}, ` +
         `ends ${f.summary.final_position_error.toPrecision(3)} from the goal` : "");
  const last = run.axle_x[0].length - 1, end = run.axle_x.length - 1;
  document.body.dataset.planState = JSON.stringify({ goal: run.goal, obstacles: run.obstacles.length,
    end: [run.axle_x[end][last], run.axle_y[end][last]], feasible: run.feasible, followed: f ? f.summary : null });
  playbackStart();
}
$("optimal-run").addEventListener("click", () => startOptimal(null));
$("opt-loop").addEventListener("change", () => { $("loop-fields").hidden = !$("opt-loop").checked; });

$("plane").addEventListener("wheel", (ev) => {  // zoom about the view's centre
  ev.preventDefault();
  plane.zoom = Math.min(50, Math.max(0.05, plane.zoom * Math.pow(1.1, -ev.deltaY / 100)));
  if (run && !drive) draw();
}, { passive: false });
$("camera").addEventListener("change", () => { plane.zoom = 1; if (run) draw(); });

function canvasPoint(ev) { const r = $("plane").getBoundingClientRect();
  return [(ev.clientX - r.left) * devicePixelRatio, (ev.clientY - r.top) * devicePixelRatio]; }
$("plane").addEventListener("pointerdown", (ev) => {
  if (!run || !run.goal || !plane.px) return;
  const [X, Y] = canvasPoint(ev), gx = plane.px(run.goal[0]), gy = plane.py(run.goal[1]);
  if (Math.hypot(X - gx, Y - gy) < 14 * devicePixelRatio) { plane.dragging = true; $("plane").setPointerCapture(ev.pointerId); }
});
$("plane").addEventListener("pointermove", (ev) => {
  if (!plane.dragging) return;
  const [X, Y] = canvasPoint(ev);
  plane.goal = [plane.px.inverse(X), plane.py.inverse(Y), run.goal[2]]; drawPlane();
});
$("plane").addEventListener("pointerup", () => {
  if (!plane.dragging) return;
  plane.dragging = false;
  if (plane.goal) startOptimal(plane.goal);
});

// -- the fields that apply: a torque (and an initial yaw rate) for a torque-steered B0, a steering angle with a wheelbase
function applicable() {
  const steered = $("wheelbase").value.trim() !== "";
  document.querySelectorAll(".torque-only").forEach((e) => e.classList.toggle("na", steered));
  document.querySelectorAll(".steer-only").forEach((e) => e.classList.toggle("na", !steered));
}
$("wheelbase").addEventListener("input", applicable);
applicable();

function showVehicle(B) {  // write a vehicle (its per-body lists and steering) into the form: what is planned is shown
  $("n").value = String(B.mass.length - 1);
  $("n").dispatchEvent(new Event("change"));
  if (!$("per-body").checked) { $("per-body").checked = true; $("per-body").dispatchEvent(new Event("change")); }
  bodyTable();
  BODY.forEach((f) => B[f].forEach((v, i) => {
    const box = $(`${f}_${i + ((f === "drawbar" || f === "hitch_offset") ? 1 : 0)}`); if (box) box.value = String(v); }));
  $("wheelbase").value = B.wheelbase === undefined ? "" : String(B.wheelbase);
  $("steer_max").value = B.steer_max === undefined ? "" : String(B.steer_max);
  applicable();
}

// -- before anything runs: the form's convoy drawn at rest (straight, B0's axle at the origin) under the hint
async function drawAtRest() {
  const r = await post("/api/vehicle", { vehicle: payload().vehicle });
  if (!r.ok || run || drive) return;  // a bad form says so when run; a run that began first wins
  const B = r.body.bodies, { axle_x: X, axle_y: Y, heading: H } = r.body.rest;  // the server's geometry
  const c = $("plane"), g = fit(c), ell = meanDrawbar(B), span = convoyLength(B);
  const [px, py] = view(c, X[X.length - 1] - span / 2, span / 2, -span / 2, span / 2);
  g.clearRect(0, 0, c.width, c.height);
  grid(g, c, px, py);
  drawConvoy(g, B, X, Y, H, px, py, ell, 0);
  document.body.dataset.atRest = String(X.length);
}
drawAtRest();
["n", "wheelbase", "ell"].forEach((id) => $(id).addEventListener("change", () => { if (!run && !drive) drawAtRest(); }));
