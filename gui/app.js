// The interactive action visualization of pbd serve (paper Sec. III-D, Fig. 2).
//
// What it draws, from GET /api/state and the event stream /api/events:
// - the table (not interactive) and the world's objects (grey boxes; draggable in simulation),
// - the landmarks as green transparent boxes (markers flat),
// - the robot's links (URDF primitives) at the current configuration, live during execution,
// - each step of the current action: an orange gripper per arm (open or closed as
//   demonstrated; darker along the action's progression, as the paper's users asked
//   in its Sec. VI-B5), a yellow arrow to its landmark when the pose is relative, thin
//   grey lines between consecutive poses of an arm, and the step number.
// Interaction: hover highlights; right-click a pose: "Reference frame" (landmarks, current
// one marked), "Move to current arm configuration", "Delete"; right-click a landmark:
// "Delete"; click a pose or object: a 6-DoF gizmo (TransformControls) to drag and rotate.
// Extras: grippers red when their step is not reachable now (GET /api/reachability),
// "Move arm here" on a pose, the step list in the side panel selects a step's gripper,
// and the step selected or hovered (in the list or its gripper) previews its arm: a
// translucent blue arm at that step's IK solution ("Preview arm" in the panel turns it
// off); an unreachable step shows none and the panel says why.
// Every change goes to the server; the picture is redrawn from the state it sends back,
// so several browsers always show the same session.
import * as THREE from 'three';
import { OrbitControls } from 'three/controls/OrbitControls.js';
import { TransformControls } from 'three/controls/TransformControls.js';
import { showQuestion } from './confirm.js';

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);  // the robot's frames are z-up (REP 103)

const token = new URLSearchParams(location.search).get('token');
const withToken = (url) => (token ? url + (url.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token) : url);

// ---- three.js set-up --------------------------------------------------------------------
const view = document.getElementById('view');
// Render on demand: only after something changed (a state, the robot, the camera, a
// hover). A software-rendered or battery-powered browser then idles between changes.
let needsRender = true;
const requestRender = () => { needsRender = true; };
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xdde3ea);
const camera = new THREE.PerspectiveCamera(50, 1, 0.02, 50);
// Across the table from the robot, a little to its right: the view of the paper's Fig. 2.
camera.position.set(1.85, -1.25, 1.75);
const orbit = new OrbitControls(camera, renderer.domElement);
orbit.target.set(0.45, 0, 0.8);
orbit.update();
scene.add(new THREE.HemisphereLight(0xffffff, 0x808080, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(1, -1, 3);
scene.add(sun);
const floor = new THREE.GridHelper(4, 20, 0x999999, 0xbbbbbb);
floor.rotation.x = Math.PI / 2;
scene.add(floor);

const robotGroup = new THREE.Group();   // links, updated in place
const worldGroup = new THREE.Group();   // table and objects
const actionGroup = new THREE.Group();  // landmarks and steps of the current action
const ghostGroup = new THREE.Group();   // the arm preview of the selected or hovered step
scene.add(robotGroup, worldGroup, actionGroup, ghostGroup);

const gizmo = new TransformControls(camera, renderer.domElement);
gizmo.setSize(0.7);
scene.add(gizmo.getHelper());
const gizmoTarget = new THREE.Object3D();  // what the gizmo moves; its owner is in gizmoOwner
scene.add(gizmoTarget);
let gizmoOwner = null;  // {kind: 'step'|'object'|'hand', ...}
gizmo.attach(gizmoTarget);
gizmo.enabled = false;
gizmo.getHelper().visible = false;

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  needsRender = true;
}
window.addEventListener('resize', resize);
resize();
renderer.setAnimationLoop(() => {
  if (!needsRender) return;
  needsRender = false;
  renderer.render(scene, camera);
});
orbit.addEventListener('change', requestRender);
gizmo.addEventListener('change', requestRender);

// ---- helpers ------------------------------------------------------------------------------
function poseMatrix(p) {
  const m = new THREE.Matrix4();
  m.compose(new THREE.Vector3(...p.position),
            new THREE.Quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w),
            new THREE.Vector3(1, 1, 1));
  return m;
}
function setPose(obj, p) {
  poseMatrix(p).decompose(obj.position, obj.quaternion, obj.scale);
}
function poseOf(obj) {
  obj.updateMatrixWorld();
  const pos = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
  obj.matrixWorld.decompose(pos, q, s);
  return { position: [pos.x, pos.y, pos.z], orientation: { x: q.x, y: q.y, z: q.z, w: q.w } };
}
function shapeMesh(shape, material) {
  let geometry;
  if (shape.type === 'box') geometry = new THREE.BoxGeometry(...shape.size);
  else if (shape.type === 'sphere') geometry = new THREE.SphereGeometry(shape.radius, 16, 12);
  else {
    // URDF cylinders run along z; three's along y.
    geometry = new THREE.CylinderGeometry(shape.radius, shape.radius, shape.length, 20);
    geometry.rotateX(Math.PI / 2);
  }
  const mesh = new THREE.Mesh(geometry, material);
  setPose(mesh, shape.origin);
  return mesh;
}
function label(text, color = '#000') {
  const canvas = document.createElement('canvas');
  canvas.width = 64; canvas.height = 64;
  const g = canvas.getContext('2d');
  g.fillStyle = 'rgba(255,255,255,0.85)';
  g.beginPath(); g.arc(32, 32, 28, 0, 2 * Math.PI); g.fill();
  g.fillStyle = color; g.font = 'bold 36px sans-serif'; g.textAlign = 'center'; g.textBaseline = 'middle';
  g.fillText(text, 32, 34);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(canvas), depthTest: false }));
  sprite.scale.set(0.035, 0.035, 1);
  sprite.renderOrder = 5;
  return sprite;
}
function disposeChildren(group) {
  for (const c of [...group.children]) {
    c.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
    group.remove(c);
  }
}

