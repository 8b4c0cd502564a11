// The side panel: what the robot said, the command buttons, the action list, the step
// list and the preview's sentence. It draws what it is given and calls back with what
// the person clicked; it never talks to the server itself.
const $ = (id) => document.getElementById(id);

export function sayLine(text, refused) {
  const div = document.createElement('div');
  div.textContent = text;
  if (refused) div.className = 'refused';
  const said = $('said');
  said.appendChild(div);
  said.scrollTop = said.scrollHeight;
}
export const said = () => [...document.querySelectorAll('#said div')].map((d) => d.textContent);

// A failed request's message under the panel ('' clears it); logged too unless the robot says it.
export function showError(message, spoken) {
  $('error').textContent = message;
  if (message && !spoken) sayLine(message, true);
}

// The dialog's commands grouped by the stage of programming they belong to.
const kGroups = [
  ['Action', ['create_new_action', 'next_action', 'previous_action', 'save_pose', 'delete_last_pose', 'delete_all_poses',
              'record_motion', 'stop_recording_motion']],
  ['Arms and hands', ['release_right_arm', 'hold_right_arm', 'open_right_hand', 'close_right_hand',
                      'release_left_arm', 'hold_left_arm', 'open_left_hand', 'close_left_hand']],
  ['Perception', ['record_object_poses']],
  ['Execution', ['execute_action', 'execute_with_other_arm', 'repeat_action_until_done', 'stop_execution']],
  ['Undo', ['undo']],
  ['Speech', ['test_microphone']],
];
// One button per dialog command (GET /api/commands), grouped by stage; a command not in
// a group (a newer server) goes to the last one. onCommand(id) returns a promise: the
// button stays disabled until it settles, so a double-click sends one request.
export function drawCommands(commands, onCommand) {
  const box = $('commands');
  const groups = new Map();
  for (const [title, ids] of kGroups) {
    const div = document.createElement('div');
    div.className = 'group';
    div.dataset.group = title;
    const h = document.createElement('span');
    h.className = 'group-title';
    h.textContent = title;
    div.appendChild(h);
    box.appendChild(div);
    for (const id of ids) groups.set(id, div);
  }
  for (const c of commands) {
    const b = document.createElement('button');
    b.textContent = c.phrase;
    b.dataset.command = c.id;
    b.onclick = async () => {
      b.dataset.busy = '1';
      b.disabled = true;
      try { await onCommand(c.id); } finally { delete b.dataset.busy; updateButtons(lastState); }
    };
    (groups.get(c.id) || box.lastElementChild).appendChild(b);
  }
  if (groups.has('undo')) groups.get('undo').appendChild($('redo'));
}

// Greys the commands the session would refuse now (it still decides: this only saves a
// click on something that cannot work).
let lastState = null;
export function updateButtons(s) {
  lastState = s;
  if (!s) return;
  const action = s.current_action;
  const busy = s.executing;
  const allowed = {
    save_pose: !!action, delete_last_pose: !!(action && action.steps.length),
    delete_all_poses: !!(action && action.steps.length), execute_action: !!(action && action.steps.length),
    repeat_action_until_done: !!(action && action.steps.length),
    execute_with_other_arm: !!(action && action.steps.length),
    record_motion: !!action && !s.recording_motion, stop_recording_motion: !!s.recording_motion,
    stop_execution: busy, undo: s.can_undo,
    next_action: s.current_index !== null && s.current_index + 1 < s.actions.length,
    previous_action: s.current_index !== null && s.current_index > 0,
  };
  for (const b of document.querySelectorAll('#commands button[data-command]')) {
    const id = b.dataset.command;
    // While a motion is recorded the session takes only the arm and motion commands.
    const recordingRefuses = s.recording_motion && !/^(release|hold)_|_motion$|^test_microphone$/.test(id);
    const ok = busy ? id === 'stop_execution' : !recordingRefuses && (allowed[id] === undefined ? true : allowed[id]);
    b.disabled = !!b.dataset.busy || !ok;
  }
  $('redo').disabled = busy || !s.can_redo;
  showRecording(s);
}

// RECORD MOTION on: the panel says so, with the samples kept per arm so far (the state's
// recording_motion and motion_samples), until STOP RECORDING MOTION.
function showRecording(s) {
  const line = $('recording');
  line.hidden = !s.recording_motion;
  const n = s.motion_samples || { right: 0, left: 0 };
  line.textContent = s.recording_motion ? `● Recording motion: ${n.right} right, ${n.left} left samples` : '';
}

