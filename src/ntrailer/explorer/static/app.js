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
  const inputs = {}; ["force", "torque"].forEach((k) => { const v = num(k); if (v !== null) inputs[k] = v; });
  const drag = $("axle_drag").value.trim();
  if (drag !== "") inputs.axle_drag = drag.includes(",") ? drag.split(",").map((x) => Number(x.trim())) : num("axle_drag");
  const initial = { alpha: $("alpha").value };
  if ($("mode").value === "torus") { initial.energy = num("energy"); initial.beta = num("beta"); }
  else { initial.u = num("u"); initial.omega = num("omega"); }
  const runTable = { t_final: num("t_final") }; const dt = num("dt"); if (dt !== null) runTable.dt = dt;
  return { vehicle, initial, run: runTable, inputs };
}

function clearErrors() {
  document.querySelectorAll(".err").forEach((e) => (e.textContent = ""));
  document.querySelectorAll("input.bad").forEach((e) => e.classList.remove("bad"));
  $("form-error").textContent = "";
}

function showError(res) {
  const slot = res.field && document.querySelector(`.err[data-for="${res.field}"]`);
  if (slot) { slot.textContent = res.error; if ($(res.field)) $(res.field).classList.add("bad"); }
  else $("form-error").textContent = res.error;
  $("status").textContent = "error";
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
  tick();
}

async function extras(p) {
  $("equilibria").textContent = ""; $("circles").textContent = "";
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

function drawPlane() {
  const B = run.bodies, c = $("plane"), g = fit(c), X = run.axle_x, Y = run.axle_y, H = run.heading;
  const ell = B.drawbar.length ? B.drawbar.reduce((p, q) => p + q, 0) / B.drawbar.length : 1;
  let xs = X.flat(), ys = Y.flat();
  const x0 = Math.min(...xs) - 2 * ell, x1 = Math.max(...xs) + 2 * ell, y0 = Math.min(...ys) - 2 * ell, y1 = Math.max(...ys) + 2 * ell;
  const s = Math.min(c.width / (x1 - x0), c.height / (y1 - y0));
  const px = (x) => (x - x0) * s + (c.width - (x1 - x0) * s) / 2, py = (y) => c.height - ((y - y0) * s + (c.height - (y1 - y0) * s) / 2);
  g.clearRect(0, 0, c.width, c.height);
  const nb = X[0].length, colors = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
  for (let k = 0; k < nb; k++) {  // fading traces
    for (let i = Math.max(1, frame - 200); i <= frame; i++) {
      g.strokeStyle = colors[k % 8]; g.globalAlpha = 0.1 + 0.9 * (1 - (frame - i) / 200);
      g.beginPath(); g.moveTo(px(X[i - 1][k]), py(Y[i - 1][k])); g.lineTo(px(X[i][k]), py(Y[i][k])); g.stroke();
    }
  }
  g.globalAlpha = 1;
  for (let k = 0; k < nb; k++) {  // bodies as boxes on their axles, drawbars to the hitch (b_k behind the front axle)
    const x = X[frame][k], y = Y[frame][k], h = H[frame][k], e = [Math.cos(h), Math.sin(h)], l = [-e[1], e[0]];
    const a = B.com[k], b = k < nb - 1 ? B.hitch_offset[k] : 0;
    const front = (k === 0 ? 0.45 * ell : 0.3 * ell) + Math.max(a, 0), back = 0.25 * ell + Math.max(-a, 0) + Math.max(b, 0), w = 0.22 * ell;
    const pts = [[-back, -w], [front, -w], [front, w], [-back, w]].map(([p, q]) => [x + p * e[0] + q * l[0], y + p * e[1] + q * l[1]]);
    g.fillStyle = colors[k % 8] + "99"; g.strokeStyle = "#000"; g.beginPath();
    pts.forEach(([p, q], i) => (i ? g.lineTo(px(p), py(q)) : g.moveTo(px(p), py(q)))); g.closePath(); g.fill(); g.stroke();
    if (k > 0) {
      const hb = B.hitch_offset[k - 1], hf = H[frame][k - 1];
      const hx = X[frame][k - 1] - hb * Math.cos(hf), hy = Y[frame][k - 1] - hb * Math.sin(hf);
      g.lineWidth = 2; g.beginPath(); g.moveTo(px(x), py(y)); g.lineTo(px(hx), py(hy));
      g.lineTo(px(X[frame][k - 1]), py(Y[frame][k - 1])); g.stroke(); g.lineWidth = 1;
    }
    g.fillStyle = "#d62728"; g.beginPath();  // every body's centre of mass
    g.arc(px(x + a * e[0]), py(y + a * e[1]), k === 0 ? 4 : 3, 0, 7); g.fill();
  }
}

function drawSeries(id, series, upto) {
  const c = $(id), g = fit(c), t = run.time, T = t[t.length - 1] || 1;
  const all = series.flatMap((s) => s.values); let lo = Math.min(...all), hi = Math.max(...all);
  if (hi - lo < 1e-300) { hi += 1; lo -= 1; }
  g.clearRect(0, 0, c.width, c.height);
  series.forEach((s, j) => {
    g.strokeStyle = s.color; g.beginPath();
    for (let i = 0; i <= upto; i++) {
      const x = (t[i] / T) * (c.width - 4) + 2, y = c.height - 2 - ((s.values[i] - lo) / (hi - lo)) * (c.height - 4);
      i ? g.lineTo(x, y) : g.moveTo(x, y);
    }
    g.stroke();
  });
}

function tick() {
  drawPlane();
  const k = run.alpha[0].length, colors = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd"];
  drawSeries("plot-alpha", Array.from({ length: k }, (_, j) => ({ values: run.alpha.map((a) => a[j]), color: colors[j % 5] })), frame);
  drawSeries("plot-uw", [{ values: run.u, color: "#1f77b4" }, { values: run.omega, color: "#d62728" }], frame);
  drawSeries("plot-energy", [{ values: run.energy_error, color: "#d62728" }], frame);
  $("frame").textContent = frame; $("time").textContent = run.time[frame].toFixed(3);
  $("u-now").textContent = run.u[frame].toFixed(4); $("omega-now").textContent = run.omega[frame].toFixed(4);
  if (frame < run.time.length - 1) { frame += 1; timer = requestAnimationFrame(tick); }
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
