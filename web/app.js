// The page of caslayout serve (docs/serve.md "The page"): pick models and a floor plan
// (or upload one), generate N samples and flip through them, inspect, drag, turn and
// lock objects, steer the rest (complete / rearrange / edit), undo, draw or paste a
// relation graph and generate from it, download JSON / GLB / PNG.
import { ApiError, download, getJson, postJson, upload } from './api.js';
import { PlanView } from './view2d.js';
import { wrapAngle } from './room.js';

const $ = (id) => document.getElementById(id);
const clone = (x) => JSON.parse(JSON.stringify(x));
const ATTRS = ['type', 'size', 'position', 'rotation'];
const VALUES = {
  direction: ['left', 'right', 'front', 'behind', 'under', 'above'],
  distance: ['attach', 'adjacent', 'distant'],
  alignment: ['edge', 'x_center', 'y_center'],
  symmetry: ['symmetric'],
  arch_distance: ['attach', 'adjacent', 'distant'],
};

const S = {
  models: [],         // /api/models
  set: null,          // the chosen model set
  samples: [],        // rooms (canonical JSON) of the last request
  index: 0,           // the sample shown
  room: null,         // the room shown (edited in place)
  floorPlan: null,    // the floor plan id the samples came from ('' = the room itself)
  locks: {},          // object index -> {type, size, position, rotation}
  selected: -1,
  relations: null,    // /api/relations of the shown room
  compliance: null,   // per sample edge lists of the last graph request
  undo: [],
  busy: false,
  elementColors: {},
};

const plan = new PlanView($('plan'), {
  select: (i) => select(i),
  selected: () => S.selected,
  moveStart: () => pushUndo(),
  move: (i, dX, dY) => {
    const o = S.room.objects[i];
    o.translation[0] += dX;
    o.translation[2] += dY;
    redraw(false);
  },
  moveEnd: () => { refreshRelations(); showInspector(); },
  turn: (i, da) => turn(i, da),
});
let scene = null;

function status(text, kind = '') {
  const f = $('status');
  f.textContent = text;
  f.className = kind;
}

function snapshot() {
  return clone({ samples: S.samples, index: S.index, room: S.room, locks: S.locks, compliance: S.compliance });
}
function pushUndo() {
  S.undo.push(snapshot());
  if (S.undo.length > 100) S.undo.shift();
}
function undo() {
  const s = S.undo.pop();
  if (!s) { status('nothing to undo'); return; }
  Object.assign(S, s);
  S.selected = -1;
  redraw(true);
  refreshRelations();
  showInspector();
  status('undone');
}

function draw3d(refit) {
  if (!scene || !S.room) return;
  scene.draw(S.room, { colors: S.set.colors, classes: S.set.classes, elementColors: S.elementColors, selected: S.selected, refit });
}

function graphEdges() {
  // Edges to draw on the plan: the last graph request's, scored for the shown sample.
  const comp = S.compliance && S.compliance[S.index];
  if (!comp || !S.relations) return [];
  const ids = S.relations.nodes.filter((n) => n.kind === 'furniture');
  const index = (id) => { const n = ids.find((x) => x.id === id); return n ? n.source : -1; };
  return comp.edges.map((e) => ({ ai: index(e.a), bi: index(e.b), met: e.met }));
}

function redraw(refit) {
  if (!S.room) return;
  if (refit) plan.frame = null;
  plan.draw(S.room, {
    colors: S.set.colors, classes: S.set.classes, elementColors: S.elementColors,
    selected: S.selected, locks: S.locks, edges: graphEdges(),
  });
  draw3d(refit);
  $('which').textContent = S.samples.length ? `${S.index + 1} / ${S.samples.length}` : '–';
  showEdges();
}

function select(i) {
  S.selected = i;
  redraw(false);
  showInspector();
}

function fmt(v) { return Number(v).toFixed(2); }

