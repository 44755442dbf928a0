"""Materials of the studio's ray caster (:mod:`pointloc.studio.render`): sRGB and linear colour,
seeded value noise, and :class:`Material` (flat colour, procedural texture or UV-mapped image,
Lambertian with optional Blinn-Phong highlights).

Colours are linear RGB in [0, 1] unless a function says sRGB; texture scales in metres.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

# ------------------------------------------------------------------------------------------
# colour helpers
# ------------------------------------------------------------------------------------------
def srgb_to_linear(x: ArrayLike) -> NDArray[np.float32]:
    """sRGB-encoded values 0..1 (any shape) to linear intensity 0..1 (gamma 2.2 curve)."""
    return np.power(np.clip(np.asarray(x, dtype=np.float32), 0.0, 1.0), np.float32(2.2))


def linear_to_srgb(x: ArrayLike, gamma: float = 2.2) -> NDArray[np.float32]:
    """Linear intensity 0..1 (any shape) to display-encoded values 0..1 (``x ** (1/gamma)``)."""
    return np.power(np.clip(np.asarray(x, dtype=np.float32), 0.0, 1.0), np.float32(1.0 / gamma))


_NOISE_TABLES: dict[tuple[int, int, int], NDArray[np.float32]] = {}
_TABLE_SIZE = {2: 256, 3: 32}


def _noise_table(dim: int, seed: int, octave: int) -> NDArray[np.float32]:
    """Flat periodic lattice of uniform values (256^2 for 2D, 32^3 for 3D), cached."""
    key = (dim, int(seed), octave)
    tab = _NOISE_TABLES.get(key)
    if tab is None:
        n = _TABLE_SIZE[dim]
        tab = np.random.default_rng([int(seed) & 0x7FFFFFFF, octave, dim, 9173]).random(n ** dim).astype(np.float32)
        _NOISE_TABLES[key] = tab
    return tab


def value_noise(points: ArrayLike, seed: int = 0, octaves: int = 3) -> NDArray[np.float32]:
    """Smooth fractal value noise in [0, 1] at 2D or 3D points (N, 2|3) given in texture periods.

    Multilinear interpolation (smoothstep weights) of a seeded periodic lattice (period 256
    texture periods in 2D, 32 in 3D), ``octaves`` octaves of doubling frequency and halving
    amplitude. Deterministic for a given ``seed``.
    """
    p = np.asarray(points, dtype=np.float64)
    dim = p.shape[1]
    if dim not in (2, 3):
        raise InputError(f"value_noise needs (N, 2) or (N, 3) points, got {p.shape}")
    n = _TABLE_SIZE[dim]
    mask = n - 1
    total = np.zeros(len(p), np.float32)
    amp, norm = 1.0, 0.0
    for o in range(octaves):
        q = p * (2.0 ** o) + 17.31 * o
        f = np.floor(q)
        w = (q - f).astype(np.float32)
        w = w * w * (3.0 - 2.0 * w)
        i = f.astype(np.int64)
        tab = _noise_table(dim, seed, o)
        acc = np.zeros(len(p), np.float32)
        i0 = [(i[:, k] & mask) for k in range(dim)]
        i1 = [((i[:, k] + 1) & mask) for k in range(dim)]
        if dim == 2:
            for dx in (0, 1):
                ix = (i1[0] if dx else i0[0]) * n
                wx = w[:, 0] if dx else 1.0 - w[:, 0]
                for dy in (0, 1):
                    wy = w[:, 1] if dy else 1.0 - w[:, 1]
                    acc += wx * wy * tab[ix + (i1[1] if dy else i0[1])]
        else:
            for dx in (0, 1):
                ix = (i1[0] if dx else i0[0]) * (n * n)
                wx = w[:, 0] if dx else 1.0 - w[:, 0]
                for dy in (0, 1):
                    ixy = ix + (i1[1] if dy else i0[1]) * n
                    wxy = wx * (w[:, 1] if dy else 1.0 - w[:, 1])
                    for dz in (0, 1):
                        wz = w[:, 2] if dz else 1.0 - w[:, 2]
                        acc += wxy * wz * tab[ixy + (i1[2] if dz else i0[2])]
        total += np.float32(amp) * acc
        norm += amp
        amp *= 0.5
    return total / np.float32(norm)


# ------------------------------------------------------------------------------------------
# materials
# ------------------------------------------------------------------------------------------
@dataclass(eq=False)
class Material:
    """Surface appearance.

    Parameters
    ----------
    color : (r, g, b) floats 0..1
        Base albedo (linear).
    texture : None, "checker", "noise", "stripes" or ndarray (H, W, 3)
        ``None``: flat colour. ``"checker"``/``"stripes"``: alternate ``color`` and ``color2``
        in squares/bands of ``texture_scale`` metres measured on the surface. ``"noise"``:
        smooth fractal value noise between ``color2`` and ``color`` with features about
        ``texture_scale`` metres across (gives correlation matchers something to lock on to).
        An image (uint8 sRGB, or float sRGB 0..1) is UV-mapped (see the module docstring); it is
        linearised with gamma 2.2 and mip-mapped against aliasing.
    texture_scale : float
        Metres per texture period (procedural textures; tiling of images on infinite planes).
    specular : float
        Strength of a white Blinn-Phong highlight (0 = matte).
    seed : int
        Seed of the procedural texture.
    color2 : (r, g, b) or None
        Second colour of procedural textures; default ``0.25 * color``.
    texture_offset : (2,) floats
        Shift (m) added to the surface coordinates before ``"checker"``/``"stripes"`` lookup
        (e.g. to put a square corner at a chosen point of a plane).
    """

    color: tuple[float, float, float] = (0.7, 0.7, 0.7)
    texture: Any = None
    texture_scale: float = 0.05
    specular: float = 0.0
    seed: int = 0
    color2: tuple[float, float, float] | None = None
    texture_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        c = np.asarray(self.color, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or np.any(c < 0) or np.any(c > 1):
            raise InputError(f"Material color must be 3 floats in 0..1, got {self.color}")
        self._c1 = c
        self._c2 = 0.25 * c if self.color2 is None else np.asarray(self.color2, float).reshape(3)
        self._mips: list[NDArray[np.float32]] | None = None
        if isinstance(self.texture, np.ndarray):
            img = self.texture
            if img.ndim == 2:
                img = np.repeat(img[:, :, None], 3, axis=2)
            if img.ndim != 3 or img.shape[2] not in (3, 4):
                raise InputError(f"Material texture image must be (H, W, 3), got {self.texture.shape}")
            img = img[:, :, :3]
            f = img.astype(np.float32) / 255.0 if img.dtype == np.uint8 else img.astype(np.float32)
            self._mips = _mip_pyramid(srgb_to_linear(f))
        elif self.texture not in (None, "checker", "noise", "stripes"):
            raise InputError(f"Material texture must be None, 'checker', 'noise', 'stripes' or an "
                             f"image array, got {self.texture!r}")
        if not self.texture_scale > 0:
            raise InputError(f"Material texture_scale must be > 0, got {self.texture_scale}")

    @property
    def is_image(self) -> bool:
        """True when the texture is an image."""
        return self._mips is not None

    def albedo(self, p_local: NDArray[np.float64], uv: NDArray[np.float64],
               st: NDArray[np.float64], texels_per_unit: float = 0.0,
               solid_noise: bool = False) -> NDArray[np.float64]:
        """Albedo (N, 3) at local surface points (N, 3) with UV (N, 2) and metric coords (N, 2).

        ``texels_per_unit`` (image textures only): image texels per UV unit per pixel of the
        render, i.e. the minification factor used to pick a mip level. ``solid_noise``: evaluate
        ``"noise"`` in 3D at ``p_local`` (seamless on curved surfaces) instead of in 2D at ``st``.
        """
        n = len(p_local)
        if self.texture is None:
            return np.broadcast_to(self._c1, (n, 3)).copy()
        if self._mips is not None:
            return self._sample_image(uv, texels_per_unit)
        s = self.texture_scale
        st = st + np.asarray(self.texture_offset, float)
        if self.texture == "checker":
            k = (np.floor(st[:, 0] / s) + np.floor(st[:, 1] / s)) % 2
        elif self.texture == "stripes":
            k = np.floor(st[:, 0] / s) % 2
        else:
            k = 1.0 - value_noise((p_local if solid_noise else st) / s, self.seed).astype(np.float64)
            k = np.clip((k - 0.5) * 1.8 + 0.5, 0.0, 1.0)
        k = k[:, None]
        return self._c1 * (1.0 - k) + self._c2 * k

    def _sample_image(self, uv: NDArray[np.float64], minification: float) -> NDArray[np.float64]:
        assert self._mips is not None
        level = int(np.clip(np.floor(np.log2(max(minification, 1e-9))), 0, len(self._mips) - 1)) \
            if minification > 1 else 0
        img = self._mips[level]
        H, W = img.shape[:2]
        u, v = uv[:, 0], uv[:, 1]
        inside = (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
        out = np.broadcast_to(self._c1, (len(uv), 3)).copy()
        if not np.any(inside):
            return out
        x = np.clip(u[inside] * W - 0.5, 0, W - 1)
        y = np.clip(v[inside] * H - 0.5, 0, H - 1)
        x0 = np.minimum(np.floor(x).astype(np.int64), W - 2 if W > 1 else 0)
        y0 = np.minimum(np.floor(y).astype(np.int64), H - 2 if H > 1 else 0)
        x1 = np.minimum(x0 + 1, W - 1)
        y1 = np.minimum(y0 + 1, H - 1)
        fx = (x - x0)[:, None]
        fy = (y - y0)[:, None]
        top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
        bot = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
        out[inside] = top * (1 - fy) + bot * fy
        return out

    def tiled_uv(self, uv: NDArray[np.float64]) -> NDArray[np.float64]:
        """UV in metres (infinite planes) wrapped into one image period of ``texture_scale``."""
        return np.mod(uv / self.texture_scale, 1.0)


def _mip_pyramid(img: NDArray[np.float32]) -> list[NDArray[np.float32]]:
    """Image pyramid by 2x2 box averaging down to a few texels."""
    levels = [img]
    while min(levels[-1].shape[:2]) >= 4:
        a = levels[-1]
        h, w = (a.shape[0] // 2) * 2, (a.shape[1] // 2) * 2
        a = a[:h, :w]
        levels.append(0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]))
    return levels
