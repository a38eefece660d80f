"""`airl reproduce`: every README table and figure has a committed file and a command."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from research import reproduce

#: The research record: its runner and the records' claims, each re-read from a committed
#: record (docs/results/).
pytestmark = pytest.mark.research

REPO = Path(__file__).parents[2]


def cli(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "airl.cli", "reproduce", *args], capture_output=True, text=True, cwd=cwd)


def test_list_names_only_files_that_exist():
    done = cli("--list")
    assert done.returncode == 0, done.stderr
    named = re.findall(r"^  file     (\S+)$", done.stdout, flags=re.M)
    assert len(named) == sum(len(reproduce.paths(f, REPO)) for f in reproduce.FIGURES.values())
    # A figure under way (its runs so far carried in unfinished/NAME) may lack its files.
    pending = {str(p.relative_to(REPO)) for f in reproduce.FIGURES.values() if reproduce.under_way(f, REPO) for p in reproduce.paths(f, REPO)}
    missing = [p for p in named if not (REPO / p).is_file() and p not in pending]
    assert not missing, f"listed but not committed: {missing}"
    for name in reproduce.FIGURES:
        assert re.search(rf"^{re.escape(name)}: ", done.stdout, flags=re.M)


def test_every_record_under_docs_results_belongs_to_a_figure():
    owned = {p for f in reproduce.FIGURES.values() for p in reproduce.paths(f, REPO)}
    orphans = sorted(str(p.relative_to(REPO)) for p in (REPO / reproduce.RESULTS).rglob("*") if p.is_file() and p not in owned
               and p != REPO / reproduce.RESULTS / "README.md")  # the folder's index
    assert not orphans, f"files no figure makes: {orphans}"


#: The pages a person reads: the README, the user's pages under docs/ and the research logs
#: under docs/research/ (the records' index, docs/results/README.md, too).
PAGES = ["README.md", *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").rglob("*.md")
                              if not p.is_relative_to(REPO / "docs/results") or p.name == "README.md")]


def cited_records(page: str) -> set[str]:
    """The records a page names: as repository paths (``docs/results/...``) and, on a page
    under docs/, as links relative to it (``](results/...)``)."""
    text = (REPO / page).read_text()
    cited = set(re.findall(r"docs/results/[\w./-]+\.(?:md|csv|json|txt|png)", text))
    if page.startswith("docs/"):  # a link relative to the page
        folder = (REPO / page).parent
        cited |= {str((folder / c).resolve().relative_to(REPO.resolve()))
                  for c in re.findall(r"\]\(((?:\.\./)*results/[\w./-]+\.(?:md|csv|json|txt|png))\)", text)}
    return cited - {"docs/results/README.md"}  # the folder's index, not a record


@pytest.mark.parametrize("page", PAGES)
def test_every_record_a_page_names_is_committed_and_owned(page):
    owned = {str(p.relative_to(REPO)) for f in reproduce.FIGURES.values() for p in reproduce.paths(f, REPO)}
    cited = cited_records(page)
    if page == "README.md":
        assert cited, "the README cites no record"
    assert not cited - owned, f"{page} cites files no figure makes: {sorted(cited - owned)}"


def test_the_readme_is_short_and_links_only_to_pages_that_exist():
    readme = (REPO / "README.md").read_text()
    assert len(readme.splitlines()) <= 400, "the README is for users: move long material to a page under docs/"
    for page in PAGES:
        text = (REPO / page).read_text()
        for link in re.findall(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)", text):
            assert (REPO / page).parent.joinpath(link).resolve().is_file(), f"{page} links to a missing page: {link}"


def test_every_figure_that_is_re_run_names_its_files():
    # Each figure that is re-run writes its files: the steps name every one.
    for f in reproduce.FIGURES.values():
        if f.made_at:
            continue
        text = " ".join(f.steps)
        for rel in f.files:
            assert "{out}/" + rel in text, f"{f.name}: no step writes {rel}"


def test_bad_names_and_records_of_earlier_code_are_refused_without_writing(tmp_path):
    bad = cli("no-such-figure")
    assert bad.returncode == 2 and "no-such-figure" in bad.stderr and "airl reproduce --list" in bad.stderr
    old = cli("history-ablation", "--quick")
    assert old.returncode == 2 and "earlier code" in old.stderr
    assert not (REPO / "results" / "quick" / "history-ablation").exists()
    # Outside a repository there is nothing to list or re-make.
    lost = cli("--list", cwd=tmp_path)
    assert lost.returncode == 2 and "no airl checkout" in lost.stderr and "not installed with the package" in lost.stderr
    with pytest.raises(ValueError, match="registered twice"):
        reproduce.register(next(iter(reproduce.FIGURES.values())))


def _skeleton(tmp_path, *files):
    """A repository of just the runner and the files a figure's quick steps read."""
    (tmp_path / reproduce.RESULTS).mkdir(parents=True)
    shutil.copy(REPO / "pyproject.toml", tmp_path)
    for f in ("research/__init__.py", "research/reproduce.py", "research/figures.toml", *files):
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(REPO / f, tmp_path / f)
    return tmp_path


