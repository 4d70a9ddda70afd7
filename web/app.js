// ulna's live view: the robot drawn from the model's own geoms (/model.json), its state
// streamed over /ws (JSON with the simulation time t, about 30 Hz), stereo frames as JPEG.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import uPlot from 'uplot';

const status = document.getElementById('status');
const container = document.getElementById('scene');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
container.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x30343c);
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 20);
camera.up.set(0, 0, 1);  // ulna's frames: Z up
camera.position.set(1.8, -1.2, 1.8);
const controls = new OrbitControls(camera, renderer.domElement);  // drag: orbit, wheel: zoom, right-drag: pan
controls.target.set(0.25, 0, 1.0);
controls.update();
scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.0);
sun.position.set(2, -1, 3);
scene.add(sun);

function resize() {
  const w = container.clientWidth, h = container.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);

const bodies = [];       // THREE.Group per MuJoCo body
const pairMaterials = {};
window.ulna = { messages: 0, frames: 0, lastT: -1, drawn: 0,
                cameraDistance: () => camera.position.distanceTo(controls.target) };  // (for the browser test)

// --- the headset page's URL as a QR code (docs/viewer.md, "The headset page's QR code"): only on
// a page opened with the control token (/#token=…, as ulna run --allow-control prints it), which
// is read from the URL's fragment (never sent to the server); without it the page shows no QR and
// no token, and does not load the QR library ---
const headsetToken = () => new URLSearchParams(location.hash.slice(1)).get('token') || '';
const LOOPBACK_HOST = /^(127\.\d+\.\d+\.\d+|localhost|\[::1\])$/;
function drawQr(canvas, qr) {  // the modules dark on light, a 4-module quiet zone; about 264 px square
  const n = qr.getModuleCount(), quiet = 4, cell = Math.max(3, Math.floor(264 / (n + 2 * quiet)));
  canvas.width = canvas.height = (n + 2 * quiet) * cell;
  const g = canvas.getContext('2d');
  g.fillStyle = '#fff';
  g.fillRect(0, 0, canvas.width, canvas.height);
  g.fillStyle = '#000';
  for (let r = 0; r < n; ++r) for (let c = 0; c < n; ++c) if (qr.isDark(r, c)) g.fillRect((c + quiet) * cell, (r + quiet) * cell, cell, cell);
  return n;
}
async function showHeadsetQr() {
  const box = document.getElementById('headset'), canvas = document.getElementById('headset-qr');
  const note = document.getElementById('headset-note');
  const token = headsetToken();
  window.ulna.headsetQr = null;
  if (!token) {  // nothing of a token, not even an empty canvas
    box.hidden = true;
    canvas.width = canvas.height = 0;
    note.textContent = '';
    return;
  }
  const url = `${location.origin}/xr#token=${encodeURIComponent(token)}`;
  const where = LOOPBACK_HOST.test(location.hostname)
    ? ' This page is on the loopback, which a headset cannot reach: serve on this machine\'s address (ulna run --serve ADDR --tls).' : '';
  box.hidden = false;
  try {
    const { default: qrcode } = await import('qrcode');
    if (headsetToken() !== token) return;  // the fragment changed meanwhile
    const qr = qrcode(0, 'M');
    qr.addData(url);
    qr.make();
    const modules = drawQr(canvas, qr);
    note.textContent = `Scan it with the headset: ${location.origin}/xr with this page's control token.${where}`;
    window.ulna.headsetQr = { url, modules };  // for the browser test
  } catch (e) {
    canvas.width = canvas.height = 0;
    note.textContent = `No QR code: the page's QR library (/qrcode.mjs) did not load (cd web && npm install, then build): ${e.message}`;
  }
}
window.addEventListener('hashchange', () => showHeadsetQr());
showHeadsetQr();

