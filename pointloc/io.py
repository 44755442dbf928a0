"""Readers and writers for images, depth frames and point clouds (geometry core).

- Images: :func:`read_image` returns RGB ``uint8`` (H, W, 3) (OpenCV's BGR is converted) or grey
  (H, W); :func:`write_image` writes PNG/JPEG atomically.
- Depth: 16-bit PNG frames hold ``depth_m / depth_scale`` (0 = unknown). :func:`read_depth_png`
  returns float32 metres with NaN where unknown; :class:`DepthIntrinsics` holds the camera
  (fx, fy, cx, cy in pixels, image size, depth scale in metres per unit), stored as
  ``intrinsics.json``.
- Point clouds: :func:`read_point_cloud` reads PCD/PLY through open3d and keeps organised
  clouds organised ((H, W, 3) with NaN for missing points). PCD headers are checked first, so a
  truncated or corrupt file gives a :class:`~pointloc.errors.DataFileError`, not a crash.

Notebook: ``notebooks/00-overview.ipynb``.
"""
from __future__ import annotations

import json
import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .camera import PinholeCamera, atomic_write_bytes, atomic_write_text
from .errors import DataFileError, InputError

__all__ = [
    "read_image",
    "write_image",
    "atomic_write_bytes",
    "DepthIntrinsics",
    "load_intrinsics",
    "save_intrinsics",
    "read_depth_png",
    "write_depth_png",
    "read_pgm",
    "write_pgm",
    "read_depth_units",
    "depth_from_units",
    "PointCloud",
    "read_point_cloud",
    "read_pcd_header",
    "read_ply_header",
    "read_number_rows",
]

PathLike = str | os.PathLike[str]


def _existing_file(path: PathLike) -> Path:
    p = Path(path)
    if not p.exists():
        raise DataFileError(p, "no such file")
    if not p.is_file():
        raise DataFileError(p, "not a regular file")
    return p


#: Largest image read, pixels (4096 x 4096 = 16.8 Mpx: a 12 Mpx phone photo passes). Webcam
#: frames are 0.3 Mpx; the chains' run time and memory grow with the pixels (an 8000x6000 image
#: takes minutes and gigabytes), so bigger images are refused with a message to downscale them.
MAX_IMAGE_PIXELS = 4096 * 4096


def _header_size(p: Path) -> tuple[int, int] | None:
    """(width, height) from the file's header without decoding it (None when unknown)."""
    import warnings

    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # DecompressionBombWarning: the size is checked here
            with Image.open(p) as im:
                return (int(im.size[0]), int(im.size[1]))
    except Image.DecompressionBombError:
        raise DataFileError(p, f"image has over 179 Mpx; pointloc reads images up to "
                               f"{MAX_IMAGE_PIXELS / 1e6:.1f} Mpx (4096x4096): downscale it first") from None
    except Exception:  # not an image PIL knows: OpenCV decodes it (or says it cannot)
        return None


def _check_image_size(p: Path, size: tuple[int, int] | None) -> None:
    if size is not None and size[0] * size[1] > MAX_IMAGE_PIXELS:
        raise DataFileError(p, f"image is {size[0]}x{size[1]} ({size[0] * size[1] / 1e6:.1f} Mpx); pointloc reads "
                               f"images up to {MAX_IMAGE_PIXELS / 1e6:.1f} Mpx (4096x4096): downscale it first")


def read_image(path: PathLike, mode: Literal["rgb", "gray", "unchanged"] = "rgb") -> NDArray[Any]:
    """Read an image file.

    Parameters
    ----------
    path : path-like
        PNG, JPEG, BMP, TIFF... anything OpenCV decodes.
    mode : {"rgb", "gray", "unchanged"}
        ``"rgb"``: uint8 (H, W, 3) RGB; ``"gray"``: uint8 (H, W); ``"unchanged"``: the file's own
        depth and channels (e.g. uint16 for depth PNGs), colour converted to RGB order.

    Raises
    ------
    DataFileError
        If the file is missing, cannot be decoded, or is larger than :data:`MAX_IMAGE_PIXELS`.
    """
    import cv2

    p = _existing_file(path)
    flags = {"rgb": cv2.IMREAD_COLOR, "gray": cv2.IMREAD_GRAYSCALE, "unchanged": cv2.IMREAD_UNCHANGED}
    if mode not in flags:
        raise InputError(f"read_image mode must be rgb, gray or unchanged, got {mode!r}")
    _check_image_size(p, _header_size(p))
    buf = np.fromfile(p, dtype=np.uint8)
    img = cv2.imdecode(buf, flags[mode]) if buf.size else None
    if img is None:
        raise DataFileError(p, "not a readable image (empty, truncated or unknown format)")
    _check_image_size(p, (img.shape[1], img.shape[0]))
    if img.ndim == 3 and img.shape[2] == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    elif img.ndim == 3 and img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2RGBA)
    return img


