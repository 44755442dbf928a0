# %% [markdown]
# # 00 · The synthetic studio: scenes with exact ground truth
#
# Every chapter is tested on images rendered by the studio (`pointloc.studio`): the Rubik's
# cube and the chessboard for calibration, the pointing person for the localisation
# pipeline, and depth frames of people for the detection chapter. This notebook shows a scene
# of each family -- both camera views, the true depth, the ground truth drawn on the images --
# and what each bundled dataset in `data/` holds. It calls the package only.

# %%
from pointloc.viz import legend_outside, setup_notebook; setup_notebook()
import time
import numpy as np
import matplotlib.pyplot as plt
from pointloc import datasets
from pointloc.studio import generate
from pointloc.studio.build import BUNDLED, RIG_SEED, describe_bundled
from pointloc.studio.scenes.pointing import haar_face_check
from pointloc.viz.studio_truth import show_stereo_truth, show_render_depth, show_depth_truth

# %% [markdown]
# ## The bundled datasets
# Built by `pointloc.studio.build.build_bundled()` (`pointloc data build`), checked against
# `data/MANIFEST.sha256`. Stereo images are JPEG (webcams stream MJPEG), depth frames 16-bit PNG.

# %%
rows = describe_bundled()
print(f"{'dataset':<19}{'family':<11}{'samples':>8}{'MB':>7}  {'format':<7}content")
for r in rows:
    print(f"{r['name']:<19}{r['family']:<11}{r['samples']:>8}{r['size_mb']:>7.2f}  {r['image_format']:<7}{r['content']}")
print(f"total {sum(r['size_mb'] for r in rows):.2f} MB; manifest problems: {len(datasets.verify())}")

# %% [markdown]
# ## Pointing (`pointing`)
# A person behind a table points at one of 3-6 objects. The arm is solved so that the ray
# from the right eye through the index fingertip meets the target's centre; the truth holds
# the eye and fingertip pixels in both views, the face box, every object's position and size
# (left camera frame, metres) and the floor plane. Sample 0 of `pointing-30`, rendered again
# here to show the true depth too.

# %%
t0 = time.perf_counter()
p, pl, pr = generate("pointing", 3000, rig_seed=RIG_SEED, return_renders=True)
fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
show_stereo_truth(p, "left", ax=axes[0])
show_stereo_truth(p, "right", ax=axes[1])
show_render_depth(pl, ax=axes[2], title="left camera: true depth")
plt.tight_layout(); plt.show()
tr = p.truth
print("target:", tr["target_id"], tr["target_label"], "at", np.round(tr["target_position_m"], 3), "m,",
      f"{tr['target_distance_m']:.3f} m from the left camera")
print("right eye px:", np.round(tr["eye_px"], 1), " fingertip px:", np.round(tr["fingertip_px"], 1),
      " face box:", np.round(tr["face_box"], 1))
for o in tr["objects"]:
    print(f"  object {o['id']:>2} {o['color_name']:<7}{o['label']:<6}{o['shape']:<9}"
          f"distance {o['distance_m']:.2f} m  size {np.round(o['size_m'], 3)} m")

# %% [markdown]
# The same bundled sample as stored (JPEG) and OpenCV's frontal-face Haar cascade on all
# 30 trials of `pointing-30`: the face texture (NASA's public-domain astronaut portrait on an
# ellipsoid head) is found when a detection overlaps the truth face box (IoU >= 0.3).

# %%
p30 = datasets.load("pointing-30")
found = haar_face_check(p30)
widths = [s.truth["face_box"][2] for s in p30]
print(f"Haar cascade found the face in {sum(found)}/{len(found)} left images "
      f"(face box {min(widths):.0f}-{max(widths):.0f} px wide)")
dist = np.array([s.truth["target_distance_m"] for s in p30])
print(f"target distances {dist.min():.2f}-{dist.max():.2f} m, median {np.median(dist):.2f} m")

# %% [markdown]
# The report's failure cases are options of the scene: `occlusion=True` (the other hand
# over the face), `head_tilt_deg`, and `skin_distractors=True` (a beige door and a cardboard
# box in the background, as in its Figure 5).

