// The viewer's screenshots (docs/viewer/): node screenshots.mjs CHROMIUM PROFILE URL OUT_DIR
// [SECONDS]. Opens URL at 1280 x 800, waits SECONDS (default 20) for packets to pile up in the
// timeline, then writes OUT_DIR/viewer_default.png, presses v and writes
// OUT_DIR/viewer_side_by_side.png, and at a phone's width OUT_DIR/viewer_phone.png.
import { Page, sleep } from "./cdp.mjs";

const [chromium, profile, url, out, seconds = "20"] = process.argv.slice(2);
const page = await Page.open(chromium, profile, 1280, 800);
try {
  await page.navigate(url);
  await page.waitFor("a robot in the view", `(() => { const i = document.getElementById("frame");
    return i.naturalWidth > 0 && !!view.selected; })()`, (v) => v, 60);
  await sleep(Number(seconds) * 1000);
  await page.screenshot(out + "/viewer_default.png");
  await page.key("v");
  await sleep(3000);
  await page.screenshot(out + "/viewer_side_by_side.png");
  await page.key("v");
  await page.resize(390, 844);
  await sleep(3000);
  await page.screenshot(out + "/viewer_phone.png");
  console.log(JSON.stringify({ ok: page.errors.length === 0, errors: page.errors }));
} finally {
  page.close();
}
