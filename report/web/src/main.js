// The report page: reads the data natmo embedded (script#natmo-data) and
// draws a run (replay, plots, summary), a test index (every case, a replay
// per failed case) or a benchmark (per family). window.natmoReport is what
// the browser test reads.
import 'uplot/dist/uPlot.min.css';
import './style.css';

import {barChart, kPalette, TimePlots} from './plots.js';
import {Viewer} from './viewer.js';

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) {
    if (c === null || c === undefined) continue;
    e.append(c instanceof Node ? c : String(c));
  }
  return e;
}

function fmt(v, digits = 4) {
  if (v === null || v === undefined) return '-';
  if (typeof v === 'number') {
    if (!Number.isFinite(v)) return String(v);
    if (v !== 0 && (Math.abs(v) < 1e-3 || Math.abs(v) >= 1e5)) return v.toExponential(digits - 1);
    return String(Number(v.toPrecision(digits)));
  }
  if (typeof v === 'object') return JSON.stringify(v);
  return String(v);
}

function table(rows, header) {
  const t = el('table');
  if (header) t.append(el('tr', {}, ...header.map((h) => el('th', {}, h))));
  for (const r of rows) t.append(el('tr', {}, ...r.map((c) => el('td', {}, c))));
  return t;
}

// The time axis's marks: stalls (with their class), replans, mode changes,
// collisions and the arrival, from what the run wrote.
function runMarkers(run) {
  const markers = [];
  const s = run.summary || {};
  for (const e of s.events || []) {
    if (e.type === 'stall') {
      markers.push({t: e.t, type: 'stall', short: `stall: ${e.class}`,
                    text: `stall (${e.class}): ${e.reason || ''}`});
    } else if (e.type === 'collision') {
      markers.push({t: e.t, type: 'collision', short: 'collision',
                    text: `collision: ${e.link} in ${e.object}`});
    }
  }
  for (const r of s.replans || []) {
    markers.push({t: r.t, type: 'replan', short: `replan ${r.index}`,
                  text: `replan ${r.index} (${r.planner}): ${r.plan_status}, ` +
                        `${fmt(1e3 * r.planning_time, 3)} ms -> ${r.outcome || 'run ended'}`});
  }
  const tr = run.trajectory;
  if (tr.mode) {
    for (let k = 1; k < tr.mode.length; ++k) {
      if (tr.mode[k] !== tr.mode[k - 1]) {
        const name = tr.mode_names[tr.mode[k]];
        markers.push({t: tr.t[k], type: 'mode', short: `mode: ${name}`,
                      text: `mode ${tr.mode_names[tr.mode[k - 1]]} -> ${name}`});
      }
    }
  }
  if (typeof s.time_to_converge === 'number') {
    markers.push({t: s.time_to_converge, type: 'arrival', short: 'arrived',
                  text: 'goal reached'});
  }
  markers.sort((a, b) => a.t - b.t);
  return markers;
}

function limitLine(t, value) {
  return t.map(() => value);
}

// The plots of a run, in `container`.
function runPlots(container, run, plots, markers) {
  const tr = run.trajectory;
  const t = tr.t;
  const joints = (run.scene && run.scene.robot && run.scene.robot.joints) || [];
  const energy = [
    {label: 'kinetic', values: tr.kinetic},
    {label: 'potential', values: tr.potential},
    {label: 'total', values: tr.energy, width: 2},
  ].filter((s) => Array.isArray(s.values));
  if (energy.length > 0) {
    plots.add(container, t, {id: 'energy', title: 'Energy', unit: 'J', series: energy}, markers);
  }
  if (tr.terms.length > 0) {
    plots.add(container, t, {
      id: 'terms', title: "Each term's potential", unit: 'J',
      series: tr.terms.map((term) => ({label: term.name, values: term.values})),
    }, markers);
  }
  if (tr.errors.length > 0) {
    const units = [...new Set(tr.errors.map((e) => e.unit))];
    plots.add(container, t, {
      id: 'errors', title: 'Goal errors', unit: units[0], secondUnit: units[1],
      series: tr.errors.map((e) => ({label: `${e.name} [${e.unit}]`, values: e.values,
                                     scale: e.unit === units[0] ? 'y' : 'y2'})),
      scales: units[1] ? {y2: {}} : {},
    }, markers);
  }
  const grid = el('div', {class: 'joint-grid'});
  container.appendChild(grid);
  const kinds = [
    {key: 'q', title: 'position', lower: 'lower', upper: 'upper', symmetric: false},
    {key: 'qd', title: 'velocity', upper: 'velocity_limit', symmetric: true},
    {key: 'tau', title: 'torque', upper: 'effort_limit', symmetric: true},
  ];
  tr.joint_names.forEach((name, j) => {
    const joint = joints[j] || {};
    const prismatic = joint.type === 'prismatic';
    const units = {q: prismatic ? 'm' : 'rad', qd: prismatic ? 'm/s' : 'rad/s',
                   tau: prismatic ? 'N' : 'N m'};
    for (const kind of kinds) {
      const values = tr[kind.key][j];
      if (!values) continue;
      const series = [{label: `${kind.key} ${name}`, values, color: kPalette[j % 10]}];
      const upper = joint[kind.upper];
      const lower = kind.symmetric ? (typeof upper === 'number' ? -upper : null) : joint[kind.lower];
      if (typeof upper === 'number') {
        series.push({label: 'upper limit', values: limitLine(t, upper), color: '#d62728', dash: [5, 4], width: 1});
      }
      if (typeof lower === 'number') {
        series.push({label: 'lower limit', values: limitLine(t, lower), color: '#d62728', dash: [5, 4], width: 1});
      }
      plots.add(grid, t, {
        id: `${kind.key}:${name}`, title: `${name} ${kind.title}`, unit: units[kind.key],
        series, width: 300, height: 150, legend: false,
      }, markers);
    }
  });
}

