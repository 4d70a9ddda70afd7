// ulna's operator station in a headset (docs/xr.md), three.js's WebXR:
//  - an immersive-vr session in which each eye sees the robot's camera of its side: the stereo
//    stream's JPEG (left | right) on two head-locked quads, the left one on layer 1 (three.js's
//    left eye) and the right one on layer 2, each at the camera's field of view and its image's
//    aspect, the texture made anew whenever the frame's size changes;
//  - a heads-up display, its text from web/xr_status.js (hudLines): the modes and what a stopped
//    arm waits for, who holds control, the calibration, the clutch and the stop, the latencies;
//    laid out by measuring the lines so that none is cut;
//  - every XR frame the headset's pose and each controller's grip pose go to ulna on the
//    WebSocket, opened with the control token (/xr#token=...): the controllers on the forearms
//    are the trackers; A or X calibrates (arms hanging, palms backward; once calibrated a second
//    press within 3 s re-calibrates), B or Y is the clutch, a thumbstick pressed the stop (held
//    2 s: the session's end; docs/xr.md, "The buttons"); the tracked hands'
//    25 joints are the gloves; the headset's pose is the torso reference and a neck's target;
//  - a calibration taken is shown: the arms it took (shoulder, elbow, tracker per side) drawn over
//    the operator's own arms in the scene's world (the local-floor space) for 5 s of the session's
//    frames, and again on a grip press (docs/xr.md, "The calibration, shown");
//  - with ulna run --record-hands, the glove calibration's poses prompted on the HUD;
//  - without WebXR, the instructions say so.
import * as THREE from 'three';
import { hudLines } from './xr_status.js';

const statusEl = document.getElementById('status');
const enterBtn = document.getElementById('enter');
const missing = document.getElementById('missing');
const params = new URLSearchParams(location.hash.slice(1));
const token = params.get('token') || new URLSearchParams(location.search).get('token') || '';
// the XR framebuffer's scale (1 = the headset's own resolution): the robot's cameras are 640 x 480
// an eye, so half the headset's resolution already shows every pixel; #scale=1 for more
const framebufferScale = Math.min(1, Math.max(0.1, Number(params.get('scale')) || 0.5));
// the page's name for itself in every message ("page"): the state says which page holds control
const pageId = Math.random().toString(36).slice(2, 10).replace(/[^a-z0-9]/g, '') || 'page';
window.ulna = { messages: 0, frames: 0, sent: 0, inSession: false, frameAge: [], calibrated: false, errors: 0, eyes: null,
                hasToken: !!token, pageId };

// --- the scene: two head-locked quads, one per eye; the HUD on both ---
const renderer = new THREE.WebGLRenderer({ antialias: false });
renderer.setPixelRatio(1);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.xr.enabled = true;
renderer.xr.setFramebufferScaleFactor(framebufferScale);
renderer.xr.setReferenceSpaceType('local-floor');
document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x101214);
const camera = new THREE.PerspectiveCamera(70, window.innerWidth / window.innerHeight, 0.05, 50);
scene.add(camera);

