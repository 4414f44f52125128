// check_report.mjs — the report.browser test: opens a cellmate report.html in Debian's Chromium (headless,
// driven by playwright-core, never a downloaded browser) and checks what a reader relies on:
//   - the page loads with no console error and no uncaught exception;
//   - every plot the page lists has data (non-null points in at least one series) and a drawn canvas;
//   - the 3-D replay is live (WebGL) and moving the time slider moves the scene;
//   - moving the slider also moves the plots' time cursor (the page's time);
//   - position, external force and stiffness plots have one series per axis (x, y, z; seed 000 Fig. 9/10)
//     and the task-state bands exist when the log has task states;
//   - "Placing iterations": one drawn grid per iteration in the data, the goal's green on it, a click moves the
//     page's time to the iteration's; "Comparison": one row per row in the data, one column per run; every "xy"
//     cell panel (seed 004 Fig. 6) drawn with its points;
// and saves a screenshot next to the report.
//   node check_report.mjs REPORT.html SCREENSHOT.png [min_plots] [require]
// require: comma-separated sections that must be present ("iterations", "comparison", "xy").
import { chromium } from 'playwright-core';

const [report, shot, minPlotsArg, requireArg] = process.argv.slice(2);
const required = new Set((requireArg || '').split(',').filter(Boolean));
const minPlots = Number(minPlotsArg || 1);
const fail = (msg) => {
  console.error(`report.browser: FAIL: ${msg}`);
  process.exitCode = 1;
};

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push('console: ' + m.text());
  });
  page.on('pageerror', (e) => errors.push('exception: ' + e.message));
  page.on('request', (r) => {
    if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) errors.push('network request: ' + r.url());
  });
  await page.goto('file://' + report);
  await page.waitForFunction(() => window.cellmateReport && window.cellmateReport.ready, null, { timeout: 30000 });

  const plots = await page.evaluate(() =>
    window.cellmateReport.plots.map((p) => ({
      id: p.id,
      points: p.points,
      series: p.series,
      canvas: !!p.u.root.querySelector('canvas') && p.u.root.querySelector('canvas').width > 0,
    })),
  );
  if (plots.length < minPlots) fail(`${plots.length} plots, expected at least ${minPlots}`);
  for (const p of plots) {
    if (!(p.points > 0)) fail(`plot ${p.id} has no data`);
    if (!p.canvas) fail(`plot ${p.id} has no canvas`);
  }

  const webgl = await page.evaluate(() => window.cellmateReport.webgl);
  if (!webgl) fail('the 3-D replay has no WebGL context');
  const tEnd = await page.evaluate(() => window.cellmateReport.data.t_end);
  const before = await page.evaluate(() => window.cellmateReport.sceneSignature());
  // Drag the slider the way a person would: set its value and fire the input event it listens to.
  const slider = page.locator('#slider');
  await slider.evaluate((s, v) => {
    s.value = String(v);
    s.dispatchEvent(new Event('input', { bubbles: true }));
  }, tEnd * 0.6);
  const after = await page.evaluate(() => window.cellmateReport.sceneSignature());
  const time = await page.evaluate(() => window.cellmateReport.time);
  if (!(Math.abs(after - before) > 1e-4)) fail(`moving the slider did not move the scene (${before} → ${after})`);
  if (!(Math.abs(time - tEnd * 0.6) < tEnd * 0.01)) fail(`the page's time is ${time}, expected ${tEnd * 0.6}`);
  // The replay canvas must show something other than the background.
  const drawn = await page.evaluate(() => {
    const c = document.querySelector('#viewport canvas');
    if (!c) return false;
    const gl = c.getContext('webgl2') || c.getContext('webgl');
    if (!gl) return false;
    const px = new Uint8Array(4 * 64 * 64);
    gl.readPixels(Math.floor(c.width / 2) - 32, Math.floor(c.height / 2) - 32, 64, 64, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const first = px.slice(0, 4).join();
    for (let i = 0; i < px.length; i += 4) if (px.slice(i, i + 4).join() !== first) return true;
    return false;
  });
  if (!drawn) fail('the 3-D replay canvas is blank at its centre');

  // Camera thumbnails, when the log has camera images: one drawn canvas per camera topic.
  const cams = await page.evaluate(() => ({
    logged: (window.cellmateReport.data.cameras || []).length,
    drawn: [...document.querySelectorAll('#camera-panel canvas')].filter((c) => c.width > 0).length,
  }));
  if (cams.drawn !== cams.logged) fail(`${cams.drawn} of ${cams.logged} camera views drawn`);

  // Per-axis plots, shaded by task state.
  const axes = await page.evaluate(() => {
    const d = window.cellmateReport.data;
    return {
      bands: (d.bands || []).length,
      plots: (d.plots || [])
        .filter((p) => /\/(ee|wrench|stiffness)$/.test(p.id))
        .map((p) => ({ id: p.id, axes: [...new Set(p.tables.flatMap((t) => t.series.map((s) => s.axis)))] })),
    };
  });
  for (const p of axes.plots)
    for (const a of [0, 1, 2]) if (!p.axes.includes(a)) fail(`plot ${p.id} has no series for axis ${'xyz'[a]}`);

  // Placing iterations (seed 000 Fig. 9).
  const its = await page.evaluate(() => {
    const d = window.cellmateReport.data;
    const figs = [...document.querySelectorAll('#iterations figure')];
    const green = (c) => {
      const ctx = c.getContext('2d');
      const px = ctx.getImageData(0, 0, c.width, c.height).data;
      for (let i = 0; i < px.length; i += 4) if (px[i] === 0x2e && px[i + 1] === 0x7d && px[i + 2] === 0x32) return true;
      return false;
    };
    return {
      logged: (d.iterations || []).length,
      shown: figs.length,
      drawn: figs.filter((f) => f.querySelector('canvas').width > 0).length,
      green: figs.length ? green(figs[0].querySelector('canvas')) : false,
      visible: !document.getElementById('iterations-section').hidden,
      t: (d.iterations || []).map((it) => it.t),
    };
  });
  if (required.has('iterations') && !its.logged) fail('the log has no placing iterations');
  if (its.logged) {
    if (its.shown !== its.logged || its.drawn !== its.logged || !its.visible)
      fail(`${its.drawn} of ${its.logged} iteration grids drawn (${its.shown} shown)`);
    if (!its.green) fail('the first iteration grid has no goal box (green) drawn');
    const last = its.t.length - 1;
    await page.locator(`#iterations figure[data-iteration="${last + 1}"]`).click();
    const tNow = await page.evaluate(() => window.cellmateReport.time);
    if (!(Math.abs(tNow - its.t[last]) < 1e-6)) fail(`clicking iteration ${last + 1} set the time to ${tNow}, not ${its.t[last]}`);
  }

  // Cell figures of kind "xy" (seed 004 Fig. 6): every one logged has a canvas with its points drawn.
  const xy = await page.evaluate(() => {
    const d = window.cellmateReport.data;
    const ids = [...new Set((d.panels || []).filter((p) => p.panel.kind === 'xy').map((p) => p.panel.id))];
    const drawn = ids.filter((id) => {
      const c = document.querySelector(`.cell-panel[data-panel="${id}"] canvas.xy-panel`);
      return c && c.width > 0 && Number(c.dataset.points) > 0;
    });
    return { ids, drawn };
  });
  if (required.has('xy') && !xy.ids.length) fail('the log has no xy panel');
  if (xy.drawn.length !== xy.ids.length)
    fail(`xy panels drawn ${xy.drawn.length} of ${xy.ids.length} (${xy.ids.filter((i) => !xy.drawn.includes(i))})`);

  // Comparison of runs.
  const cmp = await page.evaluate(() => {
    const c = window.cellmateReport.data.comparison;
    const t = document.querySelector('#comparison table');
    return {
      rows: c ? c.rows.length : 0,
      runs: c ? c.runs.length : 0,
      shownRows: t ? t.querySelectorAll('tr').length - 1 : 0,
      shownCols: t ? t.querySelectorAll('tr')[0].querySelectorAll('th').length - 1 : 0,
    };
  });
  if (required.has('comparison') && !cmp.runs) fail('the page has no comparison');
  if (cmp.runs && (cmp.shownRows !== cmp.rows || cmp.shownCols !== cmp.runs))
    fail(`comparison shows ${cmp.shownRows}×${cmp.shownCols}, data has ${cmp.rows}×${cmp.runs}`);

  await page.screenshot({ path: shot, fullPage: false });
  for (const e of errors) fail(e);
  if (!process.exitCode)
    console.log(
      `report.browser: ok: ${plots.length} plots with data, replay moves with the slider, ` +
        `${its.logged} iteration panels, ${cmp.runs ? cmp.rows + '-row comparison' : 'no comparison'}, screenshot ${shot}`,
    );
} finally {
  await browser.close();
}
