// The browser viewer in headless chromium, driven by the browser test (server_browser_test.cpp):
//   node viewer_test.mjs CHROMIUM PROFILE BASE_URL OUT_DIR MOVE_BODY NEW_ROBOT_BODY
// The server has one robot, "viewer", standing still. Checks, in order: the default view shows
// it (its marker on the plan differs from the plan without robots; the 3D frame is written to
// OUT_DIR/default_frame.png for the test to compare with renders with and without the robot),
// with the spread of its state reply in the caption and on the plan, and fits 1280 x 800;
// the frames come by the MJPEG stream and update after MOVE_BODY is posted; the fleet list
// follows a new robot (NEW_ROBOT_BODY, robot "newcomer"); v puts the two views side by side at
// 1280 wide; a phone's width scrolls only vertically; no console errors. Prints one JSON line.
import { writeFileSync } from "node:fs";
import { Page, sleep } from "./cdp.mjs";

const [chromium, profile, base, out, moveBody, newBody] = process.argv.slice(2);
const result = { ok: false };
const page = await Page.open(chromium, profile, 1280, 800);
const post = (robot, body) => fetch(base + "/api/v1/robots/" + robot + "/sync",
  { method: "POST", body, headers: { "Content-Type": "application/json" } }).then((r) => r.status);

// a hash of what an image element shows now (a stream's current frame included)
const imageHash = (id) => `(() => {
  const img = document.getElementById("${id}");
  if (!img || !img.naturalWidth) return null;
  const c = document.createElement("canvas");
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const g = c.getContext("2d");
  g.drawImage(img, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  let h = 0, lit = 0;
  for (let i = 0; i < d.length; i += 4) {
    h = (h * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) >>> 0;
    if (d[i] + d[i + 1] + d[i + 2] > 30) ++lit;
  }
  return { hash: h, lit, width: c.width, mode: img.dataset.mode || "", src: img.src,
           caption: document.getElementById("left-caption").textContent };
})()`;

