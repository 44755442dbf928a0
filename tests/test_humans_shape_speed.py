"""The frame-at-once shape classification against the per-candidate reference (chapter 6).

:func:`pointloc.humans.shape.shape_features_batch`, :func:`~pointloc.humans.shape.image_profile_batch`
and :func:`~pointloc.humans.shape.leg_profile_batch` must give, candidate by candidate, the
values of the straightforward per-candidate functions they replace
(:func:`~pointloc.humans.shape.shape_features`, :func:`~pointloc.humans.shape.image_profile`,
:func:`~pointloc.humans.shape.leg_profile`, kept as the reference), and the detector's
confidences and accept/reject decisions must not move: on bundled ``people-d435`` frames, on
fresh studio seeds, and on random candidates built to hit the corner cases (tiny clusters,
empty bands, low heads, heads off the image).
"""
from __future__ import annotations

import numpy as np
import pytest

from pointloc import studio
from pointloc.datasets import load
from pointloc.errors import DatasetError
from pointloc.humans import PeopleDetector
from pointloc.humans import stages as S
from pointloc.humans.boost import feature_vector
from pointloc.humans.detector import _rescale
from pointloc.humans.shape import (
    image_profile,
    image_profile_batch,
    leg_profile,
    leg_profile_batch,
    shape_features,
    shape_features_batch,
)

REL = 1e-9
ABS = 1e-12


def _close(a: dict[str, float], b: dict[str, float], what: str) -> None:
    assert a.keys() == b.keys(), f"{what}: keys differ: {set(a) ^ set(b)}"
    for k in a:
        x, y = float(a[k]), float(b[k])
        if np.isnan(x) or np.isnan(y):
            assert np.isnan(x) and np.isnan(y), f"{what} {k}: {x} vs {y}"
            continue
        assert abs(x - y) <= max(REL * abs(x), ABS), f"{what} {k}: reference {x!r}, batch {y!r}"


def studio_frames(seeds: tuple[int, ...]) -> list:
    """The first three bundled ``people-d435`` frames and single studio frames of ``seeds``."""
    try:
        frames = list(load("people-d435", check=False, limit=3))
    except DatasetError:  # pragma: no cover - the dataset is bundled
        frames = []
    return frames + [studio.generate("people", seed) for seed in seeds]


def grab_candidates(frames: list) -> list[tuple[PeopleDetector, list, object]]:
    """(detector with its floor cached, the frame's non-empty candidates, frame) per frame:
    the candidates the detector hands to its classification on the frame's second pass."""
    out = []
    for fr in frames:
        det = PeopleDetector(fr.intrinsics)
        det.detect(fr.depth, fr.color)  # fits and caches the floor
        grabbed: list = []
        orig = det._classify

        def grab(cands, color, _orig=orig, _into=grabbed):
            _into.extend(cands)
            return _orig(cands, color)

        det._classify = grab
        det.detect(fr.depth, fr.color)
        det._classify = orig
        out.append((det, [(p, h) for p, h in grabbed if len(p)], fr))
    assert sum(len(c) for _, c, _ in out) >= 30
    return out


def _frames() -> list:
    return studio_frames((7100, 7103))


@pytest.fixture(scope="module")
def frame_candidates() -> list[tuple[PeopleDetector, list, object]]:
    """(detector with its floor cached, the frame's non-empty candidates, frame) per frame."""
    return grab_candidates(_frames())


def test_shape_features_batch_equals_reference_on_frames(frame_candidates) -> None:
    for det, cands, _ in frame_candidates:
        ref = [shape_features(p, det._floor, h, det.params.voxel_m) for p, h in cands]
        new = shape_features_batch([p for p, _ in cands], [h for _, h in cands], det._floor, det.params.voxel_m)
        assert len(new) == len(ref)
        for a, b in zip(ref, new):
            _close(a, b, "shape")


def test_image_profiles_batch_equal_reference_on_frames(frame_candidates) -> None:
    for det, cands, _ in frame_candidates:
        intr = S.as_intrinsics(det.intrinsics)
        up = det._floor.normal
        heads = [h for _, h in cands]
        bases = [det._base(p)[1] for p, _ in cands]
        sz = [det.shape_limits.sigma_z(float(h[2])) for h in heads]
        ims = image_profile_batch(det._z, intr, np.array(heads), up, sz)
        shw = [im["i_sh_w"] for im in ims]
        legs = leg_profile_batch(det._z, intr, np.array(bases), up, sz, shw)
        for h, b, s, im, lg in zip(heads, bases, sz, ims, legs):
            ref_im = image_profile(det._z, intr, h, up, sigma_z=s)
            _close(ref_im, im, "image")
            _close(leg_profile(det._z, intr, b, up, sigma_z=s, shoulder_w=ref_im["i_sh_w"]), lg, "legs")


