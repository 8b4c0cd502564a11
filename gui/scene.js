// The 3D view of the interactive action visualization (paper Sec. III-D, Fig. 2): the
// three.js set-up and everything drawn in it, from the documents of api.js.
// - the table (not interactive) and the world's objects (grey boxes; draggable in simulation),
// - the landmarks as green transparent boxes (markers flat),
// - the robot's links (URDF primitives) at the current configuration, live during execution,
// - each step of the current action: an orange gripper per arm (open or closed as
//   demonstrated; darker along the action's progression, as the paper's users asked
//   in its Sec. VI-B5), a yellow arrow to its landmark when the pose is relative, thin
//   grey lines between consecutive poses of an arm, and the step number; red when the
//   step is not reachable now,
// - the arm preview: a translucent blue arm at a step's IK solution.
// Interaction (what a click or a drag means) is edits.js's; this module only draws and
// answers "what is under the pointer".
import * as THREE from 'three';
import { OrbitControls } from 'three/controls/OrbitControls.js';
import { TransformControls } from 'three/controls/TransformControls.js';

THREE.Object3D.DEFAULT_UP.set(0, 0, 1);  // the robot's frames are z-up (REP 103)

const view = document.getElementById('view');
// Render on demand: only after something changed (a state, the robot, the camera, a
// hover). A software-rendered or battery-powered browser then idles between changes.
let needsRender = true;
export const requestRender = () => { needsRender = true; };
export const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xdde3ea);
export const camera = new THREE.PerspectiveCamera(50, 1, 0.02, 50);
// Across the table from the robot, a little to its right: the view of the paper's Fig. 2.
camera.position.set(1.85, -1.25, 1.75);
export const orbit = new OrbitControls(camera, renderer.domElement);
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

export const gizmo = new TransformControls(camera, renderer.domElement);
gizmo.setSize(1.0);  // screen-relative: the same size at any zoom
scene.add(gizmo.getHelper());
export const gizmoTarget = new THREE.Object3D();  // what the gizmo moves
scene.add(gizmoTarget);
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

// ---- poses and shapes ---------------------------------------------------------------------
function poseMatrix(p) {
  const m = new THREE.Matrix4();
  m.compose(new THREE.Vector3(...p.position),
            new THREE.Quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w),
            new THREE.Vector3(1, 1, 1));
  return m;
}
export function setPose(obj, p) {
  poseMatrix(p).decompose(obj.position, obj.quaternion, obj.scale);
}
// a * b of two poses ({position, orientation}).
export function composePoses(a, b) {
  const m = poseMatrix(a).multiply(poseMatrix(b));
  const pos = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
  m.decompose(pos, q, s);
  return { position: [pos.x, pos.y, pos.z], orientation: { x: q.x, y: q.y, z: q.z, w: q.w } };
}
export function inversePose(p) {
  const m = poseMatrix(p).invert();
  const pos = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
  m.decompose(pos, q, s);
  return { position: [pos.x, pos.y, pos.z], orientation: { x: q.x, y: q.y, z: q.z, w: q.w } };
}
export function poseOf(obj) {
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
// A name tag (landmarks): dark text on a white rounded box, always in front.
function nameLabel(text) {
  const canvas = document.createElement('canvas');
  canvas.width = 256; canvas.height = 48;
  const g = canvas.getContext('2d');
  g.font = 'bold 26px sans-serif';
  const w = Math.min(250, g.measureText(text).width + 16);
  g.fillStyle = 'rgba(255,255,255,0.85)';
  g.beginPath(); g.roundRect((256 - w) / 2, 4, w, 40, 8); g.fill();
  g.fillStyle = '#0a5a1e'; g.textAlign = 'center'; g.textBaseline = 'middle';
  g.fillText(text, 128, 25, 240);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(canvas), depthTest: false }));
  sprite.scale.set(0.16, 0.03, 1);
  sprite.renderOrder = 6;
  return sprite;
}
function disposeChildren(group) {
  for (const c of [...group.children]) {
    c.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
    group.remove(c);
  }
}

// ---- what is drawn --------------------------------------------------------------------------
let model = null;        // GET /api/robot/model
const linkObjects = new Map();
const interactive = [];  // meshes the pointer can hit: {userData.pick = {...}}
// What the scene holds (the browser tests read it through window.pbdScene.counts()).
export const counts = { landmarks: 0, objects: 0, grippers: 0, arrows: 0, lines: 0, numbers: 0, motions: 0, robotLinks: 0,
                         unreachable: 0, colliding: 0 };