function geomMesh(g) {
  const color = new THREE.Color(g.rgba[0], g.rgba[1], g.rgba[2]);
  const mat = new THREE.MeshStandardMaterial({ color, transparent: g.rgba[3] < 1, opacity: g.rgba[3] });
  let geo;
  if (g.type === 'box') geo = new THREE.BoxGeometry(2 * g.size[0], 2 * g.size[1], 2 * g.size[2]);
  else if (g.type === 'sphere') geo = new THREE.SphereGeometry(g.size[0], 20, 14);
  else if (g.type === 'capsule') { geo = new THREE.CapsuleGeometry(g.size[0], 2 * g.size[1], 6, 14); geo.rotateX(Math.PI / 2); }
  else if (g.type === 'cylinder') { geo = new THREE.CylinderGeometry(g.size[0], g.size[0], 2 * g.size[1], 24); geo.rotateX(Math.PI / 2); }
  else if (g.type === 'plane') geo = new THREE.PlaneGeometry(2 * g.size[0], 2 * g.size[1]);
  else return null;
  const mesh = new THREE.Mesh(geo, mat);
  mesh.position.set(...g.pos);
  mesh.quaternion.set(g.quat[1], g.quat[2], g.quat[3], g.quat[0]);
  mesh.name = g.name;
  return mesh;
}

const ghosts = {};
function ghost(name, color) {
  const m = new THREE.Mesh(new THREE.SphereGeometry(0.02, 12, 8),
                           new THREE.MeshBasicMaterial({ color, transparent: true, opacity: 0.6 }));
  scene.add(m);
  ghosts[name] = m;
  return m;
}
const ghostLines = {};
function ghostLine(name, color) {
  const geo = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]);
  const line = new THREE.Line(geo, new THREE.LineBasicMaterial({ color, transparent: true, opacity: 0.7 }));
  scene.add(line);
  ghostLines[name] = line;
}
for (const s of ['right', 'left']) {
  ghost(s + '_tracker', 0x66ff66); ghost(s + '_elbow', 0x66ccff); ghostLine(s + '_forearm', 0x66ff66);
}
const witness = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ vertexColors: true }));
scene.add(witness);

// Live plots (uPlot): the last 300 states (about 7.5 s of the run's time), time on x in s.
const history = { t: [], d: [[], [], [], []], target: [], actual: [], cycle: [], avoiding: [] };
// avoidance episodes (either arm slowed or stopped) shaded on every plot
const shade = { hooks: { drawClear: [u => {
  const c = u.ctx, t = history.t, a = history.avoiding;
  c.save(); c.fillStyle = 'rgba(255,179,71,0.25)';
  for (let i = 0; i < t.length; ++i) {
    if (!a[i]) continue;
    let j = i;
    while (j + 1 < t.length && a[j + 1]) ++j;
    const x0 = u.valToPos(t[Math.max(0, i - 1)], 'x', true), x1 = u.valToPos(t[j], 'x', true);
    c.fillRect(x0, u.bbox.top, Math.max(1, x1 - x0), u.bbox.height);
    i = j;
  }
  c.restore();
}] } };
// A linear axis's ticks, bounded: uPlot 1.6's own loop (val += incr, rounded) never ends when the
// rounding gives val back, and then grows its array until "RangeError: Invalid array length" (seen
// once in CI, on this page's x axis). Here at most 100 ticks, each scaleMin' + i incr; the inputs
// that would have looped are said once on the console (a warning).
let splitsWarned = false;
function boundedSplits(u, axisIdx, scaleMin, scaleMax, incr) {
  const n = (scaleMax - scaleMin) / incr;
  if (!(incr > 0) || !Number.isFinite(scaleMin) || !Number.isFinite(scaleMax) || !(n >= 0) || n > 100) {
    if (!splitsWarned) { splitsWarned = true; console.warn('uPlot ticks skipped', { axisIdx, scaleMin, scaleMax, incr }); }
    return Number.isFinite(scaleMin) && Number.isFinite(scaleMax) ? [scaleMin, scaleMax] : [];
  }
  const first = Math.ceil(scaleMin / incr - 1e-9) * incr, out = [];
  for (let i = 0; i <= 100; ++i) {
    const v = Number((first + i * incr).toPrecision(12));
    if (v > scaleMax + 1e-9 * incr) break;
    out.push(Object.is(v, -0) ? 0 : v);
  }
  return out;
}
const axis = (label, log = false) => ({ label, stroke: '#bbb', grid: { stroke: '#33373f' }, ticks: { stroke: '#555' }, labelSize: 14,
                                        size: 44, ...(log ? {} : { splits: boundedSplits }) });
