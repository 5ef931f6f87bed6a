// The PSS browser viewer. A plan of the building with every robot of the fleet (coloured by the
// time since its last sync, clickable) beside a 3D view that follows the selected robot; the
// predicted robot, the extrapolation ghost and the 1σ spread (when the predictor gives it) on
// the plan; path, target, laser and sonar as overlays of the 3D view; a timeline of the packets
// that arrived and were lost. Frames come as MJPEG streams (stream.mjpeg); when a stream cannot
// be had (503 beyond --max-streams, ?stream=0) the view polls frame.jpg instead.
"use strict";
const $ = (id) => document.getElementById(id);
const api = "/api/v1";
const query = new URLSearchParams(window.location.search);

const view = {
  robots: [],             // /api/v1/robots entries
  states: new Map(),      // id -> newest PSS state (t, x, y, theta, since_sync, ...)
  selected: null,         // the state and extrapolation of the selected robot
  extrapolation: null,
  syncs: [],              // the selected robot's recent syncs, oldest first
  carry: [],              // [{t, d}]: metres the prediction moved from the newest sync
  plan: null,             // {image, bounds: [x0, y0, x1, y1]}
  cameras: [],
  robotRadius: 0.26,      // m: the B21's; markers are never drawn smaller than a few pixels
  streams: query.get("stream") !== "0",
  frameSize: [640, 480],
  planAspect: 4 / 3,      // width / height of the plan: the world's
};

async function getJson(url) {
  const r = await fetch(url, { cache: "no-store" });
  if (!r.ok) {
    let message = url + ": " + r.status;
    try { message += " " + (await r.json()).error; } catch (e) { /* no JSON body */ }
    throw new Error(message);
  }
  return r.json();
}

// colour by time since the last sync
function ageClass(since) {
  return since < 5 ? 0 : since < 15 ? 1 : since < 60 ? 2 : 3;
}
function ageColor(since) {
  return getComputedStyle(document.documentElement).getPropertyValue("--age" + ageClass(since)).trim();
}

function fillSelect(select, values, labels) {
  const same = select.options.length === values.length &&
    values.every((v, i) => select.options[i].value === v);
  if (same) return;
  const old = select.value;
  select.innerHTML = "";
  values.forEach((v, i) => {
    const o = document.createElement("option");
    o.value = v; o.textContent = labels ? labels[i] : v;
    select.appendChild(o);
  });
  if (values.includes(old)) select.value = old;
}

function robotId() { return $("robot").value; }

// ---- the fleet: list, selection, plan markers ----

async function refreshRobots() {
  try {
    const reply = await getJson(api + "/robots");
    view.robots = reply.robots;
    const ids = view.robots.map((r) => r.id);
    const had = robotId();
    fillSelect($("robot"), ids);
    if (!had && ids.length) {
      const wanted = query.get("robot");
      $("robot").value = wanted && ids.includes(wanted) ? wanted : ids[0];
      selectionChanged();
    }
    renderFleet();
    if (!ids.length) $("status").textContent = "waiting for robots… (POST " + api + "/robots/ID/sync)";
  } catch (e) { $("status").textContent = String(e.message || e); }
}

function renderFleet() {
  const list = $("fleet");
  const selected = robotId();
  const items = view.robots.map((r) => {
    const li = document.createElement("li");
    li.dataset.robot = r.id;
    li.textContent = r.id + " · " + r.since_sync.toFixed(0) + " s";
    li.style.setProperty("--c", ageColor(r.since_sync));
    if (r.id === selected) li.className = "selected";
    return li;
  });
  list.replaceChildren(...items);
}

function select(id) {
  if (!id || id === robotId()) return;
  $("robot").value = id;
  selectionChanged();
}

function selectionChanged() {
  view.selected = null;
  view.extrapolation = null;
  view.syncs = [];
  view.carry = [];
  renderFleet();
  updateFrames();
  refreshSyncs();
  pollSelected();
}

