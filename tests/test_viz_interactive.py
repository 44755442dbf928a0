"""pointloc.viz.interactive and the notebook helpers: the static fallbacks nbval and the docs see."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from pointloc import datasets
from pointloc.errors import InputError
from pointloc.viz import legend_outside, setup_notebook, shared_data
from pointloc.viz.interactive import is_interactive, show_3d, stereo_scene_plotter, threshold_slider


def test_static_slider_runs_each_value(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("POINTLOC_INTERACTIVE", raising=False)
    seen: list[float] = []
    assert threshold_slider(lambda v: seen.append(v), [0.5, 1.0, 2.0], 1.0) is None
    assert seen == [1.0]
    threshold_slider(lambda v: seen.append(v), [0.5, 1.0, 2.0], 1.0, static_values=[0.5, 2.0])
    assert seen == [1.0, 0.5, 2.0]
    with pytest.raises(InputError, match="3.0"):
        threshold_slider(lambda v: None, [0.5, 1.0], 3.0)


def test_interactive_flag_follows_setup(monkeypatch: pytest.MonkeyPatch) -> None:
    import matplotlib

    # setup_notebook writes os.environ, matplotlib's rcParams and numpy's print options: the
    # other tests see them unchanged
    monkeypatch.setattr(os, "environ", {k: v for k, v in os.environ.items() if k != "POINTLOC_INTERACTIVE"})
    monkeypatch.setattr(matplotlib, "rcParams", matplotlib.rcParams.copy())
    with np.printoptions():
        setup_notebook()
        assert not is_interactive()
        setup_notebook(interactive=True)
        assert is_interactive()
        setup_notebook(interactive=False)
        assert not is_interactive()


def test_static_3d_scene_legend_outside(monkeypatch: pytest.MonkeyPatch) -> None:
    """The still image of the stereo scene: the render is not blank (the rig, ray and target
    drawn over the white background) and the legend lies right of the picture."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.delenv("POINTLOC_INTERACTIVE", raising=False)
    s = datasets.load("pointing-30")[0]
    pl, legend = stereo_scene_plotter(s.rig, s.truth["eye_m"], s.truth["fingertip_m"], s.truth["target_position_m"])
    assert [l for l, _ in legend] == ["left camera", "right camera", "eye", "fingertip", "line of sight", "target"]
    ax = show_3d(pl, legend, title="scene")
    img = ax.images[0].get_array()
    assert img.shape[:2] == (520, 800)
    assert (np.asarray(img)[..., :3] < 200).any(axis=2).mean() > 0.002  # something drawn
    fig = ax.figure
    fig.canvas.draw()
    leg = ax.get_legend().get_window_extent()
    assert leg.x0 >= ax.get_window_extent().x1  # outside the data
    plt.close(fig)


def test_legend_outside_keeps_data_clear() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label="a")
    legend_outside(ax)
    fig.canvas.draw()
    assert ax.get_legend().get_window_extent().x0 >= ax.get_window_extent().x1
    plt.close(fig)


def test_shared_data_says_what_is_missing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("POINTLOC_SHARED_DATA", str(tmp_path))
    assert shared_data("vgg-fundamental", "the VGG pairs") is None
    out = capsys.readouterr().out
    assert "vgg-fundamental" in out and "the VGG pairs" in out
    (tmp_path / "vgg-fundamental").mkdir()
    assert shared_data("vgg-fundamental") == tmp_path / "vgg-fundamental"
    assert capsys.readouterr().out == ""
