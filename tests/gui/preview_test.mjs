// Browser test: the arm preview after each edit arrives before the next edit, and no answer
// for an older state is ever drawn.
//
// An action of three poses above the snack box is demonstrated through the API (the arm
// moved by IK, SAVE POSE). Then step 2's right gripper is selected in the step list and
// dragged with the gizmo's centre handle several times in a row, by mouse, as a person
// adjusts a pose. After each release the test waits until the page shows the preview of
// the state that edit made (the blue arm's wrist on the step's new target, the
// reachability drawn for that state version) and only then drags again. It fails when
// - a preview does not arrive (15 s) or shows another step,
// - the reachability drawn, at any animation frame, belongs to another state version than
//   the one drawn (a stale answer drawn),
// - the preview did not follow the edit (its target moved otherwise than the step's pose),
// - any request is answered 409 (a stale edit, or a reachability superseded: the page asks
//   again only after a new state, so neither may happen here), or the page logs an error.
// It prints the time from each release to the preview drawn (the median and max; the
// server's own share is measured by `pbd bench pipeline`, docs/latency.md).
//
// Environment: see harness.mjs. Screenshot: $PBD_ARTIFACT_DIR/preview_after_drags.png.
import path from 'node:path';
import { checker, environment, launchBrowser, openGui, startServer } from './harness.mjs';

const env = environment();
const { check, fail, summary, seconds } = checker();
const DRAGS = 5;
const distance = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
const sub = (a, b) => a.map((v, i) => v - b[i]);

