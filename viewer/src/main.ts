// manikin's browser player: loads a result (`motion.glb` and `motion.json`) and plays it, with
// play/pause, a timeline to scrub, playback speed, an orbit camera, display options and plots.
// It only plays files; it plans nothing.

import "./style.css";
import { frameAt, loadResult, type MotionFile } from "./data";
import { Plots } from "./plots";
import { View } from "./scene";

const byId = <T extends HTMLElement>(id: string): T => {
  const el = document.getElementById(id);
  if (el === null) throw new Error(`the page has no #${id}`);
  return el as T;
};

/** The largest utilization of each link's DOFs at time `t` (links without data are absent). */
function utilizationByLink(motion: MotionFile, t: number): Map<string, number> {
  const { k, u } = frameAt(motion.frames, t);
  const a = motion.frames[k];
  const b = motion.frames[Math.min(k + 1, motion.frames.length - 1)];
  const out = new Map<string, number>();
  if (a === undefined || b === undefined) return out;
  motion.dofs.forEach((d, i) => {
    const ua = a.utilization[i];
    const ub = b.utilization[i];
    if (ua === null || ua === undefined || ub === null || ub === undefined) return;
    const v = ua + u * (ub - ua);
    out.set(d.link, Math.max(out.get(d.link) ?? 0, v));
  });
  return out;
}

function showError(e: unknown): void {
  const box = byId<HTMLDivElement>("message");
  box.hidden = false;
  box.textContent = e instanceof Error ? e.message : String(e);
  byId("title").textContent = "could not load the result";
  document.body.dataset.state = "error";
}

async function start(): Promise<void> {
  const result = await loadResult();
  const motion = result.motion;
  const view = await View.load(byId<HTMLCanvasElement>("view"), result.glb);
  byId("title").textContent = `${motion.task} (${result.source})`;
  const verified = motion.verification?.verified;
  byId("status").textContent =
    motion.status === "solved"
      ? `${motion.frames.length} frames, ${verified ? "verified collision-free" : "NOT verified"}`
      : `${motion.status}: ${motion.message ?? ""}`;

  const timeline = byId<HTMLInputElement>("timeline");
  const clock = byId("clock");
  const play = byId<HTMLButtonElement>("play");
  const speed = byId<HTMLSelectElement>("speed");
  const transparent = byId<HTMLInputElement>("obstacles-transparent");
  const collision = byId<HTMLInputElement>("show-collision");
  const colour = byId<HTMLInputElement>("colour-utilization");
  const hasStrength = motion.frames.some((f) => f.utilization.some((u) => u !== null));
  colour.disabled = !hasStrength;
  byId("legend").hidden = !hasStrength;

  const plots = new Plots(motion, {
    angles: byId("plot-angles"),
    utilization: byId("plot-utilization"),
    clearance: byId("plot-clearance"),
  });

  const duration = view.duration;
  timeline.max = String(duration);
  timeline.step = String(Math.max(duration / 1000, 1e-4));
  let t = 0;
  let playing = false;
  let last = performance.now();

  const draw = (): void => {
    view.setTime(t);
    view.colourLinks(hasStrength && colour.checked ? utilizationByLink(motion, t) : null);
    plots.setTime(t);
    timeline.value = String(t);
    clock.textContent = `${t.toFixed(2)} / ${duration.toFixed(2)} s`;
    view.render();
    document.body.dataset.holds = String(view.holdsShown());
    document.body.dataset.time = t.toFixed(4);
  };
  const setPlaying = (on: boolean): void => {
    playing = on && duration > 0;
    play.innerHTML = playing ? "&#10074;&#10074;" : "&#9654;";
    play.setAttribute("aria-label", playing ? "pause" : "play");
    last = performance.now();
  };

  play.addEventListener("click", () => {
    if (!playing && t >= duration) t = 0;
    setPlaying(!playing);
  });
  timeline.addEventListener("input", () => {
    setPlaying(false);
    t = Number(timeline.value);
    draw();
  });
  transparent.addEventListener("change", () => {
    view.setObstaclesTransparent(transparent.checked);
    draw();
  });
  collision.addEventListener("change", () => {
    view.setCollisionShapesVisible(collision.checked);
    draw();
  });
  colour.addEventListener("change", draw);
  window.addEventListener("keydown", (e) => {
    if (e.key === " " && e.target === document.body) {
      e.preventDefault();
      play.click();
    }
  });
  new ResizeObserver(() => {
    view.resize();
    draw();
  }).observe(view.renderer.domElement);

  const tick = (now: number): void => {
    if (playing) {
      // The frame's timestamp can precede the moment play was pressed: never step back.
      t = Math.max(0, t + (Math.max(0, now - last) / 1000) * Number(speed.value));
      if (t >= duration) {
        t = duration;
        setPlaying(false);
      }
      draw();
    }
    last = now;
    requestAnimationFrame(tick);
  };
  view.resize();
  draw();
  requestAnimationFrame(tick);
  document.body.dataset.state = "ready";
  document.body.dataset.collisionShapes = String(view.collisionShapeCount);
  document.body.dataset.holdMarkers = String(view.holdMarkers.length);
  document.body.dataset.plots = String(plots.count);
}

start().catch(showError);
