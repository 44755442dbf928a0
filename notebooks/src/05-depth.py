# %% [markdown]
# # 05 · Depth from disparity
#
# The report takes the target's pixel in the left image, slides a window along its epipolar
# line in the right image, keeps the position with the smallest sum of squared differences
# (SSD), and turns the disparity d into depth with **Z = f T / d**. It reported a median depth
# error of about 11 %. `pointloc.depth` keeps that method (`score="ssd"`, straight F line) and
# adds zero-mean NCC, parabolic sub-pixel refinement, a coarse-to-fine window, the exact
# epipolar curve of a calibrated, distorted rig, the left-right check, triangulation, the
# error model and OpenCV's semi-global matcher for dense maps. Rectified pairs are matched by
# default with our refined semi-global matcher (`dp.sgm_refined_disparity`, numba kernels),
# which beats SGBM on real pairs; the report's SSD and the window matchers stay available by
# name and are compared below.

# %%
from pointloc.viz import setup_notebook; setup_notebook()
import numpy as np
import matplotlib.pyplot as plt
from pointloc import datasets, depth as dp
from pointloc.viz.stereo import plot_disparity_depth, show_disparity

# %% [markdown]
# ## The iPod example
#
# The report's worked example: f = 700 px, T = 27 cm, d = 274 px, the iPod standing 72 cm from
# the cameras. The report printed 64.05 cm; Z = f T / d with its own numbers gives 68.98 cm
# (64.05 cm is what f = 650 px gives). Both sit below the true 72 cm: at 72 cm the rig would
# see d = f T / Z = 262.5 px, so the report's 274 px was itself 11.5 px (4.4 %) too large.

# %%
TRUE_CM = 72.0  # the iPod's distance in the report
REPORT_CM = 64.05  # the depth the report printed
z700 = dp.depth_from_disparity(274.0, 700.0, 0.27)
z650 = dp.depth_from_disparity(274.0, 650.0, 0.27)
print(f"{'':>22} {'Z (cm)':>7} {'error vs 72 cm':>15}")
for label, z_cm in (("true (report)", TRUE_CM), ("report's printed", REPORT_CM), ("ours: f T / d", 100 * z700)):
    print(f"{label:>22} {z_cm:7.2f} {100 * (z_cm - TRUE_CM) / TRUE_CM:+14.1f}%")
print(f"f = 650 px would give Z = {100 * z650:.2f} cm (the report's figure); at 72 cm, d = "
      f"{dp.disparity_from_depth(TRUE_CM / 100, 700.0, 0.27):.1f} px")
print(f"error model at that depth, sigma_d = 0.5 px: sigma_Z = {100 * dp.depth_sigma(z700, 700.0, 0.27, 0.5):.2f} cm")

# %% [markdown]
# ## The error model
#
# A disparity error sigma_d becomes a depth error sigma_Z = Z^2 sigma_d / (f T): it grows with
# the square of the distance. For the report's rig (f = 700 px, T = 27 cm):

# %%
print(f"{'Z (m)':>6} {'d (px)':>8} " + "".join(f"{f'σ_Z, σ_d={s} px':>18}" for s in (0.1, 0.5, 1.0)))
for z in (0.4, 0.8, 1.5, 2.0, 3.0):
    d = dp.disparity_from_depth(z, 700.0, 0.27)
    print(f"{z:6.1f} {d:8.1f} " + "".join(f"{100 * dp.depth_sigma(z, 700.0, 0.27, s):15.2f} cm" for s in (0.1, 0.5, 1.0)))

# %% [markdown]
# ## The target's depth from 0.4 to 3 m (`pointing-sweep`)
#
# Each sample of the distance sweep puts the pointed-at object at a new distance. We match the
# **true** target centre pixel (the projection of `truth["target_position_m"]`) and compare
# the triangulated depth with the true depth of the surface that pixel sees (the object's
# centre lies up to its half-depth behind it; that offset is printed too):
#
# * **ours**: NCC, coarse-to-fine window (41 then 11 px), along the exact epipolar curve of the
#   calibrated rig (lens distortion included), parabolic sub-pixel refinement;
# * **report**: SSD, 11 px window, along the straight line of F.