def test_detector_confidences_equal_reference_path(frame_candidates) -> None:
    """Per-candidate reference path (``_make_person`` measuring everything itself, trees on
    each candidate alone) against the detector's frame-at-once classification."""
    for det, cands, fr in frame_candidates:
        people, rejected = det._classify(cands, fr.color)
        fast = people + rejected
        m = det.model
        ref = []
        for p, h in cands:
            q = det._make_person(p, h, fr.color)
            z = float(np.clip(m.decision(feature_vector(q.features, m.inputs)[None])[0], -50.0, 50.0))
            q.confidence = _rescale(float(1.0 / (1.0 + np.exp(-z))), m.threshold_p)
            ref.append(q)
        assert len(fast) == len(ref)
        by_head = {tuple(np.round(q.head_m, 9)): q for q in fast}
        for r in ref:
            q = by_head[tuple(np.round(r.head_m, 9))]
            assert abs(q.confidence - r.confidence) <= 1e-6
            assert (q.confidence >= 0.5) == (r.confidence >= 0.5)
            _close(r.features, q.features, "detector features")


def test_batch_corner_cases_random_candidates() -> None:
    """Tiny clusters, empty bands, low heads (fewer profile rows: the reference path) and
    heads off the image, mixed in one batch."""
    rng = np.random.default_rng(11)
    floor = S.Plane(np.array([0.0, -0.99, -0.141067, 1.25]) / np.linalg.norm([0.0, -0.99, -0.141067]))
    B = S.floor_basis(floor)
    pts, heads = [], []
    for i in range(40):
        n = int(rng.choice([1, 2, 3, 4, 6, 12, 40, 150, 400]))
        top = float(rng.choice([0.9, 1.15, 1.4, 1.7, 1.95, 2.25]))
        centre = np.array([rng.uniform(-2, 2), rng.uniform(1.0, 6.0), 0.0])
        f = np.column_stack([
            centre[0] + rng.normal(0, rng.uniform(0.02, 0.3), n),
            centre[1] + rng.normal(0, rng.uniform(0.01, 0.2), n),
            rng.uniform(rng.uniform(0.0, min(1.0, top)), top, n),
        ])
        f[0, 2] = top
        # floor frame (right, forward, up) -> camera: rows of B are the axes, height offset d
        cam = (f - np.array([0.0, 0.0, floor.coefficients[3]])) @ B
        cam = np.round(cam / 0.01) * 0.01  # coincident values exercise ties
        pts.append(cam.astype(np.float32))
        heads.append(cam[0].astype(np.float64))
    new = shape_features_batch(pts, heads, floor, 0.05)
    for p, h, b in zip(pts, heads, new):
        _close(shape_features(p, floor, h, 0.05), b, "random shape")
    depth = np.full((120, 160), np.nan, np.float32)
    depth[20:110, 30:130] = rng.uniform(1.5, 3.5, (90, 100)).astype(np.float32)
    depth[40:100, 60:90] = 2.0
    intr = (110.0, 110.0, 79.5, 59.5)
    up = floor.normal
    hs = np.array([[0.0, -0.4, 2.0], [0.3, -0.2, 2.0], [5.0, -0.4, 2.0], [0.0, -3.0, 2.0], [0.0, 0.1, 0.05],
                   [-0.6, 0.0, 2.1], [0.1, -0.3, 3.3]])
    sz = rng.uniform(0.0, 0.05, len(hs))
    ims = image_profile_batch(depth, intr, hs, up, sz)
    for h, s, im in zip(hs, sz, ims):
        _close(image_profile(depth, intr, h, up, sigma_z=float(s)), im, "random image")
    bs = hs + 1.3 * up
    shw = np.array([0.4, -1.0, 0.5, 0.3, 0.2, 0.45, 0.35])
    legs = leg_profile_batch(depth, intr, bs, up, sz, shw)
    for b, s, w, lg in zip(bs, sz, shw, legs):
        _close(leg_profile(depth, intr, b, up, sigma_z=float(s), shoulder_w=float(w)), lg, "random legs")
    assert shape_features_batch([], [], floor) == []
    assert image_profile_batch(depth, intr, np.zeros((0, 3)), up, []) == []


