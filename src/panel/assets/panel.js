// The front panel: the event stream from the server, the pots, the mode switch, the scope.
"use strict";

const COLORS = ["#6f6", "#fd4", "#5cf", "#f7a", "#fa5", "#ccf", "#9f9", "#f55"];
const $ = (id) => document.getElementById(id);

const P = {
  state: null,      // the last `state` event
  version: 0,       // the patch's load count the controls were built for
  cur: null,        // the trace being drawn: {run, rep, time, t, v, end}
  persist: [],      // finished traces of earlier repetitions, newest first
  lit: [],          // per amplifier: lamp lit in the current run
  amps: [],         // per amplifier: its latest output (V)
  ends: 0,          // `end` events seen (tests wait on it)
  lastEnd: null,
  pending: new Map(), // pot ID → latest value not yet sent
  inflight: false,
  dragAt: new Map(), // pot ID → when the slider last moved: the server's echo waits
};
window.panel = P;

function message(text, good) {
  const m = $("message");
  m.textContent = text || "";
  m.className = "message " + (text ? (good ? "good" : "bad") : "");
}

async function post(path, body) {
  try {
    const r = await fetch(path, {
      method: "POST",
      headers: { "content-type": "application/json" },
      body: body === undefined ? "{}" : JSON.stringify(body),
    });
    const j = await r.json();
    if (!r.ok) {
      message(j.error || r.statusText, false);
      return null;
    }
    return j;
  } catch (e) {
    message("the server does not answer: " + e, false);
    return null;
  }
}

// ---- pots: latest value wins, one request in flight --------------------------------------

function sendPot(id, v) {
  P.pending.set(id, v);
  if (!P.inflight) flushPots();
}

async function flushPots() {
  while (P.pending.size > 0) {
    const [id, v] = P.pending.entries().next().value;
    P.pending.delete(id);
    P.inflight = true;
    const r = await post("/api/pot", { id, value: v });
    P.inflight = false;
    if (r) message("");
  }
}

function dial(v) {
  return Number(v).toFixed(4);
}

function buildPots(s) {
  const box = $("pots");
  box.innerHTML = "";
  for (const p of s.pots) {
    const row = document.createElement("div");
    row.className = "pot";
    row.id = "pot-" + p.id;
    row.innerHTML =
      `<span class="id">${p.id}</span>` +
      `<input type="range" id="slider-${p.id}" min="0" max="1" step="0.0001">` +
      `<input type="number" id="entry-${p.id}" step="0.0001">` +
      `<span class="label">${escapeHtml(p.label || "")} · <span class="dial" id="dial-${p.id}"></span></span>`;
    box.appendChild(row);
    const slider = row.querySelector("input[type=range]");
    const entry = row.querySelector("input[type=number]");
    slider.addEventListener("input", () => {
      P.dragAt.set(p.id, performance.now());
      $("dial-" + p.id).textContent = dial(slider.value);
      entry.value = dial(slider.value);
      sendPot(p.id, Number(slider.value));
    });
    slider.addEventListener("change", () => P.dragAt.delete(p.id));
    entry.addEventListener("change", () => {
      const v = Number(entry.value);
      if (entry.value.trim() === "" || !Number.isFinite(v)) {
        message(`pot ${p.id}: "${entry.value}" is not a number`, false);
        return;
      }
      sendPot(p.id, v);
    });
  }
}

function showPots(s) {
  for (const p of s.pots) {
    // A slider being dragged keeps its place; the newest value is on its way.
    if (performance.now() - (P.dragAt.get(p.id) || -1e9) < 1000) continue;
    const slider = $("slider-" + p.id), entry = $("entry-" + p.id);
    if (!slider) continue;
    slider.value = p.value;
    if (document.activeElement !== entry) entry.value = dial(p.value);
    $("dial-" + p.id).textContent = dial(p.value);
    $("pot-" + p.id).classList.toggle("unsaved", s.unsaved.includes(p.id));
  }
  $("unsaved").textContent = s.unsaved.length ? "not saved: " + s.unsaved.join(", ") : "";
}

function escapeHtml(t) {
  return t.replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c]));
}

// ---- state ---------------------------------------------------------------------------------

