// A small client of the Chrome DevTools protocol over a pipe (--remote-debugging-pipe): starts
// Debian's headless chromium, opens one page and collects its console errors, uncaught
// exceptions and failed loads. Used by the browser test and the viewer's screenshots.
import { spawn } from "node:child_process";
import { writeFileSync } from "node:fs";

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export class Page {
  static async open(chromium, profile, width, height) {
    const proc = spawn(chromium, ["--headless=new", "--no-sandbox", "--disable-gpu",
      "--disable-dev-shm-usage", "--no-first-run", "--hide-scrollbars", "--remote-debugging-pipe",
      "--user-data-dir=" + profile, "about:blank"],
      { stdio: ["ignore", "ignore", "ignore", "pipe", "pipe"] });
    const page = new Page(proc);
    const { targetId } = await page.send("Target.createTarget", { url: "about:blank" });
    const { sessionId } = await page.send("Target.attachToTarget", { targetId, flatten: true });
    page.session = sessionId;
    for (const domain of ["Runtime", "Log", "Page"]) await page.call(domain + ".enable");
    await page.resize(width, height);
    return page;
  }

  constructor(proc) {
    this.proc = proc;
    this.toBrowser = proc.stdio[3];
    this.nextId = 0;
    this.pending = new Map();
    this.errors = [];
    let buffer = Buffer.alloc(0);
    proc.stdio[4].on("data", (chunk) => {
      buffer = Buffer.concat([buffer, chunk]);
      let end;
      while ((end = buffer.indexOf(0)) >= 0) {
        this.receive(JSON.parse(buffer.subarray(0, end).toString()));
        buffer = buffer.subarray(end + 1);
      }
    });
  }

  receive(msg) {
    if (msg.id !== undefined && this.pending.has(msg.id)) {
      const p = this.pending.get(msg.id);
      this.pending.delete(msg.id);
      if (msg.error) p.reject(new Error(JSON.stringify(msg.error))); else p.resolve(msg.result);
    } else if (msg.method === "Runtime.exceptionThrown") {
      this.errors.push("exception: " + JSON.stringify(msg.params.exceptionDetails).slice(0, 400));
    } else if (msg.method === "Runtime.consoleAPICalled" && msg.params.type === "error") {
      this.errors.push("console.error: " + JSON.stringify(msg.params.args).slice(0, 400));
    } else if (msg.method === "Log.entryAdded" && msg.params.entry.level === "error") {
      this.errors.push("log: " + msg.params.entry.text + " " + (msg.params.entry.url || ""));
    }
  }

  send(method, params = {}, sessionId = undefined) {
    const id = ++this.nextId;
    this.toBrowser.write(JSON.stringify({ id, method, params, sessionId }) + "\0");
    return new Promise((resolve, reject) => this.pending.set(id, { resolve, reject }));
  }
  call(method, params = {}) { return this.send(method, params, this.session); }

  async resize(width, height) {
    await this.call("Emulation.setDeviceMetricsOverride",
      { width, height, deviceScaleFactor: 1, mobile: width < 600 });
  }
  async navigate(url) { await this.call("Page.navigate", { url }); }
  async evaluate(expression) {
    const r = await this.call("Runtime.evaluate", { expression, returnByValue: true, awaitPromise: true });
    if (r.exceptionDetails) throw new Error("evaluate: " + JSON.stringify(r.exceptionDetails).slice(0, 400));
    return r.result.value;
  }
  // polls `expression` until `test` of its value holds; throws after `seconds`
  async waitFor(what, expression, test, seconds) {
    let last;
    for (const end = Date.now() + seconds * 1000; Date.now() < end; await sleep(200)) {
      try {
        last = await this.evaluate(expression);
      } catch (e) {
        last = String(e);  // the page is still loading
        continue;
      }
      if (test(last)) return last;
    }
    throw new Error("timed out waiting for " + what + " (last: " + JSON.stringify(last).slice(0, 300) + ")");
  }
  async key(key) {
    await this.call("Input.dispatchKeyEvent", { type: "keyDown", key, text: key });
    await this.call("Input.dispatchKeyEvent", { type: "keyUp", key });
  }
  async screenshot(path) {
    const { data } = await this.call("Page.captureScreenshot", { format: "png" });
    writeFileSync(path, Buffer.from(data, "base64"));
  }
  close() { this.proc.kill("SIGKILL"); }
}
