"""flightsim — a flight-dynamics toolkit: a command line and a library.

The library's front door is :mod:`flightsim.api`: ``flightsim.run(case)`` runs any case (a
file, a mapping or a loaded case), and a function per command runs the bundled cases as the
command does. Each returns a :class:`~flightsim.api.Result`; nothing is written until
``Result.save(folder)``.

Importing flightsim costs little (numpy, scipy and matplotlib are imported when a case runs)
and changes no global state, matplotlib's backend included.
"""

__version__ = "0.2.0"

from flightsim.api import *  # noqa: F403
from flightsim.api import __all__
from flightsim.errors import CaseError, FlightsimError, IntegrationError

__all__ = [*__all__, "CaseError", "FlightsimError", "IntegrationError", "__version__"]
