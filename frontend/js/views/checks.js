// View 4, data checks: kinematic consistency (Figs. 6-7: measured vs reconstructed, the fitted
// scale factor K and time delay tau) and input cross-correlation with the recommendation
// (Figs. 9-11: coherence between surfaces, their autospectra, direct vs JIO).
import { get } from '../api.js';
import { fmt, h, table } from '../dom.js';
import { PALETTE, bodeFigure, plot, stackedLayout, bandShape } from '../plots.js';

export async function render(root, { campaignId, tp }) {
  const q = tp ? `?test_point=${encodeURIComponent(tp)}` : '';
  const ck = await get(`/api/dashboard/campaigns/${campaignId}/checks${q}`);
  const tabs = h('div', { class: 'tabs', role: 'group', 'aria-label': 'Test point' }, ck.test_points.map(t =>
    h('a', { class: `button ${t === ck.test_point ? '' : 'secondary'}`, href: `#/campaign/${campaignId}/checks?tp=${encodeURIComponent(t)}`, 'aria-current': t === ck.test_point ? 'page' : null }, t)));
  root.append(h('h1', { id: 'title-checks' }, `Data checks: ${ck.test_point || '—'}`), tabs,
    h('p', { class: 'muted' }, `Pooled over the sweeps of the test point: ${ck.records.join(', ')}`));

  // consistency
  root.append(h('h2', {}, 'Kinematic consistency'),
    table([
      { label: 'Check', cell: c => c.name },
      { label: 'K (-)', cell: c => fmt(c.numbers.K, 4), num: true },
      { label: 'CR of K (-)', cell: c => fmt(c.numbers.K_cr, 2), num: true },
      { label: 'Scale error (%)', cell: c => fmt(c.numbers.scale_error_percent, 3), num: true },
      { label: 'τ (ms)', cell: c => fmt(c.numbers.tau_ms, 3), num: true },
      { label: 'CR of τ (ms)', cell: c => fmt(c.numbers.tau_cr_ms, 2), num: true },
      { label: 'Cost J', cell: c => fmt(c.numbers.cost, 3), num: true },
      { label: 'Band (rad/s)', cell: c => (c.band_radps ? `${fmt(c.band_radps[0])}–${fmt(c.band_radps[1])}` : '—') },
    ], ck.consistency, { id: 'consistency-table' }),
    h('p', { class: 'muted' }, 'Sensor corrections applied downstream: ', JSON.stringify(ck.corrections)));
  const cBoxes = ck.consistency.map((c, i) => h('div', { class: 'panel' }, h('div', { id: `plot-consistency-${i}`, class: 'plot' })));
  root.append(h('div', { class: 'grid2' }, cBoxes));

  // correlation
  root.append(h('h2', {}, 'Input cross-correlation'));
  const rBoxes = [];
  for (const [i, c] of ck.correlation.entries()) {
    const avg = Object.entries(c.average_coherence);
    rBoxes.push(h('div', { class: 'panel' },
      h('h3', {}, `${c.axis}: surfaces ${c.surfaces.join(', ')}`),
      h('p', { class: c.recommendation === 'direct' ? 'success' : 'notice', id: `recommendation-${c.axis}` },
        h('strong', {}, `Recommendation: ${c.recommendation}`), ` — ${c.reason || ''}`,
        c.reliable === false ? ' (not reliable)' : '',
        avg.length ? ` · average coherence ${avg.map(([k, v]) => `${k} ${fmt(v, 3)}`).join(', ')}` : ''),
      c.coherence.length ? h('div', { id: `plot-correlation-${i}`, class: 'plot' }) : null));
  }
  root.append(rBoxes.length ? h('div', {}, rBoxes) : h('p', {}, 'No correlation report.'));

  for (const [i, c] of ck.consistency.entries()) {
    const fig = bodeFigure(c.curves, { band: c.band_radps, title: `${c.name}: K = ${fmt(c.numbers.K, 4)}, τ = ${fmt(c.numbers.tau_ms, 3)} ms` });
    await plot(document.getElementById(`plot-consistency-${i}`), fig.data, fig.layout, `consistency-${ck.test_point}-${c.name}`);
  }
  for (const [i, c] of ck.correlation.entries()) {
    if (!c.coherence.length) continue;
    const layout = stackedLayout([{ title: 'Coherence γ² (-)', range: [0, 1.05] }, { title: 'Autospectrum (dB)' }], { title: 'Frequency (rad/s)', type: 'log' });
    layout.shapes = bandShape(c.band_radps);
    layout.legend = { orientation: 'v', x: 1.01, y: 1 };
    layout.margin = { l: 72, r: 130, t: 20, b: 48 };
    const data = [
      ...c.coherence.map((s, k) => ({ type: 'scatter', mode: 'lines', name: s.name, x: s.freq_radps, y: s.y, yaxis: 'y', line: { color: PALETTE[(k + 1) % PALETTE.length] } })),
      ...c.autospectra.map((s, k) => ({ type: 'scatter', mode: 'lines', name: s.name, x: s.freq_radps, y: s.y, yaxis: 'y2', line: { color: PALETTE[(k + 4) % PALETTE.length] } })),
    ];
    await plot(document.getElementById(`plot-correlation-${i}`), data, layout, `correlation-${ck.test_point}-${c.axis}`);
  }
}
