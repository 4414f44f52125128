// cellmate/io/report_web/src/report.js — the run report's page logic.
//
// Reads the data document that cellmate/io/report.cpp inlines (<script id="cellmate-data">, fields documented
// there) and builds: the header, one uPlot chart per plot with the task-state bands shaded behind the lines
// (seed 000 Fig. 9 / seed 004 Fig. 10), a three.js replay of /scene posed by /tf, a time slider that drives the
// replay, a cursor line in every chart and the occupancy-grid panel, the placing iterations (one small grid
// per overlay, seed 000 Fig. 9; a click moves the page's time), the events/faults/metrics tables and the
// comparison with other runs. Everything the browser test needs is on window.cellmateReport (plots, setTime,
// sceneSignature, iterations).
import uPlot from 'uplot';
import {
  AmbientLight,
  BoxGeometry,
  BufferGeometry,
  Color,
  CylinderGeometry,
  DirectionalLight,
  DoubleSide,
  Float32BufferAttribute,
  Group,
  Mesh,
  MeshStandardMaterial,
  PerspectiveCamera,
  Quaternion,
  Scene,
  SphereGeometry,
  Vector3,
  WebGLRenderer,
  Box3,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('cellmate-data').textContent);
const R = {
  data,
  plots: [],
  time: 0,
  webgl: false,
  setTime: () => {},
  sceneSignature: () => 0,
  iterations: [],
};
window.cellmateReport = R;

const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, text) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
};
const fmt = (v, digits = 3) => (v === null || v === undefined || !Number.isFinite(v) ? '—' : v.toFixed(digits));
const tEnd = Math.max(data.t_end || 0, 1e-3);

// --- header -----------------------------------------------------------------------------------------------
function header() {
  const run = data.run || {};
  const s = data.summary;
  const h = $('header');
  h.appendChild(el('h1', {}, `${run.scenario || 'cellmate run'} — ${run.cell || '?'} cell`));
  const facts = el('div', { class: 'facts' });
  const fact = (label, value, cls) => {
    const span = el('span');
    span.appendChild(document.createTextNode(label + ' '));
    const b = el(cls ? 'span' : 'b', cls ? { class: 'badge ' + cls } : {}, value);
    span.appendChild(b);
    facts.appendChild(span);
  };
  if (run.scenario_file) fact('scenario', run.scenario_file);
  if (run.seed !== undefined) fact('seed', String(run.seed));
  if (s) {
    fact('simulated', `${fmt(s.simulated_time_s, 2)} s`);
    fact('wall', `${fmt(s.wall_time_s, 2)} s`);
    const o = s.outcome || {};
    fact('outcome', o.completed ? 'completed' : 'ended early', o.completed ? 'ok' : 'warn');
    if (o.final_task_state) fact('final state', o.final_task_state);
    const safety = (s.safety_events || []).length;
    fact('safety events', String(safety), safety ? 'warn' : 'ok');
    if (o.min_human_robot_distance_m !== undefined && o.min_human_robot_distance_m !== null)
      fact('min human–robot distance', `${fmt(o.min_human_robot_distance_m, 3)} m`);
    if (o.refused_commands !== undefined)
      fact('refused commands', String(o.refused_commands), o.refused_commands ? 'bad' : 'ok');
  } else {
    fact('outcome', 'log ends before the run did (no summary)', 'bad');
  }
  if (data.log && data.log.truncated) fact('log', 'truncated: ' + (data.log.truncation || ''), 'bad');
  fact('messages', String(data.log ? data.log.messages : 0));
  h.appendChild(facts);
}

// --- task-state bands -------------------------------------------------------------------------------------
const bandPalette = ['#e57373', '#81c784', '#64b5f6', '#ffb74d', '#ba68c8', '#4db6ac', '#f06292', '#a1887f', '#90a4ae'];
const stateColor = new Map();
// Seed 000 Fig. 9's colours for the box-filling FSM's three states; other states take the palette's next.
const fig9 = { 'pick from conveyor': '#e57373', 'move to start pose': '#81c784', place: '#64b5f6' };
const seen = new Set((data.bands || []).map((b) => b.state));
for (const [state, color] of Object.entries(fig9)) if (seen.has(state)) stateColor.set(state, color);
const rest = bandPalette.filter((c) => ![...stateColor.values()].includes(c));
for (const b of data.bands || [])
  if (!stateColor.has(b.state)) stateColor.set(b.state, rest[stateColor.size % rest.length]);

