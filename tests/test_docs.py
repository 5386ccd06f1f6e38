"""The README tells the truth: its Python examples run, and every CLI command and option is in it."""

import re
import subprocess
import sys
from pathlib import Path

import typer

from aircdpr.cli import app
from aircdpr.sweep import EXAMPLE

README = Path(__file__).parents[1] / "README.md"
GENERAL = {"--preset", "--config", "--set", "--help"}  # documented once for every command


def _commands():
    cmd = typer.main.get_command(app)
    stack = [("", cmd)]
    while stack:
        prefix, c = stack.pop()
        subs = getattr(c, "commands", None)
        if subs:
            stack.extend((f"{prefix} {name}".strip(), sub) for name, sub in subs.items())
        else:
            yield prefix, c


def test_every_command_and_option_is_documented():
    text = README.read_text()
    for name, cmd in _commands():
        assert f"aircdpr {name}" in text, f"command 'aircdpr {name}' missing from README"
        for p in cmd.params:
            for opt in list(p.opts) + list(getattr(p, "secondary_opts", [])):
                if opt.startswith("--") and opt not in GENERAL:
                    assert opt in text, f"option {opt} of 'aircdpr {name}' missing from README"


def test_readme_python_examples_run(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert len(blocks) >= 4
    body = "\n".join("    " + line for line in "\n".join(blocks).splitlines())
    script = tmp_path / "readme_examples.py"
    script.write_text(f"def main():\n{body}\n\nif __name__ == '__main__':\n    main()\n    print('OK')\n")
    (tmp_path / "my-sweep.toml").write_text(EXAMPLE)
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and r.stdout.strip().endswith("OK"), r.stderr[-2000:]
