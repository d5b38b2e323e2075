"""docs/api.md's Python examples run as written, from the source tree (the
C++ example is tests/consumer/consumer.cpp, checked by install_consumer), and
examples/own_plant.py reaches its goal."""
import os
import re
import subprocess
import sys

import pytest

SOURCE_DIR = os.environ.get("NATMO_SOURCE_DIR", os.getcwd())


def python_blocks():
    with open(os.path.join(SOURCE_DIR, "docs", "api.md")) as f:
        return re.findall(r"```python\n(.*?)```", f.read(), re.S)


def test_the_page_has_examples():
    assert len(python_blocks()) >= 3


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_a_docs_example_runs(index, monkeypatch):
    monkeypatch.chdir(SOURCE_DIR)
    exec(compile(python_blocks()[index], f"docs/api.md block {index}", "exec"),
         {"__name__": "__docs__"})


def test_the_own_plant_example_reaches_its_goal():
    script = os.path.join(SOURCE_DIR, "examples", "own_plant.py")
    done = subprocess.run([sys.executable, script], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "final error" in done.stdout
