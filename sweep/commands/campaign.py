"""`masweep validate`, `expand` and `effects`: check a campaign, list its scenes, list the effects.

A bad campaign is reported as one line on stderr with exit status 2, never a traceback.
`load_or_exit` is the one place that does this; any command taking a campaign uses it.
"""

import json
from pathlib import Path
from typing import Annotated

import typer

from model.effects import EFFECTS, Effect
from sweep.app import app
from sweep.campaign import Campaign, CampaignError, load_campaign

EXIT_INVALID = 2  # the status click uses for usage errors: the input, not the tool, is at fault

CampaignFile = Annotated[Path, typer.Argument(help="Campaign TOML file.", show_default=False)]


def load_or_exit(path: Path) -> Campaign:
    """The validated campaign, or its one-line error on stderr and exit status 2."""
    try:
        return load_campaign(path)
    except CampaignError as error:
        message = str(error)
    except OSError as error:  # load_campaign reports unreadable files; this is a safety net
        message = f"{path}: {error.strerror or error}"
    typer.echo(message, err=True)
    raise typer.Exit(EXIT_INVALID)


@app.command()
def validate(campaign: CampaignFile) -> None:
    """Check a campaign and build every scene it expands to; nothing is run."""
    loaded = load_or_exit(campaign)
    typer.echo(f"{loaded.name}: {_scene_count(loaded)}, valid")


@app.command()
def expand(
    campaign: CampaignFile,
    as_json: Annotated[bool, typer.Option("--json", help="Print the scenes as JSON.")] = False,
) -> None:
    """Dry run: list the scenes a campaign expands to, with their ids and sweep values."""
    loaded = load_or_exit(campaign)
    if as_json:
        typer.echo(json.dumps([_scene_record(entry) for entry in loaded.scenes], indent=2))
    else:
        typer.echo(_format_table(_scene_rows(loaded)))


@app.command()
def effects() -> None:
    """List the effects a scene can name: equations, requirements and the outputs each adds."""
    for effect in EFFECTS.values():
        typer.echo(f"{effect.name}: {effect.summary}")
        typer.echo(f"  equations: {effect.equations}")
        typer.echo(f"  requires:  {_requirements(effect)}")
        if effect.condition:
            typer.echo(f"  applies:   when {effect.condition}")
        typer.echo(f"  outputs:   {', '.join(effect.outputs) or 'none'}")


def _scene_count(campaign: Campaign) -> str:
    count = len(campaign.scenes)
    text = f"{count} scene{'s' if count != 1 else ''}"
    if campaign.replicates > 1:
        text += f" ({count // campaign.replicates} points x {campaign.replicates} replicates)"
    return text


def _scene_record(entry) -> dict:
    return {
        "id": entry.id,
        "replicate": entry.replicate,
        "label": entry.scene.label,
        "coords": entry.coords,
        "labels": entry.labels,
        "effects": list(entry.scene.effects),
        "scene": entry.scene.to_dict(),
    }


def _scene_rows(campaign: Campaign) -> list[list[str]]:
    header = ["id", "replicate", *(axis.name for axis in campaign.axes), "effects"]
    rows = [
        [
            entry.id,
            str(entry.replicate),
            *(entry.labels[axis.name] for axis in campaign.axes),
            "+".join(entry.scene.effects),
        ]
        for entry in campaign.scenes
    ]
    return [header, *rows]


def _format_table(rows: list[list[str]]) -> str:
    widths = [max(len(row[column]) for row in rows) for column in range(len(rows[0]))]
    return "\n".join(
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
        for row in rows
    )


def _requirements(effect: Effect) -> str:
    """Effect.requires as text: a tuple entry means any one of its names."""
    parts = [
        f"({' or '.join(entry)})" if isinstance(entry, tuple) else entry
        for entry in effect.requires
    ]
    return " and ".join(parts) or "nothing"
