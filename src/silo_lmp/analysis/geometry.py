"""Silo geometry needed by the analyses (base height, hole, grain size, ...).

For runs made by ``silo-lmp run`` it comes from ``summary.json["geometry"]``
(see docs/CONTRACTS.md); for foreign dumps the user gives it. All lengths are
in the dump's length unit (sigma for our runs), gravity in length/time^2,
``dt`` in time units, ``moment_of_inertia`` in mass*length^2 per grain.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from .errors import GeometryError

#: keys of summary.json["geometry"] that every analysis needs
REQUIRED_KEYS = ("grain_model", "grain_diameter", "base_y", "hole_lo", "hole_hi")
#: recognised grain models: "disk" (one atom = one grain) or "triangle" (one molecule = one grain)
GRAIN_MODELS = ("disk", "triangle")
#: circumscribed diameter of the paper's triangular grain in units of r_c (Sec. III A)
TRIANGLE_DIAMETER_PER_RC = 2.84


@dataclass(frozen=True)
class SiloGeometry:
    """Geometry of one silo run.

    grain_model: "disk" or "triangle"; grain_diameter: d used in D/d and the
    Beverloo k d term (r_c for disks, 2.84 r_c for triangles); base_y: height
    of the base line (a grain has exited when its centre of mass is below it);
    hole_lo, hole_hi: x extent of the aperture; x_lo, x_hi: inner side walls
    (None if unknown); gravity g; dt: timestep (time per step); disk_diameter:
    r_c; moment_of_inertia: I of one grain about its centre (mass*length^2),
    None if unknown (rotational KE then needs a user value); mass: mass of one
    disk (default 1, reduced units).
    """

    grain_model: str
    grain_diameter: float
    base_y: float
    hole_lo: float
    hole_hi: float
    x_lo: float | None = None
    x_hi: float | None = None
    gravity: float | None = None
    dt: float = 1.0e-3
    disk_diameter: float | None = None
    moment_of_inertia: float | None = None
    mass: float = 1.0
    extra: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self):
        if self.grain_model not in GRAIN_MODELS:
            raise GeometryError(f"geometry: grain_model must be one of {GRAIN_MODELS}, got {self.grain_model!r}")
        for name in ("grain_diameter", "dt", "mass"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise GeometryError(f"geometry: {name} must be a positive number, got {v!r}")
        if not self.hole_hi > self.hole_lo:
            raise GeometryError(f"geometry: hole_hi ({self.hole_hi}) must exceed hole_lo ({self.hole_lo})")
        if self.x_lo is not None and self.x_hi is not None and not self.x_hi > self.x_lo:
            raise GeometryError(f"geometry: x_hi ({self.x_hi}) must exceed x_lo ({self.x_lo})")

    @property
    def hole(self) -> float:
        """Aperture width D = hole_hi - hole_lo."""
        return self.hole_hi - self.hole_lo

    @property
    def width(self) -> float | None:
        """Container width W = x_hi - x_lo (None if the walls are unknown)."""
        if self.x_lo is None or self.x_hi is None:
            return None
        return self.x_hi - self.x_lo

    @property
    def grouping(self) -> str:
        """"atom" for disks, "mol" for rigid triangles (one molecule = one grain)."""
        return "atom" if self.grain_model == "disk" else "mol"

    def with_overrides(self, **kw) -> "SiloGeometry":
        """A copy with the non-None keyword values replaced."""
        return replace(self, **{k: v for k, v in kw.items() if v is not None})

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("extra")
        d["hole"] = self.hole
        d["width"] = self.width
        return d

    @classmethod
    def from_dict(cls, d: dict, source: str = "geometry") -> "SiloGeometry":
        """Build from a summary.json-style dict; ``source`` names it in errors."""
        if not isinstance(d, dict):
            raise GeometryError(f"{source}: expected a mapping, got {type(d).__name__}")
        missing = [k for k in REQUIRED_KEYS if d.get(k) is None]
        if missing:
            raise GeometryError(f"{source}: missing key(s) {missing}; expected {list(REQUIRED_KEYS)}")
        known = {f for f in cls.__dataclass_fields__ if f != "extra"}
        kw = {k: d[k] for k in known if k in d and d[k] is not None}
        try:
            for k in ("grain_diameter", "base_y", "hole_lo", "hole_hi", "x_lo", "x_hi", "gravity", "dt",
                      "disk_diameter", "moment_of_inertia", "mass"):
                if k in kw:
                    kw[k] = float(kw[k])
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"{source}: non-numeric value ({exc})") from None
        extra = {k: v for k, v in d.items() if k not in known}
        return cls(extra=extra, **kw)


def read_summary(run_dir: str | Path) -> dict:
    """Load ``run_dir/summary.json`` (or the file itself if given); clear error if absent or invalid."""
    p = Path(run_dir)
    if p.is_dir():
        p = p / "summary.json"
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no summary.json (give the geometry by hand for foreign dumps)")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise GeometryError(f"{p}: not valid JSON ({exc})") from None


def geometry_from_summary(run_dir: str | Path) -> SiloGeometry:
    """Geometry of a run folder written by ``silo-lmp run`` (summary.json["geometry"])."""
    summary = read_summary(run_dir)
    if "geometry" not in summary:
        raise GeometryError(f"{run_dir}: summary.json has no 'geometry' section (see docs/CONTRACTS.md)")
    return SiloGeometry.from_dict(summary["geometry"], source=f"{run_dir}: summary.json['geometry']")