// the newest PSS state of every robot for the plan (the first 16; the others at their syncs)
async function refreshFleetStates() {
  const ids = view.robots.map((r) => r.id).filter((id) => id !== robotId()).slice(0, 16);
  await Promise.all(ids.map(async (id) => {
    try { view.states.set(id, await getJson(api + "/robots/" + encodeURIComponent(id) + "/state?predictor=pss")); }
    catch (e) { view.states.delete(id); }
  }));
}

// ---- the selected robot: states for the captions, the plan and the timeline ----

function describe(s) {
  return s.predictor + ": x " + s.x.toFixed(2) + " m, y " + s.y.toFixed(2) + " m, θ " +
    s.theta.toFixed(2) + " rad, v " + s.v.toFixed(2) + " m/s" +
    (typeof s.spread === "number" ? ", ±" + s.spread.toFixed(2) + " m" : "");
}

async function pollSelected() {
  const id = robotId();
  if (!id) return;
  const base = api + "/robots/" + encodeURIComponent(id) + "/state?predictor=";
  try {
    const [s, e] = await Promise.all([getJson(base + "pss&spread=1"), getJson(base + "extrapolation")]);
    if (id !== robotId()) return;
    view.selected = s;
    view.extrapolation = e;
    view.states.set(id, s);
    const primary = $("predictor").value === "extrapolation" && !$("side").checked ? e : s;
    $("left-caption").textContent = describe(primary);
    $("right-caption").textContent = describe(e);
    $("status").textContent = id + ": " + s.since_sync.toFixed(1) + " s since the last sync" +
      (s.clamped ? " (silent for over an hour: shown as predicted one hour after it)" : "") +
      (view.streams ? "" : " · frames polled");
    // how far the prediction has carried the robot from its newest sync
    const sync = view.robots.find((r) => r.id === id);
    if (sync && sync.sync.stamp === s.stamp) {
      const d = Math.hypot(s.x - sync.sync.pose.x, s.y - sync.sync.pose.y);
      view.carry.push({ t: s.t, d });
      while (view.carry.length && view.carry[0].t < s.t - 70) view.carry.shift();
    }
    if (view.syncs.length && s.stamp > view.syncs[view.syncs.length - 1].stamp) refreshSyncs();
  } catch (e) {
    $("status").textContent = String(e.message || e);
  }
}

async function refreshSyncs() {
  const id = robotId();
  if (!id) return;
  const from = (view.selected ? view.selected.t : Date.now() / 1000) - 65;
  try {
    const r = await fetch(api + "/robots/" + encodeURIComponent(id) + "/syncs?from=" + from, { cache: "no-store" });
    if (!r.ok || id !== robotId()) return;
    view.syncs = (await r.text()).split("\n").filter((l) => l).map((l) => JSON.parse(l));
  } catch (e) { /* the next poll tries again */ }
}

// ---- the plan ----

// the plan at the world's aspect; a long building gets the timeline under the plan, beside the
// 3D view (viewer.css: wide-world)
async function loadPlan() {
  try {
    const health = await getJson("/healthz");
    const [x0, y0, x1, y1] = health.area;
    view.planAspect = Math.min(6, Math.max(0.75, (x1 - x0) / Math.max(1e-6, y1 - y0)));
    $("main").classList.toggle("wide-world", view.planAspect >= 1.8);
    const r = await fetch(api + "/plan.png?width=1200&height=" + Math.round(1200 / view.planAspect));
    if (!r.ok) throw new Error("plan.png: " + r.status);
    const bounds = r.headers.get("X-PSS-Bounds").split(",").map(Number);
    const image = new Image();
    image.src = URL.createObjectURL(await r.blob());
    await image.decode();
    view.plan = { image, bounds };
  } catch (e) { $("status").textContent = String(e.message || e); }
}

// the colours of the plan's marks (its legend in index.html shows the same)
const GHOST = "#4d8dff", PLAN = "#c58cff";

