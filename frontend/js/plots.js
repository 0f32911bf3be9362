// Plot conventions shared by every view: colours (flight data / model / stitched model are the
// same everywhere), units on every axis, legends, Plotly's own image export button.

export const COLORS = {
  data: '#1b1f24',      // flight data: black, solid
  input: '#6b5b95',     // measured input (surface) under the outputs: purple, solid
  model: '#d62728',     // identified point model: red, dashed
  stitched: '#1f77b4',  // stitched model: blue, dash-dot
  truth: '#7f7f7f',
  band: 'rgba(31, 119, 180, 0.10)',
  accepted: '#2a8c3c', provisional: '#b27b00', rejected: '#c0392b', none: '#7d8590',
};
export const PALETTE = ['#1b1f24', '#1f77b4', '#ff7f0e', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22'];
export const DASH = { data: 'solid', model: 'dash', stitched: 'dashdot', direct: 'dot', truth: 'dot', input: 'solid', light: 'solid', light_model: 'dash' };
COLORS.direct = '#ff7f0e';
COLORS.light = '#ff7f0e';        // the other (light) loading's flight data and model: orange
COLORS.light_model = '#e8590c';

export function line(kind) {
  return { color: COLORS[kind] || COLORS.data, dash: DASH[kind] || 'solid', width: kind === 'data' ? 1.6 : 2 };
}

const BASE = {
  font: { size: 12, family: 'system-ui, "DejaVu Sans", sans-serif' },
  margin: { l: 72, r: 16, t: 36, b: 48 },
  legend: { orientation: 'h', x: 0, y: 1.02, yanchor: 'bottom' },
  hovermode: 'closest',
  showlegend: true,  // also for one trace: the legend says what it is
  paper_bgcolor: '#fff',
  plot_bgcolor: '#fff',
};

export function config(filename) {
  return {
    displaylogo: false,
    responsive: true,
    toImageButtonOptions: { format: 'png', filename: filename || 'flightid-plot', scale: 2 },
    modeBarButtonsToRemove: ['lasso2d', 'select2d', 'sendChartToCloud'],  // offline tool: no cloud upload
  };
}

function axisDefaults(layout) {
  for (const [k, ax] of Object.entries(layout)) {
    if (/^[xy]axis\d*$/.test(k)) {
      ax.showline = true; ax.linecolor = '#888'; ax.mirror = true;
      ax.gridcolor = ax.gridcolor || '#e5e8eb'; ax.zeroline = ax.zeroline ?? false;
      if (typeof ax.title === 'string') ax.title = { text: ax.title };
    }
  }
  return layout;
}

// Plotly.js (the cartesian bundle, 1.5 MB, frontend/vendor/) is fetched early by the preload in
// index.html but compiled only when a view first draws: views without plots (jobs, upload) never
// pay for it, and tables and the "loading plot…" placeholders show first.
export const PLOTLY_URL = '/vendor/plotly/plotly-cartesian-4.1.1.min.js';
let ready = null;
export function plotlyReady() {
  if (window.Plotly) return Promise.resolve(window.Plotly);
  ready = ready || new Promise((resolve, reject) => {
    const tag = document.createElement('script');
    tag.src = PLOTLY_URL;
    tag.id = 'plotly-js';
    tag.addEventListener('load', () => resolve(window.Plotly));
    tag.addEventListener('error', () => { ready = null; reject(new Error(`Plotly.js could not be loaded from ${PLOTLY_URL}`)); });
    document.head.append(tag);
  });
  return ready;
}

// Draw a figure; the first one of a page marks 'flightid:first-plot' (bench_frontend.py reads it).
export async function plot(el, data, layout, filename) {
  const full = axisDefaults({ ...BASE, ...layout });
  const Plotly = await plotlyReady();
  await Plotly.newPlot(el, data, full, config(filename || el.id));
  if (!performance.getEntriesByName('flightid:first-plot').length) performance.mark('flightid:first-plot');
  return el;
}

// Stacked panels sharing one x axis (zoom on one zooms all): panels = [{title, type, range}],
// returns layout; trace i of panel k uses yaxis `y${k+1}`.
export function stackedLayout(panels, xaxis, { gap = 0.04, height } = {}) {
  const n = panels.length;
  const each = (1 - gap * (n - 1)) / n;
  const layout = { height: height || Math.max(300, 170 * n + 80), xaxis: { ...xaxis, anchor: `y${n === 1 ? '' : n}` } };
  panels.forEach((p, k) => {
    const top = 1 - k * (each + gap);
    layout[k === 0 ? 'yaxis' : `yaxis${k + 1}`] = { title: { text: p.title }, domain: [top - each, top], type: p.type, range: p.range, autorange: p.range ? false : true };
  });
  return layout;
}

export function yref(k) { return k === 0 ? 'y' : `y${k + 1}`; }

// Shaded frequency band (fit range) behind the panels of a stacked plot.
export function bandShape(band) {
  if (!band || band.length !== 2) return [];
  return [{ type: 'rect', xref: 'x', yref: 'paper', x0: band[0], x1: band[1], y0: 0, y1: 1, fillcolor: COLORS.band, line: { width: 0 }, layer: 'below', name: 'fit band' }];
}

// CIFER conventions (docs/method.md): every frequency axis spans the same decades with the same
// ticks, so plots side by side read alike; coherence carries its 0.6 guideline.
export const FREQ_RANGE_RADPS = [0.1, 100];
export const COHERENCE_MIN = 0.6;

export function freqAxis(range = FREQ_RANGE_RADPS) {
  const lo = Math.floor(Math.log10(range[0])), hi = Math.ceil(Math.log10(range[1]));
  const tickvals = [];
  for (let e = lo; e <= hi; e++) tickvals.push(Number((10 ** e).toPrecision(1)));
  return { title: 'Frequency (rad/s)', type: 'log', range: [Math.log10(range[0]), Math.log10(range[1])], autorange: false,
    tickmode: 'array', tickvals, ticktext: tickvals.map(String) };
}

export function coherenceGuide(yref) {
  return { type: 'line', xref: 'paper', x0: 0, x1: 1, yref, y0: COHERENCE_MIN, y1: COHERENCE_MIN, name: 'coherence guideline',
    line: { color: '#c0392b', width: 1.2, dash: 'dash' }, layer: 'above' };
}

// Phase unwrapped along each curve, then every curve moved by whole turns onto the branch of the
// first one at their first common frequency, so overlaid curves never sit 360 deg apart.
export function unwrapDeg(phase) {
  if (!phase) return phase;
  const out = [];
  let shift = 0, prev = null;
  for (const v of phase) {
    if (v === null || v === undefined) { out.push(v); continue; }
    if (prev !== null) shift -= 360 * Math.round((v + shift - prev) / 360);
    out.push(v + shift);
    prev = v + shift;
  }
  return out;
}

function phaseAt(freq, phase, f0) {
  let best = null, dist = Infinity;
  freq.forEach((f, i) => { if (phase[i] != null && Math.abs(Math.log(f / f0)) < dist) { dist = Math.abs(Math.log(f / f0)); best = phase[i]; } });
  return best;
}

export function alignPhases(curves) {
  const withPhase = curves.filter(c => c.phase_deg && c.phase_deg.length && c.freq_radps && c.freq_radps.length);
  if (!withPhase.length) return curves;
  const f0 = Math.max(...withPhase.map(c => Math.min(...c.freq_radps)));
  const unwrapped = new Map(withPhase.map(c => [c, unwrapDeg(c.phase_deg)]));
  const ref = phaseAt(withPhase[0].freq_radps, unwrapped.get(withPhase[0]), f0);
  return curves.map(c => {
    if (!unwrapped.has(c)) return c;
    const ph = unwrapped.get(c);
    const here = phaseAt(c.freq_radps, ph, f0);
    const turns = ref === null || here === null ? 0 : Math.round((ref - here) / 360);
    return { ...c, phase_deg: ph.map(v => (v == null ? v : v + 360 * turns)) };
  });
}

// Frequency response (magnitude dB, phase deg, coherence) stacked on a log frequency axis.
// curves: [{name, kind, freq_radps, mag_db, phase_deg, coherence?}]; kinds data/model/stitched/
// direct have fixed styles, others (windows) take the palette. unit: the response's unit
// ('(deg/s)/deg'), shown in the magnitude title.
export function bodeFigure(curves, { band, title, coherence = true, height, unit, range } = {}) {
  const hasCoherence = coherence && curves.some(c => c.coherence);
  const panels = [{ title: unit ? `Magnitude (dB)<br>${unit}` : 'Magnitude (dB)' }, { title: 'Phase (deg)' }];
  if (hasCoherence) panels.push({ title: 'Coherence (-)', range: [0, 1.05] });
  const layout = stackedLayout(panels, freqAxis(range), { height: height || (hasCoherence ? 470 : 360) });
  layout.shapes = [...bandShape(band), ...(hasCoherence ? [coherenceGuide('y3')] : [])];
  if (title) layout.title = { text: title, font: { size: 13 }, x: 0.01, y: 0.995 };
  layout.legend = { orientation: 'h', x: 0, y: -0.14, yanchor: 'top' };
  layout.margin = { l: 72, r: 12, t: title ? 34 : 14, b: 80 };
  const data = [];
  let other = 1;
  alignPhases(curves).forEach(c => {
    const ln = c.line || (c.kind in DASH ? line(c.kind) : { color: PALETTE[other++ % PALETTE.length], width: 1.2 });
    const common = { x: c.freq_radps, mode: 'lines', name: c.name, legendgroup: c.name, line: ln, type: 'scatter' };
    data.push({ ...common, y: c.mag_db, yaxis: 'y', hovertemplate: '%{x:.3g} rad/s<br>%{y:.2f} dB' });
    data.push({ ...common, y: c.phase_deg, yaxis: 'y2', showlegend: false, hovertemplate: '%{x:.3g} rad/s<br>%{y:.1f} deg' });
    if (hasCoherence && c.coherence) data.push({ ...common, y: c.coherence, yaxis: 'y3', showlegend: false, hovertemplate: '%{x:.3g} rad/s<br>%{y:.3f}' });
  });
  return { data, layout };
}

// Title on the first line of the top margin, the legend on the second, just above the panels.
export function topTitleAndLegend(layout, title) {
  if (title) layout.title = { text: title, font: { size: 13 }, x: 0.01, xanchor: 'left', y: 0.995, yref: 'container', yanchor: 'top' };
  layout.margin = { l: 80, r: 12, t: 64, b: 48 };
  layout.legend = { orientation: 'h', x: 0, y: 1.0, yanchor: 'bottom' };
  return layout;
}

// Time histories stacked on one time axis: outputs on top, the inputs that drove them below
// (paper Figs. 17, 25). series: [{label, unit, traces: [{name, kind, y}]}]; one legend entry per name.
export function timeFigure(time_s, outputs, inputs, { title, height } = {}) {
  const panels = [...outputs, ...inputs];
  const layout = stackedLayout(panels.map(p => ({ title: `${p.label} (${p.unit})` })), { title: 'Time (s)' },
    { gap: 0.03, height: height || 95 * panels.length + 120 });
  topTitleAndLegend(layout, title);
  const seen = new Set();
  const data = panels.flatMap((p, k) => p.traces.map(t => {
    const first = !seen.has(t.name);
    seen.add(t.name);
    return { type: 'scatter', mode: 'lines', name: t.name, legendgroup: t.name, showlegend: first, x: time_s, y: t.y, yaxis: yref(k), line: line(t.kind) };
  }));
  if (inputs.length && outputs.length) {  // a thin rule between the output and the input panels
    const y = layout[`yaxis${outputs.length + 1}`].domain[1] + 0.012;
    layout.shapes = [{ type: 'line', xref: 'paper', x0: 0, x1: 1, yref: 'paper', y0: y, y1: y, line: { color: '#9aa4ae', width: 1, dash: 'dot' } }];
  }
  return { data, layout };
}
