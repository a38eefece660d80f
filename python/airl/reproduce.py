"""Every table and figure the README shows: the committed file it comes from and the commands
that make it (``airl reproduce``). Torch-free; a registry, like ``airl.control.methods``.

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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

#: Where the README's records live, relative to the repository root.
RESULTS = "docs/results"
#: A figure's runs so far, carried to another machine (``airl reproduce NAME --carry``).
UNFINISHED = "unfinished"
#: What is carried of a scratch folder: the evaluations' records, from which they resume.
_CARRIED = ("runs.csv", "eval.json", "settings.json")
#: The paths whose change makes other runs: carried runs resume only if these are unchanged.
_CODE = ("rust", "python/airl", "benches", "Cargo.toml", "Cargo.lock", "pyproject.toml")


@dataclass(frozen=True)
class Figure:
    """One README table or figure. ``steps`` are shell-like command lines run from the
    repository root; ``{out}`` is the folder of the committed files (``docs/results``, or the
    quick run's own), ``{work}`` a scratch folder for intermediate runs. A step ``cp A B``
    copies a file; ``CMD > FILE`` writes the command's standard output to FILE."""

    name: str
    summary: str
    files: tuple[str, ...]
    steps: tuple[str, ...] = ()
    quick: tuple[str, ...] = ()
    minutes: float = 0.0
    made_at: str = ""  # a commit, for a record of earlier code that is not re-run
    extra_files: tuple[str, ...] = field(default=())  # outside docs/results (the weights' own record)


FIGURES: dict[str, Figure] = {}


class StepFailed(RuntimeError):
    """A step of a figure exited with a non-zero status."""


def register(figure: Figure) -> Figure:
    if figure.name in FIGURES:
        raise ValueError(f"figure {figure.name!r} is registered twice")
    FIGURES[figure.name] = figure
    return figure


_EVAL = "airl eval --out {work}/eval"
#: The last commit whose default weights were pan-cpu-A with pool3:positive: the records of how
#: the planner and the costmap were chosen for it are records of that code, not re-run.
_PAN_CPU_A = "ece3a9a"
_COLLECT = "airl collect --out data/A20k --tracks A --frames 20000 --seed 0"
# Two episodes of 1000 frames: training holds the last episode out for validation, so one episode would leave nothing.
_COLLECT_QUICK = "airl collect --out {work}/data --tracks A --frames 2000 --seed 0 --episode-seconds 20"

register(Figure(
    "look-difference", "how far D and E look from B and A (grey levels against camera noise)",
    ("look_difference.md",), ("python benches/look_difference.py > {out}/look_difference.md",),
    ("python benches/look_difference.py > {out}/look_difference.md",), 0.2))
register(Figure(
    "bundled-weights", "the bundled E2E network: data, 20 epochs of training on Track A, its loss curve",
    ("figures/training_loss_cpu_A.png",),
    (_COLLECT, "airl train --data data/A20k --out runs/cpu-A20k --preset cpu --epochs 20 --seed 0 --threads 2",
     "cp runs/cpu-A20k/loss.png {out}/figures/training_loss_cpu_A.png",
     "airl export runs/cpu-A20k/best --out python/airl/weights/pan-cpu-A"),
    (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --seed 0 --threads 2 --quiet",
     "cp {work}/run/loss.png {out}/figures/training_loss_cpu_A.png"),
    36, extra_files=("python/airl/weights/pan-cpu-A.json",)))
register(Figure(
    "assumption1", "Assumption 1: the forward heatmap's border mass and costmap IoU over the training epochs",
    ("assumption1.csv", "figures/assumption1.png", "figures/heatmap_grid.png"),
    (_COLLECT, "airl train --data data/A20k --out runs/cpu-A20k --preset cpu --epochs 20 --seed 0 --threads 2",
     "airl heatmaps --run runs/cpu-A20k --data data/A20k --out {work}/heatmaps",
     "cp {work}/heatmaps/assumption1.csv {out}/assumption1.csv", "cp {work}/heatmaps/assumption1.png {out}/figures/assumption1.png",
     "cp {work}/heatmaps/heatmap_grid.png {out}/figures/heatmap_grid.png"),
    (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --seed 0 --threads 2 --quiet",
     "airl heatmaps --run {work}/run --data {work}/data --out {work}/heatmaps --frames 8 --quiet",
     "cp {work}/heatmaps/assumption1.csv {out}/assumption1.csv", "cp {work}/heatmaps/assumption1.png {out}/figures/assumption1.png",
     "cp {work}/heatmaps/heatmap_grid.png {out}/figures/heatmap_grid.png"),
    38))
register(Figure(
    "forward-vs-lrp", "forward against LRP backward heatmaps: time per image and border mass, bundled network",
    ("forward_vs_backward.json",),
    (_COLLECT, "python benches/forward_vs_lrp.py --data data/A20k --out {out}/forward_vs_backward.json"),
    (_COLLECT_QUICK, "python benches/forward_vs_lrp.py --data {work}/data --frames 4 --out {out}/forward_vs_backward.json"),
    2))
register(Figure(
    "acp-weights", "the bundled ACP baseline, trained on Track A's labels", (),
    (_COLLECT, "airl train-acp --data data/A20k --out runs/acp-A --epochs 3 --seed 0",
     "cp runs/acp-A/acp.safetensors python/airl/weights/acp-A.safetensors", "cp runs/acp-A/acp.json python/airl/weights/acp-A.json"),
    (_COLLECT_QUICK, "airl train-acp --data {work}/data --out {work}/acp --epochs 1 --seed 0"),
    9, extra_files=("python/airl/weights/acp-A.json",)))
_TUNE = "python benches/planner_tuning.py --out {work}/"
register(Figure(
    "planner-tuning", "the image planner's settings, chosen on tuning starts (base seed 1) of A, random:100 and random:101",
    ("planner_tuning_table.md", "planner_tuning_runs.csv"),
    (_TUNE + "oracle --methods oracle --attempts 4 --variants point body body+ess100 body+ess400 body+iter2 body+delay1 "
     "body+memory10 body+dynamic --csv {work}/s1.csv",
     _TUNE + "airl --methods airl --attempts 4 --variants point body point+ess100 point+ess400 point+iter2 point+delay1 "
     "point+memory10 point+dynamic --csv {work}/s2.csv",
     _TUNE + "oracle --methods oracle --tracks A random:100 random:101 --attempts 8 --variants body body+ess400 body+iter2 "
     "body+iter2+ess400=footprint=1,iterations=2,target_ess=400 --csv {work}/s3.csv",
     _TUNE + "airl --methods airl --tracks A --attempts 8 --variants point+iter2 point+ess400 "
     "point+iter2+ess400=footprint=0,iterations=2,target_ess=400 point+iter2+delay1=footprint=0,iterations=2,delay_steps=1 "
     "--csv {work}/s4.csv",
     _TUNE + "acp --methods acp --tracks A --attempts 4 --variants point body body+ess400 --csv {work}/s5.csv",
     "python benches/planner_tuning.py --table-from {work}/s1.csv {work}/s2.csv {work}/s3.csv {work}/s4.csv {work}/s5.csv "
     "--csv {out}/planner_tuning_runs.csv --markdown {out}/planner_tuning_table.md"),
    (_TUNE + "t --methods oracle airl --attempts 1 --variants point body+ess400 --csv {out}/planner_tuning_runs.csv "
     "--markdown {out}/planner_tuning_table.md",),
    45, made_at=_PAN_CPU_A))
register(Figure(
    "ablation", "AIRL's layer and binarisation rule, chosen on tuning starts (base seed 1) of Track A",
    ("ablation.md", "ablation_runs.csv"),
    (_EVAL + " --tracks A --attempts 10 --laps 1 --seed 1 --methods " + " ".join(
        f"airl:{layer}:{rule}" for layer in ("conv4", "conv6", "pool3") for rule in ("positive", "adaptive", "otsu")),
     "cp {work}/eval/runs.csv {out}/ablation_runs.csv", "cp {work}/eval/table.md {out}/ablation.md"),
    (_EVAL + " --tracks A --attempts 1 --laps 0.15 --seed 1 --methods airl:conv6:positive airl:pool3:positive",
     "cp {work}/eval/runs.csv {out}/ablation_runs.csv", "cp {work}/eval/table.md {out}/ablation.md"),
    11, made_at=_PAN_CPU_A))
register(Figure(
    "outside-image", "the cost of predicted points outside the image (0, 1, 3), on tuning starts of Track A",
    ("outside_image.md", "outside_image_runs.csv"),
    ("python benches/planner_tuning.py --out {work} --methods airl acp --tracks A --attempts 10 --variants outside0=outside_cost=0 "
     "outside1=outside_cost=1 outside3=outside_cost=3 --markdown {out}/outside_image.md --csv {out}/outside_image_runs.csv",),
    ("python benches/planner_tuning.py --out {work} --methods airl --tracks A --attempts 1 --variants outside0=outside_cost=0 "
     "outside1=outside_cost=1 --markdown {out}/outside_image.md --csv {out}/outside_image_runs.csv",),
    11, made_at=_PAN_CPU_A))
register(Figure(
    "temperature", "a fixed MPPI temperature (lambda 1, 3, 10, 30; target ESS off) for AIRL, on tuning starts of Track A",
    ("temperature.md", "temperature_runs.csv"),
    ("python benches/planner_tuning.py --out {work} --methods airl --tracks A --attempts 4 --variants "
     + " ".join(f"lambda{t}=footprint=0,target_ess=0,temperature={t}" for t in (1, 3, 10, 30))
     + " --markdown {out}/temperature.md --csv {out}/temperature_runs.csv",),
    ("python benches/planner_tuning.py --out {work} --methods airl --tracks A --attempts 1 --variants "
     "lambda1=footprint=0,target_ess=0,temperature=1 --markdown {out}/temperature.md --csv {out}/temperature_runs.csv",),
    3, made_at=_PAN_CPU_A))
#: The paper's protocol beside ours in the final re-run (docs/looks.md): the bundled networks
#: trained on Track A alone, each with the reading it was chosen with.
_A_ONLY = "airl:pool3:positive:pan-cpu-A e2e:pan-cpu-A acp:acp-A"
_TEST = " --tracks A B C D E random:7 --attempts 20 --laps 1"
#: The first steps of the experiment and the ladder (ours), also records of their own.
_EXPERIMENT_OURS = _EVAL + " --methods airl acp e2e" + _TEST
_LADDER_OURS = _EVAL + " --methods airl acp e2e --tracks B random:7 --shift 0 1 2 3 4 --attempts 10 --laps 1"


def _experiment_copies(suffix: str) -> tuple[str, ...]:
    """The steps that copy an experiment's runs, table and travel figure, named with ``suffix``."""
    return (f"cp {{work}}/eval/runs.csv {{out}}/eval{suffix}_runs.csv", f"cp {{work}}/eval/table.md {{out}}/eval{suffix}_table.md",
            f"cp {{work}}/eval/travel_distance.png {{out}}/figures/travel_distance{suffix}.png")


_EXPERIMENT_COPIES = _experiment_copies("") + ("cp {work}/eval/costmaps.png {out}/figures/costmaps.png",)
register(Figure(
    "experiment", "the paper's experiment, both protocols: across looks (airl, acp, e2e) and A only (the paper's), with the "
    "expert and the oracle, on A-E and random:7, 20 starts each way, one-lap cap",
    ("eval_runs.csv", "eval_table.md", "figures/travel_distance.png", "figures/costmaps.png"),
    # In three steps, each extending the one before: the vision methods of ours first, then the
    # paper's protocol, then the expert and the oracle (a figure carried part-way has its
    # answers first).
    (_EXPERIMENT_OURS,
     _EVAL + " --methods airl acp e2e " + _A_ONLY + _TEST,
     _EVAL + " --methods airl acp e2e " + _A_ONLY + " expert oracle" + _TEST) + _EXPERIMENT_COPIES,
    (_EVAL + " --methods airl acp e2e e2e:pan-cpu-A expert oracle --tracks A B C D E random:7 --attempts 1 --laps 0.15",)
    + _EXPERIMENT_COPIES,
    330))
register(Figure(
    "clean-starts", "the experiment's Track A rows on the starts no setting was ever chosen on (attempts 10-19)",
    ("eval_A_clean.md",),
    ("python benches/subset_table.py {out}/eval_runs.csv --tracks A --first-attempt 10 --markdown {out}/eval_A_clean.md",),
    ("python benches/subset_table.py docs/results/eval_runs.csv --tracks A --first-attempt 10 --markdown {out}/eval_A_clean.md",),
    0.1))
register(Figure(
    # The experiment's first step as a record of its own, so today's defaults have a test
    # table while the rest of the experiment runs across sessions; its runs are the
    # experiment's (the same starts and seed), so the full figure reproduces them.
    "experiment-ours", "the experiment's first step: ours (airl, acp, e2e, trained across looks) on A-E and random:7, "
    "20 starts each way, one-lap cap",
    ("eval_ours_runs.csv", "eval_ours_table.md", "figures/travel_distance_ours.png"),
    (_EXPERIMENT_OURS,) + _experiment_copies("_ours"),
    (_EVAL + " --methods airl acp e2e --tracks B C --attempts 1 --laps 0.15",) + _experiment_copies("_ours"),
    110))
register(Figure(
    # The experiment's second step alone: its runs equal the experiment's, row for row.
    "experiment-a-only", "the experiment's second step: the paper's protocol (AIRL of pan-cpu-A at pool3:positive, "
    "E2E IL of pan-cpu-A, acp-A; all trained on A alone) on A-E and random:7, 20 starts each way, one-lap cap",
    ("eval_a_only_runs.csv", "eval_a_only_table.md", "figures/travel_distance_a_only.png"),
    (_EVAL + " --methods " + _A_ONLY + _TEST,) + _experiment_copies("_a_only"),
    (_EVAL + " --methods " + _A_ONLY + " --tracks B C --attempts 1 --laps 0.15",) + _experiment_copies("_a_only"),
    110))
register(Figure(
    "crash-places", "where on each closed test track the runs of experiment-ours crashed (arc length), beside the turns",
    ("crash_places.md",),
    ("python benches/crash_places.py {out}/eval_ours_runs.csv --methods airl acp e2e --tracks A B D E random:7 "
     "--markdown {out}/crash_places.md",),
    ("python benches/crash_places.py docs/results/eval_ours_runs.csv --methods airl --tracks B --markdown {out}/crash_places.md",),
    0.5))
register(Figure(
    "crash-frames-test", "the costmaps AIRL's closed loop met on B, three starts each way (experiment-ours' attempts 0-2): "
    "recall and lane false cost over each run and its last second",
    ("crash_frames_test_runs.csv", "crash_frames_test.md"),
    ("python benches/crash_frames.py --methods airl --tracks B --attempts 3 --seed 0 --csv {work}/runs.csv "
     "--markdown {out}/crash_frames_test.md", "cp {work}/runs.csv {out}/crash_frames_test_runs.csv"),
    ("python benches/crash_frames.py --methods airl --tracks B --attempts 1 --laps 0.1 --seed 0 --csv {work}/runs.csv "
     "--markdown {out}/crash_frames_test.md", "cp {work}/runs.csv {out}/crash_frames_test_runs.csv"),
    2))
_SIDES = "python benches/costmap_sides.py --runs {out}/eval_ours_runs.csv --markdown {out}/costmap_sides.md --csv {out}/costmap_sides.csv "
register(Figure(
    "costmap-sides", "AIRL's costmap by image half and direction (the offline score drives counter-clockwise only), "
    "beside its laps each way in experiment-ours",
    ("costmap_sides.md", "costmap_sides.csv", "figures/costmap_sides.png"),
    (_SIDES + "--png {out}/figures/costmap_sides.png --tracks A B D E random:7 --frames 60",),
    (_SIDES.replace("{out}/eval_ours", "docs/results/eval_ours") + "--png {out}/figures/costmap_sides.png --tracks B --frames 4",),
    3))
register(Figure(
    "oracle-random", "the oracle on two more random tracks (random:8, random:9)",
    ("eval_random_runs.csv", "eval_random_table.md"),
    (_EVAL + " --methods oracle --tracks random:8 random:9 --attempts 20 --laps 1",
     "cp {work}/eval/runs.csv {out}/eval_random_runs.csv", "cp {work}/eval/table.md {out}/eval_random_table.md"),
    (_EVAL + " --methods oracle --tracks random:8 --attempts 1 --laps 0.15",
     "cp {work}/eval/runs.csv {out}/eval_random_runs.csv", "cp {work}/eval/table.md {out}/eval_random_table.md"),
    8))
_SUITE_TUNE = "python benches/suite_tuning.py --out {work}/t "
register(Figure(
    "validation-oracle", "the oracle (the planner before the clearance term) on the ten validation candidates: none dropped",
    ("validation_oracle_runs.csv", "validation_oracle_table.md"),
    (_EVAL + " --methods oracle --tracks " + " ".join(f"random:{s}" for s in range(200, 210)) + " --attempts 2 --laps 1 --seed 1 "
     "--set clearance=0", "cp {work}/eval/runs.csv {out}/validation_oracle_runs.csv", "cp {work}/eval/table.md {out}/validation_oracle_table.md"),
    (_EVAL + " --methods oracle --tracks random:200 --directions ccw --attempts 1 --laps 0.1 --seed 1 --set clearance=0",
     "cp {work}/eval/runs.csv {out}/validation_oracle_runs.csv", "cp {work}/eval/table.md {out}/validation_oracle_table.md"),
    12))
register(Figure(
    "clearance-tuning", "the clearance term's weight and reach, chosen with the oracle on the validation suite (docs/clearance.md)",
    ("clearance_tuning_runs.csv", "clearance_tuning.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --variants none=clearance=0 w1r1.5=clearance=1,clearance.reach=1.5 "
     "w2r2=clearance=2,clearance.reach=2 --csv {out}/clearance_tuning_runs.csv --markdown {out}/clearance_tuning.md",),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants none=clearance=0 "
     "w2r2=clearance=2,clearance.reach=2 --csv {out}/clearance_tuning_runs.csv --markdown {out}/clearance_tuning.md",),
    20))
