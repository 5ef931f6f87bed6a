// The official Foxglove client (@foxglove/ws-protocol's FoxgloveClient over the `ws` package,
// installed by scripts/setup.sh into the build tree) against a PSS Foxglove server, driven by
// foxglove_client_test.cpp:
//   node client_test.mjs CLIENT_DIR WS_URL HTTP_BASE LAYOUT
// The server has the robot "demo" driving, a limit of 32 clients and a 1 s stall timeout. In
// order: the server's info and channels (each schema parsed); every channel subscribed and its
// messages decoded; poses checked against GET /state at their stamps; a client that stops
// reading is dropped (the server's /metrics says so) while this one keeps its rate; 32 clients
// connect and the 33rd is closed with its reason; a malformed frame closes that client only;
// the layout file names only topics (and a frame) the server advertises. Prints one JSON line.
import { readFileSync } from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";

const [clientDir, wsUrl, httpBase, layoutPath] = process.argv.slice(2);
const require = createRequire(path.join(clientDir, "package.json"));
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const result = { ok: false };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const decoder = new TextDecoder();

// a client with what it has seen: serverInfo, channels by topic, messages by topic, its close
function connect() {
  const ws = new WebSocket(wsUrl, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  const client = new FoxgloveClient({ ws });
  const state = { ws, client, info: null, channels: new Map(), byId: new Map(), subs: new Map(),
                  messages: new Map(), closed: null, errors: [], statuses: [] };
  client.on("serverInfo", (info) => { state.info = info; });
  client.on("advertise", (channels) => {
    for (const c of channels) { state.channels.set(c.topic, c); state.byId.set(c.id, c); }
  });
  client.on("unadvertise", (ids) => {
    for (const id of ids) { const c = state.byId.get(id); if (c) state.channels.delete(c.topic); }
  });
  client.on("status", (s) => state.statuses.push(s));
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const topic = state.subs.get(subscriptionId);
    if (!state.messages.has(topic)) state.messages.set(topic, []);
    state.messages.get(topic).push({ at: Date.now(), timestamp,
                                     json: JSON.parse(decoder.decode(data)) });
  });
  client.on("close", (e) => { state.closed = { code: e.code, reason: String(e.reason) }; });
  client.on("error", (e) => state.errors.push(String(e && e.message ? e.message : e)));
  state.subscribe = (topic) => {
    const c = state.channels.get(topic);
    if (!c) throw new Error("no channel " + topic);
    state.subs.set(client.subscribe(c.id), topic);
  };
  return state;
}

async function until(what, check, seconds) {
  const end = Date.now() + seconds * 1000;
  for (;;) {
    const v = check();
    if (v) return v;
    if (Date.now() > end) throw new Error("timed out waiting for " + what);
    await sleep(20);
  }
}

const count = (state, topic) => (state.messages.get(topic) || []).length;
const metric = async (name) => {
  const text = await (await fetch(httpBase + "/metrics")).text();
  const line = text.split("\n").find((l) => l.startsWith(name + " "));
  return line ? Number(line.split(" ")[1]) : null;
};
const topics = ["/map", "/tf", "/pss/demo/pose", "/pss/demo/scene", "/pss/demo/sync"];

