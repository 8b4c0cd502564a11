// What the person does in the view and the step list, and the requests it makes:
// - click a pose, an object or the robot's hand: a 6-DoF gizmo (TransformControls) to
//   drag and rotate it; its release sends the edit (or moves the object or the arm),
// - right-click a pose: "Reference frame" (landmarks, current one marked), "Move to
//   current arm configuration", "Delete", "Move arm here"; right-click a landmark: "Rename",
//   "Delete",
// - hover or select a step (its gripper or its entry in the step list): the arm preview
//   at that step's IK solution ("Preview arm" in the panel turns it off); an unreachable
//   step shows none and the panel says why.
// The picture is redrawn from the state the server sends back, never from the request,
// so several browsers always show the same session.
import { api, server } from './api.js';
import * as panel from './panel.js';
import * as scene from './scene.js';

const { gizmo, gizmoTarget, orbit, renderer } = scene;

// What the gizmo moves: {kind: 'step', id, arm} (a step by its id: it stays on that step
// while others are added or deleted) | {kind: 'object', name} | {kind: 'hand', arm}.
let gizmoOwner = null;
let sceneHover = null, listHover = null;  // {step (index), arm}

// The index of the step with id `id` in the latest state, or -1.
const stepIndex = (id) => {
  const a = server.state && server.state.current_action;
  return a ? a.steps.findIndex((st) => st.id === id) : -1;
};
// The selected step as {step: index, arm}, or null.
function selectedStep() {
  if (!gizmoOwner || gizmoOwner.kind !== 'step') return null;
  const k = stepIndex(gizmoOwner.id);
  return k < 0 ? null : { step: k, arm: gizmoOwner.arm };
}

// An edit of the step or landmark shown, named by id with the state version drawn: the
// server refuses it (409) when another view changed it meanwhile; the page then draws the
// state as it is now and closes what was open on the old picture.
async function edit(body) {
  const r = await api('POST', '/api/edit', { ...body, version: server.state.version });
  if (r.status === 409) {
    hideMenu();
    const now = await api('GET', '/api/state');
    if (now.ok) onStale(now.data);
  }
  return r;
}
let onStale = () => {};
export function setStaleHandler(handler) { onStale = handler; }

// The action of the latest state and its step list (coloured once its reachability is in).
export function redrawAction() {
  const s = server.state;
  if (!s) return;
  scene.drawAction(s, selectedStep());
  if (listHover) scene.markNamed(null);
  listHover = null;  // the list is new: no item is under the pointer until it moves
  panel.drawSteps(s.current_action, selectedStep(), {
    select: selectStep,
    hover: (h) => { listHover = h; scene.markNamed(h && { kind: 'step', step: h.step, arm: h.arm }); updatePreview(); },
    menu: (k, arm, e) => {
      const st = s.current_action.steps[k];
      openMenu({ kind: 'step', step: k, id: st.id, arm, frame: st[arm].frame }, e);
    },
    // The warning's fix is an ordinary edit (undoable), addressed by step id and version.
    fix: (w) => api('POST', '/api/edit', w.fix),
    // Relaxed relativity: the step's free dimensions, an ordinary (undoable) edit.
    free: (k, arm, names) =>
      edit({ kind: 'set_free_dimensions', step_id: s.current_action.steps[k].id, arm, free: names }),
    // Arm switching: the action's stored setting, an ordinary (undoable) edit.
    armSwitching: (value) => edit({ kind: 'set_arm_switching', arm_switching: value }),
  });
}
// Redrawn with the selection marked, coloured by the reachability known.
function showSelection() {
  redrawAction();
  colourReachability();
}

// The moves drawn red by the last colourReachability (scene.colourMoves), for the test hook.
let collidingMoves = [];
export function drawnCollisions() { return collidingMoves; }

export function colourReachability() {
  const s = server.state;
  panel.markUnreachable(scene.colourGrippers(server.reach, s && s.current_action));
  collidingMoves = scene.colourMoves(server.reach, s && s.current_action);
  updatePreview();
}

