# %% [markdown]
# # 06 · Real-time people detection from depth frames
#
# The report detected people in the frames of a RealSense D435 (640x480, 30 fps) with a C++
# and PCL chain: conversion to points, a 6 m cut-off, a 5 cm voxel grid, a RANSAC floor
# (fitted once and cached), height filtering, Euclidean clustering (5 cm, at least 100 points)
# and head-based sub-clustering, 28.67 ms a frame. Its weak points: human-sized objects taken
# for people, a floor fit that needs an open view, and parameters tuned to one room.
#
# `pointloc.humans` redoes each stage as a numpy function and keeps the report's chain as the
# baseline (`PeopleDetector(intrinsics, PeopleConfig(method="report"))`; every setting is a
# field of `PeopleConfig`). Ours (`method="grid"`, the default) works on
# the depth image once the floor is cached: cut-off and height band per pixel, voxels aligned
# with the floor under one integer key, walls and tall furniture dropped as floor cells holding
# anything above 2.4 m (and rising through 2.05-2.4 m: a low ceiling is not a wall) before
# clustering; a shape model (boosted trees on voxel and depth-image measures of each
# candidate, trained on studio seeds 5000-6399, disjoint from every test set, shipped as the
# data file `pointloc/humans/models/people.json`) tells people
# from coat racks, pillars and boxes; a floor-plane tracker keeps ids. This notebook redraws the report's
# Figures 9 to 21 on the bundled `people-d435` frames (studio D435 frames with exact truth),
# prints its Appendix 1 variables and Appendix 2 times beside ours, and measures precision and
# recall by distance.

# %%
from pointloc.viz import setup_notebook; setup_notebook()
import numpy as np
import matplotlib.pyplot as plt
from pointloc import datasets
from pointloc.humans import PeopleDetector, REPORT_PARAMS, Tracker
from pointloc.humans import stages as S
from pointloc.humans.evaluate import score_frame, summarize, expected_people, explain_misses
from pointloc.humans.batch import map_frames, dask_client
from pointloc.viz import humans as vz

samples = datasets.load("people-d435")
print(len(samples), "frames,", samples[0].depth.shape[::-1], "px, fx =", samples[0].intrinsics.fx)
print("sequences:", sorted({s.truth["sequence"] for s in samples}),
      "people per frame:", sorted({len(s.truth["people"]) for s in samples}))

# %% [markdown]
# ## Appendix 1: the variables
# Every setting of the chain lives in one object, `pointloc.humans.PeopleConfig` (saved as
# JSON beside the model); its defaults are the report's values where it gives one. The
# report's parameters, and a few of ours:

# %%
from pointloc.humans import describe
for row in describe():
    if row["report"] or row["name"] in ("floor.threshold_m", "grid.min_height_m", "grid.max_height_m",
                                        "grid.max_cluster_points"):
        print(f"{row['name']:<28}{row['value']!s:>8} {row['unit']:<7}"
              f"{'report: ' + row['report'] if row['report'] else 'ours'}")

# %% [markdown]
# ## Figures 9 to 12: conversion, stretching, cut-off, voxel grid
# One frame with several people. Conversion uses the camera's real principal point; the
# report's image-centre variant (cx, cy = W/2, H/2) shifts every point by `(cx - W/2) z / fx`
# sideways and `(cy - H/2) z / fy` vertically.

# %%
frame = max(samples, key=lambda s: sum(expected_people(s.truth)))
intr = frame.intrinsics
pts = S.depth_to_points(frame.depth, intr)
pts_c = S.depth_to_points(frame.depth, intr, principal_point="center")
cut = S.cutoff(pts)
vox, keys, counts = S.voxel_grid(cut, return_keys=True)
print(f"{frame.name}: {len(pts)} points, {len(cut)} after the 6 m cut-off, {len(vox)} voxel centroids")
print("image-centre variant: largest shift", np.round(np.abs(pts_c - pts).max(axis=0), 4), "m (x, y, z)")
fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
vz.plot_cloud_top(pts, ax=ax[0], title="Figure 9: cloud after conversion (top view)")
vz.plot_cloud_top(cut, ax=ax[1], title="Figure 11: after the 6 m cut-off")
vz.plot_cloud_top(vox, ax=ax[2], title="Figure 12: after the 5 cm voxel grid", s=2)
for a in ax:
    a.set_xlim(-6, 6); a.set_ylim(0, 10)
