"""FMP on the robot (thesis 3.5.4): wiping lfd/PandaWiping-v0 from five start positions.

The agent learns from the oracle's wiping demonstration, then wipes for 20 s from
five start positions (three outside the demonstrations).

    python scripts/reproduce_wiping_robot.py            # the 2-minute demonstration
    python scripts/reproduce_wiping_robot.py --quick    # a 30-s demonstration

Runs the ask/tell runner (one DEMONSTRATION query, then evaluation at the starts) in
mean and sample mode. Writes ``wiping_robot.json``, ``wiping_robot.md`` and the run's
history (npz + json).
"""

from __future__ import annotations

from _common import markdown_table, output_dir, script_parser, write_json, write_markdown

from lfd_agents.experiments.chapter3 import wiping_on_robot


def main(argv: list[str] | None = None) -> dict:
    parser = script_parser(__doc__, out="results/chapter3", jobs=None, seed=0)
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    summary: dict = {"quick": args.quick, "seed": args.seed}
    rows = []
    for mode in ("mean", "sample"):
        result = wiping_on_robot(seed=args.seed, duration=30.0 if args.quick else None, mode=mode)
        result.pop("history").save(out / f"wiping_robot_history_{mode}")
        summary[mode] = result
        rows += [
            [mode, str([round(v, 3) for v in start]), erased]
            for start, erased in zip(result["starts"], result["ink_erased"], strict=True)
        ]
    write_json(out / "wiping_robot.json", summary)
    text = (
        "# FMP wiping on lfd/PandaWiping-v0 (20 s per start)\n\n"
        + markdown_table(["mode", "start (m)", "ink erased"], rows)
        + "\nThe oracle's demonstration erased "
        f"{summary['mean']['demonstration_ink_erased']:.3f} of its ink; "
        f"{summary['mean']['n_windows']} windows.\n"
    )
    write_markdown(out / "wiping_robot.md", text)
    print(text)
    return summary


if __name__ == "__main__":
    main()
