"""The third speed round of chapter 6: the batched classification on one measures array.

``PeopleDetector._classify_arrays`` (the boosted-trees path with ``kernels``) holds a frame's
measures as one (candidates, measures) array; its pieces
(:func:`pointloc.humans.shape.shape_feature_matrix` with the kernels
:func:`~pointloc.humans.kernels.floor_frame`, :func:`~pointloc.humans.kernels.shape_axes`,
:func:`~pointloc.humans.kernels.plane_heights`, :func:`~pointloc.humans.kernels.row_norms` and
:func:`~pointloc.humans.kernels.shape_matrix`, and
:func:`~pointloc.humans.shape.shape_score_matrix` with
:func:`~pointloc.humans.kernels.score_minima`) must give what the dict path gives, bit for
bit, on real frames: the same people, rejected candidates, confidences and ``features`` dicts
(keys in the same order).
"""
from __future__ import annotations

import numpy as np
import pytest

from pointloc.humans import PeopleDetector
from pointloc.humans import kernels as K
from pointloc.humans.shape import (
    SCORE_CHECKS,
    shape_feature_matrix,
    shape_features_batch,
    shape_score_batch,
    shape_score_matrix,
)
from pointloc.humans.stages import floor_basis
from test_humans_shape_speed import grab_candidates, studio_frames


def _same(x: float, y: float) -> bool:
    return x == y or (np.isnan(x) and np.isnan(y))


def _frames() -> list:
    return studio_frames((7101, 7105))


@pytest.fixture(scope="module")
def frame_candidates() -> list[tuple[PeopleDetector, list, object]]:
    """(detector with its floor cached, the frame's non-empty candidates, frame) per frame."""
    return grab_candidates(_frames())


def test_blas_products_model_holds_here() -> None:
    """The fused products reproduce numpy's here (else the detector falls back to numpy)."""
    assert K.blas_products_match()


def test_axes_and_heights_equal_numpy_products(frame_candidates) -> None:
    for det, cands, _ in frame_candidates:
        floor = det.floor
        c = floor.coefficients
        heads = np.array([h for _, h in cands], np.float64)
        ref = np.array([(h[None] @ c[:3] + c[3])[0] for h in heads])
        np.testing.assert_array_equal(K.plane_heights(heads, c), ref)
        np.testing.assert_array_equal(K.row_norms(heads), [np.sqrt(h.dot(h)) for h in heads])
        cnt = np.array([len(p) for p, _ in cands], np.int64)
        starts = np.r_[0, np.cumsum(cnt)[:-1]].astype(np.int64)
        P = np.concatenate([p for p, _ in cands]).astype(np.float64)
        F = P @ floor_basis(floor).T
        np.testing.assert_array_equal(K.floor_frame(P, floor_basis(floor)), F)
        across, along, ranges = K.shape_axes(F, starts, cnt)
        order = K.group_order(np.argsort(across), starts, cnt)
        for q, (s, n) in enumerate(zip(starts.tolist(), cnt.tolist())):
            f2 = F[s:s + n, :2]
            c2 = np.add.reduce(f2, axis=0) / n
            r = float(np.hypot(*c2))
            v = c2 / r
            w = np.array([-v[1], v[0]])
            assert ranges[q] == r
            np.testing.assert_array_equal(across[s:s + n], f2 @ w)
            np.testing.assert_array_equal(along[s:s + n], f2 @ v)
            seg = order[s:s + n]
            assert seg.min() >= s and seg.max() < s + n and np.unique(seg).size == n
            np.testing.assert_array_equal(across[seg], np.sort(across[s:s + n]))


def test_shape_feature_matrix_equals_batch_dicts(frame_candidates) -> None:
    for det, cands, _ in frame_candidates:
        pts, heads = [p for p, _ in cands], [h for _, h in cands]
        got = shape_feature_matrix(pts, heads, det.floor, det.params.voxel_m)
        assert got is not None
        keys, M = got
        for kern in (True, False):
            ref = shape_features_batch(pts, heads, det.floor, det.params.voxel_m, kernels=kern)
            for d, row in zip(ref, M.tolist()):
                assert tuple(d) == keys
                assert all(_same(x, y) for x, y in zip(d.values(), row))


def test_shape_score_matrix_equals_shape_score_batch(frame_candidates) -> None:
    rng = np.random.default_rng(3)
    for det, cands, _ in frame_candidates:
        pts, heads = [p for p, _ in cands], [h for _, h in cands]
        feats = shape_features_batch(pts, heads, det.floor, det.params.voxel_m)
        for f in feats:
            f["support"] = float(rng.integers(0, 2))
        for f in feats[::3]:  # limits crossed, NaN
            f["width_m"] = 0.22
            f["depth_m"] = float("nan")
        keys = list(feats[0])
        M = np.array([[f[k] for k in keys] for f in feats])
        checks, conf = shape_score_matrix(M, {k: i for i, k in enumerate(keys)}, det.shape_limits)
        for (c, ch), row, cf in zip(shape_score_batch(feats, det.shape_limits), checks.tolist(), conf.tolist()):
            assert tuple(ch) == SCORE_CHECKS
            assert all(_same(x, y) for x, y in zip(ch.values(), row)) and _same(c, cf)


def test_classify_arrays_equals_dict_path(frame_candidates) -> None:
    """The detector's array path against its dict path (the same candidates): identical people,
    rejected candidates, confidences and features, keys in the same order."""
    for det, cands, fr in frame_candidates:
        det._z = np.asarray(fr.depth, np.float32)
        det._px_cache = None
        fast = det._classify(cands, fr.color)
        arrays = det._classify_arrays
        assert arrays(cands) is not None  # the frames take the array path
        try:
            det._classify_arrays = lambda c: None  # the dict path
            slow = det._classify(cands, fr.color)
        finally:
            det._classify_arrays = arrays
        for a, b in zip(fast, slow):
            assert len(a) == len(b)
            for p, q in zip(a, b):
                np.testing.assert_array_equal(p.position_m, q.position_m)
                np.testing.assert_array_equal(p.floor_position_m, q.floor_position_m)
                np.testing.assert_array_equal(p.head_m, q.head_m)
                assert (p.height_m, p.points, p.confidence) == (q.height_m, q.points, q.confidence)
                assert list(p.features) == list(q.features)
                assert all(_same(p.features[k], q.features[k]) for k in p.features)


def test_detector_with_a_given_floor_equals_dict_path() -> None:
    """A given floor (never checked, no pixel geometry): the same detections as the dict path."""
    fr = _frames()[0]
    ref = PeopleDetector(fr.intrinsics)
    ref.detect(fr.depth, fr.color)
    out = []
    for arrays in (True, False):
        det = PeopleDetector(fr.intrinsics, floor=ref.floor)
        if not arrays:
            det._classify_arrays = lambda c: None
        out.append(det.detect(fr.depth, fr.color))
    a, b = out
    assert (a.count, len(a.rejected)) == (b.count, len(b.rejected))
    for p, q in zip(a.people + a.rejected, b.people + b.rejected):
        assert p.confidence == q.confidence and list(p.features) == list(q.features)
        assert all(_same(p.features[k], q.features[k]) for k in p.features)
