# %% [markdown]
# # Chapter 3 - the line of sight and the `locate` pipeline
#
# The report drew the 2D line from the eye through the fingertip and searched along it with an SSD
# window for a colour-uniform region (a search "not functioning optimally"), with no recognition of
# the object, and found that objects had to be at least 8 cm apart.
#
# Here: the report's SSD search (baseline), the first segmented object on the 2D line, and the 3D
# line of sight cast into the scene's stereo depth (`pointloc.los.cast_ray`), chained with chapter 2
# and the epipolar matching of chapter 5 in `pointloc.pipeline.locate`.

# %%
from pointloc.viz import setup_notebook; setup_notebook()

# %%
import numpy as np
import matplotlib.pyplot as plt
import cv2
from pointloc import datasets, features as F, fingertip as FT, los
from pointloc.pipeline import locate, evaluate_locate, evaluate_pixel
from pointloc.viz.pointing import show_locate, plot_rate_vs, show_ray_profile
cv2.setNumThreads(1)
trials = datasets.load("pointing-30")

# %% [markdown]
# ## Figure 6: eye, fingertip, line of sight and the detected object

# %%
s = trials[2]
res = locate(s.left, s.right, s.rig)
d = res.to_dict()
print("status", d["status"], "| target", d["target"]["label"], "| position (m)", np.round(d["target"]["position_m"], 2),
      "| distance %.2f m" % d["target"]["distance_m"])
print("true target", [o for o in s.truth["objects"] if o["id"] == s.truth["target_id"]][0]["color_name"],
      [o for o in s.truth["objects"] if o["id"] == s.truth["target_id"]][0]["shape"],
      "at", np.round(s.truth["target_position_m"], 2))
show_locate(s.left, res, truth=s.truth)
plt.show()

# %% [markdown]
# ## `locate` as stages
#
# `locate` calls one plain function per stage, in order, each in its chapter's module, and keeps
# each stage's result in `LocateResult.stages` (for figures like the ones below and for
# debugging); its settings are one frozen `LocateConfig` (any field can also be given to `locate`
# as a keyword).

# %%
from pointloc.pipeline import LocateConfig, STAGES
print("stages:", ", ".join(STAGES[:-1]))
print("kept:  ", ", ".join(res.stages))
print("the hand stage's 2D fingertip moved by the stereo stages (px):",
      round(float(np.hypot(*(res.stages["hand"][1] - res.fingertip)))))
cfg = LocateConfig()
print("settings:", ", ".join(f"{k}={getattr(cfg, k)!r}" for k in ("face_detector", "los_method", "reach_m", "hand_behind_eye_m")))

# %% [markdown]
# ## The 3D line of sight cast into the scene
#
# Along the 2D line (rectified left image) each pixel is matched in the right image near the
# disparity the 3D ray predicts there; the ray meets the scene where its depth reaches the depth of
# the surface seen.

# %%
view = los.stereo_view(s.rig, s.left, s.right)
el, tl = view.to_rect(np.vstack([res.eye, res.fingertip]))
E = (view.R1 @ res.eye_m); T = (view.R1 @ res.fingertip_m)
cast = los.cast_ray(view, el, tl, E, T)
print("samples", len(cast.ts), "| hit at sample", cast.hit, "| surface point (m)", np.round(cast.points[cast.hit], 2))
show_ray_profile(cast)
plt.show()

# %% [markdown]
# ## Which method picks the right target on `pointing-30`
#
# - SSD baseline: the report's uniform-window search along the 2D line (a pixel: right when the
#   nearest projected object centre is the target);
# - 2D: the first segmented object on the 2D line after the fingertip;
# - 3D: the 3D line of sight cast into the stereo depth (the default).
#
# Both `locate` methods use the same eye and fingertip (with the fingertip found in depth when the
# finger points toward the cameras, chapter 2). The target's centre is the line of sight's point at
# the object blob's centroid, or, when the line of sight runs nearly along the viewing direction
# (cosine above 0.6: the ray then fixes the depth badly), the blob's own stereo centre pushed back by
# half its size (`position_source` in the result). Position error: distance from the located centre
# to the true target centre (cm), median over the right targets and over every located target.
#
# **A target is right when it is the true object AND its centre is within 10 cm of the true
# centre** (`evaluate_locate`, `pipeline.RIGHT_TARGET_MAX_ERROR_M`); "nearest" counts the first
# condition alone (the nearest true object is the target, at any distance).
#

