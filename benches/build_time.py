"""How long a newcomer waits for the build: a fresh clone of a commit, then the README's
build steps, each timed (wall clock, on this machine's cores).

    python benches/build_time.py [COMMIT] --markdown docs/results/build_time.md

Steps, in a fresh clone with an empty ``target/``:
1. ``pip install --no-deps .`` into a folder of its own (the wheel's build: maturin, the core
   and bindings crates; the Python dependencies are not the build's, so ``--no-deps``);
2. ``cargo test --release --no-run`` (the core crate's tests, after the install);
3. ``cargo bench --no-run --profile release`` (the bench binaries, after both).

The crates' sources come from cargo's local registry cache (a fresh machine downloads them
first, which this does not time).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _report import emit  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def timed(cmd: list[str], cwd: Path, env: dict[str, str]) -> float:
    print("$", " ".join(cmd), file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode:
        sys.exit(f"{' '.join(cmd)} failed:\n{done.stderr[-3000:]}")
    return seconds


def cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("commit", nargs="?", default="HEAD", help="the commit to clone and build (default HEAD)")
    p.add_argument("--markdown", type=Path, help="write the table here too")
    args = p.parse_args()
    sha = subprocess.run(["git", "rev-parse", "--short", args.commit], cwd=REPO, capture_output=True, text=True, check=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "airl"
        subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(REPO), str(clone)], check=True)
        subprocess.run(["git", "checkout", "--quiet", sha], cwd=clone, check=True)
        env = {k: v for k, v in os.environ.items() if k not in ("CARGO_TARGET_DIR", "RUSTFLAGS", "CARGO_BUILD_JOBS")}
        rows = [
            ["`pip install --no-deps .` (the wheel built and installed)",
             timed([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(Path(tmp) / "site"), "."], clone, env)],
            ["then `cargo test --release --no-run`", timed(["cargo", "test", "--release", "--no-run", "--quiet"], clone, env)],
            ["then `cargo bench --no-run --profile release`", timed(["cargo", "bench", "--no-run", "--profile", "release", "--quiet"], clone, env)],
        ]
    lines = [f"# Build time of a fresh clone of {sha}", "",
             f"`python benches/build_time.py {args.commit}`, on {os.cpu_count()} cores ({cpu()}), one run.", "",
             "| step | wall time |", "| --- | --- |"]
    lines += [f"| {what} | {int(s // 60)} min {int(s % 60):02d} s ({s:.0f} s) |" for what, s in rows]
    total = sum(s for _, s in rows)
    lines += [f"| all three | {int(total // 60)} min {int(total % 60):02d} s ({total:.0f} s) |"]
    emit("\n".join(lines) + "\n", str(args.markdown) if args.markdown else None)


if __name__ == "__main__":
    main()