function onState(s) {
  const rebuilt = s.version !== P.version;
  P.state = s;
  if (rebuilt) {
    P.version = s.version;
    $("title").textContent = s.title || s.file;
    document.title = (s.title || s.file) + " — analog panel";
    $("file").textContent = s.file;
    buildPots(s);
    buildChannels(s);
    buildLamps(s);
    loadDiagram();
    P.persist = [];
    schedule();
  }
  showPots(s);
  // The diagram shows each pot's setting: drawn again once the settings rest.
  const key = s.pots.map((p) => p.value).join(",");
  if (!rebuilt && key !== P.diagramKey) {
    clearTimeout(P.diagramTimer);
    P.diagramTimer = setTimeout(loadDiagram, 300);
  }
  P.diagramKey = key;
  for (const b of document.querySelectorAll("#modes button")) {
    b.classList.toggle("active", b.dataset.mode === s.mode);
  }
  if (document.activeElement !== $("op-time")) $("op-time").value = s.op_time;
  if (document.activeElement !== $("ic-time")) $("ic-time").value = s.ic_time;
  if (document.activeElement !== $("speed")) $("speed").value = s.speed;
  $("realtime").checked = s.realtime;
  const err = $("error");
  err.hidden = !s.error;
  err.textContent = s.error ? "The patch file has errors; the last good patch keeps running.\n\n" + s.error : "";
  const w = $("warnings");
  w.hidden = !s.warnings;
  w.textContent = s.warnings || "";
  if (s.saved) message(s.saved, true);
}

function buildChannels(s) {
  const keep = [$("xch").value, $("ych").value];
  const opts = s.channels.map((c, i) => `<option value="${i}">${c.name}</option>`).join("");
  $("xch").innerHTML = opts;
  $("ych").innerHTML = opts;
  if (s.channels.length > 1) $("ych").value = "1";
  if (Number(keep[0]) < s.channels.length && keep[1] !== "" && Number(keep[1]) < s.channels.length) {
    $("xch").value = keep[0];
    $("ych").value = keep[1];
  }
  $("ranges").innerHTML =
    "<tr><th>channel</th><th>unit</th><th>min</th><th>max</th><th>peak |v|</th></tr>" +
    s.channels.map((c, i) =>
      `<tr><td style="color:${COLORS[i % COLORS.length]}">${c.name}</td><td>${c.unit}</td>` +
      `<td><input type="number" step="any" id="min-${c.name}" value="-1"></td>` +
      `<td><input type="number" step="any" id="max-${c.name}" value="1"></td>` +
      `<td id="peak-${c.name}"></td></tr>`).join("");
  for (const inp of $("ranges").querySelectorAll("input")) {
    inp.addEventListener("change", () => { $("autoscale").checked = false; draw(); });
  }
}

function buildLamps(s) {
  $("lamps").innerHTML = s.amplifiers
    .map((a) => `<span class="lamp" id="lamp-${a}">${a} <span id="amp-${a}"></span></span>`)
    .join("");
  // The same amplifiers (an edit elsewhere in the file): the lamps stay as they were.
  if (P.lit.length !== s.amplifiers.length) {
    P.lit = s.amplifiers.map(() => false);
    P.amps = s.amplifiers.map(() => 0);
  }
  showLamps();
}

async function loadDiagram() {
  try {
    const r = await fetch("/api/diagram.svg");
    if (!r.ok) return;
    $("diagram").innerHTML = await r.text();
    const svg = $("diagram").querySelector("svg");
    if (!svg || !P.state) return;
    for (const a of P.state.amplifiers) {
      const g = svg.querySelector(`g.symbol[data-id="${a}"]`);
      if (!g) continue;
      const [x, y, w] = g.dataset.bbox.split(" ").map(Number);
      const t = document.createElementNS("http://www.w3.org/2000/svg", "text");
      t.setAttribute("id", "live-" + a);
      t.setAttribute("class", "live");
      t.setAttribute("x", x + w / 2);
      t.setAttribute("y", y - 4);
      t.setAttribute("text-anchor", "middle");
      svg.appendChild(t);
    }
    showLamps();
  } catch (e) { /* the diagram is optional */ }
}

function showLamps() {
  if (!P.state) return;
  P.state.amplifiers.forEach((a, i) => {
    const lit = !!P.lit[i];
    const lamp = $("lamp-" + a);
    if (lamp) lamp.classList.toggle("lit", lit);
    const v = P.amps[i];
    const text = Number.isFinite(v) ? v.toFixed(2) + " V" : "";
    const amp = $("amp-" + a);
    if (amp) amp.textContent = text;
    const live = $("live-" + a);
    if (live) { live.textContent = text; live.classList.toggle("lit", lit); }
    const g = document.querySelector(`#diagram g.symbol[data-id="${a}"]`);
    if (g) g.classList.toggle("lit", lit);
  });
}

// ---- the stream ----------------------------------------------------------------------------

