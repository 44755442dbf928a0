"""Tracking people over frames: stable ids by floor-plane association (chapter 6).

Each track is a constant-velocity Kalman filter on the person's floor position (2D, in the
floor frame of :func:`pointloc.humans.stages.floor_basis`). Every frame the tracks are
predicted ``dt`` ahead, detections are matched to them by the Hungarian algorithm on the
Mahalanobis distance of the floor positions (gated), matched tracks are updated, unmatched
detections open new tracks, and tracks unseen for ``max_missed`` frames are closed. Ids are
never reused.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .detector import Detection, Person
from .stages import Plane, floor_basis

__all__ = ["Track", "Tracker"]


@dataclass
class Track:
    """One tracked person.

    Attributes
    ----------
    id : int
    x : (4,) float64
        State ``[right, forward, v_right, v_forward]`` on the floor (m, m/s).
    P : (4, 4) float64
        State covariance.
    hits, missed : int
        Frames matched, and consecutive frames unmatched.
    history : list of (2,) arrays
        Updated floor positions.
    """

    id: int
    x: NDArray[np.float64]
    P: NDArray[np.float64]
    hits: int = 1
    missed: int = 0
    history: list[NDArray[np.float64]] = field(default_factory=list)


class Tracker:
    """Constant-velocity floor-plane tracker with Hungarian association.

    Parameters
    ----------
    dt : float
        Seconds between frames (30 fps: 1/30).
    gate : float
        Largest Mahalanobis distance (chi-square, 2 degrees of freedom; 13.8 = 99.9 %) of a match.
    max_missed : int
        Frames a track survives without a match.
    accel_sigma : float
        Process noise: random acceleration, m/s^2.
    meas_sigma : float
        Floor-position measurement noise, metres.
    max_jump_m : float
        Matches farther than this from the prediction are refused whatever the covariance.
    """

    def __init__(
        self,
        dt: float = 1.0 / 30.0,
        gate: float = 13.8,
        max_missed: int = 10,
        accel_sigma: float = 3.0,
        meas_sigma: float = 0.08,
        max_jump_m: float = 0.8,
    ) -> None:
        if dt <= 0:
            raise InputError(f"dt must be > 0, got {dt}")
        self.dt = dt
        self.gate = gate
        self.max_missed = max_missed
        self.accel_sigma = accel_sigma
        self.meas_sigma = meas_sigma
        self.max_jump_m = max_jump_m
        self.tracks: list[Track] = []
        self._next_id = 1
        self._basis: NDArray[np.float64] | None = None

    def _matrices(self, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        F = np.eye(4)
        F[0, 2] = F[1, 3] = dt
        q = self.accel_sigma**2
        G = np.array([[dt * dt / 2, 0], [0, dt * dt / 2], [dt, 0], [0, dt]])
        return F, q * G @ G.T

    def reset(self) -> None:
        """Drop every track (ids keep counting up)."""
        self.tracks = []

    def update(self, detection: Detection | list[Person], floor: Plane | None = None, dt: float | None = None) -> list[Person]:
        """Associate one frame's people with the tracks and set their ``id``.

        Parameters
        ----------
        detection : Detection or list of Person
            The frame's people (their ``id`` fields are set in place).
        floor : Plane, optional
            Defaults to ``detection.floor``; the floor frame is taken from the first floor seen.
        dt : float, optional
            Seconds since the previous frame (default ``self.dt``).

        Returns
        -------
        list of Person
            The same people, with ids.
        """
        from scipy.optimize import linear_sum_assignment

        people = detection.people if isinstance(detection, Detection) else list(detection)
        fl = floor if floor is not None else (detection.floor if isinstance(detection, Detection) else None)
        if self._basis is None:
            if fl is None and people:
                raise InputError("the tracker needs the floor plane of the first frame with people")
            if fl is not None:
                self._basis = floor_basis(fl)
        dt = self.dt if dt is None else dt
        F, Q = self._matrices(dt)
        H = np.eye(2, 4)
        R = np.eye(2) * self.meas_sigma**2
        for t in self.tracks:
            t.x = F @ t.x
            t.P = F @ t.P @ F.T + Q
        z = np.array([(self._basis @ p.floor_position_m)[:2] for p in people]) if people else np.zeros((0, 2))
        nt, nd = len(self.tracks), len(people)
        matched_t: set[int] = set()
        matched_d: set[int] = set()
        if nt and nd:
            cost = np.full((nt, nd), 1e6)
            for i, t in enumerate(self.tracks):
                Sm = H @ t.P @ H.T + R
                Si = np.linalg.inv(Sm)
                r = z - t.x[:2]
                m2 = np.einsum("ij,jk,ik->i", r, Si, r)
                ok = (m2 <= self.gate) & (np.linalg.norm(r, axis=1) <= self.max_jump_m)
                cost[i, ok] = m2[ok]
            rows, cols = linear_sum_assignment(cost)
            for i, j in zip(rows, cols):
                if cost[i, j] >= 1e6:
                    continue
                t = self.tracks[i]
                Sm = H @ t.P @ H.T + R
                K = t.P @ H.T @ np.linalg.inv(Sm)
                t.x = t.x + K @ (z[j] - t.x[:2])
                t.P = (np.eye(4) - K @ H) @ t.P
                t.hits += 1
                t.missed = 0
                t.history.append(z[j].copy())
                people[j].id = t.id
                matched_t.add(i)
                matched_d.add(j)
        for i, t in enumerate(self.tracks):
            if i not in matched_t:
                t.missed += 1
        self.tracks = [t for t in self.tracks if t.missed <= self.max_missed]
        for j in range(nd):
            if j in matched_d:
                continue
            P0 = np.diag([self.meas_sigma**2, self.meas_sigma**2, 1.0, 1.0])
            t = Track(self._next_id, np.r_[z[j], 0.0, 0.0], P0, history=[z[j].copy()])
            self._next_id += 1
            self.tracks.append(t)
            people[j].id = t.id
        return people
