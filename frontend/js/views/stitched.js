// View 8, stitched model: trim tables over airspeed with the trim data (Fig. 24), loading
// extrapolation (Figs. 32-33), validation doublets (Fig. 25), and the export buttons, disabled
// with the reason until a stitched model has been built from approved point models. A build
// the accepted point models cannot support is refused with the reason (kept after a reload:
// the view asks the service each time); table cells bridged over a rejected axis are listed.
import { ApiError, get, request } from '../api.js';
import { fmt, h, problemBox, table } from '../dom.js';
import { COLORS, bodeFigure, line, plot, stackedLayout, yref } from '../plots.js';
import { ramp } from './trends.js';

let timer = null;
export function cleanup() { clearTimeout(timer); timer = null; }

const TRIM_TITLES = { alpha_deg: 'alpha (deg)', theta_deg: 'theta (deg)', de_deg: 'de (deg)', df_deg: 'df (deg)', thrust_lbf: 'thrust (lbf)',
  da_deg: 'da (deg)', dh_deg: 'dh (deg)', dr_deg: 'dr (deg)' };

export async function render(root, { campaignId }, { navigate }) {
  const sv = await get(`/api/dashboard/campaigns/${campaignId}/stitched`);
  const ex = sv.export;
  const msg = h('div', { id: 'stitch-message', 'aria-live': 'polite' });
  const reasonId = 'export-reason';
  const buttons = ex.formats.map(f => (ex.enabled
    ? h('a', { class: 'button', id: `export-${f}`, href: `/api/stitched-models/${ex.stitched_model_id}/export?format=${f}`, download: '' }, `Export ${f.toUpperCase()}`)
    : h('button', { id: `export-${f}`, disabled: true, 'aria-describedby': reasonId, title: ex.reason }, `Export ${f.toUpperCase()}`)));
  const refusal = sv.refusal;
  const blocked = !sv.accepted_point_model_ids.length || (refusal && refusal.job_id == null);
  const build = h('button', { id: 'build-stitched', class: ex.enabled ? 'secondary' : null, disabled: blocked ? true : null },
    ex.enabled ? 'Rebuild from the accepted point models' : 'Build from the accepted point models');
  build.addEventListener('click', async () => {
    build.disabled = true;
    try {
      const { body: job } = await request('/api/stitched-models', { method: 'POST', json: { campaign_id: campaignId } });
      const poll = async () => {
        const j = await get(`/api/jobs/${job.id}`);
        msg.replaceChildren(h('p', {}, `Stitch job #${j.id}: ${j.stage || j.status} `, h('progress', { max: 1, value: j.progress })));
        if (j.status === 'succeeded') { navigate(`#/campaign/${campaignId}/stitched`); return; }
        if (['failed', 'cancelled'].includes(j.status)) {
          const why = j.error?.problems?.[0]?.message || j.error?.detail || '';
          msg.replaceChildren(h('div', { class: 'problem', role: 'alert', id: 'stitch-refusal' }, `Stitch job #${j.id} ${j.status}: ${why} `, h('a', { href: `#/campaign/${campaignId}/jobs/${j.id}` }, 'log')));
          build.disabled = false;
          return;
        }
        timer = setTimeout(poll, 500);
      };
      poll();
    } catch (err) {
      build.disabled = false;
      if (err instanceof ApiError) msg.replaceChildren(problemBox(err, 'Cannot build')); else throw err;
    }
  });
  const c = sv.review_counts;
  if (refusal) {
    msg.replaceChildren(h('div', { class: 'problem', role: 'alert', id: 'stitch-refusal' },
      h('strong', {}, refusal.job_id != null ? `Stitch job #${refusal.job_id} refused: ` : 'Cannot build: '), refusal.detail, ' ',
      refusal.job_id != null ? h('a', { href: `#/campaign/${campaignId}/jobs/${refusal.job_id}` }, 'log') : null));
  }
  const reg = sv.checks?.regression;
  const bridged = sv.bridged_cells || [];
  const cellText = cell => (cell.status === 'anchor' ? `anchor (${cell.point_model})`
    : cell.status === 'interpolated' ? `interpolated between ${cell.between.join(' and ')}` : `extrapolated-held from ${cell.held_from}`);
  root.append(
    h('h1', { id: 'title-stitched' }, 'Stitched model'),
    h('p', { class: sv.source.kind === 'approved' ? 'success' : 'notice', id: 'stitched-source' }, sv.source.note),
    h('div', { class: 'panel', id: 'export-panel' }, h('h2', {}, 'Export'),
      h('p', {}, `Point models: ${c.accepted} accepted, ${c.provisional} provisional, ${c.rejected} rejected of ${c.total}.`),
      h('div', { class: 'toolbar' }, buttons, build),
      ex.enabled ? h('p', { class: 'muted', id: reasonId }, `Exports stitched model ${ex.stitched_model_id} with its provenance (which point models, who approved them, when, software version, input hashes).`)
        : h('p', { class: 'notice', id: reasonId }, `Export disabled: ${ex.reason}`),
      msg),
    h('p', { class: 'muted' }, `Reference loading ${sv.reference_loading}, ${fmt(sv.ref_alt_ft)} ft. ${sv.interpolation || ''}`),
    bridged.length ? table([
      { label: 'Breakpoint', cell: r => r.test_point }, { label: 'Airspeed (ft/s TAS)', cell: r => fmt(r.vtas_ftps), num: true },
      { label: 'Longitudinal cells', cell: r => cellText(r.longitudinal) }, { label: 'Lateral cells', cell: r => cellText(r.lateral) },
    ], bridged, { id: 'bridged-cells', caption: 'Table cells bridged from the accepted anchors of their axis (a rejected or missing point model is never read as zero)' }) : null,
    reg ? h('p', { id: 'regression-flag', class: reg.flagged?.length ? 'problem' : (reg.available ? 'muted' : 'notice') },
      `Regression check: ${reg.note}.`) : null,
    h('h2', {}, 'Trim tables over airspeed'), h('div', { class: 'panel' }, h('div', { id: 'plot-trim', class: 'plot' })),
    h('h2', {}, `Loading extrapolation (${sv.loading.light} to ${sv.loading.heavy} at ${fmt(sv.loading.kias)} KIAS)`),
    h('div', { class: 'grid2' }, sv.loading.pairs.map((p, i) => h('div', { class: 'panel' }, h('div', { id: `plot-loading-${i}`, class: 'plot' })))),
    h('h2', {}, 'Validation doublets'),
    table([
      { label: 'Record', cell: v => v.record }, { label: 'Axis', cell: v => v.axis }, { label: 'Loading', cell: v => v.loading },
      { label: 'KIAS (kt)', cell: v => fmt(v.kias), num: true }, { label: 'Altitude (ft)', cell: v => fmt(v.alt_ft), num: true },
      { label: 'J_rms', cell: v => fmt(v.jrms, 3), num: true, cls: v => (v.jrms > sv.guidelines.jrms || reg?.records?.[v.record]?.flag ? 'flag-bad' : null) },
      { label: 'All-anchor J_rms', cell: v => fmt(reg?.records?.[v.record]?.baseline_jrms, 3), num: true },
    ], sv.validation, { id: 'validation-table', caption: `J_rms of the stitched model against each validation record (guideline ≤ ${sv.guidelines.jrms})` }),
    h('div', { class: 'grid2' }, sv.validation.map((v, i) => h('div', { class: 'panel' }, h('div', { id: `plot-validation-${i}`, class: 'plot' })))),
  );

  if (sv.trim.length) {
    const layout = stackedLayout(sv.trim.map(p => ({ title: TRIM_TITLES[p.name] || `${p.name} (${p.unit})` })), { title: 'Indicated airspeed (kt)' }, { gap: 0.03, height: 150 * sv.trim.length + 100 });
    layout.legend = { orientation: 'h', x: 0, y: 1.0, yanchor: 'bottom' };
    layout.margin = { l: 80, r: 16, t: 40, b: 48 };
    const data = sv.trim.flatMap((p, k) => [
      { type: 'scatter', mode: 'lines', name: 'stitched trim table', legendgroup: 'table', showlegend: k === 0, x: p.curve.kias, y: p.curve.values, yaxis: yref(k), line: line('stitched') },
      { type: 'scatter', mode: 'markers', name: 'trim data (flight)', legendgroup: 'points', showlegend: k === 0, x: p.points.kias, y: p.points.values, text: p.points.labels, yaxis: yref(k), marker: { color: COLORS.data, size: 8 } },
      { type: 'scatter', mode: 'markers', name: 'repurposed LSS grid', legendgroup: 'lss', showlegend: k === 0, x: p.level_reference.kias, y: p.level_reference.values, yaxis: yref(k), marker: { color: COLORS.model, size: 7, symbol: 'diamond-open' } },
    ]);
    await plot(document.getElementById('plot-trim'), data, layout, 'trim-tables');
  }
  for (const [i, p] of sv.loading.pairs.entries()) {
    const curves = p.curves.map((cv, k) => ({ ...cv, line: { color: ramp(k, p.curves.length), width: 1.6 } }));
    const fig = bodeFigure(curves, { title: `${p.pair} over weight (stitched model)`, coherence: false });
    await plot(document.getElementById(`plot-loading-${i}`), fig.data, fig.layout, `loading-${p.pair}`);
  }
  for (const [i, v] of sv.validation.entries()) {
    const layout = stackedLayout(v.outputs.map(o => ({ title: `${o.channel} (${o.unit})` })), { title: 'Time (s)' }, { gap: 0.03, height: 95 * v.outputs.length + 110 });
    layout.title = { text: `${v.record}: J_rms = ${fmt(v.jrms, 3)}`, font: { size: 13 }, x: 0.01 };
    layout.margin = { l: 72, r: 12, t: 56, b: 48 };
    layout.legend = { orientation: 'h', x: 0.5, y: 1.0, yanchor: 'bottom' };
    const data = v.outputs.flatMap((o, k) => [
      { type: 'scatter', mode: 'lines', name: 'flight data', legendgroup: 'data', showlegend: k === 0, x: v.time_s, y: o.measured, yaxis: yref(k), line: line('data') },
      { type: 'scatter', mode: 'lines', name: 'stitched model', legendgroup: 'stitched', showlegend: k === 0, x: v.time_s, y: o.model, yaxis: yref(k), line: line('stitched') },
    ]);
    await plot(document.getElementById(`plot-validation-${i}`), data, layout, `validation-${v.record}`);
  }
}
