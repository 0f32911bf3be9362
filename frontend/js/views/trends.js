// View 7, envelope trends: derivatives vs airspeed with the point models (error bars from their
// Cramér-Rao bounds) and the stitched curves (Figs. 22-23), eigenvalue map over airspeed
// (Figs. 29-30), frequency responses over airspeed (Figs. 26-28), Cm_alpha and Cm_u vs Mach (Fig. 31).
import { get } from '../api.js';
import { fmt, h } from '../dom.js';
import { COLORS, bodeFigure, line, plot, stackedLayout } from '../plots.js';

// Airspeed colour ramp (slow = light, fast = dark), the same in every trend plot.
export function ramp(i, n) {
  const t = n > 1 ? i / (n - 1) : 1;
  const c0 = [158, 202, 225], c1 = [8, 48, 107];
  return `rgb(${c0.map((a, k) => Math.round(a + t * (c1[k] - a))).join(',')})`;
}

export async function render(root, { campaignId, d }) {
  const tr = await get(`/api/dashboard/campaigns/${campaignId}/trends${d ? `?derivatives=${encodeURIComponent(d)}` : ''}`);
  const shown = tr.derivatives.map(p => p.name);
  const picker = h('details', { class: 'panel', id: 'derivative-picker' }, h('summary', {}, `Derivatives (${shown.length} of ${tr.derivative_names.length} shown)`),
    h('div', { class: 'toolbar' }, tr.derivative_names.map(n => h('label', {}, h('input', { type: 'checkbox', value: n, checked: shown.includes(n) ? true : null }), n))),
    h('button', { id: 'apply-derivatives' }, 'Show selected'));
  picker.querySelector('button').addEventListener('click', () => {
    const sel = [...picker.querySelectorAll('input:checked')].map(i => i.value);
    location.hash = `#/campaign/${campaignId}/trends?d=${encodeURIComponent(sel.join(','))}`;
  });
  root.append(
    h('h1', { id: 'title-trends' }, 'Envelope trends'),
    h('p', { class: tr.source.kind === 'approved' ? 'success' : 'notice', id: 'trend-source' }, tr.source.note),
    h('p', { class: 'muted' }, `Reference loading ${tr.reference_loading}, ${fmt(tr.ref_alt_ft)} ft. ${tr.interpolation || ''}`),
    h('h2', {}, 'Derivatives over airspeed'), picker,
    h('div', { class: 'grid2' }, tr.derivatives.map((p, i) => h('div', { class: 'panel' }, h('div', { id: `plot-derivative-${i}`, class: 'plot' })))),
    h('h2', {}, 'Eigenvalues over airspeed'),
    h('div', { class: 'grid2' }, ['longitudinal', 'lateral'].map(a => h('div', { class: 'panel' }, h('div', { id: `plot-eigen-${a}`, class: 'plot' })))),
    h('h2', {}, 'Frequency responses over airspeed'),
    h('div', { class: 'grid2' }, tr.responses_over_airspeed.map((r, i) => h('div', { class: 'panel' }, h('div', { id: `plot-airspeed-response-${i}`, class: 'plot' })))),
    h('h2', {}, 'Nondimensional pitch derivatives over Mach'),
    h('div', { class: 'panel' }, h('div', { id: 'plot-cm-mach', class: 'plot' })),
  );

  for (const [i, p] of tr.derivatives.entries()) {
    const data = [
      { type: 'scatter', mode: 'lines', name: 'stitched model', x: p.curve.kias, y: p.curve.values, line: line('stitched') },
      { type: 'scatter', mode: 'markers', name: 'stitched anchors', x: p.anchors.kias, y: p.anchors.values, text: p.anchors.names, marker: { color: COLORS.stitched, size: 9, symbol: 'square-open' } },
      { type: 'scatter', mode: 'markers', name: 'point models ± CR bound', x: p.point_models.kias, y: p.point_models.values, text: p.point_models.test_points,
        error_y: { type: 'data', array: p.point_models.cr, visible: true, color: COLORS.model }, marker: { color: COLORS.model, size: 8 } },
    ];
    await plot(document.getElementById(`plot-derivative-${i}`), data, {
      height: 300, title: { text: p.name, font: { size: 13 }, x: 0.01 },
      xaxis: { title: 'Indicated airspeed (kt)' }, yaxis: { title: `${p.name} (${p.unit})` },
      margin: { l: 80, r: 12, t: 34, b: 80 }, legend: { orientation: 'h', x: 0, y: -0.28 },
    }, `trend-${p.name}`);
  }
  for (const axis of ['longitudinal', 'lateral']) {
    const rows = tr.eigenvalues[axis];
    const data = rows.map((r, i) => ({ type: 'scatter', mode: 'markers', name: r.label, x: r.re, y: r.im,
      marker: { color: ramp(i, rows.length), size: 8, symbol: 'x' } }));
    await plot(document.getElementById(`plot-eigen-${axis}`), data, {
      height: 380, title: { text: `${axis} eigenvalues (stitched model)`, font: { size: 13 }, x: 0.01 },
      xaxis: { title: 'Real part (1/s)', zeroline: true }, yaxis: { title: 'Imaginary part (rad/s)', zeroline: true },
      legend: { orientation: 'v', x: 1.01, y: 1 }, margin: { l: 72, r: 110, t: 34, b: 48 },
    }, `eigenvalues-${axis}`);
  }
  for (const [i, r] of tr.responses_over_airspeed.entries()) {
    const curves = r.curves.map((c, k) => ({ ...c, line: { color: ramp(k, r.curves.length), width: 1.6 } }));
    const fig = bodeFigure(curves, { title: `${r.pair} over airspeed (stitched model)`, coherence: false });
    await plot(document.getElementById(`plot-airspeed-response-${i}`), fig.data, fig.layout, `airspeed-${r.pair}`);
  }
  const nd = tr.nondimensional;
  const layout = stackedLayout([{ title: 'Cm_alpha (1/rad)' }, { title: 'Cm_u (-)' }], { title: 'Mach number (-)' }, { height: 420 });
  layout.margin = { l: 80, r: 16, t: 20, b: 48 };
  await plot(document.getElementById('plot-cm-mach'), [
    { type: 'scatter', mode: 'lines+markers', name: 'Cm_alpha', x: nd.mach, y: nd.Cm_alpha, yaxis: 'y', line: line('stitched') },
    { type: 'scatter', mode: 'lines+markers', name: 'Cm_u', x: nd.mach, y: nd.Cm_u, yaxis: 'y2', line: { ...line('stitched'), color: '#9467bd' } },
  ], layout, 'cm-over-mach');
}
