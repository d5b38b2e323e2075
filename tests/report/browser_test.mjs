// The HTML report in a real browser: runs tasks with natmo run --out, opens
// each report.html from file:// in headless Chromium (puppeteer-core from
// report/web's pinned packages) and checks that the page logs no error and
// asks for nothing over the network, that the 3D canvas is drawn and changes
// between two positions of the time cursor, that the arm the page draws is
// where the run logged its tip, that the replay has a frame per logged row
// (decimated by the stride the page reports), and that each plot has its
// series. Writes a PNG of each page. Exit 0: passed, 1: failed, 77: skipped
// (no Chromium or no puppeteer-core), which ctest reports as skipped.
//
//   node browser_test.mjs --natmo build/natmo --source . --modules DIR
//        --chromium /usr/bin/chromium --out DIR
import {execFileSync} from 'node:child_process';
import fs from 'node:fs';
import {createRequire} from 'node:module';
import path from 'node:path';
import {pathToFileURL} from 'node:url';

const kSkip = 77;

function args() {
  const out = {};
  const argv = process.argv.slice(2);
  for (let i = 0; i + 1 < argv.length; i += 2) out[argv[i].replace(/^--/, '')] = argv[i + 1];
  for (const key of ['natmo', 'source', 'modules', 'chromium', 'out']) {
    if (!out[key]) {
      console.error(`browser_test: --${key} is required`);
      process.exit(2);
    }
  }
  return out;
}

const opt = args();
if (!fs.existsSync(opt.chromium)) {
  console.error(`SKIPPED: no Chromium at ${opt.chromium} (apt-get install chromium, or scripts/bootstrap.sh): the report was not tested in a browser`);
  process.exit(kSkip);
}
let puppeteer;
try {
  puppeteer = createRequire(path.resolve(opt.modules, 'package.json'))('puppeteer-core');
} catch (e) {
  console.error(`SKIPPED: puppeteer-core is not in ${opt.modules} (${e.message}): the report was not tested in a browser`);
  process.exit(kSkip);
}

const failures = [];
function check(ok, what) {
  if (!ok) failures.push(what);
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
}

// trajectory.csv as the test reads it: header names, whole rows.
function readCsv(file) {
  const text = fs.readFileSync(file, 'utf8');
  const lines = text.split('\n');
  const header = lines[0].split(',');
  const rows = lines.slice(1).filter((l) => l.length > 0 &&
                                           l.split(',').length === header.length);
  return {header, rows};
}

function names(header, prefix) {
  return header.filter((h) => h.startsWith(prefix)).map((h) => h.slice(prefix.length).replace(/ \[.*\]$/, ''));
}

function runTask(task, folder) {
  fs.rmSync(folder, {recursive: true, force: true});
  try {
    execFileSync(opt.natmo, ['run', path.join(opt.source, task), '--out', folder, '--quiet',
                             '--planner-budget', '100000'], {stdio: 'inherit'});
  } catch (e) {
    // 1: the run ended without reaching its goal; its report is still
    // written. 2 or 3: the test cannot go on.
    if (e.status !== 1) throw new Error(`natmo run ${task} exited ${e.status}`);
  }
}

// An older natmo's folder: bare column names (q0, the terms after mode),
// no tip or error columns, no scene.json.
function makeOldFolder(from, folder) {
  fs.rmSync(folder, {recursive: true, force: true});
  fs.mkdirSync(folder, {recursive: true});
  const {header, rows} = readCsv(path.join(from, 'trajectory.csv'));
  const keep = header.map((h) => !h.startsWith('tip_') && !h.startsWith('error:'));
  const counters = {q: 0, qd: 0, tau: 0};
  const old = header.map((h) => {
    const m = h.match(/^(q|qd|tau):/);
    if (m) return `${m[1]}${counters[m[1]]++}`;
    return h.replace(/^term:/, '').replace(/ \[.*\]$/, '');
  });
  const pick = (fields) => fields.filter((_, i) => keep[i]).join(',');
  fs.writeFileSync(path.join(folder, 'trajectory.csv'),
                   [pick(old), ...rows.map((r) => pick(r.split(',')))].join('\n') + '\n');
  fs.copyFileSync(path.join(from, 'summary.json'), path.join(folder, 'summary.json'));
  execFileSync(opt.natmo, ['report', folder, '--quiet'], {stdio: 'inherit'});
}

