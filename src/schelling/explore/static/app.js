"use strict";
// schelling explore: the page. It builds its controls from the schema the server sends,
// draws the frames it receives (acknowledging each once drawn, so the server never sends
// faster than the page can draw), and plots the series. No rule of any model lives here.

const FRAME = 1, FILE = 2;
const $ = (id) => document.getElementById(id);

const app = {
  transport: null,    // how messages travel (see the transport below)
  schema: null,       // model name -> schema
  model: null,        // the model shown
  state: null,        // the last state message
  series: {},         // key -> values, as received
  theory: {},         // key -> {t, y}
  plots: [],
  pending: null,      // the newest frame not drawn yet
  drawScheduled: false,
  framesDrawn: 0,
  fpsCount: 0,
  fpsStamp: performance.now(),
  fps: 0,
  tNow: 0,
  lut: null,
  image: null,        // ImageData of the last image frame
  lastFrame: null,    // header of the last frame drawn
  ringData: null,
  dirtyParams: false,
};
window.explorer = app;  // for the tests and the curious
app.send = (obj) => send(obj);

// ---- the transport ---------------------------------------------------------------------
// The one place that knows how the messages travel. A transport is an object with
// open({text, binary, closed}) (text gets each parsed JSON message, binary each ArrayBuffer,
// closed a reason, "" if none) and send(text). Here a websocket to the explorer's server (the
// page's token, if its URL has one, goes along), unless the code embedding this page (the
// notebook widget: the kernel is the server) passes its own as `explorerTransport`.
function websocketTransport() {
  let ws = null;
  return {
    open(on) {
      const proto = location.protocol === "https:" ? "wss:" : "ws:";
      const query = new URLSearchParams(location.search);
      const params = new URLSearchParams();
      for (const key of ["model", "token"]) if (query.get(key)) params.set(key, query.get(key));
      const qs = params.toString();
      ws = new WebSocket(`${proto}//${location.host}/ws` + (qs ? "?" + qs : ""));
      ws.binaryType = "arraybuffer";
      ws.onmessage = (ev) => (typeof ev.data === "string" ? on.text(JSON.parse(ev.data)) : on.binary(ev.data));
      ws.onclose = (ev) => on.closed(ev.reason || "");
    },
    send(text) { if (ws && ws.readyState === WebSocket.OPEN) ws.send(text); },
  };
}
const embedded = typeof explorerTransport === "object";

// ---- connection ------------------------------------------------------------------------
function connect() {
  app.refused = null;
  app.connected = true;
  app.transport = embedded ? explorerTransport : websocketTransport();
  app.transport.open({text: onText, binary: onBinary, closed: onDisconnect});
}

function send(obj) {
  if (app.transport) app.transport.send(JSON.stringify(obj));
}

function onDisconnect(why) {
  app.transport = null;
  app.connected = false;
  busy(false);
  let text;
  if (app.refused) text = app.refused;
  else if (why) text = `the explorer closed this tab (${why})`;
  else text = "the explorer's server went away (it stopped, or the network did)";
  // a page of its own can connect again; a page embedded elsewhere is reopened by its host
  const run = app.saved && !embedded ? " Reconnecting sets the same run up again: the same seed and parameters, from t = 0." : "";
  showOffline(text + "." + run);
}

function showOffline(text) {
  $("offline-text").textContent = text;
  $("offline").hidden = false;
  $("reconnect").hidden = embedded;
  $("play").textContent = "Play"; $("play").classList.remove("playing");
}

function reconnect() {
  // a new session knows nothing of this page: start afresh, and ask for the run again
  $("offline").hidden = true;
  app.restoring = app.saved || null;
  app.state = null;
  app.series = {};
  app.index = null;
  connect();
}

function onText(msg) {
  switch (msg.type) {
    case "full": app.refused = msg.message; break;
    case "schema": onSchema(msg); break;
    case "state": onState(msg); break;
    case "theory": onTheory(msg); break;
    case "error": showError(msg.message); break;
    case "notice": showNotice(msg.message); break;
  }
}

function onBinary(buf) {
  const view = new DataView(buf);
  const kind = view.getUint8(0);
  const n = view.getUint32(1, true);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 5, n)));
  const payload = new Uint8Array(buf, 5 + n);
  if (kind === FRAME) onFrame(head, payload);
  else if (kind === FILE) onFile(head, payload);
}

