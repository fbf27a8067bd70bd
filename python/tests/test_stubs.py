"""The type stubs are the extension's: every name, parameter and default of
echelon/_echelon.pyi is the compiled module's, and the dicts it describes have the keys the
extension returns; the stubs ship in the wheel; every public name has a docstring."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path
from typing import Dict, List, Tuple

import echelon
import echelon.campaign
from echelon import _echelon

STUB = Path(echelon.__file__).with_name("_echelon.pyi")


def stub() -> ast.Module:
    return ast.parse(STUB.read_text())


def parameters(f: ast.FunctionDef) -> List[Tuple[str, str]]:
    """A stub function's parameters and their defaults as source text ('' for none)."""
    args = f.args.args
    defaults = [""] * (len(args) - len(f.args.defaults)) + [
        ast.unparse(d) for d in f.args.defaults
    ]
    return [(a.arg, d) for a, d in zip(args, defaults) if a.arg not in ("self", "cls")]


def runtime_parameters(obj) -> List[Tuple[str, str]]:
    out = []
    for p in inspect.signature(obj).parameters.values():
        if p.name in ("self", "cls"):
            continue
        out.append((p.name, "" if p.default is inspect.Parameter.empty else repr(p.default)))
    return out


def typed_dicts(module: ast.Module) -> Dict[str, List[str]]:
    return {
        c.name: [s.target.id for s in c.body if isinstance(s, ast.AnnAssign)]
        for c in module.body
        if isinstance(c, ast.ClassDef) and any(ast.unparse(b) == "TypedDict" for b in c.bases)
    }


def test_the_stubs_ship_in_the_wheel() -> None:
    assert "site-packages" in str(STUB) and STUB.is_file()
    assert STUB.with_name("py.typed").is_file()


def test_every_name_and_parameter_of_the_stubs_is_the_extensions() -> None:
    module = stub()
    public = {n for n in dir(_echelon) if not n.startswith("_")}
    described = set()
    for node in module.body:
        if isinstance(node, ast.FunctionDef):
            described.add(node.name)
            assert parameters(node) == runtime_parameters(getattr(_echelon, node.name)), node.name
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            described.add(node.name)
            cls = getattr(_echelon, node.name)
            members = set()
            for item in node.body:
                if not isinstance(item, ast.FunctionDef):
                    continue
                if item.name == "__new__":
                    assert parameters(item) == runtime_parameters(cls), node.name
                    continue
                members.add(item.name)
                attr = inspect.getattr_static(cls, item.name)
                is_property = any(ast.unparse(d) == "property" for d in item.decorator_list)
                if is_property:
                    assert inspect.isgetsetdescriptor(attr), f"{node.name}.{item.name}"
                else:
                    assert parameters(item) == runtime_parameters(getattr(cls, item.name)), (
                        f"{node.name}.{item.name}"
                    )
            runtime = {n for n in vars(cls) if not n.startswith("_")}
            assert members == runtime, node.name
    assert described == public


def test_the_dicts_the_stubs_describe_have_the_extensions_keys(tmp_path: Path) -> None:
    shapes = typed_dicts(stub())
    out = _echelon.run(None, None, {"time.horizon": 0.1})
    assert shapes["_Run"] == list(out)
    spec = """
name = "stubs"
seed = 1
[base]
set = ["time.horizon=0.1"]
[[axes]]
key = "trigger.yaw.gamma"
values = [0.5]
"""
    campaign = _echelon.Campaign(spec, tmp_path / "c")
    portable = campaign.portable()
    assert shapes["_Portable"] == list(portable)
    flown = _echelon.CampaignPlan(portable).fly([0])
    assert shapes["_FlownRun"] == list(flown[0])
    assert shapes["_Counts"] == list(campaign.run_local(1))


def test_the_exception_attributes_are_set() -> None:
    module = stub()
    (error,) = [c for c in module.body if isinstance(c, ast.ClassDef) and c.name == "ScenarioError"]
    attributes = [s.target.id for s in error.body if isinstance(s, ast.AnnAssign)]
    try:
        echelon.run({"time": {"h": -1.0}})
    except echelon.ScenarioError as e:
        for name in attributes:
            assert hasattr(e, name), name
    else:
        raise AssertionError("a negative step was accepted")


def test_every_public_name_has_a_docstring() -> None:
    for module in (echelon, echelon.campaign):
        for name in module.__all__:
            if name.startswith("__") or name in ("Scenario", "Settings", "Spec"):
                continue  # a version string and type aliases carry no docstring of their own
            obj = getattr(module, name)
            assert inspect.getdoc(obj), f"{module.__name__}.{name}"
            for member, value in vars(obj).items() if inspect.isclass(obj) else ():
                if not member.startswith("_") and callable(value):
                    assert inspect.getdoc(value), f"{module.__name__}.{name}.{member}"
