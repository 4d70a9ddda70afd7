// What each eye of the headset sees, and the HUD's layout (docs/xr.md, "What each eye sees", "The
// HUD"): the headset's page (/xr, from the build's web directory) in Debian's Chromium with IWER's
// emulated Quest 3, its stereo display on (the canvas: the left eye's view | the right eye's).
// The server is a stand-in (Playwright's request and WebSocket routing) that streams stereo
// frames of a known pattern, so that what each eye must see is known exactly:
//   - each half of a frame (one camera's image) has its own base colour and a marker of its own
//     colour in each corner; the left camera's colours are none of the right camera's;
//   - at the default --xr stream (480x360 an eye) and at 640x480, 1280x480 and 480x360 again
//     (each a change of the frame's size in one session), each eye's view (read from a screenshot
//     of the emulated display, decoded by the browser's own PNG decoder) shows a quad that is its
//     own camera's whole image: its four corner markers and its base colour where the image puts
//     them, the quad as tall as the camera's field of view (the model's fovy through the
//     headset's projection) and as wide as the image's aspect makes it;
//   - the calibration, shown (docs/xr.md, "The calibration, shown"): a refused calibration draws
//     nothing; a calibration taken (the state's arms_xr, a new t_page) draws per side a sphere at
//     each of the shoulder, the elbow and the tracker and a line through them, in the scene's
//     world at the state's points (read from the scene, the head moved meanwhile), gone after the
//     stated time; a grip press draws it again; a page that does not hold control draws none;
//   - the HUD: every line the page lays out (at the page's own HUD canvas and at others, with the
//     longest texts the states and the frames' ages give) is measured again here (measureText with the line's font)
//     and fits its canvas, and together the laid-out lines are the HUD's whole text.
// Usage: node test/xr_eyes.test.mjs WEB_DIR [ARTIFACT_DIR]
import { existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { extname, join } from 'node:path';
import { chromium } from 'playwright-core';

const [webDir, artifacts = '/tmp'] = process.argv.slice(2);
const browserPath = process.env.ULNA_CHROMIUM || '/usr/bin/chromium';
const iwerPath = new URL('../node_modules/iwer/build/iwer.min.js', import.meta.url).pathname;
if (!webDir || !existsSync(join(webDir, 'xr.html'))) {
  console.error(`usage: node test/xr_eyes.test.mjs WEB_DIR [ARTIFACT_DIR] (WEB_DIR: the build's web directory with xr.html; got ${webDir})`);
  process.exit(2);
}
if (!existsSync(browserPath) || !existsSync(iwerPath)) {
  console.log(`xr eyes test skipped: no Chromium at ${browserPath} or no IWER at ${iwerPath} (npm install in web/)`);
  process.exit(77);
}
mkdirSync(artifacts, { recursive: true });

const origin = 'http://localhost:18999';  // served by the routes below (localhost: a secure context)
const fovyDeg = 50;  // the stand-in model's stereo cameras' vertical field of view [deg]
const model = { bodies: ['world'], geoms: [], cameras: [{ name: 'head_left', fovy_deg: fovyDeg }, { name: 'head_right', fovy_deg: fovyDeg }] };
// the pattern's colours (sRGB): each pair differs by at least 127 in one channel
const COLOURS = {
  left: { base: [255, 0, 0], tl: [255, 255, 0], tr: [0, 255, 0], bl: [0, 0, 255], br: [255, 255, 255] },
  right: { base: [128, 128, 128], tl: [255, 0, 255], tr: [0, 255, 255], bl: [255, 128, 0], br: [128, 0, 255] },
};
const MARKER = 0.2;  // a corner marker's side, a fraction of the image's height
const TOL = 60;  // [0, 255] a channel's allowed difference from the pattern's colour (JPEG, filtering)
const BACKGROUND = [16, 18, 20];  // the page's scene background (0x101214)

const results = [];
const check = (name, ok, detail) => { results.push({ name, ok }); console.log(`${ok ? 'ok  ' : 'FAIL'} ${name}: ${detail}`); };
const browser = await chromium.launch({
  executablePath: browserPath,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
         '--disable-component-update', '--disable-sync', '--disable-dev-shm-usage', '--use-gl=swiftshader',
         '--enable-unsafe-swiftshader'],
});
const types = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css' };
try {
  // the stereo frames, made by the browser's own JPEG encoder: w x h an eye, left | right
  const painter = await browser.newPage();
  const frame = async (w, h) => Buffer.from(await painter.evaluate(async ([w, h, C, M]) => {
    const c = new OffscreenCanvas(2 * w, h), g = c.getContext('2d');
    const m = Math.round(M * h);
    ['left', 'right'].forEach((side, k) => {
      const x0 = k * w, col = v => `rgb(${v.join(',')})`;
      g.fillStyle = col(C[side].base);
      g.fillRect(x0, 0, w, h);
      for (const [corner, x, y] of [['tl', 0, 0], ['tr', w - m, 0], ['bl', 0, h - m], ['br', w - m, h - m]]) {
        g.fillStyle = col(C[side][corner]);
        g.fillRect(x0 + x, y, m, m);
      }
    });
    const blob = await c.convertToBlob({ type: 'image/jpeg', quality: 0.95 });
    return [...new Uint8Array(await blob.arrayBuffer())];
  }, [w, h, COLOURS, MARKER]));
  // a screenshot's pixels, decoded by the browser
  const pixels = async png => painter.evaluate(async b64 => {
    const bytes = Uint8Array.from(atob(b64), ch => ch.charCodeAt(0));
    const bm = await createImageBitmap(new Blob([bytes], { type: 'image/png' }));
    const c = new OffscreenCanvas(bm.width, bm.height), g = c.getContext('2d');
    g.drawImage(bm, 0, 0);
    const rgba = g.getImageData(0, 0, bm.width, bm.height).data;
    let bin = '';  // as base64: a plain array of millions of numbers is slow to hand over
    for (let i = 0; i < rgba.length; i += 0x8000) bin += String.fromCharCode.apply(null, rgba.subarray(i, i + 0x8000));
    return { width: bm.width, height: bm.height, data: btoa(bin) };
  }, png.toString('base64')).then(r => ({ ...r, data: Buffer.from(r.data, 'base64') }));

  const W = 1280, H = 400;  // the emulated display: two eyes of 640 x 400
  const page = await browser.newPage({ viewport: { width: W, height: H } });
  const errors = [];
  page.on('console', m => { if (m.type() === 'error') errors.push(`${m.text()} (${m.location().url}:${m.location().lineNumber})`); });
  page.on('pageerror', e => errors.push(e.stack || String(e)));
  await page.route(`${origin}/**`, route => {
    const path = new URL(route.request().url()).pathname;
    if (path === '/model.json') return route.fulfill({ contentType: 'application/json', body: JSON.stringify(model) });
    const file = join(webDir, path === '/xr' ? 'xr.html' : path.slice(1));
    if (!/^\/[\w.-]*$/.test(path) || !existsSync(file)) return route.fulfill({ status: 404, body: 'no such file' });
    return route.fulfill({ contentType: types[extname(file)] || 'application/octet-stream', body: readFileSync(file) });
  });
  // the stand-in's stream: a state every 100 ms; the current frame pushed first, then one a request
  let current = await frame(480, 360);
  // the render time in the JPEG's first comment segment, as ulna stamps its frames (docs/xr.md):
  // ageOffset [s] before now, so that the HUD shows a frame age of that
  let ageOffset = 0;
  const stamped = jpeg => {
    const text = Buffer.from(`ulna t=${(Date.now() / 1000 - ageOffset).toFixed(6)} ms=5.0`);
    const len = text.length + 2;
    return Buffer.concat([jpeg.subarray(0, 2), Buffer.from([0xff, 0xfe, len >> 8, len & 255]), text, jpeg.subarray(2)]);
  };
  let state = { modes: ['holding', 'holding'], avoidance: [1, 1], xr: { calibrated: false, input_to_command_ms: -1 } };
  await page.routeWebSocket(/\/ws/, ws => {
    const timer = setInterval(() => ws.send(JSON.stringify(state)), 100);
    ws.onClose(() => clearInterval(timer));
    ws.send(stamped(current));
    ws.onMessage(m => { if (m === 'ulna:frame') setTimeout(() => ws.send(stamped(current)), 30); });
  });
  await page.addInitScript({ path: iwerPath });
  await page.addInitScript(() => {
    const d = new IWER.XRDevice(IWER.metaQuest3, { stereoEnabled: true });
    d.installRuntime({ forceInstall: true });
    d.position.set(0, 1.6, 0);
    window.__xr = d;
  });
  await page.goto(`${origin}/xr#token=0123456789abcdef0123456789abcdef`);
  await page.waitForFunction(() => window.ulna && window.ulna.messages > 2 && !document.getElementById('enter').disabled, null, { timeout: 20000 });
  await page.click('#enter');
  await page.waitForFunction(() => window.ulna.inSession, null, { timeout: 10000 });
  const device = await page.evaluate(() => ({ fovy: window.__xr.fovy, ipd: window.__xr.ipd, stereo: window.__xr.stereoEnabled }));
  check('the emulated headset shows both eyes (IWER metaQuest3, stereo display)', device.stereo, JSON.stringify(device));

  const near = (p, c) => Math.abs(p[0] - c[0]) <= TOL && Math.abs(p[1] - c[1]) <= TOL && Math.abs(p[2] - c[2]) <= TOL;
  const isBackground = p => Math.abs(p[0] - BACKGROUND[0]) <= 12 && Math.abs(p[1] - BACKGROUND[1]) <= 12 && Math.abs(p[2] - BACKGROUND[2]) <= 12;
  // one eye's view: the quad's edges found from the eye's centre outward (the first background
  // pixel), then the pattern sampled where the image puts it
  function eyeView(img, eye, w, h) {
    const x0 = eye * img.width / 2, vw = img.width / 2, vh = img.height;
    const at = (x, y) => { const i = 4 * (Math.round(y) * img.width + Math.round(x)); return [...img.data.subarray(i, i + 3)]; };
    const scan = (x, y, dx, dy, lo, hi) => {  // the last pixel before the background, or null at the viewport's edge
      for (;;) {
        const nx = x + dx, ny = y + dy;
        if (nx < lo[0] || nx > hi[0] || ny < lo[1] || ny > hi[1]) return null;
        if (isBackground(at(nx, ny))) return [x, y];
        x = nx; y = ny;
      }
    };
    const lo = [x0, 0], hi = [x0 + vw - 1, vh - 1];
    const cy = Math.floor(vh / 2), cx = Math.floor(x0 + vw / 2);
    const left = scan(cx, cy, -1, 0, lo, hi), right = scan(cx, cy, 1, 0, lo, hi);
    if (!left || !right) return { found: false, why: `no quad edge on the eye's middle row (${left ? '' : 'left '}${right ? '' : 'right'})` };
    const colX = left[0] + 0.5 * MARKER * h / w * (right[0] - left[0]);  // through the left markers
    const top = scan(colX, cy, 0, -1, lo, hi), bottom = scan(colX, cy, 0, 1, lo, hi);
    if (!top || !bottom) return { found: false, why: 'no quad edge above or below the middle' };
    const q = { left: left[0], right: right[0] + 1, top: top[1], bottom: bottom[1] + 1 };
    const u = (fx, fy) => at(q.left + fx * (q.right - q.left), q.top + fy * (q.bottom - q.top));
    const mx = 0.5 * MARKER * h / w, my = 0.5 * MARKER;  // a marker's centre, as fractions of the image
    const samples = { tl: u(mx, my), tr: u(1 - mx, my), bl: u(mx, 1 - my), br: u(1 - mx, 1 - my), base: u(0.5, 0.5) };
    return { found: true, q, samples };
  }

  for (const [w, h] of [[480, 360], [640, 480], [1280, 480], [480, 360]]) {
    current = await frame(w, h);
    const before = await page.evaluate(() => window.ulna.frames);
    await page.waitForFunction(n => window.ulna.frames >= n + 4, before, { timeout: 10000 });
    await page.waitForTimeout(300);
    const png = await page.screenshot();
    writeFileSync(join(artifacts, `xr_eyes_${w}x${h}.png`), png);
    const img = await pixels(png);
    const f = (img.height / 2) / Math.tan(device.fovy / 2);  // the headset's focal length [px]
    const wantH = 2 * f * Math.tan((fovyDeg * Math.PI) / 360), wantW = wantH * w / h;
    ['left', 'right'].forEach((side, eye) => {
      const v = eyeView(img, eye, w, h);
      if (!v.found) {
        check(`${w}x${h} an eye: the ${side} eye sees its camera's whole image`, false, v.why);
        return;
      }
      const sizeOk = Math.abs(v.q.bottom - v.q.top - wantH) <= 3 && Math.abs(v.q.right - v.q.left - wantW) <= 3;
      check(`${w}x${h} an eye: the ${side} eye's quad spans the camera's field of view at the image's aspect`, sizeOk,
            `${v.q.right - v.q.left} x ${v.q.bottom - v.q.top} px (want ${wantW.toFixed(1)} x ${wantH.toFixed(1)}: fovy ${fovyDeg} deg ` +
            `through the headset's ${(device.fovy * 180 / Math.PI).toFixed(0)} deg)`);
      const own = COLOURS[side], other = COLOURS[side === 'left' ? 'right' : 'left'];
      const bad = Object.entries(v.samples).filter(([k, p]) => !near(p, own[k]) || near(p, other[k]));
      check(`${w}x${h} an eye: the ${side} eye sees its own camera, corners included`, bad.length === 0,
            Object.entries(v.samples).map(([k, p]) => `${k} ${p.join(',')}${bad.some(b => b[0] === k) ? ` (want ${own[k].join(',')})` : ''}`).join('; '));
    });
  }

  // the calibration, shown: the stand-in's states say what was refused or taken; the overlay is
  // read from the page's scene (window.ulna.calibrationOverlay: world positions)
  const overlayNow = () => page.evaluate(() => window.ulna.calibrationOverlay());
  const ARMS = {  // an operator's arms hanging [m, local-floor]: the shoulder, the elbow, the tracker
    right: { shoulder: [0.19, 1.41, 0.04], elbow: [0.2, 1.12, 0.05], tracker: [0.21, 0.87, 0.06] },
    left: { shoulder: [-0.18, 1.4, 0.03], elbow: [-0.19, 1.11, 0.02], tracker: [-0.2, 0.86, 0.01] },
  };
  const calibrated = tPage => ({ calibrated: true, calibration: { calibrated: true, refused: null, arms_xr: ARMS, t_page: tPage },
                                 input_to_command_ms: -1 });
  const refusal = 'the right controller is 0.29 m below the shoulders (an arm of 0.54 m hanging puts it 0.41 to 0.68 m below): let both arms hang straight, palms back';
  state = { ...state, xr: { calibrated: false, calibration: { calibrated: false, refused: refusal, refusals: 1 }, input_to_command_ms: -1 } };
  await page.waitForTimeout(600);  // states, and the HUD's 5 Hz
  const refused = await overlayNow();
  const hudRefused = await page.evaluate(() => window.ulna.hudText());
  check('a refused calibration draws nothing, and the HUD says why', !refused.shown && refused.objects === 0 &&
        hudRefused.some(l => l === `calibration refused: ${refusal}`), `${refused.objects} overlay objects; HUD: ${hudRefused.join(' | ')}`);
  state = { ...state, xr: calibrated(Date.now() / 1000) };
  await page.waitForFunction(() => window.ulna.calibrationOverlay().shown, null, { timeout: 5000 }).catch(() => {});
  // the head moves (a step to the side, a turn): what is drawn stays where the arms were taken
  await page.evaluate(() => { window.__xr.position.set(0.3, 1.5, 0.2); window.__xr.quaternion.set(0, 0.38268, 0, 0.92388); });
  await page.waitForTimeout(300);
  const taken = await overlayNow();
  const hudTaken = await page.evaluate(() => window.ulna.hudText());
  await page.screenshot({ path: join(artifacts, 'xr_calibration_overlay.png') });
  const off = (a, b) => (a && b && a.length === 3 ? Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) : Infinity);
  let worst = 0;
  for (const side of ['right', 'left']) {
    const want = ['shoulder', 'elbow', 'tracker'].map(k => ARMS[side][k]);
    want.forEach((p, i) => { worst = Math.max(worst, off(taken.points[side]?.[['shoulder', 'elbow', 'tracker'][i]], p)); });
    const line = taken.lines[side] || [];
    worst = Math.max(worst, line.length === 3 ? Math.max(...line.map((p, i) => off(p, want[i]))) : Infinity);
  }
  check('a calibration taken draws each arm (shoulder, elbow, tracker: spheres and a line) in the world at the state\'s points',
        taken.shown && taken.inScene && taken.objects === 9 && worst <= 1e-6 && hudTaken.some(l => l.startsWith('the calibrated arms are drawn')),
        `${taken.objects} objects (the group, 2 lines, 6 spheres), the farthest ${worst.toExponential(1)} m from the state's point ` +
        `with the head moved; ${taken.remaining_s.toFixed(1)} of ${taken.duration_s} s left; HUD: ${hudTaken.find(l => l.startsWith('the calibrated')) || '–'}`);
  state = { ...state, xr: calibrated(state.xr.calibration.t_page) };  // the same calibration in every later state
  const gone = await page.waitForFunction(() => !window.ulna.calibrationOverlay().shown, null, { timeout: 30000 }).then(() => true).catch(() => false);
  const after = await overlayNow();
  const lasted = after.lasted_s;  // on screen, by the page's clock
  check(`the overlay is gone after its ${taken.duration_s} s (of XR frames), the same calibration not drawn again`,
        gone && after.objects === 0 && after.shows === taken.shows && lasted >= taken.duration_s,
        `gone after ${lasted.toFixed(2)} s on screen, ${after.objects} objects left, drawn ${after.shows} times`);
  // on demand: a grip press draws it again, for as long
  await page.evaluate(() => window.__xr.controllers.left.updateButtonValue('squeeze', 1));
  const again = await page.waitForFunction(() => window.ulna.calibrationOverlay().shown, null, { timeout: 5000 }).then(() => true).catch(() => false);
  await page.evaluate(() => window.__xr.controllers.left.updateButtonValue('squeeze', 0));
  const regrip = await overlayNow();
  check('a grip press draws the calibration again', again && regrip.objects === 9 && regrip.shows === taken.shows + 1,
        `${regrip.objects} objects, drawn ${regrip.shows} times`);
  // another page holds control: its calibration is not this page's to draw (and what is drawn goes)
  state = { ...state, xr: { ...calibrated(Date.now() / 1000), control: { holder: { page: 'another', since: Date.now() / 1000, held_s: 0 } } } };
  await page.waitForTimeout(600);
  await page.evaluate(() => window.__xr.controllers.left.updateButtonValue('squeeze', 1));
  await page.waitForTimeout(300);
  await page.evaluate(() => window.__xr.controllers.left.updateButtonValue('squeeze', 0));
  const others = await overlayNow();
  check('a page that does not hold control draws no calibration, a grip press neither', !others.shown && others.objects === 0,
        `${others.objects} objects`);
  await page.evaluate(() => { window.__xr.position.set(0, 1.6, 0); window.__xr.quaternion.set(0, 0, 0, 1); });

  // the HUD: the longest lines the states give (not calibrated; every latency and mode shown, the
  // frame age in 6 digits),
  // laid out at the page's own HUD canvas and at others; each line measured again here
  state = { modes: ['safe_stop', 'safe_stop'], avoidance: [0.12, 0.34], xr: { calibrated: false, input_to_command_ms: 12345.6 } };
  ageOffset = 99.999;
  await page.waitForTimeout(600);  // the HUD redraws at 5 Hz
  const hud = await page.evaluate(() => {
    const sizes = [[512, 128], [256, 64], [1024, 256], [384, 160], [640, 96]];
    const canvas = document.createElement('canvas');
    const out = [{ size: [window.ulna.hud.width, window.ulna.hud.height], ...window.ulna.hud, own: true }];
    for (const [w, h] of sizes) {
      canvas.width = w;
      canvas.height = h;
      out.push({ size: [w, h], ...window.ulna.layoutHud(canvas.getContext('2d'), window.ulna.hudLines(), w, h) });
    }
    const g = canvas.getContext('2d');
    for (const l of out) {
      for (const p of l.placed) {
        g.font = p.font;
        const m = g.measureText(p.text);
        p.measured = m.width;
        p.ascent = m.actualBoundingBoxAscent;
        p.descent = m.actualBoundingBoxDescent;
      }
    }
    return { layouts: out, lines: window.ulna.hudLines() };
  });
  const words = s => s.split(/\s+/).filter(Boolean).join(' ');
  for (const l of hud.layouts) {
    const wholeText = words(l.lines.map(x => x.text).join(' '));
    const [cw, ch] = l.size;
    const out = l.placed.filter(p => p.x < 0 || p.x + p.measured > cw || p.y - p.ascent < 0 || p.y + p.descent > ch);
    const text = words(l.placed.map(p => p.text).join(' '));
    check(`the HUD at ${cw}x${ch}${l.own ? ' (the page\'s)' : ''}: every line fits, none cut`, out.length === 0 && text === wholeText && l.placed.length > 0,
          `${l.placed.length} lines at ${l.placed[0]?.font}; widest ${Math.max(...l.placed.map(p => p.x + p.measured)).toFixed(0)} of ${cw} px` +
          (out.length ? `; outside: ${out.map(p => `"${p.text}" ${p.x}+${p.measured.toFixed(0)} at ${p.y}`).join(' | ')}` : '') +
          (text !== wholeText ? `; text "${text}" is not the HUD's "${wholeText}"` : ''));
  }
  const levels = hud.lines.map(l => l.level);
  check('the HUD\'s lines have levels (ok, warn, error), one not ok while ulna has no calibration', levels.every(v => ['ok', 'warn', 'error'].includes(v)) &&
        levels.some(v => v !== 'ok'), hud.lines.map(l => `${l.level}: ${l.text}`).join(' | '));
  check('no console errors', errors.length === 0, errors.length ? errors.join(' | ') : 'none');
} finally {
  await browser.close();
}
const failed = results.filter(r => !r.ok).length;
console.log(`${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