// the stereo stream's frames are drawn on this canvas (left | right, each eye's image w x h); its
// texture is made anew whenever the frame's size changes: three.js allocates a texture's storage
// on its first upload and later uploads only rewrite it, so a texture kept across a size change
// would show a corner of the new frame (docs/xr.md, "What each eye sees")
const stereoCanvas = document.createElement('canvas');
let stereoTex = null;  // none before the first frame: the quads are hidden until then
const eyeDistance = 2.0;  // [m] the quads' distance: far enough to converge comfortably
const eyes = [];
function makeEye(side) {  // side 0 the image's left half, layer 1; side 1 its right half, layer 2
  const geo = new THREE.PlaneGeometry(1, 1);
  const uv = geo.attributes.uv;  // one texture for both eyes (one upload a frame): each quad its half
  for (let i = 0; i < uv.count; ++i) uv.setX(i, 0.5 * side + 0.5 * uv.getX(i));
  const mesh = new THREE.Mesh(geo, new THREE.MeshBasicMaterial({ toneMapped: false }));
  mesh.position.set(0, 0, -eyeDistance);
  mesh.layers.set(side + 1);
  mesh.visible = false;
  camera.add(mesh);
  eyes.push({ mesh, u: [Math.min(...uv.array.filter((_, k) => k % 2 === 0)), Math.max(...uv.array.filter((_, k) => k % 2 === 0))] });
}
makeEye(0);
makeEye(1);
camera.layers.enable(1);  // the page's own (non-XR) view shows the left eye's
const eyeFov = { fovyDeg: 60, aspect: 4 / 3 };  // the robot camera's vertical field of view; an eye's image's w / h
function fitEyes() {  // the quad subtends the robot camera's field of view, at its image's aspect
  const h = 2 * eyeDistance * Math.tan((eyeFov.fovyDeg * Math.PI) / 360);
  for (const e of eyes) e.mesh.scale.set(h * eyeFov.aspect, h, 1);
}
fitEyes();
function resizeStereo(width, height) {  // a frame of a new size [px]: its own texture, the quads its aspect
  stereoCanvas.width = width;
  stereoCanvas.height = height;
  if (stereoTex) stereoTex.dispose();
  stereoTex = new THREE.CanvasTexture(stereoCanvas);
  stereoTex.colorSpace = THREE.SRGBColorSpace;
  for (const e of eyes) {
    e.mesh.material.map = stereoTex;
    e.mesh.material.needsUpdate = true;
    e.mesh.visible = true;
  }
  eyeFov.aspect = width / 2 / height;
  fitEyes();
}

const hudCanvas = document.createElement('canvas');
hudCanvas.width = 512;
hudCanvas.height = 256;  // ten lines
const hudTex = new THREE.CanvasTexture(hudCanvas);
const hud = new THREE.Mesh(new THREE.PlaneGeometry(0.5, 0.25), new THREE.MeshBasicMaterial({ map: hudTex, transparent: true, depthTest: false }));
hud.position.set(0, -0.32, -1.0);
hud.renderOrder = 10;
camera.add(hud);
let lastState = null;
const HUD_COLOURS = { ok: '#e6e6e6', warn: '#ffca28', error: '#ff6e6e' };
// the HUD's lines laid out on a w x h canvas [px]: the largest font (22 px at most) at which
// every line, wrapped at its spaces where it is too wide, fits the canvas inside a margin, each
// line measured (measureText); returns { font, placed: [{ text, level, font, x, y }], lines } (y:
// the baseline). Never cut: the font shrinks until all fits, down to 2 px (a canvas too small for
// that gets the lines at 1 px, unwrapped) (docs/xr.md, "The HUD")
function layoutHud(ctx, lines, width, height) {
  const margin = Math.max(2, Math.round(Math.min(width, height) * 0.04));
  const maxW = width - 2 * margin, maxH = height - 2 * margin;
  const wrap = (text, font) => {  // the line split at spaces into pieces each at most maxW wide
    ctx.font = font;
    const out = [];
    let cur = '';
    for (const word of text.split(/ +/)) {
      const next = cur ? `${cur} ${word}` : word;
      if (cur && ctx.measureText(next).width > maxW) { out.push(cur); cur = word; } else cur = next;
    }
    out.push(cur);
    return out;
  };
  let size = Math.min(22, Math.floor(maxH / (1.3 * Math.max(1, lines.length))));
  for (; size > 1; --size) {
    const font = `${size}px sans-serif`, lineH = Math.ceil(size * 1.3);
    const rows = lines.flatMap(l => wrap(l.text, font).map(text => ({ text, level: l.level })));
    ctx.font = font;
    const wide = rows.some(r => ctx.measureText(r.text).width > maxW);
    if (wide || rows.length * lineH > maxH) continue;
    const top = margin + (maxH - rows.length * lineH) / 2;  // the block centred vertically
    const placed = rows.map((r, k) => ({ ...r, font, x: margin, y: Math.round(top + k * lineH + size) }));
    return { font, placed, lines, width, height };
  }
  const font = '1px sans-serif';
  return { font, placed: lines.map((l, k) => ({ ...l, font, x: margin, y: margin + k + 1 })), lines, width, height };
}
function drawHud() {
  const c = hudCanvas.getContext('2d');
  c.clearRect(0, 0, hudCanvas.width, hudCanvas.height);
  c.fillStyle = 'rgba(16,18,22,0.75)';
  c.fillRect(0, 0, hudCanvas.width, hudCanvas.height);
  const layout = layoutHud(c, hudLines(lastState, window.ulna), hudCanvas.width, hudCanvas.height);
  for (const p of layout.placed) {
    c.font = p.font;
    c.fillStyle = HUD_COLOURS[p.level] || HUD_COLOURS.ok;
    c.fillText(p.text, p.x, p.y);
  }
  window.ulna.hud = layout;  // for tests: what was drawn where
  hudTex.needsUpdate = true;
}
// for tests: the layout at any canvas size, and the HUD's lines now
window.ulna.layoutHud = layoutHud;
window.ulna.hudLines = () => hudLines(lastState, window.ulna);
window.ulna.hudText = () => hudLines(lastState, window.ulna).map(l => l.text);  // for tests: the HUD's lines now

