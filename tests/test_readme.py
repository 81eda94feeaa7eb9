"""The README's quickstart runs as printed and fits in 15 lines."""

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_quickstart_runs():
    code = re.search(r"## Quickstart\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert len(code.strip().splitlines()) <= 15
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[-1].strip().startswith("[")  # the CoP rows printed
    assert "False" in out.stdout  # the 0.1 m/s push is recovered


def test_readme_leads_with_the_two_commands():
    text = README.read_text()
    assert text.index("make demo") < text.index("## Quickstart")
    assert text.index("make test") < text.index("## Quickstart")


def test_what_is_inside_lists_every_package():
    text = README.read_text()
    table = text[text.index("## What is inside") : text.index("Docs: [formulation]")]
    root = README.parent / "walkopt"
    packages = sorted(p.name for p in root.iterdir() if (p / "__init__.py").exists())
    assert [p for p in packages if f"`walkopt/{p}/`" not in table] == []