function summaryPanel(run, markers) {
  const s = run.summary;
  const panel = el('div', {class: 'summary'});
  for (const note of run.notes || []) panel.append(el('p', {class: 'note'}, note));
  if (!s) {
    panel.append(el('p', {class: 'note'}, 'No summary.json in the run folder.'));
    return panel;
  }
  const status = el('span', {class: `status status-${s.status}`}, s.status);
  panel.append(el('h2', {}, `${s.task || ''} `, status));
  panel.append(table([
    ['robot', s.robot],
    ['file', s.file],
    ['time to goal', typeof s.time_to_converge === 'number' ? `${fmt(s.time_to_converge)} s` : 'not reached'],
    ['simulated', `${fmt(s.end_time)} s`],
    ['failure', s.failure || '-'],
    ['rows logged', `${run.trajectory.rows_logged} (${run.trajectory.t.length} frames, every ${run.trajectory.stride})`],
  ]));
  if (Array.isArray(s.final_errors) && s.final_errors.length) {
    panel.append(el('h3', {}, 'Final goal errors'));
    panel.append(table(s.final_errors.map((e) => [e.term, `${fmt(e.error)} ${e.unit}`,
                                                  `${fmt(e.tolerance)} ${e.unit}`, e.met ? 'met' : 'NOT met']),
                       ['goal', 'error', 'tolerance', '']));
  }
  if (markers.length) {
    panel.append(el('h3', {}, 'Events'));
    panel.append(table(markers.map((m) => [el('a', {href: '#', 'data-t': m.t, class: 'event-link'},
                                              `${fmt(m.t)} s`), m.text]),
                       ['t', 'event']));
  }
  const analysis = run.scene && run.scene.analysis;
  if (analysis) {
    panel.append(el('h3', {}, 'check --explain'));
    panel.append(el('p', {}, analysis.summary || ''));
    for (const f of analysis.findings || []) {
      panel.append(el('p', {class: 'finding'}, el('b', {}, `${f.severity} ${f.id}`),
                      f.loc ? ` (${f.loc})` : '', `: ${f.message}`));
    }
  }
  if (s.settings) {
    panel.append(el('h3', {}, 'Settings'));
    const rows = [];
    for (const [k, v] of Object.entries(s.settings)) {
      if (v && typeof v === 'object') {
        for (const [k2, v2] of Object.entries(v)) rows.push([`${k}.${k2}`, fmt(v2)]);
      } else {
        rows.push([k, fmt(v)]);
      }
    }
    panel.append(table(rows));
  }
  if (s.limits) {
    panel.append(el('h3', {}, 'Limits'));
    const rows = [];
    for (const [kind, p] of Object.entries(s.limits)) {
      if (p && typeof p === 'object' && 'max_ratio' in p) {
        rows.push([kind, `${fmt(p.max_ratio)} of limit`, p.max_joint || '-', `${p.violation_samples} samples beyond`]);
      }
    }
    panel.append(table(rows, ['kind', 'peak', 'joint', '']));
  }
  return panel;
}

