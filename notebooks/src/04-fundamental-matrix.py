# %% [markdown]
# # 04 · The fundamental matrix
#
# The pointing report relates the two webcam images with the fundamental matrix F: every match
# gives one row of **A f = 0**, the SVD of A gives f, and F (rank 2 enforced) turns a pixel of
# the left image into a line of the right image on which its match must lie (the report's
# Figure 7). This notebook runs `pointloc.fmatrix` on
#
# * the real VGG / KU Leuven pairs in `../shared/data/vgg-fundamental` (labelled true matches
#   with published error figures, and putative matches with outliers),
# * the studio's webcam rig, whose true F is known, to see how the error falls with the number
#   of points and grows with noise, normalised (Hartley) against the report's plain version.
#
# Convention: `x2^T F x1 = 0` for a left pixel `x1` and its right match `x2` (OpenCV's).

# %%
from pointloc.viz import setup_notebook; setup_notebook()
import os
from pathlib import Path
import numpy as np
import cv2
import matplotlib.pyplot as plt
from pointloc import datasets, fmatrix as fm
from pointloc.viz import shared_data
from pointloc.viz.stereo import show_epipolar_lines, plot_error_curves

# %% [markdown]
# ## The report's estimate and the normalised one on real pairs
#
# On the hand-checked matches of each pair (10 to 13 of them), the median of the symmetric
# epipolar distance `(d(x1, F^T x2) + d(x2, F x1)) / 2`. The published figures (from the
# data's README) are on the right. The cells of this section read the real pairs in
# `../shared/data` (or `$POINTLOC_SHARED_DATA`); where they are absent (a fresh clone) the first
# says what they need and they do nothing; the studio sections below use nothing they define.

# %%
# needs: shared-data
VGG = shared_data("vgg-fundamental", "the VGG / KU Leuven pairs booksh, castle, kampa, corr")
PAIRS = ["booksh", "castle", "kampa", "corr"]
PUBLISHED = {"booksh": (0.34, 3.47), "castle": (0.22, 0.38), "kampa": (0.52, 1.49), "corr": (0.026, 0.031)}
rows = []
pairs = {} if VGG is None else {p: fm.load_vgg_pairs(VGG, p) for p in PAIRS}
if pairs:
    print("VGG pairs found:", all((VGG / f"{p}_pts.txt").is_file() for p in PAIRS))
    print(f"{'pair':8} {'N':>3} {'normalised':>11} {'published':>10} {'plain':>8} {'published':>10} {'plain/norm':>10}")
    for p, s in pairs.items():
        lab = s["labels"]
        x1, x2 = s["x1"][lab], s["x2"][lab]
        dn = np.median(fm.symmetric_epipolar_distance(fm.eight_point(x1, x2), x1, x2))
        dp_ = np.median(fm.symmetric_epipolar_distance(fm.eight_point(x1, x2, normalize=False), x1, x2))
        rows.append((p, dn, dp_))
        print(f"{p:8} {lab.sum():3d} {dn:11.3f} {PUBLISHED[p][0]:10.3f} {dp_:8.3f} {PUBLISHED[p][1]:10.3f} {dp_ / dn:10.1f}")

# %% [markdown]
# An estimated F, printed like the report's (castle, 12 labelled matches, unit norm), and the
# same points through OpenCV's `FM_8POINT` (which works on float32 points, so both get the
# float32-rounded points):

# %%
# needs: shared-data
if pairs:  # the real pairs (the first cell of this section says when they are absent)
    s = pairs["castle"]
    x1, x2 = s["x1"][s["labels"]], s["x2"][s["labels"]]
    F_plain = fm.eight_point(x1, x2, normalize=False)
    F_norm = fm.eight_point(x1, x2)
    print("plain eight-point F =\n", np.array2string(F_plain, precision=6, suppress_small=False))
    print("normalised F =\n", np.array2string(F_norm, precision=6, suppress_small=False))
    for p, s in pairs.items():
        a, b = s["x1"][s["labels"]].astype(np.float32), s["x2"][s["labels"]].astype(np.float32)
        F_cv, _ = cv2.findFundamentalMat(a, b, cv2.FM_8POINT)
        print(f"{p:8} ||F_ours - F_opencv|| / ||F|| = {fm.f_difference(fm.eight_point(a, b), F_cv):.1e}")