# %%
def sweep_samples():
    try:
        samples = datasets.load("pointing-sweep")
        where = "bundled data/pointing-sweep"
    except Exception:  # not built: the same scenes straight from the studio
        from pointloc import studio
        from pointloc.studio.build import RIG_SEED, SWEEP_DISTANCES_M
        from pointloc.errors import DegenerateError
        samples = []
        for i, d in enumerate(SWEEP_DISTANCES_M):
            try:
                samples.append(studio.generate("pointing", 4000 + i, rig_seed=RIG_SEED, target_distance_m=d,
                                               sweep="distance"))
            except DegenerateError:  # no layout for this seed
                pass
        where = "studio (pointing-sweep not built)"
    # the distance sweep (the other half of pointing-sweep varies the gap between objects)
    return [s for s in samples if s.truth.get("options", {}).get("target_distance_m") is not None], where

samples, where = sweep_samples()
print(f"{len(samples)} distance-sweep samples from {where}")
ours = dp.target_depth_errors(samples)
report = dp.target_depth_errors(samples, window=11, score="ssd", use_rig_curve=False)
print(f"{'Z surface (m)':>13} {'Z centre':>9} {'ours Z':>8} {'ours err':>9} {'conf':>5} {'report Z':>9} {'report err':>10}")
for i in range(len(samples)):
    print(f"{ours['z_surface'][i]:13.3f} {ours['z_true'][i]:9.3f} {ours['z_est'][i]:8.3f} {100 * ours['rel_error'][i]:8.2f}% "
          f"{ours['confidence'][i]:5.2f} {report['z_est'][i]:9.3f} {100 * report['rel_error'][i]:9.2f}%")
print(f"median depth error 0.4-3 m: ours {100 * np.nanmedian(ours['rel_error']):.2f} %, "
      f"report's method {100 * np.nanmedian(report['rel_error']):.2f} % (the report: 11 %)")
print(f"errors above 5 %: ours {int(np.sum(ours['rel_error'] > 0.05))}, report's method {int(np.sum(report['rel_error'] > 0.05))} "
      f"of {len(samples)}")
print(f"median error against the object centre instead of its visible surface: ours "
      f"{100 * np.nanmedian(ours['rel_error_centre']):.2f} %")

# %% [markdown]
# The disparity-vs-depth figure: the measured points (disparity implied by our depth estimate,
# against the true depth), the curve Z = f T / d of the rig, and the model's error bars for a
# disparity error of 0.5 px.

# %%
rig = samples[0].rig
f, T = rig.left.fx, rig.baseline
d_meas = dp.disparity_from_depth(ours["z_est"], f, T)
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
plot_disparity_depth(ours["z_surface"], d_meas, f, T, sigma_d_px=0.5, ax=axes[0],
                     label="pointing-sweep targets (ours)", title="depth against disparity")
axes[1].semilogy(ours["z_surface"], 100 * ours["rel_error"], "o-", label="ours (NCC, coarse-to-fine, curve)")
axes[1].semilogy(report["z_surface"], 100 * report["rel_error"], "s--", label="report's method (SSD, F line)")
zz = np.linspace(0.3, 3.1, 50)
axes[1].semilogy(zz, 100 * dp.depth_sigma(zz, f, T, 0.5) / zz, "k:", label="model σ_Z / Z, σ_d = 0.5 px")
axes[1].axhline(11, color="gray", lw=0.8); axes[1].text(0.35, 12, "report: 11 %", fontsize=8)
axes[1].set_xlabel("true depth Z (m)"); axes[1].set_ylabel("depth error (%)"); axes[1].legend(fontsize=8)
axes[1].grid(True, which="both", alpha=0.3); axes[1].set_title("target depth error by distance")
plt.tight_layout(); plt.show()