// ---- the schema and the controls ---------------------------------------------------------
function onSchema(msg) {
  app.schema = msg.models;
  if (app.restoring) {  // after a reconnect: the run this page showed, from its seed
    const r = app.restoring;
    app.restoring = null;
    if (msg.models[r.model]) {
      busy(true);
      send({type: "setup", model: r.model, params: r.params});
      if (r.speed !== undefined) send({type: "speed", value: r.speed});
      if ($("unhappy").checked) send({type: "view", unhappy: true});
    }
  }
  applyColours(Object.values(msg.models)[0].colours);
  $("version").textContent = msg.version;
  const nav = $("models");
  nav.innerHTML = "";
  for (const [name, s] of Object.entries(msg.models)) {
    const b = document.createElement("button");
    b.textContent = s.title;
    b.dataset.model = name;
    b.onclick = () => { busy(true); send({type: "setup", model: name, params: {}}); };
    nav.appendChild(b);
  }
}

function buildControls(model) {
  const s = app.schema[model];
  app.model = model;
  for (const b of $("models").children) b.classList.toggle("active", b.dataset.model === model);
  const form = $("params");
  form.innerHTML = "";
  for (const p of s.params) form.appendChild(paramRow(p));
  const presets = $("presets");
  presets.innerHTML = "";
  for (const [name, values] of Object.entries(s.presets || {})) {
    const b = document.createElement("button");
    b.textContent = name;
    b.title = `the ${name} rule with its usual parameters`;
    b.dataset.preset = name;
    b.onclick = () => { setValues(values); setup(); };
    presets.appendChild(b);
  }
  presets.hidden = !Object.keys(s.presets || {}).length;
  // speed slider over the schema's speeds
  const speed = $("speed");
  speed.max = String(s.speeds.length - 1);
  $("unhappy-row").hidden = model !== "lattice";
  // plots
  const box = $("plots");
  box.innerHTML = "";
  app.plots = s.plots.map((spec) => new LinePlot(box, spec, app.timeUnit || s.time_unit));
  buildLegend();
  applyWhen();
}

function paramRow(p) {
  const row = document.createElement("div");
  row.className = "param";
  row.dataset.name = p.name;
  const label = document.createElement("label");
  label.className = "name";
  label.textContent = p.label;
  label.htmlFor = "p-" + p.name;
  row.appendChild(label);
  const inputs = document.createElement("div");
  inputs.className = "inputs";
  if (p.kind === "choice") {
    const sel = document.createElement("select");
    sel.id = "p-" + p.name;
    sel.name = p.name;
    for (const c of p.choices) {
      const o = document.createElement("option");
      o.value = c.value; o.textContent = c.label;
      sel.appendChild(o);
    }
    sel.value = p.default;
    sel.onchange = () => { applyWhen(); markDirty(); choiceHelp(p, sel, row); };
    inputs.appendChild(sel);
  } else if (p.kind === "seed") {
    const t = document.createElement("input");
    t.type = "text"; t.inputMode = "numeric"; t.id = "p-" + p.name; t.name = p.name;
    t.className = "seed"; t.placeholder = "empty: a new seed";
    t.oninput = markDirty;
    inputs.appendChild(t);
  } else {
    const range = document.createElement("input");
    range.type = "range";
    range.setAttribute("aria-label", p.label + " slider");
    range.dataset.role = "slider";
    const num = document.createElement("input");
    num.type = "number"; num.id = "p-" + p.name; num.name = p.name;
    num.step = p.kind === "int" ? "1" : "any";
    if (p.minimum !== undefined) num.min = p.minimum;
    if (p.maximum !== undefined) num.max = p.maximum;
    if (p.log) {
      range.min = Math.log10(p.minimum); range.max = Math.log10(p.maximum); range.step = "any";
    } else {
      range.min = p.minimum; range.max = p.maximum; range.step = p.step || "any";
    }
    const toRange = (v) => (p.log ? Math.log10(v) : v);
    const fromRange = (v) => {
      let x = p.log ? Math.pow(10, v) : Number(v);
      if (p.kind === "int") x = Math.round(x);
      else if (p.log) x = parseFloat(x.toPrecision(3));
      else if (p.step) x = parseFloat((Math.round(x / p.step) * p.step).toPrecision(10));
      return x;
    };
    range.oninput = () => { num.value = fromRange(range.value); markDirty(); };
    num.oninput = () => { if (num.value !== "" && isFinite(Number(num.value))) range.value = toRange(Number(num.value)); markDirty(); };
    num.value = p.default;
    range.value = toRange(p.default);
    inputs.appendChild(range);
    inputs.appendChild(num);
  }
  row.appendChild(inputs);
  const help = document.createElement("div");
  help.className = "help";
  help.textContent = p.help || "";
  row.appendChild(help);
  if (p.kind === "choice") choiceHelp(p, inputs.firstChild, row);
  return row;
}

