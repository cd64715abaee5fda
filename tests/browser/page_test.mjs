// Drives the page of `caslayout serve` in headless Chromium (playwright-core from
// web/node_modules, Debian's chromium): loads it, generates, checks that the boxes
// drawn in 2D (and the 3D meshes) match the room JSON's objects, drags one object,
// locks it, completes the rest, checks the locked object kept its pose, undoes, runs a
// graph request (edges met / unmet), downloads, and saves a screenshot at each step.
// Usage: node page_test.mjs URL OUT_DIR   (tests/browser/run.sh starts the server)
import { createRequire } from 'node:module';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { mkdirSync } from 'node:fs';

const here = dirname(fileURLToPath(import.meta.url));
const require = createRequire(join(here, '..', '..', 'web', 'package.json'));
const { chromium } = require('playwright-core');

const [url, out] = process.argv.slice(2);
mkdirSync(out, { recursive: true });
let failures = 0;
function check(cond, what) {
  console.log(`${cond ? 'ok  ' : 'FAIL'} ${what}`);
  if (!cond) failures++;
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const page = await browser.newPage({ viewport: { width: 1600, height: 760 }, acceptDownloads: true });
const consoleErrors = [];
// A 4xx answer is logged by Chromium as a failed resource; the page shows those itself.
page.on('console', (m) => { if (m.type() === 'error' && !m.text().startsWith('Failed to load resource')) consoleErrors.push(m.text()); });
page.on('pageerror', (e) => consoleErrors.push(String(e)));

const status = () => page.textContent('#status');
async function waitDone(prefix) {
  await page.waitForFunction((p) => {
    const s = document.getElementById('status').textContent;
    return !window.caslayout.state().busy && (s.startsWith(p) || s.startsWith('error') || s.startsWith('busy'));
  }, prefix, { timeout: 120000 });
  const s = await status();
  check(s.startsWith(prefix), `${prefix} finished: "${s.slice(0, 140)}"`);
}

// The drawn 2D boxes and the 3D meshes against the room JSON, and the canvas pixels
// inside each visible footprint against its class colour.
async function checkDrawn(tag) {
  const r = await page.evaluate(() => {
    const S = window.caslayout.state();
    const room = S.room;
    const drawn = window.caslayout.drawn2d();
    const canvas = document.getElementById('plan');
    const ctx = canvas.getContext('2d');
    const inPoly = ([x, y], poly) => {
      let inside = false;
      for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
        const [xi, yi] = poly[i], [xj, yj] = poly[j];
        if ((yi > y) !== (yj > y) && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) inside = !inside;
      }
      return inside;
    };
    let centreErr = 0, pixelsChecked = 0, pixelsMatched = 0;
    const labels = [];
    drawn.forEach((d, k) => {
      const o = room.objects[d.index];
      labels.push([d.label, o.label]);
      const c = window.caslayout.toPx([o.translation[0], o.translation[2]]);
      centreErr = Math.max(centreErr, Math.hypot(c[0] - d.center[0], c[1] - d.center[1]));
      const px = d.corners.map((p) => window.caslayout.toPx(p));
      const pxRoom = d.corners;
      // Points between the centre and each corner and edge midpoint; skip those a later (higher) box or
      // its outline covers, those near this box's own outline and front edge, and the
      // labels written over the boxes.
      const segDist = ([x, y], a, b) => {
        const dx = b[0] - a[0], dy = b[1] - a[1];
        const t = Math.max(0, Math.min(1, ((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy || 1)));
        return Math.hypot(x - a[0] - t * dx, y - a[1] - t * dy);
      };
      const edgeDist = (q, polyPx) => Math.min(...polyPx.map((a, i) => segDist(q, a, polyPx[(i + 1) % polyPx.length])));
      const targets = [];
      for (let q = 0; q < 4; ++q) {
        const a = pxRoom[q], b = pxRoom[(q + 1) % 4];
        targets.push(a, [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2]);
      }
      for (const [T, f] of targets.flatMap((t) => [[t, 0.35], [t, 0.7]])) {
        const P = [o.translation[0] + f * (T[0] - o.translation[0]), o.translation[2] + f * (T[1] - o.translation[2])];
        const Ppx = window.caslayout.toPx(P);
        if (drawn.slice(k + 1).some((e) => inPoly(P, e.corners) || edgeDist(Ppx, e.corners.map(window.caslayout.toPx)) < 5)) continue;
        if (edgeDist(Ppx, px) < 6) continue;
        ctx.font = '10px sans-serif';
        if (drawn.some((e) => {
          const w = ctx.measureText(`${e.index}:${e.label}`).width / 2 + 3;
          return Math.abs(Ppx[0] - e.center[0]) < w && Ppx[1] > e.center[1] - 10 && Ppx[1] < e.center[1] + 7;
        })) continue;
        const [x, y] = Ppx;
        const v = ctx.getImageData(Math.round(x), Math.round(y), 1, 1).data;
        pixelsChecked++;
        if (Math.abs(v[0] - d.color[0]) + Math.abs(v[1] - d.color[1]) + Math.abs(v[2] - d.color[2]) < 30) pixelsMatched++;
      }
      void px;
    });
    const meshes = window.caslayout.meshes3d();
    let meshErr = 0;
    if (meshes)
      for (const m of meshes) {
        const o = room.objects[m.index];
        meshErr = Math.max(meshErr, Math.abs(m.position[0] - o.translation[0]), Math.abs(m.position[2] - o.translation[2]),
          Math.abs(m.rotationY - o.angle));
      }
    return { objects: room.objects.length, drawn: drawn.length, labels, centreErr, pixelsChecked, pixelsMatched,
      meshes: meshes ? meshes.length : null, meshErr };
  });
  check(r.objects > 0 && r.drawn === r.objects, `${tag}: ${r.drawn} boxes drawn for ${r.objects} objects in the JSON`);
  check(r.labels.every(([a, b]) => a === b), `${tag}: every drawn box carries its object's class`);
  check(r.centreErr < 0.5, `${tag}: box centres at the JSON translations (max error ${r.centreErr.toFixed(3)} px)`);
  check(r.pixelsChecked > 0 && r.pixelsMatched >= 0.9 * r.pixelsChecked,
    `${tag}: canvas pixels inside the visible footprints have the class colour (${r.pixelsMatched}/${r.pixelsChecked})`);
  if (r.meshes === null) console.log(`note ${tag}: no WebGL in this Chromium, 3D view not checked`);
  else check(r.meshes === r.objects && r.meshErr < 1e-6, `${tag}: ${r.meshes} boxes in the 3D view at the JSON poses`);
  return r;
}

try {
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.ready === '1', null, { timeout: 60000 });
  check((await status()) === 'ready', `page loaded: "${await status()}"`);
  check(await page.evaluate(() => window.caslayout.state().room !== null), 'a bundled floor plan is shown');
  await page.screenshot({ path: join(out, '0_loaded.png') });

  // Generate 3 samples quickly, flip to the second and back.
  await page.fill('#n', '3');
  await page.selectOption('#sampler', 'unipc');
  await page.fill('#steps', '0');
  await page.fill('#seed', '1');
  await page.click('#generate');
  await waitDone('generate:');
  check((await page.textContent('#which')).trim() === '1 / 3', 'three samples to flip through');
  await page.click('#next');
  check((await page.textContent('#which')).trim() === '2 / 3', 'flipped to sample 2');
  await page.click('#prev');
  await checkDrawn('generated');
  await page.screenshot({ path: join(out, '1_generated.png') });

  // The box stage's own sampler reaches the request (the answer names it), then back to the same one.
  await page.selectOption('#box-sampler', 'ddpm');
  await page.fill('#steps', '4');
  await page.click('#generate');
  await waitDone('generate:');
  check((await status()).includes('box stage ddpm'), `the box stage sampled with ddpm: "${await status()}"`);
  await page.selectOption('#box-sampler', '');
  await page.fill('#steps', '0');

  // Drag the largest object by (+40, +30) px.
  const pick = await page.evaluate(() => {
    const S = window.caslayout.state();
    let best = 0, area = -1;
    S.room.objects.forEach((o, i) => { const a = o.half_size[0] * o.half_size[2]; if (a > area) { area = a; best = i; } });
    const o = S.room.objects[best];
    const c = window.caslayout.toPx([o.translation[0], o.translation[2]]);
    const r = document.getElementById('plan').getBoundingClientRect();
    const scale = r.width / document.getElementById('plan').width;
    return { i: best, x: r.left + c[0] * scale, y: r.top + c[1] * scale, before: o.translation.slice(), label: o.label };
  });
  await page.mouse.move(pick.x, pick.y);
  await page.mouse.down();
  for (let s = 1; s <= 10; ++s) await page.mouse.move(pick.x + 4 * s, pick.y + 3 * s);
  await page.mouse.up();
  const moved = await page.evaluate((i) => window.caslayout.state().room.objects[i].translation, pick.i);
  check(moved[0] > pick.before[0] + 0.05 && moved[2] > pick.before[2] + 0.05,
    `dragged ${pick.i}:${pick.label} from (${pick.before[0].toFixed(2)}, ${pick.before[2].toFixed(2)}) to (${moved[0].toFixed(2)}, ${moved[2].toFixed(2)})`);
  check(await page.evaluate(() => window.caslayout.state().selected) === pick.i, 'the dragged object is selected');
  check((await page.textContent('#inspect')).includes(pick.label), 'the inspector names its class');
  // Turn it 15 degrees and lock it.
  await page.click('#turn-right');
  await page.check('#lock-all');
  const locked = await page.evaluate((i) => {
    const S = window.caslayout.state();
    return { pose: JSON.parse(JSON.stringify(S.room.objects[i])), locks: S.locks };
  }, pick.i);
  check(locked.locks[pick.i] && locked.locks[pick.i].position && locked.locks[pick.i].rotation, 'the object is locked');
  await checkDrawn('dragged');
  await page.screenshot({ path: join(out, '2_dragged_locked.png') });

  // Complete the rest: the locked object must keep its pose exactly.
  await page.click('#complete');
  await waitDone('complete:');
  const after = await page.evaluate(() => {
    const S = window.caslayout.state();
    return { first: S.samples.map((r) => r.objects[0]), count: S.room.objects.length, locks: S.locks };
  });
  const same = (a, b) => a.length === b.length && a.every((v, k) => Math.abs(v - b[k]) < 1e-9);
  check(after.first.every((o) => o.label === locked.pose.label && same(o.translation, locked.pose.translation) &&
    same(o.half_size, locked.pose.half_size) && Math.abs(o.angle - locked.pose.angle) < 1e-9),
  `every completed sample keeps the locked ${locked.pose.label} at (${locked.pose.translation[0].toFixed(3)}, ${locked.pose.translation[2].toFixed(3)}), ${(locked.pose.angle * 180 / Math.PI).toFixed(1)}°`);
  check(after.count > 1, `completion added objects (${after.count} in sample 1)`);
  check(after.locks[0] && after.locks[0].position, 'the lock moved with the object (now object 0)');
  await checkDrawn('completed');
  // Click the locked object (now object 0): the inspector shows it with its relations.
  const at = await page.evaluate(() => {
    const o = window.caslayout.state().room.objects[0];
    const c = window.caslayout.toPx([o.translation[0], o.translation[2]]);
    const r = document.getElementById('plan').getBoundingClientRect();
    const k = r.width / document.getElementById('plan').width;
    return { x: r.left + c[0] * k, y: r.top + c[1] * k };
  });
  await page.mouse.click(at.x, at.y);
  await page.waitForTimeout(300);
  const sel = await page.evaluate(() => window.caslayout.state().selected);
  check(sel >= 0, `a click selects object ${sel}`);
  check(await page.isChecked('#lock-all') === (sel === 0), 'the inspector shows the lock of the clicked object');
  await page.screenshot({ path: join(out, '3_completed.png') });

  // Rearrange the rest: the locked object keeps its pose, the others their classes and sizes.
  const beforeRe = await page.evaluate(() => JSON.parse(JSON.stringify(window.caslayout.state().room.objects)));
  await page.click('#rearrange');
  await waitDone('edit:');
  const re = await page.evaluate(() => window.caslayout.state().samples.map((r) => r.objects));
  check(re.every((objs) => objs.length === beforeRe.length &&
    same(objs[0].translation, beforeRe[0].translation) && Math.abs(objs[0].angle - beforeRe[0].angle) < 1e-9 &&
    objs.every((o, i) => o.label === beforeRe[i].label && same(o.half_size, beforeRe[i].half_size))),
  `rearranging the rest keeps the locked object's pose and every class and size (${re.length} samples)`);
  check(re.some((objs) => objs.slice(1).some((o, i) => !same(o.translation, beforeRe[i + 1].translation))),
    'the unlocked objects moved');
  await page.click('#undo');  // back to the completed room

  // Undo brings back the dragged room.
  await page.click('#undo');
  const undone = await page.evaluate((i) => window.caslayout.state().room.objects[i], pick.i);
  check(undone && same(undone.translation, locked.pose.translation), 'undo restores the room before completion');
  await page.click('#undo');  // and the turn
  const unturned = await page.evaluate((i) => window.caslayout.state().room.objects[i].angle, pick.i);
  check(Math.abs(unturned - locked.pose.angle) > 0.1, 'a second undo takes back the turn');

  // Graph: the room's own relations as the graph; each edge is then met or unmet.
  await page.click('#graph-from-room');
  const graphText = await page.inputValue('#graph');
  check(graphText.includes('object_list'), 'the room\'s relation graph is in the editor');
  await page.click('#graph-check');
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('graph:'));
  await page.click('#graph-run');
  await waitDone('graph:');
  const edges = await page.evaluate(() => ({
    met: document.querySelectorAll('#edges li.met').length,
    unmet: document.querySelectorAll('#edges li.unmet').length,
  }));
  check(edges.met + edges.unmet > 0, `graph edges shown: ${edges.met} met, ${edges.unmet} unmet`);
  await checkDrawn('graph');
  await page.screenshot({ path: join(out, '4_graph.png') });

  // Downloads.
  for (const fmt of ['json', 'glb', 'png']) {
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click(`button[data-export="${fmt}"]`)]);
    const path = join(out, `download.${fmt}`);
    await dl.saveAs(path);
    check(dl.suggestedFilename().endsWith(`.${fmt}`), `downloaded ${dl.suggestedFilename()}`);
  }

  // Upload a polygon floor plan with a door and a window, and generate on it.
  const plan = {
    format: 'caslayout-floor-plan', uid: 'studio', room_type: 'bedroom', ceiling: 2.8,
    polygon: [[-2, -1.6], [2, -1.6], [2, 1.6], [-2, 1.6]],
    doors: [{ from: [-1.2, 1.6], to: [-0.3, 1.6] }],
    windows: [{ from: [2, -0.8], to: [2, 0.8] }],
  };
  await page.setInputFiles('#upload', { name: 'studio.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(plan)) });
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('uploaded') ||
    document.getElementById('status').textContent.startsWith('upload '));
  check((await status()).startsWith('uploaded studio.json'), `upload: "${(await status()).slice(0, 100)}"`);
  const els = await page.evaluate(() => window.caslayout.state().room.elements.map((e) => e.type));
  check(els.includes('door') && els.includes('window'), `the uploaded plan has its door and window (${els.join(', ')})`);
  await page.click('#generate');
  await waitDone('generate:');
  await checkDrawn('uploaded');
  await page.screenshot({ path: join(out, '5_uploaded.png') });

  // A bad request shows the server's message and the page keeps working.
  await page.evaluate(() => { document.getElementById('graph').value = '{"object_list": ["spaceship_1"]}'; });
  await page.click('#graph-run');
  await page.waitForFunction(() => !window.caslayout.state().busy && document.getElementById('status').textContent.startsWith('error'));
  check((await status()).includes('spaceship'), `a bad graph shows the server's message: "${(await status()).slice(0, 120)}"`);
  await page.screenshot({ path: join(out, '6_error.png') });
  check(consoleErrors.length === 0, `no errors in the page's console${consoleErrors.length ? ': ' + consoleErrors.join(' | ') : ''}`);
} catch (e) {
  console.log(`FAIL exception: ${e.stack || e}`);
  failures++;
  await page.screenshot({ path: join(out, 'failure.png') }).catch(() => {});
}
await browser.close();
console.log(failures ? `${failures} checks failed; screenshots in ${out}` : `browser test passed; screenshots in ${out}`);
process.exit(failures ? 1 : 0);