def test_quick_remakes_a_figure_beside_the_records_and_leaves_them_alone(tmp_path):
    root = _skeleton(tmp_path, "research/subset_table.py", "docs/results/eval_runs.csv")
    before = (root / "docs/results/eval_runs.csv").read_bytes()
    done = cli("clean-starts", "--quick", "--root", str(root))
    assert done.returncode == 0, done.stderr
    made = (root / "results/quick/clean-starts/eval_A_clean.md").read_text()
    assert "attempts 10-19" in made and "| A | airl | 20 |" in made
    assert sorted(p.name for p in (root / "docs/results").iterdir()) == ["eval_runs.csv"]
    assert (root / "docs/results/eval_runs.csv").read_bytes() == before
    # The committed table is what the same command makes from the committed runs.
    assert made.replace("docs/results/eval_runs.csv", "X") == (REPO / "docs/results/eval_A_clean.md").read_text().replace(
        "docs/results/eval_runs.csv", "X")


def test_the_costmap_by_side_names_each_border_and_the_laps_each_way(tmp_path):
    root = _skeleton(tmp_path, "research/costmap_sides.py", "docs/results/eval_ours_runs.csv")
    done = cli("costmap-sides", "--quick", "--root", str(root))
    assert done.returncode == 0, done.stderr
    made = root / "results/quick/costmap-sides"
    rows = (made / "costmap_sides.csv").read_text().splitlines()
    assert rows[0] == "track,direction,half,border,frames,recall,precision,lane_false_cost,laps"
    # Counter-clockwise the inner border is on the left; clockwise on the right.
    assert [r.split(",")[1:4] for r in rows[1:]] == [["ccw", "left", "inner"], ["ccw", "right", "outer"],
                                                     ["cw", "left", "outer"], ["cw", "right", "inner"]]
    laps = {r.split(",")[1]: r.split(",")[-1] for r in rows[1:]}
    assert laps == {"ccw": "0/20", "cw": "18/20"}  # AIRL on B in experiment-ours
    assert (made / "figures/costmap_sides.png").stat().st_size > 0


def test_crash_places_put_each_crash_on_the_lap_beside_the_turns(tmp_path):
    root = _skeleton(tmp_path, "research/crash_places.py", "docs/results/eval_ours_runs.csv")
    done = cli("crash-places", "--quick", "--root", str(root))
    assert done.returncode == 0, done.stderr
    rows = {r.split(" | ")[2]: r.split(" | ") for r in (root / "results/quick/crash-places/crash_places.md").read_text().splitlines()
            if r.startswith("| airl | B")}
    # B is an oval: two turns of equal length; AIRL crashed every counter-clockwise run, two clockwise.
    assert rows["ccw"][3:5] == ["20", "20"] and rows["cw"][3:5] == ["20", "2"] and rows["ccw"][6] == "13-35, 48-70 |"
    places = [float(x) for x in rows["ccw"][5].split(", ")]
    assert all(0.0 <= p < 70.0 for p in places)