function forgetInteractive(kinds) {
  for (let i = interactive.length - 1; i >= 0; --i)
    if (kinds.includes(interactive[i].userData.pick.kind)) interactive.splice(i, 1);
}

export function buildRobot(robotModel) {
  model = robotModel;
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

export function updateRobot(robot) {
  requestRender();
  for (const [name, pose] of Object.entries(robot.links)) {
    const g = linkObjects.get(name);
    if (g) setPose(g, pose);
  }
}

// A step's gripper: the palm in the step's colour, the fingers darker, so which way the
// gripper points reads from the model itself.
function gripperModel(arm, gripper, color) {
  const g = new THREE.Group();
  const palm = new THREE.MeshStandardMaterial({ color, roughness: 0.5, emissive: 0x000000 });
  const fingers = new THREE.MeshStandardMaterial({ color: color.clone().multiplyScalar(0.55), roughness: 0.5,
                                                   emissive: 0x000000 });
  for (const s of model.grippers[arm][gripper]) g.add(shapeMesh(s, s.finger ? fingers : palm));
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

export function drawWorld(world) {
  forgetInteractive(['object']);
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

// The landmarks and steps of state `s` (the action's landmarks L_d; before its first
// saved pose, the ones just perceived), each landmark labelled with its name. Once the
// action has landmarks, the ones perceived by the last RECORD OBJECT POSES are drawn too,
// as green outlines (where the objects are seen now). `selected` ({step, arm} or null):
// that gripper gets an axis triad (x red, y green, z blue: its orientation at a glance).
export function drawAction(s, selected = null) {
  forgetInteractive(['step', 'landmark']);
  disposeChildren(actionGroup);
  counts.landmarks = counts.grippers = counts.arrows = counts.lines = counts.numbers = counts.motions = 0;
  const action = s.current_action;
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
    m.userData.pick = { kind: 'landmark', name: l.name, id: l.id, editable: !!(action && action.landmarks.length) };
    interactive.push(m);
    actionGroup.add(m);
    ++counts.landmarks;
    const tag = nameLabel(l.name);
    tag.position.set(l.pose.position[0], l.pose.position[1], l.pose.position[2] + size[2] / 2 + 0.04);
    tag.userData.landmarkLabel = l.name;
    actionGroup.add(tag);
  }
  if (action && action.landmarks.length) {
    for (const l of s.world_landmarks) {
      const size = l.type === 'marker' ? [0.08, 0.08, 0.005] : l.dimensions;
      const outline = new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxGeometry(...size)),
                                             new THREE.LineBasicMaterial({ color: 0x0c8a2c }));
      setPose(outline, l.pose);
      outline.userData.perceived = l.name;
      actionGroup.add(outline);
    }
  }
  if (!action) { applyMark(); return; }
  const n = action.steps.length;
  const previous = { right: null, left: null };
  action.steps.forEach((step, k) => {
    for (const arm of ['right', 'left']) {
      const a = step[arm];
      if (!a.absolute) continue;
      // Orange, darker along the progression of the action.
      const color = new THREE.Color().setHSL(0.08, 1.0, 0.62 - 0.25 * (n > 1 ? k / (n - 1) : 0));
      const g = gripperModel(arm, a.gripper, color);
      setPose(g, a.absolute);
      g.userData.step = k;
      g.userData.arm = arm;
      if (selected && selected.step === k && selected.arm === arm) g.add(new THREE.AxesHelper(0.1));
      if (a.free && a.free.length) actionGroup.add(freeDimensionsMarker(a, k, arm));
      if (a.motion && a.motion.length > 1) {
        actionGroup.add(motionPath(a, color, k, arm));
        ++counts.motions;
      }
      g.traverse((o) => { if (o.isMesh) { o.userData.pick = { kind: 'step', step: k, id: step.id, arm, frame: a.frame }; interactive.push(o); } });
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
        line.userData.move = { step: k, arm };  // the move into step k (colourMoves)
        actionGroup.add(line);
        ++counts.lines;
      }
      previous[arm] = here;
    }
  });
  applyMark();
}

