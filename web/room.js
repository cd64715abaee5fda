// Room geometry in the frame of the canonical room JSON (docs/data.md): translation
// [x, y_up, z], half_size [sx, sy_up, sz], angle = yaw; ground (X, Y) = (x, z).
// An object's local +x (its own left) is u = (cos a, -sin a), its front +y is
// v = (sin a, cos a) in (X, Y), as in data/layout.h.

export function footprint(o) {
  const [X, , Y] = o.translation;
  const hx = o.half_size[0], hy = o.half_size[2];
  const c = Math.cos(o.angle), s = Math.sin(o.angle);
  const u = [c, -s], v = [s, c];
  const corner = (a, b) => [X + a * hx * u[0] + b * hy * v[0], Y + a * hx * u[1] + b * hy * v[1]];
  // Counter-clockwise from back-left; corners 2 and 3 are the front edge (b = +1).
  return [corner(-1, -1), corner(1, -1), corner(1, 1), corner(-1, 1)];
}

export function segment(e) {
  const [X, , Y] = e.translation;
  const h = e.half_size[0], c = Math.cos(e.angle), s = Math.sin(e.angle);
  return [[X - h * c, Y + h * s], [X + h * c, Y - h * s]];
}

export function bounds(room) {
  const pts = [...(room.floor_polygon_xz || [])];
  for (const o of room.objects || []) pts.push(...footprint(o));
  for (const e of room.elements || []) pts.push(...segment(e));
  if (!pts.length) return { minX: -3, maxX: 3, minY: -3, maxY: 3 };
  let minX = Infinity, maxX = -Infinity, minY = Infinity, maxY = -Infinity;
  for (const [x, y] of pts) {
    minX = Math.min(minX, x); maxX = Math.max(maxX, x);
    minY = Math.min(minY, y); maxY = Math.max(maxY, y);
  }
  return { minX, maxX, minY, maxY };
}

export function pointInPolygon([x, y], poly) {
  let inside = false;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
    const [xi, yi] = poly[i], [xj, yj] = poly[j];
    if ((yi > y) !== (yj > y) && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

export const rgb = (c) => `rgb(${c[0]},${c[1]},${c[2]})`;
export const darker = (c, f = 0.55) => [Math.round(c[0] * f), Math.round(c[1] * f), Math.round(c[2] * f)];

export function wrapAngle(a) {
  while (a > Math.PI) a -= 2 * Math.PI;
  while (a < -Math.PI) a += 2 * Math.PI;
  return a;
}