function bandsLegend() {
  const box = $('bands-legend');
  if (!stateColor.size) return;
  box.appendChild(document.createTextNode('Task states: '));
  for (const [state, color] of stateColor) {
    const item = el('span');
    const sw = el('span', { class: 'sw' });
    sw.style.background = color + '40';
    item.appendChild(sw);
    item.appendChild(document.createTextNode(state));
    box.appendChild(item);
  }
  if ((data.events || []).some((e) => e.kind === 'safety')) {
    const item = el('span');
    const sw = el('span', { class: 'sw' });
    sw.style.background = '#c62828';
    sw.style.width = '2px';
    item.appendChild(sw);
    item.appendChild(document.createTextNode('safety event (stop, resume, vision stop)'));
    box.appendChild(item);
  }
}

function stateAt(t) {
  for (const b of data.bands || []) if (t >= b.t0 && t < b.t1) return b.state;
  const last = (data.bands || []).at(-1);
  return last && t >= last.t1 ? last.state : '';
}

// --- plots ------------------------------------------------------------------------------------------------
const axisColor = ['#d32f2f', '#388e3c', '#1976d2'];
const otherColors = ['#6d4c41', '#7b1fa2', '#00838f', '#f9a825', '#5d4037', '#c2185b', '#455a64', '#827717'];

const safetyEvents = (data.events || []).filter((e) => e.kind === 'safety');
function bandsPlugin() {
  return {
    hooks: {
      drawClear: [
        (u) => {
          const ctx = u.ctx;
          const { top, height } = u.bbox;
          ctx.save();
          for (const b of data.bands || []) {
            const x0 = u.valToPos(b.t0, 'x', true);
            const x1 = u.valToPos(b.t1, 'x', true);
            if (x1 < u.bbox.left || x0 > u.bbox.left + u.bbox.width) continue;
            ctx.fillStyle = stateColor.get(b.state) + '2e';
            const l = Math.max(x0, u.bbox.left);
            const r = Math.min(x1, u.bbox.left + u.bbox.width);
            ctx.fillRect(l, top, r - l, height);
          }
          // Safety events (stops, resumes, vision stops: seed 004 Fig. 10's marks) as thin red lines with a tick.
          ctx.strokeStyle = ctx.fillStyle = '#c62828a0';
          ctx.lineWidth = 1;
          for (const e of safetyEvents) {
            const x = u.valToPos(e.t, 'x', true);
            if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) continue;
            ctx.beginPath();
            ctx.moveTo(x, top);
            ctx.lineTo(x, top + height);
            ctx.stroke();
            ctx.fillRect(x - 2, top, 4, 6);
          }
          ctx.restore();
        },
      ],
      draw: [
        (u) => {
          const x = u.valToPos(R.time, 'x', true);
          if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) return;
          const ctx = u.ctx;
          ctx.save();
          ctx.strokeStyle = '#111';
          ctx.lineWidth = 1.5 * devicePixelRatio;
          ctx.beginPath();
          ctx.moveTo(x, u.bbox.top);
          ctx.lineTo(x, u.bbox.top + u.bbox.height);
          ctx.stroke();
          ctx.restore();
        },
      ],
    },
  };
}

let syncingScale = false;
function plots() {
  const box = $('plots');
  let group = null;
  for (const p of data.plots || []) {
    if (p.group !== group) {
      group = p.group;
      box.appendChild(el('h2', { class: 'group-title' }, `Robot ${group}`));
    }
    const card = el('div', { class: 'plot', 'data-plot': p.id });
    const h = el('h3', {}, p.title + ' ');
    if (p.unit) h.appendChild(el('span', { class: 'unit' }, `[${p.unit}]`));
    card.appendChild(h);
    box.appendChild(card);

    const tables = p.tables.map((tb) => [tb.t, ...tb.series.map((s) => s.y)]);
    const aligned = tables.length === 1 ? tables[0] : uPlot.join(tables);
    const series = [{ label: 't [s]' }];
    let other = 0;
    let points = 0;
    for (const tb of p.tables)
      for (const s of tb.series) {
        const color = s.axis >= 0 ? axisColor[s.axis] : otherColors[other++ % otherColors.length];
        series.push({ label: s.label, stroke: color, width: 1.4, dash: s.dash ? [6, 4] : undefined, spanGaps: false });
        for (const v of s.y) if (v !== null) points++;
      }
    const width = Math.max(320, card.clientWidth - 16);
    const u = new uPlot(
      {
        width,
        height: 210,
        series,
        scales: { x: { time: false } },
        axes: [{ label: 't [s]' }, { label: p.unit || '', size: 60 }],
        cursor: { sync: { key: 'cellmate' }, drag: { x: true, y: false } },
        legend: { live: true },
        plugins: [bandsPlugin()],
        hooks: {
          setScale: [
            (self, key) => {
              if (key !== 'x' || syncingScale) return;
              syncingScale = true;
              const { min, max } = self.scales.x;
              for (const q of R.plots) if (q.u !== self) q.u.setScale('x', { min, max });
              syncingScale = false;
            },
          ],
        },
      },
      aligned,
      card,
    );
    u.over.addEventListener('click', () => {
      if (u.cursor.left === undefined || u.cursor.left < 0) return;
      R.setTime(u.posToVal(u.cursor.left, 'x'));
    });
    R.plots.push({ id: p.id, title: p.title, u, points, series: series.length - 1 });
  }
  const have = new Set((data.plots || []).map((p) => p.id.split('/').pop()));
  const expected = {
    ee: 'desired vs measured end-effector position',
    wrench: 'external forces',
    stiffness: 'Cartesian stiffness (this cell does not report impedance parameters)',
    separation: 'separation vs protective distance',
    speed: 'speed scaling',
  };
  const missing = Object.entries(expected)
    .filter(([k]) => !have.has(k))
    .map(([, v]) => v);
  if (missing.length) $('absent').textContent = 'Not in this log: ' + missing.join('; ') + '.';
  window.addEventListener('resize', () => {
    for (const q of R.plots) q.u.setSize({ width: Math.max(320, q.u.root.parentElement.clientWidth - 16), height: 210 });
  });
}