// world (x, y) -> plan canvas pixels
function planPoint(canvas, x, y) {
  const [x0, y0, x1, y1] = view.plan.bounds;
  return [(x - x0) / (x1 - x0) * canvas.width, (y1 - y) / (y1 - y0) * canvas.height];
}
function planScale(canvas) {
  const [x0, , x1] = view.plan.bounds;
  return canvas.width / (x1 - x0);  // pixels per metre
}

function drawRobot(g, canvas, pose, fill, options = {}) {
  const [px, py] = planPoint(canvas, pose.x, pose.y);
  const r = Math.max(view.robotRadius * planScale(canvas), options.min || 7);
  g.save();
  g.translate(px, py);
  g.rotate(-pose.theta);
  g.beginPath();
  g.arc(0, 0, r, 0, 2 * Math.PI);
  if (options.dashed) g.setLineDash([4, 3]);
  g.lineWidth = options.width || 2;
  if (fill) { g.fillStyle = fill; g.fill(); }
  g.strokeStyle = options.stroke || "#111";
  g.stroke();
  g.beginPath();  // heading
  g.moveTo(0, 0);
  g.lineTo(r * 1.6, 0);
  g.strokeStyle = options.stroke || "#111";
  g.lineWidth = 2.5;
  g.stroke();
  g.setLineDash([]);
  g.restore();
  return [px, py, r];
}

function drawPlan() {
  const canvas = $("plan");
  // as wide as its panel, at most 70% of the window's height tall
  const room = canvas.parentElement.clientWidth - 16 || 640;
  const cssWidth = Math.min(room, 0.7 * window.innerHeight * view.planAspect);
  if (canvas.style.width !== cssWidth + "px") canvas.style.width = cssWidth + "px";
  const w = Math.round(cssWidth * (window.devicePixelRatio || 1));
  const h = Math.round(w / view.planAspect);
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const g = canvas.getContext("2d");
  g.fillStyle = "#000";
  g.fillRect(0, 0, w, h);
  if (!view.plan) return;
  g.drawImage(view.plan.image, 0, 0, w, h);
  const id = robotId();
  const font = Math.round(12 * (window.devicePixelRatio || 1));
  g.font = font + "px sans-serif";
  // every other robot: at its predicted pose, else its newest sync
  for (const r of view.robots) {
    if (r.id === id) continue;
    const s = view.states.get(r.id);
    const pose = s ? s : { x: r.sync.pose.x, y: r.sync.pose.y, theta: r.sync.pose.theta };
    const [px, py, rad] = drawRobot(g, canvas, pose, ageColor(r.since_sync), { min: 6 });
    g.fillStyle = "#fff";
    g.fillText(r.id, px + rad + 3, py - rad);
  }
  // the selected robot: its goal, the newest sync, the extrapolation ghost, the spread, PSS
  const r = view.robots.find((x) => x.id === id);
  if (!r) return;
  const s = view.selected || view.states.get(id);
  // the robot's own plan, when its syncs carry one
  if (Array.isArray(r.sync.path) && r.sync.path.length > 1) {
    g.strokeStyle = PLAN; g.lineWidth = 2;
    g.beginPath();
    r.sync.path.forEach((p, i) => {
      const [x, y] = planPoint(canvas, p.x, p.y);
      if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
    });
    g.stroke();
  }
  if (r.sync.goal) {
    const [gx, gy] = planPoint(canvas, r.sync.goal.x, r.sync.goal.y);
    g.strokeStyle = "#ff3b30";
    g.lineWidth = 3;
    g.beginPath();
    g.moveTo(gx - 7, gy - 7); g.lineTo(gx + 7, gy + 7);
    g.moveTo(gx + 7, gy - 7); g.lineTo(gx - 7, gy + 7);
    g.stroke();
  }
  const [sx, sy] = planPoint(canvas, r.sync.pose.x, r.sync.pose.y);
  g.fillStyle = "#bbb";
  g.beginPath(); g.arc(sx, sy, 3.5, 0, 2 * Math.PI); g.fill();
  if (!s) return;
  const [px, py] = planPoint(canvas, s.x, s.y);
  g.strokeStyle = "#ddd"; g.setLineDash([3, 3]); g.lineWidth = 1.5;
  g.beginPath(); g.moveTo(sx, sy); g.lineTo(px, py); g.stroke(); g.setLineDash([]);
  if ($("spread").checked && typeof s.spread === "number" && s.spread > 0) {
    g.beginPath();
    g.arc(px, py, s.spread * planScale(canvas), 0, 2 * Math.PI);
    g.fillStyle = "rgba(95, 168, 255, 0.18)";
    g.fill();
    g.strokeStyle = "rgba(95, 168, 255, 0.8)";
    g.lineWidth = 1.5;
    g.stroke();
  }
  const [, , rad] = drawRobot(g, canvas, s, ageColor(s.since_sync), { stroke: "#fff", width: 3, min: 9 });
  // the extrapolation ghost over it, an outline only: where the two coincide (a robot standing
  // still) the robot's disc shows through the ghost's dashes and neither looks broken
  if ($("ghost").checked && view.extrapolation) {
    drawRobot(g, canvas, view.extrapolation, null, { stroke: GHOST, dashed: true, width: 2.5, min: 9 });
  }
  g.fillStyle = "#fff";
  g.font = "bold " + font + "px sans-serif";
  g.fillText(id, px + rad + 4, py - rad);
}

