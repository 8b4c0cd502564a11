// Browser test of the controls of the representation's extensions (docs/extensions.md), in
// headless Debian Chromium, driven with the mouse as a person does:
// - a step's free-dimension toggles (relaxed relativity): ticked and unticked, and the
//   stored action follows; the marker is drawn on the gripper,
// - the action's arm-switching setting: chosen in the panel, stored, shown by a page
//   loaded afresh,
// - RECORD MOTION, the hand dragged by its gizmo, STOP RECORDING MOTION: the panel says a
//   recording is in progress, the other commands are greyed, and the saved step's path is
//   drawn as a line from the previous step's gripper to its own,
// - EXECUTE WITH OTHER ARM: the left arm does what the right one was shown (mirrored
//   through the robot's sagittal plane),
// - REPEAT ACTION UNTIL DONE: the action repeats, and STOP EXECUTION ends it saying how
//   many repetitions ran.
// The test sends no request of its own; it reads the page's test hook (window.pbdScene)
// to know where things are drawn and what the server answered.
//
// Environment: see harness.mjs. Screenshot: $PBD_ARTIFACT_DIR/extensions_motion.png.
import path from 'node:path';
import { checker, collectPageErrors, environment, launchBrowser, openGui, startServer } from './harness.mjs';

const env = environment();
const { check, fail, summary, seconds } = checker();
const AXIS = { X: [1, 0, 0], Y: [0, 1, 0], Z: [0, 0, 1] };
const distance = (a, b) => Math.hypot(...a.map((v, i) => v - b[i]));
const along = (p, axis, d) => p.map((v, i) => v + AXIS[axis][i] * d);

