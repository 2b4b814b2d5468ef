// The page of `texsal view`: a textured mesh and its per-face maps, from data embedded in the
// HTML file itself (so the page opens from file:// with no network).
//
// The HTML that texsal writes holds two data elements, filled in by src/texsal/render/viewer.cpp:
//   #texsal-meta  JSON: each model's layout in the blob (one model, or several side by side, e.g.
//                 simplify's input and output), materials, maps, colour maps, options;
//   #texsal-blob  base64 of one little-endian buffer: per-corner positions, normals and UVs in
//                 material order, the mesh face of each drawn triangle, every map, every texture.
// Maps go by label: choosing a label shows each model's map of that label (a model without one
// shows its texture), on one colour range.
// The page writes its state into the DOM for tests and scripts: <html data-ready="true"> once the
// first frame is drawn, data-errors with the number of errors caught, data-face and data-model
// and #face-info for the picked face. URL parameters
// (?face=12&model=0&map=1&mode=blend&blend=0.5&colormap=viridis&turntable=1) set the starting
// state.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const root = document.documentElement;
const errorList = document.getElementById('errors');
let errorCount = 0;

function reportError(message) {
  errorCount += 1;
  root.dataset.errors = String(errorCount);
  const li = document.createElement('li');
  li.textContent = message;
  errorList.appendChild(li);
  errorList.hidden = false;
  console.error('texsal view:', message);
}
window.addEventListener('error', (e) => reportError(e.message || String(e.error)));
window.addEventListener('unhandledrejection', (e) => reportError(String(e.reason)));

function decodeBase64(text) {
  const clean = text.replace(/\s+/g, '');
  if (typeof Uint8Array.fromBase64 === 'function') return Uint8Array.fromBase64(clean);
  const bin = atob(clean);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i += 1) out[i] = bin.charCodeAt(i);
  return out;
}

const meta = JSON.parse(document.getElementById('texsal-meta').textContent);
const blob = decodeBase64(document.getElementById('texsal-blob').textContent).buffer;
const view = (Type, [offset, count]) => new Type(blob, offset, count);

// ---- Models: one triangle per mesh face, corners in material order ----
const models = meta.models.map((m) => {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(view(Float32Array, m.position), 3));
  geometry.setAttribute('normal', new THREE.BufferAttribute(view(Int8Array, m.normal), 3, true));
  if (m.uv) geometry.setAttribute('uv', new THREE.BufferAttribute(view(Float32Array, m.uv), 2));
  const faceOf = view(Int32Array, m.face); // drawn triangle -> mesh face
  const cornerValue = new Float32Array(faceOf.length * 3);
  geometry.setAttribute('value', new THREE.BufferAttribute(cornerValue, 1));
  m.groups.forEach((g) => geometry.addGroup(3 * g.first, 3 * g.count, g.material));
  geometry.computeBoundingSphere();
  const maps = Object.fromEntries(m.maps.map((x) => [x.label, { ...x, values: view(Float32Array, x.values) }]));
  return { meta: m, geometry, faceOf, cornerValue, maps, heat: { value: 1 } };
});
// The map labels, in the order the models first name them.
const labels = [...new Set(meta.models.flatMap((m) => m.maps.map((x) => x.label)))];

function lutTexture(rgb) {
  const data = new Uint8Array(256 * 4);
  for (let i = 0; i < 256; i += 1) data.set([rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2], 255], 4 * i);
  const t = new THREE.DataTexture(data, 256, 1);
  t.magFilter = THREE.LinearFilter;
  t.needsUpdate = true;
  return t;
}
const luts = Object.fromEntries(Object.entries(meta.colormaps).map(([k, v]) => [k, lutTexture(v)]));