async function api(method, path, body) {
  const res = await fetch(withToken(path), {
    method, headers: { 'Content-Type': 'application/json' }, body: body === undefined ? undefined : JSON.stringify(body),
  });
  const data = await res.json().catch(() => ({ error: 'reply of ' + path + ' is not JSON' }));
  const err = document.getElementById('error');
  if (!res.ok) {
    err.textContent = data.error || ('HTTP ' + res.status);
    if (!data.sentence) sayLine(data.error || ('HTTP ' + res.status), true);
  } else err.textContent = '';
  return { ok: res.ok, status: res.status, data };
}

// ---- state ----------------------------------------------------------------------------------
let model = null;        // GET /api/robot/model
let state = null;        // latest "state"
const linkObjects = new Map();
const interactive = [];  // meshes the pointer can hit: {userData.pick = {...}}
const counts = { landmarks: 0, objects: 0, grippers: 0, arrows: 0, lines: 0, numbers: 0, robotLinks: 0, unreachable: 0 };

function buildRobot() {
  const material = new THREE.MeshStandardMaterial({ color: 0x9aa3ad, roughness: 0.7 });
  // Each hand its own material: hovering one highlights that hand, not the whole robot.
  const hands = { right: material.clone(), left: material.clone() };
  for (const link of model.links) {
    const g = new THREE.Group();
    g.name = link.name;
    const hand = link.name.includes('gripper') || link.name.includes('wrist');
    const arm = link.name.startsWith('r_') ? 'right' : 'left';
    for (const s of link.shapes) {
      const m = shapeMesh(s, hand ? hands[arm] : material);
      if (hand) {
        // The robot's own hands: click to drag them (demonstration in simulation).
        m.userData.pick = { kind: 'hand', arm };
        interactive.push(m);
      }
      g.add(m);
    }
    robotGroup.add(g);
    linkObjects.set(link.name, g);
  }
  counts.robotLinks = linkObjects.size;
}

function updateRobot(robot) {
  requestRender();
  for (const [name, pose] of Object.entries(robot.links)) {
    const g = linkObjects.get(name);
    if (g) setPose(g, pose);
  }
}

