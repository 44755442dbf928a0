# %% [markdown]
# # Chapter 2 - feature detection: face, eye, skin, hand and fingertip
#
# The report found the face and the eyes with OpenCV's Haar cascades, segmented skin with fixed
# YCbCr/HSV thresholds, dropped skin-coloured background blobs with a boundary check (its Figure 5)
# and took the fingertip as the extreme point of the hand in the pointing direction. Over its 30
# trials it found 26 faces, 24 eyes and 15 fingertips, with the right hand only.
#
# This notebook runs `pointloc.features` (the report's methods and ours) on the astronaut portrait,
# on drawn hand masks, on the studio's `pointing-30` trials (the table of 30 trials) and on real
# photos of people (`../shared/data/real-photos`). Faces and eyes come from a learnt detector,
# MTCNN (`pointloc.faces`: three small networks on OpenCV's dnn, with five landmarks; the eye
# landmark is refined to the iris); the report's Haar cascades are the baseline it is compared
# with.

# %%
from pointloc.viz import setup_notebook; setup_notebook()

# %%
import numpy as np
import matplotlib.pyplot as plt
import cv2
from pointloc import datasets, features as F, fingertip as FT, skin as SK
from pointloc.pipeline import feature_table
from pointloc.viz.pointing import show_features
cv2.setNumThreads(1)

# %% [markdown]
# ## Face and eyes on the astronaut portrait: MTCNN and the Haar baseline
#
# The report's method: the face cascade, then the eye cascade inside the upper face only, the eye
# centre refined to the dark iris blob of the eye box (`refine_eye_center`). The default: MTCNN's
# face and its eye landmark, refined the same way. The hand-labelled iris centres are (203, 100)
# and (247, 102).

# %%
img = datasets.astronaut()
truth = np.array([[203.0, 100.0], [247.0, 102.0]])
haar = F.detect_face_and_eye(img, which="right", detector="haar")
boxes = F.detect_eyes(img, haar.face)
centres = boxes[:, :2] + (boxes[:, 2:] - 1) / 2.0
refined = np.array([F.refine_eye_center(img, b) for b in boxes])
print("Haar face box [x, y, w, h]:", haar.face.tolist())
print("Haar eye-box centre error (px):", np.round(np.linalg.norm(centres - truth, axis=1), 1))
print("refined iris centre error (px):", np.round(np.linalg.norm(refined - truth, axis=1), 1))
fe = F.detect_face_and_eye(img, which="right")
print(f"MTCNN face box {fe.face.tolist()}, probability {fe.score:.2f}")
print("MTCNN eye landmarks' error (px):", np.round(np.linalg.norm(fe.landmarks[:2] - truth, axis=1), 1))
eyes = np.array([fe.eye, F.detect_face_and_eye(img, which="left").eye])
print("refined landmarks' error (px):", np.round(np.linalg.norm(eyes - truth, axis=1), 1))

# %%
fig, ax = plt.subplots(figsize=(4, 4))
ax.imshow(img[40:200, 150:310], extent=(149.5, 309.5, 199.5, 39.5))
for b in boxes:
    ax.add_patch(plt.Rectangle((b[0] - 0.5, b[1] - 0.5), b[2], b[3], fill=False, ec="cyan"))
ax.plot(*centres.T, "c+", ms=10, label="Haar eye box centre")
ax.plot(*refined.T, "m+", ms=10, label="refined iris centre")
ax.plot(*fe.landmarks[:2].T, "yx", ms=8, label="MTCNN eye landmarks")
ax.set_xlabel("u (px)"); ax.set_ylabel("v (px)"); ax.set_title("astronaut: eyes")
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
plt.show()

# %% [markdown]
# ## Skin: the report's thresholds and the adaptive model
#
# The report's rule (Cr in [140, 165] or [140, 195], HSV hue in [0.01, 0.1]) against the model
# learnt from the detected face (a Gaussian in normalised rg chromaticity with brightness bounds).
# The rendered skin is dim, so its Cr sits at the bottom of the report's range.

