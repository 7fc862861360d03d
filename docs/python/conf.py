# Sphinx configuration of ffplan's Python API reference (make docs). It documents the ffplan that is
# installed in the interpreter running Sphinx (make docs: the wheel from make dist, in a docs venv).
import inspect
import os

import ffplan

project = "ffplan"
author = "ffplan developers"
copyright = "2026, ffplan developers"
release = version = ffplan.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.napoleon"]
autosummary_generate = True
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True}
napoleon_numpy_docstring = True
napoleon_google_docstring = False
nitpicky = True  # every cross-reference must resolve (make docs counts the warnings)
nitpick_ignore_regex = [
    ("py:class", r"numpy(\..*)?"),
    ("py:class", r"pybind11_builtins\.pybind11_object"),  # the base class of every bound class
    ("py:class", r"enum\..*"),  # the standard library (no intersphinx: the docs build is offline)
]
html_theme = "alabaster"
html_title = f"ffplan {release} Python API"
exclude_patterns = ["_build"]
templates_path = ["_templates"]  # class pages: autodoc of the class itself, no table of inherited members


def _write_api_page(srcdir):
    """api.rst: one autosummary entry (and page) per public name of ffplan, functions then classes.
    Written when this file is read, before autosummary generates the pages."""
    names = [n for n in ffplan.__all__ if not n.startswith("_")]
    classes = [n for n in names if inspect.isclass(getattr(ffplan, n))]
    functions = [n for n in names if n not in classes]
    lines = ["API", "===", "", ".. currentmodule:: ffplan", ""]
    for title, group in (("Functions", functions), ("Classes", classes)):
        lines += [title, "-" * len(title), "", ".. autosummary::", "   :toctree: generated"]
        lines += ["   :template: class.rst", ""] if title == "Classes" else [""]
        lines += [f"   {n}" for n in group] + [""]
    path = os.path.join(srcdir, "api.rst")
    text = "\n".join(lines)
    if not os.path.exists(path) or open(path).read() != text:
        with open(path, "w") as f:
            f.write(text)


def _escape_bars(app, what, name, obj, options, lines):
    """The docstrings are written for help(): |h| there is an absolute value, not a reST substitution."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)


_write_api_page(os.path.dirname(os.path.abspath(__file__)))