function choiceHelp(p, sel, row) {
  // the help of the option chosen, if it has one
  const c = p.choices.find((c) => c.value === sel.value);
  const help = row.querySelector(".help");
  if (help) help.textContent = (c && c.help) || p.help || "";
}

function controlValue(p) {
  const el = $("p-" + p.name);
  if (!el) return undefined;
  if (p.kind === "choice") return el.value;
  if (p.kind === "seed") return el.value.trim() === "" ? null : el.value.trim();
  const v = el.value.trim();
  // what the box holds is sent as is: the server says what is wrong with it
  return v !== "" && isFinite(Number(v)) ? Number(v) : v;
}

function setValues(values) {
  const s = app.schema[app.model];
  for (const p of s.params) {
    if (!(p.name in values)) continue;
    const el = $("p-" + p.name);
    if (!el) continue;
    const v = values[p.name];
    el.value = v === null ? "" : String(v);
    if (p.kind === "choice") choiceHelp(p, el, el.closest(".param"));
    if (p.kind === "int" || p.kind === "float") {
      const range = el.parentNode.querySelector("[data-role=slider]");
      if (range && v !== null) range.value = p.log ? Math.log10(v) : v;
    }
  }
  applyWhen();
}

function currentParams() {
  const s = app.schema[app.model];
  const choices = {};
  for (const p of s.params) if (p.kind === "choice") choices[p.name] = controlValue(p);
  const out = {};
  for (const p of s.params) {
    if (p.when && !Object.entries(p.when).every(([k, vs]) => vs.includes(choices[k]))) continue;
    out[p.name] = controlValue(p);
  }
  return out;
}

function applyWhen() {
  const s = app.schema[app.model];
  const choices = {};
  for (const p of s.params) if (p.kind === "choice") choices[p.name] = controlValue(p);
  for (const p of s.params) {
    const row = document.querySelector(`.param[data-name="${p.name}"]`);
    if (!row) continue;
    row.hidden = !!p.when && !Object.entries(p.when).every(([k, vs]) => vs.includes(choices[k]));
  }
}

function markDirty() {
  app.dirtyParams = true;
  $("setup").classList.add("pending");
}

function setup(freshSeed) {
  const params = currentParams();
  if (freshSeed) params.seed = null;
  document.querySelectorAll(".param.invalid").forEach((r) => r.classList.remove("invalid"));
  busy(true);
  send({type: "setup", model: app.model, params});
}

function busy(on) {
  // a set-up can take a moment (Model B computes its whole run): say so
  const b = $("setup");
  b.textContent = on ? "Setting up\u2026" : "Set up";
  b.disabled = on;
}