try {
  await page.navigate(base + "/");
  result.title = await page.waitFor("the page", "document.title", (t) => t === "PSS viewer", 30);

  // 1. the default view: the robot selected, on the plan and in a 3D frame with content
  const first = await page.waitFor("a frame of the robot", imageHash("frame"),
    (v) => v && v.lit > 1000 && v.caption.includes("x 3.00"), 60);
  result.first = first;
  result.camera = await page.evaluate(`document.getElementById("camera").value`);
  await page.waitFor("the plan", "!!view.plan && !!view.selected", (v) => v, 30);
  result.plan = await page.evaluate(`(() => {
    const c = document.getElementById("plan"), g = c.getContext("2d");
    const [px, py] = planPoint(c, view.selected.x, view.selected.y);
    const o = document.createElement("canvas");
    o.width = c.width; o.height = c.height;
    const h = o.getContext("2d");
    h.drawImage(view.plan.image, 0, 0, c.width, c.height);
    let differ = 0, total = 0;
    for (let dy = -5; dy <= 5; ++dy) for (let dx = -5; dx <= 5; ++dx) {
      const a = g.getImageData(px + dx, py + dy, 1, 1).data, b = h.getImageData(px + dx, py + dy, 1, 1).data;
      ++total;
      if (Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) + Math.abs(a[2] - b[2]) > 60) ++differ;
    }
    return { differ, total, px, py, width: c.width, height: c.height };
  })()`);
  // the spread of the real state?spread=1 reply the page got: in the caption as "±S m", and on
  // the plan as a disc round the robot: 16 points 1 px inside its edge (between the heading line's
  // directions) change when it is drawn, 16 points 2 px outside it do not (a disc of that radius,
  // not a larger one). The disc's fill alone (0.18 of a light blue over the
  // plan's beige or white) changes a pixel by 30 or more in r + g + b, and nothing else differs
  // between the two draws: 20 tells the disc from no disc. The spread grows with the time since
  // the sync: waited for until the disc reaches 2 px beyond the robot's marker (drawn over it).
  result.reply_spread = await page.waitFor("a state reply with a spread", `(() => {
    const s = view.selected;
    if (!s || typeof s.spread !== "number") return null;
    const c = document.getElementById("plan"), g = c.getContext("2d");
    const radius = s.spread * planScale(c);
    const marker = Math.max(view.robotRadius * planScale(c), 9) + 1.5;  // drawRobot's, its stroke
    const [cx, cy] = planPoint(c, s.x, s.y);
    const ring = (r) => {
      const out = [];
      for (let k = 0; k < 16; ++k) {
        const a = s.theta + 2 * Math.PI * (k + 0.5) / 16;
        const px = cx + r * Math.cos(a), py = cy - r * Math.sin(a);
        out.push(Array.from(g.getImageData(Math.floor(px), Math.floor(py), 1, 1).data));
      }
      return out;
    };
    drawPlan();
    const shown = ring(radius - 1), shown_outside = ring(radius + 2);
    view.selected = Object.assign({}, s, { spread: undefined });
    drawPlan();
    const without = ring(radius - 1), without_outside = ring(radius + 2);
    view.selected = s;
    drawPlan();
    const changed = (xs, ys) => xs.filter((a, i) => {
      const b = ys[i];
      return Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) + Math.abs(a[2] - b[2]) > 20;
    }).length;
    const differ = changed(shown, without), differ_outside = changed(shown_outside, without_outside);
    return { spread: s.spread, text: "±" + s.spread.toFixed(2) + " m", radius_px: radius,
             marker_px: marker, differ, differ_outside, total: shown.length,
             caption: document.getElementById("left-caption").textContent };
  })()`, (v) => v && v.caption.includes(v.text) && v.radius_px >= v.marker_px + 2, 30);
  // and a larger spread than the reply's is drawn as a larger disc: pixels 1 m from the robot,
  // inside a 1.5 m spread, change; with no spread they do not
  result.spread = await page.evaluate(`(() => {
    const c = document.getElementById("plan"), g = c.getContext("2d");
    const ring = () => {
      const [px, py] = planPoint(c, view.selected.x, view.selected.y + 1.0);
      return Array.from(g.getImageData(px - 2, py - 2, 5, 5).data);
    };
    const saved = view.selected;
    view.selected = Object.assign({}, saved, { spread: undefined });
    drawPlan();
    const without = ring();
    view.selected = Object.assign({}, saved, { spread: 1.5 });
    drawPlan();
    const withSpread = ring();
    view.selected = saved;
    drawPlan();
    let differ = 0;
    for (let i = 0; i < without.length; i += 4)
      if (Math.abs(without[i] - withSpread[i]) + Math.abs(without[i + 2] - withSpread[i + 2]) > 20) ++differ;
    return { differ, total: without.length / 4 };
  })()`);
  // the ghost over the robot: the robot stands still, so the extrapolation is where PSS is. On
  // the marker's edge (48 points round it) the ghost's blue dashes and the robot's white stroke
  // both show; inside it (16 points halfway out, away from the heading lines that both draw
  // along theta) the robot's fill is as it is without the ghost (the ghost is an outline only). Blue: b above r by 60 or more
  // (the ghost's #4d8dff is 178 above; the plan's beige and white are below 30); white: each of
  // r, g, b 190 or more (the stroke is #fff; the edge pixels are blended with what is beside)
  result.ghost = await page.evaluate(`(() => {
    const c = document.getElementById("plan"), g = c.getContext("2d");
    const s = view.selected, e = view.extrapolation;
    const [cx, cy] = planPoint(c, s.x, s.y);
    const r = Math.max(view.robotRadius * planScale(c), 9);
    // n points at radius, from "from" to 2 pi - "from" off the heading
    const ring = (radius, n, from = 0) => {
      const out = [];
      for (let k = 0; k < n; ++k) {
        const a = s.theta + from + (2 * Math.PI - 2 * from) * (k + 0.5) / n;
        out.push(Array.from(g.getImageData(Math.floor(cx + radius * Math.cos(a)),
                                           Math.floor(cy - radius * Math.sin(a)), 1, 1).data));
      }
      return out;
    };
    const blue = (p) => p[2] - p[0] >= 60, white = (p) => p[0] >= 190 && p[1] >= 190 && p[2] >= 190;
    drawPlan();
    const edge = ring(r, 48), inside = ring(r / 2, 16, Math.PI / 6);
    document.getElementById("ghost").checked = false;
    drawPlan();
    const edgeOff = ring(r, 48), insideOff = ring(r / 2, 16, Math.PI / 6);
    document.getElementById("ghost").checked = true;
    drawPlan();
    const legend = document.getElementById("plan-legend");
    return { apart_m: Math.hypot(s.x - e.x, s.y - e.y),
             blue: edge.filter(blue).length, white: edge.filter(white).length,
             blue_off: edgeOff.filter(blue).length,
             inside_same: inside.filter((p, i) => p.every((v, j) => v === insideOff[i][j])).length,
             inside_total: inside.length,
             legend: legend.textContent.replace(/\\s+/g, " ").trim(),
             legend_shown: legend.offsetHeight > 0 };
  })()`);
  // where the default view's 3D frame, its caption and the plan are in the 1280 x 800 window
  result.fit = await page.evaluate(`(() => {
    const box = (id) => { const r = document.getElementById(id).getBoundingClientRect();
      return { left: r.left, top: r.top, right: r.right, bottom: r.bottom, width: r.width }; };
    return { frame: box("frame"), caption: box("left-caption"), plan: box("plan"),
             width: window.innerWidth, height: window.innerHeight, scroll_y: window.scrollY,
             wide_world: document.getElementById("main").classList.contains("wide-world") };
  })()`);
  const png = await page.evaluate(`(() => {
    const img = document.getElementById("frame");
    const c = document.createElement("canvas");
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    c.getContext("2d").drawImage(img, 0, 0);
    return c.toDataURL("image/png").split(",")[1];
  })()`);
  writeFileSync(out + "/default_frame.png", Buffer.from(png, "base64"));
  await page.screenshot(out + "/default_view.png");

  // 2. the stream updates: the robot moves to x = 9
  result.posted = await post("viewer", moveBody);
  result.second = await page.waitFor("the streamed frame to change", imageHash("frame"),
    (v) => v && v.hash !== first.hash && v.caption.includes("x 9.00"), 60);

  // 3. the fleet list follows a new robot
  result.posted_new = await post("newcomer", newBody);
  result.fleet = await page.waitFor("the new robot in the list",
    `[...document.querySelectorAll("#fleet li")].map((li) => li.dataset.robot)`,
    (ids) => ids.includes("newcomer"), 30);
  result.options = await page.evaluate(`[...document.getElementById("robot").options].map((o) => o.value)`);

  // 4. side by side at 1280 wide (the v key)
  await page.key("v");
  await page.waitFor("the second view", imageHash("frame2"), (v) => v && v.lit > 1000, 60);
  result.side = await page.evaluate(`(() => {
    const a = document.getElementById("frame").getBoundingClientRect();
    const b = document.getElementById("frame2").getBoundingClientRect();
    return { left: [a.left, a.top, a.width], right: [b.left, b.top, b.width],
             scroll_width: document.scrollingElement.scrollWidth };
  })()`);
  await page.screenshot(out + "/side_by_side.png");
  await page.key("v");

  // 5. a phone's width: one column, nothing wider than the screen
  await page.resize(390, 844);
  await sleep(1500);
  result.phone = await page.evaluate(`(() => ({
    scroll_width: document.scrollingElement.scrollWidth,
    frame_width: document.getElementById("frame").getBoundingClientRect().width,
    plan_width: document.getElementById("plan").getBoundingClientRect().width }))()`);
  await page.screenshot(out + "/phone.png");

  await sleep(1000);  // a few more polls, for late console errors
  result.errors = page.errors;
  result.ok = page.errors.length === 0;
} catch (e) {
  result.failure = String(e);
  result.errors = page.errors;
}
page.close();
console.log(JSON.stringify(result));
process.exit(result.ok ? 0 : 1);
