"""Reads a ``motion.glb`` with nothing but the file: its nodes, the exact shapes in their
``extras.collision``, the allowed pairs, and the animation, sampled at every frame and between
frames. The report's renders draw from it, and the end-to-end tests verify planned motions
with coal from it (the file alone, not the planner's own data)."""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

COMPONENTS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}


class GlbError(Exception):
    """A ``motion.glb`` that is not a complete glTF 2.0 binary."""


DTYPES = {5126: np.float32, 5125: np.uint32}


@dataclass
class Glb:
    gltf: dict[str, Any]
    bin: bytes
    names: list[str] = field(default_factory=list)

    @classmethod
    def read(cls, path: Path) -> Glb:
        """The file at ``path``; :class:`GlbError` when it is not a complete glTF 2.0 binary."""
        data = path.read_bytes()
        try:
            magic, version, length = struct.unpack_from("<4sII", data, 0)
            if magic != b"glTF" or version != 2 or length != len(data):
                raise GlbError(f"{path.name}: not a complete glTF 2.0 binary ({len(data)} bytes)")
            jlen, jtype = struct.unpack_from("<I4s", data, 12)
            if jtype != b"JSON":
                raise GlbError(f"{path.name}: the first chunk is not JSON")
            gltf = json.loads(data[20 : 20 + jlen])
            off = 20 + jlen
            blen, btype = struct.unpack_from("<I4s", data, off)
            if btype != b"BIN\0" or off + 8 + blen > len(data):
                raise GlbError(f"{path.name}: the binary chunk is missing or cut short")
        except (struct.error, ValueError) as e:
            raise GlbError(f"{path.name}: {e}") from None
        g = cls(gltf, data[off + 8 : off + 8 + blen])
        g.names = [n.get("name", "") for n in gltf["nodes"]]
        return g

    def accessor(self, i: int) -> np.ndarray:
        a = self.gltf["accessors"][i]
        v = self.gltf["bufferViews"][a["bufferView"]]
        dt = DTYPES[a["componentType"]]
        n = a["count"] * COMPONENTS[a["type"]]
        start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        arr = np.frombuffer(self.bin, dtype=dt, count=n, offset=start)
        return arr.reshape(a["count"], COMPONENTS[a["type"]]) if COMPONENTS[a["type"]] > 1 else arr

    def node_index(self, name: str) -> int:
        return self.names.index(name)

    def mesh_triangles(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """The node's own triangles (all primitives), in the node frame."""
        verts, tris = [], []
        base = 0
        for p in self.gltf["meshes"][self.gltf["nodes"][node]["mesh"]]["primitives"]:
            v = self.accessor(p["attributes"]["POSITION"]).astype(float)
            t = self.accessor(p["indices"]).reshape(-1, 3).astype(int)
            verts.append(v)
            tris.append(t + base)
            base += len(v)
        return np.vstack(verts), np.vstack(tris)

    def parents(self) -> dict[int, int]:
        out = {}
        for i, n in enumerate(self.gltf["nodes"]):
            for c in n.get("children", []):
                out[c] = i
        return out

    def times(self) -> np.ndarray:
        anim = self.gltf["animations"][0]
        return np.asarray(self.accessor(anim["samplers"][0]["input"]), dtype=float)

    def tracks(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """Per moving node (a link, a held object): translations (n, 3) and rotations xyzw (n, 4)
        at the frame times. (A sequence's hold markers are animated by scale alone, shown while
        they hold: :meth:`hold_times` gives when.)"""
        anim = self.gltf["animations"][0]
        out: dict[int, dict[str, np.ndarray]] = {}
        for ch in anim["channels"]:
            s = anim["samplers"][ch["sampler"]]
            out.setdefault(ch["target"]["node"], {})[ch["target"]["path"]] = np.asarray(
                self.accessor(s["output"]), dtype=float
            )
        return {
            k: (v["translation"], v["rotation"])
            for k, v in out.items()
            if "translation" in v and "rotation" in v
        }

    def hold_times(self) -> dict[str, tuple[float, float]]:
        """Per hold marker node (``hold:LINK`` or ``hold:LINK:N``): the times it holds from and to
        (s), from its ``extras.hold``."""
        out = {}
        for n in self.gltf["nodes"]:
            h = n.get("extras", {}).get("hold")
            if h is not None and "times_s" in h:
                out[n["name"]] = (float(h["times_s"][0]), float(h["times_s"][1]))
        return out

    def static_pose(self, node: int) -> np.ndarray:
        n = self.gltf["nodes"][node]
        m = np.eye(4)
        m[:3, :3] = quat_to_matrix(np.asarray(n.get("rotation", [0, 0, 0, 1]), float)[None])[0]
        m[:3, 3] = n.get("translation", [0, 0, 0])
        return m


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of unit quaternions (n, 4), xyzw."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """Spherical interpolation of quaternion rows (glTF's LINEAR rotation), short way round."""
    dot = np.sum(a * b, axis=1)
    b = np.where(dot[:, None] < 0, -b, b)
    dot = np.abs(dot).clip(-1, 1)
    th = np.arccos(dot)
    small = th < 1e-9
    sin = np.where(small, 1.0, np.sin(th))
    wa = np.where(small, 1 - s, np.sin((1 - s) * th) / sin)
    wb = np.where(small, s, np.sin(s * th) / sin)
    q = wa[:, None] * a + wb[:, None] * b
    return np.asarray(q / np.linalg.norm(q, axis=1, keepdims=True), dtype=float)


def sample_poses(translations: np.ndarray, rotations: np.ndarray, between: int = 3) -> np.ndarray:
    """4x4 poses at every frame and ``between`` evenly spaced points between consecutive frames."""
    n = len(translations)
    out_t, out_r = [], []
    for j in range(between + 1):
        s = j / (between + 1)
        if j == 0:
            out_t.append(translations)
            out_r.append(rotations)
        else:
            out_t.append((1 - s) * translations[:-1] + s * translations[1:])
            out_r.append(slerp(rotations[:-1], rotations[1:], s))
    # order: frame k, then its in-betweens
    t = np.zeros(((n - 1) * (between + 1) + 1, 3))
    r = np.zeros(((n - 1) * (between + 1) + 1, 4))
    t[:: between + 1] = out_t[0]
    r[:: between + 1] = out_r[0]
    for j in range(1, between + 1):
        t[j :: between + 1] = out_t[j]
        r[j :: between + 1] = out_r[j]
    m = np.tile(np.eye(4), (len(t), 1, 1))
    m[:, :3, :3] = quat_to_matrix(r)
    m[:, :3, 3] = t
    return m
