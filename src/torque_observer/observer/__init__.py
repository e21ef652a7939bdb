"""The high-gain unknown-input wheel-torque observer of the seed (eqs. 10/11), exact at any rate.

Per wheel ``i`` (order FL, FR, RL, RR) the observer carries the estimated wheel speed ``w_i``
[rad/s] and the unknown resultant torque ``T_i`` [N m]; one shared state is the vehicle speed
``vx`` [m/s]. The seed's terms and the project's extensions, one module each:

* :mod:`.hold`: the seed's high-gain rows (eqs. 10/11), integrated exactly with a first-order
  hold (project);
* :mod:`.chassis`: the seed's chassis row (eq. 7 in eqs. 10/11), implicit in ``vx`` (project),
  with the tyre model (eqs. 1-6) of :mod:`torque_observer.model` at the measured wheel speeds
  (project: output injection) and optional drag and rolling resistance (project);
* :mod:`.drivetrain`: the speed/bias loop of the free-rolling undriven wheels (project);
* :mod:`.balance`: the car's brake balance as the split between the axles in braking
  (project);
* :mod:`.smoother`: the optional output smoother (project);
* :mod:`.core`: the step, low-speed handling and re-initialisation (project), and
  :class:`Observer`.

The step is a pure function of ``(state, params, sample)``; :class:`Observer` only holds state.
Plain floats (``math``) are used: a four-wheel update is too small for numpy to pay off. These
modules and :mod:`torque_observer.model` are compiled with mypyc as one group at install time
(``torque_observer.compiled``, ``setup.py``), so the calls between them stay native; the typing
of the hot loops is for that, and the same sources are the pure-Python fallback. This package
reads no configuration: ``Config.observer_params()`` builds its :class:`Params`.
"""

from __future__ import annotations

from .core import Observer, ParamsSource
from .params import DrivetrainParams, Params, SmootherParams, VehicleParams
from .state import Estimate

__all__ = [
    "DrivetrainParams",
    "Estimate",
    "Observer",
    "Params",
    "ParamsSource",
    "SmootherParams",
    "VehicleParams",
]
