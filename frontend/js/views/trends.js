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

// How a point model's value is drawn (the service sends the groups, in legend order): identified
// with its Cramér-Rao bound, fixed/constrained (no bound of its own), other loading (not
// baselined), rejected in review (crossed out, never read as data).
const POINT_STYLE = {
  identified: { marker: { color: COLORS.model, size: 8, symbol: 'circle' }, bars: true },
  fixed: { marker: { color: COLORS.model, size: 9, symbol: 'diamond-open', line: { width: 2 } }, bars: false },
  other_loading: { marker: { color: COLORS.light, size: 8, symbol: 'triangle-up' }, bars: true },
  rejected: { marker: { color: COLORS.rejected, size: 11, symbol: 'x-thin-open', line: { width: 2, color: COLORS.rejected } }, bars: false },
};

function pointTrace(g) {
  const st = POINT_STYLE[g.key] || POINT_STYLE.identified;
  return { type: 'scatter', mode: 'markers', name: g.name, x: g.kias, y: g.values,
    text: g.test_points.map((t, k) => `${t} (${g.loading[k]}, ${g.status[k]})`), hovertemplate: '%{text}<br>%{x:.0f} KIAS<br>%{y:.4g}',
    error_y: st.bars ? { type: 'data', array: g.cr, visible: true, color: st.marker.color } : undefined, marker: st.marker };
}

// Figs. 29-30: one colour per mode, each root labelled with its airspeed (KIAS), the mode named
// in the legend and next to its fastest root.
const MODE_COLORS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b'];
export function eigenFigure(modes, axis) {
  const data = modes.map((m, k) => ({ type: 'scatter', mode: 'markers+text', name: m.mode, x: m.re, y: m.im, text: m.text,
    textposition: 'top right', textfont: { size: 9, color: MODE_COLORS[k % MODE_COLORS.length] },
    customdata: m.kias, hovertemplate: `${m.mode}<br>%{customdata:.0f} KIAS<br>%{x:.4g} ± %{y:.4g}j<extra></extra>`,
    marker: { color: MODE_COLORS[k % MODE_COLORS.length], size: 8, symbol: 'x' } }));
  const annotations = modes.map((m, k) => {
    let j = 0;
    m.kias.forEach((v, i) => { if (v > m.kias[j] || (v === m.kias[j] && m.im[i] > m.im[j])) j = i; });
    return { x: m.re[j], y: m.im[j], text: `<b>${m.mode}</b>`, showarrow: true, arrowhead: 0, ax: -30, ay: -22,
      font: { size: 11, color: MODE_COLORS[k % MODE_COLORS.length] }, name: `mode-${m.mode}` };
  });
  return { data, layout: {
    height: 400, title: { text: `${axis} eigenvalues over airspeed (stitched model; labels: KIAS)`, font: { size: 13 }, x: 0.01 },
    xaxis: { title: 'Real part (1/s)', zeroline: true }, yaxis: { title: 'Imaginary part (rad/s)', zeroline: true },
    legend: { orientation: 'v', x: 1.02, y: 1, xanchor: 'left' }, margin: { l: 72, r: 130, t: 34, b: 48 }, annotations } };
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
  // a campaign of one test point or one axis has point models but no stitched model: say why,
  // draw the point models, and leave out the stitched model's own plots
  const status = tr.stitch_status || { status: 'built' };
  const stitched = status.status === 'built';
  const none = what => h('p', { class: 'muted' }, `No ${what}: there is no stitched model.`);
  root.append(
    h('h1', { id: 'title-trends' }, 'Envelope trends'),
    h('p', { class: tr.source.kind === 'approved' ? 'success' : 'notice', id: 'trend-source' }, tr.source.note),
    stitched ? null : h('p', { class: 'notice', id: 'stitch-status', role: 'status' },
      h('strong', {}, status.status === 'not_stitched' ? 'Not stitched: ' : 'No stitched model: '), status.reason || 'no reason given',
      '. The point models are drawn on their own.'),
    stitched ? h('p', { class: 'muted' }, `Reference loading ${tr.reference_loading}, ${fmt(tr.ref_alt_ft)} ft. ${tr.interpolation || ''}`) : null,
    h('h2', {}, 'Derivatives over airspeed'), picker,
    h('div', { class: 'grid2' }, tr.derivatives.map((p, i) => h('div', { class: 'panel' }, h('div', { id: `plot-derivative-${i}`, class: 'plot' })))),
    h('h2', {}, 'Eigenvalues over airspeed'),
    stitched ? h('div', { class: 'grid2' }, ['longitudinal', 'lateral'].map(a => h('div', { class: 'panel' }, h('div', { id: `plot-eigen-${a}`, class: 'plot' })))) : none('eigenvalues over airspeed'),
    h('h2', {}, 'Frequency responses over airspeed'),
    stitched ? h('div', { class: 'grid2' }, tr.responses_over_airspeed.map((r, i) => h('div', { class: 'panel' }, h('div', { id: `plot-airspeed-response-${i}`, class: 'plot' })))) : none('responses over airspeed'),
    h('h2', {}, 'Nondimensional pitch derivatives over Mach'),
    stitched ? h('div', { class: 'panel' }, h('div', { id: 'plot-cm-mach', class: 'plot' })) : none('nondimensional derivatives over Mach'),
  );

  for (const [i, p] of tr.derivatives.entries()) {
    const data = [
      ...(stitched ? [
        { type: 'scatter', mode: 'lines', name: 'stitched model', x: p.curve.kias, y: p.curve.values, line: line('stitched') },
        { type: 'scatter', mode: 'markers', name: 'stitched anchors', x: p.anchors.kias, y: p.anchors.values, text: p.anchors.names, marker: { color: COLORS.stitched, size: 9, symbol: 'square-open' } },
      ] : []),
      ...p.point_models.map(g => pointTrace(g)),
    ];
    await plot(document.getElementById(`plot-derivative-${i}`), data, {
      height: 320, title: { text: p.name, font: { size: 13 }, x: 0.01 },
      xaxis: { title: 'Indicated airspeed (kt)' }, yaxis: { title: `${p.name} (${p.unit})` },
      margin: { l: 80, r: 12, t: 34, b: 96 }, legend: { orientation: 'h', x: 0, y: -0.3, yanchor: 'top' },
    }, `trend-${p.name}`);
  }
  if (!stitched) return;
  for (const axis of ['longitudinal', 'lateral']) {
    const fig = eigenFigure(tr.eigenvalues[axis], axis);
    await plot(document.getElementById(`plot-eigen-${axis}`), fig.data, fig.layout, `eigenvalues-${axis}`);
  }
  for (const [i, r] of tr.responses_over_airspeed.entries()) {
    const curves = r.curves.map((c, k) => ({ ...c, line: { color: ramp(k, r.curves.length), width: 1.6 } }));
    const fig = bodeFigure(curves, { title: `${r.pair} over airspeed (stitched model)`, coherence: false, unit: r.unit });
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
