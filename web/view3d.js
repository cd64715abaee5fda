// The 3D view: the floor polygon, walls as thin boxes with doors and windows, and one
// box per object in its class colour, y up, a vertex (X, height, Y) as in the GLB
// export (infer/mesh_export.h). Orbit controls; a click selects.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { darker, segment } from './room.js';

const col = (c) => new THREE.Color(c[0] / 255, c[1] / 255, c[2] / 255);

export class SceneView {
  constructor(el, onSelect) {
    this.el = el;
    this.onSelect = onSelect;
    this.ok = false;
    this.meshes = [];
    try {
      this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    } catch (e) {
      el.textContent = `3D view unavailable (WebGL: ${e.message})`;
      return;
    }
    this.ok = true;
    const W = el.clientWidth || 560, H = el.clientHeight || 560;
    this.renderer.setSize(W, H);
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    el.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x202226);
    this.camera = new THREE.PerspectiveCamera(45, W / H, 0.05, 200);
    this.camera.position.set(4, 6, 7);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.render());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(3, 8, 5);
    this.scene.add(sun);
    this.group = new THREE.Group();
    this.scene.add(this.group);
    this.raycaster = new THREE.Raycaster();
    let down = null;
    this.renderer.domElement.addEventListener('pointerdown', (ev) => { down = [ev.clientX, ev.clientY]; });
    this.renderer.domElement.addEventListener('pointerup', (ev) => {
      if (!down || Math.hypot(ev.clientX - down[0], ev.clientY - down[1]) > 4) return;
      const r = this.renderer.domElement.getBoundingClientRect();
      const p = new THREE.Vector2(((ev.clientX - r.left) / r.width) * 2 - 1, -((ev.clientY - r.top) / r.height) * 2 + 1);
      this.raycaster.setFromCamera(p, this.camera);
      const hit = this.raycaster.intersectObjects(this.meshes, false)[0];
      this.onSelect(hit ? hit.object.userData.index : -1);
    });
    this.framed = false;
  }

  clear() {
    for (const c of [...this.group.children]) {
      this.group.remove(c);
      c.traverse((o) => { if (o.geometry) o.geometry.dispose(); if (o.material) o.material.dispose(); });
    }
    this.meshes = [];
  }

  draw(room, { colors, classes, elementColors, selected = -1, refit = false }) {
    if (!this.ok) return;
    this.clear();
    const poly = room.floor_polygon_xz || [];
    if (poly.length >= 3) {
      const shape = new THREE.Shape(poly.map(([x, y]) => new THREE.Vector2(x, -y)));
      const floor = new THREE.Mesh(new THREE.ShapeGeometry(shape), new THREE.MeshStandardMaterial({ color: 0xdddddd, side: THREE.DoubleSide }));
      floor.rotation.x = -Math.PI / 2;
      this.group.add(floor);
    }
    for (const e of room.elements || []) {
      const [a, b] = segment(e);
      const len = Math.hypot(b[0] - a[0], b[1] - a[1]);
      const h = 2 * e.half_size[1];
      const thick = e.type === 'wall' ? 0.06 : 0.1;
      const c = elementColors[e.type] || [128, 128, 128];
      const m = new THREE.Mesh(new THREE.BoxGeometry(len, h, thick),
        new THREE.MeshStandardMaterial({ color: col(c), transparent: e.type === 'wall', opacity: e.type === 'wall' ? 0.45 : 1 }));
      m.position.set(e.translation[0], e.translation[1], e.translation[2]);
      m.rotation.y = e.angle;
      this.group.add(m);
    }
    (room.objects || []).forEach((o, i) => {
      const ci = classes.indexOf(o.label);
      const c = ci >= 0 ? colors[ci] : [255, 0, 255];
      const [sx, sy, sz] = o.half_size;
      const m = new THREE.Mesh(new THREE.BoxGeometry(2 * sx, 2 * sy, 2 * sz),
        new THREE.MeshStandardMaterial({ color: col(c), emissive: i === selected ? 0x665500 : 0x000000 }));
      m.position.set(o.translation[0], o.translation[1], o.translation[2]);
      m.rotation.y = o.angle;
      m.userData = { index: i, label: o.label };
      // The front face (local +z of the box = the object's +y) in a darker shade.
      const front = new THREE.Mesh(new THREE.BoxGeometry(2 * sx * 0.9, 2 * sy * 0.9, 0.02),
        new THREE.MeshStandardMaterial({ color: col(darker(c, 0.4)) }));
      front.position.set(0, 0, sz + 0.01);
      m.add(front);
      this.group.add(m);
      this.meshes.push(m);
    });
    if (!this.framed || refit) {
      const box = new THREE.Box3().setFromObject(this.group);
      const c = box.getCenter(new THREE.Vector3());
      const r = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1);
      this.controls.target.copy(c);
      this.camera.position.set(c.x + r * 0.6, c.y + r * 1.6, c.z + r * 1.5);
      this.controls.update();
      this.framed = true;
    }
    this.render();
  }

  render() { if (this.ok) this.renderer.render(this.scene, this.camera); }
}