_STRIDE8 = "speed.desired_speed=8,model=dynamic,speed.coeff=0.3"
register(Figure(
    "clearance-stride", "the clearance term read at every step, every 2nd and every 4th: the oracle on the validation suite at "
    "the tracks' own speeds and at 8 m/s (docs/clearance.md, \"Reading every k-th step\")",
    ("clearance_stride_runs.csv", "clearance_stride.md", "clearance_stride8_runs.csv", "clearance_stride8.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --variants s1=clearance.stride=1 s2=clearance.stride=2 "
     "s4=clearance.stride=4 --csv {out}/clearance_stride_runs.csv --markdown {out}/clearance_stride.md",
     "python benches/suite_tuning.py --out {work}/t8 --methods oracle --shift 0 --attempts 1 --variants "
     f"s1=clearance.stride=1,{_STRIDE8} s2=clearance.stride=2,{_STRIDE8} s4=clearance.stride=4,{_STRIDE8} "
     "--csv {out}/clearance_stride8_runs.csv --markdown {out}/clearance_stride8.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants s1=clearance.stride=1 "
     "s4=clearance.stride=4 --csv {out}/clearance_stride_runs.csv --markdown {out}/clearance_stride.md",
     "python benches/suite_tuning.py --out {work}/t8 --methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 "
     f"--variants s4=clearance.stride=4,{_STRIDE8} --csv {{out}}/clearance_stride8_runs.csv --markdown {{out}}/clearance_stride8.md"),
    35))
register(Figure(
    "clearance-stride-learned", "AIRL and ACP on the validation suite with the clearance term read at every 4th step, against "
    "their stride-1 records (validation-round3, validation-acp): docs/clearance.md, \"Reading every k-th step\"",
    ("clearance_stride_learned_runs.csv", "clearance_stride_learned.md"),
    ("airl eval --suite validation --attempts 1 --out {work}/eval --quiet --methods airl acp --set clearance.stride=4",
     "cp {work}/eval/runs.csv {out}/clearance_stride_learned_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/clearance_stride_learned_runs.csv --markdown {out}/clearance_stride_learned.md"),
    ("airl eval --suite validation --attempts 1 --tracks random:200 --directions ccw --shift 0 --laps 0.1 --out {work}/eval --quiet "
     "--methods acp --set clearance.stride=4", "cp {work}/eval/runs.csv {out}/clearance_stride_learned_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/clearance_stride_learned_runs.csv --markdown {out}/clearance_stride_learned.md"),
    20))
register(Figure(
    "sampler-validation", "the planners' noise, fast against Box-Muller: the oracle on the validation suite, AIRL and ACP on half of it",
    ("sampler_validation_oracle_runs.csv", "sampler_validation_oracle.md", "sampler_validation_vision_runs.csv", "sampler_validation_vision.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --variants box_muller=mppi.sampler=box_muller fast=mppi.sampler=fast "
     "--csv {out}/sampler_validation_oracle_runs.csv --markdown {out}/sampler_validation_oracle.md",
     "python benches/suite_tuning.py --out {work}/v --methods airl acp --tracks random:200 random:201 random:202 random:203 random:204 "
     "--shift 0 --attempts 1 --variants box_muller=mppi.sampler=box_muller fast=mppi.sampler=fast "
     "--csv {out}/sampler_validation_vision_runs.csv --markdown {out}/sampler_validation_vision.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants box_muller=mppi.sampler=box_muller "
     "fast=mppi.sampler=fast --csv {out}/sampler_validation_oracle_runs.csv --markdown {out}/sampler_validation_oracle.md",
     "python benches/suite_tuning.py --out {work}/v --methods airl acp --shift 0 --attempts 1 --tracks random:200 --laps 0.1 "
     "--variants box_muller=mppi.sampler=box_muller fast=mppi.sampler=fast --csv {out}/sampler_validation_vision_runs.csv "
     "--markdown {out}/sampler_validation_vision.md"),
    45))
register(Figure(
    "clearance-learned", "the clearance term for AIRL and ACP, with and without, on half the validation suite (random:200-204)",
    ("clearance_learned_runs.csv", "clearance_learned.md"),
    (_SUITE_TUNE + "--methods airl acp --tracks random:200 random:201 random:202 random:203 random:204 --attempts 1 "
     "--variants none=clearance=0 w2r2=clearance=2,clearance.reach=2 --csv {out}/clearance_learned_runs.csv "
     "--markdown {out}/clearance_learned.md",),
    (_SUITE_TUNE + "--methods airl acp --tracks random:200 --attempts 1 --laps 0.1 --variants none=clearance=0 "
     "w2r2=clearance=2,clearance.reach=2 --csv {out}/clearance_learned_runs.csv --markdown {out}/clearance_learned.md",),
    30))
register(Figure(
    "clearance-cost", "what the clearance term adds to one image-space command: the two commands in turns, and criterion's "
    "figures for both and for the term alone",
    ("clearance_cost.md", "bench_clearance.txt"),
    ("python benches/clearance_cost.py --markdown {out}/clearance_cost.md", "bash benches/bench_clearance.sh {out}/bench_clearance.txt"),
    ("python benches/clearance_cost.py --pairs 20 --markdown {out}/clearance_cost.md",
     "bash benches/bench_clearance.sh {out}/bench_clearance.txt --quick"), 3))