// ---- messages ------------------------------------------------------------------------
function onState(msg) {
  busy(false);
  const first = app.state === null || app.state.model !== msg.model;
  const newRun = app.state === null || app.state.run !== msg.run;
  if (first || msg.time_unit !== app.timeUnit) {
    app.timeUnit = msg.time_unit;
    buildControls(msg.model);
  }
  if (newRun) {
    app.series = {};
    app.tNow = msg.t;
    setValues(msg.params);
    app.dirtyParams = false;
    $("setup").classList.remove("pending");
    hideError();
  }
  app.state = msg;
  // what a reconnect sets up again (a new server knows nothing of this page)
  app.saved = {model: msg.model, params: {...msg.params, seed: msg.seed}, speed: msg.speed};
  $("p-seed").value = msg.seed;
  const s = app.schema[msg.model];
  const idx = s.speeds.indexOf(msg.speed);
  $("speed").value = String(idx >= 0 ? idx : s.speeds.length - 1);
  speedLabel();
  const play = $("play");
  play.textContent = msg.playing ? "Pause" : "Play";
  play.classList.toggle("playing", msg.playing);
  play.disabled = !!msg.finished;
  $("step").disabled = !!msg.finished;
  showEquivalent(msg.command, msg.python);
  const info = $("info");
  info.innerHTML = "";
  for (const [k, v] of msg.info) {
    const dt = document.createElement("dt"); dt.textContent = k;
    const dd = document.createElement("dd"); dd.textContent = v;
    info.appendChild(dt); info.appendChild(dd);
  }
  $("runstatus").textContent = msg.status || "";
}

function showEquivalent(command, python) {
  setText("command", command || "(no command-line equivalent for this start: use the Python below)");
  $("command").dataset.copyText = command || "";
  setText("python", python);
  $("python").dataset.copyText = python;
}

// a text changed only when it changes: every change costs the page a layout
function setText(id, text) {
  const el = $(id);
  if (el.textContent !== text) el.textContent = text;
}

function onTheory(msg) {
  app.theory = msg.curves || {};
  const notes = $("notes");
  notes.innerHTML = "";
  for (const n of msg.notes || []) {
    const li = document.createElement("li"); li.textContent = n; notes.appendChild(li);
  }
}

function onFrame(head, payload) {
  if (head.kind === "map" && head.geometry) mapGeometry = head.geometry;
  if (app.state && head.run !== app.state.run) {  // a frame of the previous run, sent before it ended
    send({type: "ack", frame: head.frame});
    return;
  }
  // the series points travel with the frames: keep them all, even of frames not drawn
  for (const [k, vs] of Object.entries(head.series || {})) {
    if (!app.series[k]) app.series[k] = [];
    for (const v of vs) app.series[k].push(v);
  }
  if (head.kind === "image") {
    // the index image is kept here; a delta frame carries only the pixels that changed
    const n = head.width * head.height;
    if (head.delta !== undefined && app.index && app.index.length === n) {
      const m = head.delta;
      const pos = new Uint32Array(payload.buffer.slice(payload.byteOffset, payload.byteOffset + 4 * m));
      const codes = payload.subarray(4 * m, 5 * m);
      for (let k = 0; k < m; k++) app.index[pos[k]] = codes[k];
      if (!app.redrawAll) (app.changed = app.changed || []).push(pos);
    } else {
      // coloured as it is unpacked, into the picture drawn last, when it has the size
      const img = app.image;
      const paint = !!img && img.width === head.width && img.height === head.height;
      app.index = unpackIndex(payload, n, head.bits || 8, app.index,
                              paint ? new Uint32Array(img.data.buffer) : null);
      app.redrawAll = !paint;
      app.changed = [];
    }
  }
  app.pending = {head, payload: head.kind === "image" ? null : payload.slice()};
  if (!app.drawScheduled) {
    app.drawScheduled = true;
    requestAnimationFrame(drawPending);
  }
}

// a picture packed at `bits` (1, 2, 4 or 8) bits a pixel, the low bits first (frames.py), as
// a byte a pixel, into `into` when it has the size; with `rgba`, coloured into it too (one pass)
function unpackIndex(bytes, n, bits, into, rgba) {
  const out = into && into.length === n ? into : new Uint8Array(n);
  const lut = palette();
  if (bits === 8) {
    out.set(bytes.subarray(0, n));
    if (rgba) for (let i = 0; i < n; i++) rgba[i] = lut[out[i]];
    return out;
  }
  const per = 8 / bits, mask = (1 << bits) - 1, full = Math.floor(n / per);
  let i = 0;
  if (rgba) {
    for (let j = 0; j < full; j++) {
      let v = bytes[j];
      for (let k = 0; k < per; k++, v >>= bits, i++) { const c = v & mask; out[i] = c; rgba[i] = lut[c]; }
    }
  } else {
    for (let j = 0; j < full; j++) {
      let v = bytes[j];
      for (let k = 0; k < per; k++, v >>= bits) out[i++] = v & mask;
    }
  }
  for (let v = bytes[full]; i < n; v >>= bits, i++) { out[i] = v & mask; if (rgba) rgba[i] = lut[out[i]]; }
  return out;
}

