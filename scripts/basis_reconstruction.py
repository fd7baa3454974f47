"""Whether chapter 3's and chapter 4's RBF bases reconstruct their data, for both margins.

    python scripts/basis_reconstruction.py [--quick] [--out lfd-output] [--jobs 2]

* Chapter 3, Fig. 3.3: the 20-RBF ProMP of the point-to-point toy (20 demonstrations of
  100 samples), ridge weights rebuilt: RMSE and largest error, relative to the
  demonstrations' spread, for :func:`lfd_agents.primitives.basis.rbf_basis` with
  ``margin="widths"`` (the default) and ``margin="literal"``.
* Chapter 4: the 20 evenly spread RBFs of :class:`lfd_agents.BayesianProMP` (centres
  on ``0 .. T-1``, not affected by the margin) on the quick 1D and 2D pouring databases'
  tilt movements (``--quick``: 1D only), and, for comparison, the same number of RBFs
  with either margin.

Writes ``<out>/basis_reconstruction.json``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from _common import output_dir, script_parser, write_json

from lfd_agents.experiments.databases import ensure_database, load_database
from lfd_agents.experiments.rhythmic.methods import toy_demonstrations
from lfd_agents.primitives.basis import evenly_spread_rbf_basis, rbf_basis, ridge_weights


def errors(phi: np.ndarray, data: np.ndarray) -> dict[str, float]:
    """Relative RMSE and largest error of the ridge reconstruction of ``data`` (n, T, D)."""
    weights = ridge_weights(phi, data, 1e-6)
    n, T, D = data.shape
    rebuilt = np.einsum("tb,nbd->ntd", phi, weights.reshape(n, D, -1).swapaxes(1, 2))
    spread = float(np.std(data))
    return {
        "relative_rmse": float(np.sqrt(np.mean((rebuilt - data) ** 2)) / spread),
        "relative_max": float(np.max(np.abs(rebuilt - data)) / spread),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", seed=None, jobs=2)
    args = parser.parse_args(argv)
    toy = toy_demonstrations(20, 100, random_state=0)
    results: dict[str, Any] = {
        "fig_3_3_toy": {
            margin: errors(rbf_basis(100, 20, margin=margin), toy)  # type: ignore[arg-type]
            for margin in ("widths", "literal")
        }
    }
    for dims in (1,) if args.quick else (1, 2):
        file = ensure_database(f"pouring{dims}d", quick=True, out=args.out, n_jobs=args.jobs)
        database = load_database(file["path"], file["digest"], root=args.out)
        movements = np.asarray(database.movements)
        T = movements.shape[1]
        results[f"pouring_{dims}d"] = {
            "evenly_spread": errors(evenly_spread_rbf_basis(T, 20), movements),
            **{
                margin: errors(rbf_basis(T, 20, margin=margin), movements)  # type: ignore[arg-type]
                for margin in ("widths", "literal")
            },
        }
    for name, rows in results.items():
        for basis, e in rows.items():
            print(
                f"{name}, {basis}: RMSE {e['relative_rmse']:.2e}, max {e['relative_max']:.2e} "
                "of the data's spread"
            )
    return write_json(output_dir(args.out) / "basis_reconstruction.json", results)


if __name__ == "__main__":
    main()
