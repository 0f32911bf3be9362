// View 5, frequency responses: magnitude, phase and coherence stacked on a shared log frequency
// axis; windows vs composite (Fig. 12), direct vs JIO (Fig. 13), data vs model fit with the fit
// band shaded (Fig. 16).
import { get } from '../api.js';
import { badge, fmt, h } from '../dom.js';
import { bodeFigure, plot } from '../plots.js';

export async function render(root, { campaignId, tp, axis }) {
  const params = new URLSearchParams();
  if (tp) params.set('test_point', tp);
  if (axis) params.set('axis', axis);
  const fr = await get(`/api/dashboard/campaigns/${campaignId}/frequency-responses?${params}`);
  const link = (t, a) => `#/campaign/${campaignId}/responses?tp=${encodeURIComponent(t)}&axis=${encodeURIComponent(a)}`;
  root.append(
    h('h1', { id: 'title-responses' }, `Frequency responses: ${fr.test_point || '—'} ${fr.axis || ''}`),
    h('div', { class: 'tabs', role: 'group', 'aria-label': 'Test point' }, fr.test_points.map(t =>
      h('a', { class: `button ${t === fr.test_point ? '' : 'secondary'}`, href: link(t, fr.axis), 'aria-current': t === fr.test_point ? 'page' : null }, t))),
    h('div', { class: 'tabs', role: 'group', 'aria-label': 'Axis' }, fr.axes.map(a =>
      h('a', { class: `button ${a === fr.axis ? '' : 'secondary'}`, href: link(fr.test_point, a), 'aria-current': a === fr.axis ? 'page' : null }, a))),
    h('p', {}, h('strong', { id: 'fr-method', dataset: { method: fr.method || '' } }, fr.statement || 'No method recorded.'), ` Surfaces ${fr.surfaces.join(', ')}; references ${fr.references.join(', ') || 'none'}; records ${fr.records.join(', ')}.`,
      fr.point_model ? [' Point model ', h('a', { href: `#/campaign/${campaignId}/point-model/${fr.point_model.id}` }, `v${fr.point_model.version}`), ' ', badge(fr.point_model.status)] : ''),
  );
  if (fr.figure_error) root.append(h('div', { class: 'notice' }, `Figure data not available: ${fr.figure_error}`));
  const figs = [];
  if (fr.windows_vs_composite.length) figs.push(['plot-windows', `${fr.figure_pair}: single windows vs composite`, fr.windows_vs_composite, null, fr.figure_unit]);
  if (fr.direct_vs_chosen.length) figs.push(['plot-direct-jio', `${fr.figure_pair}: direct vs ${fr.method}`, fr.direct_vs_chosen, null, fr.figure_unit]);
  fr.responses.forEach((r, i) => figs.push([`plot-fit-${i}`, `${r.label}${r.cost != null ? `: J = ${fmt(r.cost, 4)}` : ''}`, r.curves, r.band_radps, r.unit]));
  root.append(h('div', { class: 'grid2' }, figs.map(([id]) => h('div', { class: 'panel' }, h('div', { id, class: 'plot' })))));
  for (const [id, title, curves, band, unit] of figs) {
    const fig = bodeFigure(curves, { band, title, unit });
    await plot(document.getElementById(id), fig.data, fig.layout, `${fr.test_point}-${fr.axis}-${id}`);
  }
}
