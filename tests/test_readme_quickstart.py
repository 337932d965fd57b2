"""README.md's Python quick start runs verbatim and prints what the README says it prints."""
import re
import subprocess
import sys

import pytest
from PIL import Image

MARKER = "<!-- quickstart: tests/test_readme_quickstart.py runs this block verbatim -->"


def quickstart(readme_text: str) -> tuple[str, str]:
    """The python block right after the marker, and the output line the README promises after it."""
    after = readme_text.split(MARKER, 1)
    assert len(after) == 2, "README.md lost the quick-start marker"
    block = re.match(r"\s*```python\n(.*?)\n```\n", after[1], re.DOTALL)
    assert block, "the quick-start marker is not followed by a ```python block"
    promised = re.search(r"It prints `([^`]*?)\s*\.\.\.`", " ".join(after[1][block.end():].split()))
    assert promised, "the README no longer says what the quick start prints"
    return block.group(1), promised.group(1)


@pytest.fixture(scope="module")
def readme(repo_root):
    return (repo_root / "README.md").read_text()


def test_the_snippet_is_found_and_is_about_ten_lines(readme):
    code, promised = quickstart(readme)
    lines = [line for line in code.splitlines() if line.strip()]
    assert 8 <= len(lines) <= 16
    assert "import rclpy" not in code  # the point of the example: no ROS
    assert promised.startswith("InformedRRTstar: exact solution, cost ")


def test_readme_quickstart_runs_verbatim(readme, tmp_path):
    code, promised = quickstart(readme)
    script = tmp_path / "quickstart.py"
    script.write_text(code + "\n")
    # A fresh interpreter of the venv in an empty folder, as a user would run the copied snippet.
    result = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                            timeout=180)
    assert result.returncode == 0, result.stdout + result.stderr
    # The README quotes the summary up to the timing; the rest (seconds) depends on the machine.
    assert result.stdout.startswith(promised), (result.stdout, promised)
    cost = float(re.search(r"cost ([0-9.]+)", result.stdout).group(1))
    assert 2.1213 < cost < 2.6  # above the straight-line bound of G1, a short detour
    figure = Image.open(tmp_path / "quickstart.png")
    assert figure.size[0] >= 400 and figure.size[1] >= 300
