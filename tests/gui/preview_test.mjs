// Browser test: the arm preview after each edit arrives before the next edit, and no answer
// for an older state is ever drawn.
//
// An action of three poses above the snack box is demonstrated through the API (the arm
// moved by IK, SAVE POSE). Then step 2's right gripper is selected in the step list and
// dragged with the gizmo's centre handle, by mouse, as a person adjusts a pose:
// - paced drags: after each release the preview of the state that edit made (the blue
//   arm's wrist on the step's new target, the reachability drawn for that state version)
//   must be drawn within PBD_PREVIEW_PACE_MS (default 3000 ms: a person letting go and
//   taking the gizmo again, with room for the software-rendered headless browser on a
//   loaded machine), and the next drag starts only after it was;
// - a burst of edits sent through the API as fast as they are answered: a new state may
//   reach the page before the reachability of the one before has come back (the page then
//   aborts that request, and the server answers it as superseded if it still waits there:
//   apps/serve_preview.h); the preview of the last state must follow within the pace.
// It fails when
// - a preview does not arrive within the pace or shows another step,
// - the reachability drawn, at any animation frame, belongs to another state version than
//   the one drawn (a stale answer drawn),
// - the preview did not follow the edit (its target moved otherwise than the step's pose),
// - any response that reaches the page is a 409 (a stale edit, or a superseded
//   reachability: the page aborts a request before it asks again, so neither may reach
//   it), or the page logs an error.
// It prints, per paced drag, when the edit and the reachability were sent and answered and
// when the preview was drawn (page clock, after the release); the server's own share is
// measured by `pbd bench pipeline` (docs/latency.md).
//
// Environment: see harness.mjs. Screenshot: $PBD_ARTIFACT_DIR/preview_after_drags.png.
import path from 'node:path';
import { checker, environment, launchBrowser, openGui, startServer } from './harness.mjs';

