// Plot conventions shared by every view: colours (flight data / model / stitched model are the
// same everywhere), units on every axis, legends, Plotly's own image export button.

export const COLORS = {
  data: '#1b1f24',      // flight data: black, solid
  model: '#d62728',     // identified point model: red, dashed
  stitched: '#1f77b4',  // stitched model: blue, dash-dot
  truth: '#7f7f7f',
  band: 'rgba(31, 119, 180, 0.10)',
  accepted: '#2a8c3c', provisional: '#b27b00', rejected: '#c0392b', none: '#7d8590',
};
export const PALETTE = ['#1b1f24', '#1f77b4', '#ff7f0e', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#17becf', '#bcbd22'];
export const DASH = { data: 'solid', model: 'dash', stitched: 'dashdot', direct: 'dot', truth: 'dot' };
COLORS.direct = '#ff7f0e';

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

// Plotly.js (4.8 MB) loads async (index.html) while the view fetches its data; plots wait for it.
let ready = null;
export function plotlyReady() {
  if (window.Plotly) return Promise.resolve(window.Plotly);
  ready = ready || new Promise((resolve, reject) => {
    const tag = document.getElementById('plotly-js');
    tag.addEventListener('load', () => resolve(window.Plotly));
    tag.addEventListener('error', () => reject(new Error('Plotly.js could not be loaded from /vendor/plotly.min.js')));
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
  return [{ type: 'rect', xref: 'x', yref: 'paper', x0: band[0], x1: band[1], y0: 0, y1: 1, fillcolor: COLORS.band, line: { width: 0 }, layer: 'below' }];
}

// Frequency response (magnitude dB, phase deg, coherence) stacked on a log frequency axis.
// curves: [{name, kind, freq_radps, mag_db, phase_deg, coherence?}]; kinds data/model/stitched/
// direct have fixed styles, others (windows) take the palette.
export function bodeFigure(curves, { band, title, coherence = true, height } = {}) {
  const panels = [{ title: 'Magnitude (dB)' }, { title: 'Phase (deg)' }];
  if (coherence) panels.push({ title: 'Coherence (-)', range: [0, 1.05] });
  const layout = stackedLayout(panels, { title: 'Frequency (rad/s)', type: 'log', dtick: 'D2' }, { height: height || (coherence ? 470 : 360) });
  layout.shapes = bandShape(band);
  if (title) layout.title = { text: title, font: { size: 13 }, x: 0.01, y: 0.995 };
  layout.legend = { orientation: 'h', x: 0, y: -0.14, yanchor: 'top' };
  layout.margin = { l: 64, r: 12, t: title ? 34 : 14, b: 80 };
  const data = [];
  let other = 1;
  curves.forEach(c => {
    const ln = c.line || (c.kind in DASH ? line(c.kind) : { color: PALETTE[other++ % PALETTE.length], width: 1.2 });
    const common = { x: c.freq_radps, mode: 'lines', name: c.name, legendgroup: c.name, line: ln, type: 'scatter' };
    data.push({ ...common, y: c.mag_db, yaxis: 'y', hovertemplate: '%{x:.3g} rad/s<br>%{y:.2f} dB' });
    data.push({ ...common, y: c.phase_deg, yaxis: 'y2', showlegend: false, hovertemplate: '%{x:.3g} rad/s<br>%{y:.1f} deg' });
    if (coherence && c.coherence) data.push({ ...common, y: c.coherence, yaxis: 'y3', showlegend: false, hovertemplate: '%{x:.3g} rad/s<br>%{y:.3f}' });
  });
  return { data, layout };
}
