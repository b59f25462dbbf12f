"""Train the suites' tiny policy of a task (`vrdagger.testing.tiny_policy`: it fails the task, which is what review
needs) into the e2e server's DATA_DIR, so a test can open a round on it through the API and let the server's
own worker roll it out, score the failed rollouts and write their snippets' media.

    python e2e/tools/tiny_checkpoint.py DATA_DIR [--task valve]     # -> runs/tiny-<task>/policy.pt

Prints the checkpoint's path relative to DATA_DIR (what POST /api/rounds takes as `checkpoint`). A run that is
already there is reused.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data_dir", type=Path)
    parser.add_argument("--task", default="valve")
    args = parser.parse_args(argv)
    run_dir = args.data_dir / "runs" / f"tiny-{args.task}"
    final = run_dir / "policy.pt"  # vrdagger.policy.training.FINAL
    if not final.is_file():
        from vrdagger.testing.tiny_policy import train_tiny_policy

        final = train_tiny_policy(run_dir, args.task)[0].final_checkpoint
    print(final.relative_to(args.data_dir).as_posix())
    return 0


if __name__ == "__main__":
    sys.exit(main())
