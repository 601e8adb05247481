"""Options that the commands running many evaluations share (calibrate, sensitivity)."""

from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import TextColumn

from sweep import evaluations, execute, store
from sweep.cli.errors import fail
from sweep.cli.progress import progress_bar

Out = Annotated[
    Path, typer.Option(help="Results folder; the outputs go to OUT/<campaign>/<command>/.")
]
Scheduler = Annotated[
    str,
    typer.Option(
        help="synchronous, threads, processes (a local pool) or tcp://host:port of a running "
        "dask.distributed scheduler."
    ),
]
Workers = Annotated[
    int | None, typer.Option(help="Workers of the local pool (default: all cores).", min=1)
]
Fresh = Annotated[bool, typer.Option("--fresh", help="Recompute every evaluation.")]


def check_scheduler(scheduler: str, workers: int | None, out: Path) -> int:
    """The number of workers, or exit 2 on a bad scheduler, worker count or output folder."""
    try:
        execute.parse_scheduler(scheduler)
        workers = execute.check_workers(workers)
    except execute.SchedulerError as exc:
        fail(str(exc))
    if out.exists() and not out.is_dir():
        fail(f"--out {out}: exists and is not a folder")
    return workers


class EvaluationBar(evaluations.Observer):
    """Scene runs done of those asked for so far, with the stage, on stderr."""

    def __init__(self):
        self.progress = progress_bar(
            "runs", TextColumn("{task.fields[stage]}  reused {task.fields[reused]}")
        )
        self.task = self.progress.add_task("runs", total=0, stage="", reused=0)

    def planned(self, runs: int) -> None:
        self.progress.update(self.task, total=self.progress.tasks[0].total + runs)

    def finished(self, reused: bool) -> None:
        fields = self.progress.tasks[0].fields
        self.progress.update(self.task, advance=1, reused=fields["reused"] + reused)

    def stage(self, name: str) -> None:
        self.progress.update(self.task, stage=name)


def run_with_bar(work: Callable, stage: str = ""):
    """`work(bar)` under a progress bar; one line and exit 2 (the scheduler, the folder),
    1 (a scene failed) or 130 (interrupted, what finished is kept) when it does not end."""
    bar = EvaluationBar()
    bar.stage(stage)
    try:
        with bar.progress:
            return work(bar)
    except (execute.SchedulerError, store.StoreError) as exc:
        fail(str(exc))
    except evaluations.EvaluationError as exc:
        fail(str(exc), 1)
    except KeyboardInterrupt:
        fail("interrupted: finished runs are kept; run the same command again to resume", 130)
