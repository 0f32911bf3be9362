// View 8, stitched model: trim tables over airspeed with the trim data, the LSS data and the
// repurposed LSS grid (Figs. 19, 24), the level-speed sweeps (Figs. 14-15), the loading table
// (Table 4), heavy vs light and the scaled stitched model (Figs. 20-21), loading extrapolation with
// the point models (Figs. 32-33), validation doublets with their inputs (Fig. 25), and the export
// buttons, disabled with the reason until a stitched model has been built from approved point models.
// A build the accepted point models cannot support is refused with the reason (kept after a
// reload: the view asks the service each time); table cells bridged over a rejected axis are listed.
import { ApiError, get, request } from '../api.js';
import { fmt, h, problemBox, table } from '../dom.js';
import { COLORS, bodeFigure, line, plot, stackedLayout, timeFigure, topTitleAndLegend, yref } from '../plots.js';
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
    sv.stitch_status && sv.stitch_status.status !== 'built' && sv.source.kind !== 'approved'
      ? h('p', { class: 'notice', id: 'stitch-status', role: 'status' },
        h('strong', {}, sv.stitch_status.status === 'not_stitched' ? 'Not stitched: ' : 'No stitched model: '), sv.stitch_status.reason || 'no reason given')
      : null,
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
    lssSection(sv),
    loadingSection(sv),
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

  const firstLss = sv.trim.findIndex(p => p.lss.kias.length);
  if (sv.trim.length) {
    const layout = stackedLayout(sv.trim.map(p => ({ title: TRIM_TITLES[p.name] || `${p.name} (${p.unit})` })), { title: 'Indicated airspeed (kt)' }, { gap: 0.03, height: 150 * sv.trim.length + 100 });
    layout.legend = { orientation: 'h', x: 0, y: 1.0, yanchor: 'bottom' };
    layout.margin = { l: 80, r: 16, t: 40, b: 48 };
    const data = sv.trim.flatMap((p, k) => [
      { type: 'scatter', mode: 'lines', name: 'stitched trim table', legendgroup: 'table', showlegend: k === 0, x: p.curve.kias, y: p.curve.values, yaxis: yref(k), line: line('stitched') },
      { type: 'scatter', mode: 'markers', name: 'trim data (flight)', legendgroup: 'points', showlegend: k === 0, x: p.points.kias, y: p.points.values, text: p.points.labels, yaxis: yref(k), marker: { color: COLORS.data, size: 8 } },
      { type: 'scatter', mode: 'markers', name: 'repurposed LSS grid', legendgroup: 'lss', showlegend: k === 0, x: p.level_reference.kias, y: p.level_reference.values, yaxis: yref(k), marker: { color: COLORS.model, size: 7, symbol: 'diamond-open' } },
      ...(p.lss.kias.length ? [{ type: 'scatter', mode: 'markers', name: 'LSS data (flight)', legendgroup: 'lssdata', showlegend: k === firstLss, x: p.lss.kias, y: p.lss.values, text: p.lss.labels, yaxis: yref(k), marker: { color: COLORS.light, size: 7, symbol: 'triangle-up-open' } }] : []),
    ]);
    await plot(document.getElementById('plot-trim'), data, layout, 'trim-tables');
  }
  await drawLss(sv);
  await drawBaselining(sv);
  for (const [i, p] of sv.loading.pairs.entries()) {
    const weights = p.curves.filter(cv => cv.kind === 'trend').length;
    const curves = p.curves.map((cv, k) => (cv.kind === 'trend' ? { ...cv, line: { color: ramp(k, weights), width: 1.6 } } : cv));
    const fig = bodeFigure(curves, { title: `${p.pair} over weight (stitched model) and the identified point models`, coherence: false, unit: p.unit });
    await plot(document.getElementById(`plot-loading-${i}`), fig.data, fig.layout, `loading-${p.pair}`);
  }
  for (const [i, v] of sv.validation.entries()) {
    const outputs = v.outputs.map(o => ({ label: o.channel, unit: o.unit, traces: [
      { name: 'flight data', kind: 'data', y: o.measured }, { name: 'stitched model', kind: 'stitched', y: o.model }] }));
    const inputs = (v.inputs || []).map(u => ({ label: u.channel, unit: u.unit, traces: [{ name: 'measured input', kind: 'input', y: u.values }] }));
    const fig = timeFigure(v.time_s, outputs, inputs, { title: `${v.record}: J_rms = ${fmt(v.jrms, 3)}` });
    await plot(document.getElementById(`plot-validation-${i}`), fig.data, fig.layout, `validation-${v.record}`);
  }
}

