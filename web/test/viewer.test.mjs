// The page `texsal view` writes, opened from file:// in headless Debian chromium (playwright-core):
// it draws the heat map where the mesh is, picks faces by URL and by click and shows their values,
// switches maps, turns, saves a PNG, and logs no error. Run by ctest (label "browser"):
//   TEXSAL_BIN=build/texsal TEXSAL_MESH=data/samples/spot/spot_textured.obj node --test web/test/
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';
import { launch, openPage } from './browser.mjs';

const bin = process.env.TEXSAL_BIN;
const meshPath = process.env.TEXSAL_MESH;
assert.ok(bin && meshPath, 'set TEXSAL_BIN (the texsal executable) and TEXSAL_MESH (spot)');

// Triangles of an OBJ after fan triangulation (spot: 5,856).
function objTriangles(path) {
  let n = 0;
  for (const line of readFileSync(path, 'utf8').split('\n')) {
    if (line.startsWith('f ')) n += line.trim().split(/\s+/).length - 3;
  }
  return n;
}

const dir = mkdtempSync(join(tmpdir(), 'texsal-view-test-'));
const faces = objTriangles(meshPath);
const ramp = Array.from({ length: faces }, (_, f) => f / (faces - 1));
const steps = Array.from({ length: faces }, (_, f) => 10 + (f % 7));
writeFileSync(join(dir, 'ramp.csv'), ramp.map((v) => v.toFixed(6)).join('\n') + '\n');
writeFileSync(join(dir, 'steps.csv'), steps.map((v) => v.toFixed(6)).join('\n') + '\n');
const html = join(dir, 'spot.html');
execFileSync(bin, ['view', meshPath, '--values', join(dir, 'ramp.csv'), '--label', 'ramp',
  '--values', join(dir, 'steps.csv'), '--label', 'steps', '-o', html], { stdio: 'pipe' });
const url = pathToFileURL(html).href;
// simplify's page: the input and the 1,000-face output, each with its (carried) saliency.
const simplified = join(dir, 'simplified.html');
execFileSync(bin, ['simplify', meshPath, '--faces', '1000', '--predict', '-o', join(dir, 's.obj'),
  '--view', simplified], { stdio: 'pipe' });
const carried = readFileSync(join(dir, 's.saliency.csv'), 'utf8').trim().split('\n').map(Number);

let browser;
const errors = [];
before(async () => { browser = await launch(); });
after(async () => {
  await browser?.close();
  rmSync(dir, { recursive: true, force: true });
});

// Statistics of a PNG screenshot, decoded by the browser: the pixels that are not the white
// background, their bounding box and centroid, and the share of them whose colour is a colour-map
// colour under some brightness (the shading scales the heat colour).
async function analyse(page, png) {
  return page.evaluate(async ({ b64 }) => {
    const lut = JSON.parse(document.getElementById('texsal-meta').textContent).colormaps.turbo;
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    const norm = [];
    for (let i = 0; i < 256; i += 1) {
      const m = Math.max(lut[3 * i], lut[3 * i + 1], lut[3 * i + 2]);
      norm.push([lut[3 * i] / m, lut[3 * i + 1] / m, lut[3 * i + 2] / m]);
    }
    let n = 0, heat = 0, sx = 0, sy = 0, x0 = c.width, x1 = -1, y0 = c.height, y1 = -1;
    for (let y = 0; y < c.height; y += 1) {
      for (let x = 0; x < c.width; x += 1) {
        const r = px[4 * (y * c.width + x)], g = px[4 * (y * c.width + x) + 1], b = px[4 * (y * c.width + x) + 2];
        if (r > 245 && g > 245 && b > 245) continue;
        n += 1;
        sx += x; sy += y;
        x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
        const m = Math.max(r, g, b, 1);
        let best = Infinity;
        for (const [lr, lg, lb] of norm) {
          best = Math.min(best, Math.max(Math.abs(r / m - lr), Math.abs(g / m - lg), Math.abs(b / m - lb)));
        }
        if (best < 0.08 && m > 40) heat += 1;
      }
    }
    return { width: c.width, height: c.height, covered: n / (c.width * c.height), heatShare: heat / Math.max(n, 1),
      cx: sx / Math.max(n, 1) / c.width, cy: sy / Math.max(n, 1) / c.height, box: [x0, y0, x1, y1] };
  }, { b64: png.toString('base64') });
}

async function faceShown(page) {
  const index = Number(await page.textContent('#face-index'));
  const values = await page.$$eval('[data-map-value]', (cells) => cells.map((c) => Number(c.textContent)));
  return { index, values };
}

