// Thin client of the flightid REST API. Errors are RFC 9457 problem documents: ApiError keeps it.
// The browser signs in to a session cookie (HttpOnly); every changing request sends the CSRF
// token the service put in the flightid_csrf cookie back as the X-CSRF-Token header.

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
  // Every problem of the document (a list when several), each with file/row/column/channel/field.
  get problems() {
    const p = this.problem;
    if (Array.isArray(p.problems) && p.problems.length) return p.problems;
    return [{ code: p.code, message: p.detail, file: p.file, row: p.row, column: p.column, channel: p.channel, field: p.field }];
  }
}

async function parse(res) {
  const type = res.headers.get('content-type') || '';
  if (type.includes('json')) return res.json();
  return res.text();
}

const SAFE_METHODS = ['GET', 'HEAD', 'OPTIONS'];
export const ROLES = ['viewer', 'engineer', 'reviewer', 'admin'];

function cookie(name) {
  const entry = document.cookie.split('; ').find(c => c.startsWith(`${name}=`));
  return entry ? decodeURIComponent(entry.slice(name.length + 1)) : '';
}

export async function request(path, { method = 'GET', json, form, headers = {} } = {}) {
  const init = { method, credentials: 'same-origin', headers: { Accept: 'application/json', ...headers } };
  if (!SAFE_METHODS.includes(method)) init.headers['X-CSRF-Token'] = cookie('flightid_csrf');
  if (json !== undefined) {
    init.body = JSON.stringify(json);
    init.headers['Content-Type'] = 'application/json';
  } else if (form) {
    init.body = form;
  }
  const res = await fetch(path, init);
  const body = await parse(res);
  if (!res.ok) {
    if (res.status === 401 && !path.startsWith('/api/auth/')) {
      signedIn = null;
      window.dispatchEvent(new Event('flightid:signed-out'));  // the router shows the login view
    }
    throw new ApiError(res.status, typeof body === 'object' ? body : { detail: String(body), status: res.status });
  }
  return { body, res };
}

export async function get(path) {
  return (await request(path)).body;
}

export async function post(path, json, headers) {
  return (await request(path, { method: 'POST', json, headers })).body;
}

// The signed-in user ({name, role, via}) or null; asked once, until signIn/signOut.
let signedIn;
export async function currentUser() {
  if (signedIn === undefined) signedIn = (await get('/api/auth/me')).user;
  return signedIn;
}

export function can(user, role) {
  return !!user && ROLES.indexOf(user.role) >= ROLES.indexOf(role);
}

export async function signIn(credentials) {
  signedIn = (await post('/api/auth/login', credentials)).user;
  return signedIn;
}

export async function signOut() {
  await request('/api/auth/logout', { method: 'POST' });
  signedIn = null;
}
