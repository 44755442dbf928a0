"""Gradient-boosted decision trees for telling people from things (chapter 6).

A small, dependency-free implementation (numpy only) of boosted regression trees on the
logistic loss (Friedman's gradient boosting with Newton leaf values, as in XGBoost): each
tree is a complete binary tree of fixed depth on thresholds taken from the training inputs'
quantiles; its leaves add to the log-odds that a candidate is a person. Training is
deterministic (no sampling). :class:`BoostedTrees` evaluates all trees of a model at once
(one gather per tree level), so scoring a candidate costs a few tens of microseconds.

The detector's default model (``pointloc/humans/models/people.json``, :func:`load_model`) is trained by
``tools/train_people_model.py`` on studio frames of seeds the evaluation never uses.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from operator import itemgetter

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

__all__ = ["BoostedTrees", "fit_boosted_trees", "feature_vector", "feature_matrix", "from_sklearn", "load_model",
           "model_json"]


def feature_vector(features: dict[str, float], inputs: Sequence[str]) -> NDArray[np.float64]:
    """The named measures of a candidate as an input vector (missing or non-finite: -1)."""
    out = np.array([features.get(k, -1.0) for k in inputs], np.float64)
    out[~np.isfinite(out)] = -1.0
    return out


def feature_matrix(features: Sequence[dict[str, float]], inputs: Sequence[str]) -> NDArray[np.float64]:
    """:func:`feature_vector` of many candidates as the rows of one (K, len(inputs)) array."""
    get = itemgetter(*inputs)
    rows = []
    for f in features:
        try:
            rows.append(get(f))
        except KeyError:
            rows.append([f.get(k, -1.0) for k in inputs])
    out = np.array(rows, np.float64).reshape(len(features), len(inputs))
    out[~np.isfinite(out)] = -1.0
    return out


@dataclass(frozen=True)
class BoostedTrees:
    """A boosted-trees classifier: ``p = 1 / (1 + exp(-(base + sum_t leaf_t(x))))``.

    Attributes
    ----------
    inputs : tuple of str
        Names of the input measures (keys of a candidate's ``features``), in order.
    base : float
        Initial log-odds.
    depth : int
        Depth of every tree.
    feature : (T, 2**depth - 1) int64
        Input index tested at each internal node (breadth-first order).
    threshold : (T, 2**depth - 1) float64
        A sample goes to the right child when its input is greater than the threshold
        (``inf``: the node did not split, everything goes left).
    leaf : (T, 2**depth) float64
        Log-odds added by each leaf.
    threshold_p : float
        Probability at which a candidate is accepted.
    """

    inputs: tuple[str, ...]
    base: float
    depth: int
    feature: NDArray[np.int64]
    threshold: NDArray[np.float64]
    leaf: NDArray[np.float64]
    threshold_p: float = 0.5

    def decision(self, X: ArrayLike, backend: str = "numba") -> NDArray[np.float64]:
        """Log-odds of each row of ``X`` (N, len(inputs)).

        ``backend="numba"``: walk the trees in the kernel
        :func:`pointloc.humans.kernels.tree_decision`; ``"numpy"``: the flat numpy gathers below
        (its reference).
        """
        X = np.ascontiguousarray(np.atleast_2d(np.asarray(X, np.float64)))
        if backend == "numba" and X.ndim == 2 and X.shape[1] == len(self.inputs):
            from .kernels import tree_decision

            return tree_decision(X, np.ascontiguousarray(self.feature, np.int64),
                                 np.ascontiguousarray(self.threshold, np.float64),
                                 np.ascontiguousarray(self.leaf, np.float64), int(self.depth), float(self.base))
        n, k = X.shape
        T, nint = self.feature.shape
        nleaf = self.leaf.shape[1]
        # all trees of all rows at once: flat gathers (``take``) into the stacked node arrays
        feat, thr, leaf = self.feature.ravel(), self.threshold.ravel(), self.leaf.ravel()
        xf = X.ravel()
        tree0 = np.arange(T)[None, :] * nint
        row0 = np.arange(n)[:, None] * k
        node = np.zeros((n, T), np.int64)
        for _ in range(self.depth):
            at = tree0 + node
            go = xf.take(row0 + feat.take(at)) > thr.take(at)
            node = 2 * node + 1 + go
        leaves = node - (2 ** self.depth - 1)
        return self.base + leaf.take(np.arange(T)[None, :] * nleaf + leaves).sum(axis=1)

    def probability(self, features: dict[str, float], limits: Any = None) -> float:
        """Probability (0..1) that a candidate with these measures is a person.

        ``limits`` is accepted and not used.
        """
        z = float(self.decision(feature_vector(features, self.inputs)[None])[0])
        return float(1.0 / (1.0 + np.exp(-np.clip(z, -50.0, 50.0))))

    def to_dict(self) -> dict[str, Any]:
        """Plain lists (for writing the model as Python source or JSON)."""
        return {
            "inputs": list(self.inputs), "base": self.base, "depth": self.depth,
            "feature": self.feature.tolist(), "threshold": self.threshold.tolist(),
            "leaf": self.leaf.tolist(), "threshold_p": self.threshold_p,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "BoostedTrees":
        """Inverse of :meth:`to_dict` (a ``None`` threshold is ``inf``: a node that does not split)."""
        thr = np.array([[np.inf if v is None else v for v in row] for row in d["threshold"]], np.float64)
        return cls(tuple(d["inputs"]), float(d["base"]), int(d["depth"]),
                   np.asarray(d["feature"], np.int64), thr,
                   np.asarray(d["leaf"], np.float64), float(d.get("threshold_p", 0.5)))


def load_model(name: str = "people") -> BoostedTrees:
    """A model shipped with the package: ``pointloc/humans/models/NAME.json`` (package data, read
    with :mod:`importlib.resources`; the file also records its training data, seeds and settings).

    Raises
    ------
    InputError
        No model of that name.
    """
    import json
    from importlib import resources

    if name in _MODELS:
        return _MODELS[name]
    f = resources.files("pointloc.humans") / "models" / f"{name}.json"
    if not f.is_file():
        raise InputError(f"no people model named {name!r} (pointloc/humans/models/{name}.json)")
    _MODELS[name] = m = BoostedTrees.from_dict(json.loads(f.read_text()))
    return m


_MODELS: dict[str, BoostedTrees] = {}


def from_sklearn(clf: Any, inputs: Sequence[str], threshold_p: float = 0.5) -> BoostedTrees:
    """A fitted scikit-learn ``GradientBoostingClassifier`` (binary, log-loss) as the complete
    depth-``max_depth`` trees that :func:`pointloc.humans.kernels.tree_decision` evaluates.

    A leaf of the scikit-learn tree above the full depth becomes a node that sends everything
    left (threshold ``inf``) down to the full depth; the leaf values are scaled by the learning
    rate; ``base`` is the classifier's initial log-odds. scikit-learn compares ``float32(x) <=
    threshold``; the exported trees compare ``x > threshold`` in float64, the same wherever
    ``x`` is a float32 value (the measures are float32 depths and voxel centroids at heart).

    Raises
    ------
    InputError
        Not a fitted binary classifier on ``len(inputs)`` inputs.
    """
    est = getattr(clf, "estimators_", None)
    if est is None or est.ndim != 2 or est.shape[1] != 1 or getattr(clf, "n_features_in_", -1) != len(inputs):
        raise InputError(f"expected a fitted binary GradientBoostingClassifier on {len(inputs)} inputs")
    depth = int(clf.max_depth)
    T = est.shape[0]
    nint = 2 ** depth - 1
    feat = np.zeros((T, nint), np.int64)
    thr = np.full((T, nint), np.inf)
    leaf = np.zeros((T, 2 ** depth))
    lr = float(clf.learning_rate)
    for t in range(T):
        tr = est[t, 0].tree_
        stack = [(0, 0, 0)]  # (position in the complete tree, scikit-learn node, level)
        while stack:
            k, n, lev = stack.pop()
            is_leaf = tr.children_left[n] == -1
            if lev == depth:
                leaf[t, k - nint] = lr * float(tr.value[n].ravel()[0])
                continue
            if is_leaf:
                stack += [(2 * k + 1, n, lev + 1), (2 * k + 2, n, lev + 1)]
            else:
                feat[t, k] = int(tr.feature[n])
                thr[t, k] = float(tr.threshold[n])
                stack += [(2 * k + 1, int(tr.children_left[n]), lev + 1), (2 * k + 2, int(tr.children_right[n]), lev + 1)]
    x0 = np.zeros((1, len(inputs)))
    base = float(clf.decision_function(x0)[0]) - lr * float(sum(e[0].predict(x0)[0] for e in est))
    return BoostedTrees(tuple(inputs), base, depth, feat, thr, leaf, float(threshold_p))


def robust_thresholds(threshold: NDArray[np.float64]) -> NDArray[np.float64]:
    """Split thresholds moved up by 1e-9 relative (1e-12 absolute near 0): a measure equal to a
    training value (quantised widths, counts) then falls on its training side on every machine,
    whatever the last bits of its arithmetic."""
    t = np.array(threshold, np.float64)
    fin = np.isfinite(t)
    t[fin] = t[fin] + 1e-9 * np.maximum(np.abs(t[fin]), 1e-3)
    return t


def model_json(model: BoostedTrees, training: dict[str, Any]) -> str:
    """The text of a model file (:func:`load_model`): the trees, one per line, and ``training``
    (tool, settings, data seeds)."""
    import json

    d = model.to_dict()
    d["threshold"] = [[v if np.isfinite(v) else None for v in row] for row in model.threshold.tolist()]
    head = {"format": "pointloc.people.boosted-trees/1", "training": training,
            **{k: d[k] for k in ("inputs", "base", "depth", "threshold_p")}}
    parts = ["  " + json.dumps({k: v}, indent=2)[1:-1].strip().replace("\n", "\n  ") for k, v in head.items()]
    for k in ("feature", "threshold", "leaf"):
        rows = ",\n    ".join(json.dumps(r, separators=(",", ":")) for r in d[k])
        parts.append(f'  "{k}": [\n    {rows}\n  ]')
    return "{\n" + ",\n".join(parts) + "\n}\n"


def _apply(X: NDArray[np.float64], feat: NDArray[np.int64], thr: NDArray[np.float64], depth: int) -> NDArray[np.int64]:
    node = np.zeros(len(X), np.int64)
    r = np.arange(len(X))
    for _ in range(depth):
        node = 2 * node + 1 + (X[r, feat[node]] > thr[node])
    return node - (2 ** depth - 1)


def fit_boosted_trees(
    X: ArrayLike, y: ArrayLike, inputs: Sequence[str], weights: ArrayLike | None = None, n_trees: int = 300,
    depth: int = 3, learning_rate: float = 0.05, l2: float = 1.0, min_leaf: int = 5, n_bins: int = 32,
    threshold_p: float = 0.5,
) -> BoostedTrees:
    """Fit a :class:`BoostedTrees` classifier (logistic loss, Newton steps, L2 on leaf values).

    Parameters
    ----------
    X : (N, K) float
        Inputs (see :func:`feature_vector`).
    y : (N,) 0/1
        1 = person.
    inputs : sequence of str
        The K input names.
    weights : (N,) float, optional
        Sample weights (0 leaves a sample out).
    n_trees, depth : int
        Number and depth of the trees.
    learning_rate : float
        Shrinkage of every tree's leaves.
    l2 : float
        Ridge penalty on the leaf values (Newton step ``-G / (H + l2)``).
    min_leaf : int
        Fewest training samples on either side of a split.
    n_bins : int
        Candidate thresholds per input: its training quantiles.
    threshold_p : float
        Stored acceptance probability.

    Raises
    ------
    InputError
        Shapes do not match or a class is missing.
    """
    X = np.asarray(X, np.float64)
    y = np.asarray(y, np.float64).ravel()
    n, k = X.shape
    if y.size != n or len(inputs) != k:
        raise InputError(f"X is {X.shape}, y has {y.size} values and there are {len(inputs)} input names")
    w = np.ones(n) if weights is None else np.asarray(weights, np.float64).ravel()
    if len(set(y[w > 0].tolist())) < 2:
        raise InputError("training needs candidates of both classes")
    edges: list[NDArray[np.float64]] = []
    Xb = np.zeros((n, k), np.int64)
    for j in range(k):
        q = np.unique(np.quantile(X[w > 0, j], np.linspace(0.0, 1.0, n_bins + 1)[1:-1]))
        edges.append(q)
        Xb[:, j] = np.searchsorted(q, X[:, j], side="left")  # bin b holds edges[b-1] < x <= edges[b]
    nb = n_bins
    p0 = float(np.clip(np.average(y, weights=w), 1e-3, 1 - 1e-3))
    base = float(np.log(p0 / (1.0 - p0)))
    F = np.full(n, base)
    nint = 2 ** depth - 1
    feat = np.zeros((n_trees, nint), np.int64)
    thr = np.full((n_trees, nint), np.inf)
    leaf = np.zeros((n_trees, 2 ** depth))
    off = np.arange(k) * nb
    for t in range(n_trees):
        p = 1.0 / (1.0 + np.exp(-F))
        g = (p - y) * w
        h = np.maximum(p * (1.0 - p), 1e-6) * w
        node = np.zeros(n, np.int64)
        for lev in range(depth):
            for nid in range(2 ** lev - 1, 2 ** (lev + 1) - 1):
                idx = np.flatnonzero((node == nid) & (w > 0))
                if idx.size < 2 * min_leaf:
                    continue
                flat = (Xb[idx] + off).ravel()
                G = np.bincount(flat, np.repeat(g[idx], k), k * nb).reshape(k, nb)
                Hs = np.bincount(flat, np.repeat(h[idx], k), k * nb).reshape(k, nb)
                C = np.bincount(flat, minlength=k * nb).reshape(k, nb)
                GL, HL, CL = G.cumsum(1), Hs.cumsum(1), C.cumsum(1)
                Gt, Ht, Ct = GL[:, -1:], HL[:, -1:], CL[:, -1:]
                gain = GL ** 2 / (HL + l2) + (Gt - GL) ** 2 / (Ht - HL + l2) - Gt ** 2 / (Ht + l2)
                ok = (CL >= min_leaf) & (Ct - CL >= min_leaf)
                for j in range(k):
                    ok[j, len(edges[j]):] = False
                gain = np.where(ok, gain, -np.inf)
                j, b = np.unravel_index(int(np.argmax(gain)), gain.shape)
                if not np.isfinite(gain[j, b]) or gain[j, b] <= 1e-12:
                    continue
                feat[t, nid] = j
                thr[t, nid] = robust_thresholds(edges[j][b])
                sel = np.flatnonzero(node == nid)
                node[sel] = 2 * nid + 1 + (X[sel, j] > edges[j][b])
            stay = (node >= 2 ** lev - 1) & (node < 2 ** (lev + 1) - 1)
            node[stay] = 2 * node[stay] + 1
        lv = _apply(X, feat[t], thr[t], depth)
        G = np.bincount(lv, g, 2 ** depth)
        Hs = np.bincount(lv, h, 2 ** depth)
        leaf[t] = -learning_rate * G / (Hs + l2)
        F += leaf[t, lv]
    return BoostedTrees(tuple(inputs), base, depth, feat, thr, leaf, float(threshold_p))
