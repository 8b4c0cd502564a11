// What a browser test of pbd serve's GUI needs before its first click: the environment
// checked (exit 77, ctest's "skipped", without /usr/bin/chromium), a counted check(), a
// `pbd serve` on a free port with a fresh library, and headless Debian Chromium on it.
//
// Environment: PBD_CLI (the pbd binary), PBD_GUI_DIR (gui/ with node_modules and vendor),
// PBD_ARTIFACT_DIR (screenshots; the temporary directory when unset).
import { spawn } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import path from 'node:path';

const CHROMIUM = '/usr/bin/chromium';

// The environment, checked; exits 77 when Chromium is absent and 1 when the rest is missing.
export function environment() {
  const env = { cli: process.env.PBD_CLI, guiDir: process.env.PBD_GUI_DIR,
                artifacts: process.env.PBD_ARTIFACT_DIR || tmpdir() };
  if (!existsSync(CHROMIUM)) {
    console.log(`SKIPPED: ${CHROMIUM} is not installed (apt-get install chromium; scripts/install-deps.sh does)`);
    process.exit(77);
  }
  if (!env.cli || !env.guiDir) {
    console.error('PBD_CLI and PBD_GUI_DIR must be set (ctest sets them)');
    process.exit(1);
  }
  if (!existsSync(path.join(env.guiDir, 'node_modules', 'playwright-core')) ||
      !existsSync(path.join(env.guiDir, 'vendor', 'three'))) {
    console.error(`${env.guiDir}: node_modules or vendor/three missing: run scripts/build-gui.sh`);
    process.exit(1);
  }
  mkdirSync(env.artifacts, { recursive: true });
  return env;
}

// check(ok, what) prints and counts; summary() says the counts; failed() is how many failed.
export function checker() {
  let passed = 0, failed = 0;
  const started = Date.now();
  const seconds = () => ((Date.now() - started) / 1000).toFixed(1);
  return {
    seconds,
    check(ok, what) {
      if (ok) ++passed; else ++failed;
      console.log(`${ok ? 'ok' : 'FAILED'}: [${seconds()} s] ${what}`);
      return ok;
    },
    fail(e) { ++failed; console.log('FAILED: ' + (e.stack || e)); },
    summary() { console.log(`${passed} passed, ${failed} failed`); return failed; },
  };
}

// Starts `pbd serve` (extra arguments `args`) on a free port with a fresh library in a
// temporary directory; resolves with {url, stop()} (stop ends the server and removes it).
export function startServer(env, args = []) {
  const work = mkdtempSync(path.join(tmpdir(), 'pbd-gui-test-'));
  return new Promise((resolve, reject) => {
    const child = spawn(env.cli, ['serve', '--db', path.join(work, 'actions.db'), '--port', '0', '--gui-dir', env.guiDir,
                                  ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error('pbd serve did not start within 20 s: ' + out)), 20000);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/[^\s]+?)\/?\s/);
      if (!m) return;
      clearTimeout(timer);
      resolve({ url: m[1], stop() { child.kill('SIGTERM'); rmSync(work, { recursive: true, force: true }); } });
    });
    child.stderr.on('data', (d) => { out += d; });
    child.on('exit', (code) => reject(new Error(`pbd serve exited (${code}): ${out}`)));
  });
}

// Headless Chromium with software WebGL; no sandbox (root) and no background traffic (the
// machine's network is closed).
export function launchBrowser(env) {
  const { chromium } = createRequire(path.resolve(env.guiDir, 'package.json'))('playwright-core');
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
           '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
}

// A page of the GUI at `url`, waited for until window.pbdScene is ready. Generous timeouts:
// the first load under software WebGL takes ~15 s here, more on a loaded machine.
export async function openGui(browser, url, viewport = { width: 1280, height: 800 }) {
  const page = await browser.newPage({ viewport });
  page.setDefaultTimeout(90000);
  await page.goto(url + '/', { timeout: 90000 });
  await page.waitForFunction(() => window.pbdScene && window.pbdScene.ready, null, { timeout: 90000 });
  return page;
}

// The page's uncaught errors and console errors, collected into the returned array. A
// console error of a reachability answer refused with 409 is left out: it is the answer
// for a state that changed meanwhile, which the page drops (app.js).
export function collectPageErrors(page) {
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    const where = (m.location() && m.location().url) || '';
    if (where.includes('/api/reachability') && m.text().includes('409')) return;
    errors.push(m.text() + (where ? ` (${where})` : ''));
  });
  return errors;
}

// Saves a screenshot of `page` to `file` with callouts: `notes` is [{at: {x, y} (page
// coordinates; a null `at`, or one off the page, is left out), text, dx, dy}], each a red dot at `at` joined to a
// boxed text (dx, dy) pixels away. The callouts are one SVG layer over the page, removed
// again afterwards.
export async function labelledScreenshot(page, notes, file) {
  await page.evaluate((notes) => {
    const ns = 'http://www.w3.org/2000/svg';
    const svg = document.createElementNS(ns, 'svg');
    svg.id = 'callouts';
    svg.setAttribute('style', 'position:fixed;inset:0;width:100%;height:100%;pointer-events:none;z-index:20');
    document.body.appendChild(svg);  // laid out: a text's extent is known once it is in the page
    const shown = (at) => at && at.x >= 0 && at.y >= 0 && at.x <= innerWidth && at.y <= innerHeight;
    for (const { at, text, dx, dy } of notes.filter((n) => shown(n.at))) {
      const x = at.x + dx, y = at.y + dy;
      svg.insertAdjacentHTML('beforeend',
        `<line x1="${at.x}" y1="${at.y}" x2="${x}" y2="${y}" stroke="#c00" stroke-width="2"/>` +
        `<circle cx="${at.x}" cy="${at.y}" r="4" fill="#c00"/>`);
      const label = document.createElementNS(ns, 'text');
      label.setAttribute('x', x + 6);
      label.setAttribute('y', y + 5);
      label.setAttribute('style', 'font:bold 13px sans-serif;fill:#600');
      label.textContent = text;
      svg.appendChild(label);
      const box = label.getBBox();  // the text's extent, then a white box behind it
      const back = document.createElementNS(ns, 'rect');
      for (const [k, v] of Object.entries({ x: box.x - 5, y: box.y - 3, width: box.width + 10, height: box.height + 6,
                                            rx: 4, fill: '#fff', stroke: '#c00', 'stroke-width': 2 })) back.setAttribute(k, v);
      svg.insertBefore(back, label);
    }
  }, notes);
  await page.screenshot({ path: file });
  await page.evaluate(() => document.getElementById('callouts').remove());
}