// A run: replay, controls, plots, summary; returns the test's handle.
function renderRun(root, run) {
  const tr = run.trajectory;
  const frames = tr.t.length;
  const markers = runMarkers(run);
  const top = el('div', {class: 'top'});
  const left = el('div', {class: 'left'});
  const view = el('div', {class: 'view'});
  const side = el('div', {class: 'side'});
  left.append(view);
  top.append(left, side);
  root.append(top);

  const timings = {};
  let began = performance.now();
  let viewer = null;
  if (run.scene && run.scene.robot && frames > 0) {
    viewer = new Viewer(view, run);
  } else {
    view.append(el('p', {class: 'note'},
                   frames === 0 ? 'The run logged no rows: nothing to replay.' :
                                  'No scene.json in the run folder (a run of an older natmo): ' +
                                  'no 3D replay, the plots only.'));
  }

  const play = el('button', {}, 'play');
  const slider = el('input', {type: 'range', min: 0, max: Math.max(frames - 1, 0), value: 0, step: 1});
  const speed = el('select', {}, ...[0.1, 0.25, 0.5, 1, 2, 5, 10].map((v) =>
    el('option', v === 1 ? {value: v, selected: ''} : {value: v}, `${v}x`)));
  const clock = el('span', {class: 'clock'});
  const spheres = el('input', {type: 'checkbox', checked: ''});
  const controls = el('div', {class: 'controls'}, play, slider, 'speed ', speed, clock,
                      el('label', {}, spheres, ' cover spheres'));
  left.append(controls);
  side.append(summaryPanel(run, markers));
  const plotBox = el('div', {class: 'plots'});
  root.append(plotBox);

  let frame = 0;
  const plots = new TimePlots((t) => show(frameAt(t)));
  function frameAt(t) {
    let lo = 0;
    let hi = frames - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (tr.t[mid] <= t) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }
  function show(k) {
    if (frames === 0) return;
    frame = Math.min(Math.max(k, 0), frames - 1);
    slider.value = frame;
    clock.textContent = ` t = ${tr.t[frame].toFixed(3)} s (${tr.mode_names[tr.mode[frame]] || ''})`;
    if (viewer) viewer.showFrame(frame);
    plots.setTime(tr.t[frame]);
  }
  timings.viewer = performance.now() - began;
  began = performance.now();
  runPlots(plotBox, run, plots, markers);
  timings.plots = performance.now() - began;

  let playing = false;
  let last = 0;
  let simTime = 0;
  function tick(now) {
    if (!playing) return;
    const dt = (now - last) / 1000;
    last = now;
    simTime += dt * Number(speed.value);
    if (simTime >= tr.t[frames - 1]) {
      simTime = tr.t[frames - 1];
      playing = false;
      play.textContent = 'play';
    }
    show(frameAt(simTime));
    if (playing) requestAnimationFrame(tick);
  }
  play.addEventListener('click', () => {
    if (frames === 0) return;
    playing = !playing;
    play.textContent = playing ? 'pause' : 'play';
    if (playing) {
      if (frame >= frames - 1) show(0);
      simTime = tr.t[frame];
      last = performance.now();
      requestAnimationFrame(tick);
    }
  });
  slider.addEventListener('input', () => show(Number(slider.value)));
  spheres.addEventListener('change', () => viewer && viewer.setCoverSpheres(spheres.checked));
  root.addEventListener('click', (e) => {
    const a = e.target.closest('.event-link');
    if (!a) return;
    e.preventDefault();
    show(frameAt(Number(a.dataset.t)));
  });
  began = performance.now();
  show(0);
  timings.firstFrame = performance.now() - began;

  return {
    timings,
    frames,
    rowsLogged: tr.rows_logged,
    stride: tr.stride,
    plots: () => plots.describe(),
    markers,
    canvas: viewer ? viewer.canvas : null,
    planPaths: viewer ? viewer.planCount : 0,
    tipError: () => (viewer ? viewer.tipError() : null),
    setFrame: (k) => show(k),
    frameAt,
  };
}

