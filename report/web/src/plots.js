// Plots over time (uPlot): each with the replay's time cursor as a line,
// the run's events as marks on the time axis, and a click that moves the
// cursor there.
import uPlot from 'uplot';

export const kPalette = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd',
                         '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];

const kMarkerColor = {
  stall: '#d62728',
  replan: '#ff7f0e',
  mode: '#9467bd',
  collision: '#000000',
  arrival: '#2ca02c',
};

// Marks drawn on every time plot.
function markerPlugin(markers) {
  return {
    hooks: {
      draw: [(u) => {
        const ctx = u.ctx;
        const {top, height} = u.bbox;
        ctx.save();
        ctx.lineWidth = 1.5 * uPlot.pxRatio;
        ctx.font = `${10 * uPlot.pxRatio}px sans-serif`;
        // Labels only where there is room for them, staggered: a stall, its
        // replan and the mode change share an instant.
        const labels = u.bbox.width > 250 * uPlot.pxRatio;
        markers.forEach((m, k) => {
          const x = u.valToPos(m.t, 'x', true);
          if (!(x >= u.bbox.left && x <= u.bbox.left + u.bbox.width)) return;
          ctx.strokeStyle = kMarkerColor[m.type] || '#444';
          ctx.fillStyle = ctx.strokeStyle;
          ctx.setLineDash([4 * uPlot.pxRatio, 3 * uPlot.pxRatio]);
          ctx.beginPath();
          ctx.moveTo(x, top);
          ctx.lineTo(x, top + height);
          ctx.stroke();
          if (labels) {
            ctx.fillText(m.short, x + 3 * uPlot.pxRatio, top + (10 + 11 * (k % 4)) * uPlot.pxRatio);
          }
        });
        ctx.restore();
      }],
    },
  };
}

// Holds every time plot and moves their cursors together.
export class TimePlots {
  constructor(onPick) {
    this.plots = [];
    this.onPick = onPick;
  }

  // spec: {id, title, unit, series: [{label, values, dash, color, scale}],
  //        scales: {...}, width, height}
  add(container, t, spec, markers) {
    const box = document.createElement('div');
    box.className = 'plot';
    box.dataset.plot = spec.id;
    container.appendChild(box);
    const series = [{label: 't [s]'}];
    spec.series.forEach((s, i) => series.push({
      label: s.label,
      stroke: s.color || kPalette[i % kPalette.length],
      dash: s.dash,
      width: s.width || 1.5,
      scale: s.scale || 'y',
      points: {show: false},
    }));
    const axes = [{label: 't [s]'}, {label: spec.unit || '', scale: 'y'}];
    if (spec.secondUnit) {
      axes.push({label: spec.secondUnit, scale: 'y2', side: 1, grid: {show: false}});
    }
    const u = new uPlot({
      title: spec.title,
      width: spec.width || 400,
      height: spec.height || 220,
      series,
      axes,
      scales: {x: {time: false}, ...(spec.scales || {})},
      legend: {show: spec.legend !== false, live: false},
      cursor: {drag: {x: true, y: false}},
      plugins: [markerPlugin(markers)],
    }, [t, ...spec.series.map((s) => s.values)], box);
    const cursor = document.createElement('div');
    cursor.className = 'time-cursor';
    u.over.appendChild(cursor);
    u.over.addEventListener('click', (e) => {
      this.onPick(u.posToVal(e.offsetX, 'x'));
    });
    this.plots.push({id: spec.id, title: spec.title, u, cursor});
    return u;
  }

  setTime(t) {
    for (const p of this.plots) {
      const x = p.u.valToPos(t, 'x');
      p.cursor.style.left = `${x}px`;
      p.cursor.style.display = Number.isFinite(x) ? 'block' : 'none';
    }
  }

  // What the browser test reads: each plot's series labels and points.
  describe() {
    return this.plots.map((p) => ({
      id: p.id,
      title: p.title,
      series: p.u.series.slice(1).map((s) => s.label),
      points: p.u.data[0].length,
    }));
  }
}

// A bar chart of categories (bench: success, failure causes), with uPlot's
// bars path builder.
export function barChart(container, title, labels, series, unit) {
  const box = document.createElement('div');
  box.className = 'plot';
  container.appendChild(box);
  const x = labels.map((_, i) => i);
  const bars = uPlot.paths.bars({size: [0.6, 60]});
  const u = new uPlot({
    title,
    width: 560,
    height: 240,
    legend: {show: false},
    scales: {
      x: {time: false, range: [-0.5, labels.length - 0.5]},
      y: {range: (self, min, max) => [0, max > 0 ? 1.1 * max : 1]},
    },
    axes: [
      {values: (self, ticks) => ticks.map((i) => labels[i] ?? ''), space: 30},
      {label: unit},
    ],
    series: [{label: 'category'}, ...series.map((s, i) => ({
      label: s.label,
      fill: kPalette[i % kPalette.length] + 'aa',
      stroke: kPalette[i % kPalette.length],
      paths: bars,
      points: {show: false},
    }))],
  }, [x, ...series.map((s) => s.values)], box);
  return u;
}
