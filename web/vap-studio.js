// Starts the VAP Studio wasm app on #vap_canvas and exposes `window.vapStudio`,
// the page's handle on the editor (used by the browser tests and by teaching pages).
// Every path is relative, so the site works from any static host and any sub-path.
import init, { WebHandle } from "./pkg/vap_app.js";

// Looked up each time: should WebGPU fail to start, the app draws on a fresh canvas (same id)
// that replaces this one.
const canvas = () => document.getElementById("vap_canvas");
const loading = document.getElementById("loading");
const panicBox = document.getElementById("panic");

function showPanic(message) {
  panicBox.textContent =
    "VAP Studio stopped because of an internal error. Your work was autosaved: reload the page to continue.\n\n" +
    message;
  panicBox.style.display = "block";
  canvas().style.display = "none";
}

async function main() {
  const params = new URLSearchParams(window.location.search);
  // ?renderer=gl forces WebGL2, ?renderer=webgpu tries WebGPU on any adapter; otherwise the app
  // uses WebGPU where the browser has a hardware adapter, WebGL2 elsewhere.
  const renderer = params.get("renderer");
  await init({ module_or_path: new URL("./pkg/vap_app_bg.wasm", import.meta.url) });
  const handle = new WebHandle();
  await handle.start(canvas(), renderer);
  const offset = (h) => {
    const r = canvas().getBoundingClientRect();
    return { ...h, x: h.x + r.left, y: h.y + r.top };
  };
  // The wasm side takes strings, whole numbers and arrays of strings; anything else is refused
  // here with a message, before it reaches wasm-bindgen's conversions (a number where a string
  // belongs would be read as a pointer, and 2³² + 5 would arrive as 5).
  const kind = (v) => (v === null ? "null" : Array.isArray(v) ? "an array" : typeof v);
  const notString = (fn, what, v) =>
    typeof v === "string" ? null : `${fn}: ${what} must be a string, got ${kind(v)}`;
  const notWhole = (fn, what, v, lo, hi) =>
    Number.isInteger(v) && v >= lo && v <= hi
      ? null
      : `${fn}: ${what} must be a whole number from ${lo} to ${hi}, got ${typeof v === "number" ? v : kind(v)}`;
  const orThrow = (message) => {
    if (message) throw new TypeError(message);
  };
  const U32 = 2 ** 32 - 1;
  window.vapStudio = {
    get ready() {
      return handle.ready;
    },
    /** Loads a file's text; returns an error message or null. */
    loadText: (fileName, text) =>
      notString("loadText", "the file name", fileName) ??
      notString("loadText", "the text", text) ??
      handle.loadText(fileName, text) ??
      null,
    /** The current state as a VAP document (parsed JSON). */
    document: () => JSON.parse(handle.document()),
    /** Sets the order n; returns an error message or null. */
    setOrder: (n) => notWhole("setOrder", "the order", n, 1, U32) ?? handle.setOrder(n) ?? null,
    /** Sets δ to a number or "auto"; returns an error message or null. */
    setDelta: (x) =>
      (x === "auto" || typeof x === "number" ? null : `setDelta takes a number or "auto", got ${kind(x)}`) ??
      handle.setDelta(x) ??
      null,
    /** The fit, "near" or "free" (with a number, the near fit's reach limit too); an error message or null. */
    setFit: (name, reach) =>
      notString("setFit", "the fit", name) ??
      (reach === undefined || typeof reach === "number" ? null : `setFit: the reach must be a number, got ${kind(reach)}`) ??
      handle.setFit(name, reach) ??
      null,
    /** Handle centres in page CSS pixels: [{index, x, y, visible}], source and sink included. */
    handles: () => JSON.parse(handle.handles()).map(offset),
    /** The 3-D view's handles, the same way. */
    orbitHandles: () => JSON.parse(handle.orbitHandles()).map(offset),
    /** What Export saves (JSON text). */
    exportJson: () => handle.exportJson(),
    /** What Export trajectory (CSV) saves: t, each dim, <dim>_vel, <dim>_acc (CSV text). */
    exportTrajectoryCsv: () => handle.exportTrajectoryCsv(),
    /** The wgpu backend: "BrowserWebGpu" (WebGPU) or "Gl" (WebGL2). */
    backend: () => handle.backend() ?? null,
    /** vap-core's bench workload timed in this build: {fixed_delta_ms, auto_delta_ms, reps}. */
    speedProbe: (reps = 100) => {
      orThrow(notWhole("speedProbe", "reps", reps, 1, 100_000));
      return JSON.parse(handle.speedProbe(reps));
    },
    /** Recent re-decode and frame times (ms). */
    timings: () => JSON.parse(handle.timings()),

    // ----- teaching and sharing -----
    /** The share link of the current view (throws with the reason if there is none). */
    shareLink: () => handle.shareLink(),
    /** Presses "Copy link": copies the link to the clipboard and returns it. */
    copyLink: () => handle.copyLink(),
    /** Opens a share link (URL or "#v1.…"); returns an error message or null. */
    openLink: (link) => notString("openLink", "the link", link) ?? handle.openLink(link) ?? null,
    /** The bundled examples: [{name, title, text}]. */
    gallery: () => JSON.parse(handle.gallery()),
    /** Opens a bundled example by name; returns an error message or null. */
    openExample: (name) => notString("openExample", "the name", name) ?? handle.openExample(name) ?? null,
    /** The file being opened (picked or dropped), or null: {status, slices, longest_slice_ms}. */
    opening: () => {
      const o = handle.opening();
      return o ? JSON.parse(o) : null;
    },
    /** Presses the status bar's Cancel while a file is being opened. */
    cancelOpening: () => handle.cancelOpening(),
    /** Samples in the current demonstration. */
    demoLength: () => handle.demoLength(),
    /** Draw mode on or off (a stroke on the canvas becomes the demonstration). */
    setDrawMode: (on) => handle.setDrawMode(!!on),
    drawMode: () => handle.drawMode(),
    /** Shows or hides a window: "gallery" or "link". */
    showWindow: (name, open = true) =>
      notString("showWindow", "the window", name) ?? handle.showWindow(name, !!open) ?? null,
    /** The labels overlay (source, sink, VAP k). */
    setLabels: (on) => handle.setLabels(!!on),
    /** The theme: "system", "light" or "dark"; returns an error message or null. */
    setTheme: (name) => notString("setTheme", "the theme", name) ?? handle.setTheme(name) ?? null,
    /** The status bar's message, or null. */
    status: () => handle.status() ?? null,
    /** The canvas area in page CSS pixels: {x, y, width, height}. */
    canvasRect: () => {
      const r = canvas().getBoundingClientRect();
      const c = JSON.parse(handle.canvasRect());
      return { x: c.x + r.left, y: c.y + r.top, width: c.width, height: c.height };
    },
    /** A figure as SVG text: "canvas", "basis" or "error". */
    exportSvg: (figure = "canvas") => {
      orThrow(notString("exportSvg", "the figure", figure));
      return handle.exportSvg(figure);
    },
    /** A PNG (Uint8Array) of "canvas" or "plots", from the next frame; with save, also downloaded. */
    exportPng: async (figure = "canvas", save = false) => {
      orThrow(notString("exportPng", "the figure", figure));
      const err = handle.requestPng(figure, !!save);
      if (err) throw new Error(err);
      for (let k = 0; k < 400; k++) {
        await new Promise((r) => setTimeout(r, 25));
        const png = handle.takePng();
        if (png) return png;
      }
      throw new Error("no screenshot arrived within 10 s");
    },
    // ----- analysis (issue 6) -----
    /** Replaces the demonstration set by these files; returns an error message or null. */
    loadSet: (names, texts) => {
      if (!Array.isArray(names) || !Array.isArray(texts)) {
        return `loadSet takes two arrays (file names and their texts), got ${kind(names)} and ${kind(texts)}`;
      }
      if (names.length !== texts.length) {
        return `loadSet: ${names.length} file name${names.length === 1 ? "" : "s"} but ${texts.length} text${texts.length === 1 ? "" : "s"}; give one text per name`;
      }
      const bad = [...names, ...texts].findIndex((v) => typeof v !== "string");
      if (bad >= 0) {
        const what = bad < names.length ? `file name ${bad + 1}` : `text ${bad - names.length + 1}`;
        return `loadSet: ${what} must be a string, got ${kind([...names, ...texts][bad])}`;
      }
      return handle.loadSet(names, texts) ?? null;
    },
    /** Opens or closes an analysis window ("compare", "curvature", "set", "skills", "dims"). */
    showAnalysis: (name, open = true) =>
      notString("showAnalysis", "the window", name) ?? handle.showAnalysis(name, !!open) ?? null,
    /** Clones the set and starts the optimisation (a time slice per frame). */
    startOptimize: (iterations) =>
      notWhole("startOptimize", "the iterations", iterations, 1, U32) ?? handle.startOptimize(iterations) ?? null,
    /** The optimisation's progress and result. */
    optimizeStatus: () => JSON.parse(handle.optimizeStatus()),
    /** N-Bernstein, Bernstein and DMP errors at the current n and δ. */
    compare: () => JSON.parse(handle.compare()),
    // ----- end analysis -----

    /** Test hook: makes the next frame panic (the page then shows the message; work stays autosaved). */
    debugPanic: () => handle.debugPanic(),
  };

  // A share link carries the document in its fragment (#v1.…). Opening one makes that document
  // the current one (Undo brings back what was there, e.g. the autosaved work); the fragment is
  // then taken out of the address bar, so a reload shows the autosaved state, edits included,
  // rather than the link's original.
  const openFragment = () => {
    const hash = window.location.hash;
    if (hash.length > 1) {
      handle.openLink(hash); // a broken link shows its message in the status bar
      history.replaceState(null, "", window.location.pathname + window.location.search);
    }
  };
  openFragment();
  window.addEventListener("hashchange", openFragment);
  const watch = setInterval(() => {
    if (handle.hasPanicked()) {
      clearInterval(watch);
      showPanic(handle.panicMessage() ?? "unknown error");
    } else if (handle.ready && loading.style.display !== "none") {
      loading.style.display = "none";
    }
  }, 100);
}

main().catch((e) => {
  console.error(e);
  loading.style.display = "none";
  showPanic(String(e && e.message ? e.message : e));
});