function drawPending() {
  app.drawScheduled = false;
  const f = app.pending;
  if (!f) return;
  app.pending = null;
  const h = f.head;
  if (h.kind === "image") drawImage(h);
  else if (h.kind === "ring") drawRing(h, f.payload);
  else if (h.kind === "map") {
    app.image = null; app.index = null;
    drawMap(h, f.payload, $("city"), $("canvas-box"));
  }
  app.lastFrame = h;
  app.tNow = h.t;
  schedulePlots();  // the equivalent command and Python follow with the plots
  setText("t", formatTime(h.t));
  app.framesDrawn += 1;
  setText("frames", String(app.framesDrawn));
  setText("runstatus", h.status || "");
  const st = h.stats || {};
  setText("rate", st.playing ? rateText(st) : "");
  if (app.state && app.state.playing !== st.playing && !st.playing) {
    $("play").textContent = "Play"; $("play").classList.remove("playing");
  }
  send({type: "ack", frame: h.frame});
  app.fpsCount += 1;
}

// the plots are redrawn at most every PLOT_MS: enough for the eye, and the page's time is
// better spent on the picture
const PLOT_MS = 100;
function schedulePlots() {
  if (app.plotTimer) return;
  const wait = Math.max(0, PLOT_MS - (performance.now() - (app.plotStamp || 0)));
  app.plotTimer = setTimeout(() => { app.plotTimer = null; drawPlots(); }, wait);
}

function drawPlots() {
  app.plotStamp = performance.now();
  const h = app.lastFrame || {};
  // the lines of code that make this run: with the plots (ten times a second at most), not
  // with every frame, as each change of text lays the page out again
  if (h.command !== undefined) showEquivalent(h.command, h.python);
  for (const p of app.plots) p.draw(app.series, app.theory, {logx: $("logt").checked, tNow: app.tNow, tEnd: h.t_end});
  app.plotsDrawn = (app.plotsDrawn || 0) + 1;
}

function formatTime(t) {
  if (t === 0) return "0";
  if (t >= 1e5) return t.toExponential(3);
  return parseFloat(t.toPrecision(6)).toString();
}

function rateText(st) {
  const num = (v) => (v >= 1e4 ? v.toExponential(2) : v.toFixed(v < 10 ? 2 : 0));
  if (app.model === "ring" || app.model === "patches") return num(st.t_per_s) + " t/s";
  const unit = app.model === "wellmixed" ? "steps/s"
    : (app.state && app.state.params.rule === "classic" ? "sweeps/s" : "attempts/s");
  return num(st.steps_per_s) + " " + unit;
}

setInterval(() => {
  const now = performance.now();
  app.fps = app.fpsCount * 1000 / (now - app.fpsStamp);
  app.fpsCount = 0;
  app.fpsStamp = now;
  $("fps").textContent = app.fps.toFixed(0);
}, 1000);

// ---- pictures ----------------------------------------------------------------------------
function applyColours(c) {
  // the package's colours (schelling.colours, sent with the schema): pictures and style sheet
  app.colours = c;
  app.lut = null;
  const root = document.documentElement.style;
  root.setProperty("--a", c.A);
  root.setProperty("--b", c.B);
}

function palette() {
  if (app.lut) return app.lut;
  // the index codes: vacant, A, B, unhappy A, unhappy B, gap (as in render.py)
  const c = app.colours;
  const colours = [c.vacant, c.A, c.B, c.unhappy_A, c.unhappy_B, c.gap];
  const lut = new Uint32Array(256);
  colours.forEach((c, i) => {
    const r = parseInt(c.slice(1, 3), 16), g = parseInt(c.slice(3, 5), 16), b = parseInt(c.slice(5, 7), 16);
    lut[i] = (255 << 24) | (b << 16) | (g << 8) | r;  // little-endian RGBA
  });
  app.lut = lut;
  return lut;
}

function context2d(canvas) {
  // a canvas in main memory: written whole each frame, it is cheaper there than as a GPU
  // resource (and far cheaper where the GPU is emulated in software)
  return canvas.getContext("2d", {willReadFrequently: true});
}

