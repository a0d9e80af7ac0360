// Browser test of the real web build: serves dist/ from a sub-path on 127.0.0.1, drives
// Debian's chromium with playwright-core, and checks load, drag, export, errors and requests,
// and the teaching features: a drawn stroke, share links opened in another browser context,
// the gallery, figures (SVG parses, PNG decodes), the light theme.
//
//   node web/browser-test.mjs [--renderer=gl|auto] [--out=DIR] [--dist=DIR]
//
// Headless chromium without a GPU renders through WebGL2 (SwiftShader); WebGPU gets an adapter
// there but never presents, so the default here is ?renderer=gl. On a machine with a GPU,
// --renderer=auto checks that the app picked WebGPU.
import { chromium } from "playwright-core";
import http from "node:http";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, "..");
const args = Object.fromEntries(
  process.argv.slice(2).map((a) => a.replace(/^--/, "").split("=")),
);
// --dist=DIR checks a published copy of the site (scripts/publish.sh DIR) instead of dist/.
const dist = path.resolve(args.dist ?? path.join(root, "dist"));
const rendererMode = args.renderer ?? "gl";
const outDir = path.resolve(args.out ?? path.join(here, "test-results"));
fs.mkdirSync(outDir, { recursive: true });
const SUB = "/some/sub/path/";

const types = {
  ".html": "text/html; charset=utf-8",
  ".js": "text/javascript; charset=utf-8",
  ".wasm": "application/wasm",
  ".json": "application/json",
  ".csv": "text/csv",
  ".png": "image/png",
  ".svg": "image/svg+xml",
};

function serve() {
  return new Promise((resolve) => {
    const server = http.createServer((req, res) => {
      const url = new URL(req.url, "http://127.0.0.1");
      if (!url.pathname.startsWith(SUB)) {
        res.writeHead(404).end("outside the sub-path");
        return;
      }
      let rel = decodeURIComponent(url.pathname.slice(SUB.length)) || "index.html";
      const file = path.join(dist, rel);
      if (!file.startsWith(dist) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
        res.writeHead(404).end("not found");
        return;
      }
      res.writeHead(200, { "content-type": types[path.extname(file)] ?? "application/octet-stream" });
      fs.createReadStream(file).pipe(res);
    });
    server.listen(0, "127.0.0.1", () => resolve(server));
  });
}

const failures = [];
function check(ok, what) {
  if (ok) {
    console.log(`ok   ${what}`);
  } else {
    console.log(`FAIL ${what}`);
    failures.push(what);
  }
}

