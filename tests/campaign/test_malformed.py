"""Every file in tests/malformed/ is refused by every campaign command, one line a problem,
cleanly.

Each file begins with one `# expect: <fragment>` line for each of its problems, in the order
reported; the command must exit 2 with exactly that many lines on stderr, each naming the
file and holding its fragment, print no traceback and write nothing.  To hold another
command to the same contract, add its arguments to COMMANDS.
"""

import pickle
import subprocess
from pathlib import Path

import pytest
from support.command import masweep
from typer.testing import CliRunner

from model.config.errors import ParameterError
from sweep.cli import app

MALFORMED = Path(__file__).parent / "malformed"
FILES = sorted(MALFORMED.glob("*.toml"))
COMMANDS = [["validate"], ["expand"], ["expand", "--json"], ["run"]]
EXPECT = "# expect: "


def expected_fragments(path: Path) -> list[str]:
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith(EXPECT), f"{path.name} must begin with '{EXPECT}<fragment>'"
    fragments = []
    for line in lines:
        if not line.startswith(EXPECT):
            break
        fragments.append(line.removeprefix(EXPECT))
    return fragments


def assert_refused(stderr: str, stdout: str, code: int, path: Path) -> None:
    assert code == 2, stderr
    assert stdout == ""
    fragments = expected_fragments(path)
    lines = stderr.splitlines()
    assert stderr.endswith("\n") and len(lines) == len(fragments), f"not one a problem: {stderr!r}"
    for line, fragment in zip(lines, fragments, strict=True):
        assert line.startswith(f"{path}: "), line  # names the file
        assert fragment in line
    assert "Traceback" not in stderr


def test_corpus_is_large_enough():
    assert len(FILES) >= 25


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_malformed_campaign_is_refused(path, command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # anything written would land here
    result = CliRunner().invoke(app, [*command, str(path)])
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert_refused(result.stderr, result.stdout, result.exit_code, path)
    assert list(tmp_path.iterdir()) == []


def run_installed(args, cwd: Path) -> subprocess.CompletedProcess:
    """The real console script in a fresh process, as a user's terminal sees it."""
    return subprocess.run([*masweep(), *args], cwd=cwd, capture_output=True, text=True, timeout=60)


def test_installed_command_refuses_cleanly(tmp_path):
    path = MALFORMED / "missing-unit.toml"
    run = run_installed(["validate", str(path)], tmp_path)
    assert_refused(run.stderr, run.stdout, run.returncode, path)
    assert list(tmp_path.iterdir()) == []


def test_installed_command_reports_a_missing_file_in_one_line(tmp_path):
    run = run_installed(["validate", "no-such-campaign.toml"], tmp_path)
    assert run.returncode == 2
    assert run.stderr == "no-such-campaign.toml: cannot read the file: No such file or directory\n"


def test_a_parameter_error_crosses_to_another_process_whole():
    """A worker's error reaches the parent with its message: pickled and rebuilt, it keeps
    its path and text (its two-argument constructor once made unpickling fail, and a
    process pool report a broken pool instead)."""
    error = pickle.loads(pickle.dumps(ParameterError("scene.milling_time", "has no unit")))
    assert isinstance(error, ParameterError)
    assert (error.path, error.message) == ("scene.milling_time", "has no unit")
    assert str(error) == "scene.milling_time: has no unit"