plt.tight_layout(); plt.show()

# %% [markdown]
# **Figure 10: people stretch with distance.** The D435's depth noise grows as
# `z^2 sigma_d / (f b)` (0.08 px, 383 px, 5 cm: 1.7 cm at 2 m, 6.7 cm at 4 m, 15 cm at 6 m),
# so a person's visible front, a thin shell, smears along the line of sight.

# %%
found = []
for s in samples:
    d = PeopleDetector(s.intrinsics, keep_points=True).detect(s.depth)
    for p in d.people:
        r = float(np.hypot(*(S.floor_basis(d.floor) @ p.floor_position_m)[:2]))
        found.append((r, p, d.floor))
fig, ax = plt.subplots(1, 3, figsize=(10, 5))
for a, target in zip(ax, (2.0, 4.0, 6.0)):
    r, p, fl = min(found, key=lambda t: abs(t[0] - target) + (0 if t[1].points > 150 else 10))
    vz.plot_person_profile(p.cloud, fl, ax=a, title=f"at {r:.1f} m")
    print(f"person at {r:.1f} m: {p.points} voxels, {p.height_m:.2f} m tall, "
          f"{100 * p.features['depth_m']:.0f} cm deep along the view")
plt.suptitle("Figure 10: stretching of people at 2, 4 and 6 m (colour: along the view)")
plt.tight_layout(); plt.show()

# %% [markdown]
# ## Figures 13 to 15: why the floor goes first, floor segmentation, height filtering
# Clustering before floor removal joins everything standing on the floor into one cluster.
# The floor is the lowest well-supported plane within 30 degrees of horizontal (not simply
# the largest, which can be a desk or a wall); height filtering keeps 0.15 to 2.5 m.

# %%
floor = S.fit_floor(vox)
truth_floor = np.array(frame.truth["floor"])
print("floor [a b c d]:", np.round(floor.coefficients, 4), " truth:", np.round(truth_floor, 4))
print(f"angle to truth {np.degrees(np.arccos(min(1, floor.normal @ truth_floor[:3]))):.2f} deg, "
      f"camera height error {100 * (floor.d - truth_floor[3]):.1f} cm")
all_labels = S.grid_clusters(keys, 1, 10**9)
sizes = np.bincount(all_labels)
print(f"before floor removal: largest cluster holds {sizes.max()} of {len(vox)} voxels")
h = floor.height(vox)
inl = np.abs(h) < REPORT_PARAMS.floor_threshold_m
kept = S.height_filter(vox, floor)
print(f"floor inliers {inl.sum()}, kept by the height filter {len(kept)}")
fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
vz.plot_labels_top(vox, np.where(all_labels == np.argmax(sizes), 0, 1), ax=ax[0], title="Figure 13: clusters before floor removal")
vz.plot_cloud_side(vox, ax=ax[1], color=np.where(inl, 0.0, 1.0), cmap="coolwarm", s=1, title="Figure 14: floor (blue) segmentation")
vz.plot_cloud_top(kept, ax=ax[2], s=2, title="Figure 15: after height filtering")
plt.tight_layout(); plt.show()

# %% [markdown]
# ## Figures 16 to 21: Euclidean clusters, head sub-clusters, detections
# Our chain first drops every 5 cm floor cell that holds a point above 2.4 m (walls, pillars,
# shelves: no head is that high), then clusters the remaining floor-aligned 5 cm voxels: two
# occupied voxels that touch (26-connectivity) join. Every pair of points closer than 5 cm is joined, as in PCL's Euclidean clustering;
# on voxel centroids it acts as a tolerance between one and sqrt(3) voxel edges (tested in
# `tests/people/test_chain_stages.py`). Sub-clustering finds heads (local height maxima 1.3 to 2.3 m, 30 cm
# apart) and gives each point to the nearest head, which splits groups that touch.

