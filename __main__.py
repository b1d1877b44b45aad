"""``python -m roombactl``: the same command line as the ``roombactl`` script."""

from roombactl.cli import entry

if __name__ == "__main__":
    entry()