function renderTest(root, data) {
  root.append(el('h1', {}, data.title));
  const counts = data.counts || {};
  root.append(el('p', {}, `${counts.passed || 0} passed, ${counts.failed || 0} failed` +
                           (counts.skipped ? `, ${counts.skipped} skipped` : '')));
  const rows = data.cases.map((c) => {
    const replay = c.replay !== undefined && c.replay >= 0 ?
        el('a', {href: '#', class: 'replay-link', 'data-replay': c.replay}, 'replay') : '';
    return [el('span', {class: `verdict verdict-${c.verdict}`}, c.verdict),
            `${c.file}${c.line ? ':' + c.line : ''}`, c.label, c.text, c.message, replay];
  });
  root.append(table(rows, ['', 'where', 'task', 'expectation', 'outcome', '']));
  const holder = el('div', {class: 'replay'});
  root.append(holder);
  let current = null;
  function open(k) {
    holder.textContent = '';
    const run = data.replays[k];
    holder.append(el('h2', {}, `Replay: ${run.title}`));
    current = renderRun(holder, run);
    handle.run = current;
  }
  root.addEventListener('click', (e) => {
    const a = e.target.closest('.replay-link');
    if (!a) return;
    e.preventDefault();
    open(Number(a.dataset.replay));
    holder.scrollIntoView();
  });
  const handle = {cases: data.cases.length, replays: data.replays.length, open, run: null};
  if (data.replays.length > 0) open(0);
  return handle;
}

function histogram(values, bins) {
  if (values.length === 0) return {labels: [], counts: []};
  const lo = Math.min(...values);
  const hi = Math.max(...values);
  const width = hi > lo ? (hi - lo) / bins : 1;
  const counts = new Array(bins).fill(0);
  for (const v of values) counts[Math.min(bins - 1, Math.floor((v - lo) / width))] += 1;
  const labels = counts.map((_, i) => fmt(lo + (i + 0.5) * width, 3));
  return {labels, counts};
}

function renderBench(root, data) {
  root.append(el('h1', {}, data.title));
  const families = data.families || [];
  const box = el('div', {class: 'plots'});
  root.append(box);
  const charts = [];
  for (const f of families) {
    const section = el('div', {class: 'family'});
    section.append(el('h2', {}, `${f.name} (${f.problems} problems)`));
    box.append(section);
    const modes = f.modes || [];
    section.append(table(modes.map((m) => [m.mode, `${m.successes} of ${m.problems}`,
                                           `${fmt(100 * m.success_rate, 3)} %`]),
                         ['mode', 'success', '']));
    charts.push({family: f.name, what: 'success',
                 u: barChart(section, `${f.name}: success`, modes.map((m) => m.mode),
                             [{label: 'success [%]', values: modes.map((m) => 100 * m.success_rate)}], '%')});
    for (const m of modes) {
      if (m.times_to_goal.length === 0) continue;
      const h = histogram(m.times_to_goal, 10);
      charts.push({family: f.name, what: `time to goal ${m.mode}`,
                   u: barChart(section, `${m.mode}: time to goal [s]`, h.labels,
                               [{label: 'problems', values: h.counts}], 'problems')});
    }
    for (const m of modes) {
      if (m.planning_times.length === 0) continue;
      const h = histogram(m.planning_times.map((v) => 1e3 * v), 10);
      charts.push({family: f.name, what: `planning time ${m.mode}`,
                   u: barChart(section, `${m.mode}: planning time [ms]`, h.labels,
                               [{label: 'replans', values: h.counts}], 'replans')});
    }
    const causes = [];
    for (const m of modes) {
      for (const [cause, n] of Object.entries(m.causes || {})) causes.push([`${m.mode}: ${cause}`, n]);
    }
    if (causes.length > 0) {
      charts.push({family: f.name, what: 'failure causes',
                   u: barChart(section, `${f.name}: failure causes`, causes.map((c) => c[0]),
                               [{label: 'problems', values: causes.map((c) => c[1])}], 'problems')});
    } else {
      section.append(el('p', {}, 'No failures.'));
    }
  }
  return {families: families.length,
          charts: charts.map((c) => ({family: c.family, what: c.what,
                                      series: c.u.series.slice(1).map((s) => s.label),
                                      points: c.u.data[0].length}))};
}

const errors = [];
window.addEventListener('error', (e) => errors.push(String(e.message)));

function main() {
  const root = document.getElementById('app');
  const data = JSON.parse(document.getElementById('natmo-data').textContent);
  document.title = data.title || 'natmo report';
  let handle;
  if (data.kind === 'test') {
    handle = renderTest(root, data);
  } else if (data.kind === 'bench') {
    handle = renderBench(root, data);
  } else {
    root.append(el('h1', {}, data.title));
    handle = renderRun(root, data);
  }
  window.natmoReport = {kind: data.kind || 'run', errors, ...handle, ready: true};
}

main();
