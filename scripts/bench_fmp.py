"""Benchmark of FMP against ProMP-VM-Mult: fit on 300 windows of 120 x 3, 400-step generation.

    python scripts/bench_fmp.py [--repeats 5]

Both models are measured in the same run on the same 8-shape windows (a 3-min dataset
has 349; the first 300 are used). Targets: fit < 5 s, generation < 50 ms.
Writes ``<out>/bench_fmp.json`` (default ``lfd-output/``).
"""

from __future__ import annotations

import os
import time
from typing import Any

# One core, as the targets state (before numpy loads its BLAS).
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from _common import output_dir, script_parser, write_json  # noqa: E402

from lfd_agents.primitives.fmp import FourierMP  # noqa: E402
from lfd_agents.primitives.promp import promp_vm_mult  # noqa: E402
from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset


def best_of(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.min(times))


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick=None, jobs=None, seed=None)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    windows = make_rhythmic_dataset("eight", seed=0).windows[:300]
    start = windows[0, 0] + np.array([0.05, 0.05, 0.05])
    results: dict = {"n_windows": int(windows.shape[0]), "window": list(windows.shape[1:])}
    makers = {"FMP": FourierMP, "ProMP-VM-Mult": promp_vm_mult}
    for name, make in makers.items():
        fit_time = best_of(lambda make=make: make(random_state=0).fit(windows), args.repeats)
        model = make(random_state=0).fit(windows)
        generation_time = best_of(lambda model=model: model.generate(start, 400), args.repeats)
        results[name] = {"fit_s": fit_time, "generate_400_s": generation_time}
    fmp, mult = results["FMP"], results["ProMP-VM-Mult"]
    results["fit_ratio_fmp_over_mult"] = fmp["fit_s"] / mult["fit_s"]
    results["generate_ratio_fmp_over_mult"] = fmp["generate_400_s"] / mult["generate_400_s"]
    write_json(output_dir(args.out) / "bench_fmp.json", results)
    for name in makers:
        r = results[name]
        print(
            f"{name:14s} fit {r['fit_s']:.3f} s (target < 5 s)   generate 400 steps "
            f"{1e3 * r['generate_400_s']:.1f} ms (target < 50 ms)"
        )
    print(
        f"FMP / ProMP-VM-Mult: fit x{results['fit_ratio_fmp_over_mult']:.2f}, "
        f"generation x{results['generate_ratio_fmp_over_mult']:.2f}"
    )
    return results


if __name__ == "__main__":
    main()
