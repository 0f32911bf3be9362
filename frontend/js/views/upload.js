// View 2, upload: drag and drop CSV or HDF5 (or a whole campaign: manifest + files, a zip), a
// preview of the columns with a mapping editor (canonical name and unit per column, saved
// mappings), validation errors inline with their row and column.
import { ApiError, get, request } from '../api.js';
import { describeProblem, fmt, h, problemBox, table } from '../dom.js';

const STORE = 'flightid.mappings';
const MANEUVERS = ['sweep', 'doublet', 'lss', 'shss', 'trim', 'other'];
const AXES = ['pitch', 'roll', 'yaw', 'throttle', 'flaperon', 'none'];

function savedMappings() {
  try { return JSON.parse(localStorage.getItem(STORE) || '{}'); } catch { return {}; }
}

export async function render(root, { campaignId }, { navigate }) {
  const catalogue = (await get('/api/dashboard/channels')).channels;
  const campaigns = await get('/api/campaigns');
  const state = { files: [], preview: null, mapping: {}, units: {} };

  const input = h('input', { type: 'file', id: 'file-input', multiple: true, accept: '.csv,.txt,.h5,.hdf5,.zip,.toml', class: 'visually-hidden', style: 'display:none' });
  const drop = h('div', { class: 'dropzone', id: 'dropzone', tabindex: 0, role: 'button', 'aria-describedby': 'drop-help' },
    h('strong', {}, 'Drop a record file (CSV or HDF5) here, or a campaign (campaign.toml with its records, or one zip)'),
    h('p', { id: 'drop-help', class: 'muted' }, 'or press Enter / click to choose files'));
  const target = h('select', { id: 'upload-campaign', 'aria-label': 'Attach to campaign' },
    h('option', { value: '' }, '(no campaign)'),
    campaigns.map(c => h('option', { value: c.id, selected: c.id === campaignId ? true : null }, `${c.id}: ${c.name}`)));
  const status = h('div', { id: 'upload-status', 'aria-live': 'polite' });
  const errors = h('div', { id: 'upload-errors' });
  const editor = h('div', { id: 'mapping-editor' });

  root.append(h('h1', { id: 'title-upload' }, 'Upload'),
    h('div', { class: 'toolbar' }, h('label', {}, 'Attach records to ', target)),
    drop, input, status, errors, editor,
    h('datalist', { id: 'canonical-names' }, Object.keys(catalogue).map(n => h('option', { value: n }))));

  drop.addEventListener('click', () => input.click());
  drop.addEventListener('keydown', e => { if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); input.click(); } });
  drop.addEventListener('dragover', e => { e.preventDefault(); drop.classList.add('over'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('over'));
  drop.addEventListener('drop', e => { e.preventDefault(); drop.classList.remove('over'); choose([...e.dataTransfer.files]); });
  input.addEventListener('change', () => choose([...input.files]));

  function showProblems(problems, title) {
    errors.replaceChildren(h('div', { class: 'problem', role: 'alert' }, h('strong', {}, title),
      h('ul', { class: 'problem-list' }, problems.map(p => h('li', { class: 'problem-item', dataset: { row: p.row ?? '', column: p.column ?? '' } }, describeProblem(p))))));
    // mark the offending columns of the preview table
    for (const p of problems) {
      if (!p.column) continue;
      editor.querySelectorAll(`[data-column="${CSS.escape(p.column)}"]`).forEach(el => el.classList.add('invalid'));
    }
  }

  async function choose(files) {
    errors.replaceChildren(); status.replaceChildren(); editor.replaceChildren();
    state.files = files;
    if (!files.length) return;
    const single = files.length === 1 && !/\.(zip|toml)$/i.test(files[0].name);
    if (single) { state.mapping = {}; state.units = {}; await preview(); } else campaignForm();
  }

  function campaignForm() {
    const name = h('input', { id: 'campaign-name', placeholder: 'campaign name (optional)' });
    const go = h('button', { id: 'upload-campaign-button' }, `Upload campaign (${state.files.length} files)`);
    go.addEventListener('click', async () => {
      const form = new FormData();
      state.files.forEach(f => form.append('files', f, f.name));
      if (name.value) form.append('name', name.value);
      go.disabled = true;
      status.replaceChildren(h('p', {}, 'Validating every record of the campaign… ', h('progress')));
      try {
        const { body } = await request('/api/campaigns/upload', { method: 'POST', form });
        status.replaceChildren(h('div', { class: 'success' }, `Campaign ${body.id} stored with ${body.n_records} records. `,
          h('a', { href: `#/campaign/${body.id}` }, 'Open its overview')));
      } catch (err) {
        status.replaceChildren();
        if (err instanceof ApiError) showProblems(err.problems, `Upload refused (${err.status} ${err.problem.code || ''})`); else throw err;
      } finally { go.disabled = false; }
    });
    editor.replaceChildren(h('div', { class: 'panel' }, h('h2', {}, 'Campaign upload'),
      h('ul', {}, state.files.map(f => h('li', {}, `${f.name} (${fmt(f.size / 1024)} KiB)`))), h('div', { class: 'toolbar' }, name, go)));
  }

  async function preview() {
    const form = new FormData();
    form.append('file', state.files[0], state.files[0].name);
    if (Object.keys(state.mapping).length) form.append('mapping', JSON.stringify(state.mapping));
    if (Object.keys(state.units).length) form.append('units', JSON.stringify(state.units));
    status.replaceChildren(h('p', {}, 'Reading the file… ', h('progress')));
    let pv;
    try { pv = (await request('/api/dashboard/records/preview', { method: 'POST', form })).body; } catch (err) {
      status.replaceChildren();
      if (err instanceof ApiError) { showProblems(err.problems, 'Cannot read this file'); return; }
      throw err;
    }
    state.preview = pv;
    status.replaceChildren();
    drawEditor(pv);
    if (!pv.ok) showProblems(pv.problems, `This file would be refused (${pv.problems.length} problem${pv.problems.length > 1 ? 's' : ''})`);
    else errors.replaceChildren(h('div', { class: 'success', id: 'preview-ok' }, `Valid: ${pv.records.map(r => `${r.name} (${r.n_samples} samples, ${fmt(r.sample_rate_hz)} Hz, ${fmt(r.duration_s)} s)`).join('; ')}`));
  }

  function drawEditor(pv) {
    const saved = savedMappings();
    const savedSel = h('select', { id: 'saved-mappings', 'aria-label': 'Saved mappings' }, h('option', { value: '' }, '(saved mappings)'), Object.keys(saved).map(n => h('option', { value: n }, n)));
    savedSel.addEventListener('change', () => {
      const m = saved[savedSel.value];
      if (m) { state.mapping = { ...m.mapping }; state.units = { ...m.units }; preview(); }
    });
    const saveName = h('input', { id: 'mapping-name', placeholder: 'mapping name', 'aria-label': 'Mapping name' });
    const saveBtn = h('button', { class: 'secondary', id: 'save-mapping' }, 'Save mapping');
    saveBtn.addEventListener('click', () => {
      collect();
      const all = savedMappings();
      all[saveName.value || pv.file] = { mapping: state.mapping, units: state.units };
      localStorage.setItem(STORE, JSON.stringify(all));
      drawEditor(pv);
    });
    const rows = pv.columns.map(c => ({ ...c }));
    const colTable = table([
      { label: 'File column', cell: c => h('code', { dataset: { column: c.column } }, c.column) },
      { label: 'Unit in file', cell: c => c.unit || h('span', { class: 'muted' }, 'none') },
      { label: 'Canonical name', cell: c => h('input', { list: 'canonical-names', class: 'map-name', value: state.mapping[c.column] || c.canonical, dataset: { column: c.column }, 'aria-label': `canonical name of ${c.column}` }) },
      { label: 'Unit (override)', cell: c => h('input', { class: 'map-unit', value: state.units[c.column] || '', placeholder: c.unit || 'unit', dataset: { column: c.column }, 'aria-label': `unit of ${c.column}` }) },
      { label: 'Engine unit', cell: c => (catalogue[state.mapping[c.column] || c.canonical] || ['kept as is']).join(' or ') },
    ], rows, { id: 'column-table', caption: `${pv.file} (${pv.format.toUpperCase()}): ${pv.columns.length} columns` });
    const sample = pv.rows.length ? table(pv.columns.map((c, j) => ({ label: c.column, cell: r => r[j] ?? '' })), pv.rows, { id: 'sample-rows', caption: 'First rows' }) : null;
    if (sample) sample.querySelectorAll('thead th').forEach((th, j) => th.setAttribute('data-column', pv.columns[j].column));

    const meta = pv.metadata || {};
    const tp = h('input', { id: 'meta-test-point', value: meta.test_point || '', 'aria-label': 'test point' });
    const man = h('select', { id: 'meta-maneuver', 'aria-label': 'maneuver' }, MANEUVERS.map(m => h('option', { selected: meta.maneuver === m ? true : null }, m)));
    const ax = h('select', { id: 'meta-axis', 'aria-label': 'axis' }, AXES.map(a => h('option', { selected: meta.axis === a ? true : null }, a)));
    const check = h('button', { class: 'secondary', id: 'check-again' }, 'Check again with this mapping');
    check.addEventListener('click', () => { collect(); preview(); });
    const up = h('button', { id: 'upload-record' }, 'Upload record');
    up.addEventListener('click', upload);
    editor.replaceChildren(h('div', { class: 'panel' }, h('h2', {}, 'Columns and mapping'),
      h('div', { class: 'toolbar' }, savedSel, saveName, saveBtn), colTable, sample,
      h('h3', {}, 'Metadata'),
      h('div', { class: 'toolbar' }, h('label', {}, 'Test point', tp), h('label', {}, 'Maneuver', man), h('label', {}, 'Axis', ax)),
      h('div', { class: 'toolbar' }, check, up)));

    async function upload() {
      collect();
      const form = new FormData();
      form.append('file', state.files[0], state.files[0].name);
      const mapping = Object.fromEntries(Object.entries(state.mapping).filter(([k, v]) => k !== v));
      if (Object.keys(mapping).length) form.append('mapping', JSON.stringify(mapping));
      if (Object.keys(state.units).length) form.append('units', JSON.stringify(state.units));
      const md = { maneuver: man.value, axis: ax.value };
      if (tp.value) md.test_point = tp.value;
      form.append('metadata', JSON.stringify(md));
      if (target.value) form.append('campaign_id', target.value);
      up.disabled = true;
      status.replaceChildren(h('p', {}, 'Uploading and validating… ', h('progress')));
      try {
        const { body } = await request('/api/records', { method: 'POST', form });
        status.replaceChildren(h('div', { class: 'success', id: 'upload-ok' }, body.created ? 'Stored: ' : 'Already stored: ',
          body.records.map(r => target.value ? h('a', { href: `#/campaign/${target.value}/records/${r.id}` }, `${r.name} `) : `${r.name} (record ${r.id}) `)));
        errors.replaceChildren();
      } catch (err) {
        status.replaceChildren();
        if (err instanceof ApiError) showProblems(err.problems, `Upload refused (${err.status} ${err.problem.code || ''})`); else throw err;
      } finally { up.disabled = false; }
    }
  }

  function collect() {
    editor.querySelectorAll('input.map-name').forEach(el => {
      const col = el.dataset.column;
      if (el.value && el.value !== col) state.mapping[col] = el.value; else delete state.mapping[col];
    });
    editor.querySelectorAll('input.map-unit').forEach(el => {
      const col = el.dataset.column;
      if (el.value) state.units[col] = el.value; else delete state.units[col];
    });
  }
}