// --- the calibration, shown (docs/xr.md, "The calibration, shown"): the arms a calibration took
// (the state's xr.calibration.arms_xr: per side the shoulder, the elbow and the tracker [m], in
// the page's local-floor reference space, which is this scene's world) as spheres joined by
// lines, over the operator's own arms. Drawn for OVERLAY_S of the session's frames (a headset
// taken off draws none and uses none up) after each new calibration (its t_page changed) and
// again on a grip press; only on the page that holds control (another page's floor is not this
// one's); a refused calibration takes nothing, so nothing new is drawn ---
const OVERLAY_S = 5;  // [s] of XR frames
const OVERLAY_MAX_STEP_S = 0.25;  // [s] a longer gap between XR frames counts as this much
const OVERLAY_POINTS = ['shoulder', 'elbow', 'tracker'];
const OVERLAY_COLOURS = { right: 0xffa726, left: 0x4fc3f7 };
const OVERLAY_RADII = { shoulder: 0.035, elbow: 0.03, tracker: 0.025 };  // [m]
const overlay = { group: null, remaining: 0, tPage: undefined, arms: null, shows: 0, gripDown: false, fresh: false,
                  shownAt: 0, lasted: 0 };  // shownAt [ms, performance.now()]; lasted [s]: the last one's time on screen