function gripperModel(arm, gripper, color) {
  const g = new THREE.Group();
  const material = new THREE.MeshStandardMaterial({ color, roughness: 0.5, emissive: 0x000000 });
  for (const s of model.grippers[arm][gripper]) g.add(shapeMesh(s, material));
  return g;
}

function drawTable(t) {
  // The table plane: a thin top at the surface (the pose is its centre) on four legs.
  const wood = new THREE.MeshStandardMaterial({ color: 0xb08a5a, roughness: 0.9 });
  const table = new THREE.Group();
  const top = new THREE.Mesh(new THREE.BoxGeometry(t.size[0], t.size[1], 0.03), wood);
  top.position.z = -0.015;
  table.add(top);
  for (const sx of [-1, 1]) for (const sy of [-1, 1]) {
    const leg = new THREE.Mesh(new THREE.BoxGeometry(0.04, 0.04, t.size[2]), wood);
    leg.position.set(sx * (t.size[0] / 2 - 0.04), sy * (t.size[1] / 2 - 0.04), -t.size[2] / 2);
    table.add(leg);
  }
  setPose(table, t.pose);
  table.name = 'table';
  worldGroup.add(table);
}

function drawWorld(world) {
  for (let i = interactive.length - 1; i >= 0; --i)
    if (interactive[i].userData.pick.kind === 'object') interactive.splice(i, 1);
  disposeChildren(worldGroup);
  const t = world.table;
  // A real robot's world (`pbd serve --robot ros`) has no table model: only the perceived landmarks.
  if (t) drawTable(t);
  counts.objects = 0;
  for (const o of world.objects) {
    const m = new THREE.Mesh(new THREE.BoxGeometry(...o.size.map((v) => v * 0.98)),
                             new THREE.MeshStandardMaterial({ color: 0x5c6f86, emissive: 0x000000 }));
    setPose(m, o.pose);
    m.userData.pick = { kind: 'object', name: o.name };
    interactive.push(m);
    worldGroup.add(m);
    ++counts.objects;
  }
}

