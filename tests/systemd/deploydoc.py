"""The deployment steps of docs/deploy.md, as the systemd tests run them.

Fenced blocks tagged ```` ```sh deploy-NAME ```` are the steps; the tests run exactly those, so
the document cannot drift from what is tested. As a script it prints one block (for the
Makefile's host-side ``deploy-build``)::

    python3 tests/systemd/deploydoc.py deploy-build | sh -eu
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "deploy.md"


def blocks(doc: Path = DOC) -> dict[str, str]:
    """tag -> the block's text, for every ```sh deploy-* block of the document."""
    found = re.findall(r"^```sh (deploy-[\w-]+)\n(.*?)^```", doc.read_text(), re.M | re.S)
    return dict(found)


def block(tag: str, doc: Path = DOC) -> str:
    b = blocks(doc)
    if tag not in b:
        raise KeyError(f"{doc} has no ```sh {tag} block (it has {sorted(b)})")
    return b[tag]


if __name__ == "__main__":
    sys.stdout.write(block(sys.argv[1]))