const env = environment();
const { check, fail, summary, seconds } = checker();
const DRAGS = 5, BURST = 4;
const PACE_MS = Number(process.env.PBD_PREVIEW_PACE_MS || 3000);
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
  let edits = 0, reachabilityRequests = 0, reachabilityAborted = 0;
  page.on('request', (r) => {
    const p = new URL(r.url()).pathname;
    if (p === '/api/edit') ++edits;
    if (p === '/api/reachability') ++reachabilityRequests;
  });
  page.on('requestfailed', (r) => { if (new URL(r.url()).pathname === '/api/reachability') ++reachabilityAborted; });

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
  // target and version, or null after `timeout` ms.
  const previewOf = (version, timeout = 15000) => page.waitForFunction(({ k, version }) => {
    const s = window.pbdScene.state(), r = window.pbdScene.reachability(), g = window.pbdScene.ghost();
    if (!s || !r || s.version < version || r.version !== s.version || !g.visible || g.step !== k || g.arm !== 'right') return null;
    const e = r.steps[k].right;
    if (!e.reachable || !g.wrist) return null;
    const t = e.target.position;
    if (Math.hypot(g.wrist[0] - t[0], g.wrist[1] - t[1], g.wrist[2] - t[2]) > 0.001) return null;
    return { version: r.version, target: t, absolute: s.current_action.steps[k].right.absolute.position,
             drawnAt: performance.now() };
  }, { k: K, version }, { timeout }).then((h) => h.jsonValue(), () => null);

  await page.click(`#steps li[data-step="${K}"] .arm[data-arm="right"]`);
  let shown = await previewOf((await state()).version);
  check(shown !== null, 'selecting step 2 shows its arm preview');

  // One drag of the gizmo's centre handle, alternating directions so that the pose stays in
  // reach (the centre handle moves in the view plane). Resolves to the state before it and
  // the release time (page clock), or null when the gizmo is not on step 2.
  const drag = async (d) => {
    const before = await state();
    const g = await page.evaluate(() => window.pbdScene.screenPosition('gizmo'));
    if (!check(g !== null, `drag ${d}: the gizmo is on step 2`)) return null;
    const dir = d % 2 ? 1 : -1;
    await page.mouse.move(g.x, g.y);
    await page.mouse.down();
    for (let i = 1; i <= 8; ++i) await page.mouse.move(g.x + dir * 3 * i, g.y - dir * 2 * i);
    const releasedAt = await page.evaluate(() => performance.now());
    await page.mouse.up();
    return { before, releasedAt };
  };
  const sincePage = async (t) => Math.round((await page.evaluate(() => performance.now())) - t);

  // ---- paced drags ------------------------------------------------------------------------------
  const latencies = [];
  for (let d = 1; d <= DRAGS && shown; ++d) {
    const editsBefore = edits;
    const dragged = await drag(d);
    if (!dragged) break;
    const next = await previewOf(dragged.before.version + 1, PACE_MS);
    const ms = await sincePage(dragged.releasedAt);
    if (!check(next !== null, `drag ${d}: the preview of the edited state is drawn before the next drag (within ${PACE_MS} ms: ${next ? Math.round(next.drawnAt - dragged.releasedAt) : ms} ms)`)) break;
    latencies.push(Math.round(next.drawnAt - dragged.releasedAt));
    // Where the time went (page clock, ms after the release): the edit's request sent and
    // answered, the reachability's request sent and answered, the preview drawn.
    const parts = await page.evaluate(({ from }) => {
      const last = (p) => performance.getEntriesByType('resource').filter((e) => e.name.includes(p) && e.startTime >= from).pop();
      const at = (v) => (v === undefined ? null : Math.round(v - from));
      const e = last('/api/edit'), r = last('/api/reachability');
      return { edit: e && [at(e.startTime), at(e.responseEnd)], reachability: r && [at(r.startTime), at(r.responseEnd)] };
    }, { from: dragged.releasedAt });
    console.log(`drag ${d}: edit sent ${parts.edit && parts.edit[0]} ms, answered ${parts.edit && parts.edit[1]} ms; ` +
                `reachability sent ${parts.reachability && parts.reachability[0]} ms, answered ` +
                `${parts.reachability && parts.reachability[1]} ms; preview drawn ${latencies[latencies.length - 1]} ms after the release`);
    check(edits === editsBefore + 1, `drag ${d}: one edit sent (${edits - editsBefore})`);
    // The edit moved the step, and the preview's target moved with it.
    const moved = distance(next.absolute, shown.absolute);
    check(moved > 0.003, `drag ${d}: the step moved ${(moved * 1000).toFixed(1)} mm`);
    const followed = distance(sub(next.target, shown.target), sub(next.absolute, shown.absolute));
    check(followed < 0.001, `drag ${d}: the preview's target moved with the step (off by ${(followed * 1000).toFixed(2)} mm)`);
    shown = next;
  }

  // ---- a burst of edits ---------------------------------------------------------------------------
  // Edits sent one after another as fast as the server answers them (through the API, in
  // the page): each new state reaches the page while the reachability of the one before may
  // still be on its way, which the page then aborts. The preview of the last state must be
  // drawn within the pace.
  const s0 = await state();
  const relative = s0.current_action.steps[K].right.pose;
  const statuses = await page.evaluate(async ({ k, pose, n }) => {
    const out = [];
    for (let i = 1; i <= n; ++i) {
      const p = JSON.parse(JSON.stringify(pose));
      if (i % 2) p.position[2] += 0.005;  // 5 mm up, then back: the pose stays in reach
      const r = await fetch('/api/edit', { method: 'POST', headers: { 'Content-Type': 'application/json' },
                                          body: JSON.stringify({ kind: 'set_relative_pose', step: k, arm: 'right', pose: p }) });
      out.push(r.status);
    }
    return out;
  }, { k: K, pose: relative, n: BURST });
  check(statuses.every((c) => c === 200), `a burst of ${BURST} edits is accepted (${statuses.join(', ')})`);
  const burstSent = await page.evaluate(() => performance.now());
  const final = await previewOf(s0.version + BURST, PACE_MS);
  check(final !== null && final.version === s0.version + BURST,
        `after the burst the preview of the last state (version ${s0.version + BURST}) is drawn within ${PACE_MS} ms` +
        (final ? ` (${Math.round(final.drawnAt - burstSent)} ms after the last edit was answered)` : ''));
  console.log(`reachability requests aborted by the page (a newer state came first): ${reachabilityAborted}`);

  const watch = await page.evaluate(() => window.previewWatch);
  check(watch.stale.length === 0, `no stale reachability drawn in ${watch.frames} animation frames (${JSON.stringify(watch.stale.slice(0, 3))})`);
  check(conflicts.length === 0, `no request answered 409 (${conflicts.join(', ') || 'none'})`);
  check(pageErrors.length === 0, `no page errors (${pageErrors.join(' | ')})`);
  // The server's share: each reachability request's time from sending to its last byte
  // (the browser's resource timing), against the whole release-to-drawn time above.
  const fetches = await page.evaluate(() => performance.getEntriesByType('resource')
    .filter((e) => e.name.includes('/api/reachability') && e.requestStart > 0)  // aborted ones have no requestStart
    .map((e) => Math.round(e.responseEnd - e.requestStart)));
  console.log(`reachability requests answered, send to last byte (ms): ${fetches.join(', ')}`);
  const sorted = [...latencies].sort((a, b) => a - b);
  if (sorted.length)
    console.log(`release to preview drawn (paced drags): median ${sorted[Math.floor((sorted.length - 1) / 2)]} ms, ` +
                `max ${sorted[sorted.length - 1]} ms over ${sorted.length} drags; ${reachabilityRequests} reachability requests in all`);
  await page.screenshot({ path: path.join(env.artifacts, 'preview_after_drags.png') });
} catch (e) {
  fail(e);
} finally {
  if (browser) await browser.close();
  server.stop();
}
process.exit(summary() ? 1 : 0);
