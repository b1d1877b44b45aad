"""What watches a CLI run besides the summary: floor coverage (always), and either a
progress bar (long runs, on a terminal) or the live view.

    watch = Watch(prepared, steps=steps, cell=0.01, checkpoints=[60, 300])
    with watch:
        result = api.run(prepared, sinks=watch.sinks, hook=watch.hook, record_poses=True)
    watch.finish(result)  # result.extras["coverage"]
"""

from __future__ import annotations

from collections.abc import Sequence

from ..coverage_options import DEFAULT_CELL
from ..coverage_worker import coverage_hook
from ..diagnostics import chain_hooks as chain
from .progress import RunProgress, on_terminal


class Watch:
    def __init__(
        self,
        prepared,
        *,
        steps: int,
        cell: float = DEFAULT_CELL,
        checkpoints: Sequence[float] = (),
        coverage: bool = True,
        live: bool = False,
        speed: float = 1.0,
        progress: bool = True,
        console=None,
    ) -> None:
        # The live view draws the swept floor from the tracker's grid, so it needs the
        # tracker here; otherwise coverage can be measured on a spare core.
        self.coverage = (
            coverage_hook(
                prepared, cell=cell, checkpoints=checkpoints, background=False if live else None
            )
            if coverage
            else None
        )
        self.view = None
        self.progress = None
        self.sinks: list = []
        behavior = prepared.behavior
        if live:
            from .live import LiveView

            self.view = LiveView(
                prepared.world,
                behavior.robot.radius,
                speed=speed,
                duration=steps * behavior.dt,
                coverage=self.coverage,
                console=console,
            )
            self.sinks.append(self.view)
            self.hook = chain(self.coverage, self.view.hook)
        else:
            if progress and on_terminal():
                self.progress = RunProgress(steps)
            self.hook = chain(self.coverage, self.progress)

    def __enter__(self) -> Watch:
        if self.view is not None:
            self.view.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self.view is not None:
            self.view.__exit__(*exc)
        if self.progress is not None:
            self.progress.close()

    @property
    def record_poses(self) -> bool:
        return self.coverage is not None or self.view is not None

    def finish(self, result) -> dict | None:
        """Store coverage in ``result.extras["coverage"]`` and return it."""
        return self.coverage.attach(result) if self.coverage is not None else None