# %%
rows = {"3d": [], "2d": []}
ssd_ok = 0
for s in trials:
    for m in rows:
        rows[m].append(evaluate_locate(locate(s.left, s.right, s.rig, los_method=m), s.truth))
    r = FT.detect_features(s.left)
    if r.fingertip is not None:
        hit = los.ssd_search(s.left, los.line_of_sight_2d(r.eye, r.fingertip))
        ssd_ok += evaluate_pixel(hit.pixel, s.truth, s.rig)
print(f"{'method':8s}{'right (10 cm)':>14s}{'nearest':>9s}{'median error (cm)':>19s}{'(all located)':>15s}"
      f"{'colour ok':>11s}{'shape ok':>10s}")
print(f"{'SSD':8s}{'':>14s}{ssd_ok:>6d}/{len(trials)}")
for m, rr in rows.items():
    err = 100 * np.nanmedian([e["error_m"] for e in rr if e["correct"]]) if any(e["correct"] for e in rr) else np.nan
    err_all = 100 * np.nanmedian([e["error_m"] for e in rr])
    print(f"{m:8s}{sum(e['correct'] for e in rr):>11d}/{len(rr)}{sum(e['nearest_ok'] for e in rr):>6d}/{len(rr)}"
          f"{err:>19.1f}{err_all:>15.1f}{sum(e['color_ok'] for e in rr):>11d}{sum(e['shape_ok'] for e in rr):>10d}")
print("status counts (3d):", {k: sum(e["status"] == k for e in rows["3d"]) for k in ("ok", "no-face", "no-eye", "no-hand", "no-target")})


# %% [markdown]
# ## Distance and spacing sweeps (`pointing-sweep`)
#
# The target at 0.4-3.0 m from the camera, and the target between two neighbours with gaps of 2 to
# 16 cm (three trials per gap in the bundled sweep; 30 fresh trials per gap below and in the chapter text).

# %%
sweep = datasets.load("pointing-sweep")
res3 = [(s.truth["sweep"], s.truth["sweep_value"], evaluate_locate(locate(s.left, s.right, s.rig), s.truth)) for s in sweep]
dist = [(v, e) for k, v, e in res3 if k == "distance"]
def err_cm(e):
    """The position error in cm to 0.1 cm within the 10 cm cap; beyond it only its class."""
    return f"{100 * e['error_m']:.1f}" if e["error_m"] < 0.1 else ("> 10" if np.isfinite(e["error_m"]) else "-")

print(" distance (m)  right  nearest  error (cm)")
for v, e in dist:
    print(f"{v:12.1f}  {str(e['correct']):>5s}  {str(e['nearest_ok']):>7s}  {err_cm(e):>10s}")
gaps = sorted({v for k, v, e in res3 if k == "spacing"})
rate = [np.mean([e["correct"] for k, v, e in res3 if k == "spacing" and v == g]) for g in gaps]
print("gap (cm):", [round(g * 100) for g in gaps])
print("right   :", [round(float(r), 2) for r in rate])

# %% [markdown]
# ### The 8 cm spacing on fresh trials
#
# Three trials per gap cannot measure a 90 % rate. `spacing_sweep` generates fresh spacing trials
# (the bundled sweep's rig, seeds `21000 + 100 * gap_cm + trial`, written and read back as JPEG
# like `pointloc data build`) and locates them. The 8 cm gap, 30 trials (trials 0-15 were looked
# at when the round's failures were fixed, 16-29 were not); the chapter text gives all seven gaps
# from 2 to 16 cm, 30 trials each (about 5 minutes).

# %%
from pointloc.bench_locate import spacing_sweep

for row in spacing_sweep(gaps_cm=(8,), trials=range(30)):
    print(f"gap {row['gap_cm']} cm: {row['right']} / {row['trials']} right ({100 * row['rate']:.0f} %), "
          f"fingertip within 5 px {row['fingertip_ok']}, median error {100 * row['median_error_m']:.1f} cm, "
          f"wrong: {row['wrong']}")