function drawAction(s) {
  for (let i = interactive.length - 1; i >= 0; --i)
    if (['step', 'landmark'].includes(interactive[i].userData.pick.kind)) interactive.splice(i, 1);
  disposeChildren(actionGroup);
  counts.landmarks = counts.grippers = counts.arrows = counts.lines = counts.numbers = 0;
  const action = s.current_action;
  // The action's landmarks L_d; before its first saved pose, the ones just perceived.
  const landmarks = action && action.landmarks.length ? action.landmarks : s.world_landmarks;
  const landmarkPose = {};
  for (const l of landmarks) {
    landmarkPose[l.name] = l.pose;
    const flat = l.type === 'marker';
    const size = flat ? [0.08, 0.08, 0.005] : l.dimensions;
    const m = new THREE.Mesh(new THREE.BoxGeometry(...size),
                             new THREE.MeshStandardMaterial({ color: 0x22cc44, transparent: true, opacity: 0.45,
                                                              emissive: 0x000000, depthWrite: false }));
    setPose(m, l.pose);
    m.userData.pick = { kind: 'landmark', name: l.name, deletable: !!(action && action.landmarks.length) };
    interactive.push(m);
    actionGroup.add(m);
    ++counts.landmarks;
  }
  const list = document.getElementById('steps');
  list.innerHTML = '';
  if (!action) return;
  const n = action.steps.length;
  const previous = { right: null, left: null };
  listHover = null;  // the list is new: no item is under the pointer until it moves
  action.steps.forEach((step, k) => {
    const li = document.createElement('li');
    li.dataset.step = k;
    li.onclick = () => selectStep(k, 'right');
    const selected = gizmoOwner && gizmoOwner.kind === 'step' && gizmoOwner.step === k;
    if (selected) li.className = 'selected';
    // One entry per arm: click selects that arm's pose, hover previews it.
    for (const arm of ['right', 'left']) {
      const span = document.createElement('span');
      span.className = 'arm' + (selected && gizmoOwner.arm === arm ? ' selected' : '');
      span.dataset.arm = arm;
      span.textContent = `${arm}: ${step[arm].frame}, ${step[arm].gripper}`;
      span.onclick = (e) => { e.stopPropagation(); selectStep(k, arm); };
      span.onmouseenter = () => { listHover = { step: k, arm }; updateGhost(); };
      span.onmouseleave = () => { listHover = null; updateGhost(); };
      li.append(span, arm === 'right' ? '; ' : '');
    }
    list.appendChild(li);
    for (const arm of ['right', 'left']) {
      const a = step[arm];
      if (!a.absolute) continue;
      // Orange, darker along the progression of the action.
      const color = new THREE.Color().setHSL(0.08, 1.0, 0.62 - 0.25 * (n > 1 ? k / (n - 1) : 0));
      const g = gripperModel(arm, a.gripper, color);
      setPose(g, a.absolute);
      g.userData.step = k;
      g.userData.arm = arm;
      g.traverse((o) => { if (o.isMesh) { o.userData.pick = { kind: 'step', step: k, arm, frame: a.frame }; interactive.push(o); } });
      actionGroup.add(g);
      ++counts.grippers;
      const here = new THREE.Vector3(...a.absolute.position);
      const num = label(String(k + 1));
      num.position.copy(here).add(new THREE.Vector3(0, 0, 0.06));
      num.userData.stepNumber = k + 1;
      actionGroup.add(num);
      ++counts.numbers;
      if (a.frame !== 'base' && landmarkPose[a.frame]) {
        const to = new THREE.Vector3(...landmarkPose[a.frame].position);
        const d = to.clone().sub(here);
        const arrow = new THREE.ArrowHelper(d.clone().normalize(), here, d.length(), 0xffd400, 0.025, 0.012);
        arrow.userData.arrow = true;
        actionGroup.add(arrow);
        ++counts.arrows;
      }
      if (previous[arm]) {
        const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints([previous[arm], here]),
                                    new THREE.LineBasicMaterial({ color: 0x777777 }));
        actionGroup.add(line);
        ++counts.lines;
      }
      previous[arm] = here;
    }
  });
}

function drawPanel(s) {
  const ul = document.getElementById('actions');
  ul.innerHTML = '';
  s.actions.forEach((a, i) => {
    const li = document.createElement('li');
    li.textContent = `${a.name} (${a.num_steps} steps)`;
    li.dataset.id = a.id;
    if (i === s.current_index) li.className = 'current';
    li.onclick = () => api('POST', '/api/select_action', { id: a.id });
    ul.appendChild(li);
  });
  document.getElementById('redo').disabled = !s.can_redo;
}

function applyState(s) {
  state = s;
  requestRender();
  drawWorld(s.world);
  drawAction(s);
  drawPanel(s);
  showQuestion(s.question, (answer) => api('POST', '/api/answer', { answer }));
  updateRobot(s.robot);
  if (gizmoOwner && !gizmo.dragging) placeGizmo();
  refreshReachability();
}

// Each gripper coloured by whether its step is reachable now (IK against the landmarks
// perceived now): red when not, with the reason in the step list. Asked for after the
// paper by later PbD systems (issue 8); skipped while executing.
let reach = null;
let reachRequest = 0;
async function refreshReachability() {
  const mine = ++reachRequest;
  if (!state || !state.current_action || !state.current_action.steps.length || state.executing) {
    reach = null;
    colourReachability();
    return;
  }
  const res = await fetch(withToken('/api/reachability'));
  if (mine !== reachRequest) return;  // a newer state asked again
  reach = res.ok ? await res.json() : null;
  colourReachability();
}
function colourReachability() {
  colourGrippers();
  updateGhost();
}
function colourGrippers() {
  requestRender();
  counts.unreachable = 0;
  const items = document.querySelectorAll('#steps li');
  items.forEach((li) => { li.title = ''; li.style.color = ''; });
  if (!reach || !state || !state.current_action || reach.steps.length !== state.current_action.steps.length) return;
  for (const g of actionGroup.children) {
    if (g.userData.step === undefined) continue;
    const r = reach.steps[g.userData.step][g.userData.arm];
    if (!r || r.reachable) continue;
    ++counts.unreachable;
    g.traverse((o) => { if (o.isMesh) o.material.color.setHex(0xd62020); });
    const li = items[g.userData.step];
    if (li) { li.style.color = '#b00'; li.title += `${g.userData.arm} arm unreachable now: ${r.reason}\n`; }
  }
}

