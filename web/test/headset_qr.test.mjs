// The desktop page's QR code of the headset page (docs/viewer.md, "The headset page's QR code"):
// `ulna run --serve ... --tls --allow-control` in Debian's Chromium. Checks:
//   - ulna prints the desktop page's URL with the token (/#token=…), beside the headset page's;
//   - the desktop page opened with it streams over WSS (the page beside HTTPS) and shows the
//     headset page's URL (/xr#token=… on the same origin) as a QR code: the canvas, screenshot
//     by the browser, decoded by an independent decoder (Debian's zbarimg, zbar-tools) is exactly
//     the URL ulna printed;
//   - the same page opened without the token shows no QR and no token: no QR box, an empty
//     canvas, the token nowhere in the document, its screenshot has no QR code for zbarimg, the
//     QR library not even loaded; none of the files and states the server hands out holds the
//     token; the fragment removed from the tokened page takes its QR away;
//   - no console errors.
// Usage: node test/headset_qr.test.mjs ULNA MODEL_DIR ARTIFACT_DIR
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const [ulna, modelDir, artifacts = '/tmp'] = process.argv.slice(2);
const browserPath = process.env.ULNA_CHROMIUM || '/usr/bin/chromium';
const zbarimg = process.env.ULNA_ZBARIMG || '/usr/bin/zbarimg';
if (!ulna || !modelDir) {
  console.error('usage: node test/headset_qr.test.mjs ULNA MODEL_DIR [ARTIFACT_DIR]');
  process.exit(2);
}
if (!existsSync(browserPath) || !existsSync(zbarimg)) {
  console.log(`headset QR test skipped: no Chromium at ${browserPath} or no zbarimg at ${zbarimg} (apt-get install zbar-tools)`);
  process.exit(77);
}
mkdirSync(artifacts, { recursive: true });
const port = 19900 + Math.floor(Math.random() * 90);
const tlsDir = join(artifacts, 'headset_qr_tls');  // the self-signed certificate, in a directory of the test's own
const run = spawn(ulna, ['run', '--model', `${modelDir}/scene.xml`, '--scenario', 'reach', '--duration', '60', '--quiet',
                         '--serve', `127.0.0.1:${port}`, '--tls', '--allow-control'],
                  { stdio: ['ignore', 'ignore', 'pipe'], env: { ...process.env, XDG_CONFIG_HOME: tlsDir } });
const printed = await new Promise((resolve, reject) => {
  let err = '';
  run.stderr.on('data', d => {
    err += d;
    const v = err.match(/viewer at (\S+)/), x = err.match(/headset page at (\S+)/);
    if (v && x) resolve({ viewer: v[1], headset: x[1], text: err });
  });
  run.on('exit', c => reject(new Error(`ulna exited (${c}): ${err}`)));
  setTimeout(() => reject(new Error(`ulna did not print both URLs: ${err}`)), 20000);
});