// ---- arm preview ------------------------------------------------------------------------------
// The arm of the step hovered (gripper or step list) or else selected, posed at that step's
// IK solution now (GET /api/reachability).
export function updatePreview() {
  scene.hideGhost();
  const s = server.state, reach = server.reach;
  const action = s && s.current_action;
  const target = sceneHover || listHover || selectedStep();
  if (!action || !action.steps.length) { panel.setPreviewInfo(''); return; }
  if (!target || target.step >= action.steps.length) {
    panel.setPreviewInfo('Hover or click a step to preview the arm at its IK solution.');
    return;
  }
  const what = `Step ${target.step + 1}, ${target.arm} arm: `;
  if (s.executing) { panel.setPreviewInfo(what + 'executing (no preview)'); return; }
  const r = reach && reach.steps.length === action.steps.length ? reach.steps[target.step][target.arm] : null;
  if (!r) { panel.setPreviewInfo(what + 'reachability not known yet'); return; }
  const touch = ` (may touch: ${r.may_touch && r.may_touch.length ? r.may_touch.join(', ') : 'nothing'})`;
  if (!r.reachable) { panel.setPreviewInfo(what + 'not reachable now: ' + r.reason + touch, true); return; }
  const move = reach.steps[target.step].move;
  const collides = move && move.outcome === 'collides' && move.arm === target.arm;
  const lifted = move && move.lift && move.arm === target.arm ? `; the move to it passes ${Math.round(move.lift * 100)} cm above ${move.obstacle}` : '';
  const moveText = (collides ? `; the move to it would bring ${move.link} into ${move.obstacle} (drawn red)` : '') + lifted;
  if (!panel.previewWanted()) { panel.setPreviewInfo(what + 'reachable (preview off)' + moveText + touch, collides); return; }
  scene.showGhost(target.step, target.arm, r.links);
  panel.setPreviewInfo(what + 'reachable; the blue arm is its IK solution now' + moveText + touch, collides);
}
document.getElementById('preview-arm').onchange = () => updatePreview();

// ---- gizmo ----------------------------------------------------------------------------------
function ownerPose() {
  const s = server.state;
  if (!gizmoOwner || !s) return null;
  if (gizmoOwner.kind === 'step') {
    const k = stepIndex(gizmoOwner.id);
    return k < 0 ? null : s.current_action.steps[k][gizmoOwner.arm].absolute;
  }
  if (gizmoOwner.kind === 'object') {
    const o = s.world.objects.find((x) => x.name === gizmoOwner.name);
    return o ? o.pose : null;
  }
  if (gizmoOwner.kind === 'hand') return s.robot.end_effectors[gizmoOwner.arm];
  return null;
}
// A gripper's gizmo sits at its tool point (between the fingertips, where it acts), not
// at the wrist the poses are stored for: wrist * tool and back.
const toolOf = (arm) => server.model.tool_frames && server.model.tool_frames[arm];
const atTool = (wrist, arm) => (toolOf(arm) ? scene.composePoses(wrist, toolOf(arm)) : wrist);
const wristOf = (tool, arm) => (toolOf(arm) ? scene.composePoses(tool, scene.inversePose(toolOf(arm))) : tool);

// Puts the gizmo where the server says its owner is now (after a state or a robot event);
// a gizmo being dragged stays under the pointer.
export function placeGizmo() {
  if (!gizmoOwner || gizmo.dragging) return;
  scene.requestRender();
  const p = ownerPose();
  if (!p) { detachGizmo(); return; }
  scene.setPose(gizmoTarget, gizmoOwner.kind === 'object' ? p : atTool(p, gizmoOwner.arm));
  gizmo.enabled = true;
  gizmo.getHelper().visible = true;
  followExecution();
}
export const handGizmoShown = () => gizmoOwner && gizmoOwner.kind === 'hand';
function attachGizmo(owner) {
  gizmoOwner = owner;
  placeGizmo();
  showSelection();
}
function detachGizmo() {
  scene.requestRender();
  gizmoOwner = null;
  gizmo.enabled = false;
  gizmo.getHelper().visible = false;
  updatePreview();
}
function selectStep(step, arm) { attachGizmo({ kind: 'step', id: server.state.current_action.steps[step].id, arm }); }