# %%
trials = datasets.load("pointing-30")
s = trials[1]
fe = F.detect_face_and_eye(s.left)
model = SK.fit_skin_model(s.left, fe.face)
masks = {"report narrow": SK.skin_mask_report(s.left, "narrow"),
         "report wide": SK.skin_mask_report(s.left, "wide"),
         "adaptive": SK.skin_mask_adaptive(s.left, model)}
x, y, w, h = fe.face
for name, m in masks.items():
    print(f"{name:14s} face pixels skin: {m[y:y+h, x:x+w].mean():.2f}   whole image skin: {m.mean():.3f}")
fig, axs = plt.subplots(1, 3, figsize=(12, 3.2))
for ax, (name, m) in zip(axs, masks.items()):
    ax.imshow(m, cmap="gray"); ax.set_title(name); ax.set_xlabel("u (px)"); ax.set_ylabel("v (px)")

# %% [markdown]
# ## The boundary check (the report's Figure 5)
#
# Skin-coloured blobs that touch the image border (the background continues beyond the frame) or
# are tiny are dropped.

# %%
m = np.zeros((120, 160), bool); m[40:70, 60:90] = True; m[0:40, 120:160] = True; m[100:102, 10:12] = True
kept = SK.boundary_check(m, min_area_px=20)
print("blobs before:", cv2.connectedComponents(m.astype(np.uint8))[0] - 1,
      " after:", cv2.connectedComponents(kept.astype(np.uint8))[0] - 1)

# %% [markdown]
# ## Fingertip methods on drawn hands
#
# A palm disc, a forearm and a finger along a given angle. The report's boundary method takes the
# extreme pixel to the left, right or top; ours takes the extreme contour point along the blob's
# principal axis (oriented by the taper of the finger end, the sleeve, or away from the eye).

# %%
def drawn_hand(angle_deg):
    m = np.zeros((240, 320), np.uint8); a = np.radians(angle_deg); d = np.array([np.cos(a), np.sin(a)])
    c = np.array([160.0, 140.0]); end = c + 34 * d
    cv2.circle(m, (160, 140), 12, 1, -1)
    cv2.line(m, tuple(np.round(c - 30 * d).astype(int)), (160, 140), 1, 14)
    cv2.line(m, (160, 140), tuple(np.round(end).astype(int)), 1, 5)
    return m.astype(bool), end + 2.5 * d, c - 80 * d
print(" angle  boundary(px)  axis(px)")
for ang in (0, 30, 60, 75, 120, 180, -45):
    mask, tip, eye = drawn_hand(ang)
    side = "right" if np.cos(np.radians(ang)) > 0.3 else ("left" if np.cos(np.radians(ang)) < -0.3 else "straight")
    eb = np.hypot(*(FT.fingertip_boundary(mask, side) - tip)); ea = np.hypot(*(FT.fingertip_axis(mask, origin=eye) - tip))
    print(f"{ang:6d}  {eb:12.1f}  {ea:8.1f}")

# %% [markdown]
# ## A finger pointing at the cameras: the fingertip in depth
#
# When the person points toward the cameras the finger is foreshortened and its tip lies inside the
# hand's silhouette: every outline method (the report's and ours) returns a point on the outline,
# 10-60 px away. In depth the tip is still the hand's point farthest from the eye.
# `pointloc.hands.fingertip_by_depth` matches the rectified pair by semi-global block matching
# (`cv2.StereoSGBM`) in the hand's box only, ranks the hand's 3D points by their distance from the
# eye and averages the farthest 3 %. `locate` takes it when the hand blob has no clear finger end
# (`end_taper < 0.5`) and its farthest point is at least 6 cm farther from the eye than the 2D tip,
# unless the 2D tip, triangulated from the hand segmented again in the right image, is at least as
# far from the eye and within 10 cm of the depth tip (the same finger: SGBM is unreliable at the
# silhouette's tip, where the background shows behind the finger).
#

