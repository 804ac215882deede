"""Meta-tests that keep the documentation honest: doctests run, public names are documented."""

import doctest
import importlib
import inspect
import pkgutil

import pytest

import intervalsysid

MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(intervalsysid.__path__, prefix="intervalsysid.")
    if m.name != "intervalsysid.__main__"
)


@pytest.mark.parametrize("name", MODULES)
def test_doctests_pass(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} doctest(s) failed in {name}"


@pytest.mark.parametrize("name", MODULES)
def test_public_names_are_listed_and_documented(name):
    module = importlib.import_module(name)
    assert module.__doc__, f"{name} has no module docstring"
    public = getattr(module, "__all__", None)
    assert public is not None, f"{name} has no __all__"
    for attr in public:
        obj = getattr(module, attr)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            assert inspect.getdoc(obj), f"{name}.{attr} has no docstring"


PUBLIC_MODULES = [m for m in MODULES if not any(p.startswith("_") for p in m.split(".")[1:])]


@pytest.mark.parametrize("name", PUBLIC_MODULES)
def test_every_public_function_has_an_example(name):
    """Every function a module exports shows how it is called (doctests run above)."""
    module = importlib.import_module(name)
    missing = [
        attr
        for attr in getattr(module, "__all__", [])
        if inspect.isfunction(obj := getattr(module, attr))
        and obj.__module__ == name
        and ">>>" not in (inspect.getdoc(obj) or "")
    ]
    assert not missing, f"{name}: public functions without an example: {missing}"


def test_the_flat_api_is_listed_documented_and_loads():
    for attr in intervalsysid.__all__:
        obj = getattr(intervalsysid, attr)
        if inspect.isfunction(obj):
            assert ">>>" in (inspect.getdoc(obj) or ""), f"intervalsysid.{attr} has no example"
        elif inspect.isclass(obj):
            assert inspect.getdoc(obj), f"intervalsysid.{attr} has no docstring"