# %% [markdown]
# ## Targets nearer than 1 m
#
# Fresh trials with the target 0.45-0.95 m from the camera (`generate("pointing", seed,
# target_distance_m=...)`, one per distance; seeds 9800 + 10 k, the ones the fourth round looked
# at). The person points almost at the cameras: the hand is in front of the chin or the neck and
# its blob merges with them, so the fingertip is rarely within 5 px; the object pointed through the
# hand (chapter 2) still picks the target in most of them.

# %%
from pointloc.studio import generate
print(" distance (m)  right  nearest  error (cm)  fingertip (px)  method")
for k, dist_m in enumerate((0.45, 0.55, 0.65, 0.75, 0.85, 0.95)):
    s = generate("pointing", 9800 + 10 * k, target_distance_m=dist_m)
    r = locate(s.left, s.right, s.rig)
    e = evaluate_locate(r, s.truth)
    meth = r.target["method"] if r.target else r.status
    print(f"{dist_m:12.2f}  {str(e['correct']):>5s}  {str(e['nearest_ok']):>7s}  {err_cm(e):>10s}"
          f"  {e['fingertip_err_px']:14.0f}  {meth}")

# %% [markdown]
# ## Fresh trials
#
# `pointing-30` is where the chain was built. Forty fresh studio trials (seeds 47000-47039, the
# bundled trials' rig, written and read back as JPEG like `pointloc data build`), never looked at
# while it was: counts of faces, eyes and fingertips (within 5 px) and of right targets.

# %%
import tempfile
from pathlib import Path
from pointloc.studio.build import RIG_SEED
counts = dict(face=0, eye=0, fingertip=0, right=0, nearest=0)
errs = []
with tempfile.TemporaryDirectory() as tmp:
    for seed in range(47000, 47040):
        g = generate("pointing", seed, rig_seed=RIG_SEED)
        s = datasets.read_stereo_sample(datasets.write_stereo_sample(Path(tmp) / str(seed), g.left, g.right, g.rig,
                                                                     g.truth, image_format="jpg", jpeg_quality=92))
        r = locate(s.left, s.right, s.rig)
        e = evaluate_locate(r, s.truth)
        counts["face"] += r.face is not None and F.box_iou(r.face, s.truth["face_box"]) >= 0.5
        counts["eye"] += e["eye_err_px"] <= 5.0
        counts["fingertip"] += e["fingertip_err_px"] <= 5.0
        counts["right"] += e["correct"]
        counts["nearest"] += e["nearest_ok"]
        if e["correct"]:
            errs.append(e["error_m"])
print(", ".join(f"{k} {v}/40" for k, v in counts.items()), f"| median error of the right targets {100 * np.median(errs):.1f} cm")


# %%
fig, axs = plt.subplots(1, 2, figsize=(11, 3.8))
plot_rate_vs([v for v, e in dist], {"3d": [float(e["correct"]) for v, e in dist]}, "target distance (m)", ax=axs[0],
             title="right target (10 cm cap) against distance")
plot_rate_vs(np.array(gaps) * 100, {"3d": rate}, "gap between objects (cm)", ax=axs[1],
             title="right target (10 cm cap) against spacing")
plt.show()

# %% [markdown]
# ## Speed
#
# Per-stage wall time of `locate` (one OpenCV thread), 640x480 pairs, beside the OpenCV peer
# doing the same measuring steps (Haar cascades on the whole image, both images rectified, a
# full-frame SGBM: `bench_locate.OpenCVPeer`); `depth_3d` is our eye, fingertip, ray, object and
# triangulation stages together, against the peer's SGBM. `pointloc bench locate` runs all 30.

# %%
# NBVAL_IGNORE_OUTPUT
from pointloc.bench_locate import bench_locate
for r in bench_locate(trials[:5], repeats=3):
    if "median_ms" in r:
        peer = "" if r["peer_median_ms"] is None else f"   peer median {r['peer_median_ms']:7.1f} ms"
        print(f"{r['stage']:12s} median {r['median_ms']:7.1f} ms   p90 {r['p90_ms']:7.1f} ms{peer}")
