import ast
import re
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
    from airl.learning.costmap import CostmapExtractor

    assert airl.CostmapExtractor is CostmapExtractor
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        airl.nothing  # noqa: B018


def _stub_tree():
    stub = Path(_core.__file__).with_name("_core.pyi")
    if not stub.exists():  # an editable install keeps it in the source tree
        stub = Path(__file__).parents[1] / "python" / "airl" / "_core.pyi"
    return ast.parse(stub.read_text())


def _stub_signatures():
    """(class, method, is_property, parameter names) of the generated stub (``.ci/stubs``);
    CI regenerates the file and fails on a difference, this checks it against the build."""
    for cls in (n for n in _stub_tree().body if isinstance(n, ast.ClassDef)):
        for fn in (n for n in cls.body if isinstance(n, ast.FunctionDef)):
            decorators = [d.id if isinstance(d, ast.Name) else getattr(d, "attr", "") for d in fn.decorator_list]
            if "setter" in decorators:
                continue
            args = fn.args
            names = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
            if args.kwarg:
                names.append("**" + args.kwarg.arg)
            yield cls.name, fn.name, "property" in decorators, [n for n in names if n not in ("self", "cls")]


def _real_names(obj):
    sig = inspect.signature(obj)
    return [("**" + p.name) if p.kind is p.VAR_KEYWORD else p.name for p in sig.parameters.values() if p.name != "self"]


@pytest.mark.parametrize("cls, name, is_property, names", list(_stub_signatures()))
def test_stub_matches_the_extension(cls, name, is_property, names):
    real_cls = getattr(_core, cls)
    if name == "__new__":
        assert _real_names(real_cls) == names
        return
    if name.startswith("__"):
        assert hasattr(real_cls, name)
        return
    real = inspect.getattr_static(real_cls, name)
    if is_property:
        # A property of the stub is an attribute of the class, not a method.
        assert inspect.isdatadescriptor(real) and not callable(real), f"{cls}.{name} is not a property"
        return
    assert callable(getattr(real_cls, name)) and not inspect.isdatadescriptor(real), f"{cls}.{name} is not a method"
    assert _real_names(getattr(real_cls, name)) == names


def test_every_public_name_has_a_stub():
    tree = _stub_tree()
    stubbed = {(c, n) for c, n, _, _ in _stub_signatures()}
    attributes = {c.name: {n.target.id for n in c.body if isinstance(n, ast.AnnAssign)} for c in tree.body if isinstance(c, ast.ClassDef)}
    classes = [name for name in dir(_core) if isinstance(getattr(_core, name), type)]
    assert sorted(classes) == sorted(attributes), "a class of _core without a stub, or the other way round"
    for cls in classes:
        for name in vars(getattr(_core, cls)):
            if not name.startswith("_"):
                assert (cls, name) in stubbed or name in attributes[cls], f"{cls}.{name} has no stub"
    constants = {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign)}
    assert constants == {"DT", "IMAGE_HEIGHT", "IMAGE_WIDTH", "__version__"}
    assert (airl.DT, airl.IMAGE_WIDTH, airl.IMAGE_HEIGHT) == (0.02, 160, 128)


def test_py_typed_ships():
    assert (Path(airl.__file__).parent / "py.typed").exists()


def _wheel_rule():
    import importlib.util

    spec = importlib.util.spec_from_file_location("wheel_contents", Path(__file__).parents[1] / ".ci" / "wheel_contents.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.offending


def test_the_wheel_holds_the_library_alone():
    """What maturin packs (python/airl, the tracked files) passes .ci/wheel_contents.py's rule,
    which CI runs on the built wheel too: no figure registry, experiment script or record."""
    offending = _wheel_rule()
    repo = Path(__file__).parents[1]
    # Tracked or not, a file git does not ignore is packed (maturin reads .gitignore too).
    listed = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "python/airl"],
                            cwd=repo, capture_output=True, text=True)
    if listed.returncode != 0:
        pytest.skip("not a git checkout")
    names = [n.removeprefix("python/") for n in listed.stdout.split() if (repo / n).is_file()]
    assert "airl/__init__.py" in names and "airl/weights/pan-cpu-A.safetensors" in names
    assert offending(names) == []
    # The rule refuses the research, so the test above can fail.
    research = ["airl/reproduce.py", "research/figures.toml", "airl/notes.md", "benches/planner_tuning.py", "airl/weights/x.pt"]
    assert len(offending(research)) == len(research)
    assert offending(["airl/_core.cpython-311-x86_64-linux-gnu.so", "airl-0.1.0.dist-info/RECORD"]) == []