# %%
cases = {"occlusion=True": dict(occlusion=True), "head_tilt_deg=30": dict(head_tilt_deg=30.0),
         "skin_distractors=True": dict(skin_distractors=True)}
fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
for ax, (name, kw) in zip(axes, cases.items()):
    s = generate("pointing", 3001, rig_seed=RIG_SEED, **kw)
    show_stereo_truth(s, "left", ax=ax, title=name)
    print(f"{name:<22} Haar found the face: {haar_face_check([s])[0]}")
plt.tight_layout(); plt.show()

# %% [markdown]
# ## The sweeps (`pointing-sweep`)
# The target at 0.4 to 3.0 m (disparity against depth) and rows of three objects whose
# surfaces are 2 to 16 cm apart. The true disparity of the target centre follows `f B / Z`.

# %%
sweep = datasets.load("pointing-sweep")
ds = [s for s in sweep if s.truth["sweep"] == "distance"]
Z = np.array([s.truth["target_position_m"][2] for s in ds])
disp = np.array([s.truth["target_px"][0] - s.truth["target_px_right"][0] for s in ds])
f, B = ds[0].rig.left.fx, ds[0].rig.baseline
ax = plt.figure(figsize=(5, 3.4)).gca()
zz = np.linspace(Z.min(), Z.max(), 100)
ax.plot(zz, f * B / zz, "-", label=f"f B / Z (f = {f:.0f} px, B = {100 * B:.1f} cm)")
ax.plot(Z, disp, "o", label="target centre (truth)")
ax.set_xlabel("depth Z (m)"); ax.set_ylabel("disparity u_left - u_right (px)"); legend_outside(ax); plt.show()
print("requested distance (m):", [s.truth["sweep_value"] for s in ds])
print("disparity (px):", np.round(disp, 1))
print("gaps (cm):", sorted({round(100 * s.truth["sweep_value"]) for s in sweep if s.truth["sweep"] == "spacing"}))

# %% [markdown]
# ## Rubik's cube (`cube`) and chessboard (`chessboard`)
# The calibration targets, filmed by the same rig (`rig_seed` fixed for every bundled stereo
# dataset). Truth: the sticker corners' 3D coordinates in the cube frame and their pixels;
# the chessboard's inner corners in `findChessboardCorners` order.

# %%
for fam, seed in (("cube", 11), ("chessboard", 100)):
    s, rl, rr = generate(fam, seed, rig_seed=RIG_SEED, return_renders=True)
    fig, axes = plt.subplots(1, 3, figsize=(15, 3.8))
    show_stereo_truth(s, "left", ax=axes[0], title=f"{fam}: left")
    show_stereo_truth(s, "right", ax=axes[1], title=f"{fam}: right")
    show_render_depth(rl, ax=axes[2], title=f"{fam}: true depth (left)")
    plt.tight_layout(); plt.show()
    n = len(s.truth["left_px"])
    print(f"{fam}: {n} truth points; left camera fx = {s.rig.left.fx:.2f} px, baseline {s.rig.baseline:.4f} m")

# %% [markdown]
# ## People in depth frames (`people`)
# RealSense D435 frames (640x480, 1 mm units) with aligned colour; truth: every person's
# centroid, floor point and height, and the person-sized distractors. The bundled
# `people-d435` frame with the most people.

# %%
frames = datasets.load("people-d435")
people = max(frames, key=lambda f: len(f.truth["people"]))  # the first frame with the most people
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
if people.color is not None:
    axes[0].imshow(people.color); axes[0].set_title(f"{people.name}: colour")
    axes[0].set_xlabel("u (px)"); axes[0].set_ylabel("v (px)")
show_depth_truth(people, ax=axes[1], title=f"{people.name}: depth")
plt.tight_layout(); plt.show()
print(f"{len(frames)} frames; {people.name}: {len(people.truth['people'])} people (id, height m, centroid m):",
      [(p["id"], round(p["height_m"], 2), np.round(p["position_m"], 2).tolist()) for p in people.truth["people"]])
print("distractors:", [d["label"] for d in people.truth.get("distractors", [])])

# %%
# NBVAL_IGNORE_OUTPUT
print(f"notebook renders took {time.perf_counter() - t0:.1f} s")