// --- tables -----------------------------------------------------------------------------------------------
function table(container, head, rows, onRow) {
  if (!rows.length) {
    container.textContent = 'none';
    return;
  }
  const t = el('table');
  const tr = el('tr');
  for (const h of head) tr.appendChild(el('th', {}, h));
  t.appendChild(tr);
  for (const r of rows) {
    const row = el('tr', r.cls ? { class: r.cls } : {});
    r.cells.forEach((c, i) => row.appendChild(el('td', typeof c === 'number' ? { class: 'num' } : {}, String(c))));
    if (onRow) {
      row.classList.add('clickable');
      row.addEventListener('click', () => onRow(r));
    }
    t.appendChild(row);
  }
  container.appendChild(t);
}

function tables() {
  table(
    $('events'),
    ['t [s]', 'kind', 'what happened'],
    (data.events || []).map((e) => ({ t: e.t, cls: 'kind-' + e.kind, cells: [fmt(e.t, 3), e.kind, e.text] })),
    (r) => R.setTime(r.t),
  );
  const faults = (data.summary && data.summary.faults) || [];
  table(
    $('faults'),
    ['fault', 'from [s]', 'triggered', 'what the cell did'],
    faults.map((f) => ({
      cells: [
        `${f.kind || '?'}${f.target ? ' ' + f.target : ''}`,
        f.start_s !== undefined ? fmt(f.start_s, 2) : '',
        f.triggered ? 'yes' : 'no',
        (f.reactions || []).join('; '),
      ],
    })),
  );
  table(
    $('metrics'),
    ['metric', 'value', 'unit'],
    (data.metrics || []).map((m) => ({ cells: [m.name, m.value === null ? '—' : Number(m.value.toPrecision(6)), m.unit] })),
  );
}

// --- PFL: the runner's check of the human–robot contacts per body region (summary.pfl, sim/pfl_contacts.hpp) -----
function pfl() {
  const p = data.summary && data.summary.pfl;
  if (!p || !p.checks) return;  // no co-worker, or no contact: no table
  $('pfl-section').hidden = false;
  const src = p.force_source || {};
  const appr = p.robot_approaching || {};
  $('pfl-summary').textContent =
    `${p.checks} contact samples, ${p.violations} violations (${p.transient} transient, ${p.quasi_static} ` +
    `quasi-static, ${p.pinned} pinned; force from MuJoCo ${src.mujoco || 0}, spring model ${src.spring_model || 0}, ` +
    `impact model ${src.impact_model || 0}; robot approaching in ${appr.samples || 0}, of them ` +
    `${appr.violations || 0} violations); pressure not checked. Simulator ground truth, not a certified ` +
    'safety function.';
  const ratio = (r) => (r === 'inf' ? '∞ (not permissible)' : typeof r === 'number' ? Number(r.toFixed(3)) : '—');
  table(
    $('pfl'),
    ['body region', 'checks', 'violations', 'max force [N]', 'max ratio', 'worst reason', 'first [s]', 'last [s]'],
    (p.regions || []).map((r) => ({
      t: typeof r.first_violation_s === 'number' ? r.first_violation_s : undefined,
      cells: [
        r.region,
        r.checks,
        r.violations,
        Number(r.max_force_N.toFixed(1)),
        ratio(r.max_ratio),
        r.worst_reason || '',
        fmt(r.first_violation_s, 2),
        fmt(r.last_violation_s, 2),
      ],
    })),
    (r) => r.t !== undefined && R.setTime(r.t),
  );
}

