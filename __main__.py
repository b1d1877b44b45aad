"""``python -m roombactl`` and the ``roombactl`` script: the command line.

Ctrl-C is handled from the first line that runs here (see roombactl.sim.interrupts): while
the command line is still being imported it exits 130 at once, without a traceback.
"""

from __future__ import annotations

import os


def run() -> None:
    try:
        from roombactl.sim.interrupts import starting

        starting()  # a Ctrl-C from here until entry() installs the policy: exit 130 at once
        from roombactl.cli import entry
    except KeyboardInterrupt:  # in the instant before starting() took over
        os._exit(130)  # not SystemExit: see sim.interrupts on why the code would be lost
    entry()


if __name__ == "__main__":
    run()
