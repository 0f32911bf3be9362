// View 1, campaign overview: envelope map (altitude vs Mach) with test points coloured by review
// status (paper Fig. 5); records, point models and jobs per test point.
import { get, post } from '../api.js';
import { badge, fmt, h, problemBox, table } from '../dom.js';
import { COLORS, plot } from '../plots.js';

const LABEL = { accepted: 'accepted', provisional: 'in review (provisional)', rejected: 'rejected', none: 'no point model' };
const SYMBOLS = ['circle', 'square', 'diamond', 'triangle-up'];  // one per loading

export async function render(root, { campaignId }, { navigate }) {
  const ov = await get(`/api/dashboard/campaigns/${campaignId}/overview`);
  const c = ov.campaign;
  const run = h('button', { id: 'run-pipeline', class: ov.has_results ? 'secondary' : null }, ov.has_results ? 'Run the pipeline again' : 'Run the pipeline');
  const msg = h('div');
  run.addEventListener('click', async () => {
    run.disabled = true;
    try {
      const job = await post('/api/jobs', { kind: 'pipeline', campaign_id: campaignId });
      navigate(`#/campaign/${campaignId}/jobs/${job.id}`);
    } catch (err) { msg.replaceChildren(problemBox(err, 'Could not queue the pipeline')); run.disabled = false; }
  });
  const counts = ov.review_counts;
  root.append(
    h('h1', { id: 'title-overview' }, `${c.name}`),
    h('p', { class: 'muted' }, `${c.aircraft?.name || ''} · ${ov.test_points.length} test points · ${c.n_records} records · point models: `,
      h('span', { id: 'review-counts' }, `${counts.accepted} accepted, ${counts.provisional} provisional, ${counts.rejected} rejected`)),
    h('div', { class: 'toolbar' }, run, h('a', { class: 'button secondary', href: `#/campaign/${campaignId}/upload` }, 'Upload records'),
      h('a', { class: 'button secondary', href: `#/campaign/${campaignId}/review` }, 'Review point models')),
    msg,
    h('div', { class: 'panel' }, h('h2', {}, 'Flight envelope and test points'), h('div', { id: 'plot-envelope', class: 'plot' })),
    h('h2', {}, 'Test points'),
    table([
      { label: 'Test point', cell: p => h('strong', {}, p.id) },
      { label: 'Altitude (ft)', key: 'alt_ft', num: true },
      { label: 'KIAS (kt)', key: 'kias', num: true },
      { label: 'Mach (-)', cell: p => fmt(p.mach, 3), num: true },
      { label: 'Loading', key: 'loading' },
      { label: 'Status', cell: p => h('span', { dataset: { testPoint: p.id }, class: 'point-status' }, badge(p.status)) },
      { label: 'Point models', cell: p => p.point_models.length ? p.point_models.map(m => h('a', {
        href: `#/campaign/${campaignId}/point-model/${m.id}`, class: 'pm-link', dataset: { pointModel: m.id, status: m.status },
        title: `${m.axis} v${m.version}`,
      }, `${m.axis} v${m.version} `, badge(m.status), ' ')) : '—' },
      { label: 'Records', cell: p => p.records.length ? h('a', { href: `#/campaign/${campaignId}/records?tp=${encodeURIComponent(p.id)}` }, `${p.records.length} records`) : '0' },
      { label: 'Jobs', cell: p => p.job_ids.length ? p.job_ids.map(id => h('a', { href: `#/campaign/${campaignId}/jobs/${id}` }, `#${id} `)) : '—' },
    ], ov.test_points, { id: 'test-point-table' }),
  );
  const loadings = [...new Set(ov.test_points.map(p => p.loading))];
  const byId = Object.fromEntries(ov.test_points.map(p => [p.id, p]));
  const seen = new Map();  // points at the same condition (other loading): label below instead of above
  const data = ov.envelope.map(t => ({
    type: 'scatter', mode: 'markers+text', name: LABEL[t.status], x: t.mach, y: t.alt_ft,
    text: t.test_points, customdata: t.test_points.map(id => [byId[id].kias, byId[id].loading]),
    textposition: t.test_points.map((id, i) => {
      const key = `${t.mach[i].toFixed(3)}:${t.alt_ft[i]}`;
      seen.set(key, (seen.get(key) || 0) + 1);
      return seen.get(key) > 1 ? 'bottom center' : 'top center';
    }),
    marker: { size: 14, color: COLORS[t.status], symbol: t.test_points.map(id => SYMBOLS[loadings.indexOf(byId[id].loading) % SYMBOLS.length]), line: { width: 1, color: '#333' } },
    hovertemplate: '%{text}<br>Mach %{x:.3f}<br>%{y:.0f} ft<br>%{customdata[0]} KIAS, %{customdata[1]} loading<extra>' + LABEL[t.status] + '</extra>',
  }));
  const machs = ov.test_points.map(p => p.mach).filter(Number.isFinite);
  const alts = ov.test_points.map(p => p.alt_ft).filter(Number.isFinite);
  const span = (v, pad, step) => [Math.floor((Math.min(...v) - pad) / step) * step, Math.ceil((Math.max(...v) + pad) / step) * step];
  await plot(document.getElementById('plot-envelope'), data, {
    height: 380,
    xaxis: { title: 'Mach number (-)', range: machs.length ? span(machs, 0.05, 0.05) : undefined },
    yaxis: { title: 'Pressure altitude (ft)', range: alts.length ? span(alts, 4000, 5000) : undefined },
    annotations: [{ xref: 'paper', yref: 'paper', x: 1, y: -0.16, showarrow: false, xanchor: 'right', font: { size: 11, color: '#5a6470' },
      text: 'marker shape = loading: ' + loadings.map((l, i) => `${l} ${['●', '■', '◆', '▲'][i % 4]}`).join(', ') }],
    legend: { orientation: 'h', x: 0, y: 1.02, yanchor: 'bottom' },
  }, `envelope-campaign-${campaignId}`);
}
