// The top-down view: floor polygon, walls, doors, windows, the furniture footprints
// in the class palette (docs/design/metrics.md §1) with their fronts drawn darker, as
// data/render.h draws them; +X right, +Y down. Click selects, drag moves, the wheel
// turns the selected object. `drawn` keeps what was last drawn (for tests).
import { bounds, darker, footprint, pointInPolygon, rgb, segment } from './room.js';

const ELEMENT_WIDTH = { wall: 4, door: 6, window: 6 };

export class PlanView {
  constructor(canvas, hooks) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.hooks = hooks; // {select(i), moveStart(i), move(i, dX, dY), moveEnd(i), turn(i, da)}
    this.room = null;
    this.drawn = [];
    this.frame = null;
    let drag = null;
    canvas.addEventListener('pointerdown', (ev) => {
      const p = this.toRoom(ev);
      const i = this.hit(p);
      this.hooks.select(i);
      if (i >= 0) {
        drag = { i, last: p, moved: false };
        canvas.setPointerCapture(ev.pointerId);
      }
    });
    canvas.addEventListener('pointermove', (ev) => {
      if (!drag) return;
      const p = this.toRoom(ev);
      if (!drag.moved) { this.hooks.moveStart(drag.i); drag.moved = true; }
      this.hooks.move(drag.i, p[0] - drag.last[0], p[1] - drag.last[1]);
      drag.last = p;
    });
    const end = () => { if (drag && drag.moved) this.hooks.moveEnd(drag.i); drag = null; };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('wheel', (ev) => {
      if (this.hooks.selected() < 0) return;
      ev.preventDefault();
      this.hooks.turn(this.hooks.selected(), (ev.deltaY > 0 ? 1 : -1) * (Math.PI / 36));
    }, { passive: false });
  }

  // Pixel <-> room metres. The frame fits the room when a room is first shown and
  // stays while it is edited, so a drag does not rescale the view.
  fit(room) {
    const b = bounds(room);
    const W = this.canvas.width, H = this.canvas.height, margin = 24;
    const scale = Math.min((W - 2 * margin) / Math.max(b.maxX - b.minX, 1), (H - 2 * margin) / Math.max(b.maxY - b.minY, 1));
    this.frame = { scale, cx: (b.minX + b.maxX) / 2, cy: (b.minY + b.maxY) / 2 };
  }
  toPx([X, Y]) {
    const f = this.frame;
    return [this.canvas.width / 2 + (X - f.cx) * f.scale, this.canvas.height / 2 + (Y - f.cy) * f.scale];
  }
  toRoom(ev) {
    const r = this.canvas.getBoundingClientRect();
    const px = ((ev.clientX - r.left) * this.canvas.width) / r.width;
    const py = ((ev.clientY - r.top) * this.canvas.height) / r.height;
    const f = this.frame;
    return [(px - this.canvas.width / 2) / f.scale + f.cx, (py - this.canvas.height / 2) / f.scale + f.cy];
  }
  hit(p) {
    if (!this.room) return -1;
    // Topmost first: objects are painted in ascending order of their top.
    for (let k = this.drawn.length - 1; k >= 0; --k) if (pointInPolygon(p, this.drawn[k].corners)) return this.drawn[k].index;
    return -1;
  }

  draw(room, { colors, classes, elementColors, selected = -1, locks = {}, edges = [] }) {
    this.room = room;
    if (!this.frame) this.fit(room);
    const ctx = this.ctx, W = this.canvas.width, H = this.canvas.height;
    ctx.fillStyle = '#000';
    ctx.fillRect(0, 0, W, H);
    const poly = room.floor_polygon_xz || [];
    if (poly.length >= 3) {
      ctx.beginPath();
      poly.forEach((p, k) => { const [x, y] = this.toPx(p); k ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
      ctx.closePath();
      ctx.fillStyle = '#fff';
      ctx.fill();
    }
    for (const e of room.elements || []) {
      const [a, b] = segment(e).map((p) => this.toPx(p));
      ctx.strokeStyle = rgb(elementColors[e.type] || [128, 128, 128]);
      ctx.lineWidth = ELEMENT_WIDTH[e.type] || 4;
      ctx.beginPath(); ctx.moveTo(...a); ctx.lineTo(...b); ctx.stroke();
    }
    const order = (room.objects || []).map((o, i) => i);
    order.sort((i, j) => {
      const a = room.objects[i], b = room.objects[j];
      return a.translation[1] + a.half_size[1] - (b.translation[1] + b.half_size[1]);
    });
    this.drawn = [];
    for (const i of order) {
      const o = room.objects[i];
      const ci = classes.indexOf(o.label);
      const col = ci >= 0 ? colors[ci] : [255, 0, 255];
      const corners = footprint(o);
      const px = corners.map((p) => this.toPx(p));
      ctx.beginPath();
      px.forEach(([x, y], k) => (k ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
      ctx.closePath();
      ctx.fillStyle = rgb(col);
      ctx.fill();
      ctx.strokeStyle = rgb(darker(col));
      ctx.lineWidth = 1;
      ctx.stroke();
      // Front edge (local +y side).
      ctx.strokeStyle = rgb(darker(col, 0.35));
      ctx.lineWidth = 4;
      ctx.beginPath(); ctx.moveTo(...px[2]); ctx.lineTo(...px[3]); ctx.stroke();
      const lk = locks[i];
      if (lk && (lk.type || lk.size || lk.position || lk.rotation)) {
        ctx.setLineDash([5, 3]);
        ctx.strokeStyle = '#111';
        ctx.lineWidth = 2;
        ctx.beginPath();
        px.forEach(([x, y], k) => (k ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
        ctx.closePath();
        ctx.stroke();
        ctx.setLineDash([]);
      }
      if (i === selected) {
        ctx.strokeStyle = '#ffd400';
        ctx.lineWidth = 3;
        ctx.beginPath();
        px.forEach(([x, y], k) => (k ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
        ctx.closePath();
        ctx.stroke();
      }
      const [cx, cy] = this.toPx([o.translation[0], o.translation[2]]);
      this.drawn.push({ index: i, label: o.label, corners, center: [cx, cy], color: col });
    }
    // Graph edges between furniture: green met, red unmet, grey not scored.
    for (const e of edges) {
      if (e.ai < 0 || e.bi < 0) continue;
      const A = room.objects[e.ai], B = room.objects[e.bi];
      if (!A || !B) continue;
      const a = this.toPx([A.translation[0], A.translation[2]]), b = this.toPx([B.translation[0], B.translation[2]]);
      ctx.strokeStyle = e.met === undefined ? '#888' : e.met ? '#1a9e3a' : '#d22';
      ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(...a); ctx.lineTo(...b); ctx.stroke();
    }
    ctx.font = '10px sans-serif';
    ctx.fillStyle = '#000';
    ctx.textAlign = 'center';
    for (const d of this.drawn) ctx.fillText(`${d.index}:${d.label}`, d.center[0], d.center[1] + 3);
  }
}