// ---- Materials: the texture (display-space colours, as texsal render draws them) and the heat map
// through the colour map, mixed by `heat`, shaded by a key light and a headlight, two-sided ----
const vertexShader = `
attribute float value;
varying vec2 vUv;
varying vec3 vNormal;
varying vec3 vView;
varying float vValue;
void main() {
  vUv = uv;
  vValue = value;
  vec4 mv = modelViewMatrix * vec4(position, 1.0);
  vView = -mv.xyz;
  vNormal = normalMatrix * normal;
  gl_Position = projectionMatrix * mv;
}`;
const fragmentShader = `
uniform sampler2D map;
uniform bool hasMap;
uniform vec3 baseColor;
uniform sampler2D lut;
uniform float lo;
uniform float hi;
uniform float heat;
varying vec2 vUv;
varying vec3 vNormal;
varying vec3 vView;
varying float vValue;
void main() {
  vec3 n = normalize(vNormal);
  if (!gl_FrontFacing) n = -n;
  vec3 key = normalize(vec3(-0.4, 0.8, 0.6));
  float shade = 0.3 + 0.45 * max(dot(n, key), 0.0) + 0.35 * max(dot(n, normalize(vView)), 0.0);
  vec3 surface = baseColor;
  if (hasMap) surface *= texture2D(map, vUv).rgb;
  float t = clamp((vValue - lo) / max(hi - lo, 1e-30), 0.0, 1.0);
  vec3 heatColor = texture2D(lut, vec2((t * 255.0 + 0.5) / 256.0, 0.5)).rgb;
  gl_FragColor = vec4(mix(surface, heatColor, heat) * min(shade, 1.0), 1.0);
}`;

const wraps = { repeat: THREE.RepeatWrapping, clamp: THREE.ClampToEdgeWrapping, mirror: THREE.MirroredRepeatWrapping };

function loadImage(image) {
  const url = URL.createObjectURL(new Blob([view(Uint8Array, image.bytes)], { type: image.mime }));
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => reject(new Error(`texture ${image.name} could not be decoded`));
    img.src = url;
  });
}

const shared = { lut: { value: luts[meta.colormap] }, lo: { value: 0 }, hi: { value: 1 } };
function makeMaterials(model) {
  return model.meta.materials.map((m) =>
    new THREE.ShaderMaterial({
      vertexShader,
      fragmentShader,
      side: THREE.DoubleSide,
      uniforms: { ...shared, heat: model.heat, map: { value: null }, hasMap: { value: false }, baseColor: { value: new THREE.Color(...m.color) } },
    }));
}

// ---- Scene: the models in a row across the home view, each turning about its own centre ----
const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.outputColorSpace = THREE.LinearSRGBColorSpace; // the shader's colours are display colours
renderer.setPixelRatio(window.devicePixelRatio);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
const home = { az: THREE.MathUtils.degToRad(meta.home.azimuth), el: THREE.MathUtils.degToRad(meta.home.elevation) };
const across = new THREE.Vector3(Math.cos(home.az), 0, -Math.sin(home.az)); // the home view's right
const widest = Math.max(...models.map((m) => m.geometry.boundingSphere.radius || 1));
const labelBox = document.getElementById('labels');
models.forEach((model, k) => {
  model.mesh = new THREE.Mesh(model.geometry, makeMaterials(model));
  model.mesh.userData.model = k;
  model.mesh.position.copy(model.geometry.boundingSphere.center).negate();
  model.pivot = new THREE.Group();
  model.pivot.add(model.mesh);
  model.pivot.position.copy(across).multiplyScalar(2.2 * widest * (k - (models.length - 1) / 2));
  scene.add(model.pivot);
  if (models.length > 1) {
    model.label = document.createElement('div');
    model.label.textContent = model.meta.name;
    labelBox.appendChild(model.label);
  }
});
const radius = models.length * 1.1 * widest;

