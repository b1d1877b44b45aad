"""``python -m roombactl`` and the ``roombactl`` script: the command line.

Ctrl-C is handled from the first line that runs here (see roombactl.sim.interrupts): even
while the command line is still being imported, it exits 130 without a traceback.
"""

from __future__ import annotations


def run() -> None:
    try:
        from roombactl.cli import entry

        entry()
    except KeyboardInterrupt:  # before entry() installed its own policy
        raise SystemExit(130) from None


if __name__ == "__main__":
    run()
