// The 3-D view: the figure and its scene from `motion.glb`, played by the file's own animation,
// with the display options (obstacles semi-transparent, exact collision shapes, links coloured
// by strength utilization). Nothing here plans or moves anything the file does not say.

import * as THREE from "three";
import { GLTFLoader, type GLTF } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { ConvexGeometry } from "three/examples/jsm/geometries/ConvexGeometry.js";

/** One exact shape of `extras.collision` (DESIGN 10), in its node's frame. */
type CollisionShape =
  | { type: "capsule"; a: number[]; b: number[]; radius: number }
  | { type: "sphere"; center: number[]; radius: number }
  | { type: "box"; center: number[]; half_extents: number[]; rotation: number[] }
  | { type: "convex"; points: number[][] }
  | { type: "mesh" };

const vec = (p: number[] | undefined): THREE.Vector3 =>
  new THREE.Vector3(p?.[0] ?? 0, p?.[1] ?? 0, p?.[2] ?? 0);

/** A wireframe of one exact collision shape, or `null` for a shape type we do not know. */
function shapeWire(s: CollisionShape, owner: THREE.Object3D): THREE.Object3D | null {
  let geom: THREE.BufferGeometry;
  const place = new THREE.Object3D();
  switch (s.type) {
    case "capsule": {
      const a = vec(s.a);
      const b = vec(s.b);
      const len = a.distanceTo(b);
      geom = new THREE.CapsuleGeometry(s.radius, len, 4, 12);
      place.position.copy(a).add(b).multiplyScalar(0.5);
      if (len > 1e-9) {
        const dir = b.clone().sub(a).normalize();
        place.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dir);
      }
      break;
    }
    case "sphere":
      geom = new THREE.SphereGeometry(s.radius, 16, 10);
      place.position.copy(vec(s.center));
      break;
    case "box": {
      const h = vec(s.half_extents);
      geom = new THREE.BoxGeometry(2 * h.x, 2 * h.y, 2 * h.z);
      place.position.copy(vec(s.center));
      const r = s.rotation;
      place.quaternion.set(r[0] ?? 0, r[1] ?? 0, r[2] ?? 0, r[3] ?? 1);
      break;
    }
    case "convex":
      geom = new ConvexGeometry(s.points.map(vec));
      break;
    case "mesh": {
      const m = owner instanceof THREE.Mesh ? owner : null;
      if (m === null) return null;
      geom = (m.geometry as THREE.BufferGeometry).clone();
      break;
    }
    default:
      return null;
  }
  const line = new THREE.LineSegments(
    new THREE.WireframeGeometry(geom),
    new THREE.LineBasicMaterial({ color: 0x1565c0, transparent: true, opacity: 0.7 }),
  );
  geom.dispose();
  place.add(line);
  place.name = "collision-shape";
  return place;
}

/** Utilization 0 -> green, 0.5 -> yellow, 1 and above -> red. */
export function utilizationColour(u: number, out: THREE.Color): THREE.Color {
  const x = Math.min(1, Math.max(0, u));
  return out.setHSL((1 - x) * (1 / 3), 0.85, 0.5);
}

/** The loaded 3-D view. */
export class View {
  readonly renderer: THREE.WebGLRenderer;
  readonly camera: THREE.PerspectiveCamera;
  readonly scene = new THREE.Scene();
  readonly controls: OrbitControls;
  readonly duration: number;
  private readonly mixer: THREE.AnimationMixer;
  private readonly action: THREE.AnimationAction | undefined;
  /** The node the camera follows (the root link) and where it was when last drawn. */
  private readonly follow: THREE.Object3D | undefined;
  private readonly followAt = new THREE.Vector3();
  /** Link name -> the link's meshes (each with a material of its own). */
  private readonly links = new Map<string, THREE.Mesh[]>();
  private readonly baseColour = new Map<string, THREE.Color>();
  private readonly obstacleMaterials: THREE.MeshStandardMaterial[] = [];
  private readonly collisionWires: THREE.Object3D[] = [];
  /** The markers drawn at the holds' places. */
  readonly holdMarkers: THREE.Object3D[] = [];