function onRun(m) {
  if (P.cur && P.cur.end && P.cur.end.outcome !== "stopped" && m.mode === "repop") {
    P.persist.unshift(P.cur);
    const n = Math.max(0, Number($("persist").value) || 0);
    P.persist.length = Math.min(P.persist.length, n);
  } else if (m.mode !== "repop") {
    P.persist = [];
  }
  P.cur = { run: m.run, rep: m.rep, mode: m.mode, time: m.time, t: [], v: m.channels.map(() => []), end: null };
  P.lit = P.lit.map(() => false);
  $("run-info").textContent = `run ${m.run}` + (m.rep ? ` · rep ${m.rep}` : "") + ` · ${m.mode}`;
}

function onRows(m) {
  const c = P.cur;
  if (!c || m.run !== c.run) return;
  for (const t of m.t) c.t.push(t);
  m.v.forEach((col, i) => { for (const x of col) c.v[i].push(x); });
  for (const i of m.lit) P.lit[i] = true;
  if (m.amps.length) P.amps = m.amps;
  showLamps();
  schedule();
}

function onEnd(m) {
  P.ends += 1;
  P.lastEnd = m;
  const c = P.cur;
  if (!c || m.run !== c.run) return;
  c.end = m;
  P.lit = m.lamps;
  showLamps();
  $("summary").textContent = m.summary;
  if (P.state) {
    P.state.channels.forEach((ch, i) => {
      const s = m.stats[i];
      const cell = $("peak-" + ch.name);
      if (cell && s) cell.textContent = Math.max(Math.abs(s[0]), Math.abs(s[1])).toPrecision(4);
    });
  }
  $("run-info").textContent = `run ${m.run}` + (m.rep ? ` · rep ${m.rep}` : "") + ` · ${m.mode} · ${m.outcome}`;
  schedule();
}

function connect() {
  const es = new EventSource("/api/events");
  es.onopen = () => { $("link").className = "link up"; };
  es.onerror = () => { $("link").className = "link down"; };
  es.addEventListener("state", (e) => onState(JSON.parse(e.data)));
  es.addEventListener("run", (e) => onRun(JSON.parse(e.data)));
  es.addEventListener("rows", (e) => onRows(JSON.parse(e.data)));
  es.addEventListener("end", (e) => onEnd(JSON.parse(e.data)));
  es.addEventListener("fault", (e) => {
    const f = JSON.parse(e.data);
    message(f.error.trim(), false);
  });
}

// ---- the scope -----------------------------------------------------------------------------

let drawPending = false;
function schedule() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => { drawPending = false; draw(); });
}

/// The range of channel `i`: autoscaled over what is drawn, or the fixed one typed in.
function range(i, traces) {
  const name = P.state.channels[i].name;
  if (!$("autoscale").checked) {
    const lo = Number($("min-" + name).value), hi = Number($("max-" + name).value);
    if (Number.isFinite(lo) && Number.isFinite(hi) && hi > lo) return [lo, hi];
  }
  let lo = Infinity, hi = -Infinity;
  for (const tr of traces) for (const x of tr.v[i]) {
    if (Number.isFinite(x)) { if (x < lo) lo = x; if (x > hi) hi = x; }
  }
  if (!(hi > lo)) { const m = Number.isFinite(lo) ? lo : 0; lo = m - 1; hi = m + 1; }
  const pad = 0.05 * (hi - lo);
  if ($("autoscale").checked) {
    $("min-" + name).value = (lo - pad).toPrecision(4);
    $("max-" + name).value = (hi + pad).toPrecision(4);
  }
  return [lo - pad, hi + pad];
}

function draw() {
  const cv = $("scope"), g = cv.getContext("2d");
  const W = cv.width, H = cv.height;
  g.fillStyle = "#0d1a12";
  g.fillRect(0, 0, W, H);
  if (!P.state || !P.cur) return;
  const traces = [P.cur, ...P.persist];
  if ($("view").value === "xy") drawXY(g, W, H, traces);
  else drawTime(g, W, H, traces);
}

function grid(g, x0, y0, w, h) {
  g.strokeStyle = "#274"; g.lineWidth = 1;
  g.beginPath();
  for (let k = 0; k <= 10; k++) { const x = x0 + (w * k) / 10; g.moveTo(x, y0); g.lineTo(x, y0 + h); }
  for (let k = 0; k <= 4; k++) { const y = y0 + (h * k) / 4; g.moveTo(x0, y); g.lineTo(x0 + w, y); }
  g.stroke();
}

