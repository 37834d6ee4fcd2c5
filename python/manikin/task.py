"""The Python API over the core: tasks, figures, check reports."""

from __future__ import annotations

import errno
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from manikin import _core
from manikin.files import write_atomic

FloatArray = npt.NDArray[np.float64]


class Figure:
    """An immutable figure: links, DOFs, limits, and its kinematics as numpy arrays."""

    def __init__(self, inner: _core.Figure) -> None:
        self._inner = inner

    @classmethod
    def human(cls, stature_m: float = 1.741, mass_kg: float = 73.0, sex: str = "male") -> Figure:
        """The default anthropometric human (de Leva 1996) for these body parameters."""
        return cls(_core.Figure.human(stature_m, mass_kg, sex))

    @classmethod
    def from_urdf(cls, path: str | Path) -> Figure:
        """A figure read from a URDF file (revolute and continuous joints; see the README)."""
        return cls._from_file(path, "urdf")

    @classmethod
    def from_mjcf(cls, path: str | Path) -> Figure:
        """A figure read from an MJCF (MuJoCo XML) file: the one body of its worldbody."""
        return cls._from_file(path, "mjcf")

    @classmethod
    def _from_file(cls, path: str | Path, fmt: str) -> Figure:
        if not Path(path).is_file():
            raise TaskFileNotFoundError(f"cannot open figure file `{path}`: no such file", path)
        return cls(_core.Figure.from_file(str(path), fmt))

    def to_urdf(self, path: str | Path, force: bool = False) -> list[Path]:
        """Writes the figure as URDF to ``path`` (its convex hulls as STL files in the folder
        ``<stem>_meshes`` beside it), for Pinocchio, MoveIt or MuJoCo; returns the files written.
        Refuses to replace existing files unless ``force``."""
        out = Path(path)
        mesh_dir = f"{out.stem}_meshes"
        text, meshes = self._inner.urdf(mesh_dir)
        files = [(out, text.encode())] + [(out.parent / n, b) for n, b in meshes]
        if not force:
            there = [str(p) for p, _ in files if p.exists() or p.is_symlink()]
            if there:
                raise FileExistsError(
                    f"{there[0]} exists ({len(there)} of the {len(files)} files would be replaced); "
                    "choose another path or pass force"
                )
        for p, data in files:
            write_atomic(p, data)
        return [p for p, _ in files]

    @property
    def link_names(self) -> list[str]:
        """Link names, parents first."""
        return list(self._inner.link_names)

    @property
    def parents(self) -> list[int]:
        """Index of each link's parent (-1 for the root)."""
        return list(self._inner.parents)

    @property
    def dof_names(self) -> list[str]:
        """DOF names, in the order of every angle vector."""
        return list(self._inner.dof_names)

    @property
    def limits(self) -> FloatArray:
        """Joint limits (n_dofs, 2), radians."""
        return self._inner.limits()

    @property
    def masses(self) -> FloatArray:
        """Link masses (kg)."""
        return self._inner.masses()

    @property
    def centers_of_mass(self) -> FloatArray:
        """Centres of mass in each link's frame (n_links, 3), metres."""
        return self._inner.centers_of_mass()

    @property
    def tips(self) -> FloatArray:
        """Each link's reference point in its frame (n_links, 3): where its targets are placed."""
        return self._inner.tips()

    @property
    def allowed_pairs(self) -> list[tuple[str, str]]:
        """Link pairs allowed to touch."""
        return list(self._inner.allowed_pairs)

    @property
    def posture_names(self) -> list[str]:
        """Names of the figure's postures."""
        return list(self._inner.posture_names)

    @property
    def standing_height_m(self) -> float:
        """Height of the root frame above the floor when standing (m)."""
        return float(self._inner.standing_height_m)

    def posture(self, name: str) -> FloatArray:
        """The angles (rad) of a named posture."""
        return self._inner.posture(name)

    def link_shapes(self, link: str) -> list[dict[str, Any]]:
        """The exact collision shapes of a link in its frame."""
        shapes: list[dict[str, Any]] = json.loads(self._inner.link_shapes_json(link))
        return shapes

    def forward_kinematics(
        self, q: npt.ArrayLike, root: tuple[float, float, float] | None = None
    ) -> FloatArray:
        """World-from-link transforms (n_links, 4, 4) for angles ``q`` (rad) and root ``(x, y, heading)``."""
        return self._inner.forward_kinematics(np.ascontiguousarray(q, dtype=np.float64), root)

    def point_jacobian(
        self,
        q: npt.ArrayLike,
        link: str,
        point: tuple[float, float, float],
        root: tuple[float, float, float] | None = None,
    ) -> FloatArray:
        """Jacobian (3, n_dofs) of a point given in ``link``'s frame."""
        return self._inner.point_jacobian(np.ascontiguousarray(q, dtype=np.float64), link, point, root)