register(Figure(
    # The experiment's oracle rows: today's oracle plans with the clearance term, so the test
    # record is a subset of the experiment's runs, byte for byte.
    "clearance-test", "the oracle with the clearance term on the test tracks A, B, C and random:7, 20 starts each way: "
    "the experiment's oracle rows (D and E: B's and A's geometry, equal by construction)",
    ("clearance_test_runs.csv", "clearance_test_table.md"),
    ("python benches/subset_table.py {out}/eval_runs.csv --methods oracle --tracks A B C random:7 "
     "--csv {out}/clearance_test_runs.csv --markdown {out}/clearance_test_table.md",),
    ("python benches/subset_table.py docs/results/eval_runs.csv --methods oracle --tracks A B C random:7 "
     "--csv {out}/clearance_test_runs.csv --markdown {out}/clearance_test_table.md",),
    0.1))
_LADDER = "python benches/speed_ladder.py --out {work}/l "
register(Figure(
    "speed-ladder", "the oracle at 8 and 6.5 m/s with the clearance term, planning with the kinematic or the dynamic model, "
    "and what limits it on the validation suite",
    ("speed_ladder_runs.csv", "speed_ladder_table.md", "speed_ladder_validation_runs.csv", "speed_ladder_validation.md"),
    (_LADDER + "--rung 8:A,B:20 --rung 8:C,random:7:10 --rung 6.5:A,B,C,random:7:2 --csv {work}/kin.csv --markdown {work}/kin.md",
     _LADDER + "--rung 8:A,B:10 --set model=dynamic --label dynamic --csv {work}/dyn.csv --markdown {work}/dyn.md",
     "python benches/speed_ladder.py --table-from {work}/kin.csv {work}/dyn.csv --csv {out}/speed_ladder_runs.csv "
     "--markdown {out}/speed_ladder_table.md",
     _SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --variants kinematic=speed.desired_speed=8 "
     "T90=speed.desired_speed=8,mppi.horizon=90 crash20=speed.desired_speed=8,crash.coeff=20 "
     "dynamic=speed.desired_speed=8,model=dynamic --csv {out}/speed_ladder_validation_runs.csv --markdown {out}/speed_ladder_validation.md"),
    (_LADDER + "--rung 8:B:1 --laps 0.2 --csv {work}/kin.csv --markdown {work}/kin.md",
     "python benches/speed_ladder.py --table-from {work}/kin.csv --csv {out}/speed_ladder_runs.csv --markdown {out}/speed_ladder_table.md",
     _SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants kinematic=speed.desired_speed=8 "
     "--csv {out}/speed_ladder_validation_runs.csv --markdown {out}/speed_ladder_validation.md"),
    60, made_at="1c54482"))
register(Figure(
    "speed-ladder-8", "the oracle at 8 m/s planning with the dynamic model (midpoint rule): the speed term's coefficient "
    "chosen on the validation suite (1.8, 0.7, 0.3), then A and B with it, and B with the paper's 1.8",
    ("speed_coeff_validation_runs.csv", "speed_coeff_validation.md", "speed_ladder8_runs.csv", "speed_ladder8_table.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 2 --variants c1.8=speed.desired_speed=8,model=dynamic "
     "c0.7=speed.desired_speed=8,model=dynamic,speed.coeff=0.7 c0.3=speed.desired_speed=8,model=dynamic,speed.coeff=0.3 "
     "--csv {out}/speed_coeff_validation_runs.csv --markdown {out}/speed_coeff_validation.md",
     _LADDER + "--rung 8:B:20 --set model=dynamic --label dynamic --csv {work}/dyn.csv --markdown {work}/dyn.md",
     _LADDER + "--rung 8:B,A:20 --set model=dynamic speed.coeff=0.3 --label dynamic+coeff0.3 --csv {work}/dyn03.csv "
     "--markdown {work}/dyn03.md",
     "python benches/speed_ladder.py --table-from {work}/dyn.csv {work}/dyn03.csv --csv {out}/speed_ladder8_runs.csv "
     "--markdown {out}/speed_ladder8_table.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants "
     "c0.3=speed.desired_speed=8,model=dynamic,speed.coeff=0.3 --csv {out}/speed_coeff_validation_runs.csv "
     "--markdown {out}/speed_coeff_validation.md",
     _LADDER + "--rung 8:B:1 --laps 0.2 --set model=dynamic speed.coeff=0.3 --label dynamic+coeff0.3 --csv {work}/dyn03.csv "
     "--markdown {work}/dyn03.md",
     "python benches/speed_ladder.py --table-from {work}/dyn03.csv --csv {out}/speed_ladder8_runs.csv "
     "--markdown {out}/speed_ladder8_table.md"),
    75))
# Issue 32: the data across looks, the readings beyond the kernel mean, the networks on validation (docs/looks.md).
#: The across-looks network's data (docs/looks.md): 60000 frames, 150 episodes.
_COLLECT_LOOKS = "airl collect --out data/looks60k --looks across --frames 60000 --episode-seconds 8 --seed 0"
_LOOKS_TRAIN = ("airl train --data data/looks60k --out runs/cpu-looks60k-aug --preset cpu --epochs 5 --lr 3e-4 --weight-init glorot "
                "--seed 0 --threads 2 --augment")
_KERNELS = "airl kernel-weights {net} --data {data} --layers conv4 pool3"
register(Figure(
    "looks-weights", "the augmented recipe of frames60k-weights on 60k frames drawn across looks (airl collect --looks across: "
    "A and random:1000-1999, shifts 0-4), bundled as pan-cpu-looks60k-aug with its decision weights",
    ("figures/training_loss_cpu_looks60k_aug.png",),
    (_COLLECT_LOOKS, _LOOKS_TRAIN,
     "cp runs/cpu-looks60k-aug/loss.png {out}/figures/training_loss_cpu_looks60k_aug.png",
     "airl export runs/cpu-looks60k-aug/best --out weights/pan-cpu-looks60k-aug",
     _KERNELS.format(net="weights/pan-cpu-looks60k-aug", data="data/looks60k")),
    ("airl collect --out {work}/data --looks across --frames 600 --episode-seconds 2 --seed 0",
     "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --lr 3e-4 --weight-init glorot --seed 0 --threads 2 "
     "--augment --quiet", "cp {work}/run/loss.png {out}/figures/training_loss_cpu_looks60k_aug.png"),
    75, extra_files=("weights/pan-cpu-looks60k-aug.json",)))
register(Figure(
    "acp-looks-weights", "the bundled ACP of the across-looks protocol: ACP's recipe on the across-looks AIRL network's "
    "data (docs/looks.md, \"ACP on the across-looks data\")", (),
    ("airl train-acp --data data/looks60k --out runs/acp-looks60k --epochs 3 --seed 0",
     "cp runs/acp-looks60k/acp.safetensors python/airl/weights/acp-looks60k.safetensors",
     "cp runs/acp-looks60k/acp.json python/airl/weights/acp-looks60k.json"),
    ("airl collect --out {work}/data --looks across --frames 600 --episode-seconds 2 --seed 0",
     "airl train-acp --data {work}/data --out {work}/acp --epochs 1 --seed 0"),
    20, extra_files=("python/airl/weights/acp-looks60k.json",)))
register(Figure(
    "looks-weights-e8", "round 2 of docs/looks.md: the across-looks run of looks-weights extended to 8 epochs in a copy of its "
    "folder (Adam's state and the data order continue), bundled as pan-cpu-looks60k-aug-e8, the default since round 2",
    ("figures/training_loss_cpu_looks60k_aug_e8.png",),
    ("cp -r runs/cpu-looks60k-aug runs/cpu-looks60k-aug-e8", _LOOKS_TRAIN.replace("cpu-looks60k-aug ", "cpu-looks60k-aug-e8 ").replace(
        "--epochs 5", "--epochs 8"), "cp runs/cpu-looks60k-aug-e8/loss.png {out}/figures/training_loss_cpu_looks60k_aug_e8.png",
     "airl export runs/cpu-looks60k-aug-e8/best --out python/airl/weights/pan-cpu-looks60k-aug-e8"),
    ("airl collect --out {work}/data --looks across --frames 600 --episode-seconds 2 --seed 0",
     "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --lr 3e-4 --weight-init glorot --seed 0 --threads 2 "
     "--augment --quiet", "airl train --data {work}/data --out {work}/run --preset cpu --epochs 2 --lr 3e-4 --weight-init glorot "
     "--seed 0 --threads 2 --augment --quiet", "cp {work}/run/loss.png {out}/figures/training_loss_cpu_looks60k_aug_e8.png"),
    45, extra_files=("python/airl/weights/pan-cpu-looks60k-aug-e8.json",)))
register(Figure(
    "kernel-weights", "the decision weights (Taylor criterion, steering) of the A-only networks over 2000 frames of A's training data "
    "(the first 6000 frames of A20k and A60k: the same seed)", (),
    ("airl collect --out data/A6k --tracks A --frames 6000 --seed 0",
     _KERNELS.format(net="weights/pan-cpu-A-aug-dagger", data="data/A6k"),
     _KERNELS.format(net="weights/pan-cpu-A60k-aug", data="data/A6k")),
    (_COLLECT_QUICK, "cp weights/pan-cpu-A-aug-dagger.json weights/pan-cpu-A-aug-dagger.safetensors {work}/",
     _KERNELS.format(net="{work}/pan-cpu-A-aug-dagger", data="{work}/data") + " --frames 50"),
    3, extra_files=("weights/pan-cpu-A-aug-dagger.json", "weights/pan-cpu-A60k-aug.json")))
_READINGS = " ".join(f"airl:::{n} airl:::{n}::weighted airl:conv6::{n}::vbp" for n in ("pan-cpu-A-aug-dagger", "pan-cpu-A60k-aug", "pan-cpu-looks60k-aug"))
register(Figure(
    "costmap-score-readings", "stage 1 of docs/looks.md: the three networks read three ways (kernel mean, decision-weighted, "
    "VisualBackProp), offline on the ten validation tracks", ("costmap_score_readings.csv", "costmap_score_readings.md"),
    (f"airl costmap-score --methods {_READINGS} --tracks " + " ".join(f"random:{s}" for s in range(200, 210)) + " --frames 100 "
     "--out {work}/score --quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_readings.csv",
     "python benches/score_table.py {out}/costmap_score_readings.csv --markdown {out}/costmap_score_readings.md"),
    ("airl costmap-score --methods airl:::pan-cpu-A-aug-dagger::weighted airl:conv6::pan-cpu-A-aug-dagger::vbp --tracks random:200 "
     "--frames 5 --out {work}/score --quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_readings.csv",
     "python benches/score_table.py {out}/costmap_score_readings.csv --markdown {out}/costmap_score_readings.md"),
    5))
register(Figure(
    "validation-networks", "stage 2 of docs/looks.md: the candidates (network and reading) on the validation suite, one start each way",
    ("validation_networks_runs.csv", "validation_networks.md"),
    ("airl eval --suite validation --attempts 1 --out {work}/eval --quiet --methods airl:::pan-cpu-A-aug-dagger "
     "airl:::pan-cpu-A-aug-dagger::weighted airl:::pan-cpu-A60k-aug airl:::pan-cpu-looks60k-aug "
     "airl:::pan-cpu-looks60k-aug::weighted",
     "cp {work}/eval/runs.csv {out}/validation_networks_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_networks_runs.csv --markdown {out}/validation_networks.md"),
    ("airl eval --suite validation --attempts 1 --tracks random:200 --directions ccw --shift 0 --laps 0.1 --out {work}/eval --quiet "
     "--methods airl:::pan-cpu-A-aug-dagger::weighted", "cp {work}/eval/runs.csv {out}/validation_networks_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_networks_runs.csv --markdown {out}/validation_networks.md"),
    40))
