// The page of `texsal view`: a textured mesh and its per-face maps, from data embedded in the
// HTML file itself (so the page opens from file:// with no network).
//
// The HTML that texsal writes holds two data elements, filled in by src/texsal/render/viewer.cpp:
//   #texsal-meta  JSON: the mesh's layout in the blob, its materials, maps, colour maps, options;
//   #texsal-blob  base64 of one little-endian buffer: per-corner positions, normals and UVs in
//                 material order, the mesh face of each drawn triangle, every map, every texture.
// The page writes its state into the DOM for tests and scripts: <html data-ready="true"> once the
// first frame is drawn, data-errors with the number of errors caught, #face-info for the picked
// face. URL parameters (?face=12&map=1&mode=blend&blend=0.5&colormap=viridis&turntable=1) set the
// starting state.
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

// ---- Geometry: one triangle per mesh face, corners in material order ----
const geometry = new THREE.BufferGeometry();
geometry.setAttribute('position', new THREE.BufferAttribute(view(Float32Array, meta.position), 3));
geometry.setAttribute('normal', new THREE.BufferAttribute(view(Int8Array, meta.normal), 3, true));
if (meta.uv) geometry.setAttribute('uv', new THREE.BufferAttribute(view(Float32Array, meta.uv), 2));
const faceOf = view(Int32Array, meta.face); // drawn triangle -> mesh face
const cornerValue = new Float32Array(faceOf.length * 3);
geometry.setAttribute('value', new THREE.BufferAttribute(cornerValue, 1));
meta.groups.forEach((g) => geometry.addGroup(3 * g.first, 3 * g.count, g.material));
geometry.computeBoundingSphere();

const maps = meta.maps.map((m) => ({ ...m, values: view(Float32Array, m.values) }));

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

const uniforms = { lut: { value: luts[meta.colormap] }, lo: { value: 0 }, hi: { value: 1 }, heat: { value: 1 } };
const materials = meta.materials.map((m) =>
  new THREE.ShaderMaterial({
    vertexShader,
    fragmentShader,
    side: THREE.DoubleSide,
    uniforms: { ...uniforms, map: { value: null }, hasMap: { value: false }, baseColor: { value: new THREE.Color(...m.color) } },
  }));

// ---- Scene ----
const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.outputColorSpace = THREE.LinearSRGBColorSpace; // the shader's colours are display colours
renderer.setPixelRatio(window.devicePixelRatio);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
const mesh = new THREE.Mesh(geometry, materials);
const center = geometry.boundingSphere.center.clone();
const radius = geometry.boundingSphere.radius || 1;
mesh.position.copy(center).negate();
const pivot = new THREE.Group(); // turns about the mesh's centre
pivot.add(mesh);
scene.add(pivot);

const camera = new THREE.PerspectiveCamera(30, 1, radius / 100, radius * 100);
function homeView() {
  // As texsal render's camera: azimuth about +y from +z, elevation above the horizontal (30 and 15
  // deg unless `texsal view --azimuth/--elevation`), the bounding sphere fitting the view.
  const az = THREE.MathUtils.degToRad(meta.home.azimuth), el = THREE.MathUtils.degToRad(meta.home.elevation);
  const d = (1.05 * radius) / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
  camera.position.set(d * Math.cos(el) * Math.sin(az), d * Math.sin(el), d * Math.cos(el) * Math.cos(az));
  controls.target.set(0, 0, 0);
  camera.lookAt(0, 0, 0);
  controls.update();
}
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;

// Fixations (from texsal gaze): spheres on the surface, radius growing with duration.
if (meta.fixations && meta.fixations.length) {
  const longest = Math.max(...meta.fixations.map((f) => f[3]));
  const ball = new THREE.SphereGeometry(1, 12, 8);
  const ink = new THREE.MeshBasicMaterial({ color: 0x111111 });
  for (const [x, y, z, duration] of meta.fixations) {
    const s = new THREE.Mesh(ball, ink);
    s.position.set(x, y, z);
    s.scale.setScalar(radius * (0.006 + 0.018 * Math.sqrt(duration / longest)));
    mesh.add(s);
  }
}

// The picked face, outlined.
const outline = new THREE.LineLoop(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x000000, depthTest: false }));
outline.renderOrder = 1;
outline.visible = false;
mesh.add(outline);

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
const state = { map: 0, mode: meta.mode, blend: meta.blend, colormap: meta.colormap, face: -1, turntable: false };

function format(v) {
  return Number.isFinite(v) ? Number(v.toPrecision(6)).toString() : String(v);
}

function setMap(k) {
  state.map = k;
  const m = maps[k];
  if (!m) return;
  for (let t = 0; t < faceOf.length; t += 1) {
    const v = m.values[faceOf[t]];
    cornerValue[3 * t] = v;
    cornerValue[3 * t + 1] = v;
    cornerValue[3 * t + 2] = v;
  }
  geometry.attributes.value.needsUpdate = true;
  ui.lo.value = format(m.lo);
  ui.hi.value = format(m.hi);
  applyRange();
}