def test_boosted_trees_decision_equals_tree_walk() -> None:
    """The stacked, all-trees-at-once evaluation against walking each tree node by node."""
    from pointloc.humans.people_model import PEOPLE_MODEL as M

    rng = np.random.default_rng(5)
    X = rng.normal(0.0, 1.0, (25, len(M.inputs)))
    fin = M.threshold[np.isfinite(M.threshold)]
    X[:5] = rng.choice(fin, (5, len(M.inputs)))  # values on the thresholds themselves
    ref = np.empty(len(X))
    for i, x in enumerate(X):
        z = M.base
        for t in range(M.feature.shape[0]):
            node = 0
            for _ in range(M.depth):
                node = 2 * node + 1 + int(x[M.feature[t, node]] > M.threshold[t, node])
            z += M.leaf[t, node - (2 ** M.depth - 1)]
        ref[i] = z
    np.testing.assert_allclose(M.decision(X), ref, rtol=1e-12, atol=1e-12)


def _random_candidates(seed: int, n_cands: int = 40) -> tuple[list, list, S.Plane]:
    rng = np.random.default_rng(seed)
    floor = S.Plane(np.array([0.0, -0.99, -0.141067, 1.25]) / np.linalg.norm([0.0, -0.99, -0.141067]))
    B = S.floor_basis(floor)
    pts, heads = [], []
    for _ in range(n_cands):
        n = int(rng.choice([1, 2, 3, 4, 6, 12, 40, 150, 400, 900]))
        top = float(rng.choice([1.15, 1.3, 1.4, 1.7, 1.95, 2.25]))
        f = np.column_stack([rng.uniform(-2, 2) + rng.normal(0, rng.uniform(0.02, 0.3), n),
                             rng.uniform(1.0, 6.0) + rng.normal(0, rng.uniform(0.01, 0.2), n),
                             rng.uniform(rng.uniform(0.0, min(1.0, top)), top, n)])
        f[0, 2] = top
        cam = (f - np.array([0.0, 0.0, floor.coefficients[3]])) @ B
        if rng.random() < 0.5:
            cam = np.round(cam / 0.01) * 0.01  # coincident values: ties everywhere
        pts.append(cam.astype(np.float32))
        heads.append(cam[0].astype(np.float64))
    return pts, heads, floor


def test_shape_kernels_equal_numpy_batch_exactly(frame_candidates) -> None:
    """The numba grouped measures and silhouette profile (kernels.shape_groups,
    kernels.profile_groups) give the numpy batch path's values bit for bit: the model's inputs
    must not move at all."""
    batches = [([p for p, _ in c], [h for _, h in c], det._floor) for det, c, _ in frame_candidates]
    batches += [_random_candidates(seed) for seed in (21, 22, 23)]
    for pts, heads, floor in batches:
        a = shape_features_batch(pts, heads, floor, 0.05, kernels=True)
        b = shape_features_batch(pts, heads, floor, 0.05, kernels=False)
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert x.keys() == y.keys()
            for k in x:
                assert x[k] == y[k] or (np.isnan(x[k]) and np.isnan(y[k])), (k, x[k], y[k])


def test_pairwise_sum_kernel_equals_numpy_sum() -> None:
    from pointloc.humans.kernels import PAIRWISE_MAX, pairwise_sum

    rng = np.random.default_rng(3)
    for n in range(0, PAIRWISE_MAX + 1):
        for _ in range(5):
            a = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, n)
            assert 0.0 + pairwise_sum(a, 0, n) == a.sum()
            M = np.tile(a, (3, 1))
            assert 0.0 + pairwise_sum(a, 0, n) == M.sum(axis=1)[1]


def _same_dicts(a: list, b: list) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.keys() == y.keys()
        for k in x:
            assert x[k] == y[k] or (np.isnan(x[k]) and np.isnan(y[k])), (k, x[k], y[k])