function drawTime(g, W, H, traces) {
  const chans = P.state.channels, n = chans.length;
  const left = 60, lane = (H - 20) / Math.max(n, 1);
  const tmax = Math.max(P.cur.time || 0, ...traces.map((t) => t.t.length ? t.t[t.t.length - 1] : 0)) || 1;
  const w = W - left - 10;
  chans.forEach((ch, i) => {
    const y0 = 5 + i * lane, h = lane - 10;
    grid(g, left, y0, w, h);
    const [lo, hi] = range(i, traces);
    g.fillStyle = "#9c9"; g.font = "11px monospace";
    g.fillText(hi.toPrecision(3), 2, y0 + 10);
    g.fillText(lo.toPrecision(3), 2, y0 + h);
    g.fillStyle = COLORS[i % COLORS.length];
    g.fillText(`${ch.name} (${ch.unit})`, left + 4, y0 + 12);
    traces.slice().reverse().forEach((tr, k) => {
      const age = traces.length - 1 - k;
      g.globalAlpha = age === 0 ? 1 : Math.max(0.08, 0.5 / age);
      line(g, tr.t, tr.v[i], (t) => left + (w * t) / tmax, (v) => y0 + h - (h * (v - lo)) / (hi - lo), COLORS[i % COLORS.length]);
    });
    g.globalAlpha = 1;
  });
  g.fillStyle = "#9c9";
  g.fillText("0", left, H - 4);
  g.fillText(tmax.toPrecision(3) + " s", W - 60, H - 4);
}

function drawXY(g, W, H, traces) {
  const xi = Number($("xch").value), yi = Number($("ych").value);
  const chans = P.state.channels;
  const left = 60, top = 10, w = W - left - 10, h = H - 40;
  grid(g, left, top, w, h);
  const [xlo, xhi] = range(xi, traces), [ylo, yhi] = range(yi, traces);
  traces.slice().reverse().forEach((tr, k) => {
    const age = traces.length - 1 - k;
    g.globalAlpha = age === 0 ? 1 : Math.max(0.08, 0.5 / age);
    line(g, tr.v[xi], tr.v[yi], (x) => left + (w * (x - xlo)) / (xhi - xlo), (y) => top + h - (h * (y - ylo)) / (yhi - ylo), COLORS[0]);
  });
  g.globalAlpha = 1;
  g.fillStyle = "#9c9"; g.font = "11px monospace";
  g.fillText(`${chans[yi].name} (${chans[yi].unit}) ${yhi.toPrecision(3)}`, 2, top + 10);
  g.fillText(ylo.toPrecision(3), 2, top + h);
  g.fillText(`${xlo.toPrecision(3)}`, left, H - 12);
  g.fillText(`${chans[xi].name} (${chans[xi].unit}) ${xhi.toPrecision(3)}`, W - 200, H - 12);
}

function line(g, xs, ys, fx, fy, color) {
  g.strokeStyle = color; g.lineWidth = 1.5;
  if (xs.length === 1 && ys.length === 1 && xs !== ys && P.state && $("view").value === "time") {
    // IC: one held row, drawn as the level it holds.
    const y = fy(ys[0]);
    g.beginPath(); g.moveTo(fx(0), y); g.lineTo(g.canvas.width - 10, y); g.stroke();
    return;
  }
  g.beginPath();
  let pen = false;
  const n = Math.min(xs.length, ys.length);
  for (let j = 0; j < n; j++) {
    const x = fx(xs[j]), y = fy(ys[j]);
    if (!Number.isFinite(x) || !Number.isFinite(y)) { pen = false; continue; }
    if (pen) g.lineTo(x, y); else { g.moveTo(x, y); pen = true; }
  }
  g.stroke();
}

// ---- controls ------------------------------------------------------------------------------

for (const b of document.querySelectorAll("#modes button")) {
  b.addEventListener("click", () => post("/api/mode", { mode: b.dataset.mode }));
}
$("op-time").addEventListener("change", () => post("/api/mode", { op_time: Number($("op-time").value) }));
$("ic-time").addEventListener("change", () => post("/api/mode", { ic_time: Number($("ic-time").value) }));
$("speed").addEventListener("change", () => post("/api/mode", { speed: Number($("speed").value) }));
$("realtime").addEventListener("change", () => post("/api/mode", { realtime: $("realtime").checked }));
$("save").addEventListener("click", async () => {
  const r = await post("/api/save");
  if (r) message(r.saved, true);
});
for (const id of ["view", "xch", "ych", "autoscale", "persist"]) $(id).addEventListener("change", draw);

connect();