# %% [markdown]
# Figure: the epipolar lines of the labelled castle matches in the right image (normalised F);
# the crosses are the matches, which lie on their lines.

# %%
# needs: shared-data
if pairs:  # the real pairs (the first cell of this section says when they are absent)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    left_img = cv2.cvtColor(cv2.imread(str(pairs["castle"]["left"])), cv2.COLOR_BGR2RGB)
    right_img = cv2.cvtColor(cv2.imread(str(pairs["castle"]["right"])), cv2.COLOR_BGR2RGB)
    axes[0].imshow(left_img); axes[0].plot(x1[:, 0], x1[:, 1], "y+", ms=10, mew=2)
    axes[0].set_title("castle, left: labelled points"); axes[0].set_xlabel("u (px)"); axes[0].set_ylabel("v (px)")
    show_epipolar_lines(right_img, F_norm, x1, x2, ax=axes[1], title="right: their epipolar lines (normalised F)")
    plt.tight_layout(); plt.show()

# %% [markdown]
# ## Matches with outliers: RANSAC
#
# All putative matches of each pair (many of them wrong), 1 px threshold, against OpenCV's
# `FM_RANSAC` with the same threshold and confidence 0.999. Scored on the labelled matches,
# which neither method is told about: the median symmetric epipolar distance (px). Ours
# (`fm.ransac`): identical matches counted once, 7-point samples scored by MSAC (truncated
# quadratic), the DEGENSAC plane test, local optimisation (LO-RANSAC) on each new best
# sample, a Sampson-error refinement on the inliers with rank 2 kept, then a robust polish
# over all matches (Cauchy cost, then Tukey's biweight, with the noise scale measured from the
# inliers: graduated non-convexity). Seed 0, and
# the median and worst over seeds 0-4 (OpenCV's own RANSAC draws from a fixed internal
# generator: its result does not change with `cv2.setRNGSeed`).

# %%
# needs: shared-data
if pairs:  # the real pairs (the first cell of this section says when they are absent)
    SEEDS = range(5)
    print(f"{'pair':8} {'N':>4} {'ours seed 0':>12} {'inliers':>8} {'ours seeds 0-4 median / worst':>30} "
          f"{'OpenCV':>8} {'inliers':>8} {'worst / OpenCV':>15}")
    for p, s in pairs.items():
        lab = s["labels"]
        runs = [fm.ransac(s["x1"], s["x2"], 1.0, seed=k) for k in SEEDS]
        meds = [np.median(fm.symmetric_epipolar_distance(r.F, s["x1"][lab], s["x2"][lab])) for r in runs]
        cv_meds = []
        for k in SEEDS:
            cv2.setRNGSeed(k)
            F_cv, m_cv = cv2.findFundamentalMat(s["x1"], s["x2"], cv2.FM_RANSAC, 1.0, 0.999)
            cv_meds.append(np.median(fm.symmetric_epipolar_distance(F_cv, s["x1"][lab], s["x2"][lab])))
        assert max(cv_meds) == min(cv_meds)  # OpenCV ignores the seed
        print(f"{p:8} {len(lab):4d} {meds[0]:12.3f} {runs[0].inliers.sum():8d} {np.median(meds):15.3f} / {max(meds):6.3f}"
              f"       {cv_meds[0]:8.3f} {int(m_cv.sum()):8d} {max(meds) / cv_meds[0]:15.2f}")

# %% [markdown]
# What each step does, seed 0 (labelled-match median, px): plain MSAC with a least-squares
# re-fit, then the steps added one at a time.

# %%
# needs: shared-data
if pairs:  # the real pairs (the first cell of this section says when they are absent)
    STEPS = {"MSAC + re-fit": dict(local_optimization=False, degeneracy_check=False, refine=False, robust_refine=False),
             "+ LO": dict(degeneracy_check=False, refine=False, robust_refine=False),
             "+ DEGENSAC": dict(refine=False, robust_refine=False),
             "+ Sampson refine": dict(robust_refine=False),
             "+ robust polish (default)": {}}
    print(f"{'pair':8}" + "".join(f"{k:>27}" for k in STEPS))
    for p, s in pairs.items():
        lab = s["labels"]
        row = [np.median(fm.symmetric_epipolar_distance(fm.ransac(s["x1"], s["x2"], 1.0, seed=0, **kw).F, s["x1"][lab], s["x2"][lab]))
               for kw in STEPS.values()]
        print(f"{p:8}" + "".join(f"{v:27.3f}" for v in row))

