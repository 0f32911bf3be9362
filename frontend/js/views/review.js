// View 6, point-model review: parameter table with Cramér-Rao and insensitivity columns and the
// guideline highlighting (Table 2), costs per response (Table 1), modes (Table 3), frequency-
// response fits (Fig. 16) and time-domain verification (Fig. 17); accept or reject with a note
// (guarded by the model's ETag) as the signed-in reviewer, version history and audit trail. A
// viewer or engineer sees no decision buttons (the service refuses their decisions anyway: 403).
import { ApiError, can, get, request } from '../api.js';
import { badge, fmt, h, problemBox, table } from '../dom.js';
import { bodeFigure, plot, timeFigure } from '../plots.js';

let keys = null;
export function cleanup() { if (keys) document.removeEventListener('keydown', keys); keys = null; }

export async function render(root, { campaignId, pointModelId }, { navigate, replace, user }) {
  const queue = await get(`/api/dashboard/campaigns/${campaignId}/review-queue`);
  if (!pointModelId) {
    const first = queue.rows.find(r => r.status === 'provisional') || queue.rows[0];
    if (first) { replace(`#/campaign/${campaignId}/point-model/${first.id}`); return; }
    root.append(h('h1', { id: 'title-review' }, 'Point-model review'), h('p', {}, 'No point models yet: run the pipeline (Jobs view).'));
    return;
  }
  const { body: pm, res } = await request(`/api/point-models/${pointModelId}`);
  let etag = res.headers.get('ETag');
  const [versions, reviews, plots] = await Promise.all([
    get(`/api/point-models?campaign_id=${campaignId}&test_point=${encodeURIComponent(pm.test_point)}&axis=${encodeURIComponent(pm.axis)}`),
    get(`/api/point-models/${pointModelId}/reviews`),
    get(`/api/dashboard/point-models/${pointModelId}/plots`),
  ]);
  const g = plots.guidelines;

  // --- decision form ---------------------------------------------------------------------------
  const note = h('textarea', { id: 'review-note', 'aria-label': 'Note', placeholder: 'why (shown in the audit trail)' });
  const accept = h('button', { class: 'ok', id: 'accept' }, 'Accept');
  const reject = h('button', { class: 'danger', id: 'reject' }, 'Reject');
  const msg = h('div', { id: 'review-message', 'aria-live': 'polite' });
  const row = queue.rows.find(r => r.id === pm.id) || queue.rows.find(r => r.test_point === pm.test_point && r.axis === pm.axis && r.loading === pm.loading);
  const outside = row && row.id === pm.id ? row.outside_guidelines : [];
  // data-adequacy flags (issue 19): the service refuses an accept of such a model without a note
  const inadequate = plots.inadequate || [];
  const needsNote = outside.length > 0 || inadequate.length > 0;
  const noteHint = h('p', { class: 'muted', id: 'note-hint', hidden: true },
    'Accept is enabled once the note says why this model is acceptable (it is kept in the audit trail).');
  // Accept stays disabled until the note is written: aria-disabled, not the disabled attribute,
  // so the button keeps its place in the tab order and a click explains what is missing
  function noteGate() {
    const missing = needsNote && !note.value.trim();
    accept.setAttribute('aria-disabled', missing ? 'true' : 'false');
    accept.title = missing ? 'Write a note first: this model has findings' : '';
    noteHint.hidden = !missing;
  }
  note.addEventListener('input', noteGate);
  noteGate();
  async function decide(decision) {
    if (decision === 'accept' && needsNote && !note.value.trim()) {
      const n = outside.length || inadequate.length;
      msg.replaceChildren(h('div', { class: 'problem', role: 'alert', id: 'note-required' },
        `This model has ${n} finding(s)${inadequate.length ? ' (data inadequate for part of it)' : ' outside the guidelines'}: say in the note why you accept it.`));
      note.focus();
      return;
    }
    accept.disabled = reject.disabled = true;
    try {
      const { body } = await request(`/api/point-models/${pointModelId}/review`, {
        method: 'POST', json: { decision, note: note.value }, headers: { 'If-Match': etag },
      });
      etag = body.point_model.etag;
      navigate(`#/campaign/${campaignId}/point-model/${pointModelId}`);
    } catch (err) {
      reject.disabled = false;
      noteGate();
      if (err instanceof ApiError && err.status === 412) {
        msg.replaceChildren(h('div', { class: 'notice', role: 'alert' }, 'Someone else decided on this model since you opened it. ',
          h('a', { href: location.hash, onclick: e => { e.preventDefault(); navigate(location.hash); } }, 'Reload it'), ' and decide again.'));
      } else if (err instanceof ApiError) msg.replaceChildren(problemBox(err, 'Decision not recorded'));
      else throw err;
    }
  }
  accept.addEventListener('click', () => decide('accept'));
  reject.addEventListener('click', () => decide('reject'));

  // --- tables ----------------------------------------------------------------------------------
  const params = plots.parameters;
  const flagged = p => (p.flags && p.flags.length ? 'flag-bad' : null);
  const paramTable = table([
    { label: 'Parameter', cell: p => h('code', {}, p.name) },
    { label: 'Value', cell: p => fmt(p.value, 4), num: true },
    { label: 'Unit', cell: p => p.unit || '—' },
    { label: 'CR bound (%)', cell: p => fmt(p.cr_percent, 3), num: true, cls: p => (p.cr_percent > g.cr_percent ? 'flag-bad' : null) },
    { label: 'CR colored (%)', cell: p => fmt(p.cr_colored_percent, 3), num: true },
    { label: 'Insensitivity (%)', cell: p => fmt(p.insensitivity_percent, 3), num: true, cls: p => (p.insensitivity_percent > g.insensitivity_percent ? 'flag-bad' : null) },
    { label: 'Status', cell: p => p.status || '—' },
  ], params, { id: 'parameter-table', rowClass: flagged, caption: `Parameters (guidelines: CR ≤ ${g.cr_percent} %, insensitivity ≤ ${g.insensitivity_percent} %; cells beyond them are highlighted). CR bound: the CIFER convention the guidelines use; CR colored: corrected for residuals correlated along frequency, the 1-sigma scatter to expect` });
  const costTable = table([
    { label: 'Response', cell: c => c.response },
    { label: 'J', cell: c => fmt(c.j, 4), num: true, cls: c => (c.j > g.j_response ? 'flag-bad' : null) },
  ], [...plots.costs, { response: 'J_ave (all responses)', j: pm.j_ave, ave: true }], {
    id: 'cost-table', caption: `Costs (guidelines: J ≤ ${g.j_response} per response, J_ave ≤ ${g.j_ave})`,
    rowClass: c => (c.ave && c.j > g.j_ave ? 'flag-bad' : null),
  });
  const modeTable = table([
    { label: 'Mode', cell: m => m.name },
    { label: 'Damping (-)', cell: m => fmt(m.damping, 3), num: true },
    { label: 'Frequency (rad/s)', cell: m => fmt(m.frequency_radps, 3), num: true },
    { label: 'Eigenvalue (1/s)', cell: m => m.eigenvalue || '—' },
  ], plots.modes, { id: 'mode-table', caption: 'Modes' });
  const verTable = table([
    { label: 'Record', cell: v => v.record },
    { label: 'J_rms', cell: v => fmt(v.jrms, 3), num: true, cls: v => (v.jrms > g.jrms ? 'flag-bad' : null) },
  ], plots.verification.map(v => ({ record: v.record, jrms: v.jrms })), { id: 'verification-table', caption: `Time-domain verification (guideline J_rms ≤ ${g.jrms})` });
  const history = table([
    { label: 'Version', cell: v => (v.id === pm.id ? h('strong', {}, `v${v.version}`) : h('a', { href: `#/campaign/${campaignId}/point-model/${v.id}` }, `v${v.version}`)) },
    { label: 'Status', cell: v => badge(v.status) },
    { label: 'J_ave', cell: v => fmt(v.j_ave, 4), num: true },
    { label: 'Job', cell: v => (v.job_id ? h('a', { href: `#/campaign/${campaignId}/jobs/${v.job_id}` }, `#${v.job_id}`) : '—') },
    { label: 'Created', cell: v => new Date(v.created_at).toLocaleString() },
  ], versions, { id: 'version-table', caption: 'Versions of this point model' });
  const audit = reviews.length ? table([
    { label: 'When', cell: r => new Date(r.created_at).toLocaleString() },
    { label: 'Decision', cell: r => badge(r.decision === 'accept' ? 'accepted' : 'rejected') },
    { label: 'Reviewer', cell: r => r.reviewer },
    { label: 'Note', cell: r => r.note || '—' },
  ], reviews, { id: 'audit-table', caption: 'Audit trail' }) : h('p', { id: 'audit-table', class: 'muted' }, 'No decision yet.');

  const sideList = queueList(campaignId, queue, pm);
  const next = nextUnreviewed(queue, pm);

  const fitBoxes = plots.fits.map((f, i) => h('div', { class: 'panel' }, h('div', { id: `plot-fit-${i}`, class: 'plot' })));
  const verBoxes = plots.verification.filter(v => v.outputs.length).map((v, i) => h('div', { class: 'panel' }, h('div', { id: `plot-verification-${i}`, class: 'plot' })));
  root.append(
    h('h1', { id: 'title-review' }, `Point model ${pm.test_point} ${pm.axis} v${pm.version} `, h('span', { id: 'pm-status' }, badge(pm.status))),
    h('div', { class: 'row' },
      h('nav', { class: 'side queue', 'aria-label': 'Point models in review order' }, sideList),
      h('div', { class: 'grow' },
        decisionBar({ pm, plots, outside, inadequate, user, note, noteHint, accept, reject, msg, next, campaignId }),
        h('div', { class: 'grid2' }, h('div', {}, paramTable), h('div', {}, costTable, modeTable, verTable, adequacyTable(plots.diagnostics))),
        h('h2', {}, 'Frequency responses: flight data vs identified model (fit band shaded)'), h('div', { class: 'grid2' }, fitBoxes),
        h('h2', {}, 'Time-domain verification'), verBoxes.length ? verBoxes : h('p', { class: 'muted' }, 'No verification time histories stored.'),
        h('h2', {}, 'History'), history, audit)));

  // a viewer or engineer has no buttons on the page, so no key may decide either
  keys = reviewKeys({ accept, reject, decide: can(user, 'reviewer') ? decide : () => {}, next, navigate, campaignId,
    waitsForNote: () => needsNote && !note.value.trim() });
  document.addEventListener('keydown', keys);

  // --- plots -----------------------------------------------------------------------------------
  await drawPlots(pm, plots);
}