# %%
from pointloc import los
from pointloc.hands import fingertip_by_depth
from pointloc.pipeline import locate
from pointloc.viz.pointing import show_fingertip_depth
fig, axs = plt.subplots(1, 2, figsize=(10, 4.5))
for ax, k in zip(axs, (14, 8)):
    s = trials[k]
    fe = F.detect_face_and_eye(s.left)
    hand, tip2d, _, _ = FT.detect_hand_and_fingertip(s.left, fe.face, fe.eye)
    res = locate(s.left, s.right, s.rig)
    view = los.stereo_view(s.rig, s.left, s.right)
    E = view.R1 @ res.eye_m
    uv, T, reach, reach_at, _ = fingertip_by_depth(view, hand.mask, E, view.f * view.baseline / E[2])
    true_reach = np.linalg.norm(np.subtract(s.truth["fingertip_m"], s.truth["eye_m"]))
    print(f"{s.name}: end taper {FT.end_taper(hand.mask):.2f}; 2D tip {np.hypot(*(tip2d - s.truth['fingertip_px'])):.1f} px off, "
          f"depth tip {np.hypot(*(uv - s.truth['fingertip_px'])):.1f} px off; reach of the 2D tip {reach_at(tip2d):.2f} m, "
          f"of the depth tip {reach:.2f} m (true {true_reach:.2f} m)")
    show_fingertip_depth(s.left, hand.mask, {"2D tip (outline)": tip2d, "depth tip": uv}, s.truth["fingertip_px"], ax=ax,
                         title=f"{s.name}: fingertip in depth")
plt.show()


# %% [markdown]
# ## No texture on the finger: the object pointed through the hand
#
# On skin without texture a finger pointing at the cameras is invisible to stereo too (trials 7
# and 13: the depth tip is 15 and 10 px off). But the line of sight from the eye through the
# fingertip reaches the target. `pointloc.hands.fingertip_by_hull` locates the saturated
# objects beyond the hand in 3D (`los.objects_3d`: half-resolution colour blobs matched along the
# rectified rows, silhouette centroids triangulated), keeps those whose ray from the eye runs
# inside the hand's silhouettes in both rectified views (`los.pointed_through_hand`), and puts the
# fingertip where the ray of the one reaching farthest inside the hand leaves it (the fingertip is
# the hand's point farthest from the eye). `locate` takes it for a blob without a clear finger end
# when the fingertip found so far lies more than 2 px off that ray, and that object is the target.

# %%
for k in (7, 13):
    s = trials[k]
    r0 = locate(s.left, s.right, s.rig, hull_offset_px=0.0)
    r1 = locate(s.left, s.right, s.rig)
    off = lambda r: np.hypot(*(r.fingertip - s.truth['fingertip_px']))
    print(f"{s.name}: without the hull {off(r0):.1f} px off, with it {off(r1):.1f} px off "
          f"(target {r1.target['label']}, method {r1.target['method']})")


# %% [markdown]
# ## Hands that are hands: where stereo puts the skin blob
#
# Colour alone takes skin-coloured clothes, necks and walls for the hand. With the second view,
# `locate` places each skin blob in depth (`pointloc.hands.hand_in_stereo`): a blob behind the
# body or out of arm's reach of the eye is not the hand, and one stereo cannot place in front of
# twice the eye's depth is tried last. The hand blob's pixels that stereo puts at the body (no
# nearer the cameras than the eye less 8 cm, within 25 cm of it sideways) or behind it are cut
# off (`pointloc.hands.hand_in_front`) and the fingertip is found again. A fingertip match more
# than 35 cm in front of the hand is a mismatch (`tip_before_hand_m`). Fresh trial 52020 (not
# in the bundled data): the first skin blob is a patch of the wall far to the side (no disparity),
# the hand merges with a skin-coloured stripe of the shirt and the neck.

# %%
from pointloc.studio import generate
from pointloc.studio.build import RIG_SEED
from pointloc.pipeline import evaluate_locate
import tempfile
from pathlib import Path
g = generate("pointing", 52020, rig_seed=RIG_SEED)  # written and read back as JPEG 92, like the data
s = datasets.read_stereo_sample(datasets.write_stereo_sample(Path(tempfile.mkdtemp()) / "52020", g.left, g.right, g.rig,
                                                            g.truth, image_format="jpg", jpeg_quality=92))