const server = await serve();
const origin = `http://127.0.0.1:${server.address().port}`;
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: [
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
    "--no-sandbox",
    "--enable-unsafe-webgpu",
  ],
});
const report = { renderer: rendererMode };
try {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  const page = await context.newPage();
  const consoleErrors = [];
  const foreign = [];
  page.on("console", (m) => {
    if (m.type() === "error") consoleErrors.push(m.text());
  });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  page.on("request", (r) => {
    if (!r.url().startsWith(origin) && !r.url().startsWith("data:") && !r.url().startsWith("blob:")) {
      foreign.push(r.url());
    }
  });

  const query = rendererMode === "gl" ? "?renderer=gl" : "?renderer=webgpu";
  const t0 = Date.now();
  await page.goto(`${origin}${SUB}index.html${query}`);
  await page.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
  report.first_frame_ms = Date.now() - t0;
  console.log(`first frame after ${report.first_frame_ms} ms`);
  const backend = await page.evaluate(() => window.vapStudio.backend());
  report.backend = backend;
  console.log(`wgpu backend: ${backend}`);
  if (rendererMode === "gl") check(backend === "Gl", "?renderer=gl renders through WebGL2");
  else check(backend === "BrowserWebGpu", "the app renders through WebGPU");
  await page.waitForTimeout(300);
  await page.screenshot({ path: path.join(outDir, "01-start.png") });

  // The bundled example is loaded on start.
  let doc = await page.evaluate(() => window.vapStudio.document());
  check(doc.name.includes("sharp-turn"), `bundled example loaded (${doc.name})`);
  // Export trajectory (CSV): a header of positions, velocities and accelerations, one row per sample.
  {
    const csv = (await page.evaluate(() => window.vapStudio.exportTrajectoryCsv())).trim().split("\n");
    const samples = await page.evaluate(() => window.vapStudio.demoLength());
    check(
      csv[0] === "t,x,y,x_vel,y_vel,x_acc,y_acc" && csv.length === samples + 1 &&
        csv.slice(1).every((row) => row.split(",").length === 7 && row.split(",").every((v) => Number.isFinite(Number(v)))),
      `the trajectory CSV has t, x, y, their velocities and accelerations for each of ${samples} samples (${csv[0]}, ${csv.length - 1} rows)`,
    );
  }

  // Open… through the browser's own file chooser: the file loads in one step, with no second
  // confirmation box and without moving the mouse.
  {
    // The "Open…" button: third in the toolbar, after "VAP Studio" and "Controls" (Chromium
    // keeps Ctrl+O for itself).
    let chooser = null;
    // Listening first: Playwright starts intercepting choosers only once a listener is there.
    const chooserEvent = page.waitForEvent("filechooser", { timeout: 15_000 });
    await page.mouse.move(200, 14);
    await page.waitForTimeout(300);
    try {
      await page.mouse.click(200, 14);
      chooser = await chooserEvent;
    } catch (e) {
      await page.screenshot({ path: path.join(outDir, "open-button.png") });
      check(false, `the Open… button opens the browser's file chooser (${e.message.split("\n")[0]})`);
    }
    if (chooser) {
      await chooser.setFiles(path.join(root, "assets/examples/reach.csv"));
      await page.mouse.move(700, 400);
      const opened = await page
        .waitForFunction(() => window.vapStudio.document().name.includes("reach"), null, { timeout: 15_000 })
        .then(() => true, () => false);
      check(opened, "a file chosen in the browser's file chooser opens at once, with no second box");
    }
  }

  // Load another demo through the API, and a broken one.
  const csv = fs.readFileSync(path.join(root, "assets/examples/passage.csv"), "utf8");
  const err = await page.evaluate((t) => window.vapStudio.loadText("passage.csv", t), csv);
  check(err === null, `loadText of a valid CSV succeeds (${err})`);
  const bad = await page.evaluate(() => window.vapStudio.loadText("bad.csv", "t,x\n0,1\n1,oops\n"));
  check(typeof bad === "string" && bad.includes("bad.csv") && bad.includes("line 3"), `a bad file gives a clear error: ${bad}`);
  doc = await page.evaluate(() => window.vapStudio.document());
  check(doc.name.includes("passage"), "the bad file left the document alone");
  // Arguments of the wrong type get a message, not a wasm fault; the document stays.
  {
    const wrong = await page.evaluate(() => {
      const s = window.vapStudio;
      return {
        text: s.loadText("a.csv", 12345),
        link: s.openLink(12345),
        order: s.setOrder(2 ** 32 + 5),
        half: s.setOrder(2.5),
        set: s.loadSet(["a.csv", "b.csv"], ["t,x\n0,1\n1,2\n"]),
        fit: s.setFit("tight"),
      };
    });
    check(/loadText: the text must be a string, got number/.test(wrong.text ?? ""), `loadText(name, 12345): ${wrong.text}`);
    check(/openLink: the link must be a string/.test(wrong.link ?? ""), `openLink(12345): ${wrong.link}`);
    check(/setOrder: the order must be a whole number/.test(wrong.order ?? "") && /2.5/.test(wrong.half ?? ""), `setOrder(2**32 + 5): ${wrong.order}; setOrder(2.5): ${wrong.half}`);
    check(/2 file names but 1 text;/.test(wrong.set ?? ""), `loadSet with fewer texts than names: ${wrong.set}`);
    check(/near.*free/.test(wrong.fit ?? ""), `setFit("tight"): ${wrong.fit}`);
    const still = await page.evaluate(() => window.vapStudio.document());
    check(still.name === doc.name && still.points.length === doc.points.length, "wrong arguments left the document alone");
  }
  check(await page.evaluate(() => window.vapStudio.setOrder(12)) === null, "setOrder(12)");
  check(await page.evaluate(() => window.vapStudio.setDelta(250)) === null, "setDelta(250)");
  await page.waitForTimeout(200);
  doc = await page.evaluate(() => window.vapStudio.document());
  check(doc.basis.order === 12 && doc.basis.delta === 250 && doc.points.length === 13, "order and δ applied");
  check(await page.evaluate(() => window.vapStudio.setDelta("auto")) === null, "setDelta('auto')");
  await page.waitForTimeout(200);
  doc = await page.evaluate(() => window.vapStudio.document());
  const before = doc.points;
  check(doc.basis.delta !== 250, `automatic δ found ${doc.basis.delta}`);

  // Drag VAP 6 with real mouse events.
  const handles = await page.evaluate(() => window.vapStudio.handles());
  check(handles.length === 13, `13 handles drawn (${handles.length})`);
  const h = handles.find((x) => x.index === 6);
  const dragStart = Date.now();
  await page.mouse.move(h.x, h.y);
  await page.mouse.down();
  for (let k = 1; k <= 20; k++) {
    await page.mouse.move(h.x + 2 * k, h.y - 1.5 * k);
  }
  await page.mouse.up();
  report.drag_ms = Date.now() - dragStart;
  await page.waitForTimeout(200);
  doc = await page.evaluate(() => window.vapStudio.document());
  const moved = doc.points.map((p, i) => p.some((v, c) => v !== before[i][c]));
  check(moved[6] && moved.filter(Boolean).length === 1, `only VAP 6 moved (${moved.map(Number).join("")})`);
  const timings = await page.evaluate(() => window.vapStudio.timings());
  const frames = timings.frames.slice(-20);
  report.decode_ms = frames.map((f) => f[0]);
  report.ui_frame_ms = frames.map((f) => f[1]);
  report.fit_ms = timings.fit_ms;
  console.log(`re-decode ms during drag: ${report.decode_ms.map((x) => x.toFixed(2)).join(" ")}`);
  console.log(`UI frame ms during drag: ${report.ui_frame_ms.map((x) => x.toFixed(1)).join(" ")}`);

  // The core's bench workload in this build (compare with `cargo bench -p vap-core --bench
  // encode`: the same m = 1000, n = 30, d = 2 encodings natively). A first, discarded round lets
  // the engine finish compiling the wasm's hot functions (its first tier is a quick baseline
  // compiler): measured cold, the fixed-δ figure was 0.88–0.98 ms, warm 0.51 ms.
  await page.evaluate(() => window.vapStudio.speedProbe(20));
  // 300 repetitions in 10 batches (the median batch is reported): 30 per batch keeps the
  // page clock's 0.1 ms steps below 2 % of a fixed-δ batch.
  report.speed_probe = await page.evaluate(() => window.vapStudio.speedProbe(300));
  check(
    Number.isFinite(report.speed_probe.fixed_delta_ms) && Number.isFinite(report.speed_probe.auto_delta_ms),
    `speed probe in the browser: encode m=1000 n=30 d=2 fixed δ ${report.speed_probe.fixed_delta_ms?.toFixed(3)} ms, auto δ ${report.speed_probe.auto_delta_ms?.toFixed(2)} ms`,
  );
  await page.screenshot({ path: path.join(outDir, "02-after-drag.png") });

  // Export with Ctrl+S (the Export button's shortcut) and check the downloaded file.
  await page.mouse.click(1270, 400);
  const [download] = await Promise.all([
    page.waitForEvent("download", { timeout: 15_000 }),
    page.keyboard.press("Control+s"),
  ]);
  const file = path.join(outDir, download.suggestedFilename());
  await download.saveAs(file);
  const exported = JSON.parse(fs.readFileSync(file, "utf8"));
  check(exported.format === "vap-document" && exported.version === 1, "export is a VAP document");
  check(JSON.stringify(exported.points) === JSON.stringify(doc.points), "exported points equal the edited points");

  // Autosave: a reload restores the edited document exactly.
  await page.reload();
  await page.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
  const restored = await page.evaluate(() => window.vapStudio.document());
  check(
    JSON.stringify(restored.points) === JSON.stringify(doc.points) && restored.name === doc.name,
    "after a reload the autosaved edit is back",
  );
  // … and so is the undo history: Undo takes back the VAP 6 drag, Redo puts it back.
  {
    await page.mouse.click(1270, 400);
    await page.keyboard.press("Control+z");
    await page.waitForTimeout(200);
    const undone = await page.evaluate(() => window.vapStudio.document());
    check(
      JSON.stringify(undone.points) === JSON.stringify(before),
      "after a reload, Undo takes back the last edit of the previous session",
    );
    await page.keyboard.press("Control+Shift+z");
    await page.waitForTimeout(200);
    const redone = await page.evaluate(() => window.vapStudio.document());
    check(JSON.stringify(redone.points) === JSON.stringify(doc.points), "and Redo puts it back");
  }

  // Autosave mid-drag: reload while the mouse button is still down on a VAP; every move made so
  // far is in the autosaved document (nothing the user made is lost).
  {
    const hs = await page.evaluate(() => window.vapStudio.handles());
    const h5 = hs.find((x) => x.index === 5);
    await page.mouse.move(h5.x, h5.y);
    await page.mouse.down();
    for (let k = 1; k <= 8; k++) {
      await page.mouse.move(h5.x - 2 * k, h5.y + 1.5 * k);
    }
    await page.waitForTimeout(300);
    const mid = await page.evaluate(() => window.vapStudio.document());
    const movedMid = mid.points.some((p, i) => p.some((v, c) => v !== restored.points[i][c]));
    await page.reload();
    await page.mouse.up();
    await page.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
    const after = await page.evaluate(() => window.vapStudio.document());
    check(
      movedMid && JSON.stringify(after.points) === JSON.stringify(mid.points),
      "a reload in the middle of a drag keeps the drag so far",
    );
  }

  // ----- a link to an edited example opens the same document in another browser -----
  await context.grantPermissions(["clipboard-read", "clipboard-write"], { origin });
  const beforeLink = await page.evaluate(() => window.vapStudio.document());
  const editedLink = await page.evaluate(() => window.vapStudio.copyLink());
  report.link_chars_edited_example = editedLink.length;
  console.log(`link to the edited example: ${editedLink.length} characters`);
  check(
    editedLink.startsWith(`${origin}${SUB}index.html${query}#v1.`),
    `the link is the page's own address plus #v1.… (${editedLink.slice(0, 80)}…)`,
  );
  await page.waitForTimeout(300);
  const clipboard = await page.evaluate(() => navigator.clipboard.readText());
  check(clipboard === editedLink, "Copy link put the link on the clipboard");
  // Another student's browser: a fresh context, nothing autosaved.
  const context2 = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page2 = await context2.newPage();
  page2.on("console", (m) => {
    if (m.type() === "error") consoleErrors.push(`page 2: ${m.text()}`);
  });
  page2.on("pageerror", (e) => consoleErrors.push(`page 2: ${e}`));
  page2.on("request", (r) => {
    if (!r.url().startsWith(origin) && !r.url().startsWith("data:") && !r.url().startsWith("blob:")) {
      foreign.push(r.url());
    }
  });
  await page2.goto(clipboard);
  await page2.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
  await page2.waitForTimeout(200);
  let doc2 = await page2.evaluate(() => window.vapStudio.document());
  check(JSON.stringify(doc2) === JSON.stringify(beforeLink), "the link opens the same document (edited example) in a new page");
  check((await page2.evaluate(() => window.location.hash)) === "", "the fragment is taken out of the address bar after opening");
  await page.evaluate(() => window.vapStudio.showWindow("link", false));

  // ----- draw a demonstration with real mouse moves -----
  await page.evaluate(() => window.vapStudio.setDrawMode(true));
  await page.waitForTimeout(150);
  const cr = await page.evaluate(() => window.vapStudio.canvasRect());
  const moves = 60;
  const at = (s) => ({
    x: cr.x + cr.width * (0.15 + 0.7 * s),
    y: cr.y + cr.height * (0.65 - 0.35 * Math.sin(Math.PI * s) + 0.1 * Math.sin(5 * s)),
  });
  const strokeStart = Date.now();
  await page.mouse.move(at(0).x, at(0).y);
  await page.mouse.down();
  for (let k = 1; k <= moves; k++) {
    const p = at(k / moves);
    await page.mouse.move(p.x, p.y);
    await page.waitForTimeout(30);
  }
  await page.mouse.up();
  const strokeSecs = (Date.now() - strokeStart) / 1000;
  await page.waitForTimeout(400);
  const drawn = await page.evaluate(() => window.vapStudio.document());
  const samples = await page.evaluate(() => window.vapStudio.demoLength());
  report.drawn_samples = samples;
  report.drawn_secs = strokeSecs;
  console.log(`drew ${moves} moves in ${strokeSecs.toFixed(2)} s: ${samples} samples`);
  check(drawn.name.startsWith("drawn stroke"), `the stroke became the demonstration (${drawn.name})`);
  // One sample per frame in which the pointer moved: the press and each move, fewer only where
  // the browser merged moves into one frame.
  check(samples >= moves * 0.5 && samples <= moves + 2, `a demonstration of about ${moves} samples (${samples})`);
  const ts = drawn.demonstration.t;
  check(ts.length === samples && ts.every((t, i) => i === 0 || t > ts[i - 1]), "sample times strictly increase");
  const tEnd = ts[ts.length - 1];
  check(tEnd > 0.6 * strokeSecs && tEnd <= strokeSecs + 0.1, `real timestamps: ${tEnd} s of a ${strokeSecs.toFixed(2)} s stroke`);
  const finite = (rows) => rows.every((p) => p.every(Number.isFinite));
  check(
    drawn.points.length === drawn.basis.order + 1 && finite(drawn.points) && finite(drawn.trajectory.positions),
    `encoded at once: ${drawn.points.length} points for n = ${drawn.basis.order}, finite curve`,
  );
  const drewStatus = await page.evaluate(() => window.vapStudio.status());
  check(/^Drew \d+ samples/.test(drewStatus ?? ""), `status: ${drewStatus}`);
  await page.screenshot({ path: path.join(outDir, "03-drawn.png") });

  // The same with a finger: touch events (through the DevTools protocol) on the canvas.
  const cdp = await context.newCDPSession(page);
  await cdp.send("Emulation.setTouchEmulationEnabled", { enabled: true, maxTouchPoints: 1 });
  const touchMoves = 15;
  const touchAt = (s) => ({
    x: cr.x + cr.width * (0.3 + 0.4 * s),
    y: cr.y + cr.height * (0.3 + 0.3 * s * s),
  });
  const touch = (type, p) =>
    cdp.send("Input.dispatchTouchEvent", { type, touchPoints: p ? [{ x: p.x, y: p.y }] : [] });
  await touch("touchStart", touchAt(0));
  for (let k = 1; k <= touchMoves; k++) {
    await touch("touchMove", touchAt(k / touchMoves));
    await page.waitForTimeout(30);
  }
  await touch("touchEnd", null);
  await page.waitForTimeout(400);
  const touched = await page.evaluate(() => window.vapStudio.document());
  const touchSamples = await page.evaluate(() => window.vapStudio.demoLength());
  check(
    touched.name.startsWith("drawn stroke") && touchSamples >= 10 && touchSamples <= touchMoves + 2 &&
      touched.points.length === touched.basis.order + 1,
    `a stroke drawn by touch becomes the demonstration (${touchSamples} samples for ${touchMoves} moves)`,
  );
  await cdp.send("Emulation.setTouchEmulationEnabled", { enabled: false });
  await cdp.detach();
  // Back to the mouse-drawn stroke (Ctrl+Z), still in draw mode.
  await page.keyboard.press("Control+z");
  await page.waitForTimeout(200);
  check(
    JSON.stringify(await page.evaluate(() => window.vapStudio.document())) === JSON.stringify(drawn),
    "Undo brings back the previous stroke",
  );
  await page.evaluate(() => window.vapStudio.setDrawMode(false));

  // ----- its link: short, and the same document in the other page (hash change, no reload) -----
  const drawnLink = await page.evaluate(() => window.vapStudio.copyLink());
  report.link_chars_drawn = drawnLink.length;
  console.log(`link to the drawn stroke (${samples} samples, ${tEnd} s): ${drawnLink.length} characters`);
  check(drawnLink.length < 2048, `the drawn stroke's link is under 2 KB (${drawnLink.length})`);
  await page.evaluate(() => window.vapStudio.showWindow("link", false));
  await page2.evaluate((l) => {
    window.location.href = l;
  }, drawnLink);
  await page2.waitForFunction(() => window.vapStudio.document().name.startsWith("drawn"), null, { timeout: 10_000 });
  await page2.waitForTimeout(200);
  doc2 = await page2.evaluate(() => window.vapStudio.document());
  check(JSON.stringify(doc2) === JSON.stringify(drawn), "the drawn stroke's link gives the same document, bit for bit");
  await page2.screenshot({ path: path.join(outDir, "04-link-opened.png") });
  // Undo (Ctrl+Z) goes back to what the page showed before the link.
  await page2.mouse.click(1270, 400);
  await page2.keyboard.press("Control+z");
  await page2.waitForTimeout(200);
  const undone = await page2.evaluate(() => window.vapStudio.document());
  check(JSON.stringify(undone) === JSON.stringify(beforeLink), `after the link, Undo brings back the previous document (${undone.name})`);
  await context2.close();

  // ----- the gallery -----
  const gallery = await page.evaluate(() => window.vapStudio.gallery());
  check(gallery.length === 6, `the gallery has 6 examples (${gallery.map((e) => e.name).join(", ")})`);
  for (const e of gallery) {
    const err = await page.evaluate((n) => window.vapStudio.openExample(n), e.name);
    const d = await page.evaluate(() => window.vapStudio.document());
    if (d.basis.kind === "periodic") {
      // A closed polygon: n points for order n, a cycle; its link (by name) reopens it with its
      // cycle, on the periodic basis.
      const link = await page.evaluate(() => window.vapStudio.shareLink());
      report[`link_chars_${e.name}`] = link.length;
      const opened = await page.evaluate((l) => window.vapStudio.openLink(l), link);
      const back = await page.evaluate(() => window.vapStudio.document());
      check(
        err === null && d.name === e.name && d.points.length === d.basis.order && d.periodic.period_secs > 0
          && finite(d.trajectory.positions) && opened == null && JSON.stringify(back) === JSON.stringify(d),
        `gallery: ${e.title} loads on the periodic basis (${d.points.length} points, period ${d.periodic.period_secs.toFixed(3)} s) and its link (${link.length} characters) reopens it exactly (${opened})`,
      );
      continue;
    }
    const link = await page.evaluate(() => window.vapStudio.shareLink());
    report[`link_chars_${e.name}`] = link.length;
    check(
      err === null && d.name === e.name && d.points.length === d.basis.order + 1 && finite(d.trajectory.positions),
      `gallery: ${e.title} loads and encodes (link ${link.length} characters)`,
    );
  }
  await page.evaluate(() => window.vapStudio.showWindow("gallery", true));
  await page.waitForTimeout(300);
  await page.screenshot({ path: path.join(outDir, "05-gallery.png") });
  await page.evaluate(() => window.vapStudio.showWindow("gallery", false));

  // ----- the passage example's sink, dragged 5 units with the mouse: the shape is kept -----
  {
    check(await page.evaluate(() => window.vapStudio.openExample("passage")) === null, "the passage example opens");
    await page.waitForTimeout(300);
    const before = await page.evaluate(() => window.vapStudio.document());
    check(before.fit?.kind === "near" && before.fit.reach <= 0.1, `the editor's default is the near fit (${JSON.stringify(before.fit)})`);
    const hs = await page.evaluate(() => window.vapStudio.handles());
    const n = before.points.length - 1;
    check(hs.every((h) => h.visible), `every handle of the passage example is in view (${hs.filter((h) => !h.visible).map((h) => h.index)})`);
    const src = hs.find((h) => h.index === 0);
    const sink = hs.find((h) => h.index === n);
    // Screen points per unit, from the source and sink (the view keeps an equal aspect ratio).
    const dw = Math.hypot(before.points[n][0] - before.points[0][0], before.points[n][1] - before.points[0][1]);
    const scale = Math.hypot(sink.x - src.x, sink.y - src.y) / dw;
    const dx = 5 * scale;
    await page.mouse.move(sink.x, sink.y);
    await page.mouse.down();
    for (let k = 1; k <= 10; k++) await page.mouse.move(sink.x + (dx * k) / 10, sink.y);
    await page.mouse.up();
    await page.waitForTimeout(200);
    const after = await page.evaluate(() => window.vapStudio.document());
    const moveX = after.points[n][0] - before.points[n][0];
    check(after.clone?.method === "shape" && Math.abs(moveX - 5) < 0.5, `the sink drag cloned with the shape method, the sink moved ${moveX.toFixed(3)} units`);
    const box = (pts) => [0, 1].map((c) => [Math.min(...pts.map((p) => p[c])), Math.max(...pts.map((p) => p[c]))]);
    const [bx, by] = box(before.trajectory.positions);
    const [ax, ay] = box(after.trajectory.positions);
    // The similarity scales the shape about the source by |ζ̄ − σ| / |ζ − σ|, so a point beyond
    // the sink (seen from the source) moves a little more than the sink: 10 % slack on the move.
    // (The per-axis cosine clone takes this curve to |y| ≈ 2400.)
    const m = 1.1 * Math.abs(moveX);
    check(
      ax[0] >= bx[0] - m && ax[1] <= bx[1] + m && ay[0] >= by[0] - m && ay[1] <= by[1] + m,
      `the cloned curve stays within the original's bounds plus the move: x ${ax.map((v) => v.toFixed(2))} in ${bx.map((v) => v.toFixed(2))} ± ${m.toFixed(2)}, y ${ay.map((v) => v.toFixed(2))} in ${by.map((v) => v.toFixed(2))} ± ${m.toFixed(2)}`,
    );
  }

  // ----- figures: SVG parses, PNG decodes at the canvas's size -----
  await page.evaluate(() => window.vapStudio.openExample("passage"));
  await page.evaluate(() => window.vapStudio.setLabels(true));
  await page.waitForTimeout(300);
  for (const fig of ["canvas", "basis", "error"]) {
    const svg = await page.evaluate((f) => window.vapStudio.exportSvg(f), fig);
    fs.writeFileSync(path.join(outDir, `figure-${fig}.svg`), svg);
    const parsed = await page.evaluate((text) => {
      const d = new DOMParser().parseFromString(text, "image/svg+xml");
      return {
        errors: d.getElementsByTagName("parsererror").length,
        root: d.documentElement.nodeName,
        polylines: d.getElementsByTagName("polyline").length,
        viewBox: d.documentElement.getAttribute("viewBox"),
      };
    }, svg);
    check(
      parsed.errors === 0 && parsed.root === "svg" && parsed.polylines >= 3,
      `SVG of the ${fig} parses (${parsed.polylines} polylines, viewBox ${parsed.viewBox})`,
    );
    if (fig === "canvas") check(svg.includes(">source</text>") && svg.includes(">VAP 1</text>"), "the canvas SVG carries the labels");
  }
  for (const fig of ["canvas", "plots"]) {
    const png = await page.evaluate(async (f) => {
      const bytes = await window.vapStudio.exportPng(f);
      const bmp = await createImageBitmap(new Blob([bytes], { type: "image/png" }));
      return { bytes: Array.from(bytes), width: bmp.width, height: bmp.height, dpr: window.devicePixelRatio };
    }, fig);
    fs.writeFileSync(path.join(outDir, `figure-${fig}.png`), Buffer.from(png.bytes));
    const sig = png.bytes.slice(0, 8).join(",") === "137,80,78,71,13,10,26,10";
    let ok = sig && png.width > 100 && png.height > 50;
    if (fig === "canvas") {
      ok = ok && Math.abs(png.width - cr.width * png.dpr) <= 1 && Math.abs(png.height - cr.height * png.dpr) <= 1;
    }
    check(ok, `PNG of the ${fig}: signature ${sig}, decodes to ${png.width} × ${png.height}`);
  }
  const [pngDownload] = await Promise.all([
    page.waitForEvent("download", { timeout: 15_000 }),
    page.evaluate(() => window.vapStudio.exportPng("canvas", true)),
  ]);
  check(pngDownload.suggestedFilename().endsWith("-canvas.png"), `the PNG is offered as a download (${pngDownload.suggestedFilename()})`);
  await pngDownload.saveAs(path.join(outDir, pngDownload.suggestedFilename()));

  // ----- light theme, for printing -----
  check((await page.evaluate(() => window.vapStudio.setTheme("light"))) === null, "setTheme('light')");
  await page.waitForTimeout(300);
  await page.screenshot({ path: path.join(outDir, "06-light-labels.png") });
  const lightSvg = await page.evaluate(() => window.vapStudio.exportSvg("canvas"));
  fs.writeFileSync(path.join(outDir, "figure-canvas-light.svg"), lightSvg);
  check(lightSvg.includes('fill="#ffffff"'), "the light theme's canvas figure is on white");
  const lightPng = await page.evaluate(async () => Array.from(await window.vapStudio.exportPng("canvas")));
  fs.writeFileSync(path.join(outDir, "figure-canvas-light.png"), Buffer.from(lightPng));
  await page.evaluate(() => window.vapStudio.setTheme("dark"));
  await page.evaluate(() => window.vapStudio.setLabels(false));

  // ----- analysis (issue 6): the set optimisation runs without freezing the UI -----
  {
    // A LASA-like set generated here (no download): two kinds of noisy arcs, 400 samples each.
    const arc = (kind, k) => {
      const m = 400;
      let text = "t,x,y\n";
      for (let j = 0; j < m; j++) {
        const u = j / (m - 1);
        const a = (kind === "a" ? 1.6 : 2.4) * u;
        const r = 60 + 4 * k + 1.5 * Math.sin(9 * a + k);
        text += `${(u * 3).toFixed(5)},${(r * Math.cos(a)).toFixed(5)},${(r * Math.sin(a)).toFixed(5)}\n`;
      }
      return text;
    };
    const names = [];
    const texts = [];
    for (const kind of ["a", "b"]) {
      for (let k = 1; k <= 2; k++) {
        names.push(`arc-${kind}-${k}.csv`);
        texts.push(arc(kind, k));
      }
    }
    const setErr = await page.evaluate(([n, t]) => window.vapStudio.loadSet(n, t), [names, texts]);
    check(setErr === null, `loadSet of 4 generated demos (${setErr})`);
    await page.evaluate(() => window.vapStudio.showAnalysis("set"));
    const cmp = await page.evaluate(() => window.vapStudio.compare());
    check(
      ["nbernstein", "bernstein", "dmp"].every((k) => Number.isFinite(cmp[k]?.l2)),
      `compare gives three finite errors (${JSON.stringify(cmp)})`,
    );
    report.compare = cmp;
    // Enough iterations for several slices, so that the wall-to-compute ratio below measures
    // the slicing.
    const framesBefore = (await page.evaluate(() => window.vapStudio.optimizeStatus())).frames_drawn;
    const startErr = await page.evaluate(() => window.vapStudio.startOptimize(5000));
    check(startErr === null, `startOptimize(5000) (${startErr})`);
    const run = await page.evaluate(async () => {
      const t0 = performance.now();
      let frames = 0;
      let last = t0;
      let maxGap = 0;
      return await new Promise((resolve) => {
        const tick = (now) => {
          frames++;
          maxGap = Math.max(maxGap, now - last);
          last = now;
          const s = window.vapStudio.optimizeStatus();
          if (!s.running || now - t0 > 45_000) {
            resolve({ frames, ms: now - t0, maxGap, status: s });
          } else {
            requestAnimationFrame(tick);
          }
        };
        requestAnimationFrame(tick);
      });
    });
    const fps = (1000 * run.frames) / run.ms;
    run.ui_frame_ms = (await page.evaluate(() => window.vapStudio.timings())).frames.slice(-30).map((f) => f[1]);
    console.log(`UI frame ms while optimising (frame function, slice included): ${run.ui_frame_ms.map((x) => x.toFixed(1)).join(" ")}`);
    report.optimize = { ...run, fps };
    console.log(
      `optimisation: ${run.status.result?.iterations} iterations in ${run.status.result?.slices} slices, ` +
        `${run.ms.toFixed(0)} ms, ${run.frames} browser frames (${fps.toFixed(1)}/s), longest gap ${run.maxGap.toFixed(1)} ms, ` +
        `prepare ${run.status.prepare_ms?.toFixed(0)} ms, ${run.status.frames_drawn - framesBefore} frames drawn by the editor`,
    );
    const res = run.status.result;
    check(res !== null && !run.status.running, "the optimisation finished");
    check((res?.slices ?? 0) >= 3, `the optimisation ran over several frames (${res?.slices} slices, stop: ${res?.stop})`);
    // The run uses the time: its wall time is at most twice its compute (slices grow with the
    // frame's other work; the first runs at once), while the frame function, slice included,
    // never blocks the page for more than the longest slice (150 ms, half as much again to
    // finish a short rest) plus drawing (the first slice, up to 250 ms, runs on the call that
    // starts the run).
    check(
      res && res.wall_ms <= 2 * res.busy_ms + 20,
      `the optimisation's wall time is within 2× its compute (wall ${res?.wall_ms?.toFixed(0)} ms, compute ${res?.busy_ms?.toFixed(0)} ms, ${res?.slices} slices)`,
    );
    const longest = Math.max(...run.ui_frame_ms);
    check(longest <= 300, `the frame function stays within 300 ms while optimising (longest ${longest.toFixed(1)} ms)`);
    // The first slice runs on the call that started the run; each later one in a frame.
    if ((res?.slices ?? 0) > 2) {
      check(run.frames >= res.slices - 2, `frames kept coming while it ran (${run.frames} frames for ${res.slices} slices, ${fps.toFixed(1)} frames/s)`);
    }
    check(
      res && [...res.max_kappa, ...res.energy, ...res.recons].every(Number.isFinite),
      `finite max κ, energy and L_Recons (${JSON.stringify(res)})`,
    );
    await page.waitForTimeout(300);
    await page.screenshot({ path: path.join(outDir, "03-set-optimised.png") });
    await page.evaluate(() => {
      window.vapStudio.showAnalysis("set", false);
      window.vapStudio.showAnalysis("compare");
      window.vapStudio.showAnalysis("curvature");
    });
    await page.waitForTimeout(1500);
    await page.screenshot({ path: path.join(outDir, "04-compare-curvature.png") });
    await page.evaluate(() => {
      window.vapStudio.showAnalysis("compare", false);
      window.vapStudio.showAnalysis("curvature", false);
      window.vapStudio.showAnalysis("skills");
    });
    await page.waitForTimeout(2500);
    await page.screenshot({ path: path.join(outDir, "05-skills.png") });
    await page.evaluate(() => window.vapStudio.showAnalysis("skills", false));

    // The 3-D view of a 3-D demonstration: drag a VAP with the mouse; it follows the pointer
    // in the view plane and only it moves.
    check(await page.evaluate(() => window.vapStudio.openExample("loop-3d")) === null, "the 3-D example opens");
    await page.evaluate(() => window.vapStudio.showAnalysis("orbit"));
    await page.waitForTimeout(600);
    const orbit = await page.evaluate(() => window.vapStudio.orbitHandles());
    const before3d = (await page.evaluate(() => window.vapStudio.document())).points;
    const n3 = before3d.length - 1;
    const clear = (hd) => orbit.every((o) => o.index === hd.index || Math.hypot(o.x - hd.x, o.y - hd.y) > 20);
    const vap3 = orbit
      .filter((hd) => hd.visible && hd.index > 0 && hd.index < n3 && clear(hd))
      .sort((a, b) => Math.abs(a.index - n3 / 2) - Math.abs(b.index - n3 / 2))[0];
    check(orbit.length === n3 + 1 && vap3, `the 3-D view draws ${orbit.length} handles, VAP ${vap3?.index} clear of the others`);
    if (vap3) {
      await page.mouse.move(vap3.x, vap3.y);
      await page.mouse.down();
      for (let k = 1; k <= 15; k++) {
        await page.mouse.move(vap3.x + 2 * k, vap3.y - 1.5 * k);
      }
      await page.mouse.up();
      await page.waitForTimeout(200);
      const after3d = (await page.evaluate(() => window.vapStudio.document())).points;
      const moved3 = after3d.map((p, i) => p.some((v, c) => v !== before3d[i][c]));
      check(
        moved3[vap3.index] && moved3.filter(Boolean).length === 1,
        `in 3-D only VAP ${vap3.index} moved (${moved3.map(Number).join("")})`,
      );
      const now = (await page.evaluate(() => window.vapStudio.orbitHandles())).find((o) => o.index === vap3.index);
      const off = Math.hypot(now.x - (vap3.x + 30), now.y - (vap3.y - 22.5));
      check(off < 1.5, `the 3-D handle follows the pointer (${off.toFixed(2)} px off)`);
      await page.screenshot({ path: path.join(outDir, "06-orbit.png") });
    }
    await page.evaluate(() => {
      window.vapStudio.showAnalysis("orbit", false);
      window.vapStudio.showAnalysis("dims");
    });
    await page.waitForTimeout(600);
    await page.screenshot({ path: path.join(outDir, "07-dims.png") });
    await page.evaluate(() => window.vapStudio.showAnalysis("dims", false));

    // Input beyond the editor's bounds is refused from its size or its counts, at once, with
    // the page alive and the document as it was: a CSV of one 100 MB line and one of 1.6 million
    // rows (each refused before any row is parsed).
    {
      const nameBefore = (await page.evaluate(() => window.vapStudio.document())).name;
      for (const [label, kind] of [
        ["one 100 MB line", "line"],
        ["1.6 million rows", "rows"],
      ]) {
        const res = await page.evaluate((kind) => {
          let text;
          if (kind === "line") {
            text = "t,x\n0," + "1".repeat(100 * 1024 * 1024);
          } else {
            const rows = ["t,x"];
            for (let j = 0; j < 1600000; j++) rows.push(`${j},${j % 7}`);
            text = rows.join("\n");
          }
          const t0 = performance.now();
          const err = window.vapStudio.loadText("huge.csv", text);
          return { err, ms: performance.now() - t0, name: window.vapStudio.document().name };
        }, kind);
        check(
          typeof res.err === "string" && res.err.startsWith("huge.csv: ") && res.name === nameBefore && res.ms < 2000,
          `a CSV of ${label} is refused in ${res.ms.toFixed(0)} ms, the document unchanged (${res.err})`,
        );
      }
    }

    // A large table dropped on the canvas is parsed between frames: the status bar says how much
    // is read while frames go on, Cancel leaves the document as it was, and a second drop opens
    // it (the read ends without any input event: nothing moves the mouse here).
    {
      await page.evaluate(() => {
        const lines = ["t,x,y"];
        const rows = 150000;
        for (let j = 0; j < rows; j++) {
          const s = j / rows;
          lines.push(`${j / 1000},${40 * s + 3 * Math.sin(25 * s)},${10 * Math.sin(6 * s)}`);
        }
        window.__dropped = new File([lines.join("\n")], "dropped.csv", { type: "text/csv" });
      });
      // Drops the file, then samples what the status bar says at every animation frame until
      // the opening is over (or `cancelAt` of it is read: then presses Cancel).
      const dropAndWatch = (cancelAt) =>
        page.evaluate(
          (cancelAt) =>
            new Promise((resolve) => {
              const dt = new DataTransfer();
              dt.items.add(window.__dropped);
              const target = document.getElementById("vap_canvas");
              for (const type of ["dragenter", "dragover", "drop"]) {
                target.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
              }
              const seen = [];
              const t0 = performance.now();
              let cancelled = false;
              const tick = () => {
                const now = performance.now() - t0;
                const opening = window.vapStudio.opening();
                const text = opening?.status ?? null;
                seen.push([now, text, opening]);
                const read = /(\d+)% read/.exec(text ?? "");
                if (cancelAt !== null && !cancelled && read && Number(read[1]) >= cancelAt) {
                  window.vapStudio.cancelOpening();
                  cancelled = true;
                }
                const started = seen.some(([, t]) => t !== null);
                if ((started && text === null) || now > 30000) {
                  resolve({ seen, status: window.vapStudio.status(), samples: window.vapStudio.demoLength() });
                } else {
                  requestAnimationFrame(tick);
                }
              };
              requestAnimationFrame(tick);
            }),
          cancelAt,
        );
      const before = await page.evaluate(() => ({
        samples: window.vapStudio.demoLength(),
        name: window.vapStudio.document().name,
      }));
      const cancelled = await dropAndWatch(20);
      const afterCancel = await page.evaluate(() => window.vapStudio.document().name);
      check(
        cancelled.samples === before.samples && afterCancel === before.name && cancelled.status === "Did not open dropped.csv.",
        `Cancel while a dropped table is read leaves the document as it was (${cancelled.status})`,
      );
      const opened = await dropAndWatch(null);
      const reading = opened.seen.filter(([, t]) => /% read/.test(t ?? ""));
      const percents = reading.map(([, t]) => Number(/(\d+)% read/.exec(t)[1]));
      let gap = 0;
      for (let k = 1; k < reading.length; k++) gap = Math.max(gap, reading[k][0] - reading[k - 1][0]);
      const fitting = opened.seen.some(([, t]) => /fitting/.test(t ?? ""));
      const last = opened.seen.filter(([, , o]) => o !== null).pop()[2];
      const total = opened.seen[opened.seen.length - 1][0];
      // The fit itself is one frame's work, as every refit at this size is.
      const fitAt = opened.seen.findLastIndex(([, t]) => /fitting/.test(t ?? ""));
      const fitMs = fitAt >= 0 && fitAt + 1 < opened.seen.length ? opened.seen[fitAt + 1][0] - opened.seen[fitAt][0] : NaN;
      report.dropped_table = {
        slices: last.slices,
        longest_slice_ms: last.longest_slice_ms,
        frames_seen_reading: reading.length,
        longest_frame_gap_ms: gap,
        fit_frame_ms: fitMs,
        total_ms: total,
      };
      console.log(
        `dropped 150 000-row table: ${last.slices} slices (longest ${last.longest_slice_ms.toFixed(1)} ms), ` +
          `${reading.length} frames seen while reading (longest gap ${gap.toFixed(0)} ms), ` +
          `the fit's frame ${fitMs.toFixed(0)} ms, opened ${total.toFixed(0)} ms after the drop`,
      );
      check(
        opened.samples === 150000 && opened.status === "Opened dropped.csv." && fitting,
        `a dropped 150 000-row table opens, "fitting" shown before the fit (${opened.status}, ${opened.samples} samples)`,
      );
      // Each slice stops at 30 ms (one step of 2000 rows may overrun it); the frames between
      // them are SwiftShader's to draw, so their gaps are reported, not bounded.
      check(
        last.slices >= 3 && last.longest_slice_ms <= 60 && reading.length >= 3 &&
          percents.every((p, k) => k === 0 || p >= percents[k - 1]),
        `while it is read, frames go on with the progress (${last.slices} slices of at most ` +
          `${last.longest_slice_ms.toFixed(1)} ms, ${percents[0]}% to ${percents[percents.length - 1]}% seen)`,
      );
    }

    // A 100 000-sample demonstration stays interactive: drawn decimated, fitted on every sample.
    const big = await page.evaluate(() => {
      const rows = ["t,x,y"];
      for (let j = 0; j <= 100000; j++) {
        const s = j / 100000;
        rows.push(`${j / 1000},${40 * s + 3 * Math.sin(25 * s)},${10 * Math.sin(6 * s)}`);
      }
      const t0 = performance.now();
      const err = window.vapStudio.loadText("big.csv", rows.join("\n"));
      return { err, ms: performance.now() - t0, samples: window.vapStudio.demoLength() };
    });
    check(big.err === null && big.samples === 100001, `100 000 samples load in ${big.ms.toFixed(0)} ms (${big.err})`);
    await page.waitForTimeout(500);
    const bigBefore = (await page.evaluate(() => window.vapStudio.document())).points;
    const bh = (await page.evaluate(() => window.vapStudio.handles())).find((x) => x.index === 6);
    await page.mouse.move(bh.x, bh.y);
    await page.mouse.down();
    for (let k = 1; k <= 20; k++) {
      await page.mouse.move(bh.x + 2 * k, bh.y - 1.5 * k);
    }
    await page.mouse.up();
    await page.waitForTimeout(200);
    const bigAfter = (await page.evaluate(() => window.vapStudio.document())).points;
    check(bigAfter[6].some((v, c) => v !== bigBefore[6][c]), "on 100 000 samples the dragged VAP moved");
    const bigT = await page.evaluate(() => window.vapStudio.timings());
    const bigFrames = bigT.frames.slice(-20);
    const bigUi = bigFrames.map((f) => f[1]).sort((a, b) => a - b);
    const bigMedian = bigUi[Math.floor(bigUi.length / 2)] ?? Infinity;
    report.big_decode_ms = bigFrames.map((f) => f[0]);
    report.big_ui_frame_ms = bigFrames.map((f) => f[1]);
    console.log(`100 000 samples, re-decode ms during drag: ${report.big_decode_ms.map((x) => x.toFixed(1)).join(" ")}`);
    console.log(`100 000 samples, UI frame ms during drag: ${report.big_ui_frame_ms.map((x) => x.toFixed(1)).join(" ")}`);
    check(bigMedian <= 100, `editing 100 000 samples stays interactive (median frame ${bigMedian.toFixed(1)} ms)`);
    // Autosaved too (the samples packed, once): a reload brings the edit back.
    await page.reload();
    await page.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
    const bigRestored = await page.evaluate(() => ({
      samples: window.vapStudio.demoLength(),
      points: window.vapStudio.document().points,
    }));
    check(
      bigRestored.samples === 100001 && JSON.stringify(bigRestored.points) === JSON.stringify(bigAfter),
      `after a reload the 100 000-sample document and its edit are back (${bigRestored.samples} samples)`,
    );
  }
  // ----- end analysis -----

  check(consoleErrors.length === 0, `no console errors (${consoleErrors.join(" | ")})`);
  check(foreign.length === 0, `no request to another origin (${foreign.join(", ")})`);
  await context.close();

  // ----- a panic: the page says so in words, and the autosaved work survives the reload -----
  // (its own context, after the console check: the panic is logged as an error on purpose)
  {
    const context3 = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page3 = await context3.newPage();
    await page3.goto(`${origin}${SUB}index.html${query}`);
    await page3.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
    await page3.evaluate(() => window.vapStudio.setOrder(7));
    await page3.waitForTimeout(300);
    const saved = await page3.evaluate(() => window.vapStudio.document());
    await page3.evaluate(() => window.vapStudio.debugPanic());
    await page3.waitForFunction(() => getComputedStyle(document.getElementById("panic")).display !== "none", null, { timeout: 10_000 });
    const text = await page3.evaluate(() => document.getElementById("panic").textContent);
    check(
      text.includes("Your work was autosaved") && text.includes("debugPanic"),
      `a panic shows a readable message with its cause (${text.slice(0, 90).replace(/\n/g, " ")}…)`,
    );
    await page3.screenshot({ path: path.join(outDir, "06-panic.png") });
    await page3.reload();
    await page3.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
    const back = await page3.evaluate(() => window.vapStudio.document());
    check(
      back.basis.order === 7 && JSON.stringify(back.points) === JSON.stringify(saved.points),
      "after the panic, a reload brings the autosaved work back",
    );
    await context3.close();
  }

  // Renderer choice without ?renderer=gl: a browser without WebGPU, one whose adapter request
  // gives nothing, one with only a software adapter (this headless Chromium's own: its WebGPU
  // never presents a frame), and one where WebGPU fails to start after the page saw a hardware
  // adapter: all of them must end up drawing through WebGL2.
  const gpuCases = {
    "no navigator.gpu": () => {
      Object.defineProperty(Navigator.prototype, "gpu", { get: () => undefined, configurable: true });
    },
    "requestAdapter gives null": () => {
      if (navigator.gpu) navigator.gpu.requestAdapter = async () => null;
    },
    "a fallback (software) adapter, as headless Chromium has": () => {},
    "WebGPU fails after the adapter check": () => {
      if (!navigator.gpu) return;
      // The page's check sees a hardware adapter; wgpu's own request then gets none.
      let calls = 0;
      navigator.gpu.requestAdapter = async () => (calls++ === 0 ? { info: { isFallbackAdapter: false } } : null);
    },
  };
  for (const [what, init] of Object.entries(gpuCases)) {
    const ctx = await browser.newContext({ viewport: { width: 900, height: 600 } });
    const p = await ctx.newPage();
    const errors = [];
    const logs = [];
    p.on("pageerror", (e) => errors.push(String(e)));
    p.on("console", (m) => logs.push(m.text()));
    await p.addInitScript(init);
    await p.goto(`${origin}${SUB}index.html`);
    await p.waitForFunction(() => window.vapStudio && window.vapStudio.ready, null, { timeout: 90_000 });
    const b = await p.evaluate(() => window.vapStudio.backend());
    const doc = await p.evaluate(() => window.vapStudio.document());
    const canvases = await p.evaluate(() => document.querySelectorAll("canvas").length);
    const rect = await p.evaluate(() => window.vapStudio.canvasRect());
    check(
      b === "Gl" && doc.points.length > 2 && canvases === 1 && errors.length === 0 && rect.width > 100,
      `${what}: the editor draws through WebGL2 (backend ${b}, ${canvases} canvas, canvas area ${Math.round(rect.width)} px wide, ${errors.length} page errors)`,
    );
    if (what.startsWith("WebGPU fails")) {
      check(logs.some((l) => l.includes("WebGPU did not start")), "the failed WebGPU start was tried, reported and replaced");
      await p.screenshot({ path: path.join(outDir, "07-webgpu-fallback.png") });
    }
    await ctx.close();
  }
} catch (e) {
  failures.push(String(e));
  console.log(`FAIL ${e}`);
} finally {
  await browser.close();
  server.close();
}
fs.writeFileSync(path.join(outDir, "report.json"), JSON.stringify(report, null, 2));
if (failures.length) {
  console.log(`\n${failures.length} browser check(s) failed`);
  process.exit(1);
}
console.log("\nall browser checks passed");
