// The headset's page (/xr) in a real browser: Debian's Chromium with IWER (npm `iwer`, an
// emulated Meta Quest 3 WebXR runtime) driving `ulna run --xr` end to end
// (browser -> ulna -> simulation). Checks:
//   - the page enters an immersive-vr session; each eye's quad is on its own layer (three.js's
//     left eye layer 1, right eye layer 2) and shows its half of the stereo stream, and the two
//     halves differ (the left and the right camera);
//   - the calibration (arms hanging, palms back, A pressed) is taken, then a scripted reach of
//     both controllers drives both arms: the report's joint tracking and elbow error;
//   - the calibration taken is drawn over the arms (docs/xr.md, "The calibration, shown"): its
//     spheres at the state's points and at the controllers' grips with the calibration's lengths
//     above them, in the scene's world; gone after its time;
//   - the tracked hands (IWER's recorded Quest hand poses), placed with their wrists where the
//     grips were, drive the arms alone and the robot's hands as gloves; a pinch of the right hand
//     commands the robot's index PIP the hand's own angle (computed here from the joint positions)
//     and the robot's joint follows;
//   - the camera frame's age at display (median) and the XR input to joint command latency (p99),
//     measured and printed against the issue's bounds, not asserted (a test never asserts timing);
//   - one operator at a time, visibly: the page holding control says so on its HUD; a second
//     connection with the token is refused and named there; a page without the token says it
//     is read-only (no "press A"); B is the clutch (the HUD says disengaged, then engaged);
//   - a stopped input stream (the session ended) holds the arms, then stops them safely;
//   - the run, without --duration, ends with the page's "end session" (ended: operator_ended);
//   - no console errors.
// Usage: node test/xr.test.mjs ULNA MODEL_DIR ARTIFACT_DIR
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, unlinkSync } from 'node:fs';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const [ulna, modelDir, artifacts = '/tmp'] = process.argv.slice(2);
const browserPath = process.env.ULNA_CHROMIUM || '/usr/bin/chromium';
const iwerPath = new URL('../node_modules/iwer/build/iwer.min.js', import.meta.url).pathname;
if (!existsSync(browserPath) || !existsSync(iwerPath)) {
  console.log(`xr test skipped: no Chromium at ${browserPath} or no IWER at ${iwerPath} (npm install in web/)`);
  process.exit(77);
}
mkdirSync(artifacts, { recursive: true });
const port = 19000 + Math.floor(Math.random() * 900);
const report = join(artifacts, 'xr_report.json');
const handPosesFile = join(artifacts, 'xr_hand_poses.jsonl');  // --record-hands: the glove calibration's poses
const sessionFile = join(artifacts, 'xr_session.jsonl');  // --record: every sample the run took, a session file
for (const f of [handPosesFile, sessionFile]) if (existsSync(f)) unlinkSync(f);
rmSync(report, { force: true });
// over TLS, as a headset reaches it (HTTPS and WSS; the self-signed certificate made in a
// directory of the test's own)
const tlsDir = join(artifacts, 'xr_tls');
// the scene: ulna's robot with a neck and no table (tests/data/scene_neck_no_table.xml says why)
const scene = join(modelDir, '..', 'tests', 'data', 'scene_neck_no_table.xml');
const run = spawn(ulna, ['run', '--xr', '--model', scene, '--serve', `127.0.0.1:${port}`, '--tls', '--allow-control',
                         '--exit', '--quiet', '--report', report, '--record-hands', handPosesFile,
                         '--record', sessionFile],
                  { stdio: ['ignore', 'ignore', 'pipe'], env: { ...process.env, XDG_CONFIG_HOME: tlsDir } });
const url = await new Promise((resolve, reject) => {
  let err = '';
  run.stderr.on('data', d => {
    if (process.env.ULNA_XR_DEBUG) process.stderr.write(d);
    err += d;
    const m = err.match(/headset page at (\S+)/);
    if (m) resolve(m[1]);
  });
  run.on('exit', c => reject(new Error(`ulna exited (${c}): ${err}`)));
  setTimeout(() => reject(new Error('ulna did not start the viewer')), 20000);
});