// The canvas's pixels, kept in the page (window.__pixels[key]): its count
// of drawn pixels (unlike the top-left one, the background) and, against
// another key's, of pixels that differ.
async function canvasPixels(page, key, against) {
  return page.evaluate((key, against) => {
    const c = window.natmoReport.canvas;
    const copy = document.createElement('canvas');
    copy.width = c.width;
    copy.height = c.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(c, 0, 0);
    const a = ctx.getImageData(0, 0, c.width, c.height).data;
    window.__pixels = window.__pixels || {};
    window.__pixels[key] = a;
    const far = (x, y, i, j) =>
      Math.abs(x[i] - y[j]) + Math.abs(x[i + 1] - y[j + 1]) + Math.abs(x[i + 2] - y[j + 2]) > 30;
    let drawn = 0;
    let changed = 0;
    const b = against ? window.__pixels[against] : null;
    for (let i = 0; i < a.length; i += 4) {
      if (far(a, a, i, 0)) ++drawn;
      if (b && far(a, b, i, i)) ++changed;
    }
    return {pixels: a.length / 4, drawn, changed};
  }, key, against);
}

async function openReport(browser, file, name) {
  const page = await browser.newPage();
  await page.setViewport({width: 1280, height: 940});
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  page.on('request', (r) => {
    if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) {
      errors.push(`network request: ${r.url()}`);
    }
  });
  // Generous: a loaded machine's software WebGL takes its time (the test
  // checks what the page shows, not how fast).
  page.setDefaultTimeout(120000);
  await page.goto(pathToFileURL(file).href, {waitUntil: 'load'});
  await page.waitForFunction(() => window.natmoReport && window.natmoReport.ready);
  return {page, errors, name};
}

