// Browser test of the checked preview: a step's pose edited so that the move into it sweeps
// the hand through a tall box shows that move red and the box lit (window.pbdScene.collisions,
// the preview line names link and obstacle), and a grasp step, which may touch its object,
// says so in the preview line ("may touch: <landmark>").
//
// The scene (written here): a 30 cm tall, 6 cm wide box standing 20 cm from either end of a
// low move across it, 62 cm in front of the robot (at 55 cm the forearm of the edited step's
// own keyframe came within the margin of the box, 2026-12-25, so the keyframe was refused
// before its move could be drawn). The move is a sweep, not a push: it ends 17 cm past the
// box (core/contact_intent.h), so the box keeps the margin. Lifted keyframes rise at most 20 cm (ExecutorOptions::path_lifts), so
// the hand 8 cm above the table cannot pass over a 30 cm box, and the box stands in the way of
// the hand however the arm is folded: checked, the move is neither lifted nor re-planned, and
// the preview (a partial plan) keeps it marked as colliding. A snack box to grasp stands apart.
// `pbd serve` runs with --collision-check (its default is off: docs/safety.md). The test drives the demonstration
// through the API (the hand moves and the buttons), edits the pose as the gizmo does
// (POST /api/edit set_absolute_pose) and reads what the page drew.
//
// Environment: see harness.mjs. Screenshots go to $PBD_ARTIFACT_DIR (safety_*.png).
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { checker, collectPageErrors, environment, launchBrowser, openGui, startServer } from './harness.mjs';

const env = environment();
const { check, fail, summary, seconds } = checker();

const TABLE_TOP = 0.70;
const TOOL = 0.18;  // the tool point (fingertip centre) 0.18 m ahead of the wrist (sim_world.h)
const work = mkdtempSync(path.join(tmpdir(), 'pbd-safety-gui-'));
const scenePath = path.join(work, 'scene.json');
writeFileSync(scenePath, JSON.stringify({
  name: 'tall box in the way',
  table: { center: [0.80, 0.0, TABLE_TOP], size: [0.70, 1.20] },
  objects: [
    { name: 'tall box', shape: 'box', size: [0.06, 0.06, 0.30], position: [0.62, -0.25] },
    { name: 'snack box', shape: 'box', size: [0.10, 0.045, 0.08], position: [0.62, 0.15], yaw_deg: 90 },
  ],
}));

// The wrist pointing down (pitch 90 degrees); and turned so the fingers close along base x,
// across the snack box's 4.5 cm side.
const DOWN = { x: 0, y: Math.SQRT1_2, z: 0, w: Math.SQRT1_2 };
const DOWN_ACROSS = { x: -0.5, y: 0.5, z: 0.5, w: 0.5 };
// Wrist positions for tool points (x, y, height above the table).
const wrist = (x, y, h) => [x, y, TABLE_TOP + h + TOOL];
const DEMO = [
  { at: wrist(0.62, -0.45, 0.08), orientation: DOWN, then: 'save_pose', what: 'low, beside the tall box' },
  { at: wrist(0.62, -0.42, 0.16), orientation: DOWN, then: 'save_pose', what: 'a little higher, same side' },
  { at: wrist(0.62, 0.15, 0.055), orientation: DOWN_ACROSS, then: 'close_right_hand', what: 'grasp the snack box' },
];
// Where step 2 is edited to: low on the far side of the tall box.
const ACROSS = wrist(0.62, -0.05, 0.08);

