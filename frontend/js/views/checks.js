// View 4, data checks: kinematic consistency (Figs. 6-7: measured vs reconstructed, the fitted
// scale factor K and time delay tau) and input cross-correlation with the recommendation
// (Figs. 9-11: coherence between surfaces, their autospectra, direct vs JIO).
import { get } from '../api.js';
import { fmt, h, table } from '../dom.js';
import { PALETTE, bodeFigure, freqAxis, plot, stackedLayout, bandShape } from '../plots.js';

const NUMBERS = [
  { label: 'K (-)', cell: c => fmt(c.numbers.K, 4), num: true },
  { label: 'CR of K (-)', cell: c => fmt(c.numbers.K_cr, 2), num: true },
  { label: 'Scale error (%)', cell: c => fmt(c.numbers.scale_error_percent, 3), num: true },
  { label: 'τ (ms)', cell: c => fmt(c.numbers.tau_ms, 3), num: true },
  { label: 'CR of τ (ms)', cell: c => fmt(c.numbers.tau_cr_ms, 2), num: true },
  { label: 'Cost J', cell: c => fmt(c.numbers.cost, 3), num: true },
];

export async function render(root, { campaignId, tp }) {
  const q = tp ? `?test_point=${encodeURIComponent(tp)}` : '';
  const ck = await get(`/api/dashboard/campaigns/${campaignId}/checks${q}`);
  const tabs = h('div', { class: 'tabs', role: 'group', 'aria-label': 'Test point' }, ck.test_points.map(t =>
    h('a', { class: `button ${t === ck.test_point ? '' : 'secondary'}`, href: `#/campaign/${campaignId}/checks?tp=${encodeURIComponent(t)}`, 'aria-current': t === ck.test_point ? 'page' : null }, t)));
  const corr = Object.entries(ck.corrections).filter(([, v]) => v && Object.keys(v).length)
    .map(([k, v]) => `${k}: ${Object.entries(v).map(([c, x]) => `${c} ${fmt(x, 4)}`).join(', ')}`);
  root.append(h('h1', { id: 'title-checks' }, `Data checks: ${ck.test_point || '—'}`), tabs,
    h('h2', {}, 'Kinematic consistency'),
    table([{ label: 'Check', cell: c => c.name }, ...NUMBERS, { label: 'Records', cell: c => c.records.join(', ') }],
      ck.summary, { id: 'consistency-table', caption: `Combined over the sweeps of ${ck.test_point}` }),
    h('p', { class: 'muted', id: 'sensor-corrections' }, `Sensor corrections applied downstream: ${corr.length ? corr.join('; ') : 'none'}`),
    h('h3', {}, 'Measured vs reconstructed (first sweep of each excited input)'),
    h('div', { class: 'grid2' }, ck.consistency.map((c, i) => h('div', { class: 'panel' }, h('div', { id: `plot-consistency-${i}`, class: 'plot' })))),
    h('h2', {}, 'Input cross-correlation'),
    // one statement per axis: the method the pipeline used and why (single sweeps below are evidence only)
    Object.keys(ck.methods).length ? h('ul', { id: 'method-choice', class: 'statements' }, Object.entries(ck.methods).map(([a, m]) =>
      h('li', { id: `method-${a}`, dataset: { method: m.method } }, m.statement))) : null,
  );
  const rBoxes = ck.correlation.map((c, i) => {
    const avg = Object.entries(c.average_coherence);
    return h('div', { class: 'panel' },
      h('h3', {}, `${c.record} (${c.axis}, excited ${c.excited_input || '—'}): surfaces ${c.surfaces.join(', ')}`),
      h('p', { class: 'muted', id: `sweep-coherence-${i}` },
        `This sweep alone: max average input coherence ${fmt(c.max_average_coherence, 2)}`,
        avg.length ? ` (${avg.map(([k, v]) => `${k} ${fmt(v, 3)}`).join(', ')})` : '',
        c.reliable === false ? ', not reliable' : '',
        `. Evidence only: the method is chosen per axis on the pooled sweeps (above).`),
      c.coherence.length ? h('div', { id: `plot-correlation-${i}`, class: 'plot' }) : null);
  });
  root.append(rBoxes.length ? h('div', { class: 'grid2' }, rBoxes) : h('p', {}, 'No correlation report.'));

  for (const [i, c] of ck.consistency.entries()) {
    const fig = bodeFigure(c.curves, { band: c.band_radps, unit: c.unit, title: `${c.name} (${c.record}): K = ${fmt(c.numbers.K, 4)}, τ = ${fmt(c.numbers.tau_ms, 3)} ms` });
    await plot(document.getElementById(`plot-consistency-${i}`), fig.data, fig.layout, `consistency-${c.record}-${c.name}`);
  }
  for (const [i, c] of ck.correlation.entries()) {
    if (!c.coherence.length) continue;
    const layout = stackedLayout([{ title: 'Coherence γ² (-)', range: [0, 1.05] }, { title: 'Autospectrum (dB)' }], freqAxis(), { height: 420 });
    layout.shapes = bandShape(c.band_radps);
    layout.legend = { orientation: 'h', x: 0, y: -0.16, yanchor: 'top' };
    layout.margin = { l: 72, r: 12, t: 16, b: 80 };
    const data = [
      ...c.coherence.map((s, k) => ({ type: 'scatter', mode: 'lines', name: s.name, x: s.freq_radps, y: s.y, yaxis: 'y', line: { color: PALETTE[(k + 1) % PALETTE.length] } })),
      ...c.autospectra.map((s, k) => ({ type: 'scatter', mode: 'lines', name: s.name, x: s.freq_radps, y: s.y, yaxis: 'y2', line: { color: PALETTE[(k + 4) % PALETTE.length] } })),
    ];
    await plot(document.getElementById(`plot-correlation-${i}`), data, layout, `correlation-${c.record}`);
  }
}
