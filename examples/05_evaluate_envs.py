"""Evaluate the reference policies on the two gymnasium environments and print a markdown table.

On him/HandPrimitive-v0 (continuous control of a hand performing one primitive on its physical
object) the random policy and the grip-aware expert run; on him/HIMTeleop-v0 (a simulated subject's
sEMG in, one of ten motions or rest out) the random policy, the oracle (the subject's true label) and
a recogniser policy: a small window-mode ADAG sEMG model trained first on a tiny generated data set
(two subjects), run online on the stream. Each policy runs for the same seeded episodes; the table
gives the mean return and the success (HandPrimitive: the object-centred criterion of the episode;
HIMTeleop: the share of the session's motions transferred, i.e. executed with a successful object
outcome). --quick evaluates one episode per policy with one-motion sessions of three motions, in
seconds. Defaults: --hand robot, --seed 0, all environments (--env all).

usage: python examples/05_evaluate_envs.py [--quick] [--episodes N] [--seed 0] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from him.errors import HimError
from teleop.cli_envs import ENV_CHOICES, format_table, run_evaluation


def build_parser() -> argparse.ArgumentParser:
    """The options, with the module docstring (less its usage line) as the description."""
    parser = argparse.ArgumentParser(
        description=__doc__.rsplit("usage:", 1)[0].strip(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="one short episode per policy (for tests)")
    parser.add_argument("--episodes", type=int, default=None, help="episodes per policy (5; 1 with --quick)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    parser.add_argument("--hand", default="robot", help="human, robot or a hand .toml (default robot)")
    parser.add_argument("--env", default="all", choices=ENV_CHOICES, help="environment id (default all)")
    parser.add_argument("--out", default=None, help="also write the table to this markdown file")
    return parser


def main() -> int:
    parser = build_parser()
    args = parser.parse_args()
    episodes = args.episodes if args.episodes is not None else (1 if args.quick else 5)
    if episodes < 1:
        parser.error(f"--episodes must be at least 1, got {episodes}")
    if args.seed < 0:
        parser.error(f"--seed must be at least 0, got {args.seed}")
    out = None if args.out is None else Path(args.out)
    if out is not None and out.suffix.lower() != ".md":
        parser.error(f"--out {out}: expected a file name ending in .md")
    env_ids = list(ENV_CHOICES[1:]) if args.env == "all" else [args.env]
    try:
        rows = run_evaluation(
            env_ids,
            episodes=episodes,
            seed=args.seed,
            hand=args.hand,
            quick=args.quick,
            log=lambda s: print(s, file=sys.stderr),
        )
    except HimError as exc:
        print(f"05_evaluate_envs: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("05_evaluate_envs: interrupted", file=sys.stderr)
        return 130
    table = format_table(rows, title=f"Policies on the him environments (hand {args.hand})")
    print(table, end="")
    if out is not None:
        out.write_text(table, encoding="utf-8")
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