register(Figure(
    "validation-networks-2", "round 2 of docs/looks.md: today's default against the across-looks network trained to 8 epochs, "
    "on the validation suite with one start each way (the planner of the rule: the simulator's arithmetic)",
    ("validation_networks2_runs.csv", "validation_networks2.md"),
    ("airl eval --suite validation --attempts 1 --out {work}/eval --quiet --methods airl:::pan-cpu-A-aug-dagger "
     "airl:::pan-cpu-looks60k-aug-e8 --set mppi.arithmetic=exact", "cp {work}/eval/runs.csv {out}/validation_networks2_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_networks2_runs.csv --markdown {out}/validation_networks2.md"),
    ("airl eval --suite validation --attempts 1 --tracks random:200 --directions ccw --shift 0 --laps 0.1 --out {work}/eval --quiet "
     "--methods airl:::pan-cpu-A-aug-dagger --set mppi.arithmetic=exact", "cp {work}/eval/runs.csv {out}/validation_networks2_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_networks2_runs.csv --markdown {out}/validation_networks2.md"),
    25))
register(Figure(
    "validation-acp", "ACP trained on A alone against ACP trained across looks (the default network's data), on the "
    "validation suite with one start each way (docs/looks.md, \"ACP on the across-looks data\")",
    ("validation_acp_runs.csv", "validation_acp.md"),
    ("airl eval --suite validation --attempts 1 --out {work}/eval --quiet --methods acp:acp-A acp:acp-looks60k",
     "cp {work}/eval/runs.csv {out}/validation_acp_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_acp_runs.csv --markdown {out}/validation_acp.md"),
    ("airl eval --suite validation --attempts 1 --tracks random:200 --directions ccw --shift 0 --laps 0.1 --out {work}/eval --quiet "
     "--methods acp:acp-looks60k", "cp {work}/eval/runs.csv {out}/validation_acp_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_acp_runs.csv --markdown {out}/validation_acp.md"),
    20))
register(Figure(
    "costmap-score-acp", "the two ACPs and AIRL's default offline on the ten validation tracks (docs/looks.md, "
    "\"ACP on the across-looks data\")", ("costmap_score_acp.csv", "costmap_score_acp.md"),
    ("airl costmap-score --methods acp:acp-A acp:acp-looks60k airl:conv4+pool3:otsu --tracks " + " ".join(f"random:{s}" for s in range(200, 210))
     + " --frames 100 --out {work}/score --quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_acp.csv",
     "python benches/score_table.py {out}/costmap_score_acp.csv --markdown {out}/costmap_score_acp.md"),
    ("airl costmap-score --methods acp:acp-looks60k --tracks random:200 --frames 5 --out {work}/score --quiet",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_acp.csv",
     "python benches/score_table.py {out}/costmap_score_acp.csv --markdown {out}/costmap_score_acp.md"),
    8))
_ROUND3 = " ".join(f"airl:{layer}:{rule}" for layer in ("conv4", "conv6", "pool3", "conv4+pool3") for rule in ("otsu", "positive"))
register(Figure(
    "costmap-score-round3", "round 3 of docs/looks.md, stage 1: the default network read at four layers and two rules, offline "
    "on the ten validation tracks", ("costmap_score_round3.csv", "costmap_score_round3.md"),
    (f"airl costmap-score --methods {_ROUND3} --tracks " + " ".join(f"random:{s}" for s in range(200, 210))
     + " --frames 100 --out {work}/score --quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_round3.csv",
     "python benches/score_table.py {out}/costmap_score_round3.csv --markdown {out}/costmap_score_round3.md"),
    ("airl costmap-score --methods airl:pool3:otsu --tracks random:200 --frames 5 --out {work}/score --quiet",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_round3.csv",
     "python benches/score_table.py {out}/costmap_score_round3.csv --markdown {out}/costmap_score_round3.md"),
    8))
register(Figure(
    "validation-round3", "round 3 of docs/looks.md, stage 2: today's reading of the default network and stage 1's two on the "
    "validation suite, one start each way", ("validation_round3_runs.csv", "validation_round3.md"),
    ("airl eval --suite validation --attempts 1 --out {work}/eval --quiet --methods airl:conv4+pool3:otsu airl:pool3:otsu airl:conv4:otsu",
     "cp {work}/eval/runs.csv {out}/validation_round3_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_round3_runs.csv --markdown {out}/validation_round3.md"),
    ("airl eval --suite validation --attempts 1 --tracks random:200 --directions ccw --shift 0 --laps 0.1 --out {work}/eval --quiet "
     "--methods airl:pool3:otsu", "cp {work}/eval/runs.csv {out}/validation_round3_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_round3_runs.csv --markdown {out}/validation_round3.md"),
    30))
_ROUND4 = "airl airl::::::subtract airl::::::standardise"
_VALIDATION_TRACKS = " ".join(f"random:{s}" for s in range(200, 210))
register(Figure(
    "heatmap-baseline", "round 4 of docs/looks.md: the default network's per-pixel heatmap baseline at pool3 (mean and spread over "
    "2000 frames of its training data), stored in its JSON", (),
    (_COLLECT_LOOKS,
     "airl heatmap-baseline python/airl/weights/pan-cpu-looks60k-aug-e8 --data data/looks60k --layers pool3"),
    ("airl collect --out {work}/data --looks across --frames 200 --episode-seconds 2 --seed 0",
     "cp python/airl/weights/pan-cpu-looks60k-aug-e8.json python/airl/weights/pan-cpu-looks60k-aug-e8.safetensors {work}/",
     "airl heatmap-baseline {work}/pan-cpu-looks60k-aug-e8 --data {work}/data --layers pool3 --frames 50"),
    1, extra_files=("python/airl/weights/pan-cpu-looks60k-aug-e8.json",)))
register(Figure(
    "costmap-score-round4", "round 4 of docs/looks.md, stage 1: the default reading with and without the per-pixel baseline, "
    "offline on the ten validation tracks", ("costmap_score_round4.csv", "costmap_score_round4.md"),
    (f"airl costmap-score --methods {_ROUND4} --tracks {_VALIDATION_TRACKS} --frames 100 --out {{work}}/score --quiet",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_round4.csv",
     "python benches/score_table.py {out}/costmap_score_round4.csv --markdown {out}/costmap_score_round4.md"),
    (f"airl costmap-score --methods {_ROUND4} --tracks random:200 --frames 5 --out {{work}}/score --quiet",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_round4.csv",
     "python benches/score_table.py {out}/costmap_score_round4.csv --markdown {out}/costmap_score_round4.md"),
    6))
register(Figure(
    "validation-round4", "round 4 of docs/looks.md, stage 2: the per-pixel baseline subtracted, on the validation suite, one start "
    "each way (today's reading: validation-round3's airl:pool3:otsu)", ("validation_round4_runs.csv", "validation_round4.md"),
    # Stage 1 let subtract through (lane false cost 0.142); standardise marked 0.197 of the lane.
    ("airl eval --suite validation --attempts 1 --out {work}/eval --quiet --methods airl::::::subtract",
     "cp {work}/eval/runs.csv {out}/validation_round4_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_round4_runs.csv --markdown {out}/validation_round4.md"),
    ("airl eval --suite validation --attempts 1 --tracks random:200 --directions ccw --shift 0 --laps 0.1 --out {work}/eval --quiet "
     "--methods airl::::::subtract", "cp {work}/eval/runs.csv {out}/validation_round4_runs.csv",
     "python benches/suite_tuning.py --table-from {out}/validation_round4_runs.csv --markdown {out}/validation_round4.md"),
    20))
register(Figure(
    "test-preview", "after round 2's choice, a first look at the test suite: the new default and the previous one with today's "
    "planner, 2 starts each way (48 runs; the experiment has 20)", ("test_preview_runs.csv", "test_preview_table.md"),
    ("airl eval --suite test --attempts 2 --out {work}/eval --quiet --methods airl airl:::pan-cpu-A-aug-dagger",
     "cp {work}/eval/runs.csv {out}/test_preview_runs.csv", "cp {work}/eval/table.md {out}/test_preview_table.md"),
    ("airl eval --suite test --tracks B --directions ccw --attempts 1 --laps 0.1 --out {work}/eval --quiet --methods airl",
     "cp {work}/eval/runs.csv {out}/test_preview_runs.csv", "cp {work}/eval/table.md {out}/test_preview_table.md"),
    25))
register(Figure(
    "ladder", "the generalisation ladder, both protocols: shifts 0-4 of the look on B and random:7, 10 starts each way",
    ("ladder_runs.csv", "ladder_table.md", "figures/generalisation.png"),
    (_LADDER_OURS,
     _EVAL + " --methods airl acp e2e " + _A_ONLY + " --tracks B random:7 --shift 0 1 2 3 4 --attempts 10 --laps 1",
     "cp {work}/eval/runs.csv {out}/ladder_runs.csv", "cp {work}/eval/table.md {out}/ladder_table.md",
     "cp {work}/eval/generalisation.png {out}/figures/generalisation.png"),
    (_EVAL + " --methods airl acp --tracks B --shift 0 4 --attempts 1 --laps 0.15",
     "cp {work}/eval/runs.csv {out}/ladder_runs.csv", "cp {work}/eval/table.md {out}/ladder_table.md",
     "cp {work}/eval/generalisation.png {out}/figures/generalisation.png"),
    190))
register(Figure(
    # The ladder's first step as a record of its own, as experiment-ours is the experiment's.
    "ladder-ours", "the ladder's first step: ours (airl, acp, e2e, trained across looks), shifts 0-4 of the look on B and "
    "random:7, 10 starts each way",
    ("ladder_ours_runs.csv", "ladder_ours_table.md", "figures/generalisation_ours.png"),
    (_LADDER_OURS,
     "cp {work}/eval/runs.csv {out}/ladder_ours_runs.csv", "cp {work}/eval/table.md {out}/ladder_ours_table.md",
     "cp {work}/eval/generalisation.png {out}/figures/generalisation_ours.png"),
    (_EVAL + " --methods airl acp --tracks B --shift 0 4 --attempts 1 --laps 0.15",
     "cp {work}/eval/runs.csv {out}/ladder_ours_runs.csv", "cp {work}/eval/table.md {out}/ladder_ours_table.md",
     "cp {work}/eval/generalisation.png {out}/figures/generalisation_ours.png"),
    75))
register(Figure(
    "costmap-score", "the offline costmap score along the expert's path: precision, recall, IoU, border mass",
    ("costmap_score.csv", "figures/costmap_score.png"),
    ("airl costmap-score --methods airl acp oracle airl:pool3:positive:pan-cpu-A acp:acp-A --tracks A B C D E random:7 --frames 200 "
     "--out {work}/score",
     "cp {work}/score/costmap_score.csv {out}/costmap_score.csv", "cp {work}/score/costmap_score.png {out}/figures/costmap_score.png"),
    ("airl costmap-score --methods airl oracle --tracks B --frames 5 --out {work}/score --quiet",
     "cp {work}/score/costmap_score.csv {out}/costmap_score.csv", "cp {work}/score/costmap_score.png {out}/figures/costmap_score.png"),
    0.4))
register(Figure(
    "costmap-score-ladder", "the offline costmap score on B at shifts 0-4 of its look",
    ("costmap_score_ladder.csv", "figures/costmap_score_ladder.png"),
    ("airl costmap-score --methods airl acp oracle airl:pool3:positive:pan-cpu-A acp:acp-A --tracks B --shift 0 1 2 3 4 --frames 200 "
     "--out {work}/score",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_ladder.csv",
     "cp {work}/score/costmap_score.png {out}/figures/costmap_score_ladder.png"),
    ("airl costmap-score --methods airl oracle --tracks B --shift 0 4 --frames 5 --out {work}/score --quiet",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_ladder.csv",
     "cp {work}/score/costmap_score.png {out}/figures/costmap_score_ladder.png"),
    0.3))