def write_image(path: PathLike, image: NDArray[Any], jpeg_quality: int = 92) -> None:
    """Write an RGB (H, W, 3), RGBA or grey (H, W) image atomically; format from the extension.

    Extensions: ``.png``, ``.jpg``/``.jpeg``, ``.bmp``, ``.tif``/``.tiff``. Pixels must be
    ``uint8`` (or ``bool``), or ``uint16`` for PNG and TIFF (16-bit, e.g. depth frames). JPEG
    quality (1-100) applies to ``.jpg``/``.jpeg``.

    Raises
    ------
    InputError
        Unknown extension, wrong shape, or pixels of another type (a float image in 0..1 must
        be scaled by the caller, e.g. ``np.round(img * 255).astype(np.uint8)``).
    DataFileError
        When the file cannot be written.
    """
    import cv2

    p = Path(path)
    ext = p.suffix.lower()
    if ext not in _IMAGE_EXTS:
        raise InputError(f"{p}: unknown image extension {ext!r}; use {', '.join(_IMAGE_EXTS)}")
    img = np.asarray(image)
    if img.dtype == np.bool_:
        img = img.astype(np.uint8) * 255
    if img.dtype == np.uint16 and ext not in (".png", ".tif", ".tiff"):
        raise InputError(f"{p}: 16-bit images can be written as .png or .tif only, not {ext}")
    if img.dtype not in (np.uint8, np.uint16):
        raise InputError(f"{p}: image pixels must be uint8 (or uint16 for PNG/TIFF), got {img.dtype}; "
                         "scale float images to 0..255 and convert them first")
    if not 1 <= int(jpeg_quality) <= 100:
        raise InputError(f"jpeg_quality must be 1..100, got {jpeg_quality}")
    if img.ndim == 3 and img.shape[2] == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    elif img.ndim == 3 and img.shape[2] == 4:
        img = cv2.cvtColor(img, cv2.COLOR_RGBA2BGRA)
    elif img.ndim != 2:
        raise InputError(f"image must be (H, W), (H, W, 3) or (H, W, 4), got {img.shape}")
    if img.size == 0:
        raise InputError(f"{p}: the image is empty (shape {img.shape})")
    params: list[int] = []
    if ext in (".jpg", ".jpeg"):
        params = [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)]
    elif ext == ".png":
        params = [cv2.IMWRITE_PNG_COMPRESSION, 9]
    ok, buf = cv2.imencode(ext, img, params)
    if not ok:
        raise DataFileError(p, f"could not encode image as {ext}")
    atomic_write_bytes(p, buf.tobytes())