function fitCanvas(canvas, w, h) {
  // an integer zoom when the picture fits (pixel-exact); scaled down to fit otherwise
  const box = $("canvas-box");
  const avail = Math.max(100, Math.min(box.clientWidth, window.innerHeight - 190));
  const side = Math.max(w, h);
  let zoom = Math.floor(avail / side);
  let css;
  if (zoom >= 1) { css = zoom; canvas.classList.remove("smooth"); }
  else { css = avail / side; canvas.classList.add("smooth"); }
  canvas.style.width = Math.round(w * css) + "px";
  canvas.style.height = Math.round(h * css) + "px";
}

function drawImage(h) {
  const canvas = $("city");
  if (canvas.width !== h.width || canvas.height !== h.height || !app.image) {
    canvas.width = h.width; canvas.height = h.height;
    app.image = null;
  }
  fitCanvas(canvas, h.width, h.height);
  const ctx = context2d(canvas);
  if (!app.image) { app.image = ctx.createImageData(h.width, h.height); app.redrawAll = true; }
  const out = new Uint32Array(app.image.data.buffer);
  const lut = palette(), idx = app.index;
  if (app.redrawAll) {
    for (let i = 0; i < idx.length; i++) out[i] = lut[idx[i]];
  } else {  // only the pixels that changed since the last drawing
    for (const pos of app.changed || []) for (let k = 0; k < pos.length; k++) out[pos[k]] = lut[idx[pos[k]]];
  }
  app.redrawAll = false;
  app.changed = [];
  ctx.putImageData(app.image, 0, 0);
}

function drawRing(h, payload) {
  const N = h.N;
  const f = new Float32Array(payload.buffer, payload.byteOffset, 2 * N);
  const canvas = $("city");
  const box = $("canvas-box");
  const cssW = Math.min(box.clientWidth, 720), cssH = Math.round(cssW * 0.55);
  const dpr = window.devicePixelRatio || 1;
  canvas.classList.add("smooth");
  if (canvas.width !== Math.round(cssW * dpr) || canvas.height !== Math.round(cssH * dpr)) {
    canvas.width = Math.round(cssW * dpr); canvas.height = Math.round(cssH * dpr);
  }
  canvas.style.width = cssW + "px"; canvas.style.height = cssH + "px";
  app.image = null;
  app.index = null;
  const ctx = context2d(canvas);
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, cssW, cssH);
  const m = {l: 44, r: 8, t: 10, b: 28};
  const pw = cssW - m.l - m.r, ph = cssH - m.t - m.b;
  const bw = pw / N, gap = Math.min(3, bw * 0.12);
  for (let i = 0; i < N; i++) {
    const a = f[i], b = f[N + i];
    const x = m.l + i * bw + gap / 2, w = bw - gap;
    ctx.fillStyle = app.colours.ring_vacant; ctx.fillRect(x, m.t, w, ph);
    ctx.fillStyle = app.colours.A; ctx.fillRect(x, m.t + ph * (1 - a), w, ph * a);
    ctx.fillStyle = app.colours.B; ctx.fillRect(x, m.t + ph * (1 - a - b), w, ph * b);
    if (h.mf_alpha) {
      const y = m.t + ph * (1 - h.mf_alpha[i]);
      ctx.strokeStyle = app.colours.theory; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x + w, y); ctx.stroke();
    }
  }
  ctx.fillStyle = "#5d6d7e"; ctx.font = "11px system-ui, sans-serif";
  ctx.textAlign = "right"; ctx.textBaseline = "middle";
  for (const v of [0, 0.25, 0.5, 0.75, 1]) ctx.fillText(String(v), m.l - 6, m.t + ph * (1 - v));
  ctx.textAlign = "center"; ctx.textBaseline = "top";
  const every = Math.max(1, Math.ceil(N / 20));
  for (let i = 0; i < N; i += every) ctx.fillText(String(i), m.l + (i + 0.5) * bw, m.t + ph + 4);
  ctx.fillText("patch i", m.l + pw / 2, m.t + ph + 15);
  ctx.save(); ctx.translate(11, m.t + ph / 2); ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = "middle"; ctx.fillText("density", 0, 0); ctx.restore();
  app.ringData = {alpha: Array.from(f.slice(0, N)), beta: Array.from(f.slice(N))};
}