def test_a_subset_of_the_runs_keeps_their_lines_as_they_stand(tmp_path):
    runs = REPO / "docs/results/eval_runs.csv"
    out = tmp_path / "sub.csv"
    done = subprocess.run([sys.executable, str(REPO / "research/subset_table.py"), str(runs), "--methods", "oracle",
                           "--tracks", "A", "B", "--first-attempt", "3", "--csv", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    source = runs.read_text().splitlines()
    kept = out.read_text().splitlines()
    assert kept[0] == source[0]
    expected = [line for line in source[1:] if line.split(",")[0] == "oracle" and line.split(",")[1] in ("A", "B")
                and int(line.split(",")[4]) >= 3]
    assert kept[1:] == expected and expected
    # The table printed beside it counts the same runs.
    assert f"({len(expected)} runs)" in done.stdout


def test_a_failing_step_stops_the_figure_with_its_status(tmp_path):
    root = _skeleton(tmp_path)  # no research/look_difference.py: the step fails
    record = root / "docs/results/look_difference.md"
    record.write_text("the committed record")
    done = cli("look-difference", "--root", str(root))
    assert done.returncode == 1 and "step 1 of 'look-difference' failed" in done.stderr
    assert record.read_text() == "the committed record"  # a failed step leaves it as it was
    assert sorted(p.name for p in record.parent.iterdir()) == ["figures", "look_difference.md"]


def _git(root, *args):
    subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True)


def test_runs_carried_to_another_clone_resume_there_while_the_code_is_the_same(tmp_path):
    # A figure too long for one machine: its runs so far go to unfinished/NAME (committed),
    # and a fresh clone resumes from them, unless the code has changed since.
    first, second = tmp_path / "first", tmp_path / "second"
    root = _skeleton(first, ".gitignore")
    (root / "python/airl").mkdir(parents=True)
    (root / "python/airl/code.py").write_text("A = 1\n")
    _git(root, "init", "-q")
    _git(root, "-c", "user.name=t", "-c", "user.email=t@t", "add", "-A")
    _git(root, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "code")
    name = "test-carried"
    reproduce.register(reproduce.Figure(name, "a test figure", ("carried_runs.csv",), ("cp {work}/eval/runs.csv {out}/carried_runs.csv",)))
    try:
        with pytest.raises(ValueError, match="no runs to carry"):
            reproduce.carry(name, root, echo=lambda _: None)
        work = root / "results/reproduce" / name / "eval"
        work.mkdir(parents=True)
        (work / "runs.csv").write_text("method,distance\nairl,12.5\n")
        (work / "travel_distance.png").write_bytes(b"not carried")
        dest = reproduce.carry(name, root, echo=lambda _: None)
        assert reproduce.under_way(reproduce.FIGURES[name], root)
        assert f"under way, its runs so far in unfinished/{name}/" in reproduce.listing(root)
        assert sorted(str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file()) == ["carried.json", "eval/runs.csv"]
        carried_from = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                                      check=True).stdout.strip()
        assert json.loads((dest / "carried.json").read_text())["commit"] == carried_from
        _git(root, "-c", "user.name=t", "-c", "user.email=t@t", "add", "-A")
        _git(root, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "carried")
        subprocess.run(["git", "clone", "-q", str(root), str(second)], check=True)
        # On the clone (no results/ folder), the figure resumes from the carried runs and,
        # once made, drops them.
        assert not (second / "results").exists()
        reproduce.run(name, second, echo=lambda _: None)
        assert (second / "docs/results/carried_runs.csv").read_text() == "method,distance\nairl,12.5\n"
        assert not (second / reproduce.UNFINISHED).exists()
        # Carried runs of other code are refused, not resumed; --fresh drops them.
        subprocess.run(["git", "-C", str(second), "checkout", "-q", "HEAD", "--", reproduce.UNFINISHED], check=True)
        (second / "results").rename(second / "old-results")
        (second / "python/airl/code.py").write_text("A = 3\n")
        with pytest.raises(ValueError, match=f"other code.*commit {carried_from}.*--fresh"):
            reproduce.run(name, second, echo=lambda _: None)
        with pytest.raises(reproduce.StepFailed, match="does not exist"):  # started over: no runs to copy
            reproduce.run(name, second, fresh=True, echo=lambda _: None)
        assert not (second / reproduce.UNFINISHED / name).exists()
    finally:
        del reproduce.FIGURES[name]