function planClick(event) {
  if (!view.plan) return;
  const canvas = $("plan");
  const rect = canvas.getBoundingClientRect();
  const cx = (event.clientX - rect.left) * canvas.width / rect.width;
  const cy = (event.clientY - rect.top) * canvas.height / rect.height;
  let best = null, bestDistance = 25 * (window.devicePixelRatio || 1);
  for (const r of view.robots) {
    const s = view.states.get(r.id) || r.sync.pose;
    const [px, py] = planPoint(canvas, s.x, s.y);
    const d = Math.hypot(px - cx, py - cy);
    if (d < bestDistance) { best = r.id; bestDistance = d; }
  }
  select(best);
}

// ---- the timeline: packets, losses, time since the last one ----

function drawTimeline() {
  const canvas = $("timeline");
  const w = Math.round((canvas.clientWidth || 1200) * (window.devicePixelRatio || 1));
  const h = Math.round(90 * (window.devicePixelRatio || 1));
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const g = canvas.getContext("2d");
  const css = getComputedStyle(document.documentElement);
  g.fillStyle = "#16181a";
  g.fillRect(0, 0, w, h);
  const s = view.selected;
  if (!s) return;
  const span = 60, now = s.t, left = now - span;
  const x = (t) => (t - left) / span * (w - 8) + 4;
  const font = Math.round(11 * (window.devicePixelRatio || 1));
  g.font = font + "px sans-serif";
  // seconds grid
  g.fillStyle = "#666";
  for (let k = 0; k <= span; k += 10) {
    g.fillRect(x(now - k), h - 14 * (window.devicePixelRatio || 1), 1, 4);
    g.fillText("-" + k + " s", x(now - k) + 2, h - 3);
  }
  // the gap since the newest sync, coloured by its age
  const last = view.syncs.length ? view.syncs[view.syncs.length - 1].stamp : s.stamp;
  g.fillStyle = ageColor(s.since_sync) + "33";
  g.fillRect(x(Math.max(last, left)), 0, x(now) - x(Math.max(last, left)), h - 16);
  // metres the prediction carried the robot since the newest sync: a saw tooth over the gaps
  const maxD = Math.max(1, ...view.carry.map((c) => c.d));
  g.strokeStyle = css.getPropertyValue("--carry").trim();
  g.lineWidth = 2;
  g.beginPath();
  view.carry.forEach((c, i) => {
    const px = x(c.t), py = (h - 20) - c.d / maxD * (h - 36);
    if (i && c.d < view.carry[i - 1].d - 0.05) g.moveTo(px, h - 20); else if (!i) g.moveTo(px, py);
    g.lineTo(px, py);
  });
  g.stroke();
  // packets that arrived, and the ones lost between them (seq gaps)
  let previous = null;
  for (const m of view.syncs) {
    if (previous && typeof m.seq === "number" && typeof previous.seq === "number" && m.seq > previous.seq + 1) {
      const lost = m.seq - previous.seq - 1;
      g.fillStyle = css.getPropertyValue("--lost").trim();
      for (let k = 1; k <= lost; ++k) {
        const t = previous.stamp + (m.stamp - previous.stamp) * k / (lost + 1);
        if (t >= left) g.fillRect(x(t) - 1, 8, 2, h - 28);
      }
    }
    if (m.stamp >= left) {
      g.fillStyle = css.getPropertyValue("--age0").trim();
      g.fillRect(x(m.stamp) - 1, 0, 3, h - 16);
    }
    previous = m;
  }
  // now
  g.fillStyle = "#fff";
  g.fillRect(x(now) - 1, 0, 2, h - 16);
  const label = s.since_sync.toFixed(1) + " s since the last packet" +
    (typeof s.spread === "number" ? " · ±" + s.spread.toFixed(2) + " m" : "");
  const tw = g.measureText(label).width;
  g.fillText(label, Math.max(4, x(now) - tw - 6), font + 2);
}