// ---- what a menu entry or list item names ---------------------------------------------------
// Hovering a name (a landmark in a step's "Reference frame" menu, a step's title, a step
// in the list) lights that thing up in the view, so a person sees which box "box 2" is
// before choosing it. mark: {kind: 'landmark', name} | {kind: 'step', step, arm} | null.
let mark = null;
const MARK_EMISSIVE = 0x3a6a00;
function markedMeshes(m) {
  if (!m) return [];
  if (m.kind === 'landmark')
    return actionGroup.children.filter((o) => o.userData.pick && o.userData.pick.kind === 'landmark' && o.userData.pick.name === m.name);
  if (m.kind === 'step') {
    const g = actionGroup.children.find((o) => o.userData.step === m.step && o.userData.arm === m.arm);
    const out = [];
    if (g) g.traverse((o) => { if (o.isMesh) out.push(o); });
    return out;
  }
  return [];
}
function paintMark(on) {
  for (const o of markedMeshes(mark)) {
    if (o.material.emissive) o.material.emissive.setHex(on ? MARK_EMISSIVE : 0x000000);
    if (o.userData.pick.kind === 'landmark') o.material.opacity = on ? 0.85 : 0.45;
  }
}
function applyMark() { paintMark(true); }
export function markNamed(m) {
  paintMark(false);
  mark = m;
  paintMark(true);
  requestRender();
}
// What is lit up now and how many meshes show it (the browser tests read it).
export function marked() { return mark ? { ...mark, meshes: markedMeshes(mark).length } : null; }

// Recorded motion: the path the gripper follows into its step, a line through the path's
// positions (given in the step's reference frame) drawn in that frame, so it moves with the
// frame as the step does. userData.motionPath: the step's points (the browser tests read it).
function motionPath(a, color, step, arm) {
  const group = new THREE.Group();
  // The frame's pose: absolute * pose^-1.
  setPose(group, composePoses(a.absolute, inversePose(a.pose)));
  const points = a.motion.map((p) => new THREE.Vector3(...p));
  const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(points),
                              new THREE.LineBasicMaterial({ color: color.clone().offsetHSL(0.5, 0, 0) }));
  group.add(line);
  group.userData.motionPath = a.motion.length;
  group.userData.of = { step, arm };
  return group;
}

// The extensions as drawn (the browser tests read them): each free-dimension marker
// {step, arm, free} and each recorded motion's line {step, arm, points (base_link, as
// drawn), onPage (their page coordinates)}.
export function drawnExtensions() {
  const free = [], motions = [];
  for (const o of actionGroup.children) {
    if (o.userData.free) free.push({ ...o.userData.of, free: o.userData.free });
    if (!o.userData.motionPath) continue;
    o.updateMatrixWorld();
    const line = o.children[0], at = line.geometry.getAttribute('position');
    const points = [];
    for (let i = 0; i < at.count; ++i) points.push(new THREE.Vector3().fromBufferAttribute(at, i).applyMatrix4(line.matrixWorld));
    motions.push({ ...o.userData.of, points: points.map((v) => v.toArray()), onPage: points.map(toPage) });
  }
  return { free, motions };
}

// Relaxed relativity: where a step's free coordinates let its gripper go, drawn at the
// gripper in the axes of its reference frame: one free position axis a line, two a
// plane, three a box (each 30 cm across, an indication: the executor stays nearest the
// demonstration), and each free angle a ring about its axis. userData.free lists them.
const FREE_SPAN = 0.3;
function freeDimensionsMarker(a, step, arm) {
  const group = new THREE.Group();
  group.userData.free = a.free.slice();
  group.userData.of = { step, arm };
  // The frame's orientation at the gripper's absolute position: absolute * pose^-1.
  const frame = composePoses(a.absolute, inversePose(a.pose));
  setPose(group, { position: a.absolute.position, orientation: frame.orientation });
  const material = new THREE.MeshBasicMaterial({ color: 0x3399ff, transparent: true, opacity: 0.25,
                                                 side: THREE.DoubleSide, depthWrite: false });
  const axes = ['x', 'y', 'z'].filter((d) => a.free.includes(d));
  const extent = ['x', 'y', 'z'].map((d) => (axes.includes(d) ? FREE_SPAN : 0.004));
  if (axes.length === 1) {
    const dir = new THREE.Vector3(...extent.map((e) => (e > 0.01 ? 1 : 0)));
    const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints([dir.clone().multiplyScalar(-FREE_SPAN / 2),
                                                                          dir.clone().multiplyScalar(FREE_SPAN / 2)]),
                                new THREE.LineBasicMaterial({ color: 0x3399ff }));
    group.add(line);
  } else if (axes.length > 1) {
    group.add(new THREE.Mesh(new THREE.BoxGeometry(...extent), material));
  }
  const ringAxis = { roll: [0, Math.PI / 2, 0], pitch: [Math.PI / 2, 0, 0], yaw: [0, 0, 0] };
  for (const d of ['roll', 'pitch', 'yaw'].filter((x) => a.free.includes(x))) {
    const ring = new THREE.Mesh(new THREE.TorusGeometry(0.07, 0.003, 6, 32), material);
    ring.rotation.set(...ringAxis[d]);
    group.add(ring);
  }
  return group;
}