function chart(id, yLabel, series, yScale = {}) {
  const el = document.getElementById(id);
  return new uPlot({
    width: Math.max(300, el.clientWidth || 400), height: 170, legend: { show: true },
    scales: { x: { time: false }, y: yScale },
    axes: [axis('t [s]'), axis(yLabel, yScale.distr === 3)],
    series: [{ label: 't [s]', value: (u, v) => (v == null ? '–' : v.toFixed(2)) }, ...series],
    cursor: { drag: { x: false, y: false } }, plugins: [shade],
  }, [[], ...series.map(() => [])], el);
}
const thresholdSeries = (label, color) => ({ label, stroke: color, dash: [5, 4], width: 1, points: { show: false } });
const line = (label, color) => ({ label, stroke: color, width: 1.5, points: { show: false },
                                  value: (u, v) => (v == null ? '–' : v.toFixed(3)) });
let charts = null;
function makeCharts() {
  charts = {
    dist: chart('dist', 'm', [line('arm–arm', '#42a5f5'), line('arm–hand', '#66bb6a'), line('hand–hand', '#ef5350'),
                              line('body', '#ab47bc'), thresholdSeries('d_stop 0.01', '#c62828'),
                              thresholdSeries('d_slow 0.05', '#f9a825')], { range: [0, 0.3] }),
    joint: chart('joint', 'rad', [line('target', '#ffee58'), line('measured', '#42a5f5')]),
    cycle: chart('cycle', 'µs', [line('cycle', '#bcaaa4'), thresholdSeries('1 ms period', '#c62828')],
                 { distr: 3, range: [1, 2000] }),
  };
}
function plotHistory() {
  if (!charts) makeCharts();
  const n = history.t.length, c = v => new Array(n).fill(v);
  charts.dist.setData([history.t, ...history.d, c(0.01), c(0.05)]);
  charts.joint.setData([history.t, history.target, history.actual]);
  charts.cycle.setData([history.t, history.cycle.map(v => Math.max(v, 1)), c(1000)]);
}