const server = await startServer(env);
let browser = null;
try {
  browser = await launchBrowser(env);
  const page = await openGui(browser, server.url);
  console.log(`page ready after ${seconds()} s`);
  const pageErrors = [];
  const conflicts = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
  page.on('response', (r) => {
    if (r.status() === 409) conflicts.push(`${r.request().method()} ${new URL(r.url()).pathname}`);
  });
  let edits = 0, reachabilityRequests = 0;
  page.on('request', (r) => {
    const p = new URL(r.url()).pathname;
    if (p === '/api/edit') ++edits;
    if (p === '/api/reachability') ++reachabilityRequests;
  });

  const state = () => page.evaluate(() => window.pbdScene.state());
  const call = (method, url, body) => page.evaluate(async ({ method, url, body }) => {
    const r = await fetch(url, { method, headers: { 'Content-Type': 'application/json' },
                                 body: body === undefined ? undefined : JSON.stringify(body) });
    return r.status;
  }, { method, url, body });
  const command = (id) => call('POST', '/api/command', { command: id });

  // ---- the demonstration (setup through the API) --------------------------------------------
  // Wrist poses pointing down over the snack box (centre 0.62, -0.20, 0.74 in
  // datasets/scenes/tabletop.json), 26-30 cm above it.
  const down = { x: 0, y: Math.SQRT1_2, z: 0, w: Math.SQRT1_2 };
  check(await command('create_new_action') === 200, 'CREATE NEW ACTION');
  check(await command('record_object_poses') === 200, 'RECORD OBJECT POSES');
  check(await command('release_right_arm') === 200, 'RELEASE RIGHT ARM');
  for (const at of [[0.60, -0.22, 1.0], [0.60, -0.19, 1.02], [0.62, -0.16, 1.0]]) {
    check(await call('POST', '/api/arm/pose', { arm: 'right', pose: { position: at, orientation: down } }) === 200,
          `arm moved to ${at}`);
    check(await command('save_pose') === 200, 'SAVE POSE');
  }
  check(await command('hold_right_arm') === 200, 'HOLD RIGHT ARM');
  await page.waitForFunction(() => {
    const s = window.pbdScene.state();
    return s && s.current_action && s.current_action.steps.length === 3;
  }, null, { timeout: 15000 });
  const K = 1;  // step 2
  const frame = (await state()).current_action.steps[K].right.frame;
  check(frame !== 'base', `step 2 is relative to a landmark (${frame})`);

  // Every animation frame: is the reachability drawn that of the state drawn? (The page
  // keeps an answer only for its own version, gui/api.js; this watches that it holds.)
  await page.evaluate(() => {
    window.previewWatch = { frames: 0, stale: [] };
    const watch = () => {
      const s = window.pbdScene.state(), r = window.pbdScene.reachability(), g = window.pbdScene.ghost();
      ++window.previewWatch.frames;
      if (r && s && r.version !== s.version) window.previewWatch.stale.push({ drawn: r.version, state: s.version });
      if (g.visible && (!r || !s || r.version !== s.version))
        window.previewWatch.stale.push({ ghost: true, drawn: r && r.version, state: s && s.version });
      requestAnimationFrame(watch);
    };
    requestAnimationFrame(watch);
  });

  // The preview of step K drawn for state version `version` or later: the blue arm shown
  // on step K, its wrist on the step's target of that answer. Resolves to the answer's
  // target and version, or null after 15 s.
  const previewOf = (version) => page.waitForFunction(({ k, version }) => {
    const s = window.pbdScene.state(), r = window.pbdScene.reachability(), g = window.pbdScene.ghost();
    if (!s || !r || s.version < version || r.version !== s.version || !g.visible || g.step !== k || g.arm !== 'right') return null;
    const e = r.steps[k].right;
    if (!e.reachable || !g.wrist) return null;
    const t = e.target.position;
    if (Math.hypot(g.wrist[0] - t[0], g.wrist[1] - t[1], g.wrist[2] - t[2]) > 0.001) return null;
    return { version: r.version, target: t, absolute: s.current_action.steps[k].right.absolute.position };
  }, { k: K, version }, { timeout: 15000 }).then((h) => h.jsonValue(), () => null);

  await page.click(`#steps li[data-step="${K}"] .arm[data-arm="right"]`);
  let shown = await previewOf((await state()).version);
  check(shown !== null, 'selecting step 2 shows its arm preview');

  // ---- drags in a row ---------------------------------------------------------------------------
  const latencies = [];
  for (let d = 1; d <= DRAGS && shown; ++d) {
    const before = await state();
    const editsBefore = edits;
    const g = await page.evaluate(() => window.pbdScene.screenPosition('gizmo'));
    if (!check(g !== null, `drag ${d}: the gizmo is on step 2`)) break;
    // Alternating directions, so the pose stays in reach: the centre handle moves in the view plane.
    const dir = d % 2 ? 1 : -1;
    await page.mouse.move(g.x, g.y);
    await page.mouse.down();
    for (let i = 1; i <= 8; ++i) await page.mouse.move(g.x + dir * 3 * i, g.y - dir * 2 * i);
    const released = Date.now();
    await page.mouse.up();
    const next = await previewOf(before.version + 1);
    const ms = Date.now() - released;
    if (!check(next !== null, `drag ${d}: the preview of the edited state arrives (${ms} ms after the release)`)) break;
    latencies.push(ms);
    check(edits === editsBefore + 1, `drag ${d}: one edit sent (${edits - editsBefore})`);
    // The edit moved the step, and the preview's target moved with it.
    const moved = distance(next.absolute, shown.absolute);
    check(moved > 0.003, `drag ${d}: the step moved ${(moved * 1000).toFixed(1)} mm`);
    const followed = distance(sub(next.target, shown.target), sub(next.absolute, shown.absolute));
    check(followed < 0.001, `drag ${d}: the preview's target moved with the step (off by ${(followed * 1000).toFixed(2)} mm)`);
    shown = next;
  }

  const watch = await page.evaluate(() => window.previewWatch);
  check(watch.stale.length === 0, `no stale reachability drawn in ${watch.frames} animation frames (${JSON.stringify(watch.stale.slice(0, 3))})`);
  check(conflicts.length === 0, `no request answered 409 (${conflicts.join(', ') || 'none'})`);
  check(pageErrors.length === 0, `no page errors (${pageErrors.join(' | ')})`);
  // The server's share: each reachability request's time from sending to its last byte
  // (the browser's resource timing), against the whole release-to-drawn time above.
  const fetches = await page.evaluate(() => performance.getEntriesByType('resource')
    .filter((e) => e.name.includes('/api/reachability')).map((e) => Math.round(e.responseEnd - e.requestStart)));
  console.log(`reachability requests, send to last byte (ms): ${fetches.join(', ')}`);
  const sorted = [...latencies].sort((a, b) => a - b);
  if (sorted.length)
    console.log(`release to preview drawn: median ${sorted[Math.floor((sorted.length - 1) / 2)]} ms, max ${sorted[sorted.length - 1]} ms ` +
                `over ${sorted.length} drags; ${reachabilityRequests} reachability requests in all`);
  await page.screenshot({ path: path.join(env.artifacts, 'preview_after_drags.png') });
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  server.stop();
}
process.exit(summary() ? 1 : 0);