function clearOverlay() {
  if (!overlay.group) return;
  overlay.group.traverse(o => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) o.material.dispose();
  });
  scene.remove(overlay.group);
  overlay.group = null;
  overlay.lasted = (performance.now() - overlay.shownAt) / 1000;
  overlay.remaining = 0;
}
function showOverlay(arms) {  // arms: { right, left: { shoulder, elbow, tracker: [x, y, z] } }
  clearOverlay();
  const group = new THREE.Group();
  group.name = 'calibration';
  for (const side of ['right', 'left']) {
    const a = arms[side];
    if (!a || !OVERLAY_POINTS.every(k => Array.isArray(a[k]) && a[k].length === 3 && a[k].every(Number.isFinite))) continue;
    const look = { color: OVERLAY_COLOURS[side], depthTest: false, transparent: true, opacity: 0.9 };  // over the eyes' quads
    const pts = OVERLAY_POINTS.map(k => new THREE.Vector3(...a[k]));
    const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial(look));
    line.name = `${side}_arm`;
    line.renderOrder = 5;
    group.add(line);
    OVERLAY_POINTS.forEach((k, i) => {
      const ball = new THREE.Mesh(new THREE.SphereGeometry(OVERLAY_RADII[k], 16, 12), new THREE.MeshBasicMaterial(look));
      ball.name = `${side}_${k}`;
      ball.position.copy(pts[i]);
      ball.renderOrder = 5;
      group.add(ball);
    });
  }
  scene.add(group);
  overlay.group = group;
  overlay.remaining = OVERLAY_S;
  overlay.fresh = true;  // the XR frame that first draws it counts from then, not from the frame before
  overlay.shownAt = performance.now();
  overlay.shows++;
}
function holdsControl(xr) {  // as the HUD's rule (web/xr_status.js): this page's own operator lines
  return !!token && (!xr.control || (xr.control.holder && xr.control.holder.page === pageId));
}
function onCalibration(xr) {  // each state: a new calibration is drawn
  const cal = xr.calibration || {};
  const mine = holdsControl(xr);
  const t = cal.calibrated && cal.arms_xr ? cal.t_page : null;
  // the first state after loading: a calibration taken before is drawn only if just taken
  const isNew = overlay.tPage === undefined ? t !== null && Date.now() / 1000 - t < OVERLAY_S : t !== null && t !== overlay.tPage;
  overlay.tPage = t;
  overlay.arms = mine && t !== null ? cal.arms_xr : null;
  if (!overlay.arms) clearOverlay();  // not calibrated (a new run), or another page's
  else if (isNew) showOverlay(overlay.arms);
}
function tickOverlay(dt, grip) {  // each XR frame: dt [s] since the last, whether a grip is pressed
  if (grip && !overlay.gripDown && overlay.arms) showOverlay(overlay.arms);
  overlay.gripDown = grip;
  if (!overlay.group) return;
  if (overlay.fresh) {
    overlay.fresh = false;
    return;
  }
  overlay.remaining -= Math.min(Math.max(0, dt), OVERLAY_MAX_STEP_S);
  if (overlay.remaining <= 0) clearOverlay();
}
// for tests: what is drawn, read from the scene (world positions)
window.ulna.calibrationOverlay = () => {
  const g = overlay.group;
  const out = { shown: !!g, inScene: !!g && g.parent === scene, remaining_s: overlay.remaining, shows: overlay.shows, duration_s: OVERLAY_S,
                lasted_s: overlay.lasted, points: {}, lines: {}, objects: 0 };
  scene.traverse(o => { if (/^(calibration|(right|left)_(arm|shoulder|elbow|tracker))$/.test(o.name)) out.objects++; });  // the group included
  if (!g) return out;
  g.updateMatrixWorld(true);
  for (const o of g.children) {
    const [side, kind] = o.name.split('_');
    if (o.isMesh) (out.points[side] = out.points[side] || {})[kind] = o.getWorldPosition(new THREE.Vector3()).toArray();
    if (o.isLine) {
      const p = o.geometry.attributes.position, v = new THREE.Vector3();
      out.lines[side] = Array.from({ length: p.count }, (_, i) => v.fromBufferAttribute(p, i).applyMatrix4(o.matrixWorld).toArray());
    }
  }
  return out;
};