register(Figure(
    "bench-mppi", "MPPI's command, criterion: image and world mode, kinematic and dynamic, footprint",
    ("bench_mppi.txt",), ("bash benches/bench_mppi.sh {out}/bench_mppi.txt",),
    ("bash benches/bench_mppi.sh {out}/bench_mppi.txt --quick",), 8))
register(Figure(
    "machine-calibration", "the speed records' code (7e0240b) built and run on the machine of 2026-12-20 beside today's, in turns: "
    "how much slower that machine is (its commands are in the file)",
    ("machine_calibration.md",), (), (), 12, made_at="6a88399"))
register(Figure(
    "kernel-loop", "the rollout loop's instructions per sample-step, per cycle, and its share of the vector ports' peak (needs perf)",
    ("kernel_loop.md",), ("python benches/kernel_loop.py --markdown {out}/kernel_loop.md",),
    ("python benches/kernel_loop.py --calls 200 --markdown {out}/kernel_loop.md",), 1))
register(Figure(
    "bench-dynamics", "each piece of a rollout alone, per sample-step (criterion)",
    ("bench_dynamics_camera.txt",), ("cargo bench --bench dynamics_camera > {out}/bench_dynamics_camera.txt",),
    ("cargo bench --bench dynamics_camera -- --quick > {out}/bench_dynamics_camera.txt",), 4))
register(Figure(
    "bench-render", "first-person frames per second on C, A and E (criterion)",
    ("bench_render.txt",), ("cargo bench --bench render > {out}/bench_render.txt",),
    ("cargo bench --bench render -- --quick > {out}/bench_render.txt",), 3))
register(Figure(
    "bench-python", "MPPI from Python, the methods' planners, and pytorch-mppi on the same problem",
    ("bench_python.md",), ("python benches/bench_python.py --markdown {out}/bench_python.md",),
    ("python benches/bench_python.py --repeats 3 --markdown {out}/bench_python.md",), 3))
register(Figure(
    "bench-integrators", "the dynamic model's integrators side by side: evaluations, horizon error, command time",
    ("bench_integrators.md",), ("python benches/bench_integrators.py --markdown {out}/bench_integrators.md",),
    ("python benches/bench_integrators.py --repeats 3 --markdown {out}/bench_integrators.md",), 1))
register(Figure(
    "bench-costmap", "the costmap extractor, the network up to the layer, LRP and a training step",
    ("bench_costmap.md",), ("python benches/bench_costmap.py --markdown {out}/bench_costmap.md",),
    ("python benches/bench_costmap.py --calls 5 --markdown {out}/bench_costmap.md",), 3))
register(Figure(
    "latency", "the 50 Hz loop's controller latency per stage, AIRL and ACP on Track B",
    ("latency_drive.md", "latency_drive_torch2.md", "latency_drive_load.md"),
    ("python benches/latency_drive.py --runs 3 --markdown {out}/latency_drive.md",
     "python benches/latency_drive.py --methods airl --runs 3 --torch-threads 2 --markdown {out}/latency_drive_torch2.md",
     "python benches/latency_drive.py --runs 3 --load 1 --markdown {out}/latency_drive_load.md"),
    ("python benches/latency_drive.py --runs 1 --seconds 2 --markdown {out}/latency_drive.md",
     "python benches/latency_drive.py --methods airl --runs 1 --seconds 2 --torch-threads 2 --markdown {out}/latency_drive_torch2.md",
     "python benches/latency_drive.py --methods airl --runs 1 --seconds 2 --load 1 --markdown {out}/latency_drive_load.md"), 5))
register(Figure(
    "expert-laps", "the map expert: 10 laps of every preset in both directions",
    ("expert_laps.md",), ("python benches/expert_laps.py --markdown {out}/expert_laps.md",),
    ("python benches/expert_laps.py --laps 1 --samples 256 --markdown {out}/expert_laps.md",), 6))
register(Figure(
    "top-down-world", "bring your own world: a drawn ribbon road, 96x96 top-down camera, collect, train, extract and drive",
    ("top_down_world.json", "figures/top_down_world.png"),
    ("python examples/top_down_world.py --out {work}/world --quiet", "cp {work}/world/report.json {out}/top_down_world.json",
     "cp {work}/world/costmaps.png {out}/figures/top_down_world.png"),
    ("python examples/top_down_world.py --out {work}/world --quiet --episodes 6 --steps 150 --epochs 2 --seconds 6 --tune-seconds 2",
     "cp {work}/world/report.json {out}/top_down_world.json", "cp {work}/world/costmaps.png {out}/figures/top_down_world.png"),
    2.5))
_AUG_TRAIN = ("airl train --data data/A20k --out runs/cpu-A20k-aug --preset cpu --epochs 16 --lr 3e-4 --weight-init glorot "
              "--seed 0 --threads 2 --augment")
register(Figure(
    "augmented-weights", "the E2E network trained with photometric augmentation (Glorot init, lr 3e-4, 16 epochs), bundled as pan-cpu-A-aug",
    ("figures/training_loss_cpu_A_aug.png",),
    (_COLLECT, _AUG_TRAIN, "cp runs/cpu-A20k-aug/loss.png {out}/figures/training_loss_cpu_A_aug.png",
     "airl export runs/cpu-A20k-aug/best --out weights/pan-cpu-A-aug"),
    (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --lr 3e-4 --weight-init glorot --seed 0 "
     "--threads 2 --augment --quiet", "cp {work}/run/loss.png {out}/figures/training_loss_cpu_A_aug.png"),
    32, extra_files=("weights/pan-cpu-A-aug.json",)))
register(Figure(
    "alive-units", "how much of each image layer fires: the bundled networks on held-out frames of A",
    ("alive_units.md",),
    (_COLLECT, "python benches/alive_units.py pan-cpu-A pan-cpu-A-aug pan-cpu-A-glorot pan-cpu-A-aug-dagger --data data/A20k "
     "--markdown {out}/alive_units.md"),
    (_COLLECT_QUICK, "python benches/alive_units.py pan-cpu-A pan-cpu-A-aug-dagger --data {work}/data --markdown {out}/alive_units.md"),
    1))
register(Figure(
    "width-cost", "the costmap stage and a training step at widths 0.25, 0.5 and 1.0",
    ("width_cost.md",), ("python benches/width_cost.py --markdown {out}/width_cost.md",),
    ("python benches/width_cost.py --calls 5 --steps 1 --markdown {out}/width_cost.md",), 2))
_RULES = " ".join(f"airl:{layer}:{rule}" for layer in ("conv4", "conv6", "pool3", "conv6+pool3", "conv4+pool3")
                  for rule in ("positive", "otsu", "triangle", "adaptive", "literal"))
_RULES += " " + " ".join(f"airl:{layer}:{rule}::auto" for layer in ("conv6", "pool3", "conv6+pool3") for rule in ("positive", "otsu", "triangle"))
_RULES_AUG = " ".join(f"airl:{layer}:{rule}:pan-cpu-A-aug" for layer in ("conv4", "conv6", "pool3", "conv4+pool3")
                      for rule in ("positive", "otsu", "triangle"))
register(Figure(
    "costmap-score-tuning", "the offline costmap score of every layer, rule and polarity, both bundled networks, on tuning frames "
    "(seed 1; A, random:100, random:101 at shifts 0 and 2)",
    ("costmap_score_tuning.csv", "costmap_score_tuning.md"),
    ("airl costmap-score --methods " + _RULES + " " + _RULES_AUG + " --tracks A random:100 random:101 --shift 0 2 --frames 100 "
     "--seed 1 --out {work}/score", "cp {work}/score/costmap_score.csv {out}/costmap_score_tuning.csv",
     "python benches/score_table.py {out}/costmap_score_tuning.csv --sort iou --markdown {out}/costmap_score_tuning.md"),
    ("airl costmap-score --methods airl:pool3:positive airl:conv4+pool3:otsu::auto --tracks random:100 --frames 5 --seed 1 "
     "--out {work}/score --quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_tuning.csv",
     "python benches/score_table.py {out}/costmap_score_tuning.csv --sort iou --markdown {out}/costmap_score_tuning.md"),
    5, made_at=_PAN_CPU_A))
_HEATMAP_TUNING = ("airl airl:conv4+pool3:otsu airl:pool3:triangle::auto airl:conv6+pool3:triangle::auto airl:pool3:otsu:pan-cpu-A-aug "
                   "airl:conv4+pool3:otsu:pan-cpu-A-aug e2e e2e:pan-cpu-A-aug")
register(Figure(
    "heatmap-tuning", "the best costmap variants of the tuning score, and both networks' E2E, in closed loop on tuning starts "
    "(seed 1; A, random:100, random:101 at shifts 0 and 2)",
    ("heatmap_tuning_runs.csv", "heatmap_tuning_table.md"),
    (_EVAL + " --tracks A random:100 random:101 --shift 0 2 --attempts 4 --laps 1 --seed 1 --methods " + _HEATMAP_TUNING,
     "cp {work}/eval/runs.csv {out}/heatmap_tuning_runs.csv", "cp {work}/eval/table.md {out}/heatmap_tuning_table.md"),
    (_EVAL + " --tracks random:100 --attempts 1 --laps 0.15 --seed 1 --methods airl airl:conv4+pool3:otsu:pan-cpu-A-aug",
     "cp {work}/eval/runs.csv {out}/heatmap_tuning_runs.csv", "cp {work}/eval/table.md {out}/heatmap_tuning_table.md"),
    19, made_at=_PAN_CPU_A))
register(Figure(
    "augmented-test", "the variant the tuning chose (the augmented network's conv4+pool3 heatmap, Otsu) and that network's E2E "
    "on the experiment's first 5 starts each way, beside the experiment's own rows on those starts",
    ("augmented_test_runs.csv", "augmented_test_table.md"),
    (_EVAL + " --tracks A B C D E random:7 --attempts 5 --laps 1 --methods airl:conv4+pool3:otsu:pan-cpu-A-aug e2e:pan-cpu-A-aug",
     "cp {work}/eval/runs.csv {out}/augmented_test_runs.csv", "cp {work}/eval/table.md {out}/augmented_test_table.md"),
    (_EVAL + " --tracks C --attempts 1 --laps 0.15 --methods airl:conv4+pool3:otsu:pan-cpu-A-aug e2e:pan-cpu-A-aug",
     "cp {work}/eval/runs.csv {out}/augmented_test_runs.csv", "cp {work}/eval/table.md {out}/augmented_test_table.md"),
    12, made_at=_PAN_CPU_A))
# augmented-test's comparison rows: the experiment of its day, now in history (the same step,
# full or quick: it reads a committed record).
_BESIDE = ("python benches/subset_table.py docs/results/history/eval_runs_pan_cpu_A.csv --methods airl e2e acp "
           "--last-attempt 4 --markdown {out}/eval_attempts_0_4.md",)
register(Figure(
    "augmented-test-beside", "the experiment's rows on augmented-test's starts (attempts 0-4), from the experiment of its day "
    "(pan-cpu-A, history/eval_runs_pan_cpu_A.csv)",
    ("eval_attempts_0_4.md",), _BESIDE, _BESIDE, 0.1))
