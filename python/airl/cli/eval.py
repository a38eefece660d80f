"""airl eval: the paper's experiment: methods x tracks x directions x attempts (resumable)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from airl.cli._common import method_name, track_name, write_settings
from airl.settings import EXPERIMENT_SEED, TUNING_SEED
from airl.splits import SUITES


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("eval", help="the paper's experiment: methods x tracks x directions x attempts (resumable)")
    p.add_argument("--out", required=True, help="results folder (created, or resumed)")
    p.add_argument("--methods", nargs="+", type=method_name, default=["airl", "acp", "e2e", "expert"],
                   help="methods (an evaluation may be extended with more); airl:LAYER:RULE for the ablation")
    p.add_argument("--suite", choices=sorted(SUITES), default=None,
                   help="a named set of cells (airl.splits), whose tracks, shifts, shift seed, directions, attempts and starts "
                        "an option given beside it overrides; with one-lap runs its score goes to suite_score.json. "
                        + "; ".join(f"{s.name}: {s.summary} ({', '.join(s.tracks)})" for s in SUITES.values()))
    p.add_argument("--tracks", nargs="+", type=track_name, default=None, help="presets or random:SEED (default A-E)")
    p.add_argument("--directions", nargs="+", default=None, choices=["ccw", "cw"], help="(default both)")
    p.add_argument("--attempts", type=int, default=None, help="attempts per track and direction (default 20, as in the paper)")
    p.add_argument("--laps", type=float, default=1.0, help="lap cap per run (default 1)")
    p.add_argument("--seed", type=int, default=None,
                   help=f"base seed of the starts (default {EXPERIMENT_SEED}, the experiment's; {TUNING_SEED} is kept for tuning)")
    p.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE",
                   help=set_help + ". Recorded in eval.json (an evaluation refuses to be extended with other settings); "
                        "every setting in force goes to settings.json")
    p.add_argument("--planner", nargs="+", default=[], metavar="KEY=VALUE",
                   help="the old name of --set (kept for one release, with a warning); a key in both is an error")
    p.add_argument("--record-failures", metavar="DIR", default=None,
                   help="after the sweep, re-drive every crashed run with a Rerun recording into DIR (needs airl[rerun])")
    p.add_argument("--shift", nargs="+", type=int, default=None, metavar="K",
                   help="look shifts to run, 0-6 (0, the default, is each track's own look; 4 is strong): the generalisation ladder")
    p.add_argument("--workers", type=int, default=0, help="processes (default: every core)")
    p.add_argument("--ray", default=None, metavar="ADDRESS", help="run on a Ray cluster ('local' starts one here)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.control.methods import settings_in_force
    from airl.evaluation.experiment import evaluate, plan, write_config
    from airl.settings import parse_settings

    from airl.settings import EXPERIMENT_SEED
    from airl.splits import suite, suite_score

    if args.planner:
        import warnings

        warnings.warn("airl eval --planner is now --set; the old name goes in the next release", DeprecationWarning, stacklevel=1)
    planner = parse_settings([*args.planner, *args.set])  # one key given in both is an error
    # A suite gives the cells; an option given beside it wins (and is recorded).
    named = suite(args.suite) if args.suite else None
    given = lambda value, field, default: value if value is not None else getattr(named, field) if named else default  # noqa: E731
    tracks = given(args.tracks, "tracks", ["A", "B", "C", "D", "E"])
    shifts = list(given(args.shift, "shifts", [0]))
    directions = list(given(args.directions, "directions", ["ccw", "cw"]))
    attempts = given(args.attempts, "attempts", 20)
    seed = given(args.seed, "seed", EXPERIMENT_SEED)
    shift_seed = named.shift_seed if named else 0
    specs = plan(args.methods, tracks, directions, attempts, args.laps, seed=seed,
                 threads=1 if (args.workers or 2) > 1 or args.ray else 2, planner=planner, shifts=shifts, shift_seed=shift_seed)
    out = Path(args.out)
    config = {"methods": args.methods, "tracks": list(tracks), "directions": directions,
              "attempts": attempts, "laps": args.laps, "seed": seed}
    if planner:  # recorded only when given, so evaluations made before the option resume
        config["planner"] = planner
    if shifts != [0]:
        config["shifts"] = shifts
    if shift_seed:
        config["shift_seed"] = shift_seed
    if named:
        config["suite"] = named.name
    write_config(out, config)
    # The settings in force, every key, per method (written after the config check passed).
    write_settings(out / "settings.json", {m: settings_in_force(m, planner) for m in args.methods}, keep=True)
    if args.record_failures:
        from airl.control.record import require_rerun

        require_rerun()  # refuse before the sweep, not after it
    rows = evaluate(specs, out, workers=args.workers, ray_address=args.ray, progress=not args.quiet)
    print((out / "table.md").read_text())
    if named and args.laps == 1:
        scores = [suite_score(rows, m) for m in args.methods]
        (out / "suite_score.json").write_text(json.dumps(scores, indent=2) + "\n")
        for sc in scores:
            print(f"{named.name} score of {sc['method']}: {sc['score']:.3f} (laps finished per cell, {sc['cells']} cells equally "
                  f"weighed, {sc['runs']} runs; mean cross-track {sc['mean_cross_track']:.3f} m)")
    if args.record_failures:
        from airl.evaluation.experiment import record_failures

        paths = record_failures(specs, rows, args.record_failures, progress=not args.quiet)
        print(f"recorded {len(paths)} crashed runs in {args.record_failures} (open one with: rerun FILE.rrd)")
    print(f"{len(rows)} runs; wrote {out}/runs.csv, table.md, travel_distance.png, costmaps.png")
    return 0
