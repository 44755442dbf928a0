"""Write a notebook from a plain script with ``# %%`` cell markers (``# %% [markdown]`` for text).

Usage: python tools/make_notebook.py SCRIPT.py notebooks/NN-name.ipynb
Then execute it in place: jupyter nbconvert --to notebook --execute --inplace notebooks/NN-name.ipynb
"""
import sys

import nbformat


def convert(src: str) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    cells, kind, buf = [], None, []

    def flush() -> None:
        text = "\n".join(buf).strip("\n")
        if kind == "markdown":
            text = "\n".join(line[2:] if line.startswith("# ") else line.lstrip("#") for line in text.splitlines())
            cells.append(nbformat.v4.new_markdown_cell(text))
        elif kind == "code" and text:
            cells.append(nbformat.v4.new_code_cell(text))

    for line in src.splitlines():
        if line.startswith("# %%"):
            flush()
            kind, buf = ("markdown" if "[markdown]" in line else "code"), []
        else:
            buf.append(line)
    flush()
    nb.cells = cells
    return nb


if __name__ == "__main__":
    with open(sys.argv[1]) as f:
        nbformat.write(convert(f.read()), sys.argv[2])