// --- level-speed sweeps (Figs. 14-15) -------------------------------------------------------------
const LSS_TH = { vtas: 'V (ft/s)', theta: 'θ (deg)', alpha: 'α (deg)', de: 'δe (deg)', dT: 'thrust (lbf)', h: 'altitude (ft)' };
const GRADIENT_OF = { theta: ['theta_deg', 'θ (deg)'], w: ['w_ftps', 'w (ft/s)'], de: ['de_deg', 'δe (deg)'], df: ['df_deg', 'δf (deg)'], dT: ['dT_lbf', 'thrust (lbf)'] };

function lssSection(sv) {
  if (!sv.lss.length) return null;
  return h('section', { id: 'lss-section' }, h('h2', {}, 'Level-speed sweeps: stabilised windows and trim gradients'),
    h('div', { class: 'grid2' }, sv.lss.map((l, i) => [
      h('div', { class: 'panel' }, h('div', { id: `plot-lss-time-${i}`, class: 'plot' })),
      h('div', { class: 'panel' }, h('div', { id: `plot-lss-gradients-${i}`, class: 'plot' }))])));
}

async function drawLss(sv) {
  for (const [i, l] of sv.lss.entries()) {
    if (l.record_id != null && l.channels.length) {
      const th = await get(`/api/records/${l.record_id}/channels?max_points=800&names=${encodeURIComponent(l.channels.join(','))}`);
      const chans = l.channels.filter(c => th.channels[c]);
      const layout = stackedLayout(chans.map(c => ({ title: LSS_TH[c] || `${c} (${th.channels[c].unit})` })), { title: 'Time (s)' }, { gap: 0.03, height: 80 * chans.length + 120 });
      topTitleAndLegend(layout, `${l.test_point} LSS ${l.record}: stabilised windows shaded`);
      layout.shapes = l.segments_s.map(([t0, t1]) => ({ type: 'rect', xref: 'x', yref: 'paper', x0: t0, x1: t1, y0: 0, y1: 1, fillcolor: 'rgba(214, 39, 40, 0.14)', line: { width: 0 }, layer: 'below', name: 'stabilised window' }));
      const data = chans.map((c, k) => ({ type: 'scatter', mode: 'lines', name: 'flight data', legendgroup: 'data', showlegend: k === 0, x: th.channels[c].time_s, y: th.channels[c].values, yaxis: yref(k), line: line('data') }));
      await plot(document.getElementById(`plot-lss-time-${i}`), data, layout, `lss-time-${l.test_point}`);
    }
    const grads = Object.entries(l.gradients).filter(([g]) => GRADIENT_OF[g]);
    const u = l.points.map(p => p.u_ftps);
    const span = [Math.min(...u), Math.max(...u)];
    const layout = stackedLayout(grads.map(([g]) => ({ title: GRADIENT_OF[g][1] })), { title: 'u (ft/s)' }, { gap: 0.03, height: 80 * grads.length + 120 });
    topTitleAndLegend(layout, `${l.test_point} trim gradients (${l.loading}, ${fmt(l.alt_ft)} ft)`);
    layout.annotations = grads.map(([g, gr], k) => ({ xref: 'paper', yref: `${yref(k)} domain`, x: 0.99, y: 0.95, xanchor: 'right', yanchor: 'top', showarrow: false,
      font: { size: 10, color: '#5a6470' }, text: `d${g}/du = ${fmt(gr.slope, 4)} ± ${fmt(gr.slope_stderr, 2)} ${gr.units}` }));
    const data = grads.flatMap(([g, gr], k) => [
      { type: 'scatter', mode: 'markers', name: 'window averages', legendgroup: 'pts', showlegend: k === 0, x: u, y: l.points.map(p => p[GRADIENT_OF[g][0]]), yaxis: yref(k), marker: { color: COLORS.data, size: 8 } },
      { type: 'scatter', mode: 'lines', name: 'trim gradient (fit)', legendgroup: 'fit', showlegend: k === 0, x: span, y: span.map(x => gr.intercept + gr.slope * x), yaxis: yref(k), line: line('model') },
    ]);
    await plot(document.getElementById(`plot-lss-gradients-${i}`), data, layout, `lss-gradients-${l.test_point}`);
  }
}