// ---- files ---------------------------------------------------------------------------------
function onFile(head, payload) {
  const blob = new Blob([payload], {type: head.mime});
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url; a.download = head.filename;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
  showNotice(`saved ${head.filename} (${(payload.length / 1024).toFixed(0)} kB) to your downloads`);
}

// ---- errors and notices --------------------------------------------------------------------
let noticeTimer = null;
function showNotice(text) {
  const n = $("notice");
  n.textContent = text; n.hidden = false;
  clearTimeout(noticeTimer);
  noticeTimer = setTimeout(() => { n.hidden = true; }, 4000);
}

function showError(text, sticky) {
  busy(false);
  $("error-text").textContent = text;
  $("error").hidden = false;
  // point at the control the message names, if any
  if (app.schema && app.model) {
    for (const p of app.schema[app.model].params) {
      const row = document.querySelector(`.param[data-name="${p.name}"]`);
      if (row && text.startsWith(p.label)) row.classList.add("invalid");
    }
  }
  app.errorSticky = !!sticky;
}

function hideError() {
  if (!app.errorSticky) $("error").hidden = true;
}

// ---- buttons -------------------------------------------------------------------------------
function speedLabel() {
  const s = app.schema[app.model];
  const v = s.speeds[Number($("speed").value)];
  $("speed-label").textContent = v === 0 ? "max" : `${v} t/s`;
  $("speed-label").title = v === 0 ? "as fast as the engine runs" : `${v} units of time per second`;
  return v;
}

function wire() {
  $("setup").onclick = () => setup(false);
  $("newseed").onclick = () => setup(true);
  $("step").onclick = () => send({type: "step"});
  $("play").onclick = () => send({type: app.state && app.state.playing ? "pause" : "play"});
  $("speed").oninput = () => speedLabel();
  $("speed").onchange = () => send({type: "speed", value: speedLabel()});
  $("unhappy").onchange = () => { send({type: "view", unhappy: $("unhappy").checked}); buildLegend(); };
  $("logt").onchange = drawPlots;
  $("error-close").onclick = () => { $("error").hidden = true; };
  $("reconnect").onclick = reconnect;
  for (const b of document.querySelectorAll("[data-export]")) {
    b.onclick = () => send({type: "export", format: b.dataset.export});
  }
  for (const b of document.querySelectorAll("button.copy")) {
    b.onclick = () => copy($(b.dataset.copy).dataset.copyText || "", b);
  }
  $("params").addEventListener("keydown", (ev) => { if (ev.key === "Enter") { ev.preventDefault(); setup(false); } });
  document.addEventListener("keydown", (ev) => {
    const tag = (ev.target && ev.target.tagName) || "";
    if (ev.key === " " && !["INPUT", "SELECT", "TEXTAREA", "BUTTON"].includes(tag)) {
      ev.preventDefault();
      $("play").click();
    }
  });
  window.addEventListener("resize", () => {
    if (app.lastFrame && app.lastFrame.kind === "image") fitCanvas($("city"), app.lastFrame.width, app.lastFrame.height);
    drawPlots();
  });
}

function buildLegend() {
  const s = app.schema[app.model];
  const legend = $("legend");
  legend.innerHTML = "";
  for (const item of s.legend) {
    if (item.label.startsWith("unhappy") && !$("unhappy").checked) continue;
    const span = document.createElement("span");
    span.innerHTML = `<span class="swatch" style="background:${item.colour}"></span>${item.label}`;
    legend.appendChild(span);
  }
}

function copy(text, button) {
  const done = () => { const old = button.textContent; button.textContent = "copied"; setTimeout(() => { button.textContent = old; }, 1200); };
  if (navigator.clipboard && window.isSecureContext) {
    navigator.clipboard.writeText(text).then(done, () => fallbackCopy(text, done));
  } else fallbackCopy(text, done);
}

function fallbackCopy(text, done) {
  const ta = document.createElement("textarea");
  ta.value = text; document.body.appendChild(ta); ta.select();
  try { document.execCommand("copy"); done(); } catch (e) { /* nothing more to try */ }
  ta.remove();
}

wire();
connect();