  private constructor(canvas: HTMLCanvasElement, gltf: GLTF) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio));
    this.scene.background = new THREE.Color(0xf3f4f6);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 2.0);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);
    this.scene.add(gltf.scene);

    const figure = gltf.scene.getObjectByName("figure");
    const obstacles = gltf.scene.getObjectByName("scene");
    const ownMaterials = (node: THREE.Object3D): THREE.Mesh[] => {
      const meshes: THREE.Mesh[] = [];
      node.traverse((o) => {
        if (o instanceof THREE.Mesh) {
          o.material = (o.material as THREE.MeshStandardMaterial).clone();
          meshes.push(o);
        }
      });
      return meshes;
    };
    figure?.children.forEach((c) => {
      const meshes = ownMaterials(c);
      const first = meshes[0];
      if (first !== undefined) {
        this.links.set(c.name, meshes);
        this.baseColour.set(c.name, (first.material as THREE.MeshStandardMaterial).color.clone());
      }
    });
    // Held objects move with their hand (the animation drives them): they stay opaque.
    const animated = new Set((gltf.animations[0]?.tracks ?? []).map((t) => t.name.split(".")[0]));
    obstacles?.children.forEach((c) => {
      if (c.name === "floor" || animated.has(c.name)) return;
      for (const m of ownMaterials(c)) this.obstacleMaterials.push(m.material as THREE.MeshStandardMaterial);
    });
    gltf.scene.traverse((o) => {
      const shapes = (o.userData as { collision?: CollisionShape[] }).collision;
      if (!Array.isArray(shapes)) return;
      for (const s of shapes) {
        const w = shapeWire(s, o);
        if (w !== null) {
          w.visible = false;
          o.add(w);
          this.collisionWires.push(w);
        }
      }
    });

    // Holds (a hand or foot held in the world, standing's two feet): a ring and a dot at each
    // hold's place, so that a viewer sees what keeps the figure up.
    const holds = gltf.scene.getObjectByName("holds");
    holds?.children.forEach((h) => {
      const marker = new THREE.Group();
      marker.name = "hold-marker";
      const colour = new THREE.MeshBasicMaterial({ color: 0x1d4ed8, depthTest: false, transparent: true, opacity: 0.85 });
      const ring = new THREE.Mesh(new THREE.TorusGeometry(0.06, 0.006, 8, 32), colour);
      ring.rotation.x = Math.PI / 2;
      marker.add(ring);
      marker.add(new THREE.Mesh(new THREE.SphereGeometry(0.015, 12, 8), colour));
      marker.renderOrder = 10;
      h.add(marker);
      this.holdMarkers.push(marker);
    });

    this.mixer = new THREE.AnimationMixer(gltf.scene);
    const clip = gltf.animations[0];
    this.duration = clip?.duration ?? 0;
    if (clip !== undefined) {
      this.action = this.mixer.clipAction(clip);
      this.action.setLoop(THREE.LoopOnce, 1);
      this.action.clampWhenFinished = true;
      this.action.play();
    }

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 200);
    this.controls = new OrbitControls(this.camera, canvas);
    this.follow = figure?.children[0];
    this.frame(figure ?? gltf.scene, obstacles);
    this.controls.addEventListener("change", () => this.render());
  }

  /** Parses `glb` and builds the view on `canvas`. */
  static async load(canvas: HTMLCanvasElement, glb: ArrayBuffer): Promise<View> {
    const gltf = await new GLTFLoader().parseAsync(glb, "");
    return new View(canvas, gltf);
  }

  /** Points the camera at the figure from behind its left shoulder (so that what it reaches
   * for is in view, not behind the camera), far enough to see it and what is near it. */
  private frame(figure: THREE.Object3D, obstacles: THREE.Object3D | undefined): void {
    this.setTime(0);
    const box = new THREE.Box3().setFromObject(figure);
    const centre = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3());
    let radius = Math.max(size.x, size.y, size.z, 0.5);
    if (obstacles !== undefined) {
      const all = new THREE.Box3().setFromObject(obstacles);
      const reach = all.isEmpty() ? 0 : all.getSize(new THREE.Vector3()).length() * 0.35;
      radius = Math.max(radius, Math.min(reach, 4 * radius));
    }
    this.controls.target.copy(centre);
    // The root link's forward (+X) on the floor, and its left (the file is Y up).
    const forward = new THREE.Vector3(1, 0, 0);
    if (this.follow !== undefined) forward.applyQuaternion(this.follow.getWorldQuaternion(new THREE.Quaternion()));
    forward.y = 0;
    if (forward.lengthSq() < 1e-9) forward.set(1, 0, 0);
    forward.normalize();
    const up = new THREE.Vector3(0, 1, 0);
    const left = new THREE.Vector3().crossVectors(up, forward);
    const offset = new THREE.Vector3()
      .addScaledVector(forward, -0.7)
      .addScaledVector(left, 1.5)
      .addScaledVector(up, 0.55)
      .multiplyScalar(radius * 0.8);
    this.camera.position.copy(centre).add(offset);
    this.camera.near = radius / 100;
    this.camera.far = radius * 100;
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  /** Sizes the drawing buffer to the canvas's box. */
  resize(): void {
    const c = this.renderer.domElement;
    const w = Math.max(1, c.clientWidth);
    const h = Math.max(1, c.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  /** How many hold markers show at the time last set: all of them, but in a sequence of moves
   * (the file scales a hold's node to 0 while its limb does not hold there). */
  holdsShown(): number {
    return this.holdMarkers.filter((m) => (m.parent?.scale.x ?? 1) > 0.5).length;
  }

  /** Poses the scene at time `t` (s) of the file's animation; the camera moves with the
   * figure when it walks (its orbit around the figure kept). */
  setTime(t: number): void {
    // A finished LoopOnce action is paused at its end: reset it, or setTime shows its start.
    if (this.action !== undefined) {
      this.action.reset();
      this.action.play();
    }
    this.mixer.setTime(Math.min(Math.max(0, t), this.duration));
    if (this.follow !== undefined) {
      const at = this.follow.getWorldPosition(new THREE.Vector3());
      at.y = this.followAt.y;
      if (this.followAt.lengthSq() > 0 || at.lengthSq() > 0) {
        const delta = at.clone().sub(this.followAt);
        this.camera.position.add(delta);
        this.controls.target.add(delta);
        this.controls.update();
      }
      this.followAt.copy(at);
    }
  }

  /** Colours each link by its largest utilization (`null`: base colour). */
  colourLinks(utilByLink: Map<string, number> | null): void {
    const c = new THREE.Color();
    for (const [name, meshes] of this.links) {
      const u = utilByLink?.get(name);
      const base = this.baseColour.get(name);
      for (const mesh of meshes) {
        const m = mesh.material as THREE.MeshStandardMaterial;
        if (u !== undefined) m.color.copy(utilizationColour(u, c));
        else if (base !== undefined) m.color.copy(base);
      }
    }
  }

  setObstaclesTransparent(on: boolean): void {
    for (const m of this.obstacleMaterials) {
      m.transparent = on;
      m.opacity = on ? 0.3 : 1;
      m.depthWrite = !on;
      m.needsUpdate = true;
    }
  }

  setCollisionShapesVisible(on: boolean): void {
    for (const w of this.collisionWires) w.visible = on;
  }

  /** How many exact collision shapes were rebuilt from the file. */
  get collisionShapeCount(): number {
    return this.collisionWires.length;
  }

  render(): void {
    this.renderer.render(this.scene, this.camera);
  }
}