function showInspector() {
  const el = $('inspect');
  const i = S.selected;
  const o = S.room && S.room.objects[i];
  $('locks').hidden = !o;
  if (!o) { el.textContent = 'click an object'; el.className = 'muted'; $('relations').innerHTML = ''; return; }
  el.className = '';
  const deg = (o.angle * 180) / Math.PI;
  const node = S.relations && S.relations.nodes.find((n) => n.kind === 'furniture' && n.source === i);
  el.innerHTML = `<table>
    <tr><td>object</td><td>${i}: <b>${o.label}</b>${node ? ` — graph id ${node.id}` : ''}${o.jid ? ` (${o.jid})` : ''}</td></tr>
    <tr><td>size</td><td>${fmt(2 * o.half_size[0])} × ${fmt(2 * o.half_size[2])} × ${fmt(2 * o.half_size[1])} m (w × d × h)</td></tr>
    <tr><td>position</td><td>X ${fmt(o.translation[0])}, Y ${fmt(o.translation[2])}, height ${fmt(o.translation[1])} m</td></tr>
    <tr><td>angle</td><td>${deg.toFixed(1)}°</td></tr></table>`;
  const lk = S.locks[i] || {};
  $('lock-all').checked = ATTRS.every((a) => lk[a]);
  for (const cb of document.querySelectorAll('#locks input[data-attr]')) cb.checked = !!lk[cb.dataset.attr];
  // Relations of this object in the room's sparse graph.
  const ul = $('relations');
  ul.innerHTML = '';
  if (S.relations) {
    const me = S.relations.nodes.find((n) => n.kind === 'furniture' && n.source === i);
    if (me) {
      for (const e of S.relations.edges.filter((e) => e.a === me.id || e.b === me.id)) {
        const li = document.createElement('li');
        li.textContent = `${e.a} ${e.category}:${e.value} ${e.b}`;
        ul.appendChild(li);
      }
      if (!ul.children.length) ul.innerHTML = '<li class="muted">no relations in the sparse graph</li>';
    }
  }
}

function setLock(i, attrs, on) {
  const lk = S.locks[i] || {};
  for (const a of attrs) lk[a] = on;
  if (ATTRS.some((a) => lk[a])) S.locks[i] = lk; else delete S.locks[i];
  redraw(false);
  showInspector();
}

function turn(i, da) {
  if (i < 0 || !S.room) return;
  pushUndo();
  const o = S.room.objects[i];
  o.angle = wrapAngle(o.angle + da);
  redraw(false);
  showInspector();
  clearTimeout(turn.timer);
  turn.timer = setTimeout(refreshRelations, 300);
}

async function refreshRelations() {
  if (!S.room || !S.set || !S.set.relations) { S.relations = null; fillEdgeSelectors(); return; }
  try {
    S.relations = await postJson('/api/relations', { models: S.set.name, room: S.room });
  } catch (e) {
    S.relations = null;
  }
  fillEdgeSelectors();
  showInspector();
  redraw(false);
}

function fillEdgeSelectors() {
  const nodes = S.relations ? S.relations.nodes : [];
  for (const [id, kinds] of [['edge-a', ['furniture']], ['edge-b', ['furniture', 'wall', 'door', 'window']]]) {
    const sel = $(id), keep = sel.value;
    sel.innerHTML = '';
    for (const n of nodes.filter((n) => kinds.includes(n.kind))) sel.add(new Option(n.id, n.id));
    if ([...sel.options].some((o) => o.value === keep)) sel.value = keep;
  }
}
function fillValues() {
  const sel = $('edge-val');
  sel.innerHTML = '';
  for (const v of VALUES[$('edge-cat').value]) sel.add(new Option(v, v));
}

function readGraph() {
  const text = $('graph').value.trim();
  if (!text) return null;
  return JSON.parse(text);
}
function writeGraph(g) { $('graph').value = JSON.stringify(g, null, 1); }

function addEdge() {
  if (!S.relations) { status('no objects to relate (generate or pick a room first)', 'error'); return; }
  let g;
  try { g = readGraph(); } catch (e) { status(`graph JSON: ${e.message}`, 'error'); return; }
  if (!g) g = { object_list: [], relationships: {} };
  const furniture = S.relations.nodes.filter((n) => n.kind === 'furniture').map((n) => n.id);
  const elements = S.relations.nodes.filter((n) => n.kind !== 'furniture').map((n) => n.id);
  for (const id of furniture) if (!g.object_list.includes(id)) g.object_list.push(id);
  const cat = $('edge-cat').value, a = $('edge-a').value, b = $('edge-b').value, v = $('edge-val').value;
  if (cat === 'arch_distance') g.element_list = elements;
  g.relationships = g.relationships || {};
  (g.relationships[cat] = g.relationships[cat] || []).push([a, b, v]);
  writeGraph(g);
  status(`added ${a} ${cat}:${v} ${b}`);
}

