// Browser test: a novice programs the default pick-and-place (the snack box onto the plate,
// datasets/scenes/tabletop.json) through the page alone, in headless Debian Chromium.
//
// Everything the robot is told goes through what a person uses: the command buttons, the
// hand's gizmo dragged with the mouse (press on a rendered handle, move, release), the
// gizmo's translate/rotate button, right-click menus (a step's reference frame; renaming
// the plate, refused when empty or taken, Ctrl+Z and Ctrl+Shift+Z) and the Shuffle button. The test sends
// no request of its own; it reads the page's test hook (window.pbdScene) only to know
// where things are drawn, as a person sees them, and to check what the server answered.
// The hand is brought to each pose as a person does it: drag a handle, look where the
// hand went, drag again (at most a few rounds per pose, 2 mm and 2 degrees close).
// Then the scene is shuffled, the objects recorded, the action executed, and the page must
// say the scene's success criterion holds; the box's distance to the plate centre is read
// from the state the page drew.
//
// Environment: see harness.mjs. Screenshots go to $PBD_ARTIFACT_DIR (novice_*.png;
// novice_labelled.png, with callouts, is docs/img/gui.png).
import path from 'node:path';
import { checker, environment, labelledScreenshot, launchBrowser, openGui, startServer } from './harness.mjs';

const env = environment();
// --verbose: one line per drag (what was asked, what the hand did).
const verbose = process.argv.includes('--verbose') ? (line) => console.log('  ' + line) : () => {};
const { check, fail, summary, seconds } = checker();

// ---- small vector and quaternion algebra ({x, y, z, w} as the state sends them) ----------------
const add = (a, b) => a.map((v, i) => v + b[i]);
const sub = (a, b) => a.map((v, i) => v - b[i]);
const scale = (a, s) => a.map((v) => v * s);
const dot = (a, b) => a.reduce((t, v, i) => t + v * b[i], 0);
const norm = (a) => Math.hypot(...a);
const unit = (a) => scale(a, 1 / norm(a));
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const qmul = (a, b) => ({
  w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
  x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
  y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
  z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
});
const qinv = (q) => ({ w: q.w, x: -q.x, y: -q.y, z: -q.z });
const qangle = (q) => 2 * Math.acos(Math.min(1, Math.abs(q.w)));
// R = Rz(yaw) * Ry(pitch) * Rx(roll) (roll applied first; all about the base's axes).
function zyx(q) {
  return {
    X: Math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y)),
    Y: Math.asin(Math.max(-1, Math.min(1, 2 * (q.w * q.y - q.z * q.x)))),
    Z: Math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)),
  };
}
// The signed angle of rotation q about unit axis a (its twist), in (-pi, pi]: q and -q
// are the same rotation, the one with w >= 0 is read.
const twist = (q, a) => (q.w < 0 ? -2 : 2) * Math.atan2(dot([q.x, q.y, q.z], a), Math.abs(q.w));
const AXES = { X: [1, 0, 0], Y: [0, 1, 0], Z: [0, 0, 1] };
const degrees = (r) => (r * 180) / Math.PI;

// The gripper pointing down, turned so that its fingers close along base x (across the
// snack box's 4.5 cm side; the scene turns the box 90 degrees and its 10 cm side is wider
// than the 9 cm the gripper opens).
const DOWN_ACROSS = { x: -0.5, y: 0.5, z: 0.5, w: 0.5 };
// Tool points (between the fingertips, where the gizmo sits) of the demonstration: the
// box's centre is (0.62, -0.20, 0.74), the plate's (0.68, 0, 0.7125) (tabletop.json).
const DEMO = [
  { tool: [0.62, -0.20, 0.86], then: 'save_pose', what: 'approach, 12 cm above the box' },
  { tool: [0.62, -0.20, 0.755], then: 'close_right_hand', what: 'grasp, 1.5 cm above its centre' },
  { tool: [0.62, -0.20, 0.89], then: 'save_pose', what: 'lift' },
  { tool: [0.68, 0.0, 0.8525], then: 'save_pose', what: 'over the plate' },
  { tool: [0.68, 0.0, 0.7625], then: 'open_right_hand', what: 'place and let go' },
];
const CLOSE_POSITION = 0.002, CLOSE_ANGLE = (2 * Math.PI) / 180;

