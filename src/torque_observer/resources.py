"""Where the project's data files are: the DBC, the default configurations, the scenarios.

In a checkout (and an editable install) they are the repository's own ``dbc/`` and ``config/``;
a built wheel carries a copy in ``torque_observer/_data/`` (``setup.py`` puts it there), so an
installed daemon finds its default configuration and DBC without a checkout. The copy wins when
it exists; nothing writes one into the source tree.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
#: The copy a wheel carries.
BUNDLED = _PACKAGE / "_data"
#: The repository root of a checkout (``src/torque_observer`` -> ``.``).
CHECKOUT = _PACKAGE.parents[1]


def data_path(relative: str) -> Path:
    """The data file or directory ``relative`` to the repository root (e.g. ``dbc/x.dbc``)."""
    bundled = BUNDLED / relative
    return bundled if bundled.exists() else CHECKOUT / relative