# %% [markdown]
# `booksh` (a bookshelf) is the hard pair: its 40 distinct putative matches crowd the middle
# of the image while the labelled ones reach its edges, so models that fit the putative
# matches about equally well differ at the labelled points, and with inlier counting or MSAC
# alone the answer depends on the draw. It is not degenerate in DEGENSAC's sense (no best
# sample has 5 of its 7 matches on one homography). What makes the result stable is the
# final robust polish: the residuals of real matches are heavy-tailed (on the four pairs,
# 8 to 17 % of the matches within 2 px of the model lie beyond 2.5 sigma, against 1 % for
# Gaussian noise), which least squares on a hard inlier set handles badly, and the wide
# Cauchy stage reaches the same model from every RANSAC start, which the hard-cut Tukey
# stage then sharpens. On booksh this only brings ours level with OpenCV; the labelled
# median of any fit there spreads widely (0.20 to 0.50 px, 10th to 90th percentile, when the
# consensus set is bootstrapped).
#
# ## The studio rig: number of points and noise
#
# The studio's webcams (the truth of a `pointing` sample's rig) see random points of the room
# (0.5 to 4 m away). We estimate F from N noisy matches (Gaussian noise sigma, in px, on both
# images) and score it on 200 other, noise-free matches: median symmetric epipolar distance,
# median over 50 trials.

# %%
def pointing_sample():
    try:
        return [s for s in datasets.load("pointing-30")][0], "pointing-30 sample 0000"
    except Exception:  # data not built: the same scene from the studio
        from pointloc import studio
        return studio.generate("pointing", 3000, rig_seed=2009), "studio pointing seed 3000"

sample, where = pointing_sample()
rig = sample.rig
print("sample:", where, f"  baseline {100 * rig.baseline:.1f} cm, f {rig.left.fx:.1f} px")
F_true = fm.fundamental_from_rig(rig)

def room_points(n, rng):
    P = np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(-1.0, 1.0, n), rng.uniform(0.5, 4.0, n)])
    a = P[:, :2] / P[:, 2:] @ np.diag([rig.left.fx, rig.left.fy]) + [rig.left.cx, rig.left.cy]
    Pr = rig.left2right.apply(P)
    b = Pr[:, :2] / Pr[:, 2:] @ np.diag([rig.right.fx, rig.right.fy]) + [rig.right.cx, rig.right.cy]
    ok = (a[:, 0] >= 0) & (a[:, 0] < 640) & (a[:, 1] >= 0) & (a[:, 1] < 480) & (b[:, 0] >= 0) & (b[:, 0] < 640) & (b[:, 1] >= 0) & (b[:, 1] < 480)
    return a[ok], b[ok]

def study(n_points, sigma, trials=50, seed=0):
    rng = np.random.default_rng(seed)
    out = {True: [], False: []}
    for _ in range(trials):
        a, b = room_points(4 * n_points + 400, rng)
        ta, tb = a[n_points:n_points + 200], b[n_points:n_points + 200]
        a, b = a[:n_points] + rng.normal(0, sigma, (n_points, 2)), b[:n_points] + rng.normal(0, sigma, (n_points, 2))
        for norm in (True, False):
            out[norm].append(np.median(fm.symmetric_epipolar_distance(fm.eight_point(a, b, normalize=norm), ta, tb)))
    return np.median(out[True]), np.median(out[False])

COUNTS = [8, 12, 21, 50]
SIGMAS = [0.25, 0.5, 1.0, 2.0]
table = {(n, sg): study(n, sg) for n in COUNTS for sg in SIGMAS}
print("median epipolar error on held-out matches (px): normalised / plain")
print("noise (px) " + "".join(f"{f'N = {n}':>18}" for n in COUNTS))
for sg in SIGMAS:
    print(f"{sg:10.2f} " + "".join(f"{table[n, sg][0]:8.2f} /{table[n, sg][1]:8.2f}" for n in COUNTS))

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
plot_error_curves(COUNTS, {"normalised, σ = 1 px": [table[n, 1.0][0] for n in COUNTS],
                           "plain (report), σ = 1 px": [table[n, 1.0][1] for n in COUNTS],
                           "normalised, σ = 0.25 px": [table[n, 0.25][0] for n in COUNTS],
                           "plain (report), σ = 0.25 px": [table[n, 0.25][1] for n in COUNTS]},
                  "number of matches N", "median epipolar error (px)", ax=axes[0],
                  title="error falls with more matches")