// --- loadings and baselining (Table 4, Figs. 20-21) ------------------------------------------------
function loadingSection(sv) {
  const rows = sv.loadings.rows;
  const ir = sv.baselining;
  const ratio = (sv.loadings.inertia_ratio || [])[0];
  return h('section', { id: 'loading-section' }, h('h2', {}, 'Loadings and baselining'),
    table([
      { label: 'Loading', cell: r => r.name },
      ...[['Fuel (lb)', 'fuel_lb'], ['Weight (lb)', 'weight_lb'], ['Xcg (in)', 'xcg_in'], ['Zcg (in)', 'zcg_in'], ['Ixx (slug ft²)', 'ixx_slugft2'],
        ['Iyy (slug ft²)', 'iyy_slugft2'], ['Izz (slug ft²)', 'izz_slugft2'], ['Ixz (slug ft²)', 'ixz_slugft2']]
        .map(([label, key]) => ({ label, num: true, cell: r => (r[key] == null ? '—' : r[key].toLocaleString('en-US', { maximumFractionDigits: 1 })) })),
    ], rows, { id: 'loading-table', caption: 'Loadings flown (Table 4)' }),
    ratio ? h('p', { class: 'muted', id: 'inertia-ratio' }, `Inertia ratio check at ${ratio.heavy}/${ratio.light} (${fmt(ratio.kias)} KIAS): Lda ${ratio.light_loading} / ${ratio.heavy_loading} = ${fmt(ratio.derivative_ratio, 4)} against Ixx ${ratio.heavy_loading} / ${ratio.light_loading} = ${fmt(ratio.inertia_ratio, 4)} (${fmt(ratio.error_percent, 2)} % apart).`) : null,
    ir.heavy_vs_light.length || ir.scaled_vs_light.length ? h('div', { class: 'grid2' },
      ir.heavy_vs_light.map((_, i) => h('div', { class: 'panel' }, h('div', { id: `plot-heavy-light-${i}`, class: 'plot' }))),
      ir.scaled_vs_light.map((_, i) => h('div', { class: 'panel' }, h('div', { id: `plot-scaled-${i}`, class: 'plot' })))) : null);
}

async function drawBaselining(sv) {
  const b = sv.baselining;
  for (const [i, r] of b.heavy_vs_light.entries()) {
    const fig = bodeFigure(r.curves, { title: `${r.pair}: ${b.heavy} (${b.heavy_loading}) vs ${b.light} (${b.light_loading}), flight data`, coherence: false, unit: r.unit });
    await plot(document.getElementById(`plot-heavy-light-${i}`), fig.data, fig.layout, `heavy-light-${r.pair}`);
  }
  for (const [i, r] of b.scaled_vs_light.entries()) {
    const fig = bodeFigure(r.curves, { title: `${r.pair}: stitched model scaled to ${b.light_loading} vs ${b.light} identified model and flight`, coherence: false, unit: r.unit });
    await plot(document.getElementById(`plot-scaled-${i}`), fig.data, fig.layout, `scaled-${r.pair}`);
  }
}
