"""How far D and E look from B and A (issue 11's domain shift): at poses along the centre
line, the mean absolute grey-level difference between a frame of the copy and of its
original, against the difference between two noise draws of the original.

    python research/look_difference.py > docs/results/look_difference.md
"""

from __future__ import annotations

import numpy as np

import airl


def main() -> None:
    grey = lambda img: img.astype(np.float64).mean(axis=2)  # noqa: E731
    print("| copy | original | poses | grey-level difference, mean (min) | noise between two frames of the original | min difference / noise |")
    print("| --- | --- | --- | --- | --- | --- |")
    for copy in ("D", "E"):
        c = airl.Track.named(copy)
        base = airl.Track.named(c.copy_of)
        rc, rb = airl.Renderer(c), airl.Renderer(base)
        diffs, noise = [], []
        for k in range(0, len(base.centre), len(base.centre) // 12):
            pose = (float(base.centre[k][0]), float(base.centre[k][1]), float(base.headings[k]))
            b1, b2, f = rb.render(pose, frame=1)[0], rb.render(pose, frame=2)[0], rc.render(pose, frame=1)[0]
            diffs.append(np.abs(grey(b1) - grey(f)).mean())
            noise.append(np.abs(grey(b1) - grey(b2)).mean())
        print(f"| {copy} | {c.copy_of} | {len(diffs)} | {np.mean(diffs):.1f} ({np.min(diffs):.1f}) | {np.mean(noise):.2f} | {np.min(diffs) / np.mean(noise):.1f} |")


if __name__ == "__main__":
    main()