// Each gripper red whose step is not reachable now (reach: GET /api/reachability of the
// state drawn). Returns the unreachable ones: [{step, arm, reason}].
export function colourGrippers(reach, action) {
  requestRender();
  counts.unreachable = 0;
  const unreachable = [];
  if (!reach || !action || reach.steps.length !== action.steps.length) return unreachable;
  for (const g of actionGroup.children) {
    if (g.userData.step === undefined) continue;
    const r = reach.steps[g.userData.step][g.userData.arm];
    if (!r || r.reachable) continue;
    ++counts.unreachable;
    g.traverse((o) => { if (o.isMesh) o.material.color.setHex(0xd62020); });
    unreachable.push({ step: g.userData.step, arm: g.userData.arm, reason: r.reason });
  }
  return unreachable;
}

// The line into each step whose checked move collides (reach: GET /api/reachability's
// `move` per step) red, and the obstacle it names lit red: a perceived object's outline
// or the table. Returns them: [{step, arm, link, obstacle, drawn}] (drawn: the obstacle
// was found in the view). The move from the start has no line; its obstacle is still lit.
const COLLIDING = 0xd62020;
export function colourMoves(reach, action) {
  requestRender();
  counts.colliding = 0;
  const colliding = [];
  // Back to the colours drawAction gives, and no table mark, before this answer's.
  for (const o of actionGroup.children) {
    if (o.userData.move) o.material.color.setHex(0x777777);
    if (o.userData.perceived) o.material.color.setHex(0x0c8a2c);
  }
  for (const o of worldGroup.children.filter((c) => c.userData.collisionMark)) { worldGroup.remove(o); o.geometry.dispose(); }
  if (!reach || !action || reach.steps.length !== action.steps.length) return colliding;
  reach.steps.forEach((st, k) => {
    const m = st.move;
    if (!m || m.outcome !== 'collides') return;
    ++counts.colliding;
    for (const o of actionGroup.children)
      if (o.userData.move && o.userData.move.step === k && o.userData.move.arm === m.arm) o.material.color.setHex(COLLIDING);
    // "obstacle table": the scene's table gets a red outline; any other name is a perceived object's.
    const hit = actionGroup.children.filter((o) => o.userData.perceived === m.obstacle);
    for (const o of hit) o.material.color.setHex(COLLIDING);
    const table = m.obstacle === 'obstacle table' && worldGroup.children.find((o) => o.name === 'table');
    if (table) {
      const top = table.children[0];
      const mark = new THREE.LineSegments(new THREE.EdgesGeometry(top.geometry), new THREE.LineBasicMaterial({ color: COLLIDING }));
      mark.position.copy(top.position).applyQuaternion(table.quaternion).add(table.position);
      mark.quaternion.copy(table.quaternion);
      mark.userData.collisionMark = true;
      worldGroup.add(mark);
      hit.push(mark);
    }
    colliding.push({ step: k, arm: m.arm, link: m.link, obstacle: m.obstacle, drawn: hit.length > 0 });
  });
  return colliding;
}

// ---- arm preview ------------------------------------------------------------------------------
// The links /api/reachability gives per reachable step, drawn with the robot's own link
// shapes in a translucent blue (the live robot is grey, the grippers orange or red).
// Later PbD systems added it: a person sees before executing how the arm will stand at
// each step.
const ghosts = {};  // arm -> {group, links: Map(name -> Group)}
let ghostShown = null;  // {step, arm} while a preview is visible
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
export function hideGhost() {
  requestRender();
  for (const g of Object.values(ghosts)) g.group.visible = false;
  ghostShown = null;
}
// Shows `arm`'s preview of `step` posed at links ({link: pose}).
export function showGhost(step, arm, links) {
  hideGhost();
  const ghost = ghostFor(arm, Object.keys(links));
  for (const [name, pose] of Object.entries(links)) {
    const g = ghost.links.get(name);
    if (g) setPose(g, pose);
  }
  ghost.group.visible = true;
  ghostShown = { step, arm };
}
// The preview shown: its step and arm, its links and where its wrist link (the frame arm
// states are recorded in) is in the scene; null when none is.
export function ghostInfo() {
  if (!ghostShown) return null;
  const g = ghosts[ghostShown.arm];
  const wrist = g.links.get(model.end_effector_frames[ghostShown.arm]);
  const p = wrist ? wrist.getWorldPosition(new THREE.Vector3()) : null;
  return { visible: g.group.visible, ...ghostShown, links: g.links.size, wrist: p && [p.x, p.y, p.z] };
}