const server = await startServer(env);
let browser = null;
try {
  browser = await launchBrowser(env);
  const page = await openGui(browser, server.url);
  console.log(`page ready after ${seconds()} s`);
  const pageErrors = collectPageErrors(page);

  const state = () => page.evaluate(() => window.pbdScene.state());
  const gizmo = () => page.evaluate(() => window.pbdScene.gizmo());
  const drawn = () => page.evaluate(() => window.pbdScene.extensions());
  const pageOf = (p) => page.evaluate((p) => window.pbdScene.pageOf(p), p);
  const until = (test, arg, timeout = 15000) => page.waitForFunction(test, arg, { timeout }).then(() => true, () => false);
  const waitSaid = (s, timeout = 15000) => until((s) => window.pbdScene.said().includes(s), s, timeout);
  const saidLast = async () => (await page.evaluate(() => window.pbdScene.said())).slice(-1)[0];
  const button = (id) => page.locator(`#commands button[data-command="${id}"]`);
  const press = (id) => button(id).click();
  const frames = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

  // Drags the hand's translate arrow of `axis` by about `d` metres: the pointer goes out
  // from the gizmo's centre along the arrow as drawn until the gizmo lights that arrow,
  // presses, and is released where the arrow's point under it is drawn after the move.
  // Resolves with the hand's new tool point, or null when no arrow was found.
  async function dragHand(axis, d) {
    await frames();
    const g = (await gizmo()).pose.position;
    const c = await pageOf(g), e = await pageOf(along(g, axis, 0.05));
    const pxPer5cm = Math.hypot(e.x - c.x, e.y - c.y);
    const u = [(e.x - c.x) / pxPer5cm, (e.y - c.y) / pxPer5cm];
    for (let px = 30; px <= 200; px += 5) {
      const at = { x: c.x + u[0] * px, y: c.y + u[1] * px };
      await page.mouse.move(at.x, at.y);
      if ((await gizmo()).handle !== axis) continue;
      const to = await pageOf(along(g, axis, (0.05 * px) / pxPer5cm + d));
      const answer = page.waitForResponse((r) => r.url().includes('/api/arm/pose'), { timeout: 30000 }).catch(() => null);
      await page.mouse.down();
      for (let i = 1; i <= 6; ++i) await page.mouse.move(at.x + ((to.x - at.x) * i) / 6, at.y + ((to.y - at.y) * i) / 6);
      await page.mouse.up();
      await answer;
      // The hand where the server put it: the same pose in two reads apart.
      let last = '';
      for (let i = 0; i < 20; ++i) {
        const now = JSON.stringify((await gizmo()).pose.position);
        if (now === last) break;
        last = now;
        await page.waitForTimeout(150);
      }
      return (await gizmo()).pose.position;
    }
    return null;
  }

  // ---- 1. an action with one step, the right arm released ------------------------------------
  await press('create_new_action');
  check(await waitSaid('Created action 1.'), 'CREATE NEW ACTION');
  await press('release_right_arm');
  check(await waitSaid('Right arm released.'), 'RELEASE RIGHT ARM');
  await page.click('#drag-right');
  const start = (await gizmo()).pose.position;
  const first = await dragHand('Z', 0.06);
  check(first && first[2] - start[2] > 0.03, `the hand dragged up by its Z arrow (${first && (100 * (first[2] - start[2])).toFixed(1)} cm)`);
  await press('save_pose');
  check(await waitSaid('Saved pose 1.'), 'SAVE POSE -> step 1');

  // ---- 2. relaxed relativity: step 1's yaw toggled free and back -----------------------------
  await page.click('#steps li[data-step="0"] .arm[data-arm="right"]');
  const yaw = page.locator('#steps li[data-step="0"] .free input[data-dim="yaw"]');
  check(await yaw.count() === 1 && !(await yaw.isChecked()), 'the selected step shows its free-dimension toggles, none ticked');
  await yaw.click();
  check(await until(() => JSON.stringify(window.pbdScene.state().current_action.steps[0].right.free) === '["yaw"]'),
        `ticking yaw stores it free (${JSON.stringify((await state()).current_action.steps[0].right.free)})`);
  check(await until(() => window.pbdScene.extensions().free.some((f) => f.step === 0 && f.arm === 'right' && f.free.includes('yaw'))),
        'and its marker is drawn on step 1\'s gripper');
  await page.locator('#steps li[data-step="0"] .free input[data-dim="z"]').click();
  check(await until(() => JSON.stringify(window.pbdScene.state().current_action.steps[0].right.free) === '["z","yaw"]'),
        'ticking z too stores both, in the order x y z roll pitch yaw');
  await page.locator('#steps li[data-step="0"] .free input[data-dim="z"]').click();
  await page.locator('#steps li[data-step="0"] .free input[data-dim="yaw"]').click();
  check(await until(() => (window.pbdScene.state().current_action.steps[0].right.free || []).length === 0),
        'unticking both leaves the step fixed again');
  check(await until(() => window.pbdScene.extensions().free.length === 0), 'and its marker is gone');
  await page.keyboard.press('Escape');

  // ---- 2b. arm switching: the action's stored setting, chosen in the panel, kept over a reload --
  // (selectOption picks from the native list, which headless Chromium does not draw to click.)
  const switching = page.locator('#arm-switching');
  check(await switching.isEnabled() && await switching.inputValue() === 'auto', 'the arm-switching control shows auto');
  await switching.click();
  await switching.selectOption('never');
  check(await until(() => window.pbdScene.state().current_action.arm_switching === 'never'),
        `choosing never stores it (${(await state()).current_action.arm_switching})`);
  const reloaded = await openGui(browser, server.url);
  const shown = await reloaded.locator('#arm-switching').inputValue();
  await reloaded.close();
  check(shown === 'never', `a page loaded afresh shows the stored never (${shown})`);
  await switching.selectOption('auto');  // the rest runs as a demonstration does by default
  check(await until(() => window.pbdScene.state().current_action.arm_switching === 'auto'), 'and back to auto');
  await page.keyboard.press('Escape');

  // ---- 3. a recorded motion: RECORD MOTION, a zig-zag by the gizmo, STOP RECORDING MOTION -----
  await press('record_motion');
  check(await waitSaid('Recording motion.'), 'RECORD MOTION -> "Recording motion."');
  check(await until(() => !document.getElementById('recording').hidden &&
                          document.getElementById('recording').textContent.startsWith('● Recording motion')),
        `the panel shows the recording ("${await page.locator('#recording').textContent()}")`);
  check(await button('save_pose').isDisabled() && await button('execute_action').isDisabled() &&
        await button('stop_recording_motion').isEnabled() && await button('release_right_arm').isEnabled(),
        'while recording, SAVE POSE and EXECUTE ACTION are greyed; STOP RECORDING MOTION and the arm commands are not');
  await page.click('#drag-right');
  const zigzag = [];
  for (const [axis, d] of [['X', 0.05], ['Y', 0.04], ['X', -0.05], ['Y', 0.04], ['X', 0.05]]) {
    const p = await dragHand(axis, d);
    if (p) zigzag.push(p);
  }
  check(zigzag.length === 5, `the hand dragged through a zig-zag of 5 moves (${zigzag.length} done)`);
  // Each kept sample is published with the state: the page's count follows the hand.
  const enough = await until(() => window.pbdScene.state().motion_samples.right >= 5);
  const samples = (await state()).motion_samples.right;
  check(enough, `the recording kept ${samples} right-arm samples, the page's state says`);
  check(await until((n) => document.getElementById('recording').textContent.includes(`${n} right`), samples),
        `and the panel counts them ("${await page.locator('#recording').textContent()}")`);
  await press('stop_recording_motion');
  check(await waitSaid('Saved motion as pose 2.'), `STOP RECORDING MOTION -> "${await saidLast()}"`);
  check(await until(() => document.getElementById('recording').hidden), 'the recording line is gone');
  let s = await state();
  const step2 = s.current_action.steps[1].right;
  check(step2.motion.length >= 5, `step 2 stores its path: ${step2.motion.length} points`);
  check(await until(() => window.pbdScene.extensions().motions.length === 1), 'one motion line is drawn');
  const line = (await drawn()).motions[0];
  const step1At = s.current_action.steps[0].right.absolute.position, step2At = step2.absolute.position;
  check(line.step === 1 && line.arm === 'right' && line.points.length === step2.motion.length,
        `the line is step 2's right arm's, through its ${line.points.length} points`);
  const fromStart = distance(line.points[0], step1At), toEnd = distance(line.points[line.points.length - 1], step2At);
  check(fromStart < 0.01 && toEnd < 0.001,
        `it runs from step 1's gripper (${(1000 * fromStart).toFixed(1)} mm) to step 2's (${(1000 * toEnd).toFixed(1)} mm)`);
  const spread = Math.max(...line.points.map((p) => distance(p, [step1At[0], step1At[1], p[2]])));
  check(spread > 0.04, `and it zig-zags: up to ${(100 * spread).toFixed(1)} cm sideways from step 1`);
  const vp = page.viewportSize();
  check(line.onPage.every((q) => q.x >= 0 && q.y >= 0 && q.x <= vp.width && q.y <= vp.height), 'the whole line is in view');
  await page.keyboard.press('Escape');
  await page.screenshot({ path: path.join(env.artifacts, 'extensions_motion.png') });

  // ---- 4. EXECUTE WITH OTHER ARM: the left arm does it, mirrored -------------------------------
  check(await button('execute_with_other_arm').isEnabled(), 'the EXECUTE WITH OTHER ARM button is there and enabled');
  await press('execute_with_other_arm');
  check(await waitSaid('Starting execution with the arms switched.'), `EXECUTE WITH OTHER ARM -> "${await saidLast()}"`);
  check(await waitSaid('Execution ended.', 120000), `the execution ended ("${await saidLast()}")`);
  s = await state();
  const left = s.robot.end_effectors.left.position;
  const mirrored = [step2At[0], -step2At[1], step2At[2]];
  const off = distance(left, mirrored);
  check(off < 0.01, `the left hand ended at step 2 mirrored, ${(1000 * off).toFixed(1)} mm off ` +
        `(left ${left.map((v) => v.toFixed(3))}, right arm's step 2 ${step2At.map((v) => v.toFixed(3))})`);

  // ---- 5. REPEAT ACTION UNTIL DONE, then STOP EXECUTION ----------------------------------------
  await press('repeat_action_until_done');
  check(await waitSaid('Starting to repeat the action until it is done.'), 'REPEAT ACTION UNTIL DONE');
  check(await until(() => window.pbdScene.state().executing), 'the action executes');
  await page.waitForTimeout(1500);
  await press('stop_execution');
  check(await until(() => window.pbdScene.said().some((l) => /^Execution stopped after \d+ times?\.$/.test(l)), null, 60000),
        `STOP EXECUTION ends the repetitions saying how many ran ("${await saidLast()}")`);

  check(pageErrors.length === 0, `no errors in the page (${pageErrors.join(' | ')})`);
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  server.stop();
}
process.exit(summary() === 0 ? 0 : 1);
