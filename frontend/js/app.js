// Hash router: every view has its own URL (#/campaign/1/point-model/5) that survives a reload.
import { currentUser, get, signOut } from './api.js';
import { h, problemBox } from './dom.js';
import { plotlyReady } from './plots.js';

const ROUTES = [
  { re: /^\/?$/, view: 'home' },
  { re: /^\/login$/, view: 'login' },
  { re: /^\/upload$/, view: 'upload' },
  { re: /^\/jobs(?:\/(\d+))?$/, view: 'jobs', keys: ['jobId'] },
  { re: /^\/campaign\/(\d+)$/, view: 'overview', keys: ['campaignId'] },
  { re: /^\/campaign\/(\d+)\/upload$/, view: 'upload', keys: ['campaignId'] },
  { re: /^\/campaign\/(\d+)\/records(?:\/(\d+))?$/, view: 'records', keys: ['campaignId', 'recordId'] },
  { re: /^\/campaign\/(\d+)\/checks$/, view: 'checks', keys: ['campaignId'] },
  { re: /^\/campaign\/(\d+)\/responses$/, view: 'responses', keys: ['campaignId'] },
  { re: /^\/campaign\/(\d+)\/review$/, view: 'review', keys: ['campaignId'] },
  { re: /^\/campaign\/(\d+)\/point-model\/(\d+)$/, view: 'review', keys: ['campaignId', 'pointModelId'] },
  { re: /^\/campaign\/(\d+)\/trends$/, view: 'trends', keys: ['campaignId'] },
  { re: /^\/campaign\/(\d+)\/stitched$/, view: 'stitched', keys: ['campaignId'] },
  { re: /^\/campaign\/(\d+)\/jobs(?:\/(\d+))?$/, view: 'jobs', keys: ['campaignId', 'jobId'] },
];

// Views that draw plots start compiling Plotly.js (already fetched by the preload) while they
// fetch their data; the others (home, upload, jobs) never load it.
const PLOT_VIEWS = new Set(['overview', 'records', 'checks', 'responses', 'review', 'trends', 'stitched']);

const NAV = [
  ['overview', 'Overview', c => `#/campaign/${c}`],
  ['upload', 'Upload', c => (c ? `#/campaign/${c}/upload` : '#/upload')],
  ['records', 'Records', c => `#/campaign/${c}/records`],
  ['checks', 'Data checks', c => `#/campaign/${c}/checks`],
  ['responses', 'Frequency responses', c => `#/campaign/${c}/responses`],
  ['review', 'Point-model review', c => `#/campaign/${c}/review`],
  ['trends', 'Envelope trends', c => `#/campaign/${c}/trends`],
  ['stitched', 'Stitched model', c => `#/campaign/${c}/stitched`],
  ['jobs', 'Jobs', c => (c ? `#/campaign/${c}/jobs` : '#/jobs')],
];

let current = null;  // the active view module (its cleanup runs on navigation)
let lastCampaign = null;