// ---- arm preview ------------------------------------------------------------------------------
// The arm of the step selected (gizmo) or hovered (gripper or step list), posed at that
// step's IK solution now: the links /api/reachability gives per reachable step, drawn
// with the robot's own link shapes in a translucent blue (the live robot is grey, the
// grippers orange or red). Later PbD systems added it (issue 8): a person sees before
// executing how the arm will stand at each step.
const ghosts = {};  // arm -> {group, links: Map(name -> Group)}
let sceneHover = null, listHover = null;  // {step, arm}
let ghostShown = null;                    // {step, arm} while a preview is visible
const previewToggle = document.getElementById('preview-arm');
previewToggle.onchange = () => updateGhost();
function ghostFor(arm, linkNames) {
  if (!ghosts[arm]) {
    // Translucent where it is in front; fainter through whatever hides it (the preview
    // mostly overlaps the live arm and sits inside the step's gripper).
    const solid = new THREE.MeshStandardMaterial({ color: 0x2f7dff, emissive: 0x0b2b66, roughness: 0.4,
                                                   transparent: true, opacity: 0.5, depthWrite: false,
                                                   // in front of the live link it coincides with (no stripes)
                                                   polygonOffset: true, polygonOffsetFactor: -2, polygonOffsetUnits: -2 });
    const xray = new THREE.MeshBasicMaterial({ color: 0x2f7dff, transparent: true, opacity: 0.16,
                                               depthTest: false, depthWrite: false });
    const group = new THREE.Group();
    group.name = 'ghost ' + arm;
    const links = new Map();
    for (const link of model.links) {
      if (!linkNames.includes(link.name)) continue;
      const g = new THREE.Group();
      g.name = link.name;
      for (const shape of link.shapes) {
        g.add(shapeMesh(shape, solid));
        const through = shapeMesh(shape, xray);
        through.renderOrder = 3;
        g.add(through);
      }
      group.add(g);
      links.set(link.name, g);
    }
    group.visible = false;
    ghostGroup.add(group);
    ghosts[arm] = { group, links };
  }
  return ghosts[arm];
}
function updateGhost() {
  requestRender();
  for (const g of Object.values(ghosts)) g.group.visible = false;
  ghostShown = null;
  const info = document.getElementById('preview-info');
  info.className = '';
  const action = state && state.current_action;
  const selected = gizmoOwner && gizmoOwner.kind === 'step' ? gizmoOwner : null;
  const target = sceneHover || listHover || selected;
  if (!action || !action.steps.length) { info.textContent = ''; return; }
  if (!target || target.step >= action.steps.length) {
    info.textContent = 'Hover or click a step to preview the arm at its IK solution.';
    return;
  }
  const what = `Step ${target.step + 1}, ${target.arm} arm: `;
  if (state.executing) { info.textContent = what + 'executing (no preview)'; return; }
  const r = reach && reach.steps.length === action.steps.length ? reach.steps[target.step][target.arm] : null;
  if (!r) { info.textContent = what + 'reachability not known yet'; return; }
  if (!r.reachable) {
    info.textContent = what + 'not reachable now: ' + r.reason;
    info.className = 'unreachable';
    return;
  }
  if (!previewToggle.checked) { info.textContent = what + 'reachable (preview off)'; return; }
  const ghost = ghostFor(target.arm, Object.keys(r.links));
  for (const [name, pose] of Object.entries(r.links)) {
    const g = ghost.links.get(name);
    if (g) setPose(g, pose);
  }
  ghost.group.visible = true;
  ghostShown = { step: target.step, arm: target.arm };
  info.textContent = what + 'reachable; the blue arm is its IK solution now';
}