test('the page is at most 3 MB for spot and holds its data inline', () => {
  const bytes = statSync(html).size;
  assert.ok(bytes < 3e6, `spot's page is ${bytes} bytes`);
  const text = readFileSync(html, 'utf8');
  assert.doesNotMatch(text, /<script[^>]+src=|<link[^>]+href=|https?:\/\/(?!www\.w3\.org)[^"'\s]*\.(js|css|png|jpg)/);
});

test('heat map: the mesh is drawn in colour-map colours, centred, filling part of the view', async () => {
  const page = await openPage(browser.context, url, errors);
  assert.equal(await page.getAttribute('html', 'data-mode'), 'heat');
  const s = await analyse(page, await page.locator('#view').screenshot());
  assert.ok(s.covered > 0.05 && s.covered < 0.8, `the mesh covers ${(100 * s.covered).toFixed(1)}% of the view`);
  assert.ok(Math.abs(s.cx - 0.5) < 0.12 && Math.abs(s.cy - 0.5) < 0.12, `centroid at ${s.cx.toFixed(2)}, ${s.cy.toFixed(2)}`);
  assert.ok(s.heatShare > 0.85, `${(100 * s.heatShare).toFixed(1)}% of the mesh's pixels are colour-map colours`);

  // The texture view of the same mesh is not a heat map: the check above can fail.
  const textured = await openPage(browser.context, `${url}?mode=textured`, errors);
  const t = await analyse(textured, await textured.locator('#view').screenshot());
  assert.ok(Math.abs(t.covered - s.covered) < 0.02, 'the textured view covers the same pixels');
  assert.ok(t.heatShare < s.heatShare - 0.3, `textured: ${(100 * t.heatShare).toFixed(1)}% colour-map colours`);
  console.log(`heat: ${(100 * s.covered).toFixed(1)}% covered, ${(100 * s.heatShare).toFixed(1)}% colour-map colours; ` +
    `textured: ${(100 * t.heatShare).toFixed(1)}%`);
  await page.close();
  await textured.close();
  assert.deepEqual(errors, []);
});

test('a face picked by URL shows its index and every map\'s value', async () => {
  const page = await openPage(browser.context, `${url}?face=1234`, errors);
  const shown = await faceShown(page);
  assert.equal(shown.index, 1234);
  assert.equal(shown.values.length, 2);
  assert.ok(Math.abs(shown.values[0] - ramp[1234]) < 1e-5, `ramp ${shown.values[0]} vs ${ramp[1234]}`);
  assert.equal(shown.values[1], steps[1234]);
  await page.close();
  assert.deepEqual(errors, []);
});

test('a click on the mesh picks the face under the pointer', async () => {
  const page = await openPage(browser.context, url, errors);
  assert.equal(await page.getAttribute('html', 'data-face'), '-1');
  const box = await page.locator('#view').boundingBox();
  await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
  const shown = await faceShown(page);
  assert.ok(Number.isInteger(shown.index) && shown.index >= 0 && shown.index < faces, `face ${shown.index}`);
  assert.ok(Math.abs(shown.values[0] - ramp[shown.index]) < 1e-5);
  assert.equal(shown.values[1], steps[shown.index]);
  // A click beside the mesh clears the pick.
  await page.mouse.click(box.x + 5, box.y + 5);
  assert.equal(await page.getAttribute('html', 'data-face'), '-1');
  await page.close();
  assert.deepEqual(errors, []);
});

test('switching maps sets the range to the new map\'s own, and the PNG button saves a PNG', async () => {
  const page = await openPage(browser.context, url, errors);
  assert.equal(Number(await page.inputValue('#lo')), 0);
  assert.equal(Number(await page.inputValue('#hi')), 1);
  await page.selectOption('#map', '1');
  assert.equal(Number(await page.inputValue('#lo')), 10);
  assert.equal(Number(await page.inputValue('#hi')), 16);
  const shown = await analyse(page, await page.locator('#view').screenshot());
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#save')]);
  const saved = join(dir, 'saved.png');
  await download.saveAs(saved);
  const png = readFileSync(saved);
  assert.deepEqual([...png.subarray(1, 4)], [0x50, 0x4e, 0x47]); // "PNG"
  // The saved picture is the view on screen: the same pixels covered, the same colours.
  const s = await analyse(page, png);
  assert.ok(s.covered > 0.05, `the saved PNG: ${JSON.stringify(s)}`);
  assert.ok(Math.abs(s.covered - shown.covered) < 0.01 && Math.abs(s.heatShare - shown.heatShare) < 0.03,
    `saved ${JSON.stringify(s)} vs shown ${JSON.stringify(shown)}`);
  await page.close();
  assert.deepEqual(errors, []);
});

test('simplify\'s page shows input and output side by side, each face with its own value', async () => {
  const page = await openPage(browser.context, `${pathToFileURL(simplified).href}?model=1&face=10`, errors);
  assert.equal(await page.textContent('#face-model'), 'output, 1000 faces');
  const shown = await faceShown(page);
  assert.equal(shown.index, 10);
  assert.ok(Math.abs(shown.values[0] - carried[10]) < 1e-5, `${shown.values[0]} vs ${carried[10]}`);
  const labels = await page.$$eval('#labels div', (d) => d.map((x) => x.textContent));
  assert.deepEqual(labels, ['input, 5856 faces', 'output, 1000 faces']);
  const s = await analyse(page, await page.locator('#view').screenshot());
  assert.ok(s.heatShare > 0.85 && s.covered > 0.05, JSON.stringify(s));
  // The two meshes sit side by side: pixels on both halves of the view.
  assert.ok(s.box[0] < s.width * 0.3 && s.box[2] > s.width * 0.7, `mesh pixels span ${s.box}`);
  await page.close();
  assert.deepEqual(errors, []);
});

test('the turntable turns at the study\'s 15 deg/s', async () => {
  const page = await openPage(browser.context, `${url}?turntable=1`, errors);
  const a0 = Number(await page.getAttribute('html', 'data-turntable-deg'));
  const t0 = Date.now();
  await page.waitForTimeout(1500);
  const a1 = Number(await page.getAttribute('html', 'data-turntable-deg'));
  const rate = (a1 - a0) / ((Date.now() - t0) / 1000);
  assert.ok(rate < -7 && rate > -23, `turned at ${rate.toFixed(1)} deg/s`);
  await page.close();
  assert.deepEqual(errors, []);
});