// --- the stream: states (JSON) and stereo frames (JPEG with the render time in a comment) ---
let socket = null;
// "ulna t=<s> ms=<made>" in the JPEG's first comment segment (FF FE): when its render began
// (epoch seconds) and how long rendering and encoding took [ms]; NaN where absent
function stamp(bytes) {
  if (bytes.length < 6 || bytes[0] !== 0xff || bytes[1] !== 0xd8 || bytes[2] !== 0xff || bytes[3] !== 0xfe) return { t: NaN, made: NaN };
  const len = (bytes[4] << 8) | bytes[5];
  const text = new TextDecoder().decode(bytes.subarray(6, 4 + len));
  const m = /^ulna t=([0-9.]+)(?: ms=([0-9.]+))?$/.exec(text);
  return m ? { t: Number(m[1]), made: m[2] ? Number(m[2]) : NaN } : { t: NaN, made: NaN };
}
const keep = (name, v) => {  // the last 2000 of a measurement, for the HUD and the tests
  const a = window.ulna[name] = window.ulna[name] || [];
  a.push(v);
  if (a.length > 2000) a.shift();
};
let pendingFrame = null;  // the newest frame waiting for the next XR frame (older ones dropped)
async function onFrame(buf) {
  window.ulna.frames++;
  const bytes = new Uint8Array(buf);
  const { t: rendered, made } = stamp(bytes);
  if (Number.isFinite(rendered)) keep('arrivalAge', performance.timeOrigin + performance.now() - 1000 * rendered);  // the server's and the network's share
  if (Number.isFinite(made)) keep('madeMs', made);  // of which rendering and encoding
  const bitmap = await createImageBitmap(new Blob([bytes], { type: 'image/jpeg' }));
  if (pendingFrame) pendingFrame.bitmap.close();
  pendingFrame = { bitmap, rendered };
}
function showPendingFrame() {  // called in the XR frame: the age is measured at display
  if (!pendingFrame) return;
  const { bitmap, rendered } = pendingFrame;
  pendingFrame = null;
  if (!stereoTex || stereoCanvas.width !== bitmap.width || stereoCanvas.height !== bitmap.height) resizeStereo(bitmap.width, bitmap.height);
  stereoCanvas.getContext('2d').drawImage(bitmap, 0, 0);
  bitmap.close();
  stereoTex.needsUpdate = true;
  if (Number.isFinite(rendered)) keep('frameAge', (performance.timeOrigin + performance.now()) - 1000 * rendered);
}
function connect() {
  const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
  const ws = new WebSocket(`${scheme}://${location.host}/ws${token ? `?token=${encodeURIComponent(token)}` : ''}`);
  ws.binaryType = 'arraybuffer';
  socket = ws;
  ws.onopen = () => { statusEl.textContent = token ? 'connected, with the control token' : 'connected, read-only: open this page with #token=… (printed by ulna)'; };
  ws.onmessage = e => {
    if (typeof e.data === 'string') {
      window.ulna.messages++;
      lastState = JSON.parse(e.data);
      window.ulna.calibrated = !!(lastState.xr && lastState.xr.calibrated);
      window.ulna.lastModes = lastState.modes;
      onCalibration(lastState.xr || {});
    } else {
      // frame pacing: the next frame is asked for as this one arrives, so that one is in the
      // network's and the browser's buffers at a time (a pushed stream queues there, and ages);
      // the first comes pushed, as to any viewer, and its arrival sends the first request
      ws.send('ulna:frame');
      onFrame(e.data).catch(err => { window.ulna.errors++; console.warn('frame', err); });
    }
  };
  ws.onclose = () => {
    statusEl.textContent = 'disconnected — reconnecting…';
    setTimeout(connect, 1000);
  };
}

// --- the input: the headset's pose, each controller's grip pose and each tracked hand's 25
// joints, every XR frame (at most 100 Hz) ---
let lastSent = 0;
let pinchCalibrate = false;  // a tracked hand's pinch before the calibration calibrates (no A/X on a hand)
const poseJson = t => ({ p: [t.position.x, t.position.y, t.position.z], q: [t.orientation.x, t.orientation.y, t.orientation.z, t.orientation.w] });
const JOINTS = ['wrist', 'thumb-metacarpal', 'thumb-phalanx-proximal', 'thumb-phalanx-distal', 'thumb-tip'];
for (const f of ['index', 'middle', 'ring', 'pinky']) {
  for (const j of ['metacarpal', 'phalanx-proximal', 'phalanx-intermediate', 'phalanx-distal', 'tip']) JOINTS.push(`${f}-finger-${j}`);
}
const r5 = v => Math.round(v * 1e5) / 1e5;  // 10 µm, 1e-5 of a quaternion: about 4 KB for two hands
function handJson(frame, hand, ref) {  // 175 numbers (x, y, z, qx, qy, qz, qw per joint), or null
  const out = new Array(175);
  for (let k = 0; k < 25; ++k) {
    const space = hand.get(JOINTS[k]);
    const pose = space && frame.getJointPose(space, ref);
    if (!pose) return null;  // a joint not tracked: the hand is not sent this frame
    const { position: p, orientation: q } = pose.transform;
    out.splice(7 * k, 7, r5(p.x), r5(p.y), r5(p.z), r5(q.x), r5(q.y), r5(q.z), r5(q.w));
  }
  return out;
}
// --- the glove calibration's poses (ulna run --record-hands: the state names them): once
// calibrated, while both hands are tracked, each pose in turn, 1.5 s to take it and 2 s held;
// the held frames carry its name, and ulna writes those hands for ulna glove calibrate. A hand
// lost restarts the pose. ---
const handPoses = { index: 0, since: null };
function handPose(now, bothHands) {
  const poses = lastState && lastState.xr && lastState.xr.hand_poses;
  if (!poses || !poses.length || !window.ulna.calibrated) return null;
  if (handPoses.index >= poses.length) {
    window.ulna.handPrompt = { done: true, count: poses.length };
    return null;
  }
  if (!bothHands) {  // the pose starts again when both hands are back
    handPoses.since = null;
    window.ulna.handPrompt = { index: handPoses.index, count: poses.length, pose: poses[handPoses.index], hold: false, done: false,
                               waiting: true };
    return null;
  }
  if (handPoses.since === null) handPoses.since = now;
  if (now - handPoses.since >= 3500) {
    handPoses.index++;
    handPoses.since = now;
    if (handPoses.index >= poses.length) return null;
  }
  const hold = now - handPoses.since >= 1500;
  window.ulna.handPrompt = { index: handPoses.index, count: poses.length, pose: poses[handPoses.index], hold, done: false };
  return hold ? poses[handPoses.index] : null;
}