# %% [markdown]
# The worst cases are targets nearer than ~0.6 m, where the 27 cm baseline sees the object's
# face from directions 25-50 degrees apart (a square window no longer fits both views), and
# objects with periodic checker or stripe textures, where the match can slip by one period.
#
# ## Motorcycle: many pixels, ground truth, against SGBM
#
# scikit-image's Middlebury 2014 Motorcycle pair (real photographs, rectified, ground-truth
# disparity). Points are sampled with seed 0 among *textured* pixels (11 px window with a grey
# standard deviation of at least 8, known and non-occluded disparity), depth edges included,
# and, as a second set, among those whose window lies on one surface (*continuous*:
# ground-truth disparity spans at most 3 px in the window). Every method is read at the same
# points:
#
# * **ours, the default**: `match_along_epipolar(left, right, points, rectified=True)` with no
#   window asked for: the refined semi-global matcher below (`support="sgm-refined"`), over the
#   points' bounding box, its disparity range from a coarse pass;
# * **ours, adaptive**: `support="adaptive"`: the NCC of a 9 px window shiftable by 4 px, averaged per
#   candidate with adaptive-support-weight NCC over 11 and 35 px windows (Yoon & Kweon 2006:
#   each window pixel weighted by its CIELab colour distance to the centre pixel, in both
#   images, and its distance to the centre), parabolic sub-pixel refinement;
# * **ours, semi-global**: `support="sgm"`: a dense cost volume of the pair (census over 7 px
#   plus 1 - NCC over 3 px, for the 81 integer disparities) aggregated along 8 scanline
#   directions with the SGM recursion (Hirschmuller 2008, penalty P2 lowered across intensity
#   edges), winner-take-all and a parabola, read at the points (`dp.sgm_disparity` is the
#   dense map);
# * **ours, semi-global refined**: `support="sgm-refined"`: the same matcher with a sharper
#   cost (census over 3 px, plus 0.1 (1 - NCC) over 3 px, plus AD-census's robust colour
#   difference 0.2 (1 - exp(-AD / 10)) of the two pixels) and P2 lowered across *colour*
#   edges, run from both images; the pixels failing the left-right check lose their vote and every
#   disparity becomes the colour-guided weighted median of the consistent ones within 5 px
#   (`dp.sgm_refine`), so that near a depth edge the pixels of the point's own colour (its own
#   surface, most often) outvote the disparity smeared across the edge
#   (`dp.sgm_refined_disparity` is the dense map; numba kernels, 4 paths, the right map read
#   from the left volume, the median only near inconsistent pixels);
# * the same shiftable 9 px window alone (`support="box"`), plain NCC 11 px, and
#   the report's SSD 11 px;
# * OpenCV's SGBM (with and without the WLS filter) computed densely in the same run.

# %%
mc = datasets.motorcycle()
gt = np.where(np.isfinite(mc.disparity), mc.disparity, np.nan).astype(np.float64)
masks = dp.disparity_eval_masks(mc.left, gt, window=11)
sgbm = dp.dense_disparity(mc.left, mc.right, max_disparity=80)
sgbm_wls = dp.dense_disparity(mc.left, mc.right, max_disparity=80, wls=True)
OURS = dict(window=9, shift=4, support="adaptive")
SGM = dict(support="sgm")
REFINED = dict(support="sgm-refined")
methods = {
    "ours: default": {},
    "ours: adaptive NCC": OURS,
    "ours: semi-global": SGM,
    "ours: SGM refined": REFINED,
    "NCC 9 px, shift 4 (box)": dict(window=9, shift=4),
    "NCC 11 px": dict(window=11),
    "report: SSD 11 px": dict(window=11, score="ssd"),
}
points = {name: dp.sample_pixels(mask, 500, seed=0, margin=20) for name, mask in masks.items()}
print(f"{'set':>10} {'method':>24} {'within 1 px':>12} {'within 2 px':>12} {'median |err| px':>16}")
results = {}
for name, pts in points.items():
    iu, iv = pts[:, 0].astype(int), pts[:, 1].astype(int)
    truth = gt[iv, iu]
    for label, kw in methods.items():
        m, c = dp.match_along_epipolar(mc.left, mc.right, pts, rectified=True, max_disparity=80, **kw)
        results[name, label] = np.abs(pts[:, 0] - m[:, 0] - truth)
    results[name, "OpenCV SGBM"] = np.abs(sgbm[iv, iu] - truth)
    results[name, "OpenCV SGBM + WLS"] = np.abs(sgbm_wls[iv, iu] - truth)
    for label in list(methods) + ["OpenCV SGBM", "OpenCV SGBM + WLS"]:
        e = results[name, label]
        print(f"{name:>10} {label:>24} {100 * np.mean(e <= 1.0):11.1f}% {100 * np.mean(e <= 2.0):11.1f}% "
              f"{np.nanmedian(e):16.3f}")