def test_the_experiments_steps_and_the_clearance_record_are_its_runs_line_for_line():
    # experiment-ours, experiment-a-only and clearance-test record steps of the experiment (the
    # same starts, seed and code): each of their runs is a line of eval_runs.csv as it stands.
    results = REPO / "docs/results"
    whole = (results / "eval_runs.csv").read_text().splitlines()
    lines = set(whole[1:])
    for part in ("eval_ours_runs.csv", "eval_a_only_runs.csv", "clearance_test_runs.csv"):
        rows = (results / part).read_text().splitlines()
        assert rows[0] == whole[0] and len(rows) > 1, part
        assert set(rows[1:]) <= lines, part


def test_the_default_irl_costmap_is_the_one_the_validation_rule_chose(tmp_path):
    """docs/research/irl.md's rules: of irl-head-A, the across-looks candidates and the scales
    the second was driven at, the higher suite score over both validation suites together
    (every cell weighed equally) is the default; re-read from the committed runs, split back
    into their suites' files."""
    import csv

    from airl.learning.pretrained import IRL_NAME
    from airl.splits import suite_score

    rows = list(csv.DictReader(open(REPO / "docs/results/irl_choice_runs.csv")))
    files = []
    for variant in dict.fromkeys(r["variant"] for r in rows):
        f = tmp_path / variant / "runs.csv"
        f.parent.mkdir()
        with open(f, "w", newline="") as out:
            w = csv.DictWriter(out, fieldnames=[k for k in rows[0] if k != "variant"])
            w.writeheader()
            w.writerows({k: v for k, v in r.items() if k != "variant"} for r in rows if r["variant"] == variant)
        files.append(str(f))
    done = subprocess.run([sys.executable, str(REPO / "research/suite_tuning.py"), "--table-from", *files],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    together = {line.split(" | ")[1]: float(line.split(" | ")[4]) for line in done.stdout.splitlines() if line.startswith("| all |")}
    assert together == {m: pytest.approx(suite_score(rows, m)["score"], abs=1e-3) for m in dict.fromkeys(r["method"] for r in rows)}
    cells = {(r["track"], r["shift"], r["direction"]) for r in rows}
    assert len(cells) == 48  # 40 cells of the random suite, 8 of the designed one
    # The second rule (figure irl-scale): the across-looks candidate driven at image.coeff 3
    # and 10 on the same 48 cells; the highest of every candidate and scale is the default.
    for k in (3, 10):
        scaled = list(csv.DictReader(open(REPO / f"docs/results/irl_scale_k{k}_runs.csv")))
        assert {(r["track"], r["shift"], r["direction"]) for r in scaled} == cells
        together[f"k{k}"] = suite_score(scaled, "irl:weights/irl-head-looks60k-reg1e-4")["score"]
    best = max(together, key=together.get)
    assert best == "k10" and together["k10"] > max(v for k, v in together.items() if k != "k10")
    # The bundled default is that candidate's tensors, byte for byte, with the scale it won at.
    from airl.learning.irl_model import drive_settings
    from airl.learning.pretrained import weights_path

    default = weights_path(IRL_NAME)
    assert default.with_suffix(".safetensors").read_bytes() == (REPO / "weights/irl-head-looks60k-reg1e-4.safetensors").read_bytes()
    assert drive_settings(default) == {"image.coeff": 10.0}


def test_the_irl_bundle_script_copies_the_tensors_and_refuses_a_bad_setting_without_writing(tmp_path):
    """research/irl_bundle.py, as experiment-irl's first step runs it: the default's bytes from
    its source and a scale; an unknown or a learned setting exits 2 and writes nothing."""
    script = str(REPO / "research/irl_bundle.py")
    source = REPO / "weights/irl-head-looks60k-reg1e-4"
    run = lambda *a: subprocess.run([sys.executable, script, str(source), str(tmp_path / "out"), *a],  # noqa: E731
                                    capture_output=True, text=True, cwd=REPO)
    for bad in ("image.cof=10", "image.outside_cost=1", "image.coeff=ten"):
        done = run("--set", bad)
        assert done.returncode == 2 and bad.split("=")[0] in done.stderr, done.stderr
        assert not list(tmp_path.iterdir())
    done = run("--set", "image.coeff=10")
    assert done.returncode == 0, done.stderr
    bundled = REPO / "python/airl/weights/irl-head-looks60k-reg1e-4-k10"
    for suffix in (".safetensors", ".json"):
        assert (tmp_path / "out").with_suffix(suffix).read_bytes() == bundled.with_suffix(suffix).read_bytes()