// --- review queue (anchor first), next unreviewed, sticky decision bar, keys ---------------------
// Separate functions so the decision form's other concerns (who may decide) merge cleanly.

function queueList(campaignId, queue, pm) {
  const g = queue.guidelines;
  return table([
    { label: 'Point model', cell: r => h('a', { href: `#/campaign/${campaignId}/point-model/${r.id}`, 'aria-current': r.id === pm.id ? 'true' : null, class: 'queue-link' },
      `${r.test_point} ${r.axis}`, r.anchor ? h('span', { class: 'anchor-tag', title: 'anchor test point' }, ' anchor') : null) },
    { label: 'J_ave', cell: r => fmt(r.j_ave, 3), num: true, cls: r => (r.j_ave > g.j_ave ? 'flag-bad' : null) },
    { label: 'Worst CR (%)', cell: r => (r.worst_cr_percent == null ? '—' : `${fmt(r.worst_cr_percent, 3)} ${r.worst_cr_parameter}`), num: true,
      cls: r => (r.worst_cr_percent > g.cr_percent ? 'flag-bad' : null) },
    { label: 'Flags', cell: r => (r.outside_guidelines.length ? h('span', { title: r.outside_guidelines.join('; ') }, `${r.outside_guidelines.length}`) : '0'), num: true },
    { label: 'Status', cell: r => badge(r.status) },
  ], queue.rows, { id: 'point-model-list', caption: `Review order: anchor (${queue.anchor || '—'}) first`, rowClass: r => (r.id === pm.id ? 'current' : null) });
}