function showEdges() {
  const ul = $('edges');
  ul.innerHTML = '';
  const comp = S.compliance && S.compliance[S.index];
  if (!comp) return;
  const met = comp.edges.filter((e) => e.met).length;
  for (const e of comp.edges) {
    const li = document.createElement('li');
    li.className = e.met ? 'met' : 'unmet';
    li.textContent = `${e.a} ${e.category}:${e.value} ${e.b}${e.met ? '' : ` (got ${e.got})`}`;
    ul.appendChild(li);
  }
  const li = document.createElement('li');
  li.className = 'muted';
  li.textContent = `${met} of ${comp.edges.length} edges met in this sample`;
  ul.prepend(li);
}

function params() {
  const steps = Math.max(0, parseInt($('steps').value, 10) || 0);
  const box = $('box-sampler').value;
  return {
    models: S.set.name,
    n: Math.max(1, parseInt($('n').value, 10) || 1),
    sampler: $('sampler').value,
    steps,
    seed: parseInt($('seed').value, 10) || 0,
    // The box stage's preset at the same step count (its own preset's default when steps is 0).
    ...(box ? { box_sampler: steps > 0 ? `${box}:${steps}` : box } : {}),
  };
}

async function pollProgress() {
  while (S.busy) {
    try {
      const p = await getJson('/api/progress');
      if (S.busy && p.running)
        status(`running ${p.running.task} (${p.running.scenes} scenes) ${(p.running.elapsed_ms / 1000).toFixed(1)} s` +
          (p.running.estimate_ms ? ` of about ${(p.running.estimate_ms / 1000).toFixed(1)} s (${Math.min(99, Math.round(100 * p.running.elapsed_ms / p.running.estimate_ms))} %)` : '') +
          ` — ${p.running.line}` +
          (p.queued ? `; ${p.queued} queued` : ''), 'busy');
      else if (S.busy) status('waiting in the queue…', 'busy');
    } catch { /* the request itself reports */ }
    await new Promise((r) => setTimeout(r, 250));
  }
}

// Runs one sampling request; the samples replace the shown ones (undo brings them back).
async function sample(body, { keptFirst = 0, keepLocks = null } = {}) {
  if (S.busy) { status('a request is running', 'busy'); return; }
  S.busy = true;
  for (const b of document.querySelectorAll('button')) if (b.id !== 'undo') b.disabled = true;
  status(`${body.task}…`, 'busy');
  pollProgress();
  try {
    const res = await postJson('/api/sample', body);
    pushUndo();
    S.samples = res.samples.map((s) => s.room);
    S.index = 0;
    S.room = clone(S.samples[0]);
    S.compliance = res.compliance ? res.compliance.samples : null;
    if (keepLocks) S.locks = keepLocks;
    else if (keptFirst > 0) { const l = {}; for (let i = 0; i < keptFirst; ++i) l[i] = { type: true, size: true, position: true, rotation: true }; S.locks = l; }
    else S.locks = {};
    S.selected = -1;
    redraw(true);
    await refreshRelations();
    const t = res.timing;
    status(`${res.task}: ${res.samples.length} samples, ${res.sampler}; pipeline ${t.pipeline_ms.toFixed(0)} ms, request ${t.handler_ms.toFixed(0)} ms` +
      (res.warnings && res.warnings.length ? ` — ${res.warnings.length} graph warnings: ${res.warnings[0]}` : ''));
  } catch (e) {
    status(e instanceof ApiError ? `${e.busy ? 'busy' : 'error'} (HTTP ${e.status}): ${e.message}` : `error: ${e.message}`, e.busy ? 'busy' : 'error');
  } finally {
    S.busy = false;
    for (const b of document.querySelectorAll('button')) b.disabled = false;
  }
}

function floorPlanRef() {
  return S.floorPlan ? S.floorPlan : S.room;
}

