"""mkdocs hook: table-of-contents links that reach their headings, checked on every build.

mkdocs-jupyter builds a notebook page's table of contents from the markdown cells with code
spans dropped (``## Pointing (`pointing`)`` becomes "Pointing ()" and ``#pointing``), while the
page's heading ids keep the code text (``pointing-pointing``). This hook gives each entry of a
notebook page the id and text of its heading, matched in document order and level, and on every
page warns (which ``mkdocs build --strict`` turns into a failure) about any entry whose anchor
is not an id of the page.
"""
from __future__ import annotations

import html as html_lib
import logging
import re
from typing import Any

log = logging.getLogger("mkdocs.hooks.toc")

_HEADING = re.compile(r"<h([1-6])\s+id=\"([^\"]+)\"[^>]*>(.*?)</h\1>", re.S)
_ID = re.compile(r"\bid=\"([^\"]+)\"")


def _flat(items: Any) -> list[Any]:
    out = []
    for it in items:
        out.append(it)
        out.extend(_flat(it.children))
    return out


def _text(inner: str) -> str:
    inner = re.sub(r"<a class=\"anchor-link\".*?</a>", "", inner, flags=re.S)
    return html_lib.unescape(re.sub(r"<[^>]+>", "", inner)).replace("¶", "").strip()


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    entries = _flat(page.toc)
    if page.file.src_uri.endswith(".ipynb"):
        heads = [(int(level), hid, _text(inner)) for level, hid, inner in _HEADING.findall(html)]
        if [e.level for e in entries] == [h[0] for h in heads]:
            for e, (_, hid, text) in zip(entries, heads):
                e.id, e.title = hid, text
    ids = set(_ID.findall(html))
    for e in entries:
        if e.id not in ids:
            log.warning("%s: table-of-contents entry %r links to #%s, which no heading has",
                        page.file.src_uri, e.title, e.id)
    return html
