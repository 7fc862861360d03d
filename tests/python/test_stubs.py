"""The shipped type stubs (_core.pyi) match the compiled module, and the docs cite the paper."""
import ast
import inspect
import re
from pathlib import Path

import pytest

import ffplan
from ffplan import _core

STUB = Path(_core.__file__).with_name("_core.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def public(names):
    return {n for n in names if not n.startswith("_") or n == "__version__"}


def stub_defs(body):
    out = {}
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out[t.id] = node
    return out


def runtime_params(func):
    """Parameter names from pybind11's signature line: name(a: T, b: T = x) -> R."""
    doc = (func.__doc__ or "").strip().splitlines()[0]
    m = re.match(r"^\w+\((.*)\)\s*->", doc)
    assert m, f"no signature in docstring of {func}: {doc!r}"
    inner, depth, cur, parts = m.group(1), 0, "", []
    for ch in inner:
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    if cur.strip():
        parts.append(cur)
    names = [p.split(":")[0].split("=")[0].strip() for p in parts]
    return [n for n in names if n != "*"]  # pybind11 shows keyword-only markers as '*'; the stub's AST has none


def stub_params(node):
    return [a.arg for a in node.args.posonlyargs + node.args.args + node.args.kwonlyargs]


def test_stub_exists_with_py_typed():
    assert STUB.is_file() and STUB.with_name("py.typed").is_file()


def test_module_names_match_the_stub():
    stub = public(stub_defs(stub_tree().body))
    runtime = public(n for n in dir(_core) if not inspect.ismodule(getattr(_core, n)))
    assert runtime - stub == set(), "in the module but not in the stub"
    assert stub - runtime == set(), "in the stub but not in the module"
    assert set(ffplan.__all__) == runtime | PYTHON_ONLY


# Re-exported from pure-Python modules (ffplan.analysis), not from _core.
PYTHON_ONLY = {"SensitivityRecord", "sensitivity"}


def test_function_signatures_match():
    defs = stub_defs(stub_tree().body)
    for name, node in defs.items():
        if isinstance(node, ast.FunctionDef):
            assert runtime_params(getattr(_core, name)) == stub_params(node), name


def test_class_members_match():
    defs = stub_defs(stub_tree().body)
    for name, node in defs.items():
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(_core, name)
        members = stub_defs(node.body)
        if name == "ErrorCode":
            assert [c.name for c in cls] == [n for n in members]
            continue
        if issubclass(cls, BaseException):
            assert set(members) <= {"code", "category", "field", "index"}
            continue
        dunder_ok = {"__init__", "__getitem__", "__contains__", "__iter__", "__len__"}
        stub_names = {n for n in members if not n.startswith("_") or n in dunder_ok}
        rt_names = {n for n in vars(cls) if not n.startswith("_")}
        rt_names |= {n for n in dunder_ok if n in vars(cls) and n != "__init__"}
        if "__init__" in stub_names:
            rt_names.add("__init__")
        assert rt_names == stub_names, name
        for m, mnode in members.items():
            obj = vars(cls).get(m)
            if isinstance(mnode, ast.FunctionDef) and not any(
                isinstance(d, ast.Name) and d.id == "property" for d in mnode.decorator_list
            ):
                if m == "__init__":
                    obj = cls.__init__
                fn = obj.__func__ if isinstance(obj, staticmethod) else obj
                got = runtime_params(fn)
                want = stub_params(mnode)
                if got and got[0] == "self":
                    got = got[1:]
                if want and want[0] == "self":
                    want = want[1:]
                assert got == want, f"{name}.{m}"
            elif isinstance(mnode, ast.FunctionDef):
                assert isinstance(obj, property), f"{name}.{m} should be a property"


@pytest.mark.parametrize(
    "name,eq",
    [
        ("pfaffian", "Eq. 6"),
        ("angular_momentum", "Eq. 4"),
        ("d_terms", "Eq. A1"),
        ("reduced_inertia", "Eq. A2"),
        ("coriolis", "Eq. 1"),
        ("joint_torques", "Eq. 1"),
        ("spacecraft_rate", "Eqs. 2-3"),
        ("cm_coefficients", "Eq. 22"),
        ("transform_forward", "Eq. 25"),
        ("transform_inverse", "Eq. 26"),
        ("transform_forward", "Eq. 19"),  # r0 > 0: the corrected Eq. 19
        ("transform_inverse", "Eq. 19"),
        ("plan", "Eq. 19"),
        ("plan", "Eq. 28"),
        ("verify_attitude", "Eq. 3"),
        ("affine_h", "Eq. 31"),
        ("b4_interval", "Eq. 31"),
        ("reachable_attitudes", "Eq. 31"),
        ("max_margin_b4", "Eq. 28"),
        ("max_margin_shape", "Eq. 28"),
        ("simulate", "Eq. 1"),
        ("sensitivity", "Eq. 1"),
    ],
)
def test_docstrings_cite_the_paper(name, eq):
    doc = getattr(ffplan, name).__doc__
    assert eq in doc.replace("Eqs. 5, 6", "Eq. 6"), f"{name}: {doc}"