function lockedIndices() {
  return Object.keys(S.locks).map(Number).filter((i) => S.room && i < S.room.objects.length).sort((a, b) => a - b);
}

function showSample(k) {
  if (!S.samples.length) return;
  S.index = (k + S.samples.length) % S.samples.length;
  S.room = clone(S.samples[S.index]);
  S.selected = -1;
  redraw(false);
  refreshRelations();
  showInspector();
}

async function showFloorPlan(id) {
  const r = await getJson(`/api/rooms/${encodeURIComponent(id)}`);
  S.floorPlan = id;
  S.samples = [r.room];
  S.index = 0;
  S.room = clone(r.room);
  S.locks = {};
  S.compliance = null;
  S.selected = -1;
  redraw(true);
  refreshRelations();
  showInspector();
}

async function chooseModels(name) {
  S.set = S.models.find((m) => m.name === name);
  const rooms = await getJson(`/api/rooms?models=${encodeURIComponent(name)}`);
  const sel = $('room');
  sel.innerHTML = '';
  sel.add(new Option('(no floor plan)', ''));
  for (const r of rooms.rooms) sel.add(new Option(`${r.uid} (${r.split || r.source}, ${r.objects} objects)`, r.id));
  if (rooms.rooms.length) { sel.value = rooms.rooms[0].id; await showFloorPlan(sel.value); }
  else { S.room = null; S.floorPlan = null; }
}

function wire() {
  $('models').addEventListener('change', (e) => chooseModels(e.target.value));
  $('room').addEventListener('change', (e) => {
    if (e.target.value) showFloorPlan(e.target.value);
    else { S.floorPlan = null; S.room = { room_type: S.set.room_type, objects: [], elements: [], floor_polygon_xz: [] }; S.samples = []; redraw(true); }
  });
  $('upload').addEventListener('change', async (e) => {
    const f = e.target.files[0];
    if (!f) return;
    try {
      const r = await upload(f, S.set.name);
      for (const room of r.rooms) $('room').add(new Option(`${room.uid} (upload, ${room.objects} objects)`, room.id));
      $('room').value = r.rooms[0].id;
      await showFloorPlan(r.rooms[0].id);
      status(`uploaded ${f.name}: ${r.rooms.length} room(s)`);
    } catch (err) {
      status(`upload ${f.name}: ${err.message}`, 'error');
    }
    e.target.value = '';
  });
  $('generate').addEventListener('click', () => {
    const body = { task: 'generate', ...params() };
    if (S.floorPlan) body.room = S.floorPlan; else body.no_floor_plan = true;
    sample(body);
  });
  $('prev').addEventListener('click', () => showSample(S.index - 1));
  $('next').addEventListener('click', () => showSample(S.index + 1));
  $('lock-all').addEventListener('change', (e) => setLock(S.selected, ATTRS, e.target.checked));
  for (const cb of document.querySelectorAll('#locks input[data-attr]'))
    cb.addEventListener('change', (e) => setLock(S.selected, [cb.dataset.attr], e.target.checked));
  $('turn-left').addEventListener('click', () => turn(S.selected, -Math.PI / 12));
  $('turn-right').addEventListener('click', () => turn(S.selected, Math.PI / 12));
  $('delete').addEventListener('click', () => {
    const i = S.selected;
    if (i < 0) return;
    pushUndo();
    S.room.objects.splice(i, 1);
    const l = {};
    for (const [k, v] of Object.entries(S.locks)) { const j = Number(k); if (j < i) l[j] = v; else if (j > i) l[j - 1] = v; }
    S.locks = l;
    S.selected = -1;
    redraw(false);
    refreshRelations();
    showInspector();
  });
  // Complete: the locked objects are kept exactly (first in the request, so first in
  // every sample); the model adds and places the rest.
  $('complete').addEventListener('click', () => {
    const locked = lockedIndices();
    // Nothing locked: the rest is everything, a new layout for the floor plan.
    if (!locked.length) { $('generate').click(); return; }
    const room = clone(S.room);
    room.objects = locked.map((i) => S.room.objects[i]);
    sample({ task: 'complete', ...params(), room }, { keptFirst: locked.length });
  });
  // Rearrange: every class and size kept; locked objects keep their pose too (an edit).
  $('rearrange').addEventListener('click', () => {
    const locked = lockedIndices();
    if (!locked.length) { sample({ task: 'rearrange', ...params(), room: S.room }); return; }
    const keep = S.room.objects.map((o, i) => (S.locks[i] ? `${i}=all` : `${i}=type,size`));
    sample({ task: 'edit', ...params(), room: S.room, keep }, { keepLocks: clone(S.locks) });
  });
  // Edit: exactly the locked attributes are kept, the rest is regenerated.
  $('edit').addEventListener('click', () => {
    const keep = [];
    for (const i of lockedIndices()) {
      const attrs = ATTRS.filter((a) => S.locks[i][a]);
      if (attrs.length) keep.push(`${i}=${attrs.join(',')}`);
    }
    sample({ task: 'edit', ...params(), room: S.room, keep }, { keepLocks: clone(S.locks) });
  });
  $('undo').addEventListener('click', undo);
  document.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'TEXTAREA' || e.target.tagName === 'INPUT') return;
    if ((e.ctrlKey || e.metaKey) && e.key === 'z') { e.preventDefault(); undo(); }
    if (e.key === 'q') turn(S.selected, -Math.PI / 12);
    if (e.key === 'e') turn(S.selected, Math.PI / 12);
  });
  $('edge-cat').addEventListener('change', fillValues);
  $('edge-add').addEventListener('click', addEdge);
  $('graph-clear').addEventListener('click', () => { $('graph').value = ''; });
  $('graph-from-room').addEventListener('click', () => { if (S.relations) writeGraph(S.relations.graph); });
  $('graph-check').addEventListener('click', async () => {
    try {
      const r = await postJson('/api/graph/check', { models: S.set.name, graph: $('graph').value });
      status(`graph: ${r.nodes.filter((n) => n.kind === 'furniture').length} objects, ${r.edges.length} edges` +
        (r.warnings.length ? `; ${r.warnings.length} warnings: ${r.warnings.join(' | ')}` : '; no warnings'));
    } catch (e) { status(`graph: ${e.message}`, 'error'); }
  });
  $('graph-run').addEventListener('click', () => {
    const body = { task: 'graph', ...params(), graph: $('graph').value };
    const fp = floorPlanRef();
    if (fp) {
      if (typeof fp === 'string') body.room = fp;
      else { const r = clone(fp); r.objects = []; body.room = r; }
    } else body.no_floor_plan = true;
    sample(body);
  });
  for (const b of document.querySelectorAll('button[data-export]'))
    b.addEventListener('click', async () => {
      if (!S.room) return;
      try {
        const name = await download({ models: S.set.name, room: S.room, format: b.dataset.export, px: 768 });
        status(`downloaded ${name}`);
      } catch (e) { status(`export: ${e.message}`, 'error'); }
    });
}