const camera = new THREE.PerspectiveCamera(30, 1, radius / 100, radius * 100);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;
function homeView() {
  // As texsal render's camera: azimuth about +y from +z, elevation above the horizontal (30 and 15
  // deg unless `texsal view --azimuth/--elevation`), the models' bounding sphere fitting the view.
  const halfFov = THREE.MathUtils.degToRad(camera.fov / 2);
  const fit = Math.min(Math.tan(halfFov), Math.tan(halfFov) * camera.aspect);
  const d = (1.05 * radius) / Math.sin(Math.atan(fit));
  camera.position.set(d * Math.cos(home.el) * Math.sin(home.az), d * Math.sin(home.el), d * Math.cos(home.el) * Math.cos(home.az));
  controls.target.set(0, 0, 0);
  camera.lookAt(0, 0, 0);
  controls.update();
}

// Fixations (from texsal gaze): dark balls on the surface, radius growing with duration; a
// checkbox shows and hides them.
let fixationCount = 0;
models.forEach((model) => {
  const fixations = model.meta.fixations || [];
  if (!fixations.length) return;
  fixationCount += fixations.length;
  const longest = Math.max(...fixations.map((f) => f[3]));
  const r = model.geometry.boundingSphere.radius || 1;
  const ball = new THREE.SphereGeometry(1, 12, 8);
  const ink = new THREE.MeshBasicMaterial({ color: 0x111111 });
  for (const [x, y, z, duration] of fixations) {
    const s = new THREE.Mesh(ball, ink);
    s.position.set(x, y, z);
    s.scale.setScalar(r * (0.004 + 0.01 * Math.sqrt(duration / longest)));
    s.raycast = () => {}; // clicks go through to the face below
    s.userData.dot = true;
    model.mesh.add(s);
  }
});
const fixationToggle = document.getElementById('fixations');
document.getElementById('fixations-row').hidden = fixationCount === 0;
document.getElementById('fixation-count').textContent = String(fixationCount);
fixationToggle.addEventListener('change', () => {
  models.forEach((m) => m.mesh.children.forEach((c) => { if (c.userData.dot) c.visible = fixationToggle.checked; }));
});

// The picked face, outlined.
const outline = new THREE.LineLoop(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x000000, depthTest: false }));
outline.renderOrder = 1;
outline.visible = false;

// ---- State and controls ----
const ui = {
  map: document.getElementById('map'),
  mode: document.getElementById('mode'),
  blend: document.getElementById('blend'),
  colormap: document.getElementById('colormap'),
  lo: document.getElementById('lo'),
  hi: document.getElementById('hi'),
  reset: document.getElementById('range-reset'),
  turntable: document.getElementById('turntable'),
  home: document.getElementById('home'),
  save: document.getElementById('save'),
  info: document.getElementById('face-info'),
  bar: document.getElementById('colorbar'),
};
const params = new URLSearchParams(window.location.search || window.location.hash.slice(1));
const state = { map: 0, mode: meta.mode, blend: meta.blend, colormap: meta.colormap, model: -1, face: -1, turntable: false };

function format(v) {
  return Number.isFinite(v) ? Number(v.toPrecision(6)).toString() : String(v);
}

// Shows map `k` (by label) on every model that has it; the range spans all of them.
function setMap(k) {
  state.map = k;
  const label = labels[k];
  let lo = Infinity, hi = -Infinity;
  for (const model of models) {
    const m = model.maps[label];
    model.hasMap = Boolean(m);
    if (!m) continue;
    lo = Math.min(lo, m.lo);
    hi = Math.max(hi, m.hi);
    const { faceOf, cornerValue } = model;
    for (let t = 0; t < faceOf.length; t += 1) {
      const v = m.values[faceOf[t]];
      cornerValue[3 * t] = v;
      cornerValue[3 * t + 1] = v;
      cornerValue[3 * t + 2] = v;
    }
    model.geometry.attributes.value.needsUpdate = true;
  }
  ui.lo.value = format(lo);
  ui.hi.value = format(hi);
  applyRange();
  applyMode();
}

