"""The people model is data: ``pointloc/humans/models/people.json`` (chapter 6)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pointloc.errors import InputError
from pointloc.humans.boost import BoostedTrees, load_model, model_json


def _walk(M: BoostedTrees, X: np.ndarray) -> np.ndarray:
    """Each tree walked node by node (the plain reference of the tree kernel)."""
    ref = np.empty(len(X))
    for i, x in enumerate(X):
        z = M.base
        for t in range(M.feature.shape[0]):
            node = 0
            for _ in range(M.depth):
                node = 2 * node + 1 + int(x[M.feature[t, node]] > M.threshold[t, node])
            z += M.leaf[t, node - (2 ** M.depth - 1)]
        ref[i] = z
    return ref


def test_model_file_records_its_training_and_loads():
    from importlib import resources

    raw = json.loads((resources.files("pointloc.humans") / "models" / "people.json").read_text())
    tr = raw["training"]
    assert tr["data"]["seeds"] == [5000, 6399] and tr["settings"]["n_trees"] == 300
    M = load_model("people")
    assert M.feature.shape == (300, 15) and M.leaf.shape == (300, 16) and len(M.inputs) == 69
    with pytest.raises(InputError, match="no people model"):
        load_model("nobody")


def test_tree_kernel_and_numpy_gathers_equal_a_tree_walk():
    M = load_model("people")
    rng = np.random.default_rng(5)
    X = rng.normal(0.0, 1.0, (25, len(M.inputs)))
    fin = M.threshold[np.isfinite(M.threshold)]
    X[:5] = rng.choice(fin, (5, len(M.inputs)))  # values on the thresholds themselves
    ref = _walk(M, X)
    np.testing.assert_allclose(M.decision(X), ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(M.decision(X, backend="numpy"), ref, rtol=0, atol=1e-9)


def test_model_json_round_trips():
    M = load_model("people")
    M2 = BoostedTrees.from_dict(json.loads(model_json(M, {"tool": "test"})))
    X = np.random.default_rng(1).normal(size=(40, len(M.inputs)))
    np.testing.assert_allclose(M2.decision(X), M.decision(X), rtol=0, atol=1e-12)


def test_every_kernel_has_one_registered_reference():
    import importlib

    from pointloc.humans import kernels
    from pointloc.humans.reference import REFERENCES

    public = {k for k in kernels.__all__ if callable(getattr(kernels, k)) and k != "warm_up"}
    assert public == set(REFERENCES)
    for ref in REFERENCES.values():
        path = ref.split(" ")[0]
        mod, _, name = path.rpartition(".")
        while mod and name:
            try:
                obj = importlib.import_module(mod)
                break
            except ImportError:
                mod, _, first = mod.rpartition(".")
                name = first + "." + name
        for part in name.split("."):
            obj = getattr(obj, part)  # the reference exists


def test_results_have_one_json_rounding():
    from pointloc.humans.detector import Detection, Person, json_ready
    from pointloc.humans.stages import Plane

    p = Person(position_m=np.array([0.123456, -1.0, 2.0]), floor_position_m=np.array([0.1, 1.2, 2.0000049]),
               head_m=np.zeros(3), height_m=np.float64(1.712345), points=np.int64(300), confidence=0.987654321)
    d = Detection([p], floor=Plane.from_coefficients([0.0, -1.0, 0.0, 1.23456789]), timing_ms={"total": 2.345678})
    out = json.loads(json.dumps(d.to_dict("x", 3)))
    assert out["people"][0] == {"id": None, "position_m": [0.1235, -1.0, 2.0], "floor_position_m": [0.1, 1.2, 2.0],
                                "height_m": 1.7123, "points": 300, "confidence": 0.9877}
    assert out["floor"] == [0.0, -1.0, 0.0, 1.234568] and out["timing_ms"] == {"total": 2.3457}
    assert json_ready({"a": (np.float32(0.5), True)}) == {"a": [0.5, True]}


def test_sklearn_gradient_boosting_round_trips_through_the_export():
    """A scikit-learn fit exported to the kernel's arrays gives scikit-learn's probabilities."""
    sk = pytest.importorskip("sklearn.ensemble")
    from pointloc.humans.boost import from_sklearn

    rng = np.random.default_rng(3)
    X = rng.normal(size=(600, 6)).astype(np.float32).astype(np.float64)
    X[:, 4] = np.round(X[:, 4] * 4) / 4  # a quantised measure: values on the thresholds
    y = ((X[:, 0] ** 2 + X[:, 1] ** 2 < 1.2) ^ (X[:, 4] > 0.5)).astype(int)
    clf = sk.GradientBoostingClassifier(n_estimators=60, max_depth=4, learning_rate=0.1, min_samples_leaf=20,
                                        random_state=0).fit(X, y)
    M = from_sklearn(clf, [f"x{i}" for i in range(6)], threshold_p=0.4)
    Xt = rng.normal(size=(300, 6)).astype(np.float32).astype(np.float64)
    Xt[:, 4] = np.round(Xt[:, 4] * 4) / 4
    ref = clf.predict_proba(Xt)[:, 1]
    for backend in ("numba", "numpy"):
        p = 1.0 / (1.0 + np.exp(-M.decision(Xt, backend=backend)))
        np.testing.assert_allclose(p, ref, rtol=0, atol=1e-9)
    M2 = BoostedTrees.from_dict(json.loads(model_json(M, {"fit": "sklearn"})))
    np.testing.assert_allclose(M2.decision(Xt), M.decision(Xt), rtol=0, atol=1e-12)