export function objectPosition(name) {
  const m = worldGroup.children.find((o) => o.userData.pick && o.userData.pick.name === name);
  return m ? [m.position.x, m.position.y, m.position.z] : null;
}

// ---- the pointer --------------------------------------------------------------------------------
const raycaster = new THREE.Raycaster();
// The nearest interactive mesh under the pointer whose kind is in `kinds` (all when
// omitted): a click goes through a landmark's transparent box to the object inside it.
export function pick(event, kinds) {
  const r = renderer.domElement.getBoundingClientRect();
  const ndc = new THREE.Vector2(((event.clientX - r.left) / r.width) * 2 - 1, -((event.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hits = raycaster.intersectObjects(interactive, false)
    .filter((h) => !kinds || kinds.includes(h.object.userData.pick.kind));
  if (!hits.length) return null;
  if (hits[0].object.userData.pick.kind !== 'step') return hits[0].object;
  // Step grippers overlap (a grasp and its pre-grasp a few cm apart): of the ones under
  // the pointer, the one whose centre is nearest it on screen, not merely the frontmost.
  let best = null, bestDistance = Infinity;
  for (const h of hits) {
    if (h.object.userData.pick.kind !== 'step') continue;
    const c = centreOnPage(h.object.parent);
    const d = Math.hypot(c.x - event.clientX, c.y - event.clientY);
    if (d < bestDistance) { best = h.object; bestDistance = d; }
  }
  return best;
}
export function highlight(mesh, on) {
  const group = mesh.userData.pick.kind === 'step' ? mesh.parent : null;
  const meshes = group ? group.children : [mesh];
  for (const m of meshes) if (m.material && m.material.emissive) m.material.emissive.setHex(on ? 0x444444 : 0x000000);
  requestRender();
}

function toPage(worldPoint) {
  const c = worldPoint.clone().project(camera);
  const r = renderer.domElement.getBoundingClientRect();
  return { x: r.left + ((c.x + 1) / 2) * r.width, y: r.top + ((1 - c.y) / 2) * r.height };
}
// Page coordinates of the centre of step `key`'s gripper of `arm` (or a landmark / object
// by name, or the gizmo when shown); null when it is not drawn.
export function screenPosition(kind, key, arm = 'right') {
  let target = null;
  if (kind === 'step') target = actionGroup.children.find((g) => g.userData.step === key && g.userData.arm === arm);
  else if (kind === 'landmark')
    target = actionGroup.children.find((m) => m.userData.pick && m.userData.pick.kind === 'landmark' && m.userData.pick.name === key);
  else if (kind === 'object') target = worldGroup.children.find((m) => m.userData.pick && m.userData.pick.name === key);
  else if (kind === 'gizmo' && gizmo.enabled) return toPage(gizmoTarget.getWorldPosition(new THREE.Vector3()));
  return target ? centreOnPage(target) : null;
}
// Page coordinates of a point of the scene ([x, y, z] in base_link).
export const pageOf = (point) => toPage(new THREE.Vector3(...point));
// The gizmo as drawn: its pose (base_link), its mode and the handle under the pointer, lit
// ('X', 'Y', 'Z', 'XY', ..., 'E' or null); null when it is hidden.
export function gizmoShown() {
  if (!gizmo.enabled) return null;
  return { pose: poseOf(gizmoTarget), mode: gizmo.getMode(), handle: gizmo.axis };
}
// Page coordinates of the centre of an object's meshes (a selected gripper's axis triad
// does not move it).
function centreOnPage(target) {
  const box = new THREE.Box3();
  target.updateMatrixWorld();
  target.traverse((o) => { if (o.isMesh) box.expandByObject(o); });
  return toPage(box.getCenter(new THREE.Vector3()));
}