async function main() {
  wire();
  fillValues();
  try {
    const m = await getJson('/api/models');
    S.models = m.models;
    S.elementColors = m.element_colors;
    for (const x of m.models) $('models').add(new Option(`${x.name} (${x.room_type})`, x.name));
    for (const s of m.samplers) {
      $('sampler').add(new Option(s, s));
      $('box-sampler').add(new Option(s, s));
    }
    $('sampler').value = 'unipc';
    try {
      const { SceneView } = await import('./view3d.js');
      scene = new SceneView($('three'), (i) => select(i));
    } catch (e) {
      $('three').textContent = `3D view unavailable: ${e.message} (run scripts/setup_web.sh for three.js)`;
    }
    await chooseModels(m.models[0].name);
    status('ready');
  } catch (e) {
    status(`cannot reach the server: ${e.message}`, 'error');
  }
  document.body.dataset.ready = '1';
}

// For the browser test: what is shown and what was drawn.
window.caslayout = {
  state: () => S,
  drawn2d: () => plan.drawn.map((d) => ({ index: d.index, label: d.label, center: d.center, corners: d.corners, color: d.color })),
  toPx: (p) => plan.toPx(p),
  meshes3d: () => (scene && scene.ok ? scene.meshes.map((m) => ({ index: m.userData.index, label: m.userData.label, position: m.position.toArray(), rotationY: m.rotation.y })) : null),
};

main();