function nextUnreviewed(queue, pm) {
  const i = queue.rows.findIndex(r => r.id === pm.id);
  const after = [...queue.rows.slice(i + 1), ...queue.rows.slice(0, Math.max(i, 0))];
  return after.find(r => r.status === 'provisional') || null;
}

// The adequacy diagnostics (issue 19 §2): condition number, fit or input band per input, the modes
// outside it, and the prediction of each record not used in the fit.
function adequacyTable(diag) {
  if (!diag) return h('p', { id: 'diagnostics-table', class: 'muted' }, 'No adequacy diagnostics stored for this model.');
  const rows = [
    { what: 'Method', value: diag.method || '—' },
    { what: 'Condition number (normalized information matrix)', value: diag.condition_number == null ? '—' : fmt(diag.condition_number, 3) },
    { what: 'Correlated pairs (|r| > 0.9)', value: diag.correlated_pairs.length ? diag.correlated_pairs.map(p => `${p[0]}/${p[1]} ${fmt(p[2], 3)}`).join('; ') : 'none' },
    ...Object.entries(diag.input_band_radps).map(([inp, b]) => ({ what: `Band of ${inp} (rad/s)`, value: b ? `${fmt(b[0], 3)}–${fmt(b[1], 3)}` : '—' })),
    { what: 'Modes outside every band', value: diag.modes_outside_band.length ? diag.modes_outside_band.join(', ') : 'none' },
    ...Object.entries(diag.prediction).map(([rec, p]) => ({ what: `Prediction of ${rec} (not in the fit)`,
      value: p.note || `J_rms ${fmt(p.jrms, 3)}, worst Theil ${fmt(p.worst_theil, 3)}` })),
  ];
  return table([{ label: 'Diagnostic', cell: r => r.what }, { label: 'Value', cell: r => r.value }], rows,
    { id: 'diagnostics-table', caption: 'Data adequacy (what the data can determine)' });
}