async function testRun(browser, folder, name, expect) {
  const began = Date.now();
  console.log(`-- ${name}: ${folder}/report.html`);
  const file = path.join(folder, 'report.html');
  check(fs.existsSync(file), `${name}: report.html written`);
  const size = fs.statSync(file).size;
  console.log(`   ${(size / 1e6).toFixed(2)} MB`);
  check(size < 5e6, `${name}: report under 5 MB (${size} bytes)`);
  const {header, rows} = readCsv(path.join(folder, 'trajectory.csv'));
  const {page, errors} = await openReport(browser, file, name);
  const info = await page.evaluate(() => {
    const r = window.natmoReport;
    return {frames: r.frames, rowsLogged: r.rowsLogged, stride: r.stride, plots: r.plots(),
            markers: r.markers.map((m) => m.type), hasCanvas: !!r.canvas,
            planPaths: r.planPaths, tipError: r.canvas ? r.tipError() : null};
  });
  check(info.rowsLogged === rows.length, `${name}: rows logged ${info.rowsLogged} = CSV rows ${rows.length}`);
  let expected = 0;
  for (let i = 0; i < rows.length; ++i) if (i % info.stride === 0 || i === rows.length - 1) ++expected;
  check(info.frames === expected && info.frames > 1,
        `${name}: ${info.frames} replay frames = every ${info.stride}th of ${rows.length} rows and the last (${expected})`);
  const plot = (id) => info.plots.find((p) => p.id === id);
  const hasSeries = (id, labels) => {
    const p = plot(id);
    const ok = !!p && labels.every((l) => p.series.includes(l)) && p.points === info.frames;
    check(ok, `${name}: plot ${id} has ${labels.join(', ')} over ${info.frames} points` +
              (p ? '' : ' (no such plot)'));
  };
  const legacy = expect.legacy;
  hasSeries('energy', ['kinetic', 'potential', 'total']);
  const terms = legacy ? expect.terms : names(header, 'term:');
  hasSeries('terms', terms);
  if (!legacy) {
    const errorsPlot = names(header, 'error:');
    check(errorsPlot.length > 0, `${name}: the CSV has goal error columns`);
    const units = header.filter((h) => h.startsWith('error:')).map((h) => h.match(/\[(.*)\]$/)[1]);
    hasSeries('errors', errorsPlot.map((e, i) => `${e} [${units[i]}]`));
    check(header.includes('tip_x [m]'), `${name}: the CSV has the tip's position`);
  }
  // An older folder's joints are named after summary.json's limits.
  const summary = JSON.parse(fs.readFileSync(path.join(folder, 'summary.json'), 'utf8'));
  const joints = legacy ? summary.limits.velocity.joints.map((j) => j.joint) : names(header, 'q:');
  check(!legacy || names(header, 'q').filter((n) => /^[0-9]+$/.test(n)).length === joints.length,
        `${name}: a q column per joint`);
  check(joints.length > 0, `${name}: ${joints.length} joints`);
  const scene = legacy ? null : JSON.parse(fs.readFileSync(path.join(folder, 'scene.json'), 'utf8'));
  joints.forEach((j, i) => {
    const joint = scene ? scene.robot.joints[i] : {};
    const limit = (v) => (typeof v === 'number' ? ['upper limit'] : []);
    hasSeries(`q:${j}`, [`q ${j}`, ...(typeof joint.lower === 'number' ? ['upper limit', 'lower limit'] : [])]);
    hasSeries(`qd:${j}`, [`qd ${j}`, ...limit(joint.velocity_limit)]);
    hasSeries(`tau:${j}`, [`tau ${j}`, ...limit(joint.effort_limit)]);
  });
  const stalls = (summary.events || []).filter((e) => e.type === 'stall').length;
  const count = (type) => info.markers.filter((m) => m === type).length;
  check(count('stall') === stalls, `${name}: ${stalls} stall markers`);
  check(count('replan') === (summary.replans || []).length, `${name}: ${(summary.replans || []).length} replan markers`);
  check(count('arrival') === (summary.status === 'converged' ? 1 : 0), `${name}: arrival marker as the status ${summary.status}`);
  for (const [type, least] of Object.entries(expect.markers || {})) {
    check(count(type) >= least, `${name}: at least ${least} ${type} marker(s) (${count(type)})`);
  }
  if (expect.planPaths) {
    check(info.planPaths >= expect.planPaths, `${name}: ${info.planPaths} planned path(s) drawn`);
  }

  if (legacy) {
    check(!info.hasCanvas, `${name}: no 3D replay without scene.json`);
  } else {
    check(info.hasCanvas, `${name}: a 3D canvas`);
    // The page's forward kinematics against the tip the run logged.
    check(info.tipError !== null && info.tipError < 1e-4,
          `${name}: the drawn tip is where the run logged it (largest gap ${info.tipError} m)`);
    await page.evaluate(() => window.natmoReport.setFrame(0));
    const first = await canvasPixels(page, 'first');
    await page.evaluate(() => window.natmoReport.setFrame(window.natmoReport.frames - 1));
    const last = await canvasPixels(page, 'last', 'first');
    check(first.drawn > 0.02 * first.pixels,
          `${name}: the canvas is drawn (${first.drawn} of ${first.pixels} pixels)`);
    check(last.changed > 0.001 * last.pixels,
          `${name}: ${last.changed} pixels change between the first and the last frame`);
    // The picture: at expect.shotAt seconds (else half way).
    await page.evaluate((at) => {
      const r = window.natmoReport;
      r.setFrame(at === undefined ? Math.floor(r.frames / 2) : r.frameAt(at));
    }, expect.shotAt);
  }
  fs.mkdirSync(opt.out, {recursive: true});
  const png = path.join(opt.out, `report_${name}.png`);
  await page.screenshot({path: png, fullPage: false});
  console.log(`   screenshot ${png}`);
  check(errors.length === 0, `${name}: no console error or network request${errors.length ? ': ' + errors.join('; ') : ''}`);
  await page.close();
  console.log(`   ${((Date.now() - began) / 1000).toFixed(1)} s`);
}

// natmo test --report: every case listed, the failed task's replay drawn.
async function testIndex(browser) {
  const name = 'test_index';
  const task = path.join(work, 'two_cases.natmo');
  fs.writeFileSync(task, ['use robot planar2r',
    'task quick {', '  start q [0.2, 0.4]', '  goal q [0.5, -0.3] stiffness 20', '  damping 8',
    '  gravity compensate', '  expect converged within 3 s tolerance 0.01', '}',
    'task too_quick {', '  start q [0.2, 0.4]', '  goal q [0.5, -0.3] stiffness 20', '  damping 8',
    '  gravity compensate', '  expect converged within 0.1 s tolerance 0.01', '}', ''].join('\n'));
  const file = path.join(work, 'test_index.html');
  try {
    execFileSync(opt.natmo, ['test', task, '--report', file], {stdio: 'inherit'});
  } catch (e) {
    if (e.status !== 1) throw new Error(`natmo test exited ${e.status}`);
  }
  console.log(`-- ${name}: ${file}`);
  const {page, errors} = await openReport(browser, file, name);
  const info = await page.evaluate(() => {
    const r = window.natmoReport;
    return {kind: r.kind, cases: r.cases, replays: r.replays,
            rows: document.querySelectorAll('tr').length,
            replayFrames: r.run ? r.run.frames : 0, replayRows: r.run ? r.run.rowsLogged : 0,
            replayPlots: r.run ? r.run.plots().map((p) => p.id) : []};
  });
  check(info.kind === 'test' && info.cases === 2, `${name}: 2 cases listed`);
  check(info.replays === 1, `${name}: a replay of the failed case`);
  check(info.replayFrames === info.replayRows && info.replayFrames > 100,
        `${name}: the replay has its ${info.replayRows} rows`);
  check(['energy', 'terms', 'errors'].every((p) => info.replayPlots.includes(p)), `${name}: the replay's plots`);
  await page.screenshot({path: path.join(opt.out, `report_${name}.png`)});
  check(errors.length === 0, `${name}: no console error${errors.length ? ': ' + errors.join('; ') : ''}`);
  await page.close();
}

