"""docs/semi_active.md is true: each of its python blocks runs as written, from a
temporary working directory, and writes nothing there (as the README's blocks)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "semi_active.md"
BLOCKS = re.findall(r"```python\n(.*?)```", PAGE.read_text(), re.S)


def test_the_page_has_python_blocks():
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("index", range(len(BLOCKS)))
@pytest.mark.slow
def test_python_block_runs_as_written(index, tmp_path):
    res = subprocess.run([sys.executable, "-c", BLOCKS[index]], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert res.returncode == 0, f"docs/semi_active.md block {index}:\n{res.stderr[-2000:]}"
    assert not any(tmp_path.iterdir()), "a block wrote into the working directory"