def _import_graph():
    """Every airl module's imports of other airl modules, lazy (function-level) ones included."""
    root = Path(__file__).parents[1] / "python" / "airl"
    mods = {}
    for f in root.rglob("*.py"):
        parts = f.relative_to(root.parent).with_suffix("").parts
        mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    graph = {m: set() for m in mods}
    for m, f in mods.items():
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("airl"):
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            graph[m] |= {t for t in targets if t in mods and t != m}
    return graph


def test_no_import_circles_and_the_layers_point_down():
    graph = _import_graph()
    # `airl` itself is the facade that loads the learning names lazily (`airl.CostmapExtractor`):
    # its arrows down are not followed back up.
    graph["airl"] = set()

    def reaches(a, b, seen=None):
        seen = seen if seen is not None else set()
        return any(n == b or (n not in seen and not seen.add(n) and reaches(n, b, seen)) for n in graph[a])

    circles = sorted(m for m in graph if reaches(m, m))
    assert not circles, f"modules on an import circle: {circles}"
    below = {"airl.sim": ("airl.control", "airl.learning", "airl.evaluation", "airl.data"),
             "airl.learning": ("airl.control", "airl.evaluation"),
             "airl.settings": ("airl.control", "airl.learning", "airl.evaluation", "airl.sim", "airl.data"),
             "airl.evaluation.report": ("airl.evaluation.experiment",),
             "airl.learning.checkpoint": ("airl.learning.pretrained",)}
    for low, highs in below.items():
        for m in (m for m in graph if m == low or m.startswith(low + ".")):
            up = sorted(t for t in graph[m] if t.startswith(highs))
            assert not up, f"{m} imports {up}, a layer above it"


def test_the_rust_core_modules_point_down():
    rust = Path(__file__).parents[1] / "rust"
    uses = lambda path: {line.split("::")[1] for line in path.read_text().splitlines() if line.startswith("use crate::")}
    assert "dynamics" not in uses(rust / "simd.rs")  # the lanes live in simd.rs
    for f in (rust / "world").glob("*.rs"):
        assert not uses(f) & {"mppi", "python"}, f"{f.name} reaches up into {uses(f) & {'mppi', 'python'}}"
    for f in [p for p in rust.rglob("*.rs") if "python" not in p.parts]:
        code = "\n".join(line for line in f.read_text().splitlines() if not line.lstrip().startswith("//"))
        assert "pyo3" not in code, f"{f} knows pyo3"


@pytest.mark.research
def test_every_frozen_setting_names_the_record_that_chose_it():
    import re

    from airl import settings

    repo = Path(__file__).parents[1]
    table = (repo / "docs/results/README.md").read_text()
    provenance = dict(re.findall(r"^\| `([A-Z_]+)` \| (.+) \|$", table, flags=re.M))
    frozen = {n for n in vars(settings) if n.isupper() and not n.startswith("_")}  # _X: helpers
    assert frozen == set(provenance), "a frozen setting without its row in docs/results/README.md, or the other way round"
    for name, record in provenance.items():
        for path in re.findall(r"(?:docs|benches|research)/[\w./]+\.(?:md|csv|py)", record):
            assert (repo / path).exists(), f"{name}: {path} is not committed"