function applyRange() {
  const lo = parseFloat(ui.lo.value), hi = parseFloat(ui.hi.value);
  shared.lo.value = Number.isFinite(lo) ? lo : 0;
  shared.hi.value = Number.isFinite(hi) ? hi : 1;
  drawColorbar();
}

function applyMode() {
  const heat = { textured: 0, heat: 1, blend: state.blend }[state.mode] ?? 1;
  for (const model of models) model.heat.value = labels.length && model.hasMap ? heat : 0;
  ui.blend.disabled = state.mode !== 'blend';
  ui.bar.hidden = !labels.length || state.mode === 'textured';
  root.dataset.mode = state.mode;
}

function drawColorbar() {
  const ctx = ui.bar.getContext('2d');
  const rgb = meta.colormaps[state.colormap];
  const w = ui.bar.width, h = ui.bar.height;
  for (let x = 0; x < w; x += 1) {
    const i = Math.round((x / (w - 1)) * 255);
    ctx.fillStyle = `rgb(${rgb[3 * i]},${rgb[3 * i + 1]},${rgb[3 * i + 2]})`;
    ctx.fillRect(x, 0, 1, h);
  }
}

function selectFace(k, f) {
  state.model = f < 0 ? -1 : k;
  state.face = f;
  root.dataset.face = String(f);
  root.dataset.model = String(state.model);
  ui.info.replaceChildren();
  outline.removeFromParent();
  if (f < 0) {
    ui.info.textContent = 'Click the mesh to see a face’s values.';
    outline.visible = false;
    return;
  }
  const model = models[k];
  const head = document.createElement('p');
  head.innerHTML = `${models.length > 1 ? '<span id="face-model"></span>: ' : ''}face <b id="face-index"></b>`;
  head.querySelector('b').textContent = String(f);
  if (models.length > 1) head.querySelector('span').textContent = model.meta.name;
  ui.info.appendChild(head);
  const table = document.createElement('table');
  labels.forEach((label, j) => {
    const m = model.maps[label];
    if (!m) return;
    const row = table.insertRow();
    row.insertCell().textContent = label;
    const cell = row.insertCell();
    cell.textContent = format(m.values[f]);
    cell.dataset.mapValue = String(j);
  });
  ui.info.appendChild(table);
  // Outline the face: find its triangle among the drawn ones.
  const t = model.faceOf.indexOf(f);
  const pos = model.geometry.attributes.position.array;
  outline.geometry.setAttribute('position', new THREE.BufferAttribute(pos.slice(9 * t, 9 * t + 9), 3));
  outline.visible = true;
  model.mesh.add(outline);
}

const raycaster = new THREE.Raycaster();
let down = null;
canvas.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
canvas.addEventListener('pointerup', (e) => {
  if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return; // a drag
  const r = canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObjects(models.map((m) => m.mesh), false)[0];
  if (!hit) selectFace(-1, -1);
  else {
    const k = hit.object.userData.model;
    selectFace(k, models[k].faceOf[hit.faceIndex]);
  }
});

labels.forEach((label, k) => ui.map.add(new Option(label, String(k))));
ui.map.disabled = labels.length < 2;
Object.keys(meta.colormaps).forEach((k) => ui.colormap.add(new Option(k, k)));
ui.map.addEventListener('change', () => setMap(Number(ui.map.value)));
ui.mode.addEventListener('change', () => { state.mode = ui.mode.value; applyMode(); });
ui.blend.addEventListener('input', () => { state.blend = Number(ui.blend.value); applyMode(); });
ui.colormap.addEventListener('change', () => {
  state.colormap = ui.colormap.value;
  shared.lut.value = luts[state.colormap];
  drawColorbar();
});
ui.lo.addEventListener('change', applyRange);
ui.hi.addEventListener('change', applyRange);
ui.reset.addEventListener('click', () => setMap(state.map));
ui.turntable.addEventListener('change', () => { state.turntable = ui.turntable.checked; });
ui.home.addEventListener('click', () => {
  models.forEach((m) => m.pivot.quaternion.identity());
  turned = 0;
  homeView();
});
ui.save.addEventListener('click', () => {
  renderer.render(scene, camera);
  canvas.toBlob((png) => {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(png);
    a.download = `${meta.name}.png`;
    a.click();
  }, 'image/png');
});

