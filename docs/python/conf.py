# Sphinx configuration of ffplan's Python API reference (make docs). It documents the ffplan that is
# installed in the interpreter running Sphinx (make docs: the wheel from make dist, in a docs venv), and
# renders the repository's derivation pages (docs/*.md, docs/derivations) and the README's equation table,
# read from FFPLAN_REPO (packaging/docs.sh sets it) when this file is loaded.
import inspect
import os
import re

import ffplan

project = "ffplan"
author = "ffplan developers"
copyright = "2026, ffplan developers"
release = version = ffplan.__version__

extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "numpydoc", "myst_parser"]
numpydoc_show_class_members = False  # the class template lists the members itself
numpydoc_class_members_toctree = False
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_heading_anchors = 3  # the pages link to each other's sections (#anchors)
autosummary_generate = True
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True}
nitpicky = True  # every cross-reference must resolve (make docs counts the warnings)
nitpick_ignore_regex = [
    ("py:class", r"numpy(\..*)?"),
    ("py:class", r"(enum|typing|datetime|collections\.abc)\..*"),  # the standard library (no intersphinx: offline)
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
    lines += ["Modules", "-------", "", ".. toctree::", "   :maxdepth: 1", ""] + [f"   {m}" for m in MODULES] + [""]
    _write_if_changed(os.path.join(srcdir, "api.rst"), "\n".join(lines))
    for m in MODULES:  # one page per submodule, its __all__ documented in place
        _write_if_changed(os.path.join(srcdir, m + ".rst"), "\n".join([m, "=" * len(m), "", f".. automodule:: {m}",
                                                                       "   :members:", ""]))


# Submodules with an API of their own (beside the names of ffplan itself).
MODULES = ["ffplan.export"]
# The derivation pages of the repository (docs/), in the order of the toctree, and the README section.
PAGES = ["theory", "general_mount", "limits", "maneuver", "flight"]
README_SECTION = "## Equations and the functions that implement them"


def _local_links(text, repo_dir):
    """Links of a repository page to other files: to a page of this site when it is one, else the path as
    code (the file is in the repository, not on this site)."""
    def fix(m):
        label, target, anchor = m.group(1), m.group(2), m.group(3) or ""
        if re.match(r"^[a-z]+:", target) or not target:
            return m.group(0)
        path = os.path.normpath(os.path.join(repo_dir, target))
        stem = os.path.splitext(os.path.basename(path))[0]
        if path.endswith(".md") and os.path.dirname(path).endswith("docs") and stem in PAGES:
            return f"[{label}]({stem}.md{anchor})"
        rel = os.path.relpath(path, _REPO)
        return label if label.strip("`") == rel else f"{label} (`{rel}`)"
    return re.sub(r"\[([^\]]+)\]\(([^)#\s]*)(#[^)\s]*)?\)", fix, text)


def _python_column_links(text):
    """The table's last column (Python) links each `name` of ffplan to its API page."""
    def link(m):
        obj = ffplan
        for part in m.group(1).split("."):
            obj = getattr(obj, part, None)
            if obj is None:
                return m.group(0)
        return f"{{py:obj}}`{m.group(1)} <ffplan.{m.group(1)}>`"
    out = []
    for line in text.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            head, sep, last = line.rstrip().rstrip("|").rpartition("|")
            line = head + sep + re.sub(r"`([A-Za-z_][\w.]*)`", link, last) + "|"
        out.append(line)
    return "\n".join(out) + "\n"


def _write_if_changed(path, text):
    if not os.path.exists(path) or open(path).read() != text:
        with open(path, "w") as f:
            f.write(text)


def _write_pages(srcdir):
    """theory.md ... flight.md from docs/, equations.md from the README, derivations.md (the scripts)."""
    docs = os.path.join(_REPO, "docs")
    for name in PAGES:
        with open(os.path.join(docs, name + ".md")) as f:
            _write_if_changed(os.path.join(srcdir, name + ".md"), _local_links(f.read(), docs))
    with open(os.path.join(_REPO, "README.md")) as f:
        readme = f.read()
    start = readme.index(README_SECTION)
    end = readme.find("\n## ", start + len(README_SECTION))
    section = readme[start:end if end >= 0 else None].replace(README_SECTION, "# Equations and the functions "
                                                              "that implement them", 1)
    _write_if_changed(os.path.join(srcdir, "equations.md"), _python_column_links(_local_links(section, _REPO)))
    lines = ["# Derivation checks", "",
             "Standalone scripts in `docs/derivations/` that check the derivations of these pages "
             "symbolically and numerically, independently of the library.", ""]
    for script in sorted(os.listdir(os.path.join(docs, "derivations"))):
        if script.endswith(".py"):
            with open(os.path.join(docs, "derivations", script)) as f:
                code = f.read()
            lines += [f"## {script}", "", f"Run: `python3 docs/derivations/{script}`", "", "```python", code.rstrip(),
                      "```", ""]
    _write_if_changed(os.path.join(srcdir, "derivations.md"), "\n".join(lines))


def _public_names(app, what, name, obj, options, signature, return_annotation):
    """pybind11 writes the classes of signatures as ffplan._core.X; the pages document them as ffplan.X."""
    fix = (lambda s: s.replace("ffplan._core.", "ffplan.") if s else s)
    return fix(signature), fix(return_annotation)


def _no_pybind_base(app, name, obj, options, bases):
    """Bound classes derive from pybind11's pybind11_object, which is no part of ffplan's API."""
    bases[:] = [b for b in bases if getattr(b, "__name__", "") != "pybind11_object"]


def _escape_bars(app, what, name, obj, options, lines):
    """The docstrings are written for help(): |h| there is an absolute value, not a reST substitution."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
    app.connect("autodoc-process-signature", _public_names)
    app.connect("autodoc-process-bases", _no_pybind_base)


_REPO = os.path.abspath(os.environ.get("FFPLAN_REPO", os.path.join(os.path.dirname(__file__), "..", "..")))
_write_api_page(os.path.dirname(os.path.abspath(__file__)))
_write_pages(os.path.dirname(os.path.abspath(__file__)))