function sendInput(frame) {
  const now = performance.now();
  if (!token || !socket || socket.readyState !== 1 || now - lastSent < 10 || socket.bufferedAmount > 65536) return;
  const ref = renderer.xr.getReferenceSpace();
  const viewer = frame.getViewerPose(ref);
  if (!viewer) return;
  const msg = { xr: 1, t: (performance.timeOrigin + now) / 1000, head: poseJson(viewer.transform) };
  let calibrate = false, clutch = false, stop = false;
  for (const src of frame.session.inputSources) {
    if (src.handedness !== 'right' && src.handedness !== 'left') continue;
    if (src.hand) {  // a tracked hand: the glove (and, with no controller on that forearm, the arm)
      const joints = handJson(frame, src.hand, ref);
      if (joints) (msg.hands = msg.hands || {})[src.handedness] = joints;
      continue;
    }
    if (!src.gripSpace) continue;
    const pose = frame.getPose(src.gripSpace, ref);
    if (pose) msg[src.handedness] = poseJson(pose.transform);
    // the xr-standard mapping: 3 the thumbstick pressed, 4 A (right) or X (left), 5 B or Y
    const pressed = k => !!(src.gamepad && src.gamepad.buttons[k] && src.gamepad.buttons[k].pressed);
    if (pressed(4)) calibrate = true;
    if (pressed(5)) clutch = true;
    if (pressed(3)) stop = true;
  }
  if (pinchCalibrate) {
    calibrate = true;
    pinchCalibrate = false;
  }
  if (calibrate) msg.calibrate = true;
  msg.clutch = clutch;  // held or not, every frame: ulna acts on each press
  msg.stop = stop;
  msg.page = pageId;
  const pose = handPose(now, !!(msg.hands && msg.hands.right && msg.hands.left));
  if (pose) msg.hand_pose = pose;
  socket.send(JSON.stringify(msg));
  window.ulna.lastInput = msg;  // for tests
  lastSent = now;
  window.ulna.sent++;
}

/// A command message (docs/xr.md): "release" (control given up) or "end_session".
function sendCommand(cmd) {
  if (!token || !socket || socket.readyState !== 1) return false;
  socket.send(JSON.stringify({ xr: 1, t: (performance.timeOrigin + performance.now()) / 1000, cmd, page: pageId }));
  return true;
}
window.ulna.sendCommand = sendCommand;  // for tests
const endBtn = document.getElementById('end');
if (endBtn) {
  endBtn.disabled = !token;
  endBtn.onclick = () => { if (sendCommand('end_session')) statusEl.textContent = 'session ended'; };
}