// The study's turntable: meta.turntable.deg_per_s about meta.turntable.axis (the stimulus JSON's
// rotation; texsal's default is the paper's -15 deg/s about +y).
const axis = new THREE.Vector3(...meta.turntable.axis).normalize();
const clock = new THREE.Clock();
let turned = 0; // degrees, for tests: <html data-turntable-deg>
const top = new THREE.Vector3();
function frame() {
  const dt = clock.getDelta();
  if (state.turntable) {
    const step = meta.turntable.deg_per_s * dt;
    turned += step;
    const q = new THREE.Quaternion().setFromAxisAngle(axis, THREE.MathUtils.degToRad(step));
    models.forEach((m) => m.pivot.quaternion.premultiply(q));
    root.dataset.turntableDeg = turned.toFixed(2);
  }
  renderer.render(scene, camera);
  // Each model's name above it (with several models).
  for (const m of models) {
    if (!m.label) continue;
    const r = m.geometry.boundingSphere.radius || 1;
    top.copy(m.pivot.position).addScaledVector(camera.up, 1.1 * r).project(camera);
    m.label.style.left = `${((top.x + 1) / 2) * 100}%`;
    m.label.style.top = `${((1 - top.y) / 2) * 100}%`;
  }
}

function resize() {
  const r = canvas.parentElement.getBoundingClientRect();
  renderer.setSize(r.width, r.height, false);
  camera.aspect = r.width / Math.max(r.height, 1);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);

async function start() {
  const images = await Promise.all(meta.images.map(loadImage));
  for (const model of models) {
    model.meta.materials.forEach((m, k) => {
      if (m.image < 0) return;
      const tex = new THREE.Texture(images[m.image]);
      tex.wrapS = wraps[m.wrap[0]];
      tex.wrapT = wraps[m.wrap[1]];
      tex.colorSpace = THREE.NoColorSpace;
      tex.anisotropy = renderer.capabilities.getMaxAnisotropy();
      tex.needsUpdate = true;
      model.mesh.material[k].uniforms.map.value = tex;
      model.mesh.material[k].uniforms.hasMap.value = true;
    });
  }
  state.map = Math.min(Math.max(Number(params.get('map') ?? 0), 0), Math.max(labels.length - 1, 0));
  state.mode = params.get('mode') ?? state.mode;
  if (params.has('blend')) state.blend = Number(params.get('blend'));
  if (params.has('colormap') && luts[params.get('colormap')]) state.colormap = params.get('colormap');
  state.turntable = params.get('turntable') === '1';
  ui.map.value = String(state.map);
  ui.mode.value = state.mode;
  ui.blend.value = String(state.blend);
  ui.colormap.value = state.colormap;
  ui.turntable.checked = state.turntable;
  shared.lut.value = luts[state.colormap];
  if (labels.length) setMap(state.map);
  else ui.mode.disabled = true;
  applyMode();
  const k = Number(params.get('model') ?? 0), f = Number(params.get('face') ?? -1);
  const valid = Number.isInteger(k) && k >= 0 && k < models.length && Number.isInteger(f) && f >= 0 && f < models[k].meta.faces;
  selectFace(valid ? k : -1, valid ? f : -1);
  resize();
  homeView();
  root.dataset.turntableDeg = '0.00';
  frame();
  renderer.setAnimationLoop(frame);
  root.dataset.readyMs = performance.now().toFixed(0); // since navigation started
  root.dataset.ready = 'true';
}

start().catch((e) => reportError(e.message || String(e)));
