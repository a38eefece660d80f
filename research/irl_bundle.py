"""A copy of an IRL checkpoint whose JSON carries the planner settings chosen for it on the
validation suite (``airl.learning.irl_model.with_drive_settings``), which the ``irl`` method
then drives with; the tensors are copied byte for byte. This is how a validation choice
becomes the bundled default (figure experiment-irl):

    python research/irl_bundle.py weights/irl-head-looks60k-reg1e-4 \\
        python/airl/weights/irl-head-looks60k-reg1e-4-k10 --set image.coeff=10
"""

from __future__ import annotations

import argparse
import sys

from airl.learning.checkpoint import CheckpointError
from airl.learning.irl_model import with_drive_settings
from airl.settings import checked, parse_settings


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("source", help="the IRL checkpoint (its stem, without .safetensors)")
    ap.add_argument("out", help="the copy's stem")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", required=True,
                    help="a planner setting the copy drives with (repeatable), such as image.coeff=10")
    args = ap.parse_args(argv)
    try:
        drive = checked(parse_settings(args.set), "--set")
        stem = with_drive_settings(args.source, args.out, drive)
    except (ValueError, TypeError, CheckpointError) as e:
        print(f"irl_bundle: {e}", file=sys.stderr)
        return 2
    print(f"wrote {stem}.safetensors and {stem}.json, driving with {drive}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