// natmo bench mbm --report: a success chart per family, histograms, causes.
async function benchPage(browser) {
  const name = 'bench_mbm';
  const file = path.join(work, 'bench_mbm.html');
  execFileSync(opt.natmo, ['bench', 'mbm', path.join(opt.source, 'tests/data/mbm_mini'), '--quiet',
                           '--jobs', '1', '--json', path.join(work, 'bench_mbm.json'), '--report', file],
               {stdio: 'inherit'});
  const results = JSON.parse(fs.readFileSync(path.join(work, 'bench_mbm.json'), 'utf8'));
  console.log(`-- ${name}: ${file}`);
  const {page, errors} = await openReport(browser, file, name);
  const info = await page.evaluate(() => ({kind: window.natmoReport.kind,
                                           families: window.natmoReport.families,
                                           charts: window.natmoReport.charts}));
  check(info.kind === 'bench' && info.families >= 1, `${name}: ${info.families} family(ies)`);
  const success = info.charts.filter((c) => c.what === 'success');
  check(success.length === info.families &&
        success.every((c) => c.points === Object.keys(results.modes).length),
        `${name}: a success chart per family, a bar per mode`);
  const goals = Object.values(results.modes).filter((m) => m.successes > 0).length;
  check(info.charts.filter((c) => c.what.startsWith('time to goal')).length >= Math.min(goals, 1),
        `${name}: time-to-goal histograms`);
  await page.screenshot({path: path.join(opt.out, `report_${name}.png`)});
  check(errors.length === 0, `${name}: no console error${errors.length ? ': ' + errors.join('; ') : ''}`);
  await page.close();
}

const started = Date.now();
const work = path.join(opt.out, 'runs');
const tasks = [
  // The picture while the arm follows the plan over the board.
  {task: 'tasks/panda_shelf.natmo', name: 'panda_shelf', markers: {stall: 1, replan: 1, mode: 1, arrival: 1},
   planPaths: 1, shotAt: 8.4},
  {task: 'tasks/planar2r_out_of_reach.natmo', name: 'planar2r_out_of_reach'},
  {task: 'tasks/panda_payload.natmo', name: 'panda_payload'},
];
for (const t of tasks) runTask(t.task, path.join(work, t.name));
console.log(`runs: ${((Date.now() - started) / 1000).toFixed(1)} s`);
const legacyFolder = path.join(work, 'planar2r_older_natmo');
makeOldFolder(path.join(work, 'planar2r_out_of_reach'), legacyFolder);
const legacyTerms = names(readCsv(path.join(work, 'planar2r_out_of_reach', 'trajectory.csv')).header, 'term:');

const useRoot = typeof process.getuid === 'function' && process.getuid() === 0;
const browser = await puppeteer.launch({
  protocolTimeout: 300000,
  executablePath: opt.chromium,
  headless: true,
  // WebGL without a GPU: SwiftShader (ANGLE's default when there is none;
  // --use-angle=swiftshader takes seconds longer to start its context).
  args: [...(useRoot ? ['--no-sandbox'] : []), '--enable-unsafe-swiftshader'],
});
try {
  for (const t of tasks) await testRun(browser, path.join(work, t.name), t.name, t);
  await testRun(browser, legacyFolder, 'planar2r_older_natmo', {legacy: true, terms: legacyTerms});
  await testIndex(browser);
  await benchPage(browser);
} finally {
  await browser.close();
}
const seconds = (Date.now() - started) / 1000;
console.log(`${seconds.toFixed(1)} s`);
if (failures.length > 0) {
  console.error(`${failures.length} check(s) failed:\n  ${failures.join('\n  ')}`);
  process.exit(1);
}
console.log('all browser checks passed');