gizmo.addEventListener('dragging-changed', async (e) => {
  orbit.enabled = !e.value;
  if (e.value || !gizmoOwner) return;
  const dropped = scene.poseOf(gizmoTarget);
  const pose = gizmoOwner.kind === 'object' ? dropped : wristOf(dropped, gizmoOwner.arm);
  if (gizmoOwner.kind === 'step')
    await edit({ kind: 'set_absolute_pose', step_id: gizmoOwner.id, arm: gizmoOwner.arm, pose });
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
let hovered = null;
renderer.domElement.addEventListener('pointermove', (e) => {
  if (gizmo.dragging) return;
  const hit = scene.pick(e);
  if (hit === hovered) return;
  if (hovered) scene.highlight(hovered, false);
  hovered = hit;
  if (hovered) scene.highlight(hovered, true);
  renderer.domElement.style.cursor = hovered ? 'pointer' : '';
  const p = hovered && hovered.userData.pick;
  sceneHover = p && p.kind === 'step' ? { step: p.step, arm: p.arm } : null;
  updatePreview();
});
renderer.domElement.addEventListener('pointerleave', () => {
  if (!sceneHover) return;
  sceneHover = null;
  updatePreview();
});
// Where the press began, and whether it began on a gizmo handle: the gizmo's own listener
// (added first, in scene.js) has started its drag by then, and clears its handle on release,
// before the click arrives. A drag of a few pixels on a handle is a drag, not a click that
// deselects.
let downAt = null, downOnGizmo = false;
renderer.domElement.addEventListener('pointerdown', (e) => {
  downAt = [e.clientX, e.clientY];
  downOnGizmo = gizmo.dragging || (gizmo.enabled && gizmo.axis !== null);
});
renderer.domElement.addEventListener('click', (e) => {
  if (!downAt || Math.hypot(e.clientX - downAt[0], e.clientY - downAt[1]) > 4) return;  // an orbit drag
  if (downOnGizmo) return;
  const hit = scene.pick(e, ['step', 'object', 'hand']);
  hideMenu();
  if (!hit) { detachGizmo(); showSelection(); return; }
  const p = hit.userData.pick;
  if (p.kind === 'step') selectStep(p.step, p.arm);
  else if (p.kind === 'object') attachGizmo({ kind: 'object', name: p.name });
  else if (p.kind === 'hand') attachGizmo({ kind: 'hand', arm: p.arm });
});
const menu = document.getElementById('menu');
let menuFor = null;  // the pick {kind, id, ...} the open menu is about
function hideMenu() { menu.hidden = true; menu.innerHTML = ''; menuFor = null; scene.markNamed(null); }
// After a new state: a menu about a step or landmark that is gone or changed closes (its
// entries would act on the old picture).
export function closeStale(previous) {
  if (!menuFor) return;
  const find = (s) => {
    const a = s && s.current_action;
    if (!a) return null;
    const list = menuFor.kind === 'step' ? a.steps : a.landmarks;
    return list.find((x) => x.id === menuFor.id) || null;
  };
  const before = find(previous), now = find(server.state);
  if (!now || JSON.stringify(before) !== JSON.stringify(now)) hideMenu();
}
// names: what the entry names ({kind: 'landmark', name} or {kind: 'step', step, arm}),
// lit up in the view while the pointer is on the entry.
function menuItem(text, onClick, cls = 'item', names = null) {
  const d = document.createElement('div');
  d.className = cls;
  d.textContent = text;
  if (onClick) d.onclick = () => { hideMenu(); onClick(); };
  if (names) {
    d.onmouseenter = () => scene.markNamed(names);
    d.onmouseleave = () => scene.markNamed(null);
  }
  menu.appendChild(d);
  return d;
}
function stepMenu(p) {
  const s = server.state;
  menuItem(`Step ${p.step + 1}, ${p.arm} arm`, null, 'title', { kind: 'step', step: p.step, arm: p.arm });
  menuItem('Reference frame', null, 'title');
  const names = ['base', ...(s.current_action ? s.current_action.landmarks.map((l) => l.name) : [])];
  for (const name of names) {
    menuItem((name === p.frame ? '✓ ' : '   ') + name,
             () => edit({ kind: 'change_reference_frame', step_id: p.id, arm: p.arm, frame: name }),
             'item sub', name === 'base' ? null : { kind: 'landmark', name }).dataset.frame = name;
  }
  menuItem('Move to current arm configuration',
           () => edit({ kind: 'move_to_current_arm', step_id: p.id, arm: p.arm }));
  menuItem('Delete', () => edit({ kind: 'delete_step', step_id: p.id }));
  // Simulation: put the (released) arm where this pose is now.
  menuItem('Move arm here', () => {
    const a = server.state.current_action.steps[p.step][p.arm];
    const r = server.reach && server.reach.steps[p.step] && server.reach.steps[p.step][p.arm];
    api('POST', '/api/arm/pose', { arm: p.arm, pose: (r && r.target) || a.absolute });
  });
}
// A landmark of the action: renamed (an input in the menu: Enter renames, Escape drops) or
// deleted; both undoable edits by its id. One only perceived is not the action's yet.
function landmarkMenu(p) {
  menuItem(`Landmark ${p.name}`, null, 'title', { kind: 'landmark', name: p.name });
  if (!p.editable) { menuItem('(perceived; not yet part of the action)', null, 'title'); return; }
  const rename = menuItem('Rename', null);
  rename.onclick = () => {
    const input = document.createElement('input');
    input.className = 'rename';
    input.value = p.name;
    input.onkeydown = (e) => {
      e.stopPropagation();  // typing is not a shortcut (Escape aside, handled here)
      if (e.key === 'Enter') { hideMenu(); edit({ kind: 'rename_landmark', landmark_id: p.id, name: input.value }); }
      else if (e.key === 'Escape') hideMenu();
    };
    rename.replaceWith(input);
    input.focus();
    input.select();
  };
  menuItem('Delete', () => edit({ kind: 'delete_landmark', landmark_id: p.id }));
}
// The menu of pick `p` (a step or a landmark) at the pointer of event `e`; none while an
// action executes (every edit would be refused).
function openMenu(p, e) {
  hideMenu();
  if (server.state && server.state.executing) return;
  if (p.kind === 'step') stepMenu(p);
  else landmarkMenu(p);
  menuFor = p;
  menu.style.left = e.clientX + 'px';
  menu.style.top = e.clientY + 'px';
  menu.hidden = false;
}
renderer.domElement.addEventListener('contextmenu', (e) => {
  e.preventDefault();
  const hit = scene.pick(e, ['step', 'landmark']);
  if (!hit) { hideMenu(); return; }
  openMenu(hit.userData.pick, e);
});
// Escape closes; Ctrl+Z undoes and Ctrl+Shift+Z (or Ctrl+Y) redoes the current action's last change.
window.addEventListener('keydown', (e) => {
  if (e.key === 'Escape') { hideMenu(); detachGizmo(); return; }
  if (!(e.ctrlKey || e.metaKey) || e.target.closest('input, textarea')) return;
  const key = e.key.toLowerCase();
  if (key === 'z' && !e.shiftKey) { e.preventDefault(); api('POST', '/api/command', { command: 'undo' }); }
  else if ((key === 'z' && e.shiftKey) || key === 'y') { e.preventDefault(); api('POST', '/api/redo', {}); }
});

// While an action executes the gizmo is off (a drag would be refused and snap back) and
// menus are closed; after it, a selection comes back.
export function followExecution() {
  const busy = !!(server.state && server.state.executing);
  if (busy) hideMenu();
  if (gizmoOwner) {
    gizmo.enabled = !busy;
    gizmo.getHelper().visible = !busy;
    scene.requestRender();
  }
}