_IMAGE_EXTS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def read_number_rows(path: PathLike, columns: int, layout: str, what: str = "rows") -> NDArray[np.float64]:
    """Read a plain text table of numbers: one row per line, ``#`` starts a comment.

    Numbers are separated by white space or commas; blank lines are skipped.

    Parameters
    ----------
    path : path-like
        The file.
    columns : int
        Numbers each row must have.
    layout : str
        The row's meaning for error messages, e.g. ``"x1 y1 x2 y2"``.
    what : str
        What the rows are, for the empty-file message (``"matches"``, ``"points"``).

    Returns
    -------
    ndarray, shape (N, columns)

    Raises
    ------
    DataFileError
        Missing or unreadable file, a row that is not ``columns`` finite numbers (the message
        names the line), or no rows at all.
    """
    p = _existing_file(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise DataFileError(p, f"cannot read it as text ({e.__class__.__name__})") from None
    rows: list[list[float]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].replace(",", " ").strip()
        if not line:
            continue
        parts = line.split()
        if len(parts) != columns:
            raise DataFileError(p, f"line {lineno}: expected {columns} numbers ({layout}), got {len(parts)}")
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            raise DataFileError(p, f"line {lineno}: not a number in {line[:40]!r}") from None
        if not all(np.isfinite(vals)):
            raise DataFileError(p, f"line {lineno}: non-finite value")
        rows.append(vals)
    if not rows:
        raise DataFileError(p, f"no {what} in the file")
    return np.asarray(rows, dtype=np.float64)


@dataclass(frozen=True)
class DepthIntrinsics:
    """Intrinsics of a depth camera and the scale of its 16-bit frames.

    Parameters
    ----------
    fx, fy : float
        Focal lengths, pixels.
    cx, cy : float
        Principal point, pixels.
    width, height : int
        Frame size, pixels.
    depth_scale : float
        Metres per depth unit (0.001 for RealSense, 1/5000 for the TUM benchmark).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int = 640
    height: int = 480
    depth_scale: float = 0.001

    def __post_init__(self) -> None:
        vals = [self.fx, self.fy, self.cx, self.cy, self.depth_scale]
        if not all(np.isfinite(v) for v in vals) or self.fx <= 0 or self.fy <= 0 or self.depth_scale <= 0:
            raise InputError(
                f"intrinsics need finite fx, fy > 0 and depth_scale > 0, got fx={self.fx} "
                f"fy={self.fy} cx={self.cx} cy={self.cy} depth_scale={self.depth_scale}"
            )
        if not (0 < int(self.width) <= 65536 and 0 < int(self.height) <= 65536):
            raise InputError(f"intrinsics image size must be 1..65536 px a side, got {self.width}x{self.height}")

    def to_camera(self) -> PinholeCamera:
        """The same camera as a :class:`~pointloc.camera.PinholeCamera` (no distortion)."""
        return PinholeCamera.from_intrinsics(self.fx, self.fy, self.cx, self.cy, self.width, self.height)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (the ``intrinsics.json`` layout)."""
        return {
            "fx": float(self.fx), "fy": float(self.fy), "cx": float(self.cx), "cy": float(self.cy),
            "width": int(self.width), "height": int(self.height),
            "depth_scale": float(self.depth_scale),
            "units": {"fx fy cx cy": "px", "depth_scale": "m per unit"},
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "DepthIntrinsics":
        """Inverse of :meth:`to_dict`."""
        try:
            return cls(float(d["fx"]), float(d["fy"]), float(d["cx"]), float(d["cy"]),
                       int(d.get("width", 640)), int(d.get("height", 480)),
                       float(d.get("depth_scale", 0.001)))
        except KeyError as e:
            raise InputError(f"intrinsics lack key {e}") from None
        except (TypeError, ValueError, OverflowError) as e:
            raise InputError(f"intrinsics hold a non-number: {e}") from None


def save_intrinsics(path: PathLike, intrinsics: DepthIntrinsics) -> None:
    """Write ``intrinsics.json`` atomically."""
    atomic_write_text(path, json.dumps(intrinsics.to_dict(), indent=2))


def load_intrinsics(path: PathLike) -> DepthIntrinsics:
    """Read an ``intrinsics.json`` written by :func:`save_intrinsics`."""
    p = _existing_file(path)
    try:
        return DepthIntrinsics.from_dict(json.loads(p.read_text(encoding="utf-8")))
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise DataFileError(p, f"not valid JSON ({e})") from None
    except (InputError, AttributeError) as e:
        raise DataFileError(p, str(e)) from None


def read_depth_png(path: PathLike, depth_scale: float = 0.001) -> NDArray[np.float32]:
    """Read a 16-bit depth PNG (or PGM, :func:`read_depth_units`) as float32 metres (H, W),
    NaN where the sensor gave 0; ``depth_scale`` is metres per depth unit.

    Raises
    ------
    InputError
        ``depth_scale`` is not a positive number.
    DataFileError
        If the file is not a single-channel 16-bit image.
    """
    if not (np.isfinite(depth_scale) and depth_scale > 0):
        raise InputError(f"depth_scale must be a positive number, got {depth_scale}")
    return depth_from_units(read_depth_units(path), depth_scale)


def depth_from_units(raw: NDArray[np.uint16], depth_scale: float) -> NDArray[np.float32]:
    """Depth units (uint16 (H, W), 0 = unknown) as float32 metres (H, W), NaN where unknown."""
    depth = raw.astype(np.float32) * np.float32(depth_scale)
    depth[raw == 0] = np.nan
    return depth


def write_depth_png(path: PathLike, depth_m: NDArray[Any], depth_scale: float = 0.001) -> None:
    """Write float metres (H, W) as a 16-bit PNG (NaN/inf/<=0 -> 0, unknown), atomically.

    uint16 input is written as it is (already in depth units).

    Raises
    ------
    InputError
        ``depth_scale`` not a positive number, or a depth beyond the largest the format holds
        (``65535 * depth_scale``, 65.535 m at 1 mm units): such a value would be clipped.
    """
    d = np.asarray(depth_m)
    if d.ndim != 2:
        raise InputError(f"depth must be (H, W), got {d.shape}")
    if d.dtype != np.uint16:
        if not (np.isfinite(depth_scale) and depth_scale > 0):
            raise InputError(f"depth_scale must be a positive number (metres per unit), got {depth_scale}")
        if not np.issubdtype(d.dtype, np.number) or np.iscomplexobj(d):
            raise InputError(f"depth must be real numbers in metres, got {d.dtype}")
        with np.errstate(invalid="ignore"):
            known = np.isfinite(d) & (d > 0)
            units = np.where(known, np.round(d / depth_scale), 0)
        top = 65535 * depth_scale
        if np.any(units > 65535):
            raise InputError(f"depth up to {float(np.max(d[known])):.3f} m does not fit a 16-bit PNG at "
                             f"{depth_scale} m per unit (largest {top:.3f} m); use a larger depth_scale")
        d = units.astype(np.uint16)
    write_image(path, d)


# --------------------------------------------------------------------------------------------
# 16-bit PGM depth (NYU, UC3M and many Kinect tools store depth this way)
# --------------------------------------------------------------------------------------------
def _pgm_tokens(data: bytes, p: Path) -> tuple[list[int], int]:
    """The three header numbers (width, height, maxval) of a P5 file and where the raster starts."""
    vals: list[int] = []
    i = 2
    n = len(data)
    while len(vals) < 3:
        while i < n and data[i : i + 1].isspace():
            i += 1
        if i < n and data[i : i + 1] == b"#":  # a comment runs to the end of the line
            while i < n and data[i : i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        j = i
        while j < n and data[j : j + 1].isdigit():
            j += 1
        if j == i:
            what = ("width", "height", "maxval")[len(vals)]
            raise DataFileError(p, f"PGM header: bad or missing {what}")
        vals.append(int(data[i:j]))
        i = j
    if i >= n or not data[i : i + 1].isspace():
        raise DataFileError(p, "PGM header: no whitespace before the raster")
    return vals, i + 1


def read_pgm(path: PathLike) -> NDArray[Any]:
    """Read a binary (P5) PGM image: uint8 (H, W) for maxval < 256, else uint16 (big-endian on disk).

    Raises
    ------
    DataFileError
        Not a P5 file, a bad header (size, maxval outside 1..65535), or a raster shorter than
        the header says.
    """
    p = _existing_file(path)
    data = p.read_bytes()
    if data[:2] != b"P5":
        kind = data[:2].decode("latin-1") if data[:1] == b"P" else "not a PGM"
        raise DataFileError(p, f"not a binary PGM (P5) image (magic {kind!r})")
    (w, h, maxval), start = _pgm_tokens(data, p)
    if w < 1 or h < 1:
        raise DataFileError(p, f"PGM header: image size {w}x{h}")
    if not 1 <= maxval <= 65535:
        raise DataFileError(p, f"PGM header: maxval {maxval} outside 1..65535")
    dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
    need = w * h * dtype.itemsize
    if len(data) - start < need:
        raise DataFileError(p, f"truncated PGM raster ({len(data) - start} of {need} bytes for {w}x{h})")
    img = np.frombuffer(data, dtype, w * h, start).reshape(h, w)
    return img.astype(np.uint16 if maxval > 255 else np.uint8)


def write_pgm(path: PathLike, image: NDArray[Any], maxval: int | None = None) -> None:
    """Write uint8 or uint16 (H, W) as a binary PGM (16-bit big-endian when maxval > 255), atomically."""
    a = np.asarray(image)
    if a.ndim != 2 or a.dtype not in (np.uint8, np.uint16):
        raise InputError(f"PGM image must be uint8 or uint16 (H, W), got {a.dtype} {a.shape}")
    m = int(maxval if maxval is not None else (255 if a.dtype == np.uint8 else 65535))
    if not 1 <= m <= 65535 or int(a.max(initial=0)) > m:
        raise InputError(f"PGM maxval {m} must be in 1..65535 and at least the image's largest value")
    body = a.astype(">u2" if m > 255 else np.uint8).tobytes()
    atomic_write_bytes(Path(path), f"P5\n{a.shape[1]} {a.shape[0]}\n{m}\n".encode() + body)


def read_depth_units(path: PathLike) -> NDArray[np.uint16]:
    """The raw depth units (uint16 (H, W), 0 = unknown) of a 16-bit PNG or a PGM depth frame.

    Raises
    ------
    DataFileError
        The file is not a single-channel 16-bit PNG or a PGM.
    """
    p = _existing_file(path)
    if p.suffix.lower() == ".pgm":
        raw = read_pgm(p)
        if raw.dtype != np.uint16:
            raise DataFileError(p, "an 8-bit PGM (maxval < 256) holds no depth in units; want a 16-bit PGM")
        return raw
    raw = _read_png16(p)
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise DataFileError(p, f"not a 16-bit single-channel depth image (got {raw.dtype}, shape {raw.shape})")
    return raw


def _read_png16(p: Path) -> NDArray[Any]:
    """A depth PNG decoded as it is stored.

    A 16-bit grey, non-interlaced PNG (every depth PNG pointloc and the sensors write) is
    decoded here: chunks walked and their CRCs checked, the image data inflated by zlib and the
    rows unfiltered by one compiled pass (:func:`_png_unfilter16`) straight to native uint16,
    about half of OpenCV's time (its row filters run byte by byte). Any other PNG, or a file that
    is no PNG: :func:`read_image` ``"unchanged"``.

    Raises
    ------
    DataFileError
        A corrupt PNG (bad CRC, truncated, bad zlib stream or row filter) or one too large.
    """
    import zlib

    data = p.read_bytes()
    if len(data) < 33 or data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return read_image(p, "unchanged")
    w, h, depth, ctype, comp, filt, interlace = struct.unpack(">IIBBBBB", data[16:29])
    _check_image_size(p, (w, h))
    if (depth, ctype, comp, filt, interlace) != (16, 0, 0, 0, 0) or w == 0 or h == 0:
        return read_image(p, "unchanged")
    idat = []
    i = 8
    while i + 12 <= len(data):
        n = int.from_bytes(data[i:i + 4], "big")
        kind = data[i + 4:i + 8]
        if i + 12 + n > len(data) or zlib.crc32(data[i + 4:i + 8 + n]) != int.from_bytes(data[i + 8 + n:i + 12 + n], "big"):
            raise DataFileError(p, "not a readable image (truncated PNG or bad chunk CRC)")
        if kind == b"IDAT":
            idat.append(data[i + 8:i + 8 + n])
        elif kind == b"IEND":
            break
        i += 12 + n
    stride = 2 * w + 1
    try:
        raw = zlib.decompress(b"".join(idat))
    except zlib.error as e:
        raise DataFileError(p, f"not a readable image (PNG data: {e})") from None
    if len(raw) < stride * h:
        raise DataFileError(p, "not a readable image (truncated PNG data)")
    out = np.empty((h, w), np.uint16)
    if not _png_unfilter16()(np.frombuffer(raw, np.uint8), h, w, out):
        raise DataFileError(p, "not a readable image (unknown PNG row filter)")
    return out


_UNFILTER: list[Any] = []


def _png_unfilter16() -> Any:
    """The compiled PNG row unfilter for 16-bit grey images (numba, compiled on first use and
    cached on disk): ``f(raw (h (2 w + 1),) uint8, h, w, out (h, w) uint16) -> bool`` (False: a
    row filter type above 4)."""
    if _UNFILTER:
        return _UNFILTER[0]
    import numba

    @numba.njit(cache=True, nogil=True, boundscheck=False)
    def unfilter(raw: Any, h: int, w: int, out: Any) -> bool:  # pragma: no cover - compiled
        n = 2 * w
        prev = np.zeros(n + 2, np.int32)  # two zero bytes on the left: no edge tests
        cur = np.zeros(n + 2, np.int32)
        for r in range(h):
            base = r * (n + 1) + 1
            ft = raw[base - 1]
            if ft == 0:
                for i in range(n):
                    cur[i + 2] = raw[base + i]
            elif ft == 1:
                for i in range(n):
                    cur[i + 2] = (raw[base + i] + cur[i]) & 255
            elif ft == 2:
                for i in range(n):
                    cur[i + 2] = (raw[base + i] + prev[i + 2]) & 255
            elif ft == 3:
                for i in range(n):
                    cur[i + 2] = (raw[base + i] + ((cur[i] + prev[i + 2]) >> 1)) & 255
            elif ft == 4:  # Paeth, the two bytes of a pixel as two chains held in registers
                a0 = a1 = c0 = c1 = 0
                for u in range(w):
                    i = 2 * u
                    b0, b1 = prev[i + 2], prev[i + 3]
                    pa, pb, pc = abs(b0 - c0), abs(a0 - c0), abs(a0 + b0 - 2 * c0)
                    pr = c0 if pc < pb else b0
                    a0 = (raw[base + i] + (a0 if (pa <= pb and pa <= pc) else pr)) & 255
                    pa, pb, pc = abs(b1 - c1), abs(a1 - c1), abs(a1 + b1 - 2 * c1)
                    pr = c1 if pc < pb else b1
                    a1 = (raw[base + i + 1] + (a1 if (pa <= pb and pa <= pc) else pr)) & 255
                    cur[i + 2], cur[i + 3] = a0, a1
                    c0, c1 = b0, b1
            else:
                return False
            for u in range(w):
                out[r, u] = (cur[2 * u + 2] << 8) | cur[2 * u + 3]
            prev, cur = cur, prev
        return True

    _UNFILTER.append(unfilter)
    return unfilter


@dataclass(frozen=True)
class PointCloud:
    """A point cloud read from a file.

    Attributes
    ----------
    points : ndarray, float32, shape (H, W, 3) if organised else (N, 3)
        Coordinates in metres in the sensor frame; NaN for missing points.
    colors : ndarray, float32, same shape as ``points``, or None
        RGB in 0..1.
    organized : bool
        True when the file kept the sensor's image layout (e.g. 640x480).
    path : str
        The file read.
    """

    points: NDArray[np.float32]
    colors: NDArray[np.float32] | None
    organized: bool
    path: str = ""

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of :attr:`points`."""
        return tuple(self.points.shape)

    def valid_points(self) -> NDArray[np.float32]:
        """The finite points as (M, 3)."""
        p = self.points.reshape(-1, 3)
        return p[np.all(np.isfinite(p), axis=1)]


def read_pcd_header(path: PathLike) -> dict[str, Any]:
    """Parse and check a PCD file's header; returns its fields plus ``data_offset``.

    Checks that the data section is as long as the header says (binary), or that the compressed
    block is complete (binary_compressed).

    Raises
    ------
    DataFileError
        If the header is malformed or the file is truncated.
    """
    p = _existing_file(path)
    size = p.stat().st_size
    header: dict[str, Any] = {}
    with open(p, "rb") as f:
        offset = 0
        for _ in range(64):
            line = f.readline()
            if not line:
                raise DataFileError(p, "PCD header ends before its DATA line (truncated or not a PCD file)")
            offset += len(line)
            text = line.decode("ascii", errors="replace").strip()
            if not text or text.startswith("#"):
                continue
            key, _, value = text.partition(" ")
            header[key.upper()] = value.split()
            if key.upper() == "DATA":
                break
        else:
            raise DataFileError(p, "PCD header has no DATA line")
        try:
            width = int(header["WIDTH"][0])
            height = int(header["HEIGHT"][0])
            npoints = int(header.get("POINTS", [width * height])[0])
            sizes = [int(s) for s in header["SIZE"]]
            counts = [int(c) for c in header.get("COUNT", ["1"] * len(sizes))]
            fields = header["FIELDS"]
            data = header["DATA"][0].lower()
        except (KeyError, ValueError, IndexError) as e:
            raise DataFileError(p, f"malformed PCD header ({e})") from None
        if len(sizes) != len(fields) or len(counts) != len(fields) or npoints != width * height:
            raise DataFileError(p, "inconsistent PCD header (FIELDS/SIZE/COUNT or POINTS != WIDTH*HEIGHT)")
        if not {"x", "y", "z"} <= set(fields):
            raise DataFileError(p, f"PCD has no x y z fields (FIELDS {' '.join(fields)})")
        if npoints <= 0 or width < 0 or height < 0:
            raise DataFileError(p, f"PCD holds no points (WIDTH {width}, HEIGHT {height})")
        if min(sizes) <= 0 or min(counts) <= 0:
            raise DataFileError(p, "PCD header has a SIZE or COUNT below 1")
        point_bytes = sum(s * c for s, c in zip(sizes, counts))
        if data == "binary":
            need = offset + npoints * point_bytes
            if size < need:
                raise DataFileError(p, f"truncated PCD: {size} bytes, binary data needs {need}")
        elif data == "binary_compressed":
            sizes_raw = f.read(8)
            if len(sizes_raw) < 8:
                raise DataFileError(p, "truncated PCD: compressed block header missing")
            compressed, uncompressed = struct.unpack("<II", sizes_raw)
            if uncompressed != npoints * point_bytes:
                raise DataFileError(p, "corrupt PCD: uncompressed size does not match the header")
            if size < offset + 8 + compressed:
                raise DataFileError(
                    p, f"truncated PCD: {size} bytes, compressed data needs {offset + 8 + compressed}"
                )
        elif data == "ascii":
            _check_ascii_rows(p, f, npoints, sum(counts), offset, "PCD")
        else:
            raise DataFileError(p, f"unknown PCD DATA type {data!r}")
    return {"width": width, "height": height, "points": npoints, "fields": fields,
            "data": data, "data_offset": offset}


def _check_ascii_rows(p: Path, f: Any, rows: int, columns: int, offset: int, kind: str) -> None:
    """Check that the next ``rows`` non-blank lines of ``f`` hold ``columns`` numbers each."""
    seen = 0
    lineno = 0
    for raw in f:
        lineno += 1
        parts = raw.split()
        if not parts:
            continue
        if seen == rows:
            break
        seen += 1
        if len(parts) < columns:
            raise DataFileError(p, f"{kind} data row {seen}: {len(parts)} values, the header declares {columns}")
        try:
            [float(v) for v in parts[:columns]]
        except ValueError:
            text = raw.decode("ascii", errors="replace").strip()[:40]
            raise DataFileError(p, f"{kind} data row {seen}: not a number in {text!r}") from None
    if seen < rows:
        raise DataFileError(p, f"truncated {kind}: {seen} data rows, header says {rows}")


_PLY_TYPES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2,
              "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
              "double": 8, "float64": 8}


def read_ply_header(path: PathLike) -> dict[str, Any]:
    """Parse and check a PLY file's header; returns ``vertices``, ``format`` and ``data_offset``.

    Checks that the vertex element has x, y and z, and that the data holds as many vertices as
    the header says (binary: the file is long enough; ascii: every vertex row is numbers).

    Raises
    ------
    DataFileError
        Not a PLY file, a malformed header, or fewer vertices than the header declares.
    """
    p = _existing_file(path)
    size = p.stat().st_size
    with open(p, "rb") as f:
        if f.readline().strip() != b"ply":
            raise DataFileError(p, "not a PLY file (no 'ply' magic)")
        offset = 4
        fmt = None
        elements: list[list[Any]] = []  # [name, count, [(prop, size or None for lists)]]
        for _ in range(1000):
            line = f.readline()
            if not line:
                raise DataFileError(p, "PLY header has no end_header line (truncated or not a PLY file)")
            offset += len(line)
            words = line.decode("ascii", errors="replace").split()
            if not words or words[0] in ("comment", "obj_info"):
                continue
            try:
                if words[0] == "format":
                    fmt = words[1]
                elif words[0] == "element":
                    elements.append([words[1], int(words[2]), []])
                elif words[0] == "property":
                    if words[1] == "list":
                        elements[-1][2].append((words[4], None))
                    else:
                        elements[-1][2].append((words[2], _PLY_TYPES[words[1]]))
                elif words[0] == "end_header":
                    break
                else:
                    raise DataFileError(p, f"malformed PLY header line {words[0]!r}")
            except (IndexError, ValueError, KeyError) as e:
                raise DataFileError(p, f"malformed PLY header line {' '.join(words)[:40]!r} ({e})") from None
        else:
            raise DataFileError(p, "PLY header has no end_header line")
        if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
            raise DataFileError(p, f"unknown PLY format {fmt!r}")
        vert = [e for e in elements if e[0] == "vertex"]
        if not vert:
            raise DataFileError(p, "PLY has no vertex element")
        _, nvert, props = vert[0]
        names = [n for n, _ in props]
        if not {"x", "y", "z"} <= set(names):
            raise DataFileError(p, f"PLY vertices have no x y z properties ({' '.join(names)})")
        if nvert <= 0:
            raise DataFileError(p, "PLY holds no vertices")
        first = elements.index(vert[0]) == 0
        if fmt == "ascii":
            if first:
                _check_ascii_rows(p, f, nvert, len(props), offset, "PLY")
        elif first and all(sz is not None for _, sz in props):
            need = offset + nvert * sum(sz for _, sz in props)
            if size < need:
                raise DataFileError(p, f"truncated PLY: {size} bytes, {nvert} vertices need {need}")
    return {"vertices": nvert, "format": fmt, "data_offset": offset}


def read_point_cloud(path: PathLike) -> PointCloud:
    """Read a PCD or PLY point cloud through open3d, keeping organised clouds organised.

    Parameters
    ----------
    path : path-like
        ``.pcd`` (ascii, binary or binary_compressed) or ``.ply``.

    Returns
    -------
    PointCloud
        ``points`` (H, W, 3) float32 with NaN for missing points when the file is organised
        (PCD with HEIGHT > 1), else (N, 3).

    Raises
    ------
    DataFileError
        Missing, truncated, corrupt or empty file, or an unsupported extension.
    """
    import open3d as o3d

    p = _existing_file(path)
    ext = p.suffix.lower()
    shape: tuple[int, ...] | None = None
    if ext == ".pcd":
        hdr = read_pcd_header(p)
        if hdr["height"] > 1:
            shape = (hdr["height"], hdr["width"], 3)
        expected = hdr["points"]
    elif ext == ".ply":
        expected = read_ply_header(p)["vertices"]
    else:
        raise DataFileError(p, f"unsupported point cloud extension {ext!r} (use .pcd or .ply)")
    # open3d logs its warnings on stdout, which would break `--json` output: keep it quiet (the
    # checks above and below report every problem as a DataFileError instead)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        pc = o3d.io.read_point_cloud(str(p), remove_nan_points=False, remove_infinite_points=False)
    with np.errstate(over="ignore", invalid="ignore"):  # doubles beyond float32: inf, then NaN
        pts = np.asarray(pc.points, dtype=np.float32)
    if pts.size == 0:
        raise DataFileError(p, "no points could be read (corrupt or empty file)")
    if len(pts) != expected:
        raise DataFileError(p, f"read {len(pts)} points, the header declares {expected} (corrupt file)")
    cols = np.asarray(pc.colors, dtype=np.float32) if pc.has_colors() else None
    if shape is not None:
        if pts.shape[0] != shape[0] * shape[1]:
            raise DataFileError(p, f"read {pts.shape[0]} points, header says {shape[0]}x{shape[1]}")
        pts = pts.reshape(shape)
        cols = cols.reshape(shape) if cols is not None else None
    pts = np.where(np.isfinite(pts), pts, np.nan).astype(np.float32)
    return PointCloud(pts, cols, shape is not None, str(p))