r0 = locate(s.left, s.right, s.rig, hand_trim=False)
r1 = locate(s.left, s.right, s.rig)
for name, r in (("colour only (hand_trim=False)", r0), ("cut off in depth (default)", r1)):
    e = evaluate_locate(r, s.truth)
    print(f"{name:30s} hand blob {r.stages['hand'][0].area_px:5d} px, fingertip {e['fingertip_err_px']:5.1f} px off, "
          f"target {r.target['label'] if r.target else None}, {100 * e['error_m']:.0f} cm off, right: {e['correct']}")
fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
tu, tv = s.truth["fingertip_px"]
for ax, (name, r) in zip(axs, (("colour only", r0), ("cut off in depth", r1))):
    im = s.left.astype(float) / 255
    m = r.stages["hand"][0].mask
    im[m] = 0.5 * im[m] + 0.5 * np.array([1.0, 0.0, 1.0])
    ax.imshow(im)
    ax.plot(tu, tv, "wx", ms=10, mew=2, label="true fingertip")
    ax.plot(*r.fingertip, "c+", ms=12, mew=2, label="fingertip found")
    ax.set_xlim(tu - 80, tu + 80); ax.set_ylim(tv + 60, tv - 100)
    ax.set_xlabel("u (px)"); ax.set_ylabel("v (px)"); ax.set_title(f"52020: {name} (hand blob magenta)")
axs[1].legend(loc="lower left", fontsize=8)
plt.tight_layout()
plt.show()

# %% [markdown]
# Fresh trials (the bundled rig, JPEG 92, as `pointloc data build pointing` writes them), right
# target = the true object AND within 10 cm (`evaluate_locate`); before -> after these steps:
# seeds 52000-52039 (looked at while building them) 29 -> 31 / 40; seeds 47000-47039 and
# 48000-48039 (the previous round's) 30 -> 33 / 40 and 35 -> 35 / 40; seeds 53000-53039 (held
# out, run once at the end) 29 -> 28 / 40. `pointing-30` stays at 29 / 30. The bar (90 % of fresh
# trials) is not met: most misses are fingers pointing at the cameras whose tip lies inside the
# silhouette and which stereo on textureless skin places 5-30 cm off (chapter text).

# %% [markdown]
# ## The table of 30 trials (`pointing-30`)
#
# Criteria: the face is found when its box has IoU >= 0.5 with the true face box; the eye and the
# fingertip when they are within 5 px of the truth (eye centre, fingertip). "report methods" is
# our implementation of the report's pipeline (fixed skin thresholds, boundary fingertip);
# "pointloc" uses the adaptive skin model and the principal-axis fingertip in the left image only;
# "both views" is what `locate` finds with the stereo pair: an ambiguous hand blob's fingertip end
# chosen by its 3D distance from the eye and, for a finger pointing toward the cameras, the
# fingertip found in depth (next section). The Haar row is the report's face and eye method with
# the rest of ours.
#

# %%
ours = feature_table(trials)
both = feature_table(trials, stereo=True)
rep = feature_table(trials, skin="report", fingertip_method="boundary", detector="haar")
haar = feature_table(trials, detector="haar")
print(f"{'':22s}{'face':>6s}{'eye':>6s}{'fingertip':>11s}   (of {ours['trials']})")
print(f"{'report (published)':22s}{26:6d}{24:6d}{15:11d}")
print(f"{'report methods':22s}{rep['face']:6d}{rep['eye']:6d}{rep['fingertip']:11d}")
print(f"{'pointloc, Haar face':22s}{haar['face']:6d}{haar['eye']:6d}{haar['fingertip']:11d}")
print(f"{'pointloc, left image':22s}{ours['face']:6d}{ours['eye']:6d}{ours['fingertip']:11d}")
print(f"{'pointloc, both views':22s}{both['face']:6d}{both['eye']:6d}{both['fingertip']:11d}")
print(f"{'bars':22s}{30:6d}{29:6d}{28:11d}")


# %%
fig, axs = plt.subplots(1, 2, figsize=(13, 4.2))
for ax, s in zip(axs, trials[:2]):
    show_features(s.left, FT.detect_features(s.left), s.truth, ax=ax, title=s.name)
plt.tight_layout()
plt.show()