export function parseHash(hash) {
  const [path, query = ''] = (hash || '').replace(/^#/, '').split('?');
  for (const r of ROUTES) {
    const m = path.match(r.re);
    if (m) {
      const params = Object.fromEntries(new URLSearchParams(query));
      (r.keys || []).forEach((k, i) => { if (m[i + 1] !== undefined) params[k] = Number(m[i + 1]); });
      return { view: r.view, params };
    }
  }
  return null;
}

function renderNav(view, campaignId) {
  const nav = document.getElementById('nav');
  nav.replaceChildren(...NAV.filter(([v]) => campaignId || ['upload', 'jobs'].includes(v)).map(([v, label, href]) =>
    h('a', { href: href(campaignId), 'aria-current': v === view ? 'page' : null }, label)));
}

// The header's account box: who is signed in, with which role, and a way out.
function renderUser(user) {
  const box = document.getElementById('user');
  if (!user) { box.replaceChildren(); return; }
  const out = h('button', { id: 'logout', class: 'link' }, 'Sign out');
  out.addEventListener('click', async () => { await signOut(); renderUser(null); navigate('#/login'); });
  box.replaceChildren(h('span', { id: 'user-name' }, user.name), ' ', h('span', { id: 'user-role', class: 'role' }, user.role),
    user.via === 'session' ? out : null);
}

function toLogin() {
  const next = location.hash && !location.hash.startsWith('#/login') ? `?next=${encodeURIComponent(location.hash)}` : '';
  navigate(`#/login${next}`);
}

async function route() {
  const main = document.getElementById('view');
  let parsed = parseHash(location.hash);
  if (current?.cleanup) current.cleanup();
  current = null;
  delete document.body.dataset.ready;
  // taken before the first await: a view that forwards (replace) starts a newer route while this
  // one still runs, and only the newest may render or say it is ready
  const token = Symbol(parsed?.view);
  route.token = token;
  const user = await currentUser().catch(() => null);
  if (route.token !== token) return;
  renderUser(user);
  if (!user && parsed?.view !== 'login') { toLogin(); return; }
  if (user && parsed?.view === 'login') parsed = { view: 'home', params: {} };
  if (!parsed) {
    renderNav(null, lastCampaign);
    main.replaceChildren(h('h1', {}, 'Not found'), h('p', {}, `No view at ${location.hash}. `, h('a', { href: '#/' }, 'Campaigns')));
    document.body.dataset.ready = 'notfound';
    return;
  }
  const { view, params } = parsed;
  if (params.campaignId) lastCampaign = params.campaignId;
  renderNav(view, params.campaignId || (['upload', 'jobs'].includes(view) ? null : lastCampaign));
  main.replaceChildren(h('p', { class: 'muted' }, 'Loading…'));
  if (PLOT_VIEWS.has(view)) plotlyReady().catch(() => {});  // a failure is reported by the first plot
  try {
    const mod = await import(`./views/${view}.js`);
    if (route.token !== token) return;
    current = mod;
    const root = h('section', { id: `view-${view}`, 'aria-labelledby': `title-${view}` });
    main.replaceChildren(root);
    await mod.render(root, params, { navigate, replace, user });
  } catch (err) {
    if (route.token !== token) return;
    main.replaceChildren(h('h1', {}, 'Could not show this view'), err.problem ? problemBox(err) : h('div', { class: 'error', role: 'alert' }, String(err)));
  }
  if (route.token === token) document.body.dataset.ready = view;
}

export function navigate(hash) {
  if (location.hash === hash) route(); else location.hash = hash;
}

// A view that only forwards (the review list to its first model) replaces its history entry:
// Back then leaves the view instead of landing on the forwarder again.
export function replace(hash) {
  history.replaceState(history.state, '', hash);
  route();
}

// "Skip to content" moves the focus to the view; as a plain #view link the router would take it
// for a route.
document.querySelector('a.skip')?.addEventListener('click', e => {
  e.preventDefault();
  document.getElementById('view').focus();
});

// Long work anywhere shows progress: the header follows every queued or running job.
async function pollActivity() {
  try {
    if (!await currentUser()) throw new Error('signed out');
    const running = [...await get('/api/jobs?status=running&limit=5'), ...await get('/api/jobs?status=queued&limit=5')];
    const box = document.getElementById('activity');
    if (running.length) {
      const j = running[0];
      box.hidden = false;
      document.getElementById('activity-text').textContent = `job ${j.id} ${j.kind}: ${j.stage || j.status}${running.length > 1 ? ` (+${running.length - 1})` : ''}`;
      document.getElementById('activity-bar').value = j.progress || 0;
    } else {
      box.hidden = true;
    }
  } catch { /* the service may be restarting: try again later */ }
  setTimeout(pollActivity, 2000);
}

window.addEventListener('hashchange', route);
window.addEventListener('flightid:signed-out', () => { renderUser(null); toLogin(); });
route();
pollActivity();