register(Figure(
    "costmap-score-augmented", "the offline costmap score of the frozen AIRL and the augmented network's variants on the test "
    "tracks at shifts 0 and 2",
    ("costmap_score_augmented.csv", "costmap_score_augmented.md"),
    ("airl costmap-score --methods airl airl:conv4+pool3:otsu:pan-cpu-A-aug airl:pool3:otsu:pan-cpu-A-aug --tracks B C D E random:7 "
     "--shift 0 2 --frames 100 --out {work}/score", "cp {work}/score/costmap_score.csv {out}/costmap_score_augmented.csv",
     "python benches/score_table.py {out}/costmap_score_augmented.csv --markdown {out}/costmap_score_augmented.md"),
    ("airl costmap-score --methods airl airl:conv4+pool3:otsu:pan-cpu-A-aug --tracks C --frames 5 --out {work}/score --quiet",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_augmented.csv",
     "python benches/score_table.py {out}/costmap_score_augmented.csv --markdown {out}/costmap_score_augmented.md"),
    3, made_at=_PAN_CPU_A))
#: The last commit whose training held DAgger's rounds out for validation (each round one episode, so all of it):
#: dagger-weights' rounds never reached training, and today's code trains on them.
_DAGGER_HELD_OUT = "2b81c95"
_DAGGER_TRAIN = (_AUG_TRAIN.replace("runs/cpu-A20k-aug", "runs/cpu-A20k-aug-dagger")
                 + " --dagger-rounds 2 --dagger-epochs 4 --dagger-frames 3000")
register(Figure(
    "dagger-weights", "the augmented network with two DAgger rounds after its 16 epochs (mixing 0.6, 3000 frames, 4 epochs "
    "each) whose frames were held out for validation, not trained on; bundled as pan-cpu-A-aug-dagger, the default",
    ("figures/training_loss_cpu_A_aug_dagger.png",),
    (_COLLECT, _DAGGER_TRAIN, "cp runs/cpu-A20k-aug-dagger/loss.png {out}/figures/training_loss_cpu_A_aug_dagger.png",
     "airl export runs/cpu-A20k-aug-dagger/best --out weights/pan-cpu-A-aug-dagger"),
    (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --lr 3e-4 --weight-init glorot --seed 0 "
     "--threads 2 --augment --dagger-rounds 1 --dagger-epochs 1 --dagger-frames 200 --quiet",
     "cp {work}/run/loss.png {out}/figures/training_loss_cpu_A_aug_dagger.png"),
    43, made_at=_DAGGER_HELD_OUT, extra_files=("weights/pan-cpu-A-aug-dagger.json",)))
_GLOROT_TRAIN = _AUG_TRAIN.replace("runs/cpu-A20k-aug", "runs/cpu-A20k-glorot").replace(" --augment", "")
register(Figure(
    "glorot-weights", "the augmentation's control: the same init, rate and epochs without augmentation, bundled as pan-cpu-A-glorot",
    ("figures/training_loss_cpu_A_glorot.png",),
    (_COLLECT, _GLOROT_TRAIN, "cp runs/cpu-A20k-glorot/loss.png {out}/figures/training_loss_cpu_A_glorot.png",
     "airl export runs/cpu-A20k-glorot/best --out weights/pan-cpu-A-glorot"),
    (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --lr 3e-4 --weight-init glorot --seed 0 "
     "--threads 2 --quiet", "cp {work}/run/loss.png {out}/figures/training_loss_cpu_A_glorot.png"),
    25, extra_files=("weights/pan-cpu-A-glorot.json",)))
_ROUND2 = ("pan-cpu-A-aug-dagger", "pan-cpu-A-glorot")
_RULES_ROUND2 = " ".join(f"airl:{layer}:{rule}:{net}" for net in _ROUND2 for layer in ("conv4", "conv6", "pool3", "conv4+pool3")
                         for rule in ("positive", "otsu", "triangle"))
register(Figure(
    "costmap-score-dagger", "the offline costmap score of the DAgger network's and the control's layers and rules on tuning frames "
    "(seed 1; A, random:100, random:101 at shifts 0 and 2)",
    ("costmap_score_dagger.csv", "costmap_score_dagger.md"),
    ("airl costmap-score --methods " + _RULES_ROUND2 + " --tracks A random:100 random:101 --shift 0 2 --frames 100 --seed 1 "
     "--out {work}/score", "cp {work}/score/costmap_score.csv {out}/costmap_score_dagger.csv",
     "python benches/score_table.py {out}/costmap_score_dagger.csv --sort iou --markdown {out}/costmap_score_dagger.md"),
    ("airl costmap-score --methods airl:pool3:otsu:pan-cpu-A-glorot airl --tracks random:100 --frames 5 --seed 1 --out {work}/score "
     "--quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_dagger.csv",
     "python benches/score_table.py {out}/costmap_score_dagger.csv --sort iou --markdown {out}/costmap_score_dagger.md"),
    8))
_HEATMAP_TUNING_ROUND2 = " ".join(f"airl:pool3:otsu:{net} airl:conv4+pool3:otsu:{net} e2e:{net}" for net in _ROUND2)
register(Figure(
    "heatmap-tuning-dagger", "the DAgger network and the control in closed loop on the tuning starts of heatmap-tuning, with the "
    "same two variants as the augmented network there and each network's E2E; it chose today's default",
    ("heatmap_tuning_dagger_runs.csv", "heatmap_tuning_dagger_table.md"),
    (_EVAL + " --tracks A random:100 random:101 --shift 0 2 --attempts 4 --laps 1 --seed 1 --methods " + _HEATMAP_TUNING_ROUND2,
     "cp {work}/eval/runs.csv {out}/heatmap_tuning_dagger_runs.csv", "cp {work}/eval/table.md {out}/heatmap_tuning_dagger_table.md"),
    (_EVAL + " --tracks random:100 --attempts 1 --laps 0.15 --seed 1 --methods airl:conv4+pool3:otsu:pan-cpu-A-glorot",
     "cp {work}/eval/runs.csv {out}/heatmap_tuning_dagger_runs.csv", "cp {work}/eval/table.md {out}/heatmap_tuning_dagger_table.md"),
    15))
_W05_TRAIN = ("airl train --data data/A20k --out runs/w05-A20k-aug --width 0.5 --epochs 16 --lr 3e-4 --weight-init glorot "
              "--seed 0 --threads 2 --augment")
register(Figure(
    "width-weights", "the augmented recipe of augmented-weights at width 0.5, the one change, bundled as pan-w05-A-aug",
    ("figures/training_loss_w05_A_aug.png",),
    (_COLLECT, _W05_TRAIN, "cp runs/w05-A20k-aug/loss.png {out}/figures/training_loss_w05_A_aug.png",
     "airl export runs/w05-A20k-aug/best --out weights/pan-w05-A-aug"),
    (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --width 0.5 --epochs 1 --lr 3e-4 --weight-init glorot --seed 0 "
     "--threads 2 --augment --quiet", "cp {work}/run/loss.png {out}/figures/training_loss_w05_A_aug.png"),
    65, extra_files=("weights/pan-w05-A-aug.json",)))


def _net_tuning(stem: str, net: str, summary: str, costmaps: bool = False) -> None:
    """One network on the six tuning cells of heatmap-tuning-dagger: step 8's two variants and its E2E
    (``costmaps``: the eval's first-frame costmaps too)."""
    file_stem = stem.replace("-", "_")
    files = (f"heatmap_tuning_{file_stem}_runs.csv", f"heatmap_tuning_{file_stem}_table.md")
    files += (f"figures/heatmap_tuning_{file_stem}_costmaps.png",) if costmaps else ()
    made = ("runs.csv", "table.md", "costmaps.png")
    copies = tuple(f"cp {{work}}/eval/{src} {{out}}/{dst}" for src, dst in zip(made, files))
    register(Figure(
        f"heatmap-tuning-{stem}", summary, files,
        (_EVAL + " --tracks A random:100 random:101 --shift 0 2 --attempts 4 --laps 1 --seed 1 --methods "
         f"airl:conv4+pool3:otsu:{net} airl:pool3:otsu:{net} e2e:{net}", *copies),
        (_EVAL + f" --tracks random:100 --attempts 1 --laps 0.15 --seed 1 --methods airl:conv4+pool3:otsu:{net}", *copies),
        12))


_net_tuning("width", "pan-w05-A-aug",
            "the width-0.5 network on the tuning cells of heatmap-tuning-dagger: step 8's two variants and its E2E")
# Step 12: DAgger with the rounds' frames in training (dagger-weights' rounds never reached it), from a bundled
# network (its run's optimizer state is not kept), with one more epoch of A's data first: a run takes at least one.
_DAGGER_ROUNDS = "--lr 3e-4 --weight-init glorot --seed 0 --threads 2 --augment --dagger-rounds 2 --dagger-epochs 4 --dagger-frames 3000"
for _stem, _base, _run, _net, _curve, _size, _minutes in (
        ("dagger2", "pan-cpu-A-aug", "cpu-A20k-aug-dagger2", "pan-cpu-A-aug-dagger2", "cpu_A_aug_dagger2", "--preset cpu", 30),
        ("width-dagger", "pan-w05-A-aug", "w05-A20k-aug-dagger", "pan-w05-A-aug-dagger", "w05_A_aug_dagger", "--width 0.5", 60)):
    _loss = f"figures/training_loss_{_curve}.png"
    register(Figure(
        f"{_stem}-weights", f"DAgger as dagger-weights meant it, the rounds' frames in training: {_base}, one more epoch of "
        f"A's data, then two rounds (mixing 0.6, 3000 frames, 4 epochs each), bundled as {_net}", (_loss,),
        (_COLLECT, f"airl train --data data/A20k --out runs/{_run} {_size} --init {_base} --epochs 1 {_DAGGER_ROUNDS}",
         f"cp runs/{_run}/loss.png {{out}}/{_loss}", f"airl export runs/{_run}/best --out weights/{_net}"),
        (_COLLECT_QUICK, f"airl train --data {{work}}/data --out {{work}}/run {_size} --init {_base} --epochs 1 --lr 3e-4 "
         "--seed 0 --threads 2 --augment --dagger-rounds 1 --dagger-epochs 1 --dagger-frames 200 --quiet",
         f"cp {{work}}/run/loss.png {{out}}/{_loss}"),
        _minutes, extra_files=(f"weights/{_net}.json",)))
    _net_tuning(_stem, _net, f"{_net} on the tuning cells of heatmap-tuning-dagger: step 8's two variants and its E2E",
                costmaps=True)
# Step 13: what the rounds changed in the costmap, offline, on the tuning frames and beside them.
_ROUNDS = ("pan-cpu-A-aug", "pan-cpu-A-aug-dagger", "pan-cpu-A-aug-dagger2", "pan-w05-A-aug", "pan-w05-A-aug-dagger")
_RULES_ROUNDS = " ".join(f"airl:{layer}:otsu:{net}" for net in _ROUNDS for layer in ("conv4+pool3", "pool3"))
register(Figure(
    "costmap-score-rounds", "the offline costmap score of step 8's two variants for both step-12 networks and the networks "
    "they started from, on the tuning frames and 0.6 m to either side of them (seed 1; A, random:100, random:101 at shifts 0 "
    "and 2)", ("costmap_score_rounds.csv", "costmap_score_rounds.md"),
    ("airl costmap-score --methods " + _RULES_ROUNDS + " --tracks A random:100 random:101 --shift 0 2 --offset -0.6 0 0.6 "
     "--frames 100 --seed 1 --out {work}/score", "cp {work}/score/costmap_score.csv {out}/costmap_score_rounds.csv",
     "python benches/score_table.py {out}/costmap_score_rounds.csv --markdown {out}/costmap_score_rounds.md"),
    ("airl costmap-score --methods airl:conv4+pool3:otsu:pan-cpu-A-aug-dagger2 --tracks random:100 --offset -0.6 0.6 --frames 5 "
     "--seed 1 --out {work}/score --quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_rounds.csv",
     "python benches/score_table.py {out}/costmap_score_rounds.csv --markdown {out}/costmap_score_rounds.md"),
    10))