# %%
det = PeopleDetector(intr, keep_points=True, debug=True)
res = det.detect(frame.depth, frame.color)
kv = res.stage_data["voxels"]
lab = res.stage_data["labels"]
print(f"{int(res.stage_data['wall_cells'].sum())} floor cells (5 cm) dropped as walls or tall furniture before clustering")
print(f"{res.clusters} clusters of at least 100 voxels; {len(res.people) + len(res.rejected)} head sub-clusters; "
      f"{res.count} people accepted, {len(res.rejected)} rejected")
for p in res.people:
    print(f"  person at ({p.floor_position_m[0]:+.2f}, {p.floor_position_m[2]:.2f}) m, {p.height_m:.2f} m tall, "
          f"{p.points} voxels, confidence {p.confidence:.2f}")
for t, e in zip(frame.truth["people"], expected_people(frame.truth)):
    print(f"  truth  at ({t['floor_position_m'][0]:+.2f}, {t['floor_position_m'][2]:.2f}) m, {t['height_m']:.2f} m tall"
          + ("" if e else "  (not expected: hidden or beyond 6 m)"))
sub_pts = np.vstack([p.cloud for p in res.people + res.rejected]) if res.people or res.rejected else np.zeros((0, 3))
sub_lab = np.concatenate([np.full(len(p.cloud), i) for i, p in enumerate(res.people + res.rejected)]) if len(sub_pts) else np.zeros(0)
fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
vz.plot_labels_top(kv, lab, ax=ax[0], title="Figures 16-17: Euclidean clusters")
vz.plot_labels_top(sub_pts, sub_lab, ax=ax[1], title="Figures 18-19: head sub-clusters", s=2)
vz.plot_detections_image(frame.color, res.people, intr, ax=ax[2], truth=frame.truth["people"],
                         title="Figures 20-21: people found (x = truth)")
plt.tight_layout(); plt.show()

# %% [markdown]
# ## Appendix 2: processing time per frame
# `pointloc bench` runs this on more frames; here two frames, CPU time of one core (so other
# processes on the machine do not inflate it), floor cached. The Open3D-built equivalent
# (`create_from_depth_image`, `voxel_down_sample`, `cluster_dbscan`) runs on the same frames,
# and the SDK's `rs.pointcloud` on the same frames fed through a `software_device`.

# %%
# NBVAL_IGNORE_OUTPUT
from pointloc.bench_humans import bench_people
from pointloc.bench import format_table
rows = bench_people(samples[:2], repeats=3, memory_frames=0)
print(format_table(rows))
vz.plot_stage_times(rows, title="Appendix 2: ours, Open3D's and the report's times")
plt.show()

# %% [markdown]
# ## Precision and recall, and what each addition buys
# The rule, the same for every method: a truth person is expected when the head is visible,
# at least 30 % of the silhouette is visible and the person stands within 6 m (horizontal
# distance); people beyond 6 m or hidden may be found or not, freely. Detections and expected
# people are matched one to one (Hungarian) on floor positions within **40 cm**; an unmatched
# detection within 6.4 m is a false positive, a "distractor frame" has one on a coat rack,
# pillar, door frame, cabinet, chair, plant or box. Variants, as a Dask sweep (local worker
# processes):
#
# - *baseline*: the report's chain (3D voxel clustering, head sub-clusters), no checks;
# - *+ shape checks*: the same with hand-set range checks (`classifier="rules"`);
# - *+ HOG*: that, averaged with OpenCV's HOG people detector on the colour image;
# - *report chain, our model*: the report's chain with our boosted-trees model;
# - *ours*: the floor-grid chain (walls dropped early (the pixels on depth steps made unknown first, so that a person
#   is not joined in 3D to whoever stands behind; vertical gaps of up to 40 cm within a floor
#   cell bridged, so that a person partly hidden behind something nearer stays one cluster; a
#   10 cm head window, so that touching people keep one head each) and the boosted-trees model on the voxel measures, the head, neck, shoulder and leg
#   widths measured on the depth image itself, and context measures (how much of the
#   candidate's strip something nearer hides, the nearest other candidate);
# - *ours + HOG*: ours averaged with the HOG check;
# - *ours, 2 px steps*: ours on every 2nd row and column (what subsampling would cost).