def test_profile_kernels_equal_numpy_batch_exactly(frame_candidates) -> None:
    """kernels.image_profile_groups / leg_profile_groups against the numpy batch path, bit for
    bit, on frames and on a synthetic image with heads off the image, behind the camera and
    without depth."""
    for det, cands, _ in frame_candidates:
        intr = S.as_intrinsics(det.intrinsics)
        up = det._floor.normal
        heads = np.array([h for _, h in cands])
        bases = np.array([det._base(p)[1] for p, _ in cands])
        sz = [det.shape_limits.sigma_z(float(h[2])) for h in heads]
        ims = image_profile_batch(det._z, intr, heads, up, sz, kernels=True)
        _same_dicts(ims, image_profile_batch(det._z, intr, heads, up, sz, kernels=False))
        shw = [im["i_sh_w"] for im in ims]
        _same_dicts(leg_profile_batch(det._z, intr, bases, up, sz, shw, kernels=True),
                    leg_profile_batch(det._z, intr, bases, up, sz, shw, kernels=False))
    rng = np.random.default_rng(12)
    depth = np.full((120, 160), np.nan, np.float32)
    depth[20:110, 30:130] = rng.uniform(1.5, 3.5, (90, 100)).astype(np.float32)
    depth[40:100, 60:90] = 2.0
    depth[60:70, 70:72] = np.nan
    intr = (110.0, 110.0, 79.5, 59.5)
    up = np.array([0.0, -0.99, -0.141067]) / np.linalg.norm([0.0, -0.99, -0.141067])
    hs = np.array([[0.0, -0.4, 2.0], [0.3, -0.2, 2.0], [5.0, -0.4, 2.0], [0.0, -3.0, 2.0], [0.0, 0.1, 0.05],
                   [-0.6, 0.0, 2.1], [0.1, -0.3, 3.3], [0.02, -0.35, 2.0], [-0.9, 0.2, 1.7]])
    sz = rng.uniform(0.0, 0.05, len(hs))
    _same_dicts(image_profile_batch(depth, intr, hs, up, sz, kernels=True),
                image_profile_batch(depth, intr, hs, up, sz, kernels=False))
    bs = hs + 1.3 * up
    shw = rng.choice([0.4, -1.0, 0.5, 0.0], len(hs))
    _same_dicts(leg_profile_batch(depth, intr, bs, up, sz, shw, kernels=True),
                leg_profile_batch(depth, intr, bs, up, sz, shw, kernels=False))


def test_support_kernel_equals_numpy(frame_candidates) -> None:
    """The support check's image part (kernels.support_check) against the numpy code, forced
    on every candidate (as if none reached the floor)."""
    n = 0
    for det, cands, _ in frame_candidates:
        for p, _h in cands:
            feats = {"low_m": 1.0}
            det.kernels = True
            a = det._support(p, feats)
            det.kernels = False
            b = det._support(p, feats)
            det.kernels = True
            assert a == b
            n += 1
    assert n >= 30


def test_detector_kernels_equal_numpy_paths() -> None:
    """End to end: the detector with every kernel against the same detector on the numpy paths
    (same people, rejected candidates, every feature bit for bit)."""
    frames = list(load("people-d435", check=False, limit=2)) + [studio.generate("people", 7104)]
    for fr in frames:
        out = []
        for kern in (True, False):
            det = PeopleDetector(fr.intrinsics)
            det.kernels = kern
            det.detect(fr.depth, fr.color)
            out.append(det.detect(fr.depth, fr.color))
        a, b = out
        assert (a.count, len(a.rejected), a.clusters) == (b.count, len(b.rejected), b.clusters)
        for p, q in zip(a.people + a.rejected, b.people + b.rejected):
            np.testing.assert_array_equal(p.position_m, q.position_m)
            assert p.confidence == q.confidence and p.points == q.points
            assert p.features.keys() == q.features.keys()
            for k in p.features:
                x, y = p.features[k], q.features[k]
                assert x == y or (np.isnan(x) and np.isnan(y)), (k, x, y)


def test_boosted_trees_kernel_equals_numpy_gathers() -> None:
    """kernels.tree_decision (leaves summed in numpy's pairwise order) against the flat numpy
    gathers: the same log-odds bit for bit."""
    from pointloc.humans.kernels import pairwise_sum_any
    from pointloc.humans.people_model import PEOPLE_MODEL as M

    rng = np.random.default_rng(8)
    X = rng.normal(0.0, 1.0, (60, len(M.inputs)))
    fin = M.threshold[np.isfinite(M.threshold)]
    X[:20] = rng.choice(fin, (20, len(M.inputs)))
    np.testing.assert_array_equal(M.decision(X), M.decision(X, kernels=False))
    for n in (0, 7, 8, 129, 300, 1000, 4099):
        a = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, n)
        assert 0.0 + pairwise_sum_any(a, 0, n) == a.sum()