@dataclass(frozen=True)
class CheckReport:
    """What ``manikin check`` says about a task: ``valid`` and the details in ``data``."""

    data: dict[str, Any] = field(repr=False)

    @property
    def valid(self) -> bool:
        """Start and goal are both valid."""
        return bool(self.data["valid"])

    @property
    def start_valid(self) -> bool:
        """The start is valid."""
        return bool(self.data["start"]["valid"])

    @property
    def goal_valid(self) -> bool:
        """The goal is valid."""
        return bool(self.data["goal"]["valid"])

    @property
    def problems(self) -> list[str]:
        """Every problem found, as sentences."""
        return list(self.data["start"]["problems"]) + list(self.data["goal"]["problems"])


class TaskFileNotFoundError(_core.AssetError, FileNotFoundError):
    """The task file or a figure file does not exist (an :class:`manikin.AssetError` and a
    ``FileNotFoundError``)."""

    def __init__(self, message: str, path: str | Path) -> None:
        super().__init__(message)
        self.errno = errno.ENOENT
        self.strerror = "No such file or directory"
        self.filename = str(path)
        self._message = message

    def __str__(self) -> str:
        return self._message


class Task:
    """A validated task: figure, scene, start, goal, grouping, planner options."""

    def __init__(self, inner: _core.Task) -> None:
        self._inner = inner
        self._toml: str | None = None

    @classmethod
    def load(cls, path: str | Path, overrides: dict[str, str] | None = None) -> Task:
        """Reads and validates a task file. ``overrides`` maps dotted keys to values (``--set``).

        Raises :class:`manikin.TaskParseError`, :class:`manikin.TaskInvalidError` or
        :class:`manikin.AssetError` with a message naming the file, key, line and column; a file
        that does not exist raises :class:`manikin.TaskFileNotFoundError`, which is an
        ``AssetError`` and a ``FileNotFoundError``.
        """
        pairs = [(k, str(v)) for k, v in (overrides or {}).items()]
        try:
            return cls(_core.Task.load(str(path), pairs))
        except _core.AssetError as e:
            if not Path(path).exists():
                raise TaskFileNotFoundError(str(e), path) from None
            raise

    @classmethod
    def from_toml(
        cls,
        text: str,
        base_dir: str | Path = ".",
        name: str = "task",
        overrides: dict[str, str] | None = None,
    ) -> Task:
        """Validates a task given as TOML text (as a task file holds); mesh files are found
        relative to ``base_dir``; ``name`` names it where the text has no ``[task] name``, and in
        messages (``NAME.toml:LINE:COLUMN``). Raises as :meth:`load`."""
        pairs = [(k, str(v)) for k, v in (overrides or {}).items()]
        return cls(_core.Task.from_text(text, str(base_dir), name, pairs))

    @classmethod
    def from_dict(
        cls,
        data: dict[str, Any],
        base_dir: str | Path = ".",
        name: str = "task",
        overrides: dict[str, str] | None = None,
    ) -> Task:
        """Validates a task given as a dict of the task file's tables (``{"figure": {...},
        "scene": {"obstacles": [...]}, "goal": {...}}``): the same keys, units and checks as a
        file. ``data`` must be JSON-like (dicts, lists, str, int, float, bool; no None).
        Raises as :meth:`load`; errors name the key (their line is that of the TOML text the
        dict is written as, :attr:`toml`)."""
        try:
            dumped = json.dumps(data, allow_nan=True)
        except (TypeError, ValueError) as e:
            raise _core.TaskParseError(f"the task dict cannot be read: {e}") from None
        pairs = [(k, str(v)) for k, v in (overrides or {}).items()]
        inner, text = _core.Task.from_json(dumped, str(base_dir), name, pairs)
        task = cls(inner)
        task._toml = str(text)
        return task

    @property
    def toml(self) -> str | None:
        """For a task made by :meth:`from_dict`, the TOML text it was read as."""
        return self._toml

    @property
    def name(self) -> str:
        """The task's name."""
        return str(self._inner.name)

    @property
    def description(self) -> str:
        """The task's description."""
        return str(self._inner.description)

    @property
    def figure(self) -> Figure:
        """The figure."""
        return Figure(self._inner.figure)

    @property
    def start_q(self) -> FloatArray:
        """Start angles (rad)."""
        return self._inner.start_q()

    @property
    def goal_q(self) -> FloatArray:
        """Goal angles (rad), after inverse kinematics for link targets."""
        return self._inner.goal_q()

    @property
    def start_root(self) -> tuple[float, float, float]:
        """Start root ``(x, y, heading_rad)``."""
        return tuple(self._inner.start_root)  # type: ignore[return-value]

    @property
    def goal_root(self) -> tuple[float, float, float]:
        """Goal root ``(x, y, heading_rad)``."""
        return tuple(self._inner.goal_root)  # type: ignore[return-value]

    def start_poses(self) -> FloatArray:
        """World-from-link transforms at the start (n_links, 4, 4)."""
        return self._inner.start_poses()

    def goal_poses(self) -> FloatArray:
        """World-from-link transforms at the goal (n_links, 4, 4)."""
        return self._inner.goal_poses()

    def scene(self) -> dict[str, Any]:
        """The scene's objects (name, shape, 4x4 world pose, holdable, mass) and floor height."""
        out: dict[str, Any] = json.loads(self._inner.scene_json())
        return out

    def check(self) -> CheckReport:
        """Validates start and goal: joint limits, collisions, reached targets."""
        return CheckReport(json.loads(self._inner.check_json()))

    @property
    def clearance_m(self) -> float:
        """The clearance the task plans with (m), ``planner.clearance_m``."""
        return float(self._inner.clearance_m)

    def collides(
        self,
        q: npt.ArrayLike,
        roots: npt.ArrayLike | None = None,
        margin_m: float = 0.0,
        threads: int = 0,
    ) -> npt.NDArray[np.bool_]:
        """Which postures are in contact, closer than ``margin_m``, by the planner's rule.

        ``q``: angles (rad; metres for the root's prismatic DOFs), shape ``(N, n_dofs)`` in the
        order of :attr:`Figure.dof_names` (one posture: ``(n_dofs,)``). ``roots``: ``(N, 3)``
        root ``x, y, heading_rad`` per posture, else the start's. Checked are the scene, the
        floor, link pairs not allowed to touch and held objects; the angles are used as given
        (held limbs are not closed). Runs on ``threads`` workers (0: one per core) with the GIL
        released. A wrong shape or a value that is not finite raises ``ValueError`` naming the
        argument.
        """
        qa, ra = _batch(q, roots)
        return self._inner.collides(qa, ra, float(margin_m), int(threads))

    def clearance(self, q: npt.ArrayLike, roots: npt.ArrayLike | None = None, threads: int = 0) -> FloatArray:
        """Per posture (as for :meth:`collides`), the least exact distance (m) between bodies
        that may not touch: 0 where two touch, ``inf`` with nothing to meet."""
        qa, ra = _batch(q, roots)
        return self._inner.clearance(qa, ra, int(threads))

    def torques(self, q: npt.ArrayLike, roots: npt.ArrayLike | None = None, threads: int = 0) -> FloatArray:
        """Per posture (as for :meth:`collides`), the static torque (N m) each DOF needs to hold
        it, with the task's loads and the supports of its held hands and feet: ``(N, n_dofs)``
        (one posture: ``(1, n_dofs)``), as ``motion.json``'s ``torque_nm``."""
        qa, ra = _batch(q, roots)
        return self._inner.torques(qa, ra, int(threads))

    def ik(
        self,
        targets: list[tuple[str, tuple[float, float, float], tuple[float, float, float] | None]],
        q0: npt.ArrayLike | None = None,
        root: tuple[float, float, float] | None = None,
        seed: int = 0,
    ) -> tuple[FloatArray, float, float, bool]:
        """Inverse kinematics within joint limits (collisions are not considered): each target
        ``(link, position_m, rpy_deg or None)`` takes the link's reference point to a world
        point and, if given, its frame to that roll, pitch, yaw (degrees), from ``q0`` (default
        the start) at ``root`` (default the start's). Returns ``(q, position_error_m,
        orientation_error_rad, converged)``."""
        q = None if q0 is None else np.ascontiguousarray(q0, dtype=np.float64)
        t = [
            (str(link), tuple(map(float, at)), None if r is None else tuple(map(float, r)))
            for link, at, r in targets
        ]
        qs, pe, oe, ok = self._inner.ik(t, q, root, int(seed))
        return qs, float(pe), float(oe), bool(ok)


def _batch(q: npt.ArrayLike, roots: npt.ArrayLike | None) -> tuple[FloatArray, FloatArray | None]:
    """``q`` and ``roots`` as contiguous float64 arrays of two dimensions."""
    try:
        qa = np.ascontiguousarray(q, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"q: not an array of numbers ({e})") from None
    if qa.ndim == 1:
        qa = qa[np.newaxis, :]
    if qa.ndim != 2:
        raise ValueError(f"q: expected shape (N, n_dofs), got {qa.shape}")
    if roots is None:
        return qa, None
    try:
        ra = np.ascontiguousarray(roots, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"roots: not an array of numbers ({e})") from None
    if ra.ndim == 1:
        ra = ra[np.newaxis, :]
    return qa, ra
