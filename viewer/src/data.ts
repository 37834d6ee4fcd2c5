// What the player reads: a result directory's `motion.json` (DESIGN 10) and `motion.glb`, either
// fetched next to the page (`manikin view`) or embedded in the page (`manikin view
// --export-html`, a `<script id="manikin-data" type="application/json">` element).

/** One DOF as `motion.json` lists it. */
export interface DofEntry {
  name: string;
  joint: string;
  /** The link the DOF turns. */
  link: string;
  lower_deg: number;
  upper_deg: number;
}

/** One played-back frame. */
export interface Frame {
  time_s: number;
  /** `[x_m, y_m, z_m, heading_deg]`. */
  root: [number, number, number, number, number, number];
  q_deg: number[];
  clearance_m: number;
  /** Clearance to the scene's objects (m), and the lowest link's height above the floor. */
  obstacle_clearance_m?: number | null;
  floor_clearance_m?: number | null;
  torque_nm: number[];
  /** Required torque over capacity; `null` where the DOF has no strength data. */
  utilization: (number | null)[];
}

/** The parts of `motion.json` the player shows. */
export interface MotionFile {
  format: string;
  version: number;
  task: string;
  status: string;
  message?: string | null;
  dofs: DofEntry[];
  frames: Frame[];
  verification: { verified: boolean; method: string } | null;
  strength?: {
    peak: { dof: string; frame: number; utilization: number } | null;
    frames_over_capacity: number;
  };
}

/** A loaded result. */
export interface Result {
  motion: MotionFile;
  glb: ArrayBuffer;
  /** Where it came from, for the title bar. */
  source: string;
}

interface Embedded {
  motion: MotionFile;
  glb_base64: string;
}

function base64ToBuffer(b64: string): ArrayBuffer {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return bytes.buffer;
}

function checkMotion(m: unknown): MotionFile {
  const f = m as Partial<MotionFile> | null;
  if (f === null || typeof f !== "object" || f.format !== "manikin.motion") {
    throw new Error("motion.json is not a manikin motion file (its `format` is not manikin.motion)");
  }
  if (f.version !== 2) {
    throw new Error(`motion.json has version ${String(f.version)}; this player reads version 2`);
  }
  if (!Array.isArray(f.frames) || !Array.isArray(f.dofs)) {
    throw new Error("motion.json has no `frames` or `dofs` list");
  }
  return f as MotionFile;
}

async function fetchOk(url: string): Promise<Response> {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`cannot load ${url}: HTTP ${r.status}`);
  return r;
}

/** Loads the embedded result if the page has one, else `motion.json` and `motion.glb` from
 * the directory named by the `dir` query parameter (default `result/`). */
export async function loadResult(): Promise<Result> {
  const el = document.getElementById("manikin-data");
  if (el?.textContent) {
    const e = JSON.parse(el.textContent) as Embedded;
    return { motion: checkMotion(e.motion), glb: base64ToBuffer(e.glb_base64), source: "embedded" };
  }
  let dir = new URLSearchParams(window.location.search).get("dir") ?? "result/";
  if (!dir.endsWith("/")) dir += "/";
  const [m, g] = await Promise.all([fetchOk(dir + "motion.json"), fetchOk(dir + "motion.glb")]);
  return { motion: checkMotion(await m.json()), glb: await g.arrayBuffer(), source: dir };
}

/** The index of the last frame at or before `t` (s), and how far (0..1) towards the next. */
export function frameAt(frames: Frame[], t: number): { k: number; u: number } {
  let lo = 0;
  let hi = frames.length - 1;
  if (hi <= 0) return { k: 0, u: 0 };
  const last = frames[hi];
  if (last !== undefined && t >= last.time_s) return { k: hi, u: 0 };
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    const f = frames[mid];
    if (f !== undefined && f.time_s <= t) lo = mid;
    else hi = mid;
  }
  const a = frames[lo];
  const b = frames[lo + 1];
  if (a === undefined || b === undefined || b.time_s <= a.time_s) return { k: lo, u: 0 };
  return { k: lo, u: Math.min(1, Math.max(0, (t - a.time_s) / (b.time_s - a.time_s))) };
}