function sayLine(text, refused) {
  const div = document.createElement('div');
  div.textContent = text;
  if (refused) div.className = 'refused';
  const said = document.getElementById('said');
  said.appendChild(div);
  said.scrollTop = said.scrollHeight;
}

// ---- gizmo ----------------------------------------------------------------------------------
function ownerPose() {
  if (!gizmoOwner || !state) return null;
  if (gizmoOwner.kind === 'step') {
    const step = state.current_action && state.current_action.steps[gizmoOwner.step];
    return step ? step[gizmoOwner.arm].absolute : null;
  }
  if (gizmoOwner.kind === 'object') {
    const o = state.world.objects.find((x) => x.name === gizmoOwner.name);
    return o ? o.pose : null;
  }
  if (gizmoOwner.kind === 'hand') return state.robot.end_effectors[gizmoOwner.arm];
  return null;
}
function placeGizmo() {
  requestRender();
  const p = ownerPose();
  if (!p) { detachGizmo(); return; }
  setPose(gizmoTarget, p);
  gizmo.enabled = true;
  gizmo.getHelper().visible = true;
}
function attachGizmo(owner) {
  gizmoOwner = owner;
  placeGizmo();
  if (state) { drawAction(state); colourGrippers(); }
  updateGhost();
}
function detachGizmo() {
  requestRender();
  gizmoOwner = null;
  gizmo.enabled = false;
  gizmo.getHelper().visible = false;
  updateGhost();
}
function selectStep(step, arm) { attachGizmo({ kind: 'step', step, arm }); }

gizmo.addEventListener('dragging-changed', async (e) => {
  orbit.enabled = !e.value;
  if (e.value || !gizmoOwner) return;
  const pose = poseOf(gizmoTarget);
  if (gizmoOwner.kind === 'step')
    await api('POST', '/api/edit', { kind: 'set_absolute_pose', step: gizmoOwner.step, arm: gizmoOwner.arm, pose });
  else if (gizmoOwner.kind === 'object') await api('POST', '/api/world/move', { name: gizmoOwner.name, pose });
  else if (gizmoOwner.kind === 'hand') await api('POST', '/api/arm/pose', { arm: gizmoOwner.arm, pose });
  placeGizmo();  // back to where the server says it is (a refused move snaps back)
});
document.getElementById('gizmo-mode').onclick = (e) => {
  const next = gizmo.getMode() === 'translate' ? 'rotate' : 'translate';
  gizmo.setMode(next);
  e.target.textContent = 'Gizmo: ' + next;
};
document.getElementById('drag-right').onclick = () => attachGizmo({ kind: 'hand', arm: 'right' });
document.getElementById('drag-left').onclick = () => attachGizmo({ kind: 'hand', arm: 'left' });
// Each press a new situation: seeds 1, 2, ... (the same sequence in every page, so a
// scripted session can be replayed).
let shuffles = 0;
document.getElementById('shuffle').onclick = () => api('POST', '/api/world/shuffle', { seed: ++shuffles });
document.getElementById('redo').onclick = () => api('POST', '/api/redo', {});