# %% [markdown]
# ## Real photos of people
#
# Fourteen photos from the HaGRID gesture dataset's sample sheet (`../shared/data/real-photos`,
# one face each: varied skin tones, daylight, lamp, green and back light, masks, glasses), with
# the settings chosen on the studio (nothing here was tuned on them). A face counts as found when
# its box has IoU >= 0.5 with the true box; a face returned elsewhere is a false face. MTCNN looks
# first in skin-coloured windows and, when none holds a face, in the whole image, so no skin rule
# decides whether a face exists. The cells of this section read `../shared/data` (or
# `$POINTLOC_SHARED_DATA`) and are skipped where it is absent.

# %%
# needs: shared-data
import json
from pointloc.faces import mtcnn
from pointloc.io import read_image
from pointloc.viz import shared_data
photos = shared_data("real-photos", "14 real photos with face boxes")
if photos is not None:
    truth_faces = json.loads((photos / "truth.json").read_text())
    print(f"{'detector':10s}{'faces found':>13s}{'false faces':>13s}{'eye in face':>13s}   (of {len(truth_faces)})")
    for det in ("mtcnn", "haar"):
        found = false = eye_in = 0
        for name, t in truth_faces.items():
            fe = F.detect_face_and_eye(read_image(photos / name), detector=det)
            if fe.face is None:
                continue
            ok = F.box_iou(fe.face, t["faces"][0]) >= 0.5
            found += ok; false += not ok
            x, y, w, h = t["faces"][0]
            eye_in += ok and fe.eye is not None and x <= fe.eye[0] <= x + w and y <= fe.eye[1] <= y + h
        print(f"{det:10s}{found:>13d}{false:>13d}{eye_in:>13d}")
    raw = [(name, f.score) for name, t in truth_faces.items() for f in mtcnn().detect(read_image(photos / name))
           if F.box_iou(f.box, t["faces"][0]) < 0.3]
    print("MTCNN's other boxes (all faces of every photo, before the most probable is taken):",
          [(n, round(p, 1)) for n, p in raw])

# %% [markdown]
# Face, eye, skin mask (green: the model learnt from each face), the hand blob taken as the
# pointing hand (magenta) and its fingertip. The skin model and the hand search were built on
# the studio: on these photos skin-coloured floors, walls and clothes still pass the skin test,
# and without a second view the stereo check of `locate` (a blob behind the body is not the hand)
# cannot run, so some fingertips land on them.

# %%
# needs: shared-data
import json
from pointloc.io import read_image
from pointloc.viz import shared_data
photos = shared_data("real-photos", "14 real photos with face boxes")
if photos is not None:
    names = sorted(json.loads((photos / "truth.json").read_text()))
    fig, axs = plt.subplots(4, 4, figsize=(15, 13))
    for ax, name in zip(axs.flat, names):
        im = read_image(photos / name)
        f = FT.detect_features(im)
        show_features(im, f, ax=ax, title=f"{name}: {f.status}")
        ax.get_legend().remove()
    for ax in axs.flat[len(names):]:
        ax.axis("off")
    handles, labels = axs.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower right", fontsize=9)
    plt.tight_layout()
    plt.show()

# %% [markdown]
# ## The report's failure cases: occlusion and tilted heads
#
# Fresh studio trials with the other hand over the lower face (`occlusion=True`) and with the
# head rolled by 15 degrees (`head_tilt_deg`). A tilted head is searched again in rotated skin
# windows. Only two of each are generated here (rendering takes seconds); the chapter text gives
# the counts over ten of each.

# %%
from pointloc.studio import generate
occl = [generate("pointing", seed=6000 + i, occlusion=True, rig_seed=2009) for i in (4, 5)]
tilt = [generate("pointing", seed=6100 + i, head_tilt_deg=(15 if i % 2 else -15), rig_seed=2009) for i in (1, 2)]
for name, ss in (("occlusion", occl), ("tilted head", tilt)):
    t = feature_table(ss)
    print(f"{name:12s} face {t['face']}/{t['trials']}  eye {t['eye']}/{t['trials']}  fingertip {t['fingertip']}/{t['trials']}")