try {
  // 1. the server and its channels
  const main = connect();
  await until("serverInfo", () => main.info, 10);
  await until("the demo robot's channels", () => main.channels.has("/pss/demo/sync"), 10);
  result.info = { name: main.info.name, capabilities: main.info.capabilities,
                  supportedEncodings: main.info.supportedEncodings };
  result.channels = [...main.channels.values()].map((c) => {
    const schema = JSON.parse(c.schema);
    return { topic: c.topic, schemaName: c.schemaName, encoding: c.encoding,
             schemaEncoding: c.schemaEncoding, title: schema.title };
  });

  // 2. every channel subscribed, its messages decoded, for 3 s
  for (const t of topics) main.subscribe(t);
  await sleep(3000);
  result.counts = Object.fromEntries(topics.map((t) => [t, count(main, t)]));
  const grid = main.messages.get("/map")[0].json;
  const cells = Buffer.from(grid.data, "base64");
  result.map = { columns: grid.column_count, rows: cells.length / grid.row_stride,
                 cell: grid.cell_size.x, occupied: cells.filter((c) => c === 100).length,
                 frame: grid.frame_id };
  const tf = main.messages.get("/tf").at(-1).json;
  result.frames = tf.transforms.map((x) => x.child_frame_id);
  const scene = main.messages.get("/pss/demo/scene").at(-1).json;
  result.entities = scene.entities.map((e) => e.id).sort();
  result.sync = main.messages.get("/pss/demo/sync").map((m) => m.json.stamp);

  // 3. poses against /state at their stamps: the stamp as the message's {sec, nsec} in decimal
  let worst = 0, checked = 0, headers = true;
  for (const m of main.messages.get("/pss/demo/pose").slice(-5)) {
    const { sec, nsec } = m.json.timestamp;
    headers &&= m.timestamp === BigInt(sec) * 1000000000n + BigInt(nsec);
    const t = `${sec}.${String(nsec).padStart(9, "0")}`;
    const state = await (await fetch(`${httpBase}/api/v1/robots/demo/state?t=${t}`)).json();
    const p = m.json.pose.position;
    worst = Math.max(worst, Math.hypot(p.x - state.x, p.y - state.y));
    ++checked;
  }
  result.pose = { checked, worst_m: worst, headers };

  // 4. a client that stops reading is dropped; this one keeps its rate meanwhile
  const slow = connect();
  await until("the slow client's channels", () => slow.channels.has("/pss/demo/pose"), 10);
  for (const t of topics) slow.subscribe(t);
  slow.ws._socket.pause();  // nothing read from here on: the map fills the buffers
  const before = count(main, "/pss/demo/pose"), t0 = Date.now();
  let dropped = null;
  const end = Date.now() + 20000;
  while (Date.now() < end) {
    const text = await (await fetch(httpBase + "/metrics")).text();
    if (text.includes('pss_foxglove_clients_dropped_total{reason="stalled"} 1')) {
      dropped = (Date.now() - t0) / 1000;
      break;
    }
    await sleep(100);
  }
  await sleep(1000);
  const window = (Date.now() - t0) / 1000;
  result.slow = { dropped_after_s: dropped, window_s: window,
                  fast_rate: (count(main, "/pss/demo/pose") - before) / window,
                  clients: await metric("pss_foxglove_clients") };
  slow.ws._socket.resume();
  slow.ws.terminate();

  // 5. 32 clients at once (this one and 31 more); the 33rd is closed with the reason
  const more = [];
  for (let i = 0; i < 31; ++i) more.push(connect());
  await until("31 more clients", () => more.every((c) => c.info), 20);
  const extra = connect();
  await until("the 33rd closed", () => extra.closed, 10);
  result.limit = { connected: await metric("pss_foxglove_clients"), code: extra.closed.code,
                   reason: extra.closed.reason, info: !!extra.info };
  for (const c of more) c.client.close();
  await sleep(500);

  // 6. a malformed frame closes that client only
  const bad = connect();
  await until("the bad client's info", () => bad.info, 10);
  bad.ws.send("this is not json{");
  await until("the bad client closed", () => bad.closed, 10);
  const beforeBad = count(main, "/pss/demo/pose");
  await sleep(1000);
  result.malformed = { code: bad.closed.code, reason: bad.closed.reason,
                       others_go_on: count(main, "/pss/demo/pose") - beforeBad };

  // 7. the layout: every topic it names is advertised, the frame it follows is on /tf
  const layout = JSON.parse(readFileSync(layoutPath, "utf8"));
  const named = new Set(), follows = [];
  for (const config of Object.values(layout.configById)) {
    for (const t of Object.keys(config.topics || {})) named.add(t);
    if (config.topicPath) named.add(config.topicPath.split(/[.{[]/)[0]);
    if (config.followTf) follows.push(config.followTf);
  }
  result.layout = { topics: [...named].sort(), follows,
                    unknown: [...named].filter((t) => !main.channels.has(t)),
                    unknown_frames: follows.filter((f) => !result.frames.includes(f)) };
  result.errors = main.errors;
  result.ok = true;
  main.client.close();
} catch (e) {
  result.failure = String(e && e.stack ? e.stack : e);
}
console.log(JSON.stringify(result));
process.exit(0);