const results = [];
const check = (name, ok, detail) => { results.push({ name, ok }); console.log(`${ok ? 'ok  ' : 'FAIL'} ${name}: ${detail}`); };
const browser = await chromium.launch({
  executablePath: browserPath,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
         '--disable-component-update', '--disable-sync', '--disable-dev-shm-usage', '--use-gl=swiftshader',
         '--enable-unsafe-swiftshader', '--ignore-certificate-errors'],
});
const median = v => { const s = [...v].sort((a, b) => a - b); return s.length ? s[Math.floor((s.length - 1) / 2)] : NaN; };
try {
  // the emulated headset's display is the page's canvas, drawn by this machine's CPU (SwiftShader)
  // beside ulna's own software rendering on the same 2 cores; a real headset draws on its own
  // GPU. A small canvas keeps the emulator's share of the CPU near a headset's (none): at
  // 1200 x 700 it drew 7 frames a second here and the camera frames waited behind it
  const page = await browser.newPage({ viewport: { width: 320, height: 180 } });
  const errors = [];
  page.on('console', m => { if (m.type() === 'error') errors.push(`${m.text()} (${m.location().url}:${m.location().lineNumber})`); });
  page.on('pageerror', e => errors.push(e.stack || String(e)));
  // the emulated headset, before the page's own scripts
  await page.addInitScript({ path: iwerPath });
  await page.addInitScript(() => {
    const d = new IWER.XRDevice(IWER.metaQuest3);
    d.installRuntime({ forceInstall: true });
    window.__xr = d;
  });
  await page.goto(url);
  await page.waitForFunction(() => window.ulna && window.ulna.messages > 3 && !document.getElementById('enter').disabled, null, { timeout: 20000 });
  check('served over HTTPS, the input over WSS', url.startsWith('https://') && await page.evaluate(() => window.isSecureContext),
        url.replace(/#.*/, '#token=…'));
  // a WebSocket without the token is read-only: its XR messages (here a calibration) are not input
  await page.evaluate(() => new Promise(resolve => {
    const ws = new WebSocket(`wss://${location.host}/ws`);
    ws.onopen = () => {
      ws.send(JSON.stringify({ xr: 1, t: 1, head: { p: [0, 1.6, 0], q: [0, 0, 0, 1] }, right: { p: [0.2, 0.9, 0], q: [0, 0, 0, 1] },
                               left: { p: [-0.2, 0.9, 0], q: [0, 0, 0, 1] }, calibrate: true }));
      setTimeout(() => { ws.close(); resolve(); }, 300);
    };
    ws.onerror = () => resolve();
  }));
  await page.click('#enter');
  await page.waitForFunction(() => window.ulna.inSession, null, { timeout: 10000 });
  check('the page enters an immersive-vr session', true, 'IWER metaQuest3');

  // the operator: head 1.6 m up looking ahead (−Z); shoulders 0.19 m to the sides; the
  // controllers' handles along the forearms (grip +Z toward the elbow), the upper arm 0.29 m and
  // the grip 0.25 m from the elbow (the calibration's lengths)
  await page.evaluate(() => {
    const d = window.__xr;
    d.position.set(0, 1.6, 0);
    d.quaternion.set(0, 0, 0, 1);
    // the upper arm raised forward by a and out to its side by c, the elbow bent by b [rad]: the
    // arm's plane turned out by c about the forward axis, a hinge in it
    window.__pose = (a, b, c = 0) => {
      const q = (ax, ang) => [ax[0] * Math.sin(ang / 2), ax[1] * Math.sin(ang / 2), ax[2] * Math.sin(ang / 2), Math.cos(ang / 2)];
      const mul = (p, r) => [p[3] * r[0] + p[0] * r[3] + p[1] * r[2] - p[2] * r[1], p[3] * r[1] - p[0] * r[2] + p[1] * r[3] + p[2] * r[0],
                             p[3] * r[2] + p[0] * r[1] - p[1] * r[0] + p[2] * r[3], p[3] * r[3] - p[0] * r[0] - p[1] * r[1] - p[2] * r[2]];
      const rot = (qq, v) => {  // v rotated by the unit quaternion qq
        const [x, y, z, w] = qq, [vx, vy, vz] = v;
        const ix = w * vx + y * vz - z * vy, iy = w * vy + z * vx - x * vz, iz = w * vz + x * vy - y * vx, iw = -x * vx - y * vy - z * vz;
        return [ix * w + iw * -x + iy * -z - iz * -y, iy * w + iw * -y + iz * -x - ix * -z, iz * w + iw * -z + ix * -y - iy * -x];
      };
      for (const [side, x, sgn] of [['right', 0.19, 1], ['left', -0.19, -1]]) {
        const out = q([0, 0, 1], sgn * c);  // about the forward axis (XR −Z): the arm's plane turned out
        const u = rot(mul(out, q([1, 0, 0], a)), [0, -1, 0]), f = rot(mul(out, q([1, 0, 0], a + b)), [0, -1, 0]);
        const S = [x, 1.40, 0.05];
        const E = [S[0] + 0.29 * u[0], S[1] + 0.29 * u[1], S[2] + 0.29 * u[2]];
        const G = [E[0] + 0.25 * f[0], E[1] + 0.25 * f[1], E[2] + 0.25 * f[2]];
        const g = mul(mul(out, q([1, 0, 0], a + b)), q([1, 0, 0], -Math.PI / 2));  // the grip's +Z along the forearm, to the elbow
        const ctl = d.controllers[side];
        ctl.position.set(G[0], G[1], G[2]);
        ctl.quaternion.set(g[0], g[1], g[2], g[3]);
      }
    };
    window.__pose(0, 0);
  });
  await page.waitForTimeout(500);
  // calibrate: A pressed for a moment
  await page.evaluate(() => window.__xr.controllers.right.updateButtonValue('a-button', 1));
  await page.waitForTimeout(300);
  await page.evaluate(() => window.__xr.controllers.right.updateButtonValue('a-button', 0));
  const calibrated = await page.waitForFunction(() => window.ulna.calibrated, null, { timeout: 5000 }).then(() => true).catch(() => false);
  check('the calibration is taken (arms hanging, palms back, A)', calibrated, calibrated ? 'calibrated' : 'not calibrated');
  await page.waitForTimeout(300);  // a state or two after the calibration
  const hudOwn = await page.evaluate(() => window.ulna.hudText());
  check('the HUD says this page holds control, what the calibration took, and the buttons',
        hudOwn.some(l => l.startsWith('this page holds control')) && hudOwn.some(l => /^calibrated: shoulders 0\.\d\d m apart/.test(l)) &&
        hudOwn.some(l => l.includes('B/Y clutch')), hudOwn.join(' | '));
  // the calibration, shown: the arms it took drawn in the scene's world, at the points of the state
  // (read on a read-only WebSocket of the test's own) and where the emulated controllers' grips
  // are (the trackers), the elbows and shoulders the calibration's lengths above them (docs/xr.md)
  const shownCal = await page.evaluate(async () => {
    const drawn = window.ulna.calibrationOverlay();
    const state = await new Promise(resolve => {
      const ws = new WebSocket(`wss://${location.host}/ws`);
      ws.onmessage = e => { if (typeof e.data === 'string') { ws.close(); resolve(JSON.parse(e.data)); } };
      ws.onerror = () => resolve(null);
      setTimeout(() => resolve(null), 3000);
    });
    // the grips as the runtime gave them (the controllers still since the calibration's frame)
    const grips = { right: window.ulna.lastInput.right.p, left: window.ulna.lastInput.left.p };
    return { drawn, arms: state && state.xr && state.xr.calibration && state.xr.calibration.arms_xr, grips };
  });
  const gap = (a, b) => (a && b ? Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) : Infinity);
  let calWorst = 0, refWorst = 0;
  for (const side of ['right', 'left']) {
    const g = shownCal.grips[side], want = { tracker: g, elbow: [g[0], g[1] + 0.25, g[2]], shoulder: [g[0], g[1] + 0.54, g[2]] };
    for (const k of ['shoulder', 'elbow', 'tracker']) {
      calWorst = Math.max(calWorst, gap(shownCal.drawn.points[side]?.[k], shownCal.arms?.[side]?.[k]));
      refWorst = Math.max(refWorst, gap(shownCal.drawn.points[side]?.[k], want[k]));
    }
  }
  check('the calibration is drawn over the arms: at the state\'s points, the trackers where the controllers are',
        shownCal.drawn.shown && shownCal.drawn.inScene && shownCal.drawn.objects === 9 && calWorst <= 1e-6 && refWorst <= 1e-6,
        `${shownCal.drawn.objects} objects; the farthest ${calWorst.toExponential(1)} m from the state's point, ${refWorst.toExponential(1)} m from ` +
        `the controllers' grips and the lengths above them (0.25 m, 0.54 m: --xr-forearm, plus --xr-upper-arm)`);
  // a second connection with the token: refused while this page holds control, and named on its HUD
  await page.evaluate(() => new Promise(resolve => {
    const token = new URLSearchParams(location.hash.slice(1)).get('token');
    const ws = new WebSocket(`wss://${location.host}/ws?token=${encodeURIComponent(token)}`);
    ws.onopen = () => {
      let k = 0;
      const timer = setInterval(() => {
        ws.send(JSON.stringify({ xr: 1, t: 100 + k, head: { p: [0, 1.6, 0], q: [0, 0, 0, 1] }, page: 'second' }));
        if (++k >= 5) { clearInterval(timer); setTimeout(() => { ws.close(); resolve(); }, 300); }
      }, 30);
    };
    ws.onerror = () => resolve();
  }));
  const hudRefused = await page.evaluate(() => window.ulna.hudText());
  check('a second page with the token is refused, and the holder\'s HUD says so',
        hudRefused.some(l => l.startsWith('this page holds control')) && hudRefused.some(l => l.startsWith('another page asked for control')),
        hudRefused.join(' | '));
  // the clutch: B pressed and released disengages (the arms hold), pressed again engages
  const clutch = async () => {
    await page.evaluate(() => window.__xr.controllers.right.updateButtonValue('b-button', 1));
    await page.waitForTimeout(150);
    await page.evaluate(() => window.__xr.controllers.right.updateButtonValue('b-button', 0));
    await page.waitForTimeout(300);
    return page.evaluate(() => window.ulna.hudText());
  };
  const hudOff = await clutch(), hudOn = await clutch();
  check('B disengages (the HUD says the arms hold) and engages again',
        hudOff.some(l => l.startsWith('disengaged')) && !hudOn.some(l => l.startsWith('disengaged')),
        `${hudOff.find(l => l.startsWith('disengaged')) || 'no "disengaged" line'}; then ${hudOn.some(l => l.startsWith('disengaged')) ? 'still disengaged' : 'engaged'}`);

  // to the working posture (the upper arm 20° forward and 25° out, the elbow bent 50°) over 2 s, held 2 s
  // (the robot engages there); then the reach: to 60° and 30° over 3 s, held 1 s, back over 3 s
  const reachStart = await page.evaluate(() => new Promise(resolve => {
    const deg = Math.PI / 180, t0 = performance.now();
    const timer = setInterval(() => {
      const t = (performance.now() - t0) / 1000;
      const ease = x => 0.5 - 0.5 * Math.cos(Math.PI * Math.min(1, Math.max(0, x)));
      const w = ease(t / 2);  // to the working posture
      const r = t < 4 ? 0 : t < 7 ? ease((t - 4) / 3) : t < 8 ? 1 : 1 - ease((t - 8) / 3);
      window.__pose(w * 20 * deg + r * 40 * deg, w * 50 * deg - r * 20 * deg, w * 25 * deg);
      if (t >= 11.5) { clearInterval(timer); resolve(4); }
    }, 11);
  }));

  // the eyes: each quad on its eye's layer, showing its half; the two halves differ
  // the reach took 11.5 s: the calibration's overlay, drawn for 5 s of XR frames, is gone
  const calGone = await page.evaluate(() => window.ulna.calibrationOverlay());
  check('... and gone after its time', !calGone.shown && calGone.objects === 0 && calGone.shows === 1 && calGone.lasted_s >= calGone.duration_s,
        `${calGone.objects} objects left; it was on screen ${calGone.lasted_s.toFixed(2)} s (its ${calGone.duration_s} s of XR frames), drawn ${calGone.shows} time`);
  const eyes = await page.evaluate(() => window.ulna.eyePixels());
  check('each eye has its own quad (left: layer 1, right: layer 2) on its half of the stereo image',
        eyes.layers[0] === 2 && eyes.layers[1] === 4 && eyes.u[0][0] === 0 && eyes.u[0][1] === 0.5 && eyes.u[1][0] === 0.5 && eyes.u[1][1] === 1,
        `layer masks ${eyes.layers}, texture u ${JSON.stringify(eyes.u)}`);
  // the cameras are a stereo pair: the same scene, shifted; the halves differ where the shift
  // moves an edge (a blank image, or one camera twice, would give 0)
  check('the two eyes see different images (the left and the right camera)', eyes.lit > 30 && eyes.diff > 2,
        `mean |left - right| ${eyes.diff.toFixed(2)} of 765 per pixel (left's brightness ${eyes.lit.toFixed(0)})`);
  await page.screenshot({ path: join(artifacts, 'xr.png') });

  // the head: the headset turns 0.5 rad to the left and nods 0.25 rad down over 1 s, holds 1.5 s
  // and comes back over 1 s; the robot (ulna's robot with a neck: yaw, then pitch) turns its head
  // with it, its cameras too
  const kYaw = 0.5, kNod = 0.25;
  await page.evaluate(([yaw, nod]) => new Promise(resolve => {
    const d = window.__xr, t0 = performance.now();
    const timer = setInterval(() => {
      const t = (performance.now() - t0) / 1000;
      const ease = x => 0.5 - 0.5 * Math.cos(Math.PI * Math.min(1, Math.max(0, x)));
      const w = t < 1 ? ease(t) : t < 2.5 ? 1 : 1 - ease(t - 2.5);
      // about the headset's up (+Y: to the left), then its right (+X; negative: down)
      const a = w * yaw / 2, b = -w * nod / 2;
      const qy = [0, Math.sin(a), 0, Math.cos(a)], qx = [Math.sin(b), 0, 0, Math.cos(b)];
      d.quaternion.set(qy[3] * qx[0], qy[1] * qx[3], -qy[1] * qx[0], qy[3] * qx[3]);  // qy qx
      if (t >= 3.6) { clearInterval(timer); d.quaternion.set(0, 0, 0, 1); resolve(); }
    }, 11);
  }), [kYaw, kNod]);

  const arrival = await page.evaluate(() => window.ulna.arrivalAge || []);
  const made = await page.evaluate(() => window.ulna.madeMs || []);
  const loop = await page.evaluate(() => [window.ulna.loopMs || [], window.ulna.frameGapMs || []]);
  console.log(`     (the page's work in an XR frame: median ${median(loop[0]).toFixed(1)} ms; XR frames every ${median(loop[1]).toFixed(1)} ms)`);
  console.log(`     (${await page.evaluate(() => window.ulna.frames)} frames; frame age on arrival: median ${median(arrival).toFixed(1)} ms over ${arrival.length}, of which rendering and ` +
              `encoding ${median(made).toFixed(1)} ms)`);
  // the frame age is measured and reported, not asserted (a test never asserts timing: this
  // machine's load is not the code's); the check is that it is measured and the stream is live
  // (a frame a second old would be a stuck or queueing pipeline, not a slow machine)
  const ages = await page.evaluate(() => window.ulna.frameAge);
  const ageMedian = median(ages);
  check('camera frame age at display: measured, the stream live (median under 1 s)', ages.length > 20 && ageMedian > 0 && ageMedian < 1000,
        `median ${ageMedian.toFixed(1)} ms over ${ages.length} frames (the issue's bound, 150 ms on a 2-core machine: ` +
        `${ageMedian <= 150 ? 'met' : 'NOT met'} here)`);

  // hand tracking: the runtime's tracked hands instead of the controllers. Each hand is placed so
  // that its wrist joint is where its controller's grip was (a straight wrist: the grip's frame is
  // the wrist joint's, +Z up the forearm, +Y the back of the hand), so the hands alone hold the
  // arms where they were; then a pinch of the right hand closes the robot's right hand
  const handStart = await page.evaluate(async () => {
    const d = window.__xr;
    const grips = { right: window.ulna.lastInput.right, left: window.ulna.lastInput.left };
    d.primaryInputMode = 'hand';
    const sent = () => window.ulna.lastInput && window.ulna.lastInput.hands && window.ulna.lastInput.hands.right && window.ulna.lastInput.hands.left;
    for (let k = 0; k < 100 && !sent(); ++k) await new Promise(r => setTimeout(r, 20));
    if (!sent()) return null;
    const M = (p, q) => {  // a pose as a DOMMatrix
      const [x, y, z, w] = q;
      return new DOMMatrix([1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w), 0,
                            2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w), 0,
                            2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y), 0, p[0], p[1], p[2], 1]);
    };
    const quat = m => {  // a rotation matrix's quaternion (x, y, z, w)
      const t = m.m11 + m.m22 + m.m33;
      if (t > 0) { const s = 0.5 / Math.sqrt(t + 1); return [(m.m23 - m.m32) * s, (m.m31 - m.m13) * s, (m.m12 - m.m21) * s, 0.25 / s]; }
      if (m.m11 > m.m22 && m.m11 > m.m33) { const s = 2 * Math.sqrt(1 + m.m11 - m.m22 - m.m33); return [0.25 * s, (m.m21 + m.m12) / s, (m.m31 + m.m13) / s, (m.m23 - m.m32) / s]; }
      if (m.m22 > m.m33) { const s = 2 * Math.sqrt(1 + m.m22 - m.m11 - m.m33); return [(m.m21 + m.m12) / s, 0.25 * s, (m.m32 + m.m23) / s, (m.m31 - m.m13) / s]; }
      const s = 2 * Math.sqrt(1 + m.m33 - m.m11 - m.m22); return [(m.m31 + m.m13) / s, (m.m32 + m.m23) / s, 0.25 * s, (m.m12 - m.m21) / s];
    };
    for (const side of ['right', 'left']) {
      const h = d.hands[side], j = window.ulna.lastInput.hands[side];
      const H = M([h.position.x, h.position.y, h.position.z], [h.quaternion.x, h.quaternion.y, h.quaternion.z, h.quaternion.w]);
      const W = M(j.slice(0, 3), j.slice(3, 7));
      const offset = H.inverse().multiply(W);  // the wrist joint in the hand's own transform
      const want = M(grips[side].p, grips[side].q).multiply(offset.inverse());
      h.position.set(want.m41, want.m42, want.m43);
      const q = quat(want);
      h.quaternion.set(q[0], q[1], q[2], q[3]);
    }
    return performance.now();
  });
  check('the page sends both tracked hands (25 joints each)', handStart !== null, handStart !== null ? '175 numbers a hand' : 'no hands sent');
  await page.waitForTimeout(1500);  // relaxed hands (the HUD prompts the first calibration pose: take it)
  const relaxed = await page.evaluate(() => window.ulna.lastInput.hands.right);
  const prompt = await page.evaluate(() => window.ulna.handPrompt);
  await page.evaluate(() => window.__xr.hands.right.updatePinchValue(1));
  await page.waitForTimeout(2000);  // pinching: the robot's hand closes and settles
  const pinched = await page.evaluate(() => window.ulna.lastInput.hands.right);
  await page.evaluate(() => window.__xr.hands.right.updatePinchValue(0));
  await page.waitForTimeout(300);
  // the input stops (the session ends): the arms hold, then stop safely
  await page.evaluate(() => window.__xr.activeSession.end());
  const held = await page.waitForFunction(() => {
    const s = window.ulna.lastModes;
    return s && s.every(m => m === 'holding' || m === 'safe_stop');
  }, null, { timeout: 5000 }).then(() => true).catch(() => false);
  const modes = await page.evaluate(() => window.ulna.lastModes);
  check('a stopped input stream holds the arms (then stops them safely)', held, `modes ${modes}`);
  // a page without the token: read-only, and it never asks for A (last: a second page puts the
  // first in the background, where its XR frames stop)
  const viewer = await browser.newPage({ viewport: { width: 320, height: 180 } });
  await viewer.addInitScript({ path: iwerPath });
  await viewer.addInitScript(() => { new IWER.XRDevice(IWER.metaQuest3).installRuntime({ forceInstall: true }); });
  await viewer.goto(url.replace(/#.*/, ''));
  await viewer.waitForFunction(() => window.ulna && window.ulna.messages > 3, null, { timeout: 20000 });
  const hudViewer = await viewer.evaluate(() => window.ulna.hudText());
  check('a page without the token says it is read-only, without "press A"',
        hudViewer.some(l => l.startsWith('read-only')) && !hudViewer.some(l => l.includes('press A')), hudViewer.join(' | '));
  await viewer.close();
  check('no console errors', errors.length === 0, errors.length ? errors.join(' | ') : 'none');

  // no --duration: the run goes on until the operator ends it, here with the page's "end session"
  const exited = new Promise(resolve => { run.on('exit', c => resolve(c)); setTimeout(() => resolve('still running'), 40000); });
  const ended = await page.evaluate(() => window.ulna.sendCommand('end_session'));
  // the run's report, once it ends
  const code = await exited;
  const r = existsSync(report) ? JSON.parse(readFileSync(report, 'utf8')) : {};
  const xr = r.xr || {};
  check('the run ended by the page\'s "end session" and wrote its report', ended && code === 0 && !!r.xr && r.ended === 'operator_ended',
        `exit ${code}, ended ${r.ended}`);
  check('the read-only WebSocket\'s messages were not input', xr.read_only_messages >= 1 && xr.calibrations === 1,
        `${xr.read_only_messages} read-only messages, ${xr.calibrations} calibration (the A button's)`);
  check('the second page\'s messages were refused, the clutch pressed twice, control released on leaving VR',
        xr.other_sessions >= 5 && xr.takeovers === 0 && xr.clutch_presses === 2 && xr.releases >= 1 && xr.calibration_refusals === 0,
        `${xr.other_sessions} refused, ${xr.takeovers} take-overs, ${xr.clutch_presses} clutch presses, ${xr.releases} releases`);
  check('the headset drove both arms (samples from both controllers, then the hands)', (r.input?.samples ?? 0) > 500 && xr.frames > 300,
        `${r.input?.samples} tracker samples from ${xr.frames} XR frames, ${xr.rejected} rejected`);
  // the elbows: the robot's (its elbow joint) against the retargeted target's, from the reach's
  // start (the engagement's first seconds are the robot coming from its start pose)
  const rms = rows => {
    if (!rows || rows.length < 2) return { rms: NaN, n: 0 };
    const t0 = rows[0][0] + reachStart;
    const used = rows.filter(r => r[0] >= t0);
    const sq = used.reduce((a, [, p, q]) => a + (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2, 0);
    return { rms: Math.sqrt(sq / Math.max(1, used.length)), n: used.length };
  };
  const e = xr.elbows || {};
  const er = rms(e.right?.t_target_actual), el = rms(e.left?.t_target_actual);
  // where the reach holds (1 s at its top), the elbows are where the targets put them; through
  // the motion they lag: the emulated headset's frames come 30 ms apart and often more than
  // 50 ms (each such gap a counted stale hold, which freezes the target), so the bound on the
  // whole reach is a lag's, a third of the elbow's 0.16 m travel
  const settled = rows => {
    if (!rows || rows.length < 2) return NaN;
    const top = Math.max(...rows.map(r => r[1][0]));
    const held = rows.filter(r => r[1][0] >= top - 0.002);
    const [, p, q] = held[held.length - 1];
    return Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
  };
  const sr = settled(e.right?.t_target_actual), sl = settled(e.left?.t_target_actual);
  check('the elbows reached the retargeted targets where the reach held (<= 1.5 cm)', sr <= 0.015 && sl <= 0.015,
        `right ${(1000 * sr).toFixed(1)} mm, left ${(1000 * sl).toFixed(1)} mm`);
  check('... and followed them through the reach (RMS <= 5.5 cm)', er.n > 20 && el.n > 20 && er.rms <= 0.055 && el.rms <= 0.055,
        `right ${(1000 * er.rms).toFixed(1)} mm over ${er.n} samples, left ${(1000 * el.rms).toFixed(1)} mm over ${el.n}; ` +
        `${r.input?.stale_holds} stale holds`);
  const jr = r.tracking?.joint_rms_rad;
  check('the report has the joint tracking error', Number.isFinite(jr), `joint RMS ${jr?.toFixed(4)} rad (avoidance: ${r.avoidance?.slowed_cycles} slowed cycles, ${r.avoidance?.stopped_cycles} stopped)`);
  // the pinch: the index PIP's flexion, computed here from the joint positions the page sent (the
  // angle between the proximal and the intermediate phalanx: independent of ulna's frames and
  // decomposition), is what the robot's index PIP was commanded, and the robot's followed it
  const pip = j => {
    const p = k => j.slice(7 * k, 7 * k + 3);
    const a = p(7).map((v, i) => v - p(6)[i]), b = p(8).map((v, i) => v - p(7)[i]);
    const dot = a.reduce((s, v, i) => s + v * b[i], 0);
    return Math.acos(Math.max(-1, Math.min(1, dot / Math.hypot(...a) / Math.hypot(...b))));
  };
  const hr = xr.hands?.right || {};
  const slot = (xr.hands?.slots || []).indexOf('index_pip');
  const rowsR = hr.t_target_actual || [];
  // the pinch held: the rows (10 Hz) whose commanded PIP is at its highest; the last of them, after
  // at least half a second of it, the robot's settled
  const top = slot >= 0 && rowsR.length ? Math.max(...rowsR.map(r => r[1][slot])) : NaN;
  const pinchRows = rowsR.filter(r => r[1][slot] >= top - 0.02);
  const last = pinchRows.length >= 5 ? pinchRows[pinchRows.length - 1] : null;
  const firstRow = rowsR.length ? rowsR[0] : null;
  check('the tracked hands drove the arms and the hands (the glove)', hr.frames > 50 && hr.arm_samples > 50 && (xr.hands?.left?.frames ?? 0) > 50,
        `right ${hr.frames} hand frames, ${hr.arm_samples} arm samples from the hand alone; left ${xr.hands?.left?.frames}`);
  const want = pip(pinched), before = pip(relaxed);
  check('a pinch closes the robot\'s hand: the index PIP commanded as the hand\'s (within 0.05 rad) and followed (within 0.1 rad)',
        last && slot >= 0 && Math.abs(last[1][slot] - want) <= 0.05 && Math.abs(last[2][slot] - last[1][slot]) <= 0.1 && want - before > 0.3,
        last ? `the hand's PIP ${before.toFixed(3)} rad relaxed, ${want.toFixed(3)} pinched; commanded ${last[1][slot].toFixed(3)}, ` +
               `the robot's ${last[2][slot].toFixed(3)} (first hand sample: ${firstRow ? firstRow[2][slot].toFixed(3) : '–'})` : 'no hand rows');
  // the neck: where the head turn held, the robot's neck was commanded the headset's turn (yaw
  // 0.5 rad left, pitch 0.25 rad down: the scripted angles) and its joints reached it
  const neck = r.neck || {};
  const neckRows = neck.t_target_actual || [];
  const yawTop = neckRows.length ? Math.max(...neckRows.map(row => row[1][0])) : NaN;
  const turned = neckRows.filter(row => row[1][0] >= yawTop - 0.005);
  const lastTurned = turned.length >= 5 ? turned[turned.length - 1] : null;
  check('the robot\'s neck follows the headset: commanded its turn (within 0.01 rad) and reached it (within 0.02 rad)',
        lastTurned && JSON.stringify(neck.joints) === '["neck_yaw","neck_pitch"]' && Math.abs(lastTurned[1][0] - kYaw) <= 0.01 &&
        Math.abs(lastTurned[1][1] - kNod) <= 0.01 && Math.abs(lastTurned[2][0] - lastTurned[1][0]) <= 0.02 &&
        Math.abs(lastTurned[2][1] - lastTurned[1][1]) <= 0.02 && neck.head_rejected === 0,
        lastTurned ? `commanded yaw ${lastTurned[1][0].toFixed(3)}, pitch ${lastTurned[1][1].toFixed(3)} rad; the robot's ` +
                     `${lastTurned[2][0].toFixed(3)}, ${lastTurned[2][1].toFixed(3)}; ${neck.head_samples} head samples, ` +
                     `${neck.head_rejected} rejected, RMS ${neck.rms_rad?.toFixed(4)} rad` : `no neck rows (${JSON.stringify(neck).slice(0, 200)})`);
  // the glove calibration's poses (--record-hands): the HUD prompted the layout's first pose, and
  // the hands held in it (here pinching) were written as ulna glove calibrate reads them: their
  // index PIP is the angle this test computes from the joints the page sent
  const lines = existsSync(handPosesFile) ? readFileSync(handPosesFile, 'utf8').trim().split('\n').filter(Boolean).map(l => JSON.parse(l)) : [];
  const pipRaw = 2 + slot;  // the raw values: wrist pitch, wrist yaw, then the hand slots
  const heldPose = lines.filter(l => l.side === 'right' && l.pose === prompt?.pose);
  const heldPip = heldPose.length ? heldPose[heldPose.length - 1].glove_raw[pipRaw] : NaN;
  check('the HUD prompts the glove calibration\'s poses and the held hands are recorded for ulna glove calibrate',
        prompt && !prompt.done && prompt.index === 0 && heldPose.length >= 10 && lines.every(l => l.glove_raw.length === 22) &&
        Math.abs(heldPip - want) <= 0.01 && xr.hand_poses?.samples === lines.length && xr.hand_poses?.unknown_poses === 0,
        `prompt "${prompt?.pose}" (1/${prompt?.count}); ${lines.length} lines, ${heldPose.length} of the right hand in it; its index PIP ` +
        `${heldPip.toFixed(3)} rad (the page's joints: ${want.toFixed(3)})`);
  // --record: the headset's samples as a session file; replayed headless, the controller takes
  // the same samples and the arms do the same
  const replayReport = join(artifacts, 'xr_replay_report.json');
  const replay = spawnSync(ulna, ['run', '--headless', '--model', scene, '--session', sessionFile, '--quiet',
                                  '--report', replayReport], { encoding: 'utf8', timeout: 120000 });
  const rr = replay.status === 0 && existsSync(replayReport) ? JSON.parse(readFileSync(replayReport, 'utf8')) : {};
  check('the recorded session replays: the same tracker samples taken, the same rejected (the switch to the hands\' jumps)',
        replay.status === 0 && rr.input?.samples === r.input?.samples && rr.input?.rejected === r.input?.rejected &&
        rr.input?.glove_rejected === r.input?.glove_rejected,
        `${rr.input?.samples} tracker samples replayed of ${r.input?.samples}, ${rr.input?.rejected} and ${rr.input?.glove_rejected} ` +
        `rejected (live ${r.input?.rejected}, ${r.input?.glove_rejected}); joint RMS ${rr.tracking?.joint_rms_rad?.toFixed(4)} rad ` +
        `(live ${r.tracking?.joint_rms_rad?.toFixed(4)})${replay.status !== 0 ? `; exit ${replay.status}: ${(replay.stderr || '').slice(-300)}` : ''}`);
  const lat = xr.input_to_command_ms || {};
  check('XR input to joint command: measured for every tracker sample the controller took (reported, not asserted)',
        lat.samples === r.input?.samples && lat.p99 > 0 && xr.latency_unmeasured === 0 && xr.samples_superseded >= 0,
        `median ${lat.median?.toFixed(2)} ms, p99 ${lat.p99?.toFixed(2)} ms over ${lat.samples} samples of ${r.input?.samples} taken, ` +
        `${xr.samples_superseded} superseded in a stalled cycle (the issue's bound, ` +
        `20 ms p99 on loopback: ${lat.p99 <= 20 ? 'met' : 'NOT met'} here)`);
} finally {
  await browser.close();
  run.kill('SIGTERM');
}
const failed = results.filter(r => !r.ok).length;
console.log(`${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