plot_error_curves(SIGMAS, {"normalised, N = 21": [table[21, sg][0] for sg in SIGMAS],
                           "plain (report), N = 21": [table[21, sg][1] for sg in SIGMAS]},
                  "pixel noise σ (px)", "median epipolar error (px)", ax=axes[1],
                  title="and grows with noise")
plt.tight_layout(); plt.show()

# %% [markdown]
# ## Figure 7: the target's epipolar line passes through the target
#
# F estimated as the report did, from 21 hand-picked-like matches (true projections of room
# points plus 0.5 px of noise, in the raw, slightly distorted images), then the epipolar line
# of the target's centre drawn in the right image. The cross is the target's true right pixel.

# %%
rng = np.random.default_rng(7)
P = np.column_stack([rng.uniform(-1.5, 1.5, 400), rng.uniform(-1.0, 1.0, 400), rng.uniform(0.5, 4.0, 400)])
a, b = rig.project(P)
ok = rig.left.in_image(a, 5) & rig.right.in_image(b, 5)
a, b = a[ok][:21] + rng.normal(0, 0.5, (21, 2)), b[ok][:21] + rng.normal(0, 0.5, (21, 2))
F21 = fm.eight_point(a, b)
X = np.asarray(sample.truth["target_position_m"])
t_left, t_right = rig.project(X[None])
d1, d2 = fm.epipolar_distances(F21, t_left, t_right)
print(f"target centre: left {t_left[0].round(1)}, right {t_right[0].round(1)} px")
print(f"distance of the target's right pixel to its epipolar line: {d2[0]:.2f} px (F from 21 matches), "
      f"{fm.epipolar_distances(F_true, t_left, t_right)[1][0]:.2f} px (true F, lens distortion ignored)")
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
axes[0].imshow(sample.left); axes[0].plot(*t_left[0], "yx", ms=12, mew=2)
axes[0].set_title("left image: the target"); axes[0].set_xlabel("u (px)"); axes[0].set_ylabel("v (px)")
show_epipolar_lines(sample.right, F21, t_left, t_right, ax=axes[1], colors=["yellow"], linewidth=1.5,
                    title="right image: the target's epipolar line")
plt.tight_layout(); plt.show()

# %% [markdown]
# ## The RANSAC threshold on the studio rig (a slider)
#
# 150 matches of room points seen by the studio rig, 0.5 px of noise, and 45 of them (30 %)
# replaced by random wrong matches. `fm.ransac` with the inlier threshold t: how many matches
# it keeps, how many of the 45 wrong ones slip in, and the median epipolar error on 200 other,
# noise-free matches. In JupyterLab opened with `bash scripts/run.sh lab` this is a slider;
# here every value is printed in turn.

# %%
from pointloc.viz.interactive import threshold_slider

rng = np.random.default_rng(11)
P = np.column_stack([rng.uniform(-1.5, 1.5, 1200), rng.uniform(-1.0, 1.0, 1200), rng.uniform(0.5, 4.0, 1200)])
a, b = rig.project(P)
ok = rig.left.in_image(a, 5) & rig.right.in_image(b, 5)
a, b = a[ok], b[ok]
ha, hb = a[150:350], b[150:350]
ma, mb = a[:150] + rng.normal(0, 0.5, (150, 2)), b[:150] + rng.normal(0, 0.5, (150, 2))
wrong = rng.choice(150, 45, replace=False)
mb[wrong] = np.column_stack([rng.uniform(0, 640, 45), rng.uniform(0, 480, 45)])

def ransac_at(v):
    r = fm.ransac(ma, mb, v, seed=0)
    err = np.median(fm.symmetric_epipolar_distance(r.F, ha, hb))
    print(f"t = {v:4.2f} px: {int(r.inliers.sum()):3d} inliers, {int(r.inliers[wrong].sum()):2d} of the 45 "
          f"wrong matches among them, held-out median error {err:.2f} px")

threshold_slider(ransac_at, [0.25, 0.5, 1.0, 2.0, 4.0, 8.0], 1.0, description="t (px)",
                 static_values=[0.25, 0.5, 1.0, 2.0, 4.0, 8.0])
