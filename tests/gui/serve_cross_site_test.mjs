// Browser test of pbd serve's cross-site protection (apps/serve_guard.h): headless Debian
// Chromium driven by playwright-core, a stranger's page trying to drive the robot.
//
// A page served by another server on another port (another origin, as any web page the
// user has open) tries every way a browser offers to reach the robot's API: a no-cors
// text/plain POST, a form POST (text/plain and urlencoded), a JSON POST (needs a CORS
// preflight), cross-origin reads of the state and of the event stream. Then a DNS-rebinding
// page (evil.example mapped to 127.0.0.1, same port as pbd) sends same-origin requests. After
// each, the state (read directly, as a script would) must still hold no action; the
// server's own page must still work.
//
// Environment: PBD_CLI (the pbd binary), PBD_GUI_DIR (gui/ with node_modules and vendor).
// Exit 77 (ctest: skipped) when /usr/bin/chromium is absent.
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { createServer } from 'node:http';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import path from 'node:path';

const CHROMIUM = '/usr/bin/chromium';
const cli = process.env.PBD_CLI;
const guiDir = process.env.PBD_GUI_DIR;
if (!existsSync(CHROMIUM)) {
  console.log(`SKIPPED: ${CHROMIUM} is not installed (apt-get install chromium; scripts/install-deps.sh does)`);
  process.exit(77);
}
if (!cli || !guiDir || !existsSync(path.join(guiDir, 'node_modules', 'playwright-core'))) {
  console.error('PBD_CLI and PBD_GUI_DIR (with node_modules from scripts/build-gui.sh) must be set (ctest sets them)');
  process.exit(1);
}
const { chromium } = createRequire(path.join(guiDir, 'package.json'))('playwright-core');

let passed = 0;
let failed = 0;
function check(ok, what) {
  if (ok) ++passed; else ++failed;
  console.log(`${ok ? 'ok' : 'FAILED'}: ${what}`);
}

function startPbd(db) {
  return new Promise((resolve, reject) => {
    const child = spawn(cli, ['serve', '--db', db, '--port', '0', '--gui-dir', guiDir, '--json'],
                        { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error('pbd serve did not start within 30 s: ' + out)), 30000);
    child.stdout.on('data', (d) => {
      out += d;
      const line = out.split('\n').find((l) => l.startsWith('{'));
      if (line) {
        clearTimeout(timer);
        resolve({ child, port: JSON.parse(line).port });
      }
    });
    child.stderr.on('data', (d) => { out += d; });
    child.on('exit', (code) => reject(new Error(`pbd serve exited (${code}): ${out}`)));
  });
}

// The stranger's site: one blank page on a port of its own.
function startStranger() {
  return new Promise((resolve) => {
    const server = createServer((req, res) => {
      res.writeHead(200, { 'Content-Type': 'text/html' });
      res.end('<!doctype html><title>a stranger\'s page</title><body></body>');
    });
    server.listen(0, '127.0.0.1', () => resolve({ server, port: server.address().port }));
  });
}

