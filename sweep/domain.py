"""Scenes that left the model's domain: counted by reason for a run's summary, listed in full
for run.log and `masweep status --domain`.

A domain counter (model.processes.base.Counter, kind "domain") above zero means that some of
a scene's particle-impacts fell where the paper's analysis does not hold (an approach
through the whole coating, powder as hard as the balls, ...).  The scene still ran and its
results were kept; the flag says how far to trust them.  A shipped campaign that sweeps
wide, as cu-spex does, has many such scenes at its edges, so the run says how many and why
in a few lines, and leaves the list to the files.
"""

from dataclasses import dataclass

from model.effects import PROCESS_ORDER

#: Every domain counter any process keeps: name -> what it counts.
DOMAIN_COUNTERS = {
    name: counter.long_name
    for process in PROCESS_ORDER
    for name, counter in process.counters.items()
    if counter.kind == "domain"
}

#: What the flags mean, in one line, for the run's summary.
MEANING = (
    "a flag means some impacts fell outside the paper's analysis; the scene ran and its "
    "results are kept, to be read with care"
)


@dataclass(frozen=True)
class Exit:
    """One scene that left the domain: its id, its sweep values and its counters above zero."""

    id: str
    label: str
    counters: dict[str, int]


def by_reason(exits: list[Exit]) -> dict[str, int]:
    """Counter name -> how many scenes it flags, most frequent first."""
    counts: dict[str, int] = {}
    for exit_ in exits:
        for name in exit_.counters:
            counts[name] = counts.get(name, 0) + 1
    return dict(sorted(counts.items(), key=lambda item: -item[1]))


def summary_lines(exits: list[Exit], total: int, listing: str) -> list[str]:
    """A few lines: how many scenes left the domain, how many for each reason, where the
    list is (`listing`: the command that prints it)."""
    if not exits:
        return []
    lines = [f"  out of the model's domain: {len(exits)} of {total} scenes ({MEANING})"]
    for name, count in by_reason(exits).items():
        lines.append(f"    {count:>4}  {name.removeprefix('validity_')}: {describe(name)}")
    lines.append(f"  each scene and its counts: {listing} (also in run.log and index.csv)")
    return lines


def full_lines(exits: list[Exit]) -> list[str]:
    """Every scene that left the domain, with each of its counters (run.log, status)."""
    lines = []
    for exit_ in exits:
        lines.append(f"  {exit_.id} ({exit_.label})")
        lines += [
            f"    {name} = {value}: {describe(name)}" for name, value in exit_.counters.items()
        ]
    return lines


def describe(name: str) -> str:
    return DOMAIN_COUNTERS.get(name, "a domain counter of another model version")


def from_row(row: dict, label: str) -> Exit | None:
    """The exit an index.csv row records, or None if the scene stayed in the domain."""
    counters = {
        name: int(float(row[name]))
        for name in DOMAIN_COUNTERS
        if row.get(name) not in (None, "") and float(row[name]) > 0
    }
    return Exit(row["id"], label, counters) if counters else None
