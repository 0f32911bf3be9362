// Thin client of the flightid REST API. Errors are RFC 9457 problem documents: ApiError keeps it.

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

export async function request(path, { method = 'GET', json, form, headers = {} } = {}) {
  const init = { method, headers: { Accept: 'application/json', ...headers } };
  if (json !== undefined) {
    init.body = JSON.stringify(json);
    init.headers['Content-Type'] = 'application/json';
  } else if (form) {
    init.body = form;
  }
  const res = await fetch(path, init);
  const body = await parse(res);
  if (!res.ok) {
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