# %%
def run_variant(args):
    name, changes = args
    from pointloc import datasets as ds
    from pointloc.humans import PeopleConfig, PeopleDetector
    from pointloc.humans.evaluate import score_frame, summarize
    cfg = PeopleConfig().replace(**changes)
    scores, det, seq = [], None, object()
    for s in ds.load("people-d435", check=False):
        if s.truth["sequence"] != seq:  # one detector per sequence: the floor stays cached
            det, seq = PeopleDetector(s.intrinsics, cfg), s.truth["sequence"]
        r = det.detect(s.depth, s.color if cfg.classifier.hog else None)
        scores.append(score_frame(r, s.truth))
    return name, summarize(scores)

variants = [("baseline (report)", {"method": "report", "classifier": {"kind": "none"}}),
            ("+ shape checks", {"method": "report", "classifier": {"kind": "rules"}}),
            ("+ HOG", {"method": "report", "classifier": {"kind": "rules", "hog": True}}),
            ("report chain, model", {"method": "report"}),
            ("ours", {}),
            ("ours + HOG", {"classifier": {"hog": True}}),
            ("ours, 2 px steps", {"voxel": {"pixel_step": 2}})]
results = dict(map_frames(run_variant, variants, workers=2))
def table(results):
    print(f"{'variant':<22}{'precision':>10}{'recall':>8}{'exact count':>13}{'distractor frames':>19}{'pos. error':>12}")
    for name, r in results.items():
        print(f"{name:<22}{r['precision']:>10.3f}{r['recall']:>8.3f}{r['count_exact']:>13.3f}"
              f"{r['distractor_frames']:>19.3f}{100 * r['median_position_error_m']:>9.1f} cm")
print("people-d435 (60 frames, 6 sequences)")
table(results)

# %% [markdown]
# **Fresh seeds.** The same rule on single studio frames of seeds 7700 to 7723, the first
# 24 of the chapter's hold-out (seeds 7700-7759: random rooms, 0 to 8 people, random
# distractors), never used for training (seeds 5000-6399) nor for any choice of the model;
# `people-d435` is seed 0.

# %%
def run_fresh(seed):
    from pointloc.studio.scenes import people
    from pointloc.humans import PeopleDetector
    from pointloc.humans.evaluate import score_frame, explain_misses
    s = people.generate(seed, sensor="d435", with_color=False)
    from pointloc.humans import PeopleConfig
    out = {}
    for name, changes in (("baseline (report)", {"method": "report", "classifier": {"kind": "none"}}),
                          ("report chain, model", {"method": "report"}), ("ours", {})):
        r = PeopleDetector(s.intrinsics, PeopleConfig().replace(**changes)).detect(s.depth)
        out[name] = (score_frame(r, s.truth), explain_misses(r, s.truth) if name == "ours" else [])
    return out

fresh = map_frames(run_fresh, list(range(7700, 7724)), workers=2)
fresh_results = {name: summarize([f[name][0] for f in fresh]) for name in fresh[0]}
print("fresh seeds 7700-7723 (24 frames)")
table(fresh_results)

# %% [markdown]
# **Where ours still fails.** Each missed expected person, by cause: *rejected* (a candidate
# was there but the shape model said no: mostly people partly hidden behind another person or
# furniture, or in touching groups), *merged* (one head for two people) or *no candidate*
# (far people whose points fall apart, people against a wall).

# %%
from collections import Counter
misses = [m for f in fresh for m in f["ours"][1]]
print("fresh seeds, ours:", dict(Counter(m["cause"] for m in misses)))
for m in misses:
    print(f"  {m['cause']:<13} at {m['range_m']:.1f} m, {100 * m['visible_fraction']:.0f} % visible"
          + ("" if m["group"] is None else ", in a touching group"))

