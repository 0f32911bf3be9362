// View 3, record browser: stacked time histories of one record with linked zoom (Figs. 4, 14).
import { ApiError, can, currentUser, get, request } from '../api.js';
import { fmt, h, problemBox } from '../dom.js';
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

export async function render(root, { campaignId, recordId, tp, ch, attached }) {
  const [records, everything, user] = await Promise.all([get(`/api/records?campaign_id=${campaignId}&limit=1000`),
    get('/api/records?limit=1000'), currentUser()]);
  // records uploaded on their own (no campaign) can be attached here too
  const loose = everything.filter(r => r.campaign_id === null);
  const shown = tp ? records.filter(r => r.test_point === tp) : records;
  const rec = records.find(r => r.id === recordId) || loose.find(r => r.id === recordId) || shown[0];
  const q = tp ? `?tp=${encodeURIComponent(tp)}` : '';
  const item = r => h('li', {}, h('a', {
    href: `#/campaign/${campaignId}/records/${r.id}${q}`, 'aria-current': rec && r.id === rec.id ? 'true' : null,
  }, h('span', {}, r.name), h('span', { class: 'muted' }, `${r.test_point || ''} ${r.maneuver || ''}`),
  r.path === null ? h('span', { class: 'badge pending', title: 'not in the manifest: the pipeline does not use it' }, 'not in manifest') : null));
  root.append(h('h1', { id: 'title-records' }, 'Record browser'),
    h('div', { class: 'row' },
      h('nav', { class: 'side', 'aria-label': 'Records' },
        tp ? h('p', {}, `Test point ${tp} · `, h('a', { href: `#/campaign/${campaignId}/records${rec ? '/' + rec.id : ''}` }, 'all records')) : null,
        h('ul', { class: 'list', id: 'record-list' }, shown.map(item)),
        loose.length ? h('h2', { class: 'small' }, 'Records in no campaign') : null,
        loose.length ? h('ul', { class: 'list', id: 'loose-record-list' }, loose.map(item)) : null),
      h('div', { class: 'grow', id: 'record-main' })));
  const main = root.querySelector('#record-main');
  if (!rec) { main.append(h('p', {}, 'No records in this campaign yet.')); return; }
  if (rec.path === null && can(user, 'engineer')) main.append(await attachPanel(campaignId, rec));
  if (attached && rec.path !== null) {
    main.append(h('div', { class: 'success', id: 'attach-ok' }, `Attached to ${rec.test_point} as ${rec.path}: the next pipeline job uses it.`));
  }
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

// A record outside the manifest is never read by a pipeline job: this puts it into the
// campaign's manifest as a record of one of its test points (POST /api/campaigns/{id}/records).
const MANEUVERS = ['doublet', '3211', 'multistep', 'pulse', 'sweep', 'multisine', 'lss', 'shss', 'trim', 'other'];
const AXES = ['pitch', 'roll', 'yaw', 'throttle', 'flaperon', 'none'];

async function attachPanel(campaignId, rec) {
  const campaign = await get(`/api/campaigns/${campaignId}`);
  const meta = rec.metadata || {};
  const select = (id, label, values, chosen) => h('select', { id, 'aria-label': label },
    values.map(v => h('option', { value: v, selected: v === chosen ? true : null }, v)));
  const tpSel = select('attach-test-point', 'test point', campaign.test_points.map(t => t.id), rec.test_point || meta.test_point);
  const man = select('attach-maneuver', 'maneuver', MANEUVERS, rec.maneuver || meta.maneuver);
  const ax = select('attach-axis', 'axis', AXES, rec.axis || meta.axis);
  const excited = h('input', { id: 'attach-excited-input', value: meta.excited_input || '', placeholder: 'de, da, dr…', 'aria-label': 'excited input', size: 8 });
  const validation = h('input', { type: 'checkbox', id: 'attach-validation' });
  const button = h('button', { id: 'attach-record' }, 'Attach to test point');
  const status = h('div', { id: 'attach-status', 'aria-live': 'polite' });
  button.addEventListener('click', async () => {
    button.disabled = true;
    status.replaceChildren(h('p', {}, 'Checking the record against the manifest…'));
    const body = { record_id: rec.id, test_point: tpSel.value, maneuver: man.value, axis: ax.value, validation: validation.checked };
    if (excited.value.trim()) body.excited_input = excited.value.trim();
    try {
      await request(`/api/campaigns/${campaignId}/records`, { method: 'POST', json: body });
      location.hash = `#/campaign/${campaignId}/records/${rec.id}?attached=1`;
    } catch (err) {
      if (!(err instanceof ApiError)) throw err;
      status.replaceChildren(problemBox(err, 'Not attached'));
      button.disabled = false;
    }
  });
  return h('div', { class: 'panel', id: 'attach-panel' },
    h('h2', {}, 'Not in the manifest'),
    h('p', {}, rec.campaign_id === null ? 'This record belongs to no campaign. ' : '',
      'Pipeline jobs read only the records of the campaign\'s manifest. Attach this one to a test point and the next pipeline job uses it.'),
    campaign.test_points.length ? h('div', { class: 'toolbar' }, h('label', {}, 'Test point ', tpSel), h('label', {}, 'Maneuver ', man),
      h('label', {}, 'Axis ', ax), h('label', {}, 'Excited input ', excited), h('label', {}, validation, ' validation record'), button)
      : h('p', { class: 'muted' }, 'This campaign has no manifest with test points yet: upload the campaign first.'),
    status);
}