function applyRange() {
  const lo = parseFloat(ui.lo.value), hi = parseFloat(ui.hi.value);
  uniforms.lo.value = Number.isFinite(lo) ? lo : 0;
  uniforms.hi.value = Number.isFinite(hi) ? hi : 1;
  drawColorbar();
}

function applyMode() {
  const heat = { textured: 0, heat: 1, blend: state.blend }[state.mode] ?? 1;
  uniforms.heat.value = maps.length ? heat : 0;
  ui.blend.disabled = state.mode !== 'blend';
  ui.bar.hidden = !maps.length || state.mode === 'textured';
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

function selectFace(f) {
  state.face = f;
  root.dataset.face = String(f);
  ui.info.replaceChildren();
  if (f < 0) {
    ui.info.textContent = 'Click the mesh to see a face’s values.';
    outline.visible = false;
    return;
  }
  const head = document.createElement('p');
  head.innerHTML = 'face <b id="face-index"></b>';
  head.querySelector('b').textContent = String(f);
  ui.info.appendChild(head);
  const table = document.createElement('table');
  maps.forEach((m, k) => {
    const row = table.insertRow();
    row.insertCell().textContent = m.label;
    const cell = row.insertCell();
    cell.textContent = format(m.values[f]);
    cell.dataset.mapValue = String(k);
  });
  ui.info.appendChild(table);
  // Outline the face: find its triangle among the drawn ones.
  const t = faceOf.indexOf(f);
  const pos = geometry.attributes.position.array;
  outline.geometry.setAttribute('position', new THREE.BufferAttribute(pos.slice(9 * t, 9 * t + 9), 3));
  outline.visible = true;
}

const raycaster = new THREE.Raycaster();
let down = null;
canvas.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
canvas.addEventListener('pointerup', (e) => {
  if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return; // a drag
  const r = canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObject(mesh, false)[0];
  selectFace(hit ? faceOf[hit.faceIndex] : -1);
});

maps.forEach((m, k) => ui.map.add(new Option(m.label, String(k))));
ui.map.disabled = maps.length < 2;
Object.keys(meta.colormaps).forEach((k) => ui.colormap.add(new Option(k, k)));
ui.map.addEventListener('change', () => setMap(Number(ui.map.value)));
ui.mode.addEventListener('change', () => { state.mode = ui.mode.value; applyMode(); });
ui.blend.addEventListener('input', () => { state.blend = Number(ui.blend.value); applyMode(); });
ui.colormap.addEventListener('change', () => {
  state.colormap = ui.colormap.value;
  uniforms.lut.value = luts[state.colormap];
  drawColorbar();
});
ui.lo.addEventListener('change', applyRange);
ui.hi.addEventListener('change', applyRange);
ui.reset.addEventListener('click', () => setMap(state.map));
ui.turntable.addEventListener('change', () => { state.turntable = ui.turntable.checked; });
ui.home.addEventListener('click', () => { pivot.quaternion.identity(); turned = 0; homeView(); });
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
function frame() {
  const dt = clock.getDelta();
  if (state.turntable) {
    const step = meta.turntable.deg_per_s * dt;
    turned += step;
    pivot.quaternion.premultiply(new THREE.Quaternion().setFromAxisAngle(axis, THREE.MathUtils.degToRad(step)));
    root.dataset.turntableDeg = turned.toFixed(2);
  }
  renderer.render(scene, camera);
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
  meta.materials.forEach((m, k) => {
    if (m.image < 0) return;
    const tex = new THREE.Texture(images[m.image]);
    tex.wrapS = wraps[m.wrap[0]];
    tex.wrapT = wraps[m.wrap[1]];
    tex.colorSpace = THREE.NoColorSpace;
    tex.anisotropy = renderer.capabilities.getMaxAnisotropy();
    tex.needsUpdate = true;
    materials[k].uniforms.map.value = tex;
    materials[k].uniforms.hasMap.value = true;
  });
  state.map = Math.min(Math.max(Number(params.get('map') ?? 0), 0), Math.max(maps.length - 1, 0));
  state.mode = params.get('mode') ?? state.mode;
  if (params.has('blend')) state.blend = Number(params.get('blend'));
  if (params.has('colormap') && luts[params.get('colormap')]) state.colormap = params.get('colormap');
  state.turntable = params.get('turntable') === '1';
  ui.map.value = String(state.map);
  ui.mode.value = state.mode;
  ui.blend.value = String(state.blend);
  ui.colormap.value = state.colormap;
  ui.turntable.checked = state.turntable;
  uniforms.lut.value = luts[state.colormap];
  if (maps.length) setMap(state.map);
  else ui.mode.disabled = true;
  applyMode();
  const f = Number(params.get('face') ?? -1);
  selectFace(Number.isInteger(f) && f >= 0 && f < meta.faces ? f : -1);
  resize();
  homeView();
  root.dataset.turntableDeg = '0.00';
  frame();
  renderer.setAnimationLoop(frame);
  root.dataset.readyMs = performance.now().toFixed(0); // since navigation started
  root.dataset.ready = 'true';
}

start().catch((e) => reportError(e.message || String(e)));