const server = await startServer(env, ['--scene', scenePath, '--collision-check']);
let browser = null;
try {
  browser = await launchBrowser(env);
  const page = await openGui(browser, server.url);
  console.log(`page ready after ${seconds()} s`);
  const pageErrors = collectPageErrors(page);
  const state = () => page.evaluate(() => window.pbdScene.state());
  const until = (test, arg, timeout = 60000) => page.waitForFunction(test, arg, { timeout }).then(() => true, () => false);
  const waitSaid = (sentence) => until((s) => window.pbdScene.said().includes(s), sentence, 10000);
  const press = (id) => page.click(`#commands button[data-command="${id}"]`);
  const post = (url, body) => page.evaluate(async ({ url, body }) => {
    const r = await fetch(url, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
    return { status: r.status, text: await r.text() };
  }, { url, body });

  await press('create_new_action');
  check(await waitSaid('Created action 1.'), 'CREATE NEW ACTION');
  await press('record_object_poses');
  check(await waitSaid('Object poses recorded.'), 'RECORD OBJECT POSES');
  await press('release_right_arm');
  check(await waitSaid('Right arm released.'), 'RELEASE RIGHT ARM');
  for (const [i, d] of DEMO.entries()) {
    const r = await post('/api/arm/pose', { arm: 'right', pose: { position: d.at, orientation: d.orientation } });
    check(r.status === 200, `hand moved: ${d.what} (HTTP ${r.status} ${r.status === 200 ? '' : r.text})`);
    await press(d.then);
    check(await until((n) => { const s = window.pbdScene.state(); return s.current_action && s.current_action.steps.length === n; },
                      i + 1, 10000), `step ${i + 1} saved (${d.then})`);
  }
  const reachFor = (n) => until((n) => { const r = window.pbdScene.reachability(); return r && r.steps.length === n; }, n);
  check(await reachFor(DEMO.length), 'the page has the reachability of every step');
  let reach = await page.evaluate(() => window.pbdScene.reachability());
  const moveOf = (r, k) => r.steps[k].move || {};
  console.log(`before the edit: move into step 2 ${JSON.stringify(moveOf(reach, 1))}`);
  check(moveOf(reach, 1).outcome !== 'collides', `before the edit the move into step 2 is not colliding (${moveOf(reach, 1).outcome})`);
  check(!(await page.evaluate(() => window.pbdScene.collisions())).some((c) => c.step === 1),
        'before the edit no red move into step 2');

  // The edit: step 2 low on the far side of the tall box (what a gizmo drag sends).
  const s = await state();
  const tall = s.world_landmarks.find((l) => l.dimensions && l.dimensions[2] > 0.2);
  check(!!tall, `the tall box is perceived (${tall ? tall.name : 'none'})`);
  const edit = await post('/api/edit', { kind: 'set_absolute_pose', step_id: s.current_action.steps[1].id, arm: 'right',
                                         pose: { position: ACROSS, orientation: DOWN }, version: s.version });
  check(edit.status === 200, `step 2 edited across the tall box (HTTP ${edit.status} ${edit.status === 200 ? '' : edit.text})`);
  const red = await until(() => window.pbdScene.collisions().some((c) => c.step === 1 && c.arm === 'right'), null, 120000);
  check(red, 'the move into the edited step is drawn red');
  const collisions = await page.evaluate(() => window.pbdScene.collisions());
  console.log(`drawn collisions: ${JSON.stringify(collisions)}`);
  const c = collisions.find((x) => x.step === 1) || {};
  check(tall && c.obstacle === tall.name && c.drawn, `its obstacle is the tall box and is lit (${c.obstacle}, drawn ${c.drawn})`);
  check(typeof c.link === 'string' && c.link.startsWith('r_'), `a right-arm link is named (${c.link})`);
  reach = await page.evaluate(() => window.pbdScene.reachability());
  check(reach.steps[1].right.reachable, 'the edited step itself is reachable (its keyframe is clear; its move is not)');
  await page.hover('#steps li[data-step="1"] span[data-arm="right"]');
  const infoRed = await until((o) => window.pbdScene.ghost().info.includes(`into ${o}`), tall ? tall.name : '?', 10000);
  check(infoRed, `the preview line names the obstacle (${(await page.evaluate(() => window.pbdScene.ghost())).info})`);
  await page.screenshot({ path: path.join(env.artifacts, 'safety_colliding_move.png') });

  // The grasp step may touch the snack box: the preview line says so.
  const grasp = (await state()).current_action.steps[2].right;
  await page.hover('#steps li[data-step="2"] span[data-arm="right"]');
  const touch = await until((f) => window.pbdScene.ghost().info.includes(`may touch: ${f}`), grasp.frame, 10000);
  check(grasp.frame !== 'base' && touch,
        `the grasp step says "may touch: ${grasp.frame}" (${(await page.evaluate(() => window.pbdScene.ghost())).info})`);
  await page.hover('#steps li[data-step="0"] span[data-arm="right"]');
  check(await until(() => window.pbdScene.ghost().info.includes('may touch: nothing'), null, 10000),
        'step 1 (no contact intended) says "may touch: nothing"');
  await page.screenshot({ path: path.join(env.artifacts, 'safety_may_touch.png') });
  check(pageErrors.length === 0, `no errors in the page (${pageErrors.join(' | ')})`);
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  server.stop();
  rmSync(work, { recursive: true, force: true });
}
process.exit(summary() === 0 ? 0 : 1);
