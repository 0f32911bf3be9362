// Small DOM helpers: h() builds elements, table() builds an accessible table.

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') el.className = v;
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'text') el.textContent = v;
    else el.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat(Infinity)) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export function fmt(x, digits = 3) {
  if (x === null || x === undefined || x === '') return '—';
  if (typeof x !== 'number') return String(x);
  if (!Number.isFinite(x)) return String(x);
  if (x !== 0 && (Math.abs(x) >= 1e5 || Math.abs(x) < 1e-3)) return x.toExponential(digits - 1);
  return Number(x.toPrecision(digits)).toString();
}

// columns: [{key, label, num, cell(row) -> node|string, cls(row) -> class}]
export function table(columns, rows, { caption, rowClass, id } = {}) {
  return h('table', { id },
    caption ? h('caption', {}, caption) : null,
    h('thead', {}, h('tr', {}, columns.map(c => h('th', { scope: 'col', class: c.num ? 'num' : null }, c.label)))),
    h('tbody', {}, rows.map(r => h('tr', { class: rowClass ? rowClass(r) : null },
      columns.map(c => h('td', { class: [c.num ? 'num' : '', c.cls ? c.cls(r) || '' : ''].join(' ').trim() || null },
        c.cell ? c.cell(r) : (c.num ? fmt(r[c.key]) : (r[c.key] ?? '—'))))))));
}

export function badge(status) {
  return h('span', { class: `badge ${status}` }, status === 'none' ? 'no model' : status);
}

export function problemBox(err, title = 'Problem') {
  const problems = err.problems || [{ message: err.message }];
  return h('div', { class: 'problem', role: 'alert' },
    h('strong', {}, `${title}: ${err.problem?.title || ''} ${err.status || ''}`.trim()),
    h('ul', {}, problems.map(p => h('li', {}, describeProblem(p)))));
}

export function describeProblem(p) {
  const where = [];
  if (p.file) where.push(`file ${p.file}`);
  if (p.row != null) where.push(`row ${p.row}`);
  if (p.column) where.push(`column '${p.column}'`);
  if (p.channel && p.channel !== p.column) where.push(`channel '${p.channel}'`);
  if (p.field) where.push(`field '${p.field}'`);
  return `${where.length ? where.join(', ') + ': ' : ''}${p.message || p.detail || ''}${p.code ? ` [${p.code}]` : ''}`;
}