print(f"pixels in the sets: textured {masks['textured'].mean():.1%}, continuous {masks['continuous'].mean():.1%} of the image "
      f"(SGBM leaves {np.isnan(sgbm).mean():.1%} unknown, counted as misses)")

# %% [markdown]
# The bar asks for 95 % within 1 px over all textured pixels. All of ours reach it on windows
# that lie on one surface; over the whole textured set, depth edges included, only the refined
# semi-global matcher (the default) does. Its remaining misses are pixels near a depth edge where the
# smear is wider than the median's window or both sides have similar colours, fine structures
# (the background seen through the spokes and the shelves, which the smoothness fills in),
# weak texture and slanted surfaces. Being dense, the semi-global maps can also be scored over
# *every* pixel of the two sets, beside SGBM's:

# %%
sgm_dense = dp.sgm_disparity(mc.left, mc.right, max_disparity=80)
refined_dense = dp.sgm_refined_disparity(mc.left, mc.right, max_disparity=80)
dense = {"ours: semi-global": sgm_dense, "ours: SGM refined": refined_dense, "OpenCV SGBM": sgbm}
for name, mask in masks.items():
    for label, D in dense.items():
        e = np.abs(D - gt)[mask]
        print(f"{name:>10} {label:>18}: {100 * np.mean(e <= 1.0):5.1f} % within 1 px, {100 * np.mean(e <= 2.0):5.1f} % "
              f"within 2 px over all {mask.sum()} pixels")

# %% [markdown]
# Other samples of the same sets (seeds 0 to 4, 300 points as in the test and 500 as above),
# read from the dense maps (`match_along_epipolar(..., support="sgm"` or `"sgm-refined")`
# returns exactly these values at the points), share within 1 px, textured / continuous:

# %%
print(f"{'points':>6} {'seed':>4}" + "".join(f"{label:>26}" for label in dense))
for n in (300, 500):
    for seed in range(5):
        row = f"{n:>6} {seed:>4}"
        pts_s = {name: dp.sample_pixels(mask, n, seed=seed, margin=20).astype(int) for name, mask in masks.items()}
        for label, D in dense.items():
            share = [np.mean(np.abs(D[p[:, 1], p[:, 0]] - gt[p[:, 1], p[:, 0]]) <= 1.0) for p in pts_s.values()]
            row += f"{100 * share[0]:>18.1f} / {100 * share[1]:5.1f}"
        print(row)

# %% [markdown]
# The left-right check (`lr_check=True`) flags many of the misses; it is reported separately,
# the bar counts every sampled pixel:

# %%
for label, kw in (("ours: adaptive NCC", OURS), ("ours: semi-global", SGM), ("ours: SGM refined", REFINED)):
    for name, pts in points.items():
        truth = gt[pts[:, 1].astype(int), pts[:, 0].astype(int)]
        m, c = dp.match_along_epipolar(mc.left, mc.right, pts, rectified=True, max_disparity=80, lr_check=True, **kw)
        kept = np.isfinite(m[:, 0])
        e = np.abs(pts[:, 0] - m[:, 0] - truth)
        print(f"{label:>18}, {name:>10}: {kept.mean():.1%} pass the left-right check, {np.mean(e[kept] <= 1.0):.1%} "
              f"of those within 1 px; {np.mean(results[name, label][~kept] <= 1.0):.1%} of the rejected were within 1 px")

# %% [markdown]
# ## Every matcher: accuracy and time per pair, SGBM beside them
#
# `pointloc bench depth` (`pointloc.bench_depth.bench_matching`): the dense matchers scored over
# all textured pixels, the window matchers over the 500 points (their time per pair extrapolated
# from the time per point to every textured pixel), the refined matcher also on a 200x200 px
# region of interest (the region's textured pixels). `bad_2`: a disparity off by more than
# 2 px; `known`: a disparity returned. The accuracy is the same on every machine:

# %%
from pointloc.bench_depth import bench_matching
from pointloc.bench import format_table
from pointloc.viz.depth_map import plot_accuracy_vs_time
from threadpoolctl import threadpool_limits
import cv2
with threadpool_limits(limits=1):  # one core, as pointloc bench runs it
    cv2.setNumThreads(1)
    bench = bench_matching(500, repeats=3)
    cv2.setNumThreads(0)
print(f"{'method':>44} {'scored':>13} {'within 1 px':>12} {'within 2 px':>12} {'bad-2':>7} {'known':>7}")
for r in bench:
    print(f"{r['method']:>44} {r['scored']:>13} {100 * r['within_1px']:11.1f}% {100 * r['within_2px']:11.1f}% "
          f"{100 * r['bad_2']:6.1f}% {100 * r['known']:6.1f}%")

# %% [markdown]
# The whole table with the times on this machine (one core; `x_sgbm` is the time over SGBM's in
# the same run) and accuracy against time:

# %%
# NBVAL_IGNORE_OUTPUT
print(format_table(bench))
ax = plot_accuracy_vs_time(bench)
ax.set_title("Motorcycle: share of textured pixels within 1 px against time per pair")
plt.show()

# %%
fig, axes = plt.subplots(2, 2, figsize=(11, 7.4))
axes[0, 0].imshow(mc.left); axes[0, 0].set_title("Motorcycle, left")
axes[0, 0].set_xlabel("u (px)"); axes[0, 0].set_ylabel("v (px)")
show_disparity(gt, ax=axes[0, 1], title="ground truth", vmax=70)
show_disparity(sgbm, ax=axes[1, 0], title="OpenCV SGBM (pointloc disparity)", vmax=70)
show_disparity(refined_dense, ax=axes[1, 1], title="ours: SGM refined (sgm_refined_disparity)", vmax=70)
plt.tight_layout(); plt.show()

# %% [markdown]
# Depth of the Motorcycle points from their disparity, with the data's `doffs`
# (Z = f T / (d + doffs)), against the ground truth depth, at the continuous-set points:

# %%
pts = dp.sample_pixels(masks["continuous"], 500, seed=0, margin=20)
iu, iv = pts[:, 0].astype(int), pts[:, 1].astype(int)
m, _ = dp.match_along_epipolar(mc.left, mc.right, pts, rectified=True)  # the default: refined SGM
z_est = dp.depth_from_disparity(pts[:, 0] - m[:, 0], mc.focal_px, mc.baseline_m, doffs=mc.doffs_px)
z_gt = dp.depth_from_disparity(gt[iv, iu], mc.focal_px, mc.baseline_m, doffs=mc.doffs_px)
rel = np.abs(z_est - z_gt) / z_gt
print(f"depth {np.nanmin(z_gt):.2f}-{np.nanmax(z_gt):.2f} m: median error {100 * np.nanmedian(rel):.2f} %, "
      f"90th percentile {100 * np.nanpercentile(rel, 90):.2f} %")