register(Figure(
    "crash-frames-rounds", "the costmaps the closed loop met: heatmap-tuning's runs of step 8's two variants for both step-12 "
    "networks and the networks they started from, each step's costmap scored against the truth at the car's pose",
    ("crash_frames_rounds_runs.csv", "crash_frames_rounds.md"),
    ("python benches/crash_frames.py --methods " + _RULES_ROUNDS + " --tracks A random:100 random:101 --shift 0 2 --attempts 4 "
     "--seed 1 --csv {work}/runs.csv --markdown {out}/crash_frames_rounds.md", "cp {work}/runs.csv {out}/crash_frames_rounds_runs.csv"),
    ("python benches/crash_frames.py --methods airl:conv4+pool3:otsu:pan-cpu-A-aug-dagger2 --tracks random:101 --attempts 1 "
     "--laps 0.1 --workers 1 --csv {work}/runs.csv --markdown {out}/crash_frames_rounds.md",
     "cp {work}/runs.csv {out}/crash_frames_rounds_runs.csv"),
    25))
# Step 11: two single changes to augmented-weights' recipe, each bundled and run on the tuning cells.
for _stem, _option, _what in (("erase", "erase=0.5", "occluders"), ("colour", "hue=0.5 saturation=1.0", "colour twice as free")):
    _net, _loss = f"pan-cpu-A-aug-{_stem}", f"figures/training_loss_cpu_A_aug_{_stem}.png"
    register(Figure(
        f"{_stem}-weights", f"the augmented recipe of augmented-weights with {_what} (--augment {_option}), the one change, "
        f"bundled as {_net}", (_loss,),
        (_COLLECT, _AUG_TRAIN.replace("runs/cpu-A20k-aug", f"runs/{_stem}-A20k-aug") + f" {_option}",
         f"cp runs/{_stem}-A20k-aug/loss.png {{out}}/{_loss}", f"airl export runs/{_stem}-A20k-aug/best --out weights/{_net}"),
        (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --lr 3e-4 --weight-init glorot "
         f"--seed 0 --threads 2 --augment {_option} --quiet", f"cp {{work}}/run/loss.png {{out}}/{_loss}"),
        55, extra_files=(f"weights/{_net}.json",)))
    _net_tuning(_stem, _net, f"{_net} on the tuning cells of heatmap-tuning-dagger: step 8's two variants and its E2E",
                costmaps=True)
_TUNE_DAGGER = "python benches/planner_tuning.py --out {work}/t --methods airl --tracks A random:100 random:101 --shift 0 2 --attempts 4 "
_PLANNER_DAGGER = ("current=footprint=0 ess200=target_ess=200 ess800=target_ess=800 iter2=iterations=2 delay1=delay_steps=1 "
                   "memory10=memory=10 outside0=outside_cost=0 outside3=outside_cost=3 body=footprint=1 dynamic=model=dynamic "
                   "lambda10=target_ess=0")
_S4 = "clearance.stride=4"
register(Figure(
    "planner-validation", "the image planner's settings re-made on the validation suite (issue 35): each varied alone against "
    "today's planner, the oracle at shift 0 (docs/planner_tuning.md)",
    ("planner_validation_runs.csv", "planner_validation.md"),
    (_SUITE_TUNE + f"--methods oracle --shift 0 --attempts 1 --variants today={_S4} point={_S4},footprint=0 "
     f"lambda10={_S4},target_ess=0 iter2={_S4},iterations=2 delay1={_S4},delay_steps=1 memory10={_S4},memory=10 "
     f"dynamic={_S4},model=dynamic --csv {{out}}/planner_validation_runs.csv --markdown {{out}}/planner_validation.md",),
    (_SUITE_TUNE + f"--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants today={_S4} "
     f"iter2={_S4},iterations=2 --csv {{out}}/planner_validation_runs.csv --markdown {{out}}/planner_validation.md",),
    45))
_LEARNED = "lambda10=target_ess=0 iter2=iterations=2 delay1=delay_steps=1 memory10=memory=10 dynamic=model=dynamic"
register(Figure(
    "planner-validation-learned", "AIRL's and ACP's rows of the planner re-made on the validation suite (issue 35): each setting "
    "varied alone against the method's own planner, 40 runs each (docs/planner_tuning.md)",
    ("planner_validation_airl_runs.csv", "planner_validation_airl.md", "planner_validation_acp_runs.csv", "planner_validation_acp.md"),
    tuple(f"python benches/suite_tuning.py --out {{work}}/{m} --methods {m} --shift 0 2 --attempts 1 --variants today= {own} {_LEARNED} "
          f"--csv {{out}}/planner_validation_{m}_runs.csv --markdown {{out}}/planner_validation_{m}.md"
          for m, own in (("airl", "body=footprint=1"), ("acp", "point=footprint=0"))),
    tuple(f"python benches/suite_tuning.py --out {{work}}/{m} --methods {m} --tracks random:200 --shift 0 --attempts 1 --laps 0.1 "
          f"--variants today= iter2=iterations=2 --csv {{out}}/planner_validation_{m}_runs.csv --markdown {{out}}/planner_validation_{m}.md"
          for m in ("airl", "acp")),
    90))
register(Figure(
    "planner-tuning-dagger", "AIRL's planner settings and the costmap's border, each varied alone for today's costmap on the tuning "
    "cells of heatmap-tuning-dagger (seed 1; A, random:100, random:101 at shifts 0 and 2)",
    ("planner_tuning_dagger_table.md", "planner_tuning_dagger_runs.csv"),
    (_TUNE_DAGGER + "--variants " + _PLANNER_DAGGER + " --csv {work}/planner.csv",
     _TUNE_DAGGER + "--variants border4=extractor.border=4 border6=extractor.border=6 border16=extractor.border=16 --csv {work}/border.csv",
     "python benches/planner_tuning.py --table-from {work}/planner.csv {work}/border.csv --per-variant "
     "--csv {out}/planner_tuning_dagger_runs.csv --markdown {out}/planner_tuning_dagger_table.md"),
    ("python benches/planner_tuning.py --out {work}/t --methods airl --tracks random:100 --attempts 1 --variants current=footprint=0 "
     "border6=extractor.border=6 --per-variant --csv {out}/planner_tuning_dagger_runs.csv --markdown {out}/planner_tuning_dagger_table.md",),
    25))
register(Figure(
    "islands-tuning", "the costmap's islands option (small cost blobs that touch no side or top edge cleared), beside today's "
    "costmap run again, on the tuning cells of heatmap-tuning-dagger (seed 1; A, random:100, random:101 at shifts 0 and 2)",
    ("islands_tuning_table.md", "islands_tuning_runs.csv"),
    (_TUNE_DAGGER + "--variants current=footprint=0 islands300=extractor.islands=300 islandsall=extractor.islands=20480 "
     "--per-variant --csv {out}/islands_tuning_runs.csv --markdown {out}/islands_tuning_table.md",),
    ("python benches/planner_tuning.py --out {work}/t --methods airl --tracks random:100 --attempts 1 --variants current=footprint=0 "
     "islandsall=extractor.islands=20480 --per-variant --csv {out}/islands_tuning_runs.csv --markdown {out}/islands_tuning_table.md",),
    15))
def _score_islands(score: str) -> tuple[str, ...]:
    """``score`` (an ``airl costmap-score`` line of one method) once per islands setting, each
    row file copied out with its table."""
    return tuple(step for n, v in (("0", 0), ("300", 300), ("all", 20480)) for step in (
        f"{score} --quiet --set extractor.islands={v} --out {{work}}/{n}",
        f"cp {{work}}/{n}/costmap_score.csv {{out}}/costmap_score_islands_{n}.csv",
        f"python benches/score_table.py {{out}}/costmap_score_islands_{n}.csv --markdown {{out}}/costmap_score_islands_{n}.md"))


register(Figure(
    "costmap-score-islands", "the offline score of today's costmap with no island, islands of up to 300 pixels and every island "
    "cleared, on the tuning frames of costmap-score-tuning",
    tuple(f"costmap_score_islands_{n}.{ext}" for n in ("0", "300", "all") for ext in ("csv", "md")),
    _score_islands("airl costmap-score --methods airl --tracks A random:100 random:101 --shift 0 2 --frames 100 --seed 1"),
    _score_islands("airl costmap-score --methods airl --tracks random:100 --frames 5 --seed 1"),
    3))
# Step 15: the augmented recipe on three times the frames of A for about the same gradient steps.
_COLLECT_60K = "airl collect --out data/A60k --tracks A --frames 60000 --seed 0"
register(Figure(
    "frames60k-weights", "the augmented recipe of augmented-weights on 60k frames of A (its 20k and 40k more, the same seed) for "
    "5 epochs, about the gradient steps of its 16 on 20k, bundled as pan-cpu-A60k-aug", ("figures/training_loss_cpu_A60k_aug.png",),
    (_COLLECT_60K, _AUG_TRAIN.replace("data/A20k", "data/A60k").replace("runs/cpu-A20k-aug", "runs/cpu-A60k-aug")
     .replace("--epochs 16", "--epochs 5"), "cp runs/cpu-A60k-aug/loss.png {out}/figures/training_loss_cpu_A60k_aug.png",
     "airl export runs/cpu-A60k-aug/best --out weights/pan-cpu-A60k-aug"),
    (_COLLECT_QUICK, "airl train --data {work}/data --out {work}/run --preset cpu --epochs 1 --lr 3e-4 --weight-init glorot --seed 0 "
     "--threads 2 --augment --quiet", "cp {work}/run/loss.png {out}/figures/training_loss_cpu_A60k_aug.png"),
    50, extra_files=("weights/pan-cpu-A60k-aug.json",)))
_net_tuning("frames60k", "pan-cpu-A60k-aug", "pan-cpu-A60k-aug on the tuning cells of heatmap-tuning-dagger: step 8's two variants "
            "and its E2E", costmaps=True)
register(Figure(
    "costmap-score-frames60k", "the offline costmap score of pan-cpu-A60k-aug's two variants on the tuning frames and 0.6 m to "
    "either side, as costmap-score-rounds scored the networks before it", ("costmap_score_frames60k.csv", "costmap_score_frames60k.md"),
    ("airl costmap-score --methods airl:conv4+pool3:otsu:pan-cpu-A60k-aug airl:pool3:otsu:pan-cpu-A60k-aug --tracks A random:100 "
     "random:101 --shift 0 2 --offset -0.6 0 0.6 --frames 100 --seed 1 --out {work}/score",
     "cp {work}/score/costmap_score.csv {out}/costmap_score_frames60k.csv",
     "python benches/score_table.py {out}/costmap_score_frames60k.csv --markdown {out}/costmap_score_frames60k.md"),
    ("airl costmap-score --methods airl:pool3:otsu:pan-cpu-A60k-aug --tracks random:100 --offset 0.6 --frames 5 --seed 1 "
     "--out {work}/score --quiet", "cp {work}/score/costmap_score.csv {out}/costmap_score_frames60k.csv",
     "python benches/score_table.py {out}/costmap_score_frames60k.csv --markdown {out}/costmap_score_frames60k.md"),
    2))
register(Figure(
    "crash-frames-frames60k", "the costmaps the closed loop met in heatmap-tuning-frames60k's runs of pan-cpu-A60k-aug, as "
    "crash-frames-rounds scored the networks before it", ("crash_frames_frames60k_runs.csv", "crash_frames_frames60k.md"),
    ("python benches/crash_frames.py --methods airl:conv4+pool3:otsu:pan-cpu-A60k-aug airl:pool3:otsu:pan-cpu-A60k-aug --tracks A "
     "random:100 random:101 --shift 0 2 --attempts 4 --seed 1 --csv {work}/runs.csv --markdown {out}/crash_frames_frames60k.md",
     "cp {work}/runs.csv {out}/crash_frames_frames60k_runs.csv"),
    ("python benches/crash_frames.py --methods airl:conv4+pool3:otsu:pan-cpu-A60k-aug --tracks random:101 --attempts 1 --laps 0.1 "
     "--workers 1 --csv {work}/runs.csv --markdown {out}/crash_frames_frames60k.md", "cp {work}/runs.csv {out}/crash_frames_frames60k_runs.csv"),
    10))
