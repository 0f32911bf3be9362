// View 9, jobs: the queue with progress bars, the selected job's log, result and error.
import { get, post, request } from '../api.js';
import { badge, fmt, h, problemBox, table } from '../dom.js';

let timer = null;
let generation = 0;  // a refresh still in flight after navigation must not re-arm the timer
export function cleanup() { clearTimeout(timer); timer = null; generation += 1; }

function duration(j) {
  if (!j.started_at) return '—';
  const end = j.finished_at ? new Date(j.finished_at) : new Date();
  return `${fmt((end - new Date(j.started_at)) / 1000, 3)} s`;
}

export async function render(root, { campaignId, jobId }, { navigate }) {
  const base = campaignId ? `#/campaign/${campaignId}/jobs` : '#/jobs';
  const listBox = h('div', { id: 'job-list' });
  const detail = h('div', { id: 'job-detail' });
  const msg = h('div');
  const runBtn = campaignId ? h('button', { id: 'run-pipeline' }, 'Run the pipeline') : null;
  runBtn?.addEventListener('click', async () => {
    try {
      const job = await post('/api/jobs', { kind: 'pipeline', campaign_id: campaignId });
      navigate(`${base}/${job.id}`);
    } catch (err) { msg.replaceChildren(problemBox(err, 'Could not queue the job')); }
  });
  root.append(h('h1', { id: 'title-jobs' }, campaignId ? `Jobs of campaign ${campaignId}` : 'All jobs'),
    h('div', { class: 'toolbar' }, runBtn), msg, h('div', { class: 'row' }, h('div', { class: 'grow' }, listBox), h('div', { class: 'grow' }, detail)));

  let shownLog = null;
  const mine = generation;
  async function refresh() {
    if (mine !== generation) return;
    const jobs = await get(`/api/jobs?limit=100${campaignId ? `&campaign_id=${campaignId}` : ''}`);
    listBox.replaceChildren(table([
      { label: 'Job', cell: j => h('a', { href: `${base}/${j.id}`, 'aria-current': j.id === jobId ? 'true' : null }, `#${j.id}`) },
      { label: 'Kind', key: 'kind' },
      { label: 'Status', cell: j => badge(j.status) },
      { label: 'Progress', cell: j => h('span', {}, h('progress', { max: 1, value: j.progress, 'aria-label': `job ${j.id} progress` }), ` ${Math.round(100 * j.progress)} %`) },
      { label: 'Stage', cell: j => j.stage || '—' },
      { label: 'Duration', cell: duration },
    ], jobs, { id: 'job-table', rowClass: j => (j.status === 'failed' ? 'flag-bad' : null) }));
    const active = jobs.some(j => j.status === 'queued' || j.status === 'running');
    if (jobId) {
      const j = await get(`/api/jobs/${jobId}`);
      const log = await (await fetch(`/api/jobs/${jobId}/log`)).text();
      const cancel = ['queued', 'running'].includes(j.status) ? h('button', { class: 'danger', id: 'cancel-job' }, 'Cancel job') : null;
      cancel?.addEventListener('click', async () => {
        try { await request(`/api/jobs/${jobId}`, { method: 'DELETE' }); refresh(); } catch (err) { msg.replaceChildren(problemBox(err)); }
      });
      const key = `${j.status}:${j.progress}:${log.length}`;
      if (key !== shownLog) {
        shownLog = key;
        detail.replaceChildren(h('div', { class: 'panel' },
          h('h2', {}, `Job #${j.id}: ${j.kind} `, badge(j.status)),
          h('progress', { id: 'job-progress', max: 1, value: j.progress, style: 'width:100%' }),
          h('p', {}, j.stage || ''),
          h('dl', { class: 'kv' },
            h('dt', {}, 'Created'), h('dd', {}, new Date(j.created_at).toLocaleString()),
            h('dt', {}, 'Duration'), h('dd', {}, duration(j)),
            h('dt', {}, 'Attempts'), h('dd', {}, j.attempts),
            h('dt', {}, 'Software'), h('dd', {}, j.software_version),
            h('dt', {}, 'Parameters'), h('dd', {}, JSON.stringify(j.params)),
            h('dt', {}, 'Result'), h('dd', {}, j.result_url ? h('a', { href: j.result_url }, 'results (JSON)') : '—'),
            j.reused ? [h('dt', {}, 'Reused'), h('dd', {}, 'an earlier identical job answered')] : null),
          j.error ? h('div', { class: 'problem', role: 'alert', id: 'job-error' }, h('strong', {}, `Error ${j.error.code || ''}`), h('p', {}, j.error.detail || j.error.message || JSON.stringify(j.error))) : null,
          cancel,
          h('h3', {}, 'Log'), h('pre', { class: 'log', id: 'job-log' }, log || '(empty)')));
      }
    } else {
      detail.replaceChildren(h('p', { class: 'muted' }, 'Select a job to see its log.'));
    }
    if (active && mine === generation) timer = setTimeout(() => refresh().catch(() => {}), 1000);
  }
  await refresh();
}
