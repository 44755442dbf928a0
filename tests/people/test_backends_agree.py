"""The numba kernels against their numpy references, on what users see (chapter 6).

The detector runs the same chain with the compiled kernels (the implementation) and with the
plain numpy references (:data:`pointloc.humans.reference.REFERENCES`); on the bundled
``people-d435`` frames and on fresh studio seeds both give the same people and rejected
candidates, positions within 1 mm and confidences within 1e-6. Nothing here compares the last
bits of a float: the kernels sum and multiply in their own order.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from pointloc import datasets
from pointloc.humans import PeopleDetector
from pointloc.studio.scenes import people as people_scene


def _pair(intrinsics, frames):
    """Each frame through one detector per backend (floor cached after the first frame)."""
    out = {}
    for backend in ("numba", "numpy"):
        det = PeopleDetector(intrinsics, backend=backend)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no backend may print numpy warnings (notebook stderr)
            out[backend] = [det.detect(z) for z in frames]
    return out["numba"], out["numpy"]


def _assert_same(a, b, what):
    assert (a.status, a.count, len(a.rejected), a.clusters) == (b.status, b.count, len(b.rejected), b.clusters), what
    for p, q in zip(a.people + a.rejected, b.people + b.rejected):
        assert p.points == q.points, what
        np.testing.assert_allclose(p.position_m, q.position_m, rtol=0, atol=1e-3, err_msg=what)
        np.testing.assert_allclose(p.floor_position_m, q.floor_position_m, rtol=0, atol=1e-3, err_msg=what)
        assert abs(p.height_m - q.height_m) < 1e-3, what
        assert abs(p.confidence - q.confidence) < 1e-6, (what, p.confidence, q.confidence)


def test_backends_agree_on_the_bundled_frames():
    samples = list(datasets.load("people-d435", check=False))
    by_seq: dict = {}
    for s in samples:
        by_seq.setdefault(s.truth["sequence"], []).append(s)
    n = 0
    for seq, group in by_seq.items():
        # the first frame fits the floor, the others run with it cached
        a, b = _pair(group[0].intrinsics, [s.depth for s in group])
        for s, da, db in zip(group, a, b):
            _assert_same(da, db, s.name)
            n += da.count + len(da.rejected)
    assert n >= 100  # enough candidates for the comparison to mean something


@pytest.mark.parametrize("seed", [10100, 10101, 10102, 10103, 10104, 10105])
def test_backends_agree_on_fresh_seeds(seed):
    s = people_scene.generate(seed, sensor="d435", with_color=False)
    a, b = _pair(s.intrinsics, [s.depth, s.depth])
    for da, db in zip(a, b):
        _assert_same(da, db, f"seed {seed}")
