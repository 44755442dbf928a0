"""tools/mkdocs_toc.py: a notebook page's table of contents gets its headings' ids (headings with
code spans included), and an entry that reaches no heading is warned about (fails --strict)."""
from __future__ import annotations

import importlib.util
import logging
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("mkdocs_toc", REPO / "tools" / "mkdocs_toc.py")
hook = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hook)

HTML = ('<h1 id="00-studio">00 studio<a class="anchor-link" href="#00-studio">¶</a></h1>'
        '<h2 id="pointing-pointing">Pointing (<code>pointing</code>)<a class="anchor-link" '
        'href="#pointing-pointing">¶</a></h2>')


def entry(id_: str, title: str, level: int, children: list | None = None) -> SimpleNamespace:
    return SimpleNamespace(id=id_, title=title, level=level, children=children or [])


def page(src: str, toc: list) -> SimpleNamespace:
    return SimpleNamespace(file=SimpleNamespace(src_uri=src), toc=toc)


def test_notebook_toc_takes_the_heading_ids(caplog: pytest.LogCaptureFixture) -> None:
    sub = entry("pointing", "Pointing ()", 2)
    p = page("notebooks/00-studio.ipynb", [entry("00-studio", "00 studio", 1, [sub])])
    with caplog.at_level(logging.WARNING):
        hook.on_page_content(HTML, p, None, None)
    assert (sub.id, sub.title) == ("pointing-pointing", "Pointing (pointing)")
    assert not caplog.records


def test_unreachable_entry_is_warned(caplog: pytest.LogCaptureFixture) -> None:
    p = page("chapters/x.md", [entry("nowhere", "Nowhere", 2)])
    with caplog.at_level(logging.WARNING):
        hook.on_page_content(HTML, p, None, None)
    assert any("#nowhere" in r.getMessage() for r in caplog.records)
