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

const finite = (x: unknown): x is number => typeof x === "number" && Number.isFinite(x);

/** Why `x` is not a list of `n` finite numbers (`null` entries allowed with `nullOk`), or
 * `null` when it is. */
function notNumbers(x: unknown, n: number, nullOk = false): string | null {
  if (!Array.isArray(x)) return `is ${x === null ? "null" : typeof x}, not a list`;
  if (x.length !== n) return `has ${x.length} values, not ${n}`;
  const bad = x.findIndex((v) => !(finite(v) || (nullOk && v === null)));
  return bad < 0 ? null : `[${bad}] is ${JSON.stringify(x[bad])}, not a finite number`;
}

/** The file as the player reads it, or an error naming the key that is not what `manikin plan`
 * writes and what was expected. */
export function checkMotion(m: unknown): MotionFile {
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
  if (typeof f.task !== "string") throw new Error("motion.json: `task` is missing or not a string");
  const n = f.dofs.length;
  f.dofs.forEach((d: unknown, i) => {
    const e = d as Partial<DofEntry> | null;
    if (e === null || typeof e !== "object" || typeof e.name !== "string" || typeof e.link !== "string") {
      throw new Error(`motion.json: \`dofs[${i}]\` has no \`name\` and \`link\``);
    }
  });
  let last = -Infinity;
  f.frames.forEach((fr: unknown, i) => {
    const x = fr as Partial<Frame> | null;
    const at = `motion.json: \`frames[${i}]`;
    if (x === null || typeof x !== "object") throw new Error(`${at}\` is not an object`);
    if (!finite(x.time_s)) throw new Error(`${at}.time_s\` is ${JSON.stringify(x.time_s)}, not a finite number`);
    if (x.time_s < last) throw new Error(`${at}.time_s\` (${x.time_s}) is before the frame before it`);
    last = x.time_s;
    const q = notNumbers(x.q_deg, n);
    if (q) throw new Error(`${at}.q_deg\` ${q} (the file lists ${n} DOFs)`);
    const r = notNumbers(x.root, 6);
    if (r) throw new Error(`${at}.root\` ${r}`);
    if (!(finite(x.clearance_m) || x.clearance_m === null)) {
      throw new Error(`${at}.clearance_m\` is ${JSON.stringify(x.clearance_m)}, not a finite number`);
    }
    for (const k of ["torque_nm", "utilization"] as const) {
      const w = notNumbers(x[k], n, true);
      if (w) throw new Error(`${at}.${k}\` ${w}`);
    }
  });
  return f as MotionFile;
}

/** `glb` as the player reads it, or an error saying why it is not a whole binary glTF 2.0 file. */
export function checkGlb(glb: ArrayBuffer): ArrayBuffer {
  const head = new DataView(glb, 0, Math.min(12, glb.byteLength));
  const magic = glb.byteLength >= 4 ? head.getUint32(0, true) : 0;
  if (magic !== 0x46546c67) throw new Error("motion.glb is not a binary glTF file (it does not start with `glTF`)");
  if (glb.byteLength < 12) throw new Error(`motion.glb is ${glb.byteLength} bytes: too short for its header`);
  const version = head.getUint32(4, true);
  if (version !== 2) throw new Error(`motion.glb is glTF version ${version}; the player reads version 2`);
  const declared = head.getUint32(8, true);
  if (declared !== glb.byteLength) {
    throw new Error(`motion.glb is ${glb.byteLength} bytes but its header says ${declared}: it was cut short or added to`);
  }
  return glb;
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
    return { motion: checkMotion(e.motion), glb: checkGlb(base64ToBuffer(e.glb_base64)), source: "embedded" };
  }
  let dir = new URLSearchParams(window.location.search).get("dir") ?? "result/";
  if (!dir.endsWith("/")) dir += "/";
  const [m, g] = await Promise.all([fetchOk(dir + "motion.json"), fetchOk(dir + "motion.glb")]);
  return { motion: checkMotion(await m.json()), glb: checkGlb(await g.arrayBuffer()), source: dir };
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