const server = await startServer(env);
let browser = null;
try {
  browser = await launchBrowser(env);
  console.log(`pbd serve and chromium up after ${seconds()} s`);
  const page = await openGui(browser, server.url);
  console.log(`page ready after ${seconds()} s`);
  const pageErrors = [];
  const refusedMoves = [];
  let refusedEdits = 0;
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    const where = (m.location() && m.location().url) || '';
    // A reachability answer for a state that changed meanwhile is dropped by the page (app.js).
    if (where.includes('/api/reachability') && m.text().includes('409')) return;
    // A hand dragged where IK finds no solution snaps back: the page shows the refusal.
    if (where.includes('/api/arm/pose')) { refusedMoves.push(m.text()); return; }
    // The renames refused on purpose below (an empty name, a taken one): answers the page shows.
    if (where.includes('/api/edit') && m.text().includes('409')) { ++refusedEdits; return; }
    pageErrors.push(m.text() + (where ? ` (${where})` : ''));
  });
  // The page's own requests, to show the test made none: every /api/ request the page sends
  // comes from a click, a key or a drag below.
  const requests = [];
  page.on('request', (r) => { if (r.url().includes('/api/')) requests.push(`${r.method()} ${new URL(r.url()).pathname}`); });

  const state = () => page.evaluate(() => window.pbdScene.state());
  const said = () => page.evaluate(() => window.pbdScene.said());
  const gizmo = () => page.evaluate(() => window.pbdScene.gizmo());
  const pageOf = (p) => page.evaluate((p) => window.pbdScene.pageOf(p), p);
  const camera = () => page.evaluate(() => window.pbdScene.camera.position.toArray());
  // Two animation frames: the page has drawn (and its gizmo's handles are where they are shown).
  const drawn = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const until = (test, arg, timeout = 10000) => page.waitForFunction(test, arg, { timeout }).then(() => true, () => false);
  const waitSaid = (sentence, timeout = 10000) => until((s) => window.pbdScene.said().includes(s), sentence, timeout);
  const press = (id) => page.click(`#commands button[data-command="${id}"]`);
  const steps = async () => { const s = await state(); return s.current_action ? s.current_action.steps.length : 0; };

  // ---- the gizmo, by mouse --------------------------------------------------------------------
  // Where on the page handle `handle` ('X', 'Y', 'Z') lies along the direction `direction`
  // (base_link) from the gizmo's centre: the pointer is moved out from the centre until the
  // gizmo lights that handle (as a person finds it). The distance found last is tried first.
  // The handles are drawn at a fixed size on the page, so the distance found last (any
  // handle of that mode) is tried first, then nearer and farther in 6 px steps.
  const lastFound = { translate: 90, rotate: 90 };
  async function findHandle(handle, direction) {
    await drawn();
    const shown = await gizmo();
    const g = shown.pose.position;
    const c = await pageOf(g), e = await pageOf(add(g, scale(direction, 0.05)));
    const pxPer5cm = Math.hypot(e.x - c.x, e.y - c.y);
    const u = [(e.x - c.x) / pxPer5cm, (e.y - c.y) / pxPer5cm];
    const at = (d) => ({ x: c.x + u[0] * d, y: c.y + u[1] * d, along: (0.05 * d) / pxPer5cm });
    const lit = async (d) => { const p = at(d); await page.mouse.move(p.x, p.y); return (await gizmo()).handle === handle; };
    const first = lastFound[shown.mode];
    for (let step = 0; step <= 30; ++step) {
      const d = first + (step % 2 ? 1 : -1) * 6 * Math.ceil(step / 2);
      if (d < 8 || d > 240 || !(await lit(d))) continue;
      lastFound[shown.mode] = d;
      return at(d);
    }
    verbose(`no ${handle} handle found along ${direction.map((v) => v.toFixed(2))}`);
    return null;
  }
  // The gizmo has come to rest where the server put the hand (the answer to the move can
  // arrive before the robot's new state): the same pose in two reads 150 ms apart, drawn.
  async function settled() {
    let last = '';
    for (let i = 0; i < 20; ++i) {
      const now = JSON.stringify((await gizmo()).pose);
      if (now === last) break;
      last = now;
      await page.waitForTimeout(150);
    }
    await drawn();
  }
  // Press at `from`, move to `to` in small steps, release; resolves with the HTTP status of
  // the move the page then asks for (POST /api/arm/pose), or null when it asked none.
  async function drag(from, to) {
    const answer = page.waitForResponse((r) => r.url().includes('/api/arm/pose'), { timeout: 30000 }).catch(() => null);
    await page.mouse.move(from.x, from.y);
    await page.mouse.down();
    for (let i = 1; i <= 8; ++i) await page.mouse.move(from.x + ((to.x - from.x) * i) / 8, from.y + ((to.y - from.y) * i) / 8);
    await page.mouse.up();
    const r = await answer;
    await settled();
    return r ? r.status() : null;
  }
  // How far along the line g + t * axis the point drawn at page point `p` is (a few Newton
  // steps on the projection, which is not linear in t: perspective).
  async function pointUnder(g, axis, p) {
    let t = p.along;
    for (let i = 0; i < 3; ++i) {
      const q = await pageOf(add(g, scale(axis, t))), q2 = await pageOf(add(g, scale(axis, t + 0.01)));
      const du = [(q2.x - q.x) / 0.01, (q2.y - q.y) / 0.01];
      t += ((p.x - q.x) * du[0] + (p.y - q.y) * du[1]) / (du[0] * du[0] + du[1] * du[1]);
    }
    return t;
  }
  // Slides the hand `d` metres along base axis `name` by its translate arrow: the press is
  // on the arrow at `along` metres from the centre, the release where that arrow point
  // moved by d is drawn.
  async function slide(name, d) {
    const h = await findHandle(name, AXES[name]);
    if (!h) return null;
    const g = (await gizmo()).pose.position;
    const along = await pointUnder(g, AXES[name], h);
    const to = await pageOf(add(g, scale(AXES[name], along + d)));
    const status = await drag(h, to);
    const moved = sub((await gizmo()).pose.position, g)[['X', 'Y', 'Z'].indexOf(name)];
    verbose(`slide ${name} ${(1000 * d).toFixed(1)} mm: moved ${(1000 * moved).toFixed(1)} mm (HTTP ${status}) ` +
            `press ${h.x.toFixed(1)},${h.y.toFixed(1)} -> ${to.x.toFixed(1)},${to.y.toFixed(1)}`);
    return status;
  }
  // Turns the hand by `angle` about base axis `name` by its rotation ring. TransformControls
  // turns by offset . (axis x eye) * 20 / distance-to-camera (three.js r187,
  // TransformControls.pointerMove): the drag goes along axis x eye on the page by the
  // offset that angle needs, scaled by what the last turn about that axis achieved.
  const turnGain = { X: 1, Y: 1, Z: 1 };
  async function turn(name, angle) {
    const before = (await gizmo()).pose;
    const g = before.position, cam = await camera();
    const eye = unit(sub(cam, g));
    const side = cross(AXES[name], eye);
    const h = await findHandle(name, unit(side));
    if (!h) return null;
    const metres = (angle * norm(sub(cam, g))) / 20 / turnGain[name];
    const c = await pageOf(g), e = await pageOf(add(g, scale(unit(side), metres)));
    const status = await drag(h, { x: h.x + e.x - c.x, y: h.y + e.y - c.y });
    const after = (await gizmo()).pose;
    const done = twist(qmul(after.orientation, qinv(before.orientation)), AXES[name]);
    // What this turn achieved of what it asked teaches the next one (a refused move achieved nothing).
    verbose(`turn ${name} ${degrees(angle).toFixed(1)} deg: turned ${degrees(done).toFixed(1)} (HTTP ${status}, gain ${turnGain[name].toFixed(2)})`);
    if (status === 200 && Math.abs(angle) > 0.05 && Math.abs(done) > 0.01)
      turnGain[name] = Math.max(0.2, Math.min(5, turnGain[name] * (done / angle)));
    return status;
  }
  // Turns the hand to `target` or to `target` turned a half turn about the gripper's own
  // axis (the fingers are alike: the same grasp), whichever is nearer: about the base's
  // axes, x then y then z (R = Rz Ry Rx), at most 60 degrees a drag, and again while it is
  // more than 2 degrees off; a refused turn is tried at half the angle.
  const HALF_TURN_X = { x: 1, y: 0, z: 0, w: 0 };
  const restTo = (target, q) => {
    const a = qmul(target, qinv(q)), b = qmul(qmul(target, HALF_TURN_X), qinv(q));
    return qangle(a) <= qangle(b) ? a : b;
  };
  async function orient(target) {
    for (let round = 0; round < 8; ++round) {
      const rest = restTo(target, (await gizmo()).pose.orientation);
      if (qangle(rest) < CLOSE_ANGLE) return true;
      const e = zyx(rest);
      for (const name of ['X', 'Y', 'Z']) {
        if (Math.abs(e[name]) < CLOSE_ANGLE / 2) continue;
        const angle = Math.max(-Math.PI / 3, Math.min(Math.PI / 3, e[name]));
        if ((await turn(name, angle)) !== 200) await turn(name, angle / 2);
      }
    }
    return qangle(restTo(target, (await gizmo()).pose.orientation)) < CLOSE_ANGLE;
  }
  // Moves the hand's tool point to `target` along the base's axes (up first when it goes
  // up, down last when it goes down: the fingers come onto the box from above), at most
  // 25 cm a drag, until it is within 2 mm.
  async function reach(target) {
    for (let round = 0; round < 8; ++round) {
      const rest = sub(target, (await gizmo()).pose.position);
      if (norm(rest) < CLOSE_POSITION) return true;
      for (const name of rest[2] > 0 ? ['Z', 'X', 'Y'] : ['X', 'Y', 'Z']) {
        const d = sub(target, (await gizmo()).pose.position)[name === 'X' ? 0 : name === 'Y' ? 1 : 2];
        if (Math.abs(d) < CLOSE_POSITION / 2) continue;
        const status = await slide(name, Math.max(-0.25, Math.min(0.25, d)));
        if (status !== 200) await slide(name, Math.max(-0.25, Math.min(0.25, d)) / 2);
      }
    }
    return norm(sub(target, (await gizmo()).pose.position)) < CLOSE_POSITION;
  }

  // ---- 1. an action, the objects, the arm released -------------------------------------------
  await press('create_new_action');
  check(await waitSaid('Created action 1.'), 'CREATE NEW ACTION -> "Created action 1."');
  await press('record_object_poses');
  check(await waitSaid('Object poses recorded.'), 'RECORD OBJECT POSES -> "Object poses recorded."');
  check(await until(() => window.pbdScene.counts().landmarks === 3), 'three landmarks drawn');
  await press('release_right_arm');
  check(await waitSaid('Right arm released.'), 'RELEASE RIGHT ARM -> "Right arm released."');
  await page.click('#drag-right');
  check((await gizmo()) !== null, '"Drag right hand": the hand\'s gizmo is shown');

  // ---- 2. the gripper turned to point down, by the rotation rings -----------------------------
  const t0 = Date.now();
  await page.click('#gizmo-mode');
  check((await gizmo()).mode === 'rotate', 'the gizmo button switches to rotation');
  const turned = await orient(DOWN_ACROSS);
  const off = degrees(qangle(restTo(DOWN_ACROSS, (await gizmo()).pose.orientation)));
  check(turned, `dragging the rings turned the gripper to point down, ${off.toFixed(1)} degrees off ` +
        `(${((Date.now() - t0) / 1000).toFixed(1)} s)`);
  await page.click('#gizmo-mode');
  check((await gizmo()).mode === 'translate', 'and back to translation');

  // ---- 3. the demonstration: drag, then the button --------------------------------------------
  let saved = 0;
  for (const d of DEMO) {
    const t = Date.now();
    const there = await reach(d.tool);
    const at = (await gizmo()).pose.position;
    check(there, `hand dragged to the ${d.what}: ${(1000 * norm(sub(d.tool, at))).toFixed(1)} mm off ` +
          `(${((Date.now() - t) / 1000).toFixed(1)} s)`);
    await press(d.then);
    check(await until((n) => window.pbdScene.state().current_action.steps.length === n, ++saved),
          `${d.then.toUpperCase().replace(/_/g, ' ')} saved step ${saved}`);
    if (d.then === 'close_right_hand') {
      const box = (await state()).world.objects.find((o) => o.name === 'snack box');
      check(box.held_by === 'right', `the snack box is in the hand (held by ${box.held_by})`);
    }
  }
  await page.keyboard.press('Escape');
  let s = await state();
  const placed = s.world.objects.find((o) => o.name === 'snack box').pose.position;
  check(Math.hypot(placed[0] - 0.68, placed[1]) < 0.03, `the demonstration put the box on the plate (${placed.map((v) => v.toFixed(3))})`);
  check(s.current_action.steps.every((st) => st.left.frame === 'base'), 'the idle left arm stayed in the base frame at every step');
  await page.screenshot({ path: path.join(env.artifacts, 'novice_demonstrated.png') });

  // ---- 4. the reference frames, read and set in the right-click menus --------------------------
  // The grasp belongs to the box, the place to the plate: a novice checks each step's menu
  // and picks the landmark where the ✓ is not on it.
  const frameOf = (k) => page.evaluate((k) => window.pbdScene.state().current_action.steps[k].right.frame, k);
  for (const [k, want] of [[0, 'box'], [1, 'box'], [3, 'plate'], [4, 'plate']]) {
    const p = await page.evaluate((k) => window.pbdScene.screenPosition('step', k, 'right'), k);
    await page.mouse.click(p.x, p.y, { button: 'right' });
    const title = await page.locator('#menu .title').first().textContent();
    if (title !== `Step ${k + 1}, right arm`) {
      // Overlapping grippers: the step list has the same menu.
      await page.keyboard.press('Escape');
      await page.click(`#steps li[data-step="${k}"] .arm[data-arm="right"]`, { button: 'right' });
    }
    const ticked = (await page.locator('#menu [data-frame]').allTextContents()).find((t) => t.startsWith('✓'));
    if (!ticked || ticked.slice(1).trim() !== want) {
      await page.click(`#menu [data-frame="${want}"]`);
      await until(([k, f]) => window.pbdScene.state().current_action.steps[k].right.frame === f, [k, want]);
    } else {
      await page.keyboard.press('Escape');
    }
    check((await frameOf(k)) === want, `step ${k + 1}'s menu: relative to ${want} (was ${ticked ? ticked.slice(1).trim() : 'unmarked'})`);
  }

  // ---- 5. the plate renamed from its menu: refused when empty, undone, redone -----------------
  // Right-click the plate's green box (off its centre: the place step's gripper is over it).
  async function landmarkMenu(name) {
    const l = (await state()).current_action.landmarks.find((x) => x.name === name);
    const [x, y, z] = l.pose.position, r = 0.35 * l.dimensions[0], top = z + l.dimensions[2] / 2;
    for (const [dx, dy] of [[0, r], [-r, 0], [r, 0], [0, -r]]) {
      const p = await pageOf([x + dx, y + dy, top]);
      await page.mouse.click(p.x, p.y, { button: 'right' });
      if (await page.locator('#menu').isVisible() &&
          (await page.locator('#menu .title').first().textContent()) === `Landmark ${name}`) return true;
      await page.keyboard.press('Escape');
    }
    return false;
  }
  async function renameLandmark(name, to) {
    if (!(await landmarkMenu(name))) return false;
    await page.click('#menu .item:has-text("Rename")');
    await page.fill('#menu input.rename', to);
    await page.keyboard.press('Enter');
    return true;
  }
  const placeFrames = () => page.evaluate(() => window.pbdScene.state().current_action.steps.slice(3).map((st) => st.right.frame));
  check(await renameLandmark('plate', ''), 'right-click on the plate: its menu, "Rename"');
  check(await waitSaid('RENAME LANDMARK refused: the new name is empty.'), 'an empty name is refused in the one wording');
  check(await renameLandmark('plate', 'cup'), 'the plate\'s menu again');
  check(await waitSaid('RENAME LANDMARK refused: the name cup is taken by another landmark.'), 'a taken name is refused');
  check(await renameLandmark('plate', 'dinner plate'), 'and again: "dinner plate"');
  check(await until(() => window.pbdScene.state().current_action.landmarks.some((l) => l.name === 'dinner plate')),
        'the plate is renamed');
  check(JSON.stringify(await placeFrames()) === '["dinner plate","dinner plate"]', `steps 4 and 5 follow it (${await placeFrames()})`);
  check(await until(() => window.pbdScene.screenPosition('landmark', 'dinner plate') !== null), 'the view labels the new name');
  await page.mouse.move(1270, 790);
  await page.keyboard.press('Control+z');
  check(await until(() => window.pbdScene.state().current_action.steps[4].right.frame === 'plate'), 'Ctrl+Z: plate again');
  await page.keyboard.press('Control+Shift+z');
  check(await until(() => window.pbdScene.state().current_action.steps[4].right.frame === 'dinner plate'),
        'Ctrl+Shift+Z: dinner plate again (kept for the run below)');

  // The picture of docs/img/gui.png: step 2 (the grasp) selected, with callouts.
  await page.click('#steps li[data-step="1"] .arm[data-arm="right"]');
  await until(() => window.pbdScene.ghost().visible, null, 15000);
  await page.mouse.move(1270, 790);
  const at = (kind, key) => page.evaluate(([kind, key]) => window.pbdScene.screenPosition(kind, key, 'right'), [kind, key]);
  const inPanel = (selector) => page.evaluate((sel) => {
    const r = document.querySelector(sel).getBoundingClientRect();
    return { x: r.left, y: r.top + 10 };
  }, selector);
  const wrist = (await page.evaluate(() => window.pbdScene.ghost())).wrist;
  await labelledScreenshot(page, [
    { at: await at('step', 1), text: 'selected step: its gizmo at the tool point, axis triad', dx: -420, dy: -260 },
    { at: await at('step', 3), text: 'step grippers, numbered; red if unreachable', dx: 60, dy: -200 },
    { at: await at('landmark', 'dinner plate'), text: 'landmark (green), renamed from its menu', dx: 20, dy: 150 },
    { at: await at('landmark', 'cup'), text: 'landmark named by kind', dx: 40, dy: 90 },
    { at: wrist && (await pageOf(wrist)), text: 'blue arm: IK solution of the selected step', dx: -300, dy: 110 },
    { at: await inPanel('#said'), text: 'what the robot said (fixed height)', dx: -280, dy: 0 },
    { at: await inPanel('#commands'), text: 'commands by stage; greyed when refused', dx: -330, dy: 30 },
    { at: await inPanel('#steps'), text: 'step list: hover, click, right-click', dx: -300, dy: 0 },
  ], path.join(env.artifacts, 'novice_labelled.png'));
  await page.keyboard.press('Escape');

  // ---- 6. a new situation, then the robot does it --------------------------------------------
  const before = JSON.stringify((await state()).world.objects);
  await page.click('#shuffle');
  check(await until((b) => JSON.stringify(window.pbdScene.state().world.objects) !== b, before), 'Shuffle objects drew a new situation');
  check((await said()).some((l) => l.startsWith('Situation 1 from the scene\'s ranges')), 'and said what it drew');
  await press('hold_right_arm');
  await press('record_object_poses');
  check(await until((n) => { const s = window.pbdScene.said(); return s.filter((l) => l === 'Object poses recorded.').length === n; }, 2),
        'RECORD OBJECT POSES in the new situation');
  await press('execute_action');
  check(await waitSaid('Starting execution.'), 'EXECUTE ACTION -> "Starting execution."');
  check(await waitSaid('Execution ended.', 120000), `execution ended ("${(await said()).slice(-1)[0]}")`);
  check(await waitSaid('The scene\'s success criterion holds.'), 'the page says the scene\'s success criterion holds');
  s = await state();
  check(s.world_landmarks.some((l) => l.name === 'dinner plate'), 'perception in the new situation kept the name "dinner plate"');
  const snack = s.world.objects.find((o) => o.name === 'snack box').pose.position;
  const plate = s.world.objects.find((o) => o.name === 'plate').pose.position;
  const miss = Math.hypot(snack[0] - plate[0], snack[1] - plate[1]);
  console.log(`the snack box ended ${(100 * miss).toFixed(1)} cm from the plate centre, ${(100 * (snack[2] - plate[2])).toFixed(1)} cm above it`);
  check(miss < 0.05 && snack[2] > plate[2], 'the snack box is on the plate (within 5 cm of its centre, above it)');
  await page.screenshot({ path: path.join(env.artifacts, 'novice_executed.png') });

  check(pageErrors.length === 0, `no errors in the page (${pageErrors.join(' | ')})`);
  check(refusedEdits === 2, `two edits refused, the empty and the taken name (${refusedEdits})`);
  const moves = requests.filter((r) => r === 'POST /api/arm/pose').length;
  console.log(`${moves} hand moves from gizmo drags (${refusedMoves.length} refused by IK and snapped back); ` +
              `${requests.length} API requests, all from the page`);
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  server.stop();
}
process.exit(summary() === 0 ? 0 : 1);