// ---- frames: MJPEG streams, polling as the fallback ----

function overlays() {
  return ["goal", "path", "target", "laser", "sonar"].filter((o) => o === "goal" || $(o).checked).join(",");
}

function frameQuery(predictor) {
  const [w, h] = view.frameSize;
  return "camera=" + encodeURIComponent($("camera").value) + "&width=" + w + "&height=" + h +
    "&predictor=" + predictor + "&overlays=" + overlays();
}

// keeps `img` showing `predictor`'s frames of the selected robot
function showFrames(img, predictor) {
  const id = robotId();
  if (!id) return;
  const base = api + "/robots/" + encodeURIComponent(id);
  const q = frameQuery(predictor);
  const key = id + "?" + q;
  if (img.dataset.key === key) return;
  img.dataset.key = key;
  clearInterval(img._poll);
  const poll = () => {
    const next = new Image();
    next.onload = () => {
      if (img.dataset.key !== key) return;
      img.src = next.src;
      img.dataset.frames = String(Number(img.dataset.frames || 0) + 1);
    };
    next.src = base + "/frame.jpg?" + q + "&n=" + Date.now();
  };
  if (view.streams && img.dataset.mode !== "poll") {
    img.dataset.mode = "stream";
    img.onload = () => { img.dataset.frames = String(Number(img.dataset.frames || 0) + 1); };
    img.onerror = () => {
      // no stream (503 beyond --max-streams, or it broke): poll frame.jpg instead
      if (img.dataset.key !== key) return;
      img.dataset.mode = "poll";
      img.onerror = null;
      img._poll = setInterval(poll, 200);
    };
    img.src = base + "/stream.mjpeg?" + q + "&fps=10";
  } else {
    img.onload = null;
    img.onerror = null;
    img._poll = setInterval(poll, 200);
    poll();
  }
}

function updateFrames() {
  const side = $("side").checked;
  $("main").classList.toggle("side", side);
  $("view2-panel").hidden = !side;
  const mode = $("predictor").value;
  const left = side ? "pss" : mode === "pss" && $("ghost").checked ? "both" : mode;
  $("left-title").textContent = side ? "PSS" : mode === "pss" ? "PSS" + ($("ghost").checked ? " + extrapolation ghost" : "") : "extrapolation";
  showFrames($("frame"), left);
  if (side) showFrames($("frame2"), "extrapolation");
  else stopFrames($("frame2"));
}

