"""Print the README's test command: the one-line sh block under "Install and run the tests".

.ci/run runs exactly this, so a README whose command is broken cannot pass CI
(tests/test_setup.py checks both files)."""
import re
import sys
from pathlib import Path

text = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
m = re.search(r"Install and run the tests[^\n]*\n+```sh\n(.+?)\n```", text, re.S)
if not m or "\n" in m.group(1).strip():
    sys.exit("README.md: no one-line sh block under 'Install and run the tests'")
print(m.group(1).strip())
