"""The overlay video of live stereo (``pointloc locate --live --out``): OpenCV drawing on the
left frame, called by the CLI through :func:`pointloc.live.run_live`'s ``overlay``."""
from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["draw_overlay"]


def draw_overlay(rgb: NDArray[np.uint8], result: Any, confirmed: dict[str, Any] | None = None,
                 fps: float | None = None) -> NDArray[np.uint8]:
    """The left frame with the located features drawn, for the overlay video of ``--live``.

    Face box (blue), eye (cyan), fingertip (magenta), the line of sight from the eye through the
    fingertip to the target, the target's box (yellow; green and ``CONFIRMED`` once confirmed),
    the status and the frame rate.

    Parameters
    ----------
    rgb : (H, W, 3) uint8
        The left frame, RGB.
    result : pointloc.pipeline.LocateResult
        The pair's result (pixels of the left image).
    confirmed : dict, optional
        The confirmed target (:class:`pointloc.live.TargetConfirmer`), or None.
    fps : float, optional
        Pairs a second so far, written at the bottom.

    Returns
    -------
    (H, W, 3) uint8
        BGR (for ``cv2.VideoWriter``).
    """
    img = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    if result.face is not None:
        x, y, w, h = (int(v) for v in result.face)
        cv2.rectangle(img, (x, y), (x + w, y + h), (255, 128, 0), 2)
    pts = {}
    for name, p, col in (("eye", result.eye, (255, 255, 0)), ("tip", result.fingertip, (255, 0, 255))):
        if p is not None and np.all(np.isfinite(p)):
            pts[name] = (int(round(p[0])), int(round(p[1])))
            cv2.circle(img, pts[name], 4, col, -1)
    t = result.target
    good = confirmed is not None
    if t is not None:
        col = (0, 200, 0) if good else (0, 220, 255)
        if "eye" in pts and t.get("pixel") is not None:
            cv2.line(img, pts["eye"], (int(t["pixel"][0]), int(t["pixel"][1])), col, 1, cv2.LINE_AA)
        if t.get("box") is not None:
            x, y, w, h = (int(v) for v in t["box"])
            cv2.rectangle(img, (x, y), (x + w, y + h), col, 3 if good else 2)
            text = t.get("label", "")
            if t.get("distance_m") is not None:
                text += f" {t['distance_m']:.2f} m"
            cv2.putText(img, text, (x, max(12, y - 6)), cv2.FONT_HERSHEY_SIMPLEX, 0.5, col, 1, cv2.LINE_AA)
    status = result.status + (" CONFIRMED " + confirmed["label"] if good else "")
    cv2.putText(img, status, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
    if fps is not None:
        cv2.putText(img, f"{fps:.1f} pairs/s", (8, img.shape[0] - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (255, 255, 255), 1, cv2.LINE_AA)
    return img
