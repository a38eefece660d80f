"""The runner of the research record: every table and figure the README and docs/ show, the
committed files it comes from and the commands that make them, registered as data in
``research/figures.toml``. Run from a checkout: ``python -m research.reproduce NAME`` (or
``airl reproduce NAME``, which finds the checkout and runs this). Outside the package: the
wheel carries the library, not its research record.

A figure's files live under ``docs/results/`` (CSV, JSON, Markdown or text, with the PNGs in
``docs/results/figures/``). ``airl reproduce NAME`` runs its steps from the repository root
and writes the files in place, so ``git diff`` shows what changed; ``--quick`` runs a smaller
version into ``results/quick/NAME/`` and never touches the committed files. Intermediate
runs go to ``results/reproduce/NAME/``, so an interrupted figure resumes; ``--fresh``
starts it over. A figure too long for one machine's session is carried to the next:
``airl reproduce NAME --carry`` copies its runs so far to ``unfinished/NAME/`` (to commit),
and ``airl reproduce NAME`` on another clone resumes from them, if its code is the code that
made them. A record made by code that no longer exists (an earlier planner) is listed
with the commit that made it and is not re-run: its steps would make other runs today.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Sequence

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

#: Where the README's records live, relative to the repository root.
RESULTS = "docs/results"
#: A figure's runs so far, carried to another machine (``airl reproduce NAME --carry``).
UNFINISHED = "unfinished"
#: What is carried of a scratch folder: the evaluations' records, from which they resume.
_CARRIED = ("runs.csv", "eval.json", "settings.json")
#: The paths whose change makes other runs: carried runs resume only if these are unchanged.
_CODE = ("rust", "python/airl", "benches", "research", "Cargo.toml", "Cargo.lock", "pyproject.toml")


@dataclass(frozen=True)
class Figure:
    """One README table or figure. ``steps`` are shell-like command lines run from the
    repository root; ``{out}`` is the folder of the committed files (``docs/results``, or the
    quick run's own), ``{work}`` a scratch folder for intermediate runs. A step ``cp A B``
    copies a file; ``CMD > FILE`` writes the command's standard output to FILE."""

    name: str
    summary: str
    files: tuple[str, ...] = ()
    steps: tuple[str, ...] = ()
    quick: tuple[str, ...] = ()
    minutes: float = 0.0
    made_at: str = ""  # a commit, for a record of earlier code that is not re-run
    extra_files: tuple[str, ...] = field(default=())  # outside docs/results (the weights' own record)


#: The registry, as data: one ``[[figure]]`` table per figure.
REGISTRY = Path(__file__).with_name("figures.toml")
FIGURES: dict[str, Figure] = {}


class StepFailed(RuntimeError):
    """A step of a figure exited with a non-zero status."""


def register(figure: Figure) -> Figure:
    if figure.name in FIGURES:
        raise ValueError(f"figure {figure.name!r} is registered twice")
    FIGURES[figure.name] = figure
    return figure


def load(path: Path = REGISTRY) -> list[Figure]:
    """The figures of a registry file, in its order; a ValueError naming the entry and the
    field that is wrong."""
    try:
        entries = tomllib.loads(path.read_text())["figure"]
    except (OSError, tomllib.TOMLDecodeError, KeyError) as e:
        raise ValueError(f"{path}: not a figure registry ({e})") from None
    known = {f.name for f in fields(Figure)}
    figures = []
    for i, entry in enumerate(entries):
        unknown = set(entry) - known
        if unknown or "name" not in entry or "summary" not in entry:
            raise ValueError(f"{path}: figure {i} ({entry.get('name', '?')}): unknown fields {sorted(unknown)} or no name "
                             f"and summary; the fields are {', '.join(sorted(known))}")
        figures.append(Figure(**{k: tuple(v) if isinstance(v, list) else v for k, v in entry.items()}))
    return figures


for _f in load():
    register(_f)


def repo_root(start: str | os.PathLike | None = None) -> Path:
    """The repository around ``start`` (the working directory by default): the nearest folder
    holding ``docs/results`` and ``pyproject.toml``."""
    here = Path(start or os.getcwd()).resolve()
    for p in (here, *here.parents):
        if (p / RESULTS).is_dir() and (p / "pyproject.toml").is_file():
            return p
    raise FileNotFoundError(f"no airl repository (a folder with {RESULTS}/ and pyproject.toml) at or above {here}")


def paths(figure: Figure, root: Path) -> list[Path]:
    """Every committed file of a figure."""
    return [root / RESULTS / f for f in figure.files] + [root / f for f in figure.extra_files]


def _figure(name: str) -> Figure:
    """The registered figure of that name; a ValueError listing them otherwise."""
    if name not in FIGURES:
        raise ValueError(f"figure {name!r}: expected one of {', '.join(FIGURES)} (airl reproduce --list)")
    return FIGURES[name]


def under_way(figure: Figure, root: Path) -> bool:
    """A figure whose runs so far are carried in ``unfinished/NAME/``: its files may not exist
    yet (a new figure, registered with its steps before it is made)."""
    return (root / UNFINISHED / figure.name / "carried.json").is_file()


def listing(root: Path) -> str:
    lines = []
    for f in FIGURES.values():
        size = f"made at {f.made_at}, not re-run" if f.made_at else f"about {f.minutes:g} min"
        if under_way(f, root):
            size += f"; under way, its runs so far in {UNFINISHED}/{f.name}/"
        lines.append(f"{f.name}: {f.summary} ({size})")
        for p in paths(f, root):
            lines.append(f"  file     {p.relative_to(root)}")
        for s in f.steps:
            lines.append(f"  command  {s.format(out=RESULTS, work='results/reproduce/' + f.name)}")
    return "\n".join(lines)


def _argv(step: str) -> tuple[list[str], str | None]:
    words = shlex.split(step)
    stdout = None
    if ">" in words:
        i = words.index(">")
        if i != len(words) - 2:
            raise ValueError(f"step {step!r}: '>' must come before the last word")
        words, stdout = words[:i], words[i + 1]
    if words[0] == "airl":
        words = [sys.executable, "-m", "airl.cli", *words[1:]]
    elif words[0] == "python":
        words = [sys.executable, *words[1:]]
    return words, stdout


def _code_hash(root: Path) -> str:
    """A hash of the code as it is in the working tree (the files git would track under
    ``_CODE``, committed or not): runs carried with one hash resume only under the same."""
    import hashlib

    try:
        listed = subprocess.run(["git", "-C", str(root), "ls-files", "--cached", "--others", "--exclude-standard", "-z", "--", *_CODE],
                                capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        raise ValueError(f"carrying runs needs git and a git repository at {root}: {e}") from None
    h = hashlib.sha256()
    for rel in sorted({p for p in listed.decode().split("\0") if p}):
        path = root / rel
        if path.is_file():  # a file deleted but not yet committed is not code
            h.update(rel.encode() + b"\0" + hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def carry(name: str, root: Path, echo=print) -> Path:
    """Copies a figure's runs so far (every ``runs.csv``, ``eval.json`` and ``settings.json``
    of its scratch folder) to ``unfinished/NAME/`` with a hash of the code, for
    ``airl reproduce NAME`` to resume on another clone whose code is the same. Carry from the
    code that made the runs: the hash is of the code as it is now."""
    _figure(name)
    work = root / "results" / "reproduce" / name
    files = sorted(p for p in work.rglob("*") if p.is_file() and p.name in _CARRIED) if work.is_dir() else []
    if not files:
        raise ValueError(f"figure {name!r}: no runs to carry in {work.relative_to(root)}/ (run airl reproduce {name} first)")
    code = _code_hash(root)
    dest = root / UNFINISHED / name
    if dest.exists():
        shutil.rmtree(dest)
    for p in files:
        (dest / p.relative_to(work)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(p, dest / p.relative_to(work))
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, check=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = ""
    # The commit is a pointer for a person (its code, checked out in a worktree, resumes them);
    # the hash is what decides.
    (dest / "carried.json").write_text(json.dumps({"figure": name, "code": code, "commit": commit}, indent=1) + "\n")
    echo(f"[{name}] carried {len(files)} files to {dest.relative_to(root)}/ (commit them; airl reproduce {name} resumes there)")
    return dest


def _resume_carried(name: str, root: Path, work: Path, echo=print) -> None:
    """Restores the runs carried in ``unfinished/NAME/`` into the scratch folder, where a file
    is missing there; refused if the code is not the code that made them."""
    src = root / UNFINISHED / name
    if not (src / "carried.json").is_file():
        return
    try:
        carried = json.loads((src / "carried.json").read_text())
        code, commit = carried["code"], carried.get("commit", "")
    except (ValueError, KeyError, TypeError, AttributeError):
        raise ValueError(f"{src / 'carried.json'}: damaged; restore it from git, or run with --fresh") from None
    if code != _code_hash(root):
        where = f" (they were carried from commit {commit}: resume them in a worktree of it)" if commit else ""
        raise ValueError(f"{src.relative_to(root)}/ holds runs made by other code ({', '.join(_CODE)} have changed since){where}, "
                         f"so they cannot be resumed here: run airl reproduce {name} --fresh to start over")
    restored = 0
    for p in sorted(src.rglob("*")):
        target = work / p.relative_to(src)
        if p.is_file() and p.name in _CARRIED and not target.exists():
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(p, target)
            restored += 1
    echo(f"[{name}] resuming from {src.relative_to(root)}/: {restored} files restored")


def _step_env(root: Path) -> dict[str, str]:
    """A step's environment: the checkout's archived networks by name (``weights/``, through
    ``AIRL_WEIGHTS``, unless the caller named another folder), as the records name them."""
    from airl.learning.pretrained import ARCHIVE_ENV

    return {**os.environ, ARCHIVE_ENV: os.environ.get(ARCHIVE_ENV) or str(root / "weights")}


def run(name: str, root: Path, quick: bool = False, dry_run: bool = False, fresh: bool = False, echo=print) -> Path:
    """Runs a figure's steps; returns the folder its files were written to. Its scratch folder
    is kept, so running it again resumes its evaluations; ``fresh`` deletes it first (after a
    change to the code, whose runs would otherwise be resumed, not redone)."""
    f = _figure(name)
    if f.made_at:
        raise ValueError(f"figure {name!r} is a record of earlier code (commit {f.made_at}); today's code makes other runs, "
                         f"so it is not re-run: git checkout {f.made_at} to see the code that made it")
    steps = f.quick if quick else f.steps
    if not steps:
        raise ValueError(f"figure {name!r} has no {'quick ' if quick else ''}steps")
    out = root / "results" / "quick" / name if quick else root / RESULTS
    work = out / "work" if quick else root / "results" / "reproduce" / name
    carried = root / UNFINISHED / name
    if fresh and not dry_run:
        for old in (work, *(() if quick else (carried,))):
            if old.exists():
                echo(f"[{name}] removing {old.relative_to(root)}")
                shutil.rmtree(old)
    if not dry_run:
        (out / "figures").mkdir(parents=True, exist_ok=True)
        work.mkdir(parents=True, exist_ok=True)
        if not quick:
            _resume_carried(name, root, work, echo)
    for i, step in enumerate(steps, 1):
        text = step.format(out=os.path.relpath(out, root), work=os.path.relpath(work, root))
        echo(f"[{name} {i}/{len(steps)}] {text}")
        if dry_run:
            continue
        argv, stdout = _argv(text)
        t = time.perf_counter()
        if argv[0] == "cp":
            if not (root / argv[1]).is_file():  # a step before it did not make it: the figure failed, as a command would
                raise StepFailed(f"step {i} of {name!r} failed: {argv[1]} does not exist: {text}")
            shutil.copyfile(root / argv[1], root / argv[2])
            continue
        # Standard output goes to a side file renamed on success: a failed step leaves the
        # committed record as it was.
        part = root / (stdout + ".part") if stdout else None
        with open(part, "w") if part else open(os.devnull, "w") as sink:
            done = subprocess.run(argv, cwd=root, stdout=sink if part else None, env=_step_env(root))
        if done.returncode != 0:
            if part:
                part.unlink(missing_ok=True)
            raise StepFailed(f"step {i} of {name!r} failed with exit status {done.returncode}: {text}")
        if part:
            os.replace(part, root / stdout)
        echo(f"[{name} {i}/{len(steps)}] done in {time.perf_counter() - t:.0f} s")
    if not quick and not dry_run and carried.exists():
        # The figure is made: its carried runs are in the records now.
        shutil.rmtree(carried)
        if not any((root / UNFINISHED).iterdir()):
            (root / UNFINISHED).rmdir()
        echo(f"[{name}] finished: removed {carried.relative_to(root)}/ (commit the removal with the records)")
    return out


def main(names: Sequence[str], list_only: bool = False, quick: bool = False, dry_run: bool = False, root: str | None = None,
         fresh: bool = False, carry_only: bool = False) -> int:
    where = repo_root(root)
    if list_only or not names:
        if carry_only:
            raise ValueError("--carry: name the figures whose runs to carry")
        print(listing(where))
        return 0
    for n in names:  # every name is checked before anything runs
        _figure(n)
    if carry_only:
        if quick or dry_run or fresh:
            raise ValueError("--carry copies runs already made: it takes no --quick, --dry-run or --fresh")
        for n in names:
            carry(n, where)
        return 0
    for n in names:
        try:
            out = run(n, where, quick=quick, dry_run=dry_run, fresh=fresh)
        except StepFailed as e:
            print(f"airl reproduce: {e}", file=sys.stderr)
            return 1
        if not dry_run:
            print(f"{n}: wrote under {out.relative_to(where)}/" if quick else
                  f"{n}: wrote {', '.join(str(p.relative_to(where)) for p in paths(FIGURES[n], where))}")
    return 0


if __name__ == "__main__":
    from airl.cli import main as _cli

    sys.exit(_cli(["reproduce", *sys.argv[1:]]))