const work = mkdtempSync(path.join(tmpdir(), 'pbd-cross-site-'));
const { child, port } = await startPbd(path.join(work, 'actions.db'));
const pbd = `http://127.0.0.1:${port}`;
const stranger = await startStranger();
const browser = await chromium.launch({
  executablePath: CHROMIUM,
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
         '--disable-component-update', '--disable-sync', `--host-resolver-rules=MAP evil.example 127.0.0.1`],
});
// What a script on this machine sees (no Origin): the number of actions in the library.
const actions = async () => (await (await fetch(`${pbd}/api/state`)).json()).actions.length;
const create = JSON.stringify({ command: 'create new action' });
try {
  const page = await browser.newPage();
  page.setDefaultTimeout(30000);
  await page.goto(`http://127.0.0.1:${stranger.port}/`);

  // 1. fetch() in no-cors mode with text/plain: no preflight; the browser sends it.
  await page.evaluate(async ([u, body]) => {
    await fetch(u + '/api/command', { method: 'POST', mode: 'no-cors', headers: { 'Content-Type': 'text/plain' }, body });
  }, [pbd, create]);
  check(await actions() === 0, 'no-cors text/plain POST from another origin created no action');

  // 2. Form posts (navigation; the browser sends Origin and the form's type).
  for (const enctype of ['text/plain', 'application/x-www-form-urlencoded']) {
    const nav = page.waitForNavigation().catch(() => null);
    await page.evaluate(([u, enctype]) => {
      const f = document.createElement('form');
      f.method = 'POST';
      f.action = u + '/api/command';
      f.enctype = enctype;
      const i = document.createElement('input');
      i.name = '{"command": "create new action", "x": "';
      i.value = '"}';
      f.appendChild(i);
      document.body.appendChild(f);
      f.submit();
    }, [pbd, enctype]);
    await nav;
    const shown = await page.content();
    check(await actions() === 0 && shown.includes('another origin'),
          `${enctype} form POST from another origin refused (the browser shows: ${shown.match(/refused[^"<]*/)?.[0]})`);
    await page.goto(`http://127.0.0.1:${stranger.port}/`);
  }

  // 3. A JSON POST needs a preflight, which pbd does not grant.
  const json = await page.evaluate(async ([u, body]) => {
    try {
      const r = await fetch(u + '/api/command', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body });
      return 'status ' + r.status;
    } catch (e) { return 'blocked: ' + e.message; }
  }, [pbd, create]);
  check(json.startsWith('blocked') && await actions() === 0, `application/json POST from another origin blocked (${json})`);

  // 4. Reads: the state, the reachability report and the event stream.
  for (const what of ['/api/state', '/api/reachability', '/api/robot/model']) {
    const read = await page.evaluate(async (u) => {
      try { return 'read ' + (await (await fetch(u)).text()).slice(0, 40); } catch (e) { return 'blocked: ' + e.message; }
    }, pbd + what);
    check(read.startsWith('blocked'), `cross-origin read of ${what} blocked (${read})`);
  }
  const events = await page.evaluate((u) => new Promise((resolve) => {
    const es = new EventSource(u + '/api/events');
    es.addEventListener('state', () => { es.close(); resolve('read a state event'); });
    es.onerror = () => { es.close(); resolve('blocked'); };
    setTimeout(() => { es.close(); resolve('no answer in 5 s'); }, 5000);
  }), pbd);
  check(events === 'blocked', `cross-origin event stream blocked (${events})`);

  // 5. DNS rebinding: evil.example resolves to 127.0.0.1; same port, so same origin.
  const rebound = await page.goto(`http://evil.example:${port}/`);
  check(rebound.status() === 403, `page on the rebinding name refused (${rebound.status()})`);
  const post = await page.evaluate(async (body) => {
    const r = await fetch('/api/command', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body });
    return { status: r.status, body: await r.text() };
  }, create);
  check(post.status === 403 && post.body.includes('DNS rebinding') && await actions() === 0,
        `same-origin POST on the rebinding name refused (${post.status} ${post.body})`);
  const read = await page.evaluate(async () => (await fetch('/api/state')).status);
  check(read === 403, `same-origin read of the state on the rebinding name refused (${read})`);

  // The server's own page still drives the robot.
  await page.goto(`${pbd}/`, { waitUntil: 'domcontentloaded' });
  const own = await page.evaluate(async (body) => {
    const r = await fetch('/api/command', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body });
    return { status: r.status, body: await r.text() };
  }, create);
  check(own.status === 200 && own.body.includes('Created action 1.') && await actions() === 1,
        `the server's own page creates an action (${own.status} ${own.body.slice(0, 60)})`);
} catch (e) {
  ++failed;
  console.log('FAILED: ' + (e.stack || e));
} finally {
  await browser.close();
  stranger.server.close();
  child.kill('SIGTERM');
  rmSync(work, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
