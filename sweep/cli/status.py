"""`masweep status`: a campaign's scenes done, failed and pending, as its files show.

A scene counts as done only if its file matches its record: the size always (cheap), the
sha256 too with --verify.  The lock line says whether a run holds the folder (its pid, host,
user and start time, as the lock records them, and whether it still runs on this host), or
whether a killed run left a stale record, or that .lock cannot be read as a lock
(store.describe_lock).  Exit codes: 0; 1 if a scene file fails its check; 2 for a folder
that is not a campaign's.
"""

from pathlib import Path
from typing import Annotated

import typer

from sweep.cli.app import app
from sweep.cli.errors import fail


@app.command()
def status(
    folder: Annotated[
        Path,
        typer.Argument(
            help="A campaign's results folder, OUT/<campaign>.", exists=True, file_okay=False
        ),
    ],
    verify: Annotated[
        bool, typer.Option("--verify", help="Check every scene file's sha256, not only its size.")
    ] = False,
    show_domain: Annotated[
        bool,
        typer.Option(
            "--domain",
            help="List every scene that left the model's domain, with its validity counters.",
        ),
    ] = False,
) -> None:
    """Count a campaign's scenes done, failed and pending, and list the failures.

    With --domain, list too the scenes that left the model's domain.
    """
    from sweep import domain
    from sweep.index import read_index
    from sweep.store import LOCK_NAME, Store, StoreError, describe_lock, plural

    if not (folder / "index.csv").exists():
        fail(f"{folder}: no index.csv here; give the folder OUT/<campaign> of a run")
    try:
        rows = read_index(folder)
    except StoreError as error:
        fail(str(error))
    target = Store(folder)
    counts = dict.fromkeys(("done", "failed", "pending"), 0)
    notes = []
    done = set()
    for row in rows:
        summary, problem = target.check_scene(row["id"], checksum=verify)
        state = "done" if summary else "failed" if row["status"] == "failed" else "pending"
        counts[state] += 1
        if summary:
            done.add(row["id"])
        if problem:
            notes.append(f"  damaged {row['id']} ({_labels(row)}): {problem}")
        elif state == "pending" and row["status"] == "done":
            notes.append(f"  missing {row['id']} ({_labels(row)}): its file is gone")
        if state == "failed":
            notes.append(f"  failed {row['id']} ({_labels(row)}): {row['error']}")
    typer.echo(
        f"{folder.name}: {plural(len(rows), 'scene')}: "
        + ", ".join(f"{n} {s}" for s, n in counts.items())
    )
    typer.echo(f"  lock: {describe_lock(folder / LOCK_NAME)}")
    from sweep.combine import check_folder_campaign

    if why := check_folder_campaign(folder, [row["id"] for row in rows], done):
        typer.echo(f"  campaign.nc: {why}")
    for note in notes:
        typer.echo(note)
    exits = [e for row in rows if (e := domain.from_row(row, _labels(row))) is not None]
    if show_domain:
        typer.echo(f"  out of the model's domain: {len(exits)} of {plural(len(rows), 'scene')}")
        for line in domain.full_lines(exits):
            typer.echo(line)
    elif exits:
        typer.echo(f"  {len(exits)} out of the model's domain; --domain lists them")
    if any(note.startswith(("  damaged", "  missing")) for note in notes):
        typer.echo("  the next run recomputes the damaged and missing scenes")
    if any(note.startswith("  damaged") for note in notes):
        raise typer.Exit(1)


def _labels(row: dict) -> str:
    return ", ".join(f"{k[:-6]}={v}" for k, v in row.items() if k.endswith("_label"))
