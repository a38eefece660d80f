"""What the wheel may carry: the library and its bundled networks, nothing of the research
(the figure registry, the experiment scripts, the records). CI runs it on the built wheel;
tests/test_package.py runs the same rule on what maturin packs (python/airl).

    python .ci/wheel_contents.py WHEEL.whl
"""

from __future__ import annotations

import re
import sys
import zipfile

# One pattern a kind of file; a name that matches none is refused.
ALLOWED = (
    r"airl/([a-z_]+/)*[a-z_][a-z0-9_]*\.py",  # the library's modules
    r"airl/_core\.[^/]+\.(so|pyd)|airl/_core\.(so|pyd)",  # the compiled bindings
    r"airl/_core\.pyi",  # their generated stubs
    r"airl/py\.typed",
    r"airl/weights/[A-Za-z0-9][A-Za-z0-9.-]*\.(safetensors|json)",  # the bundled networks
    r"airl-[^/]+\.dist-info/.+",  # the wheel's own metadata
)
# Research that must never be packed, named so that the error says what it is: the figure
# registry and its runner (airl/cli/reproduce.py, the entry point that finds a checkout, is the
# library's), the records, the experiment scripts.
RESEARCH = (r"^airl/reproduce\.py$", r"_records\.py$", r"figures\.toml$", r"(^|/)(research|benches|docs)/", r"\.(md|csv)$")


def offending(names: list[str]) -> list[str]:
    """The names the wheel must not carry, each with the reason."""
    bad = []
    for name in names:
        if name.endswith("/"):
            continue
        research = [p for p in RESEARCH if re.search(p, name) and not name.startswith("airl-")]
        if research:
            bad.append(f"{name}: research, not the library ({research[0]})")
        elif not any(re.fullmatch(p, name) for p in ALLOWED):
            bad.append(f"{name}: not a module, the bindings, their stubs or a bundled network")
    return bad


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    names = zipfile.ZipFile(argv[0]).namelist()
    bad = offending(names)
    for line in bad:
        print(line, file=sys.stderr)
    print(f"{argv[0]}: {len(names)} files, {len(bad)} that are not the library's")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