// The library's actions; handlers: select(id), rename(id, name), remove(id). Click a name
// to make it current; its pencil renames it in place (Enter keeps, Escape drops), its
// cross deletes it after a confirmation (deleting is not undoable).
export function drawActions(s, handlers) {
  const ul = $('actions');
  if (ul.querySelector('input')) return;  // a rename being typed is not redrawn away
  ul.innerHTML = '';
  s.actions.forEach((a, i) => {
    const li = document.createElement('li');
    li.dataset.id = a.id;
    if (i === s.current_index) li.className = 'current';
    const name = document.createElement('span');
    name.className = 'name';
    name.textContent = `${a.name} (${a.num_steps} steps)`;
    name.onclick = () => handlers.select(a.id);
    const rename = document.createElement('button');
    rename.className = 'rename';
    rename.title = 'Rename';
    rename.textContent = '✎';
    rename.onclick = () => {
      const input = document.createElement('input');
      input.value = a.name;
      input.onkeydown = (e) => {
        if (e.key === 'Enter') { input.remove(); handlers.rename(a.id, input.value); }
        else if (e.key === 'Escape') { input.remove(); drawActions(s, handlers); }
        e.stopPropagation();
      };
      name.replaceWith(input);
      input.focus();
      input.select();
    };
    const remove = document.createElement('button');
    remove.className = 'delete';
    remove.title = 'Delete';
    remove.textContent = '✕';
    remove.onclick = () => {
      if (confirm(`Delete "${a.name}" from the library? This cannot be undone.`)) handlers.remove(a.id);
    };
    li.append(name, ' ', rename, remove);
    ul.appendChild(li);
  });
  updateButtons(s);
}

// The step list of `action`: one entry per step, one span per arm. selected: {step, arm}
// or null; handlers: select(step, arm), hover({step, arm} or null), menu(step, arm, event)
// (right-click: the same menu as the step's gripper, for markers that overlap in the view),
// fix(warning) (a warning's one-click fix), armSwitching(value) (the action's setting). A step with frame warnings (action.warnings)
// shows each under it: an icon, the sentence and a button naming the fix.
export function drawSteps(action, selected, handlers) {
  const list = $('steps');
  list.innerHTML = '';
  // The action's stored arm switching (set_arm_switching, undoable): shown as stored.
  const switching = $('arm-switching');
  switching.disabled = !action || !handlers.armSwitching;
  switching.value = action ? action.arm_switching || 'auto' : 'auto';
  switching.onchange = () => handlers.armSwitching(switching.value);
  if (!action) return;
  action.steps.forEach((step, k) => {
    const li = document.createElement('li');
    li.dataset.step = k;
    li.onclick = () => handlers.select(k, 'right');
    const here = selected && selected.step === k;
    if (here) li.className = 'selected';
    // One entry per arm: click selects that arm's pose, hover previews it.
    for (const arm of ['right', 'left']) {
      const span = document.createElement('span');
      span.className = 'arm' + (here && selected.arm === arm ? ' selected' : '');
      span.dataset.arm = arm;
      span.textContent = `${arm}: ${step[arm].frame}, ${step[arm].gripper}`;
      span.onclick = (e) => { e.stopPropagation(); handlers.select(k, arm); };
      span.onmouseenter = () => handlers.hover({ step: k, arm });
      span.onmouseleave = () => handlers.hover(null);
      span.oncontextmenu = (e) => { e.preventDefault(); e.stopPropagation(); handlers.menu(k, arm, e); };
      li.append(span, arm === 'right' ? '; ' : '');
    }
    if (here && handlers.free) li.appendChild(freeToggles(k, selected.arm, step[selected.arm].free || [], handlers.free));
    for (const w of (action.warnings || []).filter((x) => x.step === k)) li.appendChild(warningLine(w, handlers.fix));
    list.appendChild(li);
  });
}

// Relaxed relativity: the selected step and arm's six toggles (x y z roll pitch yaw free
// in its reference frame); a change sends the whole new set (free(step, arm, names)).
const DIMENSIONS = ['x', 'y', 'z', 'roll', 'pitch', 'yaw'];
function freeToggles(k, arm, free, onChange) {
  const div = document.createElement('div');
  div.className = 'free';
  div.append('free: ');
  for (const d of DIMENSIONS) {
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.dataset.dim = d;
    box.checked = free.includes(d);
    box.onclick = (e) => e.stopPropagation();
    box.onchange = () => {
      const now = DIMENSIONS.filter((x) => (x === d ? box.checked : free.includes(x)));
      onChange(k, arm, now);
    };
    label.append(box, d);
    div.append(label, ' ');
  }
  return div;
}

