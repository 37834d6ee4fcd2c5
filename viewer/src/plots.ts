// The plots over time: joint angles of the DOFs that move, strength utilization of the DOFs
// with capacity data, and clearance; each with a cursor line that follows the timeline.

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";
import type { MotionFile } from "./data";

/** A plot and its timeline cursor. */
interface Plot {
  chart: uPlot;
  cursor: HTMLDivElement;
}

const palette = (i: number, n: number): string => `hsl(${Math.round((360 * i) / Math.max(1, n))}, 65%, 42%)`;

function makePlot(
  host: HTMLElement,
  times: number[],
  series: { label: string; values: (number | null)[] }[],
  yLabel: string,
): Plot {
  const width = Math.max(240, host.clientWidth - 8);
  const opts: uPlot.Options = {
    width,
    height: 150,
    legend: { show: series.length <= 12 },
    scales: { x: { time: false } },
    axes: [{ label: "time (s)", size: 36 }, { label: yLabel, size: 50 }],
    series: [
      { label: "t (s)" },
      ...series.map((s, i) => ({ label: s.label, stroke: palette(i, series.length), width: 1.5, spanGaps: false })),
    ],
  };
  const data: uPlot.AlignedData = [times, ...series.map((s) => s.values)];
  const chart = new uPlot(opts, data, host);
  const cursor = document.createElement("div");
  cursor.className = "timeline-cursor";
  chart.over.appendChild(cursor);
  return { chart, cursor };
}

/** The three plots of a motion. */
export class Plots {
  private readonly plots: Plot[] = [];

  constructor(motion: MotionFile, hosts: { angles: HTMLElement; utilization: HTMLElement; clearance: HTMLElement }) {
    const times = motion.frames.map((f) => f.time_s);
    const moving = motion.dofs
      .map((d, i) => ({ d, i }))
      .filter(({ i }) => {
        const v = motion.frames.map((f) => f.q_deg[i] ?? 0);
        return Math.max(...v) - Math.min(...v) > 0.5;
      });
    this.plots.push(
      makePlot(
        hosts.angles,
        times,
        moving.map(({ d, i }) => ({ label: d.name, values: motion.frames.map((f) => f.q_deg[i] ?? null) })),
        "deg",
      ),
    );
    const withData = motion.dofs
      .map((d, i) => ({ d, i }))
      .filter(({ i }) => motion.frames.some((f) => f.utilization[i] !== null && f.utilization[i] !== undefined));
    if (withData.length > 0) {
      this.plots.push(
        makePlot(
          hosts.utilization,
          times,
          withData.map(({ d, i }) => ({ label: d.name, values: motion.frames.map((f) => f.utilization[i] ?? null) })),
          "ratio",
        ),
      );
    } else {
      const p = document.createElement("p");
      p.className = "empty";
      p.textContent = "no DOF of this figure has strength data";
      hosts.utilization.appendChild(p);
    }
    // Clearance to the obstacles apart from the height above the floor (mostly a shin's).
    const split = motion.frames.some((f) => typeof f.obstacle_clearance_m === "number");
    const series = split
      ? [
          { label: "to obstacles", values: motion.frames.map((f) => f.obstacle_clearance_m ?? null) },
          { label: "above the floor", values: motion.frames.map((f) => f.floor_clearance_m ?? null) },
        ]
      : [{ label: "clearance", values: motion.frames.map((f) => f.clearance_m) }];
    this.plots.push(makePlot(hosts.clearance, times, series, "m"));
  }

  /** Moves every plot's cursor line to time `t` (s). */
  setTime(t: number): void {
    for (const p of this.plots) {
      const x = p.chart.valToPos(t, "x");
      p.cursor.style.transform = `translateX(${x.toFixed(1)}px)`;
    }
  }

  /** How many plots are drawn. */
  get count(): number {
    return this.plots.length;
  }
}
