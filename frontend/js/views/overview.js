// View 1, campaign overview: envelope map (altitude vs Mach, paper Fig. 5) with the test points
// coloured by review status, the trim shots and validation doublets, and the airspeed range the
// data covers; records, point models and jobs per test point.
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
  run.addEventListener('click', () => runPipeline(campaignId, run, msg, navigate, false));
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
  data.push(...conditionTraces(ov));
  const env = ov.flight_envelope || { mach_high: [], alt_ft: [] };
  const machs = [...ov.test_points.map(p => p.mach), ...ov.conditions.flatMap(c => c.mach), ...env.mach_high].filter(Number.isFinite);
  const alts = [...ov.test_points.map(p => p.alt_ft), ...ov.conditions.flatMap(c => c.alt_ft), ...env.alt_ft].filter(Number.isFinite);
  const span = (v, pad, step) => [Math.floor((Math.min(...v) - pad) / step) * step, Math.ceil((Math.max(...v) + pad) / step) * step];
  await plot(document.getElementById('plot-envelope'), data, {
    height: 380,
    xaxis: { title: 'Mach number (-)', range: machs.length ? [0, span(machs, 0.1, 0.1)[1]] : undefined },
    yaxis: { title: 'Pressure altitude (ft)', range: alts.length ? [0, span(alts, 10000, 5000)[1]] : undefined },
    annotations: [{ xref: 'paper', yref: 'paper', x: 1, y: -0.16, showarrow: false, xanchor: 'right', font: { size: 11, color: '#5a6470' },
      text: 'marker shape = loading: ' + loadings.map((l, i) => `${l} ${['●', '■', '◆', '▲'][i % 4]}`).join(', ') }],
    legend: { orientation: 'v', x: 1.02, y: 1, xanchor: 'left' },
    margin: { l: 72, r: 230, t: 20, b: 60 },
  }, `envelope-campaign-${campaignId}`);
}

// Trim shots and validation doublets at their condition, the aircraft's flight envelope when the
// manifest gives one, and the constant-KIAS lines of the slowest and fastest condition flown (the
// range the stitched tables cover).
const CONDITION_STYLE = { 'trim shot': { symbol: 'triangle-down', color: '#17becf' }, 'validation doublet': { symbol: 'star', color: '#9467bd' } };
export function conditionTraces(ov) {
  const out = ov.conditions.map(c => ({ type: 'scatter', mode: 'markers', name: `${c.kind}s`, x: c.mach, y: c.alt_ft, text: c.records,
    hovertemplate: '%{text}<br>Mach %{x:.3f}<br>%{y:.0f} ft<extra>' + c.kind + '</extra>',
    marker: { size: 11, color: (CONDITION_STYLE[c.kind] || {}).color, symbol: (CONDITION_STYLE[c.kind] || {}).symbol, line: { width: 1, color: '#333' } } }));
  const e = ov.flight_envelope;
  if (e) {  // the aircraft's envelope of the manifest (Fig. 5's outline), and its ground level
    const l = e.limits;
    out.unshift({ type: 'scatter', mode: 'lines', name: `flight envelope (${l.kcas_max} KCAS / Mach ${l.mach_max}, ${l.ceiling_ft.toLocaleString('en-US')} ft)`,
      x: [...e.mach_low, ...[...e.mach_high].reverse(), e.mach_low[0]], y: [...e.alt_ft, ...[...e.alt_ft].reverse(), e.alt_ft[0]],
      line: { color: '#222', width: 2 }, hoverinfo: 'skip' });
    if (l.ground_ft) {
      out.push({ type: 'scatter', mode: 'lines', name: `ground level (${l.ground_ft.toLocaleString('en-US')} ft)`, x: [0, 1.2], y: [l.ground_ft, l.ground_ft],
        line: { color: '#8c564b', width: 1, dash: 'dot' }, hoverinfo: 'skip' });
    }
  }
  const b = ov.boundary;
  if (b) {
    out.unshift({ type: 'scatter', mode: 'lines', name: `airspeed range covered (${fmt(b.kias[0], 3)}-${fmt(b.kias[1], 3)} KIAS)`,
      x: [...b.mach_low, ...[...b.mach_high].reverse(), b.mach_low[0]], y: [...b.alt_ft, ...[...b.alt_ft].reverse(), b.alt_ft[0]],
      fill: 'toself', fillcolor: 'rgba(31, 119, 180, 0.06)', line: { color: '#1f77b4', width: 1.2, dash: 'dash' }, hoverinfo: 'skip' });
  }
  return out;
}

// "Run the pipeline again": the service answers an unchanged campaign with the job that already
// has its results (reused); say so, link it, and offer to compute again anyway (force).
async function runPipeline(campaignId, run, msg, navigate, force) {
  run.disabled = true;
  try {
    const job = await post('/api/jobs', { kind: 'pipeline', campaign_id: campaignId, force });
    if (job.reused && job.status === 'succeeded') {
      const again = h('button', { id: 'force-pipeline', class: 'secondary' }, 'Run it again anyway');
      again.addEventListener('click', () => runPipeline(campaignId, again, msg, navigate, true));
      msg.replaceChildren(h('div', { class: 'notice', role: 'status', id: 'pipeline-reused' },
        `Nothing changed since job #${job.id} (finished ${new Date(job.finished_at).toLocaleString()}): its results were reused, nothing was computed. `,
        h('a', { href: `#/campaign/${campaignId}/jobs/${job.id}` }, `Open job #${job.id}`), ' ', again));
      run.disabled = false;
      return;
    }
    navigate(`#/campaign/${campaignId}/jobs/${job.id}`);
  } catch (err) { msg.replaceChildren(problemBox(err, 'Could not queue the pipeline')); run.disabled = false; }
}