// Text for innerHTML (a session's path and a model's object names are not markup).
const esc = v => String(v).replace(/[&<>"']/g, ch => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[ch]));

// The run is done (the server serves its last state on until Ctrl-C): say so, with its summary.
function showFinished(s) {
  const m = s.summary || {};
  const fmt = (v, d = 3) => (typeof v === 'number' ? v.toFixed(d) : '–');
  const rows = [
    ['scenario', m.scenario ?? '–'],
    ['simulated', `${fmt(m.duration_s, 2)} s`],
    ['self contacts', m.self_contacts ?? '–'],
    ['safe stops', m.safe_stops ?? '–'],
    ['tracking, joint RMS', `${fmt(m.tracking?.joint_rms_rad, 4)} rad`],
    ['wrist RMS', `${fmt((m.tracking?.wrist_pos_rms_m ?? NaN) * 1000, 1)} mm`],
  ];
  if (m.deadline_misses !== undefined && m.cycles) {
    const pct = 100 * m.deadline_misses / m.cycles;
    rows.push(['deadlines missed', `${m.deadline_misses} of ${m.cycles} (${pct.toFixed(1)} %)${pct > 1 ? ' — too many: the machine was busy' : ''}`]);
  }
  for (const [name, o] of Object.entries(m.objects || {})) {
    rows.push([name, o.held_s > 0 ? `lifted ${fmt(o.max_lift_m)} m, held ${fmt(o.held_s, 2)} s` : 'not held']);
  }
  const box = document.getElementById('finished');
  box.innerHTML = `<b>Run finished</b> at t = ${fmt(s.t, 2)} s — the last state is shown; ulna serves it until Ctrl-C.` +
    '<table>' + rows.map(([k, v]) => `<tr><td>${esc(k)}</td><td>${esc(v)}</td></tr>`).join('') + '</table>';
  box.style.display = 'block';
  window.ulna.finished = true;
}

// ulna episode view: a recorded episode, scrubbed from the bar (the server shows the step asked for)
let socket = null, scrubbing = false;
const send = msg => { if (socket && socket.readyState === 1) socket.send(JSON.stringify(msg)); };
function showEpisode(e) {
  const box = document.getElementById('episode'), bar = document.getElementById('ep-bar');
  if (box.style.display !== 'block') {
    box.style.display = 'block';
    document.title = `ulna — episode ${e.path}`;
    bar.max = e.steps - 1;
    bar.addEventListener('input', () => { scrubbing = true; send({ seek: Number(bar.value) }); });
    bar.addEventListener('change', () => { scrubbing = false; });
    document.getElementById('ep-play').addEventListener('click', () => send({ play: !window.ulna.episode.playing }));
  }
  if (!scrubbing) bar.value = e.step;
  document.getElementById('ep-play').textContent = e.playing ? 'pause' : 'play';
  document.getElementById('ep-label').textContent =
    `step ${e.step + 1} / ${e.steps}   t = ${e.t.toFixed(2)} s${e.complete ? '' : '   (incomplete episode)'}`;
  window.ulna.episode = e;
}

function onState(s) {
  window.ulna.messages++;
  if (s.episode) {
    if (s.t < window.ulna.lastT) for (const a of [history.t, history.target, history.actual, history.cycle, history.avoiding, ...history.d]) a.length = 0;
    showEpisode(s.episode);
  }
  window.ulna.lastT = s.t;
  if (s.finished) showFinished(s);
  s.bodies.forEach((b, i) => {
    if (!bodies[i]) return;
    bodies[i].position.set(b[0], b[1], b[2]);
    bodies[i].quaternion.set(b[4], b[5], b[6], b[3]);
  });
  for (const side of ['right', 'left']) {
    const g = s.ghosts && s.ghosts[side];
    if (!g) continue;
    ghosts[side + '_tracker'].position.set(...g.tracker);
    ghosts[side + '_elbow'].position.set(...g.elbow);
    ghostLines[side + '_forearm'].geometry.setFromPoints([new THREE.Vector3(...g.tracker), new THREE.Vector3(...g.elbow)]);
  }
  // close pairs: witness lines coloured by distance (red at contact, yellow at d_slow)
  const pts = [], cols = [];
  for (const p of s.pairs || []) {
    pts.push(...p.p_a, ...p.p_b);
    const k = Math.min(1, Math.max(0, p.distance / 0.05));
    cols.push(1, k, 0, 1, k, 0);
  }
  witness.geometry.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
  witness.geometry.setAttribute('color', new THREE.Float32BufferAttribute(cols, 3));
  document.getElementById('avoid').innerHTML = ['right', 'left'].map((side, i) => {
    const a = s.avoidance[i];
    const cls = a >= 1 ? 'free' : a <= 0 ? 'stopped' : 'slowed';
    return `<span class="badge ${cls}">${side}: ${cls}</span>`;
  }).join('');
  history.t.push(s.t);
  ['arm_arm', 'arm_hand', 'hand_hand', 'body'].forEach((k, i) => history.d[i].push(s.min[k] ?? 0.3));
  history.target.push(s.joint.target); history.actual.push(s.joint.actual); history.cycle.push(s.cycle_us);
  history.avoiding.push(Math.min(...s.avoidance) < 1);
  for (const a of [history.t, history.target, history.actual, history.cycle, history.avoiding, ...history.d]) if (a.length > 300) a.shift();
  plotHistory();
  const fingers = ['thumb', 'index', 'middle', 'ring', 'little'];
  document.getElementById('feedback').innerHTML = '<table class="fb">' + ['right', 'left'].map(side =>
    s.feedback[side].map((f, i) => `<tr><td>${i ? '' : side}</td><td>${fingers[i] ?? i}</td>` +
      `<td class="bar"><div class="${f > 0.05 ? 'contact' : ''}" style="width:${Math.min(100, f / 12 * 100)}%"></div></td>` +
      `<td>${f.toFixed(1)}</td></tr>`).join('')).join('') + '</table>';
  window.ulna.maxFeedback = Math.max(window.ulna.maxFeedback || 0, ...s.feedback.right, ...s.feedback.left);
  status.textContent = `t = ${s.t.toFixed(2)} s   modes ${s.modes.join('/')}   cycle ${s.cycle_us.toFixed(1)} µs`;
  // the real-time loop losing time (more than 1 % of its deadlines so far) is said loudly
  const late = document.getElementById('late');
  if (s.deadline_misses >= 0 && s.cycles >= 1000 && 100 * s.deadline_misses > s.cycles) {
    late.textContent = `The 1 kHz loop missed ${s.deadline_misses} of ${s.cycles} deadlines ` +
      `(${(100 * s.deadline_misses / s.cycles).toFixed(1)} %): this machine is too busy (this page's rendering counts too); ` +
      'the motion is not what the robot would do in real time.';
    late.style.display = 'block';
  } else {
    late.style.display = 'none';
  }
}

const anaglyph = document.getElementById('anaglyph');
function onFrame(blob) {
  window.ulna.frames++;
  const url = URL.createObjectURL(blob);
  const img = document.getElementById('stereo');
  img.onload = () => {
    const c = anaglyph.getContext('2d'), w = img.naturalWidth / 2, h = img.naturalHeight;
    if (anaglyph.height !== Math.round(anaglyph.width * h / w)) anaglyph.height = Math.round(anaglyph.width * h / w);  // its own aspect
    const tmp = document.createElement('canvas'); tmp.width = 2 * w; tmp.height = h;
    const t = tmp.getContext('2d'); t.drawImage(img, 0, 0);
    const L = t.getImageData(0, 0, w, h), R = t.getImageData(w, 0, w, h);
    for (let i = 0; i < L.data.length; i += 4) { L.data[i + 1] = R.data[i + 1]; L.data[i + 2] = R.data[i + 2]; }
    t.putImageData(L, 0, 0);
    c.drawImage(tmp, 0, 0, w, h, 0, 0, anaglyph.width, anaglyph.height);
    URL.revokeObjectURL(url);
  };
  img.src = url;
}

async function main() {
  resize();
  const model = await (await fetch('/model.json')).json();
  for (const b of model.bodies) { const g = new THREE.Group(); g.name = b; scene.add(g); bodies.push(g); }
  for (const g of model.geoms) { const m = geomMesh(g); if (m) { bodies[g.body].add(m); window.ulna.drawn++; } }
  // the stream, reconnected by itself (a restarted run, a server that was busy)
  (function connect() {
    const ws = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);  // WSS beside HTTPS (--tls)
    socket = ws;
    ws.binaryType = 'blob';
    ws.onmessage = e => (typeof e.data === 'string' ? onState(JSON.parse(e.data)) : onFrame(e.data));
    ws.onclose = () => {
      status.textContent = window.ulna.finished ? 'run finished; ulna has exited' : 'disconnected — reconnecting…';
      window.ulna.reconnects = (window.ulna.reconnects || 0) + 1;
      setTimeout(connect, 1000);
    };
  })();
  (function loop() { renderer.render(scene, camera); requestAnimationFrame(loop); })();
}
main().catch(e => { status.textContent = 'error: ' + e; console.error(e); });
