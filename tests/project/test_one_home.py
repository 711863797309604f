"""A fact in one place: axis names, allocator names, fault modes and default gains are
spelled out only in their home modules.

Every module of ``co_sim`` and ``ftc_component`` is parsed, and every literal tuple,
list, set and dict (its keys) is checked: one holding two or more names of a fact
must be in that fact's home. The position components ``x``, ``y``, ``z`` alone are not
a fact here (they are also every 3-vector's fields in the Foxglove schemas), so the
axis vocabularies are recognised by their angle names.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest
from repo_paths import REPO

from ftc_component import axes, faults
from ftc_component.allocation import ALLOCATOR_NAMES
from ftc_component.axes import AXIS_NAMES, BODY_AXIS_NAMES
from ftc_component.controller import DEFAULT_WN
from ftc_component.faults import FAULT_MODES

ROOT = REPO
PACKAGES = ("co_sim", "ftc_component")

FACTS = {
    # name: (the values that recognise it, the modules allowed to spell them)
    "axis names": (
        {"roll", "pitch", "yaw", "phi", "theta", "psi"},
        {"ftc_component/axes.py"},
    ),
    "body axis names": ({"surge", "sway", "heave"}, {"ftc_component/axes.py"}),
    "allocator names": (
        set(ALLOCATOR_NAMES),
        # the registry, and the lazy-export table naming the method modules after them
        {"ftc_component/allocation/registry.py", "ftc_component/allocation/__init__.py"},
    ),
    "fault modes": (set(FAULT_MODES), {"ftc_component/faults.py"}),
}


VOCABULARY = {
    "ftc_component/axes.py": set(axes.__all__),
    "ftc_component/faults.py": set(faults.__all__),
}
"""The vocabulary's home modules and the names each defines (axes, pitch limit, fault modes)."""


def _modules():
    for package in PACKAGES:
        yield from sorted((ROOT / package).rglob("*.py"))


@functools.cache
def _parsed_tree(path: Path, mtime_ns: int) -> ast.Module:
    """The module at ``path`` parsed once per version (its mtime): every check walks
    every module, and parsing them all took about a second per check."""
    return ast.parse(path.read_text(encoding="utf-8"))


def _tree(path: Path) -> ast.Module:
    return _parsed_tree(path, path.stat().st_mtime_ns)


def _literal_strings(node: ast.AST) -> set | None:
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        elements = node.elts
    elif isinstance(node, ast.Dict):
        elements = [key for key in node.keys if key is not None]
    else:
        return None
    return {e.value for e in elements if isinstance(e, ast.Constant) and isinstance(e.value, str)}


def _spellings(values: set) -> list[str]:
    """``module:line`` of every literal collection holding two or more of ``values``."""
    found = []
    for path in _modules():
        for node in ast.walk(_tree(path)):
            strings = _literal_strings(node)
            if strings is not None and len(strings & values) >= 2:
                found.append(f"{path.relative_to(ROOT).as_posix()}:{node.lineno}")
    return found


@pytest.mark.parametrize("fact", sorted(FACTS))
def test_each_fact_is_spelled_only_in_its_home(fact):
    values, homes = FACTS[fact]
    outside = [where for where in _spellings(values) if where.split(":")[0] not in homes]
    assert outside == [], f"{fact} spelled outside {sorted(homes)}"


def test_the_scan_finds_the_homes_themselves():
    # the check sees what it looks for: each home's own definition is found
    for fact, (values, homes) in FACTS.items():
        found = {where.split(":")[0] for where in _spellings(values)}
        assert found & homes, fact
    assert set(AXIS_NAMES[3:]) <= FACTS["axis names"][0]
    assert set(BODY_AXIS_NAMES[:3]) == FACTS["body axis names"][0]


def test_a_copy_of_a_fact_would_be_caught(tmp_path, monkeypatch):
    copy = tmp_path / "co_sim" / "copy.py"
    copy.parent.mkdir()
    copy.write_text('AXES = ("x", "y", "z", "roll", "pitch", "yaw")\n', encoding="utf-8")
    monkeypatch.setitem(globals(), "ROOT", tmp_path)
    assert _spellings(FACTS["axis names"][0]) == ["co_sim/copy.py:1"]


def test_the_default_gains_are_defined_once():
    # a tuple literal equal to the default natural frequencies, anywhere but the controller
    target = tuple(float(v) for v in DEFAULT_WN)
    found = []
    for path in _modules():
        for node in ast.walk(_tree(path)):
            if isinstance(node, (ast.Tuple, ast.List)) and len(node.elts) == len(target):
                try:
                    values = tuple(float(ast.literal_eval(e)) for e in node.elts)
                except (ValueError, TypeError, SyntaxError):
                    continue
                if values == target:
                    found.append(path.relative_to(ROOT).as_posix())
    assert found == ["ftc_component/controller.py"]


def _defined_names(tree: ast.Module) -> dict[str, int]:
    """Names a module defines at its top level (assignments, functions; not imports), by line."""
    found = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            found[node.name] = node.lineno
        targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
        for target in targets:
            if isinstance(target, ast.Name):
                found[target.id] = node.lineno
    return found


def test_the_vocabulary_is_defined_only_in_its_home_modules():
    # N_DOF, AXIS_NAMES, PITCH_LIMIT_RAD, FAULT_MODES, ...: defined in axes.py or faults.py,
    # imported everywhere else
    names = set().union(*VOCABULARY.values())
    elsewhere = []
    for path in _modules():
        where = path.relative_to(ROOT).as_posix()
        defined_here = _defined_names(_tree(path))
        for name in sorted(names & set(defined_here) - VOCABULARY.get(where, set())):
            elsewhere.append(f"{where}:{defined_here[name]} {name}")
    assert elsewhere == []
    for where, defined in VOCABULARY.items():
        assert set(_defined_names(_tree(ROOT / where))) >= defined