# %%
print("by distance (ours, people-d435):")
for row in results["ours"]["by_range"]:
    print(f"  {row['range_m'][0]}-{row['range_m'][1]} m: recall {row['recall']:.2f} ({row['tp']}/{row['tp'] + row['fn']}), "
          f"precision {row['precision']:.2f}")
print("by distance (ours, fresh seeds 7700-7723):")
for row in fresh_results["ours"]["by_range"]:
    print(f"  {row['range_m'][0]}-{row['range_m'][1]} m: recall {row['recall']:.2f} ({row['tp']}/{row['tp'] + row['fn']}), "
          f"precision {row['precision']:.2f}")
fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
vz.plot_recall_by_range(results["baseline (report)"]["by_range"], ax=ax[0], title="report's chain (no checks)")
vz.plot_recall_by_range(results["ours"]["by_range"], ax=ax[1], title="ours")
plt.tight_layout(); plt.show()

# %% [markdown]
# ## Tracking over a sequence
# The tracker predicts each person's floor position with a constant-velocity Kalman filter and
# matches detections by the Hungarian algorithm; ids stay with people along a sequence.

# %%
seq = sorted({s.truth["sequence"] for s in samples}, key=lambda q: -max(len(s.truth["people"]) for s in samples if s.truth["sequence"] == q))[0]
frames = [s for s in samples if s.truth["sequence"] == seq]
det, tr = PeopleDetector(frames[0].intrinsics), Tracker(dt=3 / 30)
for s in frames:
    r = det.detect(s.depth)
    tr.update(r)
    ids = " ".join(f"#{p.id}@({p.floor_position_m[0]:+.1f},{p.floor_position_m[2]:.1f})" for p in r.people)
    print(f"frame {s.truth['frame']:3d}: {r.count} people {ids}")

# %% [markdown]
# ## What we found
# - The chain reproduces the report's stages on arrays; the report's order stays available as
#   the baseline (`method="report"`).
# - Ours drops walls and tall furniture as floor cells before clustering, and clusters
#   floor-aligned voxels under one integer key; it finds the same candidates as the 3D chain
#   (recall without checks 0.99 on `people-d435`). The per-frame stages run as numba kernels
#   (`backend="numba"`, default) or as their plain numpy references (`backend="numpy"`), with
#   the same detections; `pointloc bench people` times the chain beside an Open3D-built one.
# - Subsampling the image (2 px steps) is not free: far people then hold too few voxels.
# - The boosted-trees shape model, which adds the head, neck, shoulder and leg widths measured
#   on the depth image (a head is 15 to 20 cm, three or four 5 cm voxels but 12 or more
#   pixels even at 5 m), lifted precision to 0.98 on `people-d435`; the 10 cm head window and the occlusion and neighbour measures lifted
#   recall from 0.87 to 0.92.
# - Making the pixels on depth steps unknown before the chain (mixed pixels along an outline
#   otherwise bridge a person to the person or wall behind) lifts, with the trees retrained on
#   seeds 5000-6399, recall on `people-d435` from 0.925 to 0.946 and exact counts from 0.85 to
#   0.90 (precision 0.989, no distractor frame); moving each floor position 6.4 cm away from
#   the camera (the visible surface lies in front of where a person stands) brings the median
#   position error from 7 to 3 cm.
# - Bridging vertical gaps of up to 8 voxels (40 cm) within a floor cell keeps a far person
#   whose middle is hidden behind something nearer (an arm, another person's shoulder) one
#   cluster instead of a head and a pair of legs, neither a person: with the trees retrained,
#   recall on `people-d435` 0.946 -> 0.978 and exact counts 0.90 -> 0.93 (precision 0.978,
#   distractors in 1.7 % of the frames).
# - On 200 fresh seeds never used before (10000-10199): precision 0.985, recall 0.977, exact
#   count 0.935, distractors in 2.0 % of the frames, so the accuracy bars are met on
#   `people-d435` and on fresh seeds; over all 420 hold-out frames of the chapter 0.983 /
#   0.968 / 0.919 / 2.4 % (`docs/chapters/06-human-detection.md` has every set). The misses
#   left are mostly far people (5-6 m, where the D435's noise is about 15 cm) and people in
#   touching groups.