function stopFrames(img) {
  clearInterval(img._poll);
  if (img.dataset.key) { img.removeAttribute("src"); delete img.dataset.key; }
}

// ---- keyboard ----

function cycle(select, step) {
  const n = select.options.length;
  if (!n) return;
  select.selectedIndex = (select.selectedIndex + step + n) % n;
  select.dispatchEvent(new Event("change"));
}

function toggle(id) {
  $(id).checked = !$(id).checked;
  $(id).dispatchEvent(new Event("change"));
}

function onKey(event) {
  if (event.ctrlKey || event.metaKey || event.altKey) return;
  if (event.target instanceof HTMLSelectElement && event.key.startsWith("Arrow")) return;
  const keys = {
    j: () => cycle($("robot"), 1), ArrowDown: () => cycle($("robot"), 1),
    k: () => cycle($("robot"), -1), ArrowUp: () => cycle($("robot"), -1),
    c: () => cycle($("camera"), 1), C: () => cycle($("camera"), -1),
    f: () => { $("camera").value = "follow"; $("camera").dispatchEvent(new Event("change")); },
    v: () => toggle("side"), e: () => cycle($("predictor"), 1),
    g: () => toggle("ghost"), u: () => toggle("spread"), h: () => toggle("path"),
    t: () => toggle("target"), l: () => toggle("laser"), o: () => toggle("sonar"),
    "?": () => { $("help").hidden = !$("help").hidden; },
    Escape: () => { $("help").hidden = true; },
  };
  const action = keys[event.key];
  if (action) { event.preventDefault(); action(); }
}

// ---- start ----

// `f` called again only once its last call has finished
function once(f) {
  let busy = false;
  return async () => {
    if (busy) return;
    busy = true;
    try { await f(); } finally { busy = false; }
  };
}

function applyQuery() {
  const mode = query.get("predictor");
  if (mode === "side") $("side").checked = true;
  else if (mode === "both") { $("predictor").value = "pss"; $("ghost").checked = true; }
  else if (mode === "pss" || mode === "extrapolation") $("predictor").value = mode;
  if (query.get("side") === "1") $("side").checked = true;
  for (const o of ["ghost", "spread", "path", "target", "laser", "sonar"])
    if (query.has(o)) $(o).checked = query.get(o) === "1";
  const cam = query.get("camera");
  if (cam && view.cameras.includes(cam)) $("camera").value = cam;
}

async function start() {
  try {
    const cams = await getJson(api + "/cameras");
    view.cameras = cams.cameras.map((c) => c.name);
    // the default view follows the robot; the world's named cameras are one key away
    const named = cams.cameras.filter((c) => !c.builtin).map((c) => c.name);
    const order = ["follow", "onboard", "top", ...named];
    fillSelect($("camera"), order, order.map((n) => named.includes(n) ? n + " (fixed)" : n));
    $("camera").value = "follow";
  } catch (e) { $("status").textContent = String(e.message || e); }
  applyQuery();
  for (const id of ["camera", "predictor", "side", "ghost", "path", "target", "laser", "sonar"])
    $(id).addEventListener("change", updateFrames);
  $("spread").addEventListener("change", drawPlan);
  $("robot").addEventListener("change", selectionChanged);
  $("fleet").addEventListener("click", (e) => { const li = e.target.closest("li"); if (li) select(li.dataset.robot); });
  $("plan").addEventListener("click", planClick);
  $("help-button").addEventListener("click", () => { $("help").hidden = !$("help").hidden; });
  document.addEventListener("keydown", onKey);
  await Promise.all([loadPlan(), refreshRobots()]);
  setInterval(refreshRobots, 2000);
  setInterval(once(refreshFleetStates), 1000);
  setInterval(once(pollSelected), 200);
  setInterval(refreshSyncs, 3000);
  setInterval(() => { drawPlan(); drawTimeline(); }, 100);
}

start();