def test_one_place_for_dt_image_size_and_label_codes():
    """No Python module restates the control period, the image size or the label codes."""
    root = Path(__file__).parents[1] / "python" / "airl"
    for f in root.rglob("*.py"):
        text = f.read_text()
        code = "\n".join(line.split("#")[0] for line in text.splitlines())
        assert not re.search(r"[/*]\s*0\.02\b|\b(dt|DT|\w*delay)\b[^\n=]*=\s*0\.02\b", code), f"{f.name} restates dt = 0.02"
        assert not re.search(r"\b128,\s*160\b|\b160,\s*128\b|=\s*(128|160)\b", code), f"{f.name} restates the image size"
    from airl import Renderer
    from airl.sim import labels

    assert (labels.DRIVABLE, labels.BORDER, labels.OFF_TRACK, labels.SKY) == (Renderer.DRIVABLE, Renderer.BORDER, Renderer.OFF_TRACK, Renderer.SKY)


REPO = Path(__file__).parents[1]


def _rust_modules(root: Path, crate: str) -> dict[str, str]:
    """Module path ('world::track') -> its source without the test modules, for one crate."""
    out = {}
    for f in root.rglob("*.rs"):
        rel = f.relative_to(root).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] in ("lib", "mod"):
            parts = parts[:-1]
        if "tests" in parts:
            continue  # test code (rust/tests/, an integration test), which may reach anywhere
        text = f.read_text()
        cut = re.search(r"^#\[cfg\(test\)\]\s*\n\s*mod tests", text, flags=re.M)
        out["::".join([crate, *parts])] = text[: cut.start()] if cut else text
    return out


def _rust_imports(modules: dict[str, str], crate: str) -> dict[str, set[str]]:
    """Which module refers to which (``crate::``, ``super::`` and child paths), each path
    resolved to the longest module it names; a module's references to its own descendants
    (``mod`` and re-exports) and to its ancestors are left out: those are not circles between
    files."""
    edges: dict[str, set[str]] = {m: set() for m in modules}
    for m, text in modules.items():
        for path in re.findall(r"\b((?:crate|super|self)(?:::\w+)+)", text):
            parts = path.split("::")
            here = m.split("::")
            base = [crate] if parts[0] == "crate" else here
            rest = parts[1:]
            while parts and parts[0] in ("super", "self"):
                base = base[:-1] if parts[0] == "super" else base
                parts = parts[1:]
                rest = parts
            target = base + rest
            while target and "::".join(target) not in modules:
                target = target[:-1]
            t = "::".join(target)
            if not t or t == m or t.startswith(m + "::") or m.startswith(t + "::"):
                continue
            edges[m].add(t)
    return edges


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    found, state, stack = [], {}, []

    def visit(n: str) -> None:
        state[n] = 1
        stack.append(n)
        for t in sorted(edges.get(n, ())):
            if state.get(t) == 1:
                found.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t)
        stack.pop()
        state[n] = 2

    for n in sorted(edges):
        if n not in state:
            visit(n)
    return found


def test_the_rust_modules_import_one_another_without_circles():
    core = _rust_modules(REPO / "rust", "airl")
    core = {k: v for k, v in core.items() if not k.startswith("airl::python")}
    assert "airl::world::presets" in core and "airl::world::track" in core
    edges = _rust_imports(core, "airl")
    # The preset table sits above the geometry and the look: neither reads it.
    assert "airl::world::presets" not in edges["airl::world::track"] | edges["airl::world::appearance"]
    assert not _cycles(edges), _cycles(edges)
    bindings = _rust_modules(REPO / "rust" / "python", "_core")
    assert not _cycles(_rust_imports(bindings, "_core"))


def test_the_cycle_finder_finds_a_circle():
    mods = {"a": "use crate::b::x;", "a::b": "", "a::c": "use super::d::y;", "a::d": "use crate::c::z;"}
    assert _cycles(_rust_imports(mods, "a")) == [["a::c", "a::d", "a::c"]]