function decisionBar({ pm, plots, outside, inadequate, user, note, noteHint, accept, reject, msg, next, campaignId }) {
  const nextLink = next ? h('a', { class: 'button secondary', id: 'next-unreviewed', href: `#/campaign/${campaignId}/point-model/${next.id}` }, `Next unreviewed: ${next.test_point} ${next.axis} (n)`)
    : h('span', { class: 'muted', id: 'next-unreviewed' }, 'No other model waits for review.');
  return h('div', { class: 'panel decision-bar', id: 'decision', role: 'region', 'aria-label': 'Decision' },
    h('div', { class: 'toolbar' }, h('strong', {}, 'Decision'),
      h('span', { class: 'muted' }, `Loading ${pm.loading} · structure ${plots.structure || '—'} · J_ave ${fmt(pm.j_ave, 4)}`), nextLink),
    outside.length ? h('p', { class: 'notice', id: 'outside-guidelines' }, `Outside the guidelines: ${outside.join('; ')}. Accepting needs a note saying why.`)
      : h('p', { class: 'success', id: 'outside-guidelines' }, 'Every parameter and response within the guidelines.'),
    ...(can(user, 'reviewer')
      ? [h('p', { id: 'review-as' }, 'Deciding as ', h('strong', {}, user.name), ' (recorded in the audit trail)'), note,
        h('div', { class: 'toolbar' }, accept, inadequateFlags(inadequate, !!plots.diagnostics), reject, h('span', { class: 'muted' }, 'keys: a accept, r reject, n next')),
        noteHint, msg]
      : [h('p', { id: 'review-readonly', class: 'muted' }, `Signed in as ${user.name} (${user.role}): only reviewers accept or reject point models.`)]));
}

// Beside Accept: what the data cannot support (the service wants a note to accept such a model).
function inadequateFlags(inadequate, diagnosed) {
  if (!inadequate.length) return h('span', { id: 'inadequate-flags', class: 'muted' }, diagnosed ? 'data adequate for every part checked' : 'no adequacy diagnostics');
  return h('div', { id: 'inadequate-flags', class: 'problem', role: 'note' },
    h('strong', {}, `Data inadequate (${inadequate.length}): `),
    h('ul', {}, inadequate.map(f => h('li', { class: 'inadequate-flag' }, f))));
}

function reviewKeys({ accept, reject, decide, next, navigate, campaignId, waitsForNote }) {
  return e => {
    if (e.ctrlKey || e.metaKey || e.altKey || /^(INPUT|TEXTAREA|SELECT)$/.test(e.target.tagName)) return;
    if (e.key === 'a' && waitsForNote()) { e.preventDefault(); decide('accept'); } // asks for the note, focuses it
    else if (e.key === 'a' && !accept.disabled) { e.preventDefault(); accept.focus(); decide('accept'); }
    else if (e.key === 'r' && !reject.disabled) { e.preventDefault(); reject.focus(); decide('reject'); }
    else if (e.key === 'n' && next) { e.preventDefault(); navigate(`#/campaign/${campaignId}/point-model/${next.id}`); }
  };
}

// Fig. 16 (fits, with the response's unit and the fit band) and Fig. 17 (verification: the
// outputs, flight vs model, with the measured inputs under them).
async function drawPlots(pm, plots) {
  for (const [i, f] of plots.fits.entries()) {
    const fig = bodeFigure(f.curves, { band: f.band_radps, title: f.label, unit: f.unit });
    await plot(document.getElementById(`plot-fit-${i}`), fig.data, fig.layout, `fit-${pm.test_point}-${f.label}`);
  }
  for (const [i, v] of plots.verification.filter(x => x.outputs.length).entries()) {
    const outputs = v.outputs.map(o => ({ label: o.channel, unit: o.unit, traces: [
      { name: 'flight data', kind: 'data', y: o.measured }, { name: 'identified model', kind: 'model', y: o.model }] }));
    const inputs = (v.inputs || []).map(u => ({ label: u.channel, unit: u.unit, traces: [{ name: 'measured input', kind: 'input', y: u.values }] }));
    const fig = timeFigure(v.time_s, outputs, inputs, { title: `${v.record}: J_rms = ${fmt(v.jrms, 3)}` });
    await plot(document.getElementById(`plot-verification-${i}`), fig.data, fig.layout, `verification-${v.record}`);
  }
}
