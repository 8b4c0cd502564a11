// The interactive action visualization of pbd serve (paper Sec. III-D, Fig. 2): the page's
// entry point. It loads the robot model and the commands, then draws every "state" the
// server publishes (GET /api/state, then the event stream /api/events).
// The modules: api.js (requests, events, what the server said), scene.js (the 3D view),
// panel.js (the side panel), edits.js (selection, gizmo, menus: what a person does).
import { api, forgetStaleReachability, refreshReachability, server, setErrorReporter, subscribe } from './api.js';
import { showQuestion } from './confirm.js';
import * as edits from './edits.js';
import * as panel from './panel.js';
import * as scene from './scene.js';

setErrorReporter(panel.showError);
edits.setStaleHandler((s) => applyState(s));

function applyState(s) {
  const previous = server.state;
  server.state = s;
  forgetStaleReachability();
  edits.closeStale(previous);
  scene.requestRender();
  scene.drawWorld(s.world);
  edits.redrawAction();
  panel.drawActions(s, {
    select: (id) => api('POST', '/api/select_action', { id }),
    rename: (id, name) => api('POST', '/api/action/rename', { id, name }),
    remove: (id) => api('POST', '/api/action/delete', { id }),
  });
  showQuestion(s.question, (answer) => api('POST', '/api/answer', { answer }));
  scene.updateRobot(s.robot);
  edits.placeGizmo();
  edits.followExecution();
  // The reachability known (that of this state, or none while its answer is on its way:
  // no arm preview or red gripper of the action before the change is left drawn).
  edits.colourReachability();
  refreshReachability().then((current) => { if (current) edits.colourReachability(); });
}

async function start() {
  server.model = (await api('GET', '/api/robot/model')).data;
  scene.buildRobot(server.model);
  panel.drawCommands((await api('GET', '/api/commands')).data, (command) => api('POST', '/api/command', { command }));
  applyState((await api('GET', '/api/state')).data);
  document.getElementById('test-situations').onclick = () => api('POST', '/api/generalization', { situations: 10 });
  panel.drawGeneralization((await api('GET', '/api/generalization')).data);
  subscribe({
    state: applyState,
    robot: (r) => {
      if (server.state) server.state.robot = r;
      scene.updateRobot(r);
      if (edits.handGizmoShown()) edits.placeGizmo();
    },
    // An object carried in a gripper moves with it (the server publishes the world as it changes).
    world: (w) => {
      if (!server.state) return;
      server.state.world = w;
      scene.drawWorld(w);
      edits.placeGizmo();
    },
    response: (r) => panel.sayLine(r.sentence, r.outcome === 'refused'),
    // What a shuffle did; after an execution in simulation, whether the task succeeded.
    note: (n) => panel.sayLine(n.sentence, !n.ok),
    progress: panel.showProgress,
    generalization: panel.drawGeneralization,
  });
  window.pbdScene.ready = true;
}

// Test hook (browser tests): what the scene holds, and where things are on screen.
window.pbdScene = {
  ready: false,
  counts: () => ({ ...scene.counts }),
  reachability: () => server.reach,
  // The checked moves drawn red with their obstacle: [{step, arm, link, obstacle, drawn}].
  collisions: () => edits.drawnCollisions(),
  // The free-dimension markers and recorded motion lines drawn: {free: [...], motions: [...]}.
  extensions: scene.drawnExtensions,
  // The arm preview: which step and arm it shows and where its wrist link (the frame arm
  // states are recorded in) is in the scene, or only the panel's sentence when hidden.
  ghost() {
    const info = panel.previewInfo();
    const g = scene.ghostInfo();
    return g ? { ...g, info } : { visible: false, info };
  },
  state: () => server.state,
  // The generalization list as drawn: [{situation, success, text}].
  generalization: () => [...document.querySelectorAll('#generalization li')].map((li) =>
    ({ situation: Number(li.dataset.situation), success: li.className === 'success', text: li.textContent })),
  // The frame warnings drawn in the step list: [{step, kind, text}].
  warnings: () => [...document.querySelectorAll('#steps li .warning')].map((d) =>
    ({ step: Number(d.closest('li').dataset.step), kind: d.dataset.kind, text: d.textContent })),
  // Where the page draws world object `name` (its centre in base_link), or null.
  objectPosition: scene.objectPosition,
  said: panel.said,
  // Page coordinates of the centre of step `step`'s gripper of `arm` (or a landmark / object by name).
  screenPosition: scene.screenPosition,
  // Page coordinates of a scene point, and the gizmo as drawn (pose, mode, handle under the pointer).
  pageOf: scene.pageOf,
  gizmo: scene.gizmoShown,
  // What a hovered menu entry or step-list item lights up in the view: {kind, name | step,
  // arm, meshes} or null.
  marked: scene.marked,
  camera: scene.camera,
};
start().catch((e) => { document.getElementById('error').textContent = 'GUI failed to start: ' + e; });
