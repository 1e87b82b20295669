"""The compiled module is what its stub says: `_core.pyi` against `_core` at
runtime (classes, methods, their parameters, read-only attributes, docstrings),
and every exception exported from `thermocontact`."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest

import thermocontact
from thermocontact import _core

STUB = Path(thermocontact.__file__).with_name("_core.pyi")


def stub_tree() -> ast.Module:
    return ast.parse(STUB.read_text())


def stub_classes() -> dict[str, ast.ClassDef]:
    return {n.name: n for n in stub_tree().body if isinstance(n, ast.ClassDef)}


def is_property(f: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Name) and d.id == "property" for d in f.decorator_list)


def params(f: ast.FunctionDef) -> list[str]:
    a = f.args
    names = [x.arg for x in a.posonlyargs + a.args] + [x.arg for x in a.kwonlyargs]
    return [n for n in names if n != "self"]


def runtime_params(obj) -> list[str]:
    sig = inspect.signature(obj)
    return [p for p in sig.parameters if p != "self"]


def test_exceptions_are_declared_once_and_exported_everywhere():
    stub_exc = [n for n, c in stub_classes().items()
                if any(isinstance(b, ast.Name) and (b.id.endswith("Error") or b.id == "Exception")
                       for b in c.bases)]
    assert sorted(stub_exc) == sorted(_core.EXCEPTIONS)
    for name in _core.EXCEPTIONS:
        cls = getattr(_core, name)
        assert issubclass(cls, Exception) and cls.__doc__, name
        assert getattr(thermocontact, name) is cls, f"thermocontact.{name}"
        assert name in thermocontact.__all__, name
    assert all(issubclass(getattr(_core, n), _core.ThermocontactError) for n in _core.EXCEPTIONS)


def test_every_class_and_method_of_the_stub_exists_with_its_parameters():
    for name, node in stub_classes().items():
        if name in _core.EXCEPTIONS:
            continue
        cls = getattr(_core, name)
        assert cls.__doc__, f"{name} has no runtime docstring"
        for f in node.body:
            if not isinstance(f, ast.FunctionDef):
                continue
            attr = getattr(cls, f.name, None)
            assert attr is not None, f"{name}.{f.name} declared but missing"
            if is_property(f):
                continue
            target = cls if f.name == "__init__" else attr
            assert runtime_params(target) == params(f), f"{name}.{f.name}: {runtime_params(target)} vs {params(f)}"
            if f.name != "__init__":
                assert attr.__doc__, f"{name}.{f.name} has no runtime docstring"


def test_public_runtime_names_are_in_the_stub():
    classes = stub_classes()
    top = {n.name for n in stub_tree().body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    top |= {t.id for n in stub_tree().body if isinstance(n, ast.AnnAssign) for t in [n.target]
            if isinstance(t, ast.Name)}
    public = {n for n in dir(_core) if not n.startswith("_")}
    assert public <= top | {"__version__"}, public - top
    for name in ("Mesh", "Material", "Body", "Problem"):
        declared = {f.name for f in classes[name].body if isinstance(f, ast.FunctionDef)}
        runtime = {n for n in dir(getattr(_core, name)) if not n.startswith("_")}
        assert runtime <= declared, f"{name}: undeclared {runtime - declared}"


@pytest.mark.parametrize("cls,make", [
    ("Material", lambda: _core.Material(206e3, 0.3, 0.052, 1.7e-5)),
    ("Mesh", lambda: _core.Mesh.rectangle(0, 1, 0, 1, 2, 2)),
])
def test_stub_properties_are_read_only_at_runtime(cls, make):
    obj = make()
    props = [f.name for f in stub_classes()[cls].body if isinstance(f, ast.FunctionDef) and is_property(f)]
    assert props
    for p in props:
        getattr(obj, p)
        with pytest.raises(AttributeError):
            setattr(obj, p, getattr(obj, p))


def test_help_shows_the_docstrings():
    text = _core.Problem.solve.__doc__
    assert "friction coefficient" in text and "verify_tol" in text
    assert "quadrilaterals" in (_core.Mesh.__doc__ or "")
