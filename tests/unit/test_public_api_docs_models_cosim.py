"""The public API documents itself (issue 9), for the two packages `test_public_api_docs` leaves out:
the generic master `navloop.cosim` and the physics cores `navloop_models`.  The rules are the same
ones, applied by the same checker (imported, not copied): `__all__` on every public module, and a
numpydoc docstring on every exported function, class and public method, with ``Parameters``
(``Attributes`` for a class), ``Returns``/``Yields`` and ``Raises`` sections where they apply.
"""
from __future__ import annotations

import importlib
import pkgutil

import pytest
from test_public_api_docs import _module_problems

PACKAGES = ("navloop.cosim", "navloop_models")


def _public_modules() -> list[str]:
    names = []
    for package in PACKAGES:
        names.append(package)
        pkg = importlib.import_module(package)
        for info in pkgutil.iter_modules(pkg.__path__, package + "."):
            if not info.name.rsplit(".", 1)[1].startswith("_"):
                names.append(info.name)
    return sorted(names)


def test_both_packages_have_modules_to_check():
    """An empty parametrisation would pass silently: each package contributes modules of its own."""
    names = _public_modules()
    for package in PACKAGES:
        assert sum(n.startswith(package + ".") for n in names) >= 5, package


@pytest.mark.parametrize("name", _public_modules())
def test_public_module_has_all_and_numpydoc_sections(name):
    problems = _module_problems(name)
    assert not problems, "\n".join(problems)
