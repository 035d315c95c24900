// The dihedral-angle histogram of the statistics panel: an SVG bar chart of the 18 bins of
// 10 degrees that the mesher reports (stats.dihedralHistogram), beside the histogram before
// optimization when there is one (stats.dihedralHistogramBefore).

const NS = 'http://www.w3.org/2000/svg';

function el(name, attrs, text) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text !== undefined) e.textContent = text;
  return e;
}

/**
 * An SVG histogram of `counts` (bin i is [10 i, 10 i + 10) degrees). Bins wholly below
 * `sliverDeg` are drawn in the sliver colour; a bar's tooltip gives its count. With
 * `before` (the counts before optimization), each bin shows it as a grey bar on the left.
 * @param {number[]} counts
 * @param {number} sliverDeg
 * @param {number[]} [before]
 * @returns {SVGSVGElement}
 */
export function histogramSvg(counts, sliverDeg, before) {
  const W = 330;
  const H = 120;
  const left = 34;
  const bottom = 18;
  const top = 6;
  const n = counts.length;
  const max = Math.max(1, ...counts, ...(before || []));
  const bw = (W - left - 4) / n;
  const svg = el('svg', { viewBox: `0 0 ${W} ${H}`, role: 'img', 'aria-label': 'histogram of dihedral angles' });
  const plotH = H - bottom - top;
  svg.append(el('line', { x1: left, y1: H - bottom, x2: W - 4, y2: H - bottom, stroke: '#8a93a3' }));
  for (const frac of [0.5, 1]) {
    const y = H - bottom - plotH * frac;
    svg.append(el('line', { x1: left, y1: y, x2: W - 4, y2: y, stroke: '#e1e4ea' }));
    const label = Math.round(max * frac);
    svg.append(el('text', { x: left - 4, y: y + 4, 'text-anchor': 'end', 'font-size': 9, fill: '#5d6677' }, label >= 1e4 ? `${(label / 1000).toFixed(0)}k` : String(label)));
  }
  for (let i = 0; i < n; i++) {
    const h = (plotH * counts[i]) / max;
    const x = left + i * bw;
    const sliver = (i + 1) * 10 <= sliverDeg;
    // Before optimization: the left half of the bin, in grey.
    const half = before ? (bw - 1) / 2 : 0;
    if (before) {
      const hb = (plotH * before[i]) / max;
      const rb = el('rect', { x: x + 0.5, y: H - bottom - hb, width: half, height: Math.max(hb, before[i] > 0 ? 1 : 0), fill: '#a7aebb', 'data-before': before[i] });
      rb.append(el('title', {}, `${i * 10}°–${i * 10 + 10}°: ${before[i].toLocaleString('en-US')} angles before optimization`));
      svg.append(rb);
    }
    const r = el('rect', { x: x + 0.5 + half, y: H - bottom - h, width: bw - 1 - half, height: Math.max(h, counts[i] > 0 ? 1 : 0), fill: sliver ? '#e619e6' : '#2f6fde', 'data-bin': i });
    r.append(el('title', {}, `${i * 10}°–${i * 10 + 10}°: ${counts[i].toLocaleString('en-US')} angles${before ? ' after optimization' : ''}`));
    svg.append(r);
  }
  if (before) {
    svg.append(el('rect', { x: W - 150, y: top, width: 8, height: 8, fill: '#a7aebb' }));
    svg.append(el('text', { x: W - 138, y: top + 8, 'font-size': 9, fill: '#5d6677' }, 'refined'));
    svg.append(el('rect', { x: W - 96, y: top, width: 8, height: 8, fill: '#2f6fde' }));
    svg.append(el('text', { x: W - 84, y: top + 8, 'font-size': 9, fill: '#5d6677' }, 'optimized'));
  }
  for (let d = 0; d <= 180; d += 30) {
    svg.append(el('text', { x: left + (d / 10) * bw, y: H - 4, 'text-anchor': d === 180 ? 'end' : 'middle', 'font-size': 9, fill: '#5d6677' }, `${d}°`));
  }
  return svg;
}
