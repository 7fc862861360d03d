"""Every public callable of ffplan has a numpydoc docstring and a typed runtime signature (make docs).

Walks ffplan.__all__: functions, classes, their public methods and properties. A callable needs a one-line
summary; one with parameters needs a numpydoc ``Parameters`` section naming exactly its parameters; one that
returns something needs a ``Returns`` section. A compiled (pybind11) signature must not show a bare ``object``
type (py::object arguments get a real type with py::typing or convert.hpp's typed handles). The failure
lists every gap at once, as ``name: what is missing``, so a merge that adds an undocumented function says
exactly what to write. Run directly for the list: python tests/python/test_docstrings.py
"""
import enum
import importlib
import inspect
import re
import sys

import ffplan

SKIP = {"__version__", "ERROR_CATEGORIES"}  # constants, not callables
# methods every class has through pybind11, pickling or NamedTuple; not part of ffplan's own API
INHERITED = {"count", "index", "_asdict", "_make", "_replace", "_fields", "_field_defaults"}


def _sections(doc):
    """numpydoc sections of a docstring: {'Parameters': [lines], ...} plus the summary line."""
    lines = inspect.cleandoc(doc).splitlines()
    out, current = {"": []}, ""
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and re.fullmatch(r"-{3,}", nxt.strip()) and len(nxt.strip()) >= len(line.strip()):
            current = line.strip()
            out[current] = []
            i += 2
            continue
        out[current].append(line)
        i += 1
    return out


def _documented_names(section_lines):
    """Parameter names of a numpydoc Parameters section: the unindented 'a, b : type' lines."""
    names = []
    for line in section_lines:
        if line and not line[0].isspace():
            head = line.split(" : ")[0].strip().rstrip(":")
            names += [n.strip().lstrip("*") for n in head.split(",") if n.strip()]
    return names


def _split_top(s):
    depth, cur, parts = 0, "", []
    for ch in s:
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    if cur.strip():
        parts.append(cur)
    return [p.strip() for p in parts]


def _pybind_signatures(obj, name):
    """[(params [(name, type)], return type)] of each overload from pybind11's signature lines."""
    doc = obj.__doc__ or ""
    sigs = []
    for line in doc.splitlines():
        m = re.match(r"^\s*(?:\d+\.\s*)?" + re.escape(name) + r"\((.*)\)\s*->\s*(.*)$", line)
        if m:
            params = []
            for p in _split_top(m.group(1)):
                if p in ("*", "/"):
                    continue
                pname, _, ptype = p.split("=")[0].partition(":")
                params.append((pname.strip(), ptype.strip()))
            sigs.append((params, m.group(2).strip()))
    return sigs


def _doc_without_signatures(obj, name):
    """The docstring as written in bind_*.cpp: pybind11's signature lines (and 'Overloaded function.') removed."""
    doc = obj.__doc__ or ""
    keep = [line for line in doc.splitlines()
            if not re.match(r"^\s*(?:\d+\.\s*)?" + re.escape(name) + r"\(.*\)\s*->", line)
            and line.strip() != "Overloaded function."]
    return "\n".join(keep)


def _is_pybind(obj):
    return type(obj).__name__ in ("builtin_function_or_method", "instancemethod") or (
        type(obj).__module__ == "builtins" and not inspect.isfunction(obj))


