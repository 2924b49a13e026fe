"""Every example script runs and is seeded (two runs print the same)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs_reproducibly(script):
    runs = [
        subprocess.run([sys.executable, str(script)], capture_output=True, text=True, check=True)
        for _ in range(2)
    ]
    assert runs[0].stdout.strip()
    # Wall-clock figures aside, the output is the same.
    strip = lambda text: [line for line in text.splitlines() if "wall_time" not in line]  # noqa: E731
    assert strip(runs[0].stdout) == strip(runs[1].stdout)


def test_replay_example_says_where_its_files_are():
    """Run without a folder, it wrote into a temporary one and never said which."""
    script = next(p for p in EXAMPLES if p.stem == "replay_flight_log")
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, check=True)
    folder = Path(run.stderr.strip().splitlines()[-1].removeprefix("in "))
    assert (folder / "replay.png").is_file() and (folder / "mission.geojson").is_file()