register(Figure(
    "costmap-stage", "AIRL's costmap stage in its parts, one torch thread, today's input lookup and max-pool and the code before them in turns",
    ("costmap_stage.md",), ("python benches/costmap_stage.py --markdown {out}/costmap_stage.md",),
    ("python benches/costmap_stage.py --calls 10 --markdown {out}/costmap_stage.md",), 1))
_AB_BUILDS = ("git archive --prefix=before/ -o {work}/before.tar 312f764", "tar -xf {work}/before.tar -C {work}",
              "python -m pip install --no-deps --upgrade --target {work}/before-py {work}/before",
              "python -m pip install --no-deps --upgrade --target {work}/after-py .")
register(Figure(
    "planner-ab-ess", "the planners with the target ESS's estimate (AVX2) against 312f764, the commit before it, in turns",
    ("planner_ab_ess.md",),
    (*_AB_BUILDS, "python benches/planner_ab.py {work}/before-py {work}/after-py --markdown {out}/planner_ab_ess.md"),
    (*_AB_BUILDS, "python benches/planner_ab.py {work}/before-py {work}/after-py --rounds 1 --calls 5 --markdown {out}/planner_ab_ess.md"),
    25))
#: The last commit of the one-crate build (one codegen unit, thin LTO, the rollout kernels' lanes as loops).
_ONE_CRATE = "03a88b7"
_CRITERION_BUILDS = (f"git archive --prefix=before/ -o {{work}}/before.tar {_ONE_CRATE}", "tar -xf {work}/before.tar -C {work}",
                     "cargo bench --no-run --profile release --manifest-path {work}/before/Cargo.toml",
                     "cargo bench --no-run --profile release")
register(Figure(
    "criterion-ab", f"every criterion figure of the build before the workspace ({_ONE_CRATE}) and after, in turns",
    ("criterion_ab.md",),
    (*_CRITERION_BUILDS, "python benches/criterion_ab.py {work}/before/target target --rounds 5 --seconds 2 --markdown {out}/criterion_ab.md"),
    (*_CRITERION_BUILDS, "python benches/criterion_ab.py {work}/before/target target --rounds 1 --seconds 1 --suites mppi "
     "--markdown {out}/criterion_ab.md"), 45))
register(Figure(
    "criterion-aa", "the noise floor of criterion-ab: today's build against itself, in the same turns and rounds",
    ("criterion_aa.md",),
    ("cargo bench --no-run --profile release",
     "python benches/criterion_ab.py target target --rounds 5 --seconds 2 --markdown {out}/criterion_aa.md"), (), 14))
register(Figure(
    "sampler-ab", "the MPPI commands with the planners' fast sampler and with the expert's Box-Muller, one build against itself in turns",
    ("sampler_ab.md",),
    ("cargo bench --no-run --profile release",
     "python benches/criterion_ab.py target target --rounds 3 --seconds 2 --suites mppi --markdown {out}/sampler_ab.md"), (), 12))
register(Figure(
    "arithmetic-validation", "the planners' arithmetic, fast against exact: the oracle on the validation suite at shift 0, AIRL and ACP "
    "on half of it (the exact rows re-run the sampler-validation fast rows bit for bit)",
    ("arithmetic_validation_oracle_runs.csv", "arithmetic_validation_oracle.md", "arithmetic_validation_vision_runs.csv",
     "arithmetic_validation_vision.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --variants exact=mppi.arithmetic=exact fast=mppi.arithmetic=fast "
     "--csv {out}/arithmetic_validation_oracle_runs.csv --markdown {out}/arithmetic_validation_oracle.md",
     "python benches/suite_tuning.py --out {work}/v --methods airl acp --tracks random:200 random:201 random:202 random:203 random:204 "
     "--shift 0 --attempts 1 --variants exact=mppi.arithmetic=exact fast=mppi.arithmetic=fast "
     "--csv {out}/arithmetic_validation_vision_runs.csv --markdown {out}/arithmetic_validation_vision.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants exact=mppi.arithmetic=exact "
     "fast=mppi.arithmetic=fast --csv {out}/arithmetic_validation_oracle_runs.csv --markdown {out}/arithmetic_validation_oracle.md",
     "python benches/suite_tuning.py --out {work}/v --methods airl acp --shift 0 --attempts 1 --tracks random:200 --laps 0.1 "
     "--variants exact=mppi.arithmetic=exact fast=mppi.arithmetic=fast --csv {out}/arithmetic_validation_vision_runs.csv "
     "--markdown {out}/arithmetic_validation_vision.md"),
    45))
register(Figure(
    "midpoint-validation", "the dynamic planner at 8 m/s on the validation suite at shift 0, RK4 against the midpoint rule "
    "(the simulator's arithmetic for both)", ("midpoint_validation_runs.csv", "midpoint_validation.md"),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --variants "
     "rk4=speed.desired_speed=8,model=dynamic,dynamic_integrator=rk4,mppi.arithmetic=exact "
     "midpoint=speed.desired_speed=8,model=dynamic,dynamic_integrator=midpoint,mppi.arithmetic=exact "
     "--csv {out}/midpoint_validation_runs.csv --markdown {out}/midpoint_validation.md",),
    (_SUITE_TUNE + "--methods oracle --shift 0 --attempts 1 --tracks random:200 --laps 0.1 --variants "
     "rk4=speed.desired_speed=8,model=dynamic,dynamic_integrator=rk4 midpoint=speed.desired_speed=8,model=dynamic,dynamic_integrator=midpoint "
     "--csv {out}/midpoint_validation_runs.csv --markdown {out}/midpoint_validation.md",),
    30))
register(Figure(
    "arithmetic-ab", "image-space commands in turns: the planners' arithmetic against the simulator's, and the dynamic planner's "
    "midpoint rule against RK4", ("arithmetic_ab.md",),
    ("python benches/arithmetic_ab.py --pairs 300 --markdown {out}/arithmetic_ab.md",),
    ("python benches/arithmetic_ab.py --pairs 5 --markdown {out}/arithmetic_ab.md",), 2))
register(Figure(
    "costmap-ort", "AIRL's network to its taps in ONNX Runtime (float and int8) against torch, one thread: time, and the "
    "costmaps on validation frames", ("costmap_stage_ort.md",),
    (_COLLECT_LOOKS,
     "python benches/costmap_ort.py --int8 data/looks60k --compile --markdown {out}/costmap_stage_ort.md"),
    ("airl collect --out {work}/data --looks across --frames 200 --episode-seconds 2 --seed 0",
     "python benches/costmap_ort.py --calls 10 --frames 1 --int8 {work}/data --markdown {out}/costmap_stage_ort.md"), 4))
register(Figure(
    "build-time", "how long a fresh clone's build takes: pip install, then cargo test and cargo bench on the same target",
    ("build_time.md",), ("python benches/build_time.py HEAD --markdown {out}/build_time.md",), (), 12))
register(Figure(
    "llvm-time", f"where the one-crate build's time went ({_ONE_CRATE}): LLVM's time trace by function",
    ("llvm_time_one_crate.md",),
    (f"git archive --prefix=trace/ -o {{work}}/trace.tar {_ONE_CRATE}", "tar -xf {work}/trace.tar -C {work}",
     "env RUSTC_BOOTSTRAP=1 cargo rustc --manifest-path {work}/trace/Cargo.toml --release --lib -- -Z llvm-time-trace",
     "python benches/llvm_time.py {work}/trace/target/release/deps --top 4 --markdown {out}/llvm_time_one_crate.md"), (), 16))
register(Figure(
    "llvm-time-core", "where today's core build's time goes: LLVM's time trace by function (a target of its own: the flag changes every fingerprint)",
    ("llvm_time.md",),
    ("env RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR={work}/trace-target cargo rustc -p airl --release --lib -- -Z llvm-time-trace",
     "python benches/llvm_time.py {work}/trace-target/release/deps --top 6 --markdown {out}/llvm_time.md"), (), 6))
# Records of earlier code: the planner and the costmap settings before the tuning starts.
register(Figure(
    "history-experiment-T10-point", "the previous experiment: lambda 10, the CG alone (before the planner's tuning)",
    ("history/eval_runs_T10_point.csv", "history/eval_table_T10_point.md"), made_at="b8430b0"))
register(Figure(
    "history-experiment-T1", "the first experiment, at lambda 1, 16 runs per cell",
    ("history/eval_runs_T1.csv", "history/eval_table_T1.md"), made_at="d99893a"))
register(Figure(
    "history-ablation", "the first layer and rule ablation, on the experiment's own starts (attempts 0-9, seed 0), lambda 10",
    ("history/ablation_A.md", "history/ablation_A_runs.csv", "history/ablation_A_T1.md", "history/ablation_A_T1_runs.csv"),
    made_at="d99893a"))
register(Figure(
    "history-experiment-pan-cpu-A", "the experiment, its Track A clean starts, the ladder and the offline score with the previous "
    "default: pan-cpu-A, pool3:positive",
    ("history/eval_runs_pan_cpu_A.csv", "history/eval_table_pan_cpu_A.md", "history/eval_A_clean_pan_cpu_A.md",
     "history/ladder_runs_pan_cpu_A.csv", "history/ladder_table_pan_cpu_A.md", "history/costmap_score_pan_cpu_A.csv",
     "history/costmap_score_ladder_pan_cpu_A.csv"), made_at=_PAN_CPU_A))
register(Figure(
    "history-clearance-test", "the oracle with the clearance term read at every step on A, B, C and random:7, 20 starts each way "
    "(the clearance term's first test record, before its stride 4)",
    ("history/clearance_test_runs_every_step.csv", "history/clearance_test_table_every_step.md"), made_at="1c54482"))
register(Figure(
    "history-experiment-A-aug-dagger", "the experiment, its Track A clean starts, the ladder and the offline score with the "
    "default before the across-looks network: pan-cpu-A-aug-dagger, conv4+pool3:otsu, the planner before the clearance term",
    ("history/eval_runs_A_aug_dagger.csv", "history/eval_table_A_aug_dagger.md", "history/eval_A_clean_A_aug_dagger.md",
     "history/ladder_runs_A_aug_dagger.csv", "history/ladder_table_A_aug_dagger.md", "history/costmap_score_A_aug_dagger.csv",
     "history/costmap_score_ladder_A_aug_dagger.csv", "history/figures/travel_distance_A_aug_dagger.png",
     "history/figures/generalisation_A_aug_dagger.png", "history/figures/costmap_score_A_aug_dagger.png",
     "history/figures/costmaps_A_aug_dagger.png", "history/eval_random_runs_A_aug_dagger.csv",
     "history/eval_random_table_A_aug_dagger.md"), made_at="78ca7cb"))
register(Figure(
    "spot-runs", "36 short runs on A, C and random:7 that a refactor must leave bit-identical (benches/compare_runs.py)",
    ("spot_runs.csv",),
    ("airl eval --out {work}/spot --methods airl acp e2e expert oracle airl:conv4:adaptive --tracks A C random:7 --attempts 1 --laps 0.15",
     "cp {work}/spot/runs.csv {out}/spot_runs.csv"),
    ("airl eval --out {work}/spot --methods expert --tracks C --attempts 1 --laps 0.15", "cp {work}/spot/runs.csv {out}/spot_runs.csv"),
    2))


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
            done = subprocess.run(argv, cwd=root, stdout=sink if part else None)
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
