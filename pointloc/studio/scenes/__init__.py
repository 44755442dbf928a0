"""Scene families of the studio, one module per family (chapter 0, ``notebooks/00-studio.ipynb``).

Each module exposes ``generate(seed: int, **params)`` returning a
:class:`pointloc.datasets.StereoSample` or :class:`pointloc.datasets.DepthSample`; see
:data:`pointloc.studio.FAMILIES`.
"""