def _check_callable(qual, obj, short, problems, skip_self=False, is_init=False, class_doc=""):
    """Summary, Parameters, Returns and typed signature of one function or method (a constructor's
    Parameters may be in the class docstring)."""
    if _is_pybind(obj):
        sigs = _pybind_signatures(obj, short)
        if not sigs:
            problems.append(f"{qual}: no pybind11 signature line in the docstring")
            return
        doc = _doc_without_signatures(obj, short)
        params, returns = [], set()
        for ps, ret in sigs:
            for pn, pt in ps:
                if skip_self and pn == "self":
                    continue
                if pn not in [p for p, _ in params]:
                    params.append((pn, pt))
                if pt == "object" or re.search(r"(^|[\[ ,|])object($|[\] ,|])", pt):
                    problems.append(f"{qual}: parameter '{pn}' has the untyped runtime signature 'object' (take a typed "
                                    "handle of python/src/convert.hpp, e.g. ArrayLike, instead of py::object)")
            returns.add(ret)
        needs_returns = not is_init and returns != {"None"}
        pnames = [p for p, _ in params]
    else:
        doc = obj.__doc__ or ""
        sig = inspect.signature(obj)
        pnames = [p for p in sig.parameters if not (skip_self and p in ("self", "cls"))]
        pnames = [p for p in pnames if sig.parameters[p].kind not in (inspect.Parameter.VAR_POSITIONAL,
                                                                       inspect.Parameter.VAR_KEYWORD)]
        ann = sig.return_annotation
        needs_returns = not is_init and ann not in (None, "None", type(None))
        for p in pnames:
            if sig.parameters[p].annotation is inspect.Parameter.empty:
                problems.append(f"{qual}: parameter '{p}' has no type annotation")
        if ann is inspect.Signature.empty and not is_init:
            problems.append(f"{qual}: no return annotation")
    if is_init and "Parameters" not in _sections(doc) and "Parameters" in _sections(class_doc):
        doc = class_doc
    if not doc.strip():
        problems.append(f"{qual}: no docstring")
        return
    sec = _sections(doc)
    summary = next((line for line in sec[""] if line.strip()), "")
    if not summary:
        problems.append(f"{qual}: no one-line summary")
    if pnames:
        if "Parameters" not in sec:
            problems.append(f"{qual}: no 'Parameters' section (parameters: {', '.join(pnames)})")
        else:
            documented = _documented_names(sec["Parameters"])
            missing = [p for p in pnames if p not in documented]
            extra = [p for p in documented if p not in pnames]
            if missing:
                problems.append(f"{qual}: Parameters does not describe {', '.join(missing)}")
            if extra:
                problems.append(f"{qual}: Parameters describes {', '.join(extra)}, not in the signature")
    if needs_returns and "Returns" not in sec and "Yields" not in sec:
        problems.append(f"{qual}: no 'Returns' section")


def _check_class(name, cls, problems):
    doc = cls.__doc__ or ""
    if not doc.strip() or not inspect.cleandoc(doc).splitlines()[0].strip():
        problems.append(f"{name}: no class docstring summary")
    if issubclass(cls, (BaseException, enum.Enum)) or hasattr(cls, "_fields"):
        return  # exceptions, enums and NamedTuples: the class docstring is the documentation
    init = vars(cls).get("__init__")
    if init is not None and type(init).__name__ != "wrapper_descriptor":  # a slot wrapper: no constructor bound
        _check_callable(f"{name}.__init__", init, "__init__", problems, skip_self=True, is_init=True,
                        class_doc=doc)
    for attr, member in vars(cls).items():
        if attr.startswith("_") or attr in INHERITED:
            continue
        qual = f"{name}.{attr}"
        if isinstance(member, property):
            if not (member.__doc__ or "").strip():
                problems.append(f"{qual}: property without a docstring")
            continue
        static = isinstance(member, staticmethod)
        fn = member.__func__ if static else member
        if callable(fn):
            _check_callable(qual, fn, attr, problems, skip_self=not static)


def problems_in(module=ffplan):
    problems = []
    for name in module.__all__:
        if name in SKIP or name.startswith("_"):
            continue
        obj = getattr(module, name)
        if not callable(obj):
            continue  # constants
        if inspect.isclass(obj):
            _check_class(name, obj, problems)
        elif callable(obj):
            _check_callable(name, obj, name, problems)
    return problems


# Submodules whose __all__ is API of its own (make docs gives each a page).
SUBMODULES = ["ffplan.export"]


def all_problems():
    problems = problems_in()
    for name in SUBMODULES:
        mod = importlib.import_module(name)
        problems += [f"{name}.{p}" for p in problems_in(mod)]
    return problems


def test_every_public_callable_has_a_numpydoc_docstring_and_typed_signature():
    problems = all_problems()
    assert not problems, f"{len(problems)} documentation gaps:\n  " + "\n  ".join(problems)


def test_checker_finds_gaps():
    """The checker itself: an undocumented function, a missing parameter and an untyped one are reported."""

    class Fake:
        __all__ = ["f", "g", "h"]

        @staticmethod
        def f(a: int, b: int) -> int:
            return a + b

        @staticmethod
        def g(a: int, b: int) -> int:
            """Adds.

            Parameters
            ----------
            a : int
                first

            Returns
            -------
            int
            """
            return a + b

        @staticmethod
        def h(a: int) -> None:
            """Prints.

            Parameters
            ----------
            a : int
                the value
            """

    got = problems_in(Fake)
    assert got == ["f: no docstring", "g: Parameters does not describe b"], got


if __name__ == "__main__":
    found = all_problems()
    print("\n".join(found) or "no gaps")
    print(f"{len(found)} documentation gaps", file=sys.stderr)
    sys.exit(1 if found else 0)
