"""Speed of the vision loop's matcher (visplan.vision, paper 6.4).

Run: ``python benchmarks/bench_vision.py``. On a 320x240 synthetic frame (a LILY-like "T" amid
random clutter and noise, as in tests/test_vision.py), with models of about 200 points (LILY at
4 m) and larger (scaled to 2.5 m and 1.5 m), prints:

- ``locate`` against ``Canny`` alone (``intensity_edges`` on the same frame, the floor every
  edge-based matcher pays);
- ``find_matches``: the fractional Hausdorff matcher (a dilation by the threshold's disc, a
  coarse-to-fine bound over blocks of translations, exact counts and ``h_K`` where it may
  match) on a precomputed edge map, and ``locate`` (Canny + matcher + grouping) on the frame;
- baseline 1, *brute force*: for every translation, the distances from every translated model
  point to every image edge point, sorted, the K-th value (the test oracle). It costs the same
  for every translation, so it is timed on a random sample of translations and extrapolated to
  all of them (and checked against the matcher on that sample);
- baseline 2, *shift and add*: the same distance map, but the count of model points within the
  threshold accumulated by adding one shifted copy of the thresholded map per model point (the
  direct way, without correlation); timed in full and checked to give the same matches.

Each figure is the best of several runs (wall clock); ``locate`` and ``Canny`` are timed
interleaved, call for call, in three repetitions, and the ratio of each repetition is printed
(the lowest and highest of the three). The machine's load average and OpenCV's thread count
(left at OpenCV's default, as the vision loop leaves it) are printed because other processes
share the cores. ``--profile`` also prints the top of a cProfile of ``locate`` per model.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import os
import pstats
import sys
import time
from functools import partial
from pathlib import Path

import cv2
import numpy as np

from visplan.testing import draw_lily

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from visplan.vision import (
    EdgeModel,
    build_model,
    find_matches,
    intensity_edges,
    locate,
    scale_model,
)

GREY = (120, 120, 118)
FRACTION, THRESHOLD = 0.8, 2.0
SAMPLE = 300  # translations timed for the brute-force baseline


def frame(scale: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = np.empty((240, 320, 3), np.uint8)
    img[:] = GREY
    for _ in range(12):
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        a = (int(rng.integers(0, 320)), int(rng.integers(0, 240)))
        b = (int(rng.integers(0, 320)), int(rng.integers(0, 240)))
        if rng.integers(2):
            cv2.line(img, a, b, colour, int(rng.integers(1, 4)))
        else:
            cv2.rectangle(img, a, (a[0] + 40, a[1] + 30), colour, -1)
    draw_lily(img, (200, 130), scale)
    noisy = img.astype(float) + rng.normal(0.0, 6.0, img.shape)
    return np.clip(noisy, 0, 255).astype(np.uint8)


def best_of(fn, repeats: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def interleaved(fns: list, rounds: int) -> list[float]:  # type: ignore[type-arg]
    """Best time [s] of each function over ``rounds`` rounds, one call of each per round."""
    best = [math.inf] * len(fns)
    for _ in range(rounds):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def profile(fn, calls: int, top: int = 12) -> str:  # type: ignore[no-untyped-def]
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(calls):
        fn()
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(top)
    return out.getvalue()


def brute_h_k(edges: np.ndarray, model: EdgeModel, translations: np.ndarray) -> np.ndarray:
    """h_K at each translation (u, v): all model points against all image edge points."""
    img = np.argwhere(edges)[:, ::-1].astype(float)
    pts = model.points.astype(float)
    k = math.ceil(FRACTION * model.n_points - 1e-9)
    out = np.empty(len(translations))
    for i, (u, v) in enumerate(translations):
        moved = pts + np.array([u, v], dtype=float)
        d = np.sqrt(((moved[:, None, :] - img[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
        out[i] = np.sort(d)[k - 1]
    return out


def shift_and_add(edges: np.ndarray, model: EdgeModel) -> set[tuple[int, int]]:
    dist = cv2.distanceTransform(
        np.where(edges, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
    )
    near = (dist <= THRESHOLD + 1e-6).astype(np.int32)
    w, h = model.size
    H, W = edges.shape
    counts = np.zeros((H - h + 1, W - w + 1), np.int32)
    for x, y in model.points:
        counts += near[y : y + H - h + 1, x : x + W - w + 1]
    k = math.ceil(FRACTION * model.n_points - 1e-9)
    vs, us = np.nonzero(counts >= k)
    return {(int(u), int(v)) for u, v in zip(us, vs, strict=True)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", action="store_true", help="also profile locate")
    args = parser.parse_args()
    print(
        f"load average: {', '.join(f'{x:.2f}' for x in os.getloadavg())}; "
        f"OpenCV threads: {cv2.getNumThreads()}"
    )
    model_img = np.empty((100, 120, 3), np.uint8)
    model_img[:] = GREY
    draw_lily(model_img, (60, 50), 1.0)
    base = build_model(model_img, 4.0, crop=(30, 20, 90, 80))
    rng = np.random.default_rng(1)
    header = (
        f"{'distance':>8} {'points':>6} {'box':>7} {'edges':>5} {'matches':>7} "
        f"{'find_matches':>12} {'locate':>8} {'Canny':>7} {'locate/Canny':>12} "
        f"{'brute force':>12} {'ratio':>7} "
        f"{'shift+add':>9} {'ratio':>6}"
    )
    print(header)
    profiles = []
    for distance in (4.0, 2.5, 1.5):
        model = scale_model(base, distance)
        img = frame(4.0 / distance)
        edges = intensity_edges(img)
        matches = find_matches(edges, model, fraction=FRACTION, threshold=THRESHOLD)
        t_match = best_of(
            partial(find_matches, edges, model, fraction=FRACTION, threshold=THRESHOLD), 20
        )
        ratios, t_locate, t_canny = [], math.inf, math.inf
        for _ in range(3):
            t_l, t_c = interleaved([partial(locate, img, model), partial(intensity_edges, img)], 60)
            ratios.append(t_l / t_c)
            t_locate, t_canny = min(t_locate, t_l), min(t_canny, t_c)
        w, h = model.size
        n_t = (edges.shape[1] - w + 1) * (edges.shape[0] - h + 1)
        sample = np.column_stack(
            [
                rng.integers(0, edges.shape[1] - w + 1, SAMPLE),
                rng.integers(0, edges.shape[0] - h + 1, SAMPLE),
            ]
        )
        if matches:  # include the matches in the sample so the check sees both outcomes
            sample[: len(matches[:20])] = [(m.u, m.v) for m in matches[:20]]
        t0 = time.perf_counter()
        hk = brute_h_k(edges, model, sample)
        t_brute = (time.perf_counter() - t0) / SAMPLE * n_t
        found = {(m.u, m.v) for m in matches}
        agree = all(
            ((u, v) in found) == (d <= THRESHOLD)
            for (u, v), d in zip(sample.tolist(), hk, strict=True)
        )
        t_shift = best_of(partial(shift_and_add, edges, model), 3)
        same = shift_and_add(edges, model) == found
        spread = f"{min(ratios):.2f}-{max(ratios):.2f}x"
        print(
            f"{distance:>7.1f}m {model.n_points:>6} {w:>3}x{h:<3} {int(edges.sum()):>5} "
            f"{len(matches):>7} {t_match * 1e3:>10.2f}ms {t_locate * 1e3:>6.2f}ms "
            f"{t_canny * 1e3:>5.2f}ms {spread:>12} "
            f"{t_brute:>11.1f}s {t_brute / t_match:>6.0f}x {t_shift * 1e3:>7.1f}ms "
            f"{t_shift / t_match:>5.1f}x"
        )
        if not (agree and same):
            print(f"  MISMATCH: brute-force sample agrees={agree}, shift-and-add agrees={same}")
        if args.profile:
            profiles.append((distance, profile(partial(locate, img, model), 2000)))
    print(
        f"(brute force timed on {SAMPLE} translations and extrapolated to all; "
        "ratios = baseline time / find_matches time; Canny = intensity_edges alone on the frame, "
        "the floor of locate; locate/Canny: lowest-highest of 3 interleaved repetitions)"
    )
    for distance, text in profiles:
        print(f"\n-- cProfile of 2000 locate calls, model at {distance:.1f} m --")
        print("\n".join(line for line in text.splitlines() if line.strip())[:3000])


if __name__ == "__main__":
    main()