// ---- picking, hover and menus -----------------------------------------------------------------
const raycaster = new THREE.Raycaster();
// The nearest interactive mesh under the pointer whose kind is in `kinds` (all when
// omitted): a click goes through a landmark's transparent box to the object inside it.
function pick(event, kinds) {
  const r = renderer.domElement.getBoundingClientRect();
  const ndc = new THREE.Vector2(((event.clientX - r.left) / r.width) * 2 - 1, -((event.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hits = raycaster.intersectObjects(interactive, false)
    .filter((h) => !kinds || kinds.includes(h.object.userData.pick.kind));
  return hits.length ? hits[0].object : null;
}
let hovered = null;
function highlight(mesh, on) {
  const group = mesh.userData.pick.kind === 'step' ? mesh.parent : null;
  const meshes = group ? group.children : [mesh];
  for (const m of meshes) if (m.material && m.material.emissive) m.material.emissive.setHex(on ? 0x444444 : 0x000000);
  requestRender();
}
renderer.domElement.addEventListener('pointermove', (e) => {
  if (gizmo.dragging) return;
  const hit = pick(e);
  if (hit === hovered) return;
  if (hovered) highlight(hovered, false);
  hovered = hit;
  if (hovered) highlight(hovered, true);
  renderer.domElement.style.cursor = hovered ? 'pointer' : '';
  const p = hovered && hovered.userData.pick;
  sceneHover = p && p.kind === 'step' ? { step: p.step, arm: p.arm } : null;
  updateGhost();
});
renderer.domElement.addEventListener('pointerleave', () => {
  if (!sceneHover) return;
  sceneHover = null;
  updateGhost();
});
let downAt = null;
renderer.domElement.addEventListener('pointerdown', (e) => { downAt = [e.clientX, e.clientY]; });
renderer.domElement.addEventListener('click', (e) => {
  if (!downAt || Math.hypot(e.clientX - downAt[0], e.clientY - downAt[1]) > 4) return;  // an orbit drag
  // A press on the gizmo's handles is the gizmo's (its axis stays set after it is hidden: not then).
  if (gizmo.dragging || (gizmo.enabled && gizmo.axis)) return;
  const hit = pick(e, ['step', 'object', 'hand']);
  hideMenu();
  if (!hit) { detachGizmo(); if (state) { drawAction(state); colourGrippers(); } return; }
  const p = hit.userData.pick;
  if (p.kind === 'step') selectStep(p.step, p.arm);
  else if (p.kind === 'object') attachGizmo({ kind: 'object', name: p.name });
  else if (p.kind === 'hand') attachGizmo({ kind: 'hand', arm: p.arm });
});
const menu = document.getElementById('menu');
function hideMenu() { menu.hidden = true; menu.innerHTML = ''; }
function menuItem(text, onClick, cls = 'item') {
  const d = document.createElement('div');
  d.className = cls;
  d.textContent = text;
  if (onClick) d.onclick = () => { hideMenu(); onClick(); };
  menu.appendChild(d);
  return d;
}
renderer.domElement.addEventListener('contextmenu', (e) => {
  e.preventDefault();
  hideMenu();
  const hit = pick(e, ['step', 'landmark']);
  if (!hit) return;
  const p = hit.userData.pick;
  if (p.kind === 'step') {
    menuItem(`Step ${p.step + 1}, ${p.arm} arm`, null, 'title');
    menuItem('Reference frame', null, 'title');
    const names = ['base', ...(state.current_action ? state.current_action.landmarks.map((l) => l.name) : [])];
    for (const name of names) {
      menuItem((name === p.frame ? '✓ ' : '   ') + name,
               () => api('POST', '/api/edit', { kind: 'change_reference_frame', step: p.step, arm: p.arm, frame: name }),
               'item sub').dataset.frame = name;
    }
    menuItem('Move to current arm configuration',
             () => api('POST', '/api/edit', { kind: 'move_to_current_arm', step: p.step, arm: p.arm }));
    menuItem('Delete', () => api('POST', '/api/edit', { kind: 'delete_step', step: p.step }));
    // Simulation: put the (released) arm where this pose is now.
    menuItem('Move arm here', () => {
      const a = state.current_action.steps[p.step][p.arm];
      const r = reach && reach.steps[p.step] && reach.steps[p.step][p.arm];
      api('POST', '/api/arm/pose', { arm: p.arm, pose: (r && r.target) || a.absolute });
    });
  } else if (p.kind === 'landmark') {
    menuItem(`Landmark ${p.name}`, null, 'title');
    if (p.deletable) menuItem('Delete', () => api('POST', '/api/edit', { kind: 'delete_landmark', landmark: p.name }));
    else menuItem('(perceived; not yet part of the action)', null, 'title');
  } else return;
  menu.style.left = e.clientX + 'px';
  menu.style.top = e.clientY + 'px';
  menu.hidden = false;
});
window.addEventListener('keydown', (e) => { if (e.key === 'Escape') { hideMenu(); detachGizmo(); } });

// ---- start ------------------------------------------------------------------------------------
async function start() {
  model = (await api('GET', '/api/robot/model')).data;
  buildRobot();
  const commands = (await api('GET', '/api/commands')).data;
  const box = document.getElementById('commands');
  for (const c of commands) {
    const b = document.createElement('button');
    b.textContent = c.phrase;
    b.dataset.command = c.id;
    b.onclick = () => api('POST', '/api/command', { command: c.id });
    box.appendChild(b);
  }
  applyState((await api('GET', '/api/state')).data);
  const events = new EventSource(withToken('/api/events'));
  events.addEventListener('state', (e) => applyState(JSON.parse(e.data)));
  events.addEventListener('robot', (e) => {
    const r = JSON.parse(e.data);
    if (state) state.robot = r;
    updateRobot(r);
    if (gizmoOwner && gizmoOwner.kind === 'hand' && !gizmo.dragging) placeGizmo();
  });
  events.addEventListener('response', (e) => {
    const r = JSON.parse(e.data);
    sayLine(r.sentence, r.outcome === 'refused');
  });
  events.addEventListener('progress', (e) => {
    const p = JSON.parse(e.data);
    document.getElementById('progress').textContent =
      p.phase === 'finished' ? '' : `step ${p.step} of ${p.num_steps}: ${p.phase}${p.detail ? ' (' + p.detail + ')' : ''}`;
  });
  window.pbdScene.ready = true;
}

// Test hook (browser tests): what the scene holds, and where things are on screen.
window.pbdScene = {
  ready: false,
  counts: () => ({ ...counts }),
  reachability: () => reach,
  // The arm preview: which step and arm it shows and where its wrist link (the frame arm
  // states are recorded in) is in the scene, or only the panel's sentence when hidden.
  ghost() {
    const info = document.getElementById('preview-info').textContent;
    if (!ghostShown) return { visible: false, info };
    const g = ghosts[ghostShown.arm];
    const wrist = g.links.get(model.end_effector_frames[ghostShown.arm]);
    const p = wrist ? wrist.getWorldPosition(new THREE.Vector3()) : null;
    return { visible: g.group.visible, ...ghostShown, links: g.links.size, wrist: p && [p.x, p.y, p.z], info };
  },
  state: () => state,
  said: () => [...document.querySelectorAll('#said div')].map((d) => d.textContent),
  // Page coordinates of the centre of step `step`'s gripper of `arm` (or a landmark / object by name).
  screenPosition(kind, key, arm = 'right') {
    let target = null;
    if (kind === 'step') target = actionGroup.children.find((g) => g.userData.step === key && g.userData.arm === arm);
    else if (kind === 'landmark')
      target = actionGroup.children.find((m) => m.userData.pick && m.userData.pick.kind === 'landmark' && m.userData.pick.name === key);
    else if (kind === 'object') target = worldGroup.children.find((m) => m.userData.pick && m.userData.pick.name === key);
    else if (kind === 'gizmo' && gizmo.enabled) {
      const c = gizmoTarget.getWorldPosition(new THREE.Vector3()).project(camera);
      const r = renderer.domElement.getBoundingClientRect();
      return { x: r.left + ((c.x + 1) / 2) * r.width, y: r.top + ((1 - c.y) / 2) * r.height };
    }
    if (!target) return null;
    const box = new THREE.Box3().setFromObject(target);
    const c = box.getCenter(new THREE.Vector3()).project(camera);
    const r = renderer.domElement.getBoundingClientRect();
    return { x: r.left + ((c.x + 1) / 2) * r.width, y: r.top + ((1 - c.y) / 2) * r.height };
  },
  camera,
};
start().catch((e) => { document.getElementById('error').textContent = 'GUI failed to start: ' + e; });
