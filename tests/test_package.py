import ast
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import airl
from airl import _core


def test_public_api_imports():
    from airl import BicycleModel, Camera, Mppi, MppiConfig  # noqa: F401


def test_import_airl_does_not_import_torch():
    code = "import sys, airl; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_learning_names_load_lazily_with_torch():
    pytest.importorskip("torch")
    from airl.learning.costmap import CostmapExtractor

    assert airl.CostmapExtractor is CostmapExtractor
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        airl.nothing  # noqa: B018


def _stub_signatures():
    stub = Path(_core.__file__).with_name("_core.pyi")
    if not stub.exists():  # an editable install keeps it in the source tree
        stub = Path(__file__).parents[1] / "python" / "airl" / "_core.pyi"
    tree = ast.parse(stub.read_text())
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        for fn in (n for n in cls.body if isinstance(n, ast.FunctionDef)):
            is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list)
            args = fn.args
            names = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
            if args.kwarg:
                names.append("**" + args.kwarg.arg)
            yield cls.name, fn.name, is_property, [n for n in names if n != "self"]


def _real_names(obj):
    sig = inspect.signature(obj)
    return [("**" + p.name) if p.kind is p.VAR_KEYWORD else p.name for p in sig.parameters.values() if p.name != "self"]


@pytest.mark.parametrize("cls, name, is_property, names", list(_stub_signatures()))
def test_stub_matches_the_extension(cls, name, is_property, names):
    real_cls = getattr(_core, cls)
    if name == "__init__":
        assert _real_names(real_cls) == names
        return
    if name.startswith("__"):
        assert hasattr(real_cls, name)
        return
    real = inspect.getattr_static(real_cls, name)
    if is_property:
        assert not callable(getattr(real, "__call__", None)) or hasattr(real, "__get__")
        return
    assert _real_names(getattr(real_cls, name)) == names


def test_every_public_class_and_method_has_a_stub():
    stubbed = {(c, n) for c, n, _, _ in _stub_signatures()}
    for cls in ("Appearance", "BicycleModel", "Camera", "ImageCrashCost", "Mppi", "MppiConfig", "Renderer", "SpeedCost", "Track", "VehicleParams", "WorldMap", "WorldMapCost"):
        for name, member in vars(getattr(_core, cls)).items():
            if name.startswith("_"):
                continue
            assert (cls, name) in stubbed or name in _stub_attributes(cls), f"{cls}.{name} has no stub"


def _stub_attributes(cls_name):
    stub = Path(__file__).parents[1] / "python" / "airl" / "_core.pyi"
    tree = ast.parse(stub.read_text())
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls_name):
        return {n.target.id for n in cls.body if isinstance(n, ast.AnnAssign)}
    return set()


def test_py_typed_ships():
    assert (Path(airl.__file__).parent / "py.typed").exists()