function warningLine(w, fix) {
  const div = document.createElement('div');
  div.className = 'warning';
  div.dataset.kind = w.kind;
  div.dataset.arm = w.arm;
  const icon = document.createElement('span');
  icon.className = 'warning-icon';
  icon.textContent = '⚠';
  icon.title = 'Frame warning';
  const text = document.createElement('span');
  text.className = 'warning-sentence';
  text.textContent = ' ' + w.sentence + ' ';
  const button = document.createElement('button');
  button.className = 'fix';
  button.textContent = w.fix_label;
  button.onclick = async (e) => {
    e.stopPropagation();
    button.disabled = true;
    try { await fix(w); } finally { button.disabled = false; }
  };
  div.append(icon, text, button);
  div.onclick = (e) => e.stopPropagation();
  return div;
}

// Marks the steps that are not reachable now ([{step, arm, reason}]) in the step list.
export function markUnreachable(unreachable) {
  const items = document.querySelectorAll('#steps li');
  items.forEach((li) => { li.title = ''; li.style.color = ''; });
  for (const u of unreachable) {
    const li = items[u.step];
    if (li) { li.style.color = '#b00'; li.title += `${u.arm} arm unreachable now: ${u.reason}\n`; }
  }
}

export function setPreviewInfo(text, unreachable = false) {
  const info = $('preview-info');
  info.textContent = text;
  info.className = unreachable ? 'unreachable' : '';
}
export const previewInfo = () => $('preview-info').textContent;
export const previewWanted = () => $('preview-arm').checked;

export function showProgress(p) {
  $('progress').textContent =
    p.phase === 'finished' ? '' : `step ${p.step} of ${p.num_steps}: ${p.phase}${p.detail ? ' (' + p.detail + ')' : ''}`;
}

// The generalization check (GET /api/generalization's document, or a "generalization"
// event): one line per situation, success or the failing step and reason, the warned
// steps the failure points at, and the objects' final places as the situation's picture.
export function drawGeneralization(g) {
  const summary = $('generalization-summary');
  const list = $('generalization');
  const button = $('test-situations');
  button.disabled = !!(g && g.running);
  list.innerHTML = '';
  if (!g || !g.total) { summary.textContent = ''; return; }
  const ok = g.situations.filter((x) => x.success).length;
  summary.textContent = g.error ? `Check failed: ${g.error}`
    : g.running ? `Testing: ${g.done} of ${g.total} situations (${ok} succeeded so far)`
    : `${ok} of ${g.total} situations succeeded` + (g.report ? ` (${g.report.wall_seconds.toFixed(1)} s)` : '');
  const warnings = g.report ? g.report.warnings : [];
  for (const x of g.situations) {
    const li = document.createElement('li');
    li.className = x.success ? 'success' : 'failure';
    li.dataset.situation = x.situation;
    let text = x.success ? 'success' : `failed (${x.reason})` + (x.failing_step ? ` at step ${x.failing_step}` : '') +
      (x.message ? `: ${x.message}` : '');
    const steps = (x.related_warnings || []).map((i) => warnings[i]).filter((w) => w).map((w) => w.step);
    if (steps.length) text += ` — warned step${steps.length > 1 ? 's' : ''} ${[...new Set(steps)].join(', ')}`;
    li.textContent = text;
    li.title = 'Final object positions:\n' + x.objects.map((o) =>
      `${o.name}: (${o.position[0].toFixed(3)}, ${o.position[1].toFixed(3)}) yaw ${o.yaw_deg.toFixed(0)} deg`).join('\n');
    if (x.thumbnail_svg) {
      // The server's top view, as an image (an <img>'s SVG runs no script and loads nothing).
      const img = document.createElement('img');
      img.className = 'thumbnail';
      img.alt = `situation ${x.situation}: the final state from above`;
      img.src = 'data:image/svg+xml;charset=utf-8,' + encodeURIComponent(x.thumbnail_svg);
      li.appendChild(img);
    }
    list.appendChild(li);
  }
}