const results = [];
const check = (name, ok, detail) => { results.push({ name, ok }); console.log(`${ok ? 'ok  ' : 'FAIL'} ${name}: ${detail}`); };
const hide = s => s.replace(/token=[0-9a-f]+/g, 'token=…');
// zbarimg on a PNG: the decoded texts (one a line), and its exit code (0 found, 4 none)
const decode = (png, name) => {
  const file = join(artifacts, name);
  writeFileSync(file, png);
  const r = spawnSync(zbarimg, ['--quiet', '--raw', '--nodbus', '-Sdisable', '-Sqrcode.enable', file], { encoding: 'utf8' });
  return { texts: (r.stdout || '').split('\n').filter(Boolean), status: r.status, stderr: r.stderr };
};
const browser = await chromium.launch({
  executablePath: browserPath,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
         '--disable-component-update', '--disable-sync', '--disable-dev-shm-usage', '--use-gl=swiftshader',
         '--enable-unsafe-swiftshader', '--ignore-certificate-errors'],
});
try {
  const token = (printed.headset.match(/#token=([0-9a-f]+)$/) || [])[1] || '';
  const origin = new URL(printed.viewer).origin;
  check('ulna prints the desktop page with the token, beside the headset page', token.length === 32 &&
        printed.viewer === `${origin}/#token=${token}` && printed.headset === `${origin}/xr#token=${token}`,
        hide(`${printed.viewer} and ${printed.headset}`));

  const page = await browser.newPage({ viewport: { width: 1400, height: 800 } });
  const errors = [];
  const watch = p => {
    p.on('console', m => { if (m.type() === 'error') errors.push(hide(`${m.text()} (${m.location().url}:${m.location().lineNumber})`)); });
    p.on('pageerror', e => errors.push(hide(e.stack || String(e))));
  };
  watch(page);
  await page.goto(printed.viewer);
  const streamed = await page.waitForFunction(() => window.ulna && window.ulna.messages > 3 && window.ulna.headsetQr, null, { timeout: 20000 })
    .then(() => true).catch(() => false);
  const m = await page.evaluate(() => window.ulna && window.ulna.messages);
  check('the desktop page over HTTPS streams its states over WSS', streamed && m > 3, `${m} state messages`);
  const qr = page.locator('#headset-qr');
  const box = await qr.count() ? await qr.boundingBox({ timeout: 5000 }) : null;
  // the canvas's own pixels on the screen (a clip of the page: the page never stops redrawing)
  const shown = box && box.width > 0 ? decode(await page.screenshot({ clip: box }), 'headset_qr.png') : { texts: [], status: 'no canvas' };
  check('the desktop page with the token shows the headset page as a QR code, decoded (zbarimg) to the URL ulna printed',
        shown.status === 0 && shown.texts.length === 1 && shown.texts[0] === printed.headset,
        `${box ? `${box.width} x ${box.height} px` : 'no canvas'}; decoded ${JSON.stringify(shown.texts.map(hide))} ` +
        `(zbarimg exit ${shown.status}${shown.stderr ? `: ${shown.stderr.trim()}` : ''}); want ${hide(printed.headset)}`);
  await page.screenshot({ path: join(artifacts, 'headset_qr_page.png') });
  // the fragment removed: the QR goes with it
  await page.evaluate(() => { location.hash = ''; });
  const gone = await page.waitForFunction(() => document.getElementById('headset').hidden && document.getElementById('headset-qr').width === 0,
                                          null, { timeout: 5000 }).then(() => true).catch(() => false);
  check('the token removed from the URL takes the QR code away', gone, gone ? 'hidden' : 'still shown');
  await page.close();  // one page drawing at a time (this machine's CPU draws them)

  // the same page without the token
  const viewer = await browser.newPage({ viewport: { width: 1400, height: 800 } });
  watch(viewer);
  const requested = [];
  viewer.on('request', r => requested.push(new URL(r.url()).pathname));
  await viewer.goto(`${origin}/`);
  await viewer.waitForFunction(() => window.ulna && window.ulna.messages > 5, null, { timeout: 20000 }).catch(() => {});
  const seen = await viewer.evaluate(async tok => {
    const c = document.getElementById('headset-qr');
    const texts = [];
    for (const path of ['/', '/app.js', '/index.html', '/state', '/model.json']) texts.push([path, await (await fetch(path)).text()]);
    return { hidden: document.getElementById('headset').hidden, canvas: [c.width, c.height], qr: window.ulna.headsetQr,
             inDocument: document.documentElement.outerHTML.includes(tok) || document.body.innerText.includes(tok),
             served: texts.filter(([, t]) => t.includes(tok)).map(([p]) => p) };
  }, token);
  const none = decode(await viewer.screenshot(), 'headset_qr_none.png');
  check('the desktop page without the token shows no QR and no token', seen.hidden && seen.canvas[0] === 0 && seen.qr === null &&
        !seen.inDocument && none.status === 4 && none.texts.length === 0 && !requested.includes('/qrcode.mjs'),
        `box ${seen.hidden ? 'hidden' : 'SHOWN'}, canvas ${seen.canvas.join(' x ')}, token ${seen.inDocument ? 'IN' : 'not in'} the document; ` +
        `zbarimg on the page's screenshot: exit ${none.status} (4: no code), ${none.texts.length} codes; ` +
        `the QR library ${requested.includes('/qrcode.mjs') ? 'LOADED' : 'not loaded'}`);
  check('no file or state the server hands out holds the token', seen.served.length === 0,
        seen.served.length ? `in ${seen.served.join(', ')}` : '/, /app.js, /index.html, /state, /model.json');
  await viewer.close();

  check('no console errors', errors.length === 0, errors.length ? errors.join(' | ') : 'none');
} finally {
  await browser.close();
  run.kill('SIGTERM');
}
const failed = results.filter(r => !r.ok).length;
console.log(`${results.length - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