let hudAt = 0;
let lastLoop = 0;
let lastXrTime = null;  // [ms] the last XR frame's time (null outside a session)
function gripPressed(frame) {  // either controller's grip (the xr-standard mapping's button 1)
  return frame.session.inputSources.some(src => !src.hand && src.gamepad && src.gamepad.buttons[1] && src.gamepad.buttons[1].pressed);
}
renderer.setAnimationLoop((time, frame) => {
  const loopStart = performance.now();
  if (lastLoop) keep('frameGapMs', loopStart - lastLoop);  // the XR frames' interval
  lastLoop = loopStart;
  showPendingFrame();
  if (time - hudAt > 200) { drawHud(); hudAt = time; }  // 5 Hz: the HUD's upload is not every frame's
  window.ulna.xrFrames = (window.ulna.xrFrames || 0) + (frame ? 1 : 0);
  if (frame) {
    tickOverlay(lastXrTime === null ? 0 : (time - lastXrTime) / 1000, gripPressed(frame));
    lastXrTime = time;
    sendInput(frame);
  } else {
    lastXrTime = null;
  }
  window.ulna.overlayRemaining = overlay.group ? overlay.remaining : 0;  // for the HUD
  renderer.render(scene, camera);
  keep('loopMs', performance.now() - loopStart);  // the page's own work in an XR frame
});

// --- entering VR, or saying why not ---
async function main() {
  connect();
  try {
    const model = await (await fetch('/model.json')).json();
    const cam = (model.cameras || []).find(c => c.name === 'head_left');
    if (cam) {
      eyeFov.fovyDeg = cam.fovy_deg;
      fitEyes();
    }
  } catch (e) {
    console.warn('model.json', e);
  }
  const supported = navigator.xr && await navigator.xr.isSessionSupported('immersive-vr').catch(() => false);
  if (!supported) {
    missing.style.display = 'block';
    missing.innerHTML = window.isSecureContext
      ? 'This browser has no immersive VR (WebXR). Open this page in the headset\'s browser (Quest: the Meta Quest Browser).'
      : 'WebXR needs a secure context: open this page over HTTPS (ulna run --serve ADDR --tls) or on localhost.';
    return;
  }
  enterBtn.disabled = false;
  enterBtn.onclick = async () => {
    const session = await navigator.xr.requestSession('immersive-vr', { optionalFeatures: ['local-floor', 'hand-tracking'] });
    await renderer.xr.setSession(session);
    window.ulna.inSession = true;
    session.addEventListener('end', () => {
      window.ulna.inSession = false;
      sendCommand('release');  // leaving VR gives control up (another page may take it at once)
    });
    // hands alone have no A or X: a pinch while ulna has no calibration takes it (arms hanging,
    // palms back); once calibrated a pinch is only the robot hand's
    session.addEventListener('selectstart', e => {
      if (e.inputSource && e.inputSource.hand && !window.ulna.calibrated) pinchCalibrate = true;
    });
  };
}
main().catch(e => { statusEl.textContent = 'error: ' + e; console.error(e); });

// for tests: the two eyes' quads' pixels where they are drawn (read back from the textures)
window.ulna.eyePixels = () => {
  const c = stereoCanvas.getContext('2d');
  const w = stereoCanvas.width / 2, h = stereoCanvas.height;
  const L = c.getImageData(0, 0, w, h).data, R = c.getImageData(w, 0, w, h).data;
  let diff = 0, lit = 0;
  for (let i = 0; i < L.length; i += 4) {
    diff += Math.abs(L[i] - R[i]) + Math.abs(L[i + 1] - R[i + 1]) + Math.abs(L[i + 2] - R[i + 2]);
    lit += L[i] + L[i + 1] + L[i + 2];
  }
  const px = L.length / 4;  // per pixel, the sum over R, G, B [0, 765]
  return { layers: eyes.map(e => e.mesh.layers.mask), u: eyes.map(e => e.u), diff: diff / px, lit: lit / px };
};
