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

// One button per dialog command (GET /api/commands), in the order of core/commands.h.
export function drawCommands(commands, onCommand) {
  const box = $('commands');
  for (const c of commands) {
    const b = document.createElement('button');
    b.textContent = c.phrase;
    b.dataset.command = c.id;
    b.onclick = () => onCommand(c.id);
    box.appendChild(b);
  }
}

export function drawActions(s, onSelect) {
  const ul = $('actions');
  ul.innerHTML = '';
  s.actions.forEach((a, i) => {
    const li = document.createElement('li');
    li.textContent = `${a.name} (${a.num_steps} steps)`;
    li.dataset.id = a.id;
    if (i === s.current_index) li.className = 'current';
    li.onclick = () => onSelect(a.id);
    ul.appendChild(li);
  });
  $('redo').disabled = !s.can_redo;
}

// The step list of `action`: one entry per step, one span per arm. selected: {step, arm}
// or null; handlers: select(step, arm), hover({step, arm} or null).
export function drawSteps(action, selected, handlers) {
  const list = $('steps');
  list.innerHTML = '';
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
      li.append(span, arm === 'right' ? '; ' : '');
    }
    list.appendChild(li);
  });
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
