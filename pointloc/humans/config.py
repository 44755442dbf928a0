"""Every setting of the people chain in one object: :class:`PeopleConfig` (chapter 6).

A frozen, nested dataclass: ``cutoff``, ``voxel``, ``floor``, ``grid``, ``shape`` and
``classifier`` sections plus the chain's ``method``. Each number has its unit and one sentence
in the field's metadata (``unit``, ``doc``); the report's Appendix 1 parameters carry the
report's value (``report``). :func:`describe` lists them all. A config is saved as JSON
(:meth:`PeopleConfig.to_json`, :func:`save_config`) and loaded by name from the package's
``models`` folder, beside the model it goes with (:func:`load_config`), or from a file.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ..errors import DataFileError, InputError

__all__ = [
    "CutoffConfig", "VoxelConfig", "FloorConfig", "GridConfig", "ShapeConfig", "ClassifierConfig", "PeopleConfig",
    "describe", "load_config", "save_config",
]


def _f(default: Any, unit: str, doc: str, report: str | None = None) -> Any:
    md = {"unit": unit, "doc": doc}
    if report is not None:
        md["report"] = report
    return field(default=default, metadata=md)


@dataclass(frozen=True)
class CutoffConfig:
    """What of the depth frame enters the chain."""

    max_z_m: float = _f(6.0, "m", "Points farther than this along the optical axis are dropped.", "6 m")
    edge_ratio: float = _f(0.09, "1", "Pixels whose 3x3 valid depths span more than this fraction of their depth "
                           "(mixed pixels on a depth step) are made unknown first; 0 turns it off.")
    principal_point: str = _f("camera", "-", "'camera': the intrinsics' principal point; 'center': the image "
                              "centre (the report's conversion).")


@dataclass(frozen=True)
class VoxelConfig:
    """The voxel grid."""

    edge_m: float = _f(0.05, "m", "Edge of the voxel grid (one centroid per occupied voxel).", "5 cm")
    pixel_step: int = _f(1, "px", "Grid chain: use every pixel_step-th row and column of the depth image.")


@dataclass(frozen=True)
class FloorConfig:
    """RANSAC floor fit and the per-frame check of the cached floor."""

    max_angle_deg: float = _f(30.0, "deg", "Only planes whose normal is within this of the camera's up (-y) "
                              "are floor candidates.", "30 deg")
    threshold_m: float = _f(0.03, "m", "RANSAC inlier distance to the floor plane (the report gives none).")
    iterations: int = _f(128, "1", "RANSAC hypotheses per plane drawn from all the scoring points.")
    low_iterations: int = _f(128, "1", "More RANSAC hypotheses per plane drawn from the lowest scoring point "
                             "of each column (in a cluttered room the floor is a small share of all the "
                             "points but most of these).")
    column_m: float = _f(0.2, "m", "Side of the (x, z) columns whose lowest points give the low_iterations "
                         "hypotheses.")
    min_support: int = _f(150, "voxels", "A floor candidate needs at least this many voxel centroids "
                          "(about 0.4 m2 of floor at 5 cm).")
    planes: int = _f(5, "1", "Near-horizontal planes extracted one after the other; the lowest well-supported "
                     "one is the floor.")
    seed: int = _f(0, "-", "Seed of the RANSAC hypotheses.")
    check_max_z_m: float = _f(4.0, "m", "The cached floor is checked on pixels nearer than this.")
    check_inlier_factor: float = _f(2.0, "1", "A check pixel is on the floor within this many threshold_m.")
    check_below_factor: float = _f(3.0, "1", "A check pixel is below the floor beyond this many inlier "
                                   "distances (check_inlier_factor threshold_m).")
    refit_below: float = _f(0.03, "1", "Re-fit when more than this fraction of the check pixels lies below "
                            "the floor (the camera moved).")
    refit_inliers: float = _f(0.35, "1", "Re-fit when the inlier fraction falls below this share of the "
                              "fraction right after the fit.")


@dataclass(frozen=True)
class GridConfig:
    """Height band, clustering and head sub-clustering (the report's) and the floor grid (ours)."""

    min_height_m: float = _f(0.15, "m", "Voxels lower than this above the floor (the floor and what lies on "
                             "it) are dropped.")
    max_height_m: float = _f(2.5, "m", "Voxels higher than this above the floor (ceiling, lamps) are dropped.")
    cluster_tolerance_m: float = _f(0.05, "m", "Euclidean-clustering tolerance.", "5 cm")
    min_cluster_points: int = _f(100, "voxels", "Fewest voxel centroids of a cluster.", "100 points")
    max_cluster_points: int = _f(25000, "voxels", "Clusters larger than this (walls, furniture runs) are not "
                                 "people.")
    head_bin_points: int = _f(100, "points", "The height profile of a cluster is taken in bins of this many "
                              "points.", "100 points")
    head_min_m: float = _f(1.3, "m", "Lowest head: a head is a local height maximum above this.", "1.3 m")
    head_max_m: float = _f(2.3, "m", "Highest head.", "2.3 m")
    subcluster_width_m: float = _f(0.30, "m", "Width of a sub-cluster (two heads are at least this far "
                                   "apart).", "30 cm")
    person_radius_m: float = _f(0.45, "m", "Cluster points farther than this (horizontally) from every head "
                                "are left out of the sub-clusters.")
    head_peak_m: float = _f(0.10, "m", "Grid chain: a head is the highest point of the square window of this "
                            "half-width around it.")
    wall_height_m: float = _f(2.4, "m", "Floor cells holding a point higher than this are walls or tall "
                              "furniture; dropped with their points.")
    wall_mid_m: float | None = _f(2.05, "m", "A wall cell must also hold a point between this height and "
                                  "wall_height_m (a low ceiling does not); None: no such condition.")
    drop_above_head: bool = _f(True, "-", "Also drop the points higher than head_max_m plus one voxel.")
    min_person_voxels: int = _f(30, "voxels", "Fewest voxels of one head's share of a cluster.")
    join_fragments: bool = _f(True, "-", "Join clusters below min_cluster_points whose floor cells touch, and "
                              "keep the joins that reach it (far people broken by depth noise).")
    bridge_voxels: int = _f(8, "voxels", "Voxels of one floor cell at most this many empty voxels apart are one "
                            "cluster (a band hidden by something nearer); 0: 26-connectivity.")
    surface_offset_m: float = _f(0.064, "m", "The reported floor position is moved this far from the camera: "
                                 "the points are the surface the camera sees.")


@dataclass(frozen=True)
class ShapeConfig:
    """The candidates' measures and the range checks (``classifier.kind == "rules"``)."""

    torso_band: tuple[float, float] = _f((0.45, 0.8), "1", "The torso: the points between these fractions of "
                                         "the head-top height above the floor.")
    torso_min_points: int = _f(5, "voxels", "Fewer torso points than this: the whole candidate is the torso.")
    head_band_m: float = _f(0.18, "m", "The head: the points within this of the head top.")
    shoulder_band_m: tuple[float, float] = _f((0.28, 0.45), "m", "The shoulders: the points between these "
                                              "depths below the head top.")
    top_band_m: float = _f(0.06, "m", "The top of the head: the points within this of the head top.")
    cap_band_m: tuple[float, float] = _f((0.10, 0.22), "m", "Below the top (top_ratio): the points between "
                                         "these depths below the head top.")
    leg_band_m: tuple[float, float] = _f((0.25, 0.55), "m", "The legs: the points between these heights above "
                                         "the floor.")
    coverage_low_m: float = _f(0.5, "m", "Coverage slices start at the lower of this height and "
                               "coverage_low_frac of the head-top height.")
    coverage_low_frac: float = _f(0.3, "1", "See coverage_low_m.")
    slice_m: float = _f(0.10, "m", "Height of the coverage slices.")
    width_percentiles: tuple[float, float] = _f((3.0, 97.0), "%", "The torso width spans these percentiles "
                                                "(nearest rank) of the across-view coordinates.")
    fill_percentiles: tuple[float, float] = _f((10.0, 90.0), "%", "The fill rectangle spans these percentiles "
                                               "of the torso's across-view coordinates.")
    width_m: tuple[float, float] = _f((0.22, 0.85), "m", "Torso width across the view a person has.")
    depth_m: float = _f(0.55, "m", "Largest extent along the view of the torso (plus 3 sigma_z).")
    head_ratio: float = _f(0.78, "1", "Largest head width over shoulder width.")
    head_width_m: tuple[float, float] = _f((0.10, 0.40), "m", "Width of the top 18 cm a head has.")
    coverage: float = _f(0.55, "1", "Smallest fraction of 10 cm slices from the knees to the head holding "
                         "points.")
    spread_m: float = _f(0.40, "m", "Largest RMS horizontal distance of the points from their axis.")
    fill: float = _f(0.6, "1", "Smallest occupied fraction of the torso's (across, height) cells.")
    head_points: int = _f(6, "voxels", "Fewest voxels in the head band.")
    head_offset_m: float = _f(0.2, "m", "Largest sideways offset of the head from the torso's middle.")
    min_points: int = _f(40, "voxels", "Fewest voxels of a person.")
    softness: float = _f(0.04, "m", "Width of the logistic step of each range check.")
    support_height_m: float = _f(0.5, "m", "A candidate whose lowest point is higher than this above the floor "
                                 "must have its legs hidden to be supported.")
    support_strip_m: float = _f(0.3, "m", "Height of the image strip below a floating candidate that must "
                                "show something nearer.")
    occluder_gap_m: float = _f(0.25, "m", "Something hides a candidate when it is nearer by more than this.")
    disparity_sigma_px: float = _f(0.08, "px", "Disparity noise of the depth sensor (D435).")
    fb_px_m: float = _f(383.0 * 0.05, "px m", "Focal length times baseline of the depth sensor (D435).")
    body_tol_m: float = _f(0.3, "m", "Depth-image profiles: a pixel is the body's within this (plus 3 sigma_z) "
                           "of the profile point's depth.")
    profile_down_m: float = _f(0.6, "m", "The head-and-shoulders profile runs this far below the head top.")
    profile_step_m: float = _f(0.02, "m", "Step of the head-and-shoulders profile.")
    leg_half_m: float = _f(0.35, "m", "The leg profile's rows reach this far either side of the axis.")
    leg_low_m: float = _f(0.3, "m", "Lowest row of the leg profile above the floor.")
    leg_high_m: float = _f(0.9, "m", "Highest row of the leg profile above the floor.")
    leg_step_m: float = _f(0.05, "m", "Step of the leg profile.")

    def bands(self) -> Any:
        """The measures' bands as the float64 array the shape kernels read (the order of
        :data:`pointloc.humans.kernels.measures.BAND_FIELDS`)."""
        import numpy as np

        return np.array([self.torso_band[0], self.torso_band[1], self.head_band_m, self.shoulder_band_m[1],
                         self.shoulder_band_m[0], self.coverage_low_m, self.coverage_low_frac, self.top_band_m,
                         self.cap_band_m[1], self.cap_band_m[0], self.leg_band_m[0], self.leg_band_m[1],
                         self.slice_m, self.width_percentiles[0], self.width_percentiles[1],
                         self.fill_percentiles[0], self.fill_percentiles[1], float(self.torso_min_points)],
                        np.float64)

    def sigma_z(self, r: Any) -> Any:
        """Depth noise (m) at range ``r`` (m), ``r^2 sigma_d / (f b)``: a float, or element-wise."""
        return r * r * self.disparity_sigma_px / self.fb_px_m


@dataclass(frozen=True)
class ClassifierConfig:
    """How candidates are told from human-sized things."""

    kind: str = _f("model", "-", "'model': the boosted trees; 'rules': the range checks; 'none': every head "
                   "sub-cluster is a person (the report's behaviour).")
    model: str = _f("people", "-", "Name of the model file in pointloc/humans/models (NAME.json).")
    hog: bool = _f(False, "-", "Also score each candidate's box with OpenCV's HOG people detector when a colour "
                   "image is given; the confidence is then the mean of both.")
    hog_threshold: float = _f(0.0, "1", "HOG SVM score at which the HOG confidence is 0.5.")
    hog_softness: float = _f(0.5, "1", "Width of the HOG confidence's logistic step, SVM score units.")
    accept: float = _f(0.5, "1", "A candidate is a person when its confidence is at least this.")


_SECTIONS = {"cutoff": CutoffConfig, "voxel": VoxelConfig, "floor": FloorConfig, "grid": GridConfig,
             "shape": ShapeConfig, "classifier": ClassifierConfig}


@dataclass(frozen=True)
class PeopleConfig:
    """All settings of :class:`~pointloc.humans.PeopleDetector` (defaults: the report's values
    where it gives one, ours elsewhere)."""

    method: str = _f("grid", "-", "'grid': our chain on the floor grid once the floor is known; 'report': the "
                     "report's order (voxel grid, 3D Euclidean clustering, head sub-clustering).")
    cutoff: CutoffConfig = field(default_factory=CutoffConfig)
    voxel: VoxelConfig = field(default_factory=VoxelConfig)
    floor: FloorConfig = field(default_factory=FloorConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    shape: ShapeConfig = field(default_factory=ShapeConfig)
    classifier: ClassifierConfig = field(default_factory=ClassifierConfig)

    def __post_init__(self) -> None:
        if self.method not in ("grid", "report"):
            raise InputError(f"config method must be 'grid' or 'report', got {self.method!r}")
        if self.classifier.kind not in ("model", "rules", "none"):
            raise InputError(f"config classifier.kind must be 'model', 'rules' or 'none', got {self.classifier.kind!r}")
        if self.cutoff.principal_point not in ("camera", "center"):
            raise InputError(f"config cutoff.principal_point must be 'camera' or 'center', "
                             f"got {self.cutoff.principal_point!r}")
        if self.grid.bridge_voxels < 0:
            raise InputError(f"config grid.bridge_voxels must be >= 0, got {self.grid.bridge_voxels}")
        if self.voxel.edge_m <= 0 or self.cutoff.max_z_m <= 0:
            raise InputError("config voxel.edge_m and cutoff.max_z_m must be positive")

    def replace(self, **changes: Any) -> "PeopleConfig":
        """A copy with changes: ``method="report"``, or a section's fields as a dict
        (``classifier={"kind": "none"}``, ``grid={"bridge_voxels": 0}``)."""
        kw: dict[str, Any] = {}
        for k, v in changes.items():
            if k in _SECTIONS and isinstance(v, dict):
                try:
                    kw[k] = dataclasses.replace(getattr(self, k), **v)
                except TypeError as e:
                    raise InputError(f"config section {k!r}: {e}") from None
            elif k in _SECTIONS or k == "method":
                kw[k] = v
            else:
                raise InputError(f"no config setting {k!r} (sections: method, {', '.join(_SECTIONS)})")
        return dataclasses.replace(self, **kw)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (JSON-ready)."""
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        """The config as JSON text."""
        return json.dumps(self.to_dict(), indent=2) + "\n"

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "PeopleConfig":
        """Inverse of :meth:`to_dict`; missing settings keep their defaults, unknown ones are an
        :class:`~pointloc.errors.InputError`."""
        cfg = cls()
        changes: dict[str, Any] = {}
        for k, v in d.items():
            if k in _SECTIONS:
                if not isinstance(v, dict):
                    raise InputError(f"config section {k!r} must be an object")
                sec = {f.name: f for f in fields(_SECTIONS[k])}
                bad = set(v) - set(sec)
                if bad:
                    raise InputError(f"config section {k!r} has no setting {sorted(bad)[0]!r}")
                changes[k] = {n: (tuple(x) if isinstance(x, list) else x) for n, x in v.items()}
            else:
                changes[k] = v
        return cfg.replace(**changes)


def describe(config: PeopleConfig | None = None) -> list[dict[str, Any]]:
    """Every setting as a row: ``name`` (``section.field``), ``value``, ``unit``, ``doc`` and the
    report's value (``report``, None where the report gives none)."""
    cfg = config or PeopleConfig()
    rows = [{"name": "method", "value": cfg.method, "unit": "-",
             "doc": PeopleConfig.__dataclass_fields__["method"].metadata["doc"], "report": None}]
    for sec in _SECTIONS:
        obj = getattr(cfg, sec)
        for f in fields(obj):
            rows.append({"name": f"{sec}.{f.name}", "value": getattr(obj, f.name), "unit": f.metadata["unit"],
                         "doc": f.metadata["doc"], "report": f.metadata.get("report")})
    return rows


def load_config(name_or_path: str = "people") -> PeopleConfig:
    """A config by name (``pointloc/humans/models/NAME.config.json``, package data) or from a
    JSON file.

    Raises
    ------
    DataFileError
        The file is missing or not a valid config.
    """
    from importlib import resources

    p = Path(name_or_path)
    if p.suffix == ".json" or p.exists():
        text_src: Any = p
    else:
        text_src = resources.files("pointloc.humans") / "models" / f"{name_or_path}.config.json"
    try:
        d = json.loads(text_src.read_text())
    except (OSError, ValueError) as e:
        raise DataFileError(str(text_src), f"cannot read a people config ({e})") from None
    try:
        return PeopleConfig.from_dict(d)
    except InputError as e:
        raise DataFileError(str(text_src), str(e)) from None


def save_config(config: PeopleConfig, path: str | Path) -> None:
    """Write ``config`` as JSON, atomically."""
    from ..camera import atomic_write_text

    atomic_write_text(path, config.to_json())