// --- comparison of runs (cellmate compare; seed 000 Fig. 10 adaptive vs stiff) -------------------------------
function comparison() {
  const c = data.comparison;
  if (!c || !(c.runs || []).length) return;
  $('comparison-section').hidden = false;
  const t = el('table', { class: 'comparison' });
  const head = el('tr');
  head.appendChild(el('th', {}, ''));
  c.runs.forEach((r, i) => head.appendChild(el('th', i === 0 ? { class: 'this-run', title: r.dir } : { title: r.dir }, r.label)));
  t.appendChild(head);
  for (const row of c.rows || []) {
    const tr = el('tr', { 'data-row': row.name });
    tr.appendChild(el('td', {}, row.unit ? `${row.name} [${row.unit}]` : row.name));
    for (const v of row.values) {
      if (v === null || v === undefined) tr.appendChild(el('td', { class: 'missing' }, '—'));
      else if (row.name === 'completed') tr.appendChild(el('td', {}, v ? 'yes' : 'no'));
      else tr.appendChild(el('td', { class: 'num' }, String(Number(v.toPrecision(6)))));
    }
    t.appendChild(tr);
  }
  $('comparison').appendChild(t);
}

// --- occupancy grid panel ---------------------------------------------------------------------------------
const grids = data.grids || [];
let gridCanvas = null;
let gridCaption = null;
function gridPanel() {
  if (!grids.length) return;
  const box = $('grid-panel');
  box.appendChild(el('h3', {}, 'Occupancy grid'));
  gridCanvas = el('canvas');
  gridCaption = el('div', { class: 'caption' });
  box.appendChild(gridCanvas);
  box.appendChild(gridCaption);
}
// Grid g into canvas at px pixels per cell, with the overlay panels given drawn on it.
function paintGrid(canvas, g, px, overlays) {
  canvas.width = g.cols * px;
  canvas.height = g.rows * px;
  const ctx = canvas.getContext('2d');
  for (let r = 0; r < g.rows; r++)
    for (let c = 0; c < g.cols; c++) {
      const v = g.data[r * g.cols + c];
      ctx.fillStyle = v < 0 ? '#c8d0da' : `rgb(${255 - 2.55 * v | 0},${255 - 2.55 * v | 0},${255 - 2.55 * v | 0})`;
      // Row 0 at the bottom, as the grid frame's y axis points up.
      ctx.fillRect(c * px, (g.rows - 1 - r) * px, px, px);
    }
  for (const o of overlays) drawOverlay(ctx, g, px, o);
}
function drawGrid(t) {
  if (!gridCanvas) return;
  let g = grids[0];
  for (const c of grids) if (c.t <= t) g = c;
  const px = Math.max(2, Math.floor(480 / Math.max(g.cols, g.rows)));
  const overlays = panelIds
    .map((id) => panelAt(id, t))
    .filter((p) => p && p.panel.kind === 'grid_overlay')
    .map((p) => p.panel);
  paintGrid(gridCanvas, g, px, overlays);
  gridCaption.textContent = `t = ${fmt(g.t, 2)} s, ${g.rows}×${g.cols} cells of ${fmt(g.resolution * 100, 1)} cm`;
}

// --- placing iterations (seed 000 Fig. 9): one small grid per new overlay, click → page time --------------
const iterationViews = [];
function iterationPanels() {
  const iterations = (data.iterations || []).filter((it) => grids[it.grid] && panels[it.panel]);
  if (!iterations.length) return;
  $('iterations-section').hidden = false;
  const box = $('iterations');
  for (const it of iterations) {
    const g = grids[it.grid];
    const fig = el('figure', { 'data-iteration': String(it.n), title: `iteration ${it.n}: t = ${fmt(it.t, 2)} s` });
    const canvas = el('canvas');
    const px = Math.max(2, Math.floor(150 / Math.max(g.cols, g.rows)));
    paintGrid(canvas, g, px, [panels[it.panel].panel]);
    fig.appendChild(canvas);
    fig.appendChild(el('figcaption', {}, `#${it.n} · t = ${fmt(it.t, 1)} s`));
    fig.addEventListener('click', () => R.setTime(it.t));
    box.appendChild(fig);
    iterationViews.push({ it, fig });
  }
  R.iterations = iterationViews.map((v) => ({ n: v.it.n, t: v.it.t, grid: v.it.grid }));
}
function markIteration(t) {
  // The iteration in progress at t: the last one started at or before it.
  let cur = null;
  for (const v of iterationViews) if (v.it.t <= t + 1e-9) cur = v;
  for (const v of iterationViews) v.fig.classList.toggle('current', v === cur);
}

