// View 3, record browser: stacked time histories of one record with linked zoom (Figs. 4, 14).
import { get } from '../api.js';
import { fmt, h } from '../dom.js';
import { PALETTE, plot, stackedLayout, yref } from '../plots.js';

// Panels in the order of the paper's time-history figures; channels not listed go to "Other".
const GROUPS = [
  ['Pilot inputs', /^(dlon|dlat|dped|dthrt)$/],
  ['Surfaces', /^(de|da|dr|df|dh)(_inj)?\d*$/],
  ['Angular rates', /^[pqr]\d*$/],
  ['Attitudes', /^(phi|theta|psi)\d*$/],
  ['Flow angles', /^(alpha|beta)\d*$/],
  ['Accelerations', /^(ax|ay|az|udot|vdot|wdot)\d*$/],
  ['Velocities', /^(u|v|w|vtas)\d*$/],
  ['Air data', /^(h|mach|qbar)\d*$/],
  ['Thrust', /^dT\d*$/],
];

export function panelsOf(channels) {
  const panels = new Map();
  for (const [name, ch] of Object.entries(channels)) {
    const group = (GROUPS.find(([, re]) => re.test(name)) || ['Other'])[0];
    const key = `${group} (${ch.unit || '-'})`;
    if (!panels.has(key)) panels.set(key, []);
    panels.get(key).push(name);
  }
  return [...panels.entries()];
}

// Default panels: what the paper's time-history figures show (inputs, surfaces, rates, flow
// angles, accelerations); the picker adds any other channel.
const DEFAULT = /^(dlon|dlat|dped|de|da|dr|p|q|r|alpha|beta|ax|ay|az)$/;

export async function render(root, { campaignId, recordId, tp, ch }) {
  const records = await get(`/api/records?campaign_id=${campaignId}&limit=1000`);
  const shown = tp ? records.filter(r => r.test_point === tp) : records;
  const rec = records.find(r => r.id === recordId) || shown[0];
  const q = tp ? `?tp=${encodeURIComponent(tp)}` : '';
  root.append(h('h1', { id: 'title-records' }, 'Record browser'),
    h('div', { class: 'row' },
      h('nav', { class: 'side', 'aria-label': 'Records' },
        tp ? h('p', {}, `Test point ${tp} · `, h('a', { href: `#/campaign/${campaignId}/records${rec ? '/' + rec.id : ''}` }, 'all records')) : null,
        h('ul', { class: 'list', id: 'record-list' }, shown.map(r => h('li', {}, h('a', {
          href: `#/campaign/${campaignId}/records/${r.id}${q}`, 'aria-current': rec && r.id === rec.id ? 'true' : null,
        }, h('span', {}, r.name), h('span', { class: 'muted' }, `${r.test_point || ''} ${r.maneuver || ''}`)))))),
      h('div', { class: 'grow', id: 'record-main' })));
  const main = root.querySelector('#record-main');
  if (!rec) { main.append(h('p', {}, 'No records in this campaign yet.')); return; }
  const all = Object.keys(rec.channels);
  const chosen = ch ? ch.split(',').filter(c => all.includes(c)) : all.filter(c => DEFAULT.test(c));
  const names = chosen.length ? chosen : all.slice(0, 6);
  const data = await get(`/api/records/${rec.id}/channels?max_points=1500&names=${encodeURIComponent(names.join(','))}`);
  const picker = h('details', { class: 'panel', id: 'channel-picker' }, h('summary', {}, `Channels (${names.length} of ${all.length} shown)`),
    h('div', { class: 'toolbar' }, all.map(c => h('label', {}, h('input', { type: 'checkbox', value: c, checked: names.includes(c) ? true : null }), `${c} (${rec.channels[c]})`))),
    h('button', { id: 'apply-channels' }, 'Show selected channels'));
  picker.querySelector('#apply-channels').addEventListener('click', () => {
    const sel = [...picker.querySelectorAll('input:checked')].map(i => i.value);
    const params = new URLSearchParams(tp ? { tp } : {});
    if (sel.length) params.set('ch', sel.join(','));
    location.hash = `#/campaign/${campaignId}/records/${rec.id}?${params}`;
  });
  main.append(h('div', { class: 'panel' },
    h('h2', {}, rec.name),
    h('p', { class: 'muted' }, `test point ${rec.test_point || '—'} · ${rec.maneuver || '—'} · axis ${rec.axis || '—'} · ${rec.n_samples} samples at ${fmt(rec.sample_rate_hz)} Hz · ${fmt(rec.duration_s)} s`,
      data.method !== 'none' ? ` · plotted ${data.method}-decimated to ≤ ${data.max_points} points per channel` : ''),
    h('div', { id: 'plot-timehistory', class: 'plot' })), picker);
  const panels = panelsOf(data.channels);
  const layout = stackedLayout(panels.map(([title]) => ({ title })), { title: 'Time (s)' }, { gap: 0.025, height: Math.max(420, 130 * panels.length + 90) });
  layout.legend = { orientation: 'v', x: 1.01, y: 1 };
  layout.margin = { l: 80, r: 110, t: 16, b: 48 };
  const traces = [];
  panels.forEach(([, names], k) => names.forEach((name, i) => {
    const ch = data.channels[name];
    traces.push({ type: 'scatter', mode: 'lines', name, x: ch.time_s, y: ch.values, yaxis: yref(k), line: { color: PALETTE[i % PALETTE.length], width: 1.3 },
      hovertemplate: `${name}: %{y:.4g} ${ch.unit}<br>t = %{x:.2f} s<extra></extra>` });
  }));
  await plot(document.getElementById('plot-timehistory'), traces, layout, `record-${rec.name}`);
}
