// Screenshots of a recording in the rerun web viewer, driven by headless
// Chromium through playwright-core (run by scripts/screenshot.sh, which
// starts `rerun --serve-web` and sets NODE_PATH).
//
//   node screenshot.js VIEWER_URL TIMELINE PROFILE_DIR NAME=SECONDS:OUT.png...
//
// For each moment: sets the time cursor of TIMELINE (a duration timeline)
// to SECONDS, waits for the frame, writes OUT.png, and checks that the 3D
// view (the left 60 % of the window, where the default blueprint puts it)
// is not blank: its pixels vary, some are the blue of the rice container,
// and it differs from the previous moment's (the robot moved). Exit 1 when
// a check fails, 2 on bad arguments.

const { chromium } = require('playwright-core');

const FLAGS = [
  '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  // WebGL through SwiftShader, the software rasterizer (there is no GPU)
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];

function die(msg, code) {
  console.error(`screenshot.js: ${msg}`);
  process.exit(code);
}

// Statistics of the 3D view's pixels of a PNG, decoded by the browser.
async function stats(page, png, prev) {
  return page.evaluate(async ([b64, prevB64]) => {
    const load = async (data) => {
      const img = new Image();
      img.src = 'data:image/png;base64,' + data;
      await img.decode();
      const c = document.createElement('canvas');
      const w = Math.floor(img.width * 0.6), h = img.height;
      c.width = w; c.height = h;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, w, h).data;
    };
    const px = await load(b64);
    const n = px.length / 4;
    let sum = 0, sq = 0, blue = 0;
    for (let i = 0; i < px.length; i += 4) {
      const [r, gg, b] = [px[i], px[i + 1], px[i + 2]];
      const y = 0.299 * r + 0.587 * gg + 0.114 * b;
      sum += y; sq += y * y;
      if (b > 120 && b > r + 60 && b > gg + 30) blue++;
    }
    const mean = sum / n;
    let changed = null;
    if (prevB64) {
      const q = await load(prevB64);
      let d = 0;
      for (let i = 0; i < px.length; i += 4) {
        if (Math.abs(px[i] - q[i]) + Math.abs(px[i + 1] - q[i + 1]) + Math.abs(px[i + 2] - q[i + 2]) > 30) d++;
      }
      changed = d / n;
    }
    return { std: Math.sqrt(Math.max(0, sq / n - mean * mean)), blue: blue / n, changed };
  }, [png.toString('base64'), prev ? prev.toString('base64') : null]);
}

(async () => {
  const [url, timeline, profile, ...moments] = process.argv.slice(2);
  if (!url || !timeline || !profile || moments.length === 0) {
    die('usage: screenshot.js VIEWER_URL TIMELINE PROFILE_DIR NAME=SECONDS:OUT.png...', 2);
  }
  const shots = moments.map((m) => {
    const k = m.match(/^([^=]+)=([0-9.]+):(.+\.png)$/);
    if (!k) die(`bad moment ${JSON.stringify(m)}: expected NAME=SECONDS:OUT.png`, 2);
    return { name: k[1], t: parseFloat(k[2]), out: k[3] };
  });
  const ctx = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    viewport: { width: 1280, height: 720 },
    args: FLAGS,
  });
  let failed = false;
  try {
    const page = ctx.pages()[0] || (await ctx.newPage());
    await page.goto(url);
    // the page keeps its WebHandle in a local: catch it in a method it
    // calls every second
    await page.waitForFunction(() => typeof wasm_bindgen !== 'undefined' && wasm_bindgen.WebHandle,
      null, { timeout: 120000 });
    await page.evaluate(() => {
      const p = wasm_bindgen.WebHandle.prototype;
      const orig = p.has_panicked;
      p.has_panicked = function () { window.__psps_handle = this; return orig.call(this); };
    });
    await page.waitForFunction(() => window.__psps_handle, null, { timeout: 60000 });
    // wait until the recording is loaded: its timeline known, and its end
    // unchanged for 10 s (the server streams the file in)
    await page.waitForFunction((tl) => {
      const h = window.__psps_handle;
      const id = h.get_active_recording_id();
      return id && h.get_timeline_time_range(id, tl) != null;
    }, timeline, { timeout: 300000 });
    let end = null;
    for (let stable = 0, waited = 0; stable < 5; waited++) {
      if (waited > 300) die('the recording did not finish loading in 10 min', 1);
      await page.waitForTimeout(2000);
      const r = await page.evaluate((tl) => {
        const h = window.__psps_handle;
        return JSON.stringify(h.get_timeline_time_range(h.get_active_recording_id(), tl));
      }, timeline);
      stable = r === end ? stable + 1 : 0;
      end = r;
    }
    console.log(`loaded: ${timeline} range ${end}`);
    const renderer = await page.evaluate(() => {
      const gl = document.createElement('canvas').getContext('webgl2');
      const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
      return gl ? (ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : 'webgl2') : 'no webgl2';
    });
    console.log(`WebGL renderer: ${renderer}`);
    let prev = null;
    for (const s of shots) {
      await page.evaluate(([tl, ns]) => {
        const h = window.__psps_handle;
        const id = h.get_active_recording_id();
        h.set_active_timeline(id, tl);
        h.set_playing(id, false);
        h.set_time_for_timeline(id, tl, ns);
      }, [timeline, s.t * 1e9]);
      // software rendering: give it a few frames
      await page.waitForTimeout(4000);
      const got = await page.evaluate((tl) => {
        const h = window.__psps_handle;
        return h.get_time_for_timeline(h.get_active_recording_id(), tl);
      }, timeline);
      if (Math.abs(got - s.t * 1e9) > 1e6) die(`${s.name}: the cursor is at ${got} ns, not ${s.t} s`, 1);
      const png = await page.screenshot({ path: s.out });
      const st = await stats(page, png, prev);
      const ok = st.std > 8 && st.blue > 0.001 && (st.changed === null || st.changed > 0.002);
      console.log(`${s.name}: ${timeline} = ${got / 1e9} s -> ${s.out}: 3D view luminance std ${st.std.toFixed(1)}, `
        + `container-blue pixels ${(100 * st.blue).toFixed(2)} %`
        + (st.changed === null ? '' : `, ${(100 * st.changed).toFixed(1)} % changed since the previous moment`)
        + (ok ? '' : '  <- BLANK OR UNCHANGED'));
      failed = failed || !ok;
      prev = png;
    }
  } finally {
    await ctx.close();
  }
  process.exit(failed ? 1 : 0);
})().catch((e) => die(String(e && e.stack || e), 1));