// --- cell panels (hal::PanelView): tables, and overlays drawn on the occupancy grid ------------------------
const panels = data.panels || [];
const panelIds = [...new Set(panels.map((p) => p.panel.id))];
const panelBoxes = new Map();
const panelShown = new Map();
function panelAt(id, t) {
  let cur = null;
  for (const p of panels) if (p.panel.id === id && p.t <= t) cur = p;
  return cur;
}
function cellPanels() {
  const box = $('cell-panels');
  for (const id of panelIds) {
    const first = panels.find((p) => p.panel.id === id).panel;
    if (first.kind === 'grid_overlay') continue;
    const div = el('div', { class: 'cell-panel', 'data-panel': id, 'data-kind': first.kind || '' });
    div.appendChild(el('h3', {}, first.title || id));
    div.appendChild(el('div', { class: 'body' }));
    box.appendChild(div);
    panelBoxes.set(id, div);
  }
}
function drawPanels(t) {
  for (const [id, div] of panelBoxes) {
    // A figure a cell draws once (kind "xy", e.g. its plan) stays in view before its time, with its time in the title.
    const p = panelAt(id, t) || (div.dataset.kind === 'xy' ? panels.find((x) => x.panel.id === id) : null);
    if (panelShown.get(id) === p) continue;
    panelShown.set(id, p);
    const body = div.querySelector('.body');
    body.textContent = '';
    if (!p) {
      body.textContent = 'not published yet at this time';
      continue;
    }
    const q = p.panel;
    if (q.title) div.querySelector('h3').textContent = `${q.title} (t = ${fmt(p.t, 2)} s)`;
    if (q.kind === 'table')
      table(
        body,
        q.columns || [],
        (q.rows || []).map((r) => ({ cells: r.map((c) => (typeof c === 'number' ? Number(c.toPrecision(6)) : c)) })),
      );
    else if (q.kind === 'xy') drawXY(body, q);
    else body.textContent = JSON.stringify(q);
  }
}
// An "xy" panel (hal::PanelView): series of points, lines or labelled marks on one canvas, with ticks and a legend;
// `equal` keeps one metre a metre on both axes, `y_range` fixes the y axis (e.g. [0, 1] drawn as limits).
const xyPalette = ['#1565c0', '#2e7d32', '#c62828', '#6a1b9a', '#ef6c00', '#00838f', '#5d4037', '#455a64'];
function niceTicks(lo, hi, n = 5) {
  const span = hi - lo || 1;
  const raw = span / n;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const ticks = [];
  for (let k = Math.ceil(lo / step); k * step <= hi + 1e-12; ++k) ticks.push(Number((k * step).toPrecision(10)) || 0);
  return ticks;
}
function drawXY(body, q) {
  const series = q.series || [];
  const W = Math.max(320, Math.min(600, body.clientWidth || 600));
  const H = Math.round(W * 0.62);
  const m = { l: 60, r: 12, t: 10, b: 42 };
  const canvas = el('canvas', { class: 'xy-panel', 'data-points': '0' });
  const dpr = window.devicePixelRatio || 1;
  canvas.width = W * dpr;
  canvas.height = H * dpr;
  canvas.style.width = `${W}px`;
  canvas.style.height = `${H}px`;
  body.appendChild(canvas);
  const ctx = canvas.getContext('2d');
  ctx.scale(dpr, dpr);
  let x0 = Infinity;
  let x1 = -Infinity;
  let y0 = Infinity;
  let y1 = -Infinity;
  let count = 0;
  for (const s of series)
    for (const [x, y] of s.points || []) {
      if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
      x0 = Math.min(x0, x);
      x1 = Math.max(x1, x);
      y0 = Math.min(y0, y);
      y1 = Math.max(y1, y);
      ++count;
    }
  canvas.dataset.points = String(count);
  if (!count) return;
  if (q.y_range) [y0, y1] = [Math.min(y0, q.y_range[0]), Math.max(y1, q.y_range[1])];
  const padX = (x1 - x0) * 0.05 || 0.5;
  const padY = (y1 - y0) * 0.05 || 0.5;
  x0 -= padX;
  x1 += padX;
  y0 -= padY;
  y1 += padY;
  const pw = W - m.l - m.r;
  const ph = H - m.t - m.b;
  if (q.equal) {
    // one unit the same length on both axes: widen the axis that is too short
    const k = Math.max((x1 - x0) / pw, (y1 - y0) / ph);
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    [x0, x1, y0, y1] = [cx - (k * pw) / 2, cx + (k * pw) / 2, cy - (k * ph) / 2, cy + (k * ph) / 2];
  }
  const X = (x) => m.l + ((x - x0) / (x1 - x0)) * pw;
  const Y = (y) => m.t + (1 - (y - y0) / (y1 - y0)) * ph;
  ctx.font = '11px sans-serif';
  ctx.strokeStyle = '#ddd';
  ctx.fillStyle = '#444';
  ctx.lineWidth = 1;
  ctx.textAlign = 'center';
  for (const v of niceTicks(x0, x1)) {
    ctx.beginPath();
    ctx.moveTo(X(v), m.t);
    ctx.lineTo(X(v), m.t + ph);
    ctx.stroke();
    ctx.fillText(String(v), X(v), m.t + ph + 14);
  }
  ctx.textAlign = 'right';
  for (const v of niceTicks(y0, y1)) {
    ctx.beginPath();
    ctx.moveTo(m.l, Y(v));
    ctx.lineTo(m.l + pw, Y(v));
    ctx.stroke();
    ctx.fillText(String(v), m.l - 4, Y(v) + 4);
  }
  if (q.y_range) {
    ctx.save();
    ctx.strokeStyle = '#c62828';
    ctx.setLineDash([6, 4]);
    for (const v of q.y_range) {
      ctx.beginPath();
      ctx.moveTo(m.l, Y(v));
      ctx.lineTo(m.l + pw, Y(v));
      ctx.stroke();
    }
    ctx.restore();
  }
  ctx.strokeStyle = '#888';
  ctx.strokeRect(m.l, m.t, pw, ph);
  ctx.textAlign = 'center';
  ctx.fillText(q.x_label || '', m.l + pw / 2, H - 8);
  ctx.save();
  ctx.translate(14, m.t + ph / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.fillText(q.y_label || '', 0, 0);
  ctx.restore();
  ctx.save();
  ctx.beginPath();
  ctx.rect(m.l, m.t, pw, ph);
  ctx.clip();
  const legend = el('div', { class: 'legend' });
  series.forEach((s, i) => {
    const color = s.color || xyPalette[i % xyPalette.length];
    const pts = (s.points || []).filter(([x, y]) => Number.isFinite(x) && Number.isFinite(y));
    ctx.strokeStyle = ctx.fillStyle = color;
    if (s.style === 'line') {
      ctx.lineWidth = 1.5;
      ctx.setLineDash(s.dash ? [5, 4] : []);
      ctx.beginPath();
      pts.forEach(([x, y], k) => (k ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
      ctx.stroke();
      ctx.setLineDash([]);
    } else {
      const r = s.style === 'marks' ? 3.5 : 1.3;
      pts.forEach(([x, y], k) => {
        ctx.beginPath();
        ctx.arc(X(x), Y(y), r, 0, 2 * Math.PI);
        ctx.fill();
        if (s.labels && s.labels[k]) ctx.fillText(s.labels[k], X(x) + 9, Y(y) - 5);
      });
    }
    const item = el('span');
    const sw = el('span', { class: 'sw' });
    sw.style.background = color;
    item.appendChild(sw);
    item.appendChild(document.createTextNode(`${s.name || ''}  `));
    legend.appendChild(item);
  });
  ctx.restore();
  body.appendChild(legend);
}
function drawOverlay(ctx, g, px, panel) {
  const toX = (x) => (x / g.resolution) * px;
  const toY = (y) => (g.rows - y / g.resolution) * px;
  {
    for (const b of panel.boxes || []) {
      ctx.save();
      ctx.strokeStyle = b.color || '#2e7d32';
      ctx.lineWidth = 2;
      if (b.dash) ctx.setLineDash([5, 4]);
      ctx.strokeRect(toX(b.x), toY(b.y + b.h), toX(b.w), toX(b.h));
      ctx.restore();
    }
    for (const a of panel.arrows || []) {
      const x0 = toX(a.x);
      const y0 = toY(a.y);
      const x1 = toX(a.x + a.dx);
      const y1 = toY(a.y + a.dy);
      const ang = Math.atan2(y1 - y0, x1 - x0);
      ctx.save();
      ctx.strokeStyle = ctx.fillStyle = '#111';
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(x0, y0);
      ctx.lineTo(x1, y1);
      ctx.stroke();
      ctx.beginPath();
      ctx.moveTo(x1, y1);
      const head = Math.min(9, Math.max(4, px * 1.5));
      ctx.lineTo(x1 - head * Math.cos(ang - 0.4), y1 - head * Math.sin(ang - 0.4));
      ctx.lineTo(x1 - head * Math.cos(ang + 0.4), y1 - head * Math.sin(ang + 0.4));
      ctx.fill();
      ctx.restore();
    }
  }
}

// --- camera frames (thumbnails from /camera/<id>/image) ----------------------------------------------------
const cameras = data.cameras || [];
const cameraViews = [];
function cameraPanel() {
  if (!cameras.length) return;
  const box = $('camera-panel');
  box.appendChild(el('h3', {}, 'What the cameras saw'));
  for (const cam of cameras) {
    const fig = el('figure', { class: 'camera', 'data-topic': cam.topic });
    const canvas = el('canvas');
    const cap = el('figcaption');
    fig.appendChild(canvas);
    fig.appendChild(cap);
    box.appendChild(fig);
    // Decode once: base64 → bytes → RGBA (depth and thermal in a blue-to-yellow map, 0 = invalid in grey).
    const frames = cam.frames.map((f) => {
      const bin = atob(f.b64);
      const img = new ImageData(f.w, f.h);
      for (let i = 0; i < f.w * f.h; i++) {
        const v = bin.charCodeAt(i);
        const o = 4 * i;
        if (cam.encoding === 'mono8') img.data[o] = img.data[o + 1] = img.data[o + 2] = v;
        else if (v === 0) img.data[o] = img.data[o + 1] = img.data[o + 2] = 128;
        else {
          const x = (v - 1) / 254;
          img.data[o] = 255 * Math.min(1, 1.6 * x);
          img.data[o + 1] = 255 * x * x;
          img.data[o + 2] = 255 * (1 - x) * 0.9;
        }
        img.data[o + 3] = 255;
      }
      return { t: f.t, img, lo: f.lo, hi: f.hi };
    });
    cameraViews.push({ cam, canvas, cap, frames, shown: null });
  }
}
function drawCameras(t) {
  for (const v of cameraViews) {
    let f = v.frames[0];
    for (const g of v.frames) if (g.t <= t) f = g;
    if (!f || f === v.shown) continue;
    v.shown = f;
    v.canvas.width = f.img.width;
    v.canvas.height = f.img.height;
    v.canvas.getContext('2d').putImageData(f.img, 0, 0);
    const unit = v.cam.topic.includes('thermal') ? ' °C' : v.cam.encoding === '32FC1' ? ' m' : '';
    const range = v.cam.encoding === 'mono8' ? '' : `, ${fmt(f.lo, 2)}…${fmt(f.hi, 2)}${unit}`;
    v.cap.textContent = `${v.cam.topic} at ${fmt(f.t, 2)} s${range}`;
  }
}

// --- 3-D replay -------------------------------------------------------------------------------------------
const replay = data.replay || { frames: [], tracks: [] };
const frameGroups = [];
let renderScene = () => {};

function replay3d() {
  const box = $('viewport');
  let renderer;
  try {
    renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    box.appendChild(el('div', { class: 'no-webgl' }, '3-D replay needs WebGL, which this browser does not offer.'));
    return;
  }
  R.webgl = true;
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(box.clientWidth, box.clientHeight);
  box.appendChild(renderer.domElement);
  const scene = new Scene();
  scene.background = new Color(0xe9edf2);
  scene.add(new AmbientLight(0xffffff, 0.55));
  const sun = new DirectionalLight(0xffffff, 1.1);
  sun.position.set(2, -3, 5);
  scene.add(sun);

  const world = new Group();
  scene.add(world);
  const groupOf = new Map();
  replay.frames.forEach((f, i) => {
    const g = new Group();
    g.name = f;
    world.add(g);
    groupOf.set(f, g);
    frameGroups[i] = g;
  });
  const sphere = new SphereGeometry(0.5, 20, 14);
  const cube = new BoxGeometry(1, 1, 1);
  const cylinder = new CylinderGeometry(0.5, 0.5, 1, 24);
  cylinder.rotateX(Math.PI / 2);  // three's cylinder axis is y; ROS Marker and MuJoCo use z
  for (const m of data.scene || []) {
    let geom;
    if (m.type === 1) geom = cube;
    else if (m.type === 2) geom = sphere;
    else if (m.type === 3) geom = cylinder;
    else if (m.type === 11 && m.points.length >= 9) {
      geom = new BufferGeometry();
      geom.setAttribute('position', new Float32BufferAttribute(m.points, 3));
      geom.computeVertexNormals();
    } else continue;
    const [r, g, b, a] = m.color;
    const mat = new MeshStandardMaterial({
      color: new Color(r, g, b),
      transparent: a < 1,
      opacity: a,
      roughness: 0.7,
      metalness: 0.05,
      side: m.type === 11 ? DoubleSide : undefined,
    });
    const mesh = new Mesh(geom, mat);
    const [x, y, z, qx, qy, qz, qw] = m.pose;
    mesh.position.set(x, y, z);
    mesh.quaternion.set(qx, qy, qz, qw);
    if (m.type !== 11) mesh.scale.set(m.scale[0] || 1e-3, m.scale[1] || 1e-3, m.scale[2] || 1e-3);
    (groupOf.get(m.frame) || world).add(mesh);
  }

  const camera = new PerspectiveCamera(45, box.clientWidth / box.clientHeight, 0.02, 100);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  renderScene = () => renderer.render(scene, camera);
  controls.addEventListener('change', renderScene);

  applyPoses(0);
  // Frame the robots and objects (not the floor): the union of the non-world groups' boxes.
  const bounds = new Box3();
  for (const g of frameGroups) bounds.expandByObject(g);
  if (bounds.isEmpty()) bounds.setFromObject(world);
  const center = bounds.getCenter(new Vector3());
  const size = Math.min(Math.max(bounds.getSize(new Vector3()).length(), 0.5), 8);
  camera.position.copy(center).add(new Vector3(0.9 * size, -1.1 * size, 0.75 * size));
  controls.target.copy(center);
  controls.update();
  window.addEventListener('resize', () => {
    renderer.setSize(box.clientWidth, box.clientHeight);
    camera.aspect = box.clientWidth / box.clientHeight;
    camera.updateProjectionMatrix();
    renderScene();
  });
  renderScene();
}

const qa = new Quaternion();
const qb = new Quaternion();
// Each frame has its own track (samples where its motion is not linear, report.cpp simplify_track): the last
// sample at or before t and the next one, interpolated linearly (position) and by slerp (orientation).
function applyPoses(t) {
  (replay.tracks || []).forEach((tr, k) => {
    const g = frameGroups[k];
    const ts = tr.t;
    if (!g || !ts.length) return;
    let lo = 0;
    let hi = ts.length - 1;
    if (t <= ts[0]) hi = 0;
    else if (t >= ts[hi]) lo = hi;
    else {
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (ts[mid] <= t) lo = mid;
        else hi = mid;
      }
    }
    const i = Math.min(lo, hi);
    const j = Math.max(lo, hi);
    const f = j > i ? (t - ts[i]) / (ts[j] - ts[i]) : 0;
    const a = 7 * i;
    const b = 7 * j;
    const p = tr.p;
    g.position.set(p[a] + f * (p[b] - p[a]), p[a + 1] + f * (p[b + 1] - p[a + 1]), p[a + 2] + f * (p[b + 2] - p[a + 2]));
    qa.set(p[a + 3], p[a + 4], p[a + 5], p[a + 6]);
    qb.set(p[b + 3], p[b + 4], p[b + 5], p[b + 6]);
    g.quaternion.slerpQuaternions(qa, qb, f);
  });
}

R.sceneSignature = () => {
  let s = 0;
  for (const g of frameGroups) s += g.position.x + 2 * g.position.y + 3 * g.position.z + g.quaternion.x;
  return s;
};

// --- time: slider, play, cursor ---------------------------------------------------------------------------
function timeControls() {
  const slider = $('slider');
  slider.max = String(tEnd);
  slider.step = String(Math.max(tEnd / 5000, 0.001));
  const label = $('time-label');
  const stateLabel = $('state-label');
  R.setTime = (t) => {
    R.time = Math.min(Math.max(Number(t) || 0, 0), tEnd);
    slider.value = String(R.time);
    label.textContent = `${R.time.toFixed(3)} s`;
    const st = stateAt(R.time);
    stateLabel.textContent = st ? `task state: ${st}` : '';
    applyPoses(R.time);
    renderScene();
    drawGrid(R.time);
    markIteration(R.time);
    drawPanels(R.time);
    drawCameras(R.time);
    for (const p of R.plots) p.u.redraw(false, false);
  };
  slider.addEventListener('input', () => R.setTime(slider.value));
  let playing = false;
  let last = 0;
  const play = $('play');
  const tick = (now) => {
    if (!playing) return;
    const dt = last ? (now - last) / 1000 : 0;
    last = now;
    const next = R.time + dt * Number($('speed').value);
    R.setTime(next >= tEnd ? tEnd : next);
    if (next >= tEnd) {
      playing = false;
      play.innerHTML = '&#9654;';
      return;
    }
    requestAnimationFrame(tick);
  };
  play.addEventListener('click', () => {
    playing = !playing;
    play.innerHTML = playing ? '&#10074;&#10074;' : '&#9654;';
    if (playing) {
      if (R.time >= tEnd) R.setTime(0);
      last = 0;
      requestAnimationFrame(tick);
    }
  });
}

header();
bandsLegend();
plots();
tables();
pfl();
gridPanel();
iterationPanels();
comparison();
cellPanels();
cameraPanel();
replay3d();
timeControls();
R.setTime(0);
R.ready = true;
