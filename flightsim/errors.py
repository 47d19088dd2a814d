"""The exceptions flightsim raises; each subclasses a built-in so callers may catch either."""

from __future__ import annotations


class FlightsimError(Exception):
    """Root of every error flightsim raises on purpose."""


class CaseError(FlightsimError, ValueError):
    """A case file or option is invalid.

    Parameters
    ----------
    message : str
        What is wrong, naming the key in backticks (```simulation.rtol` must be > 0, got -1``).
    key : str, optional
        The dotted key at fault.
    file : str, optional
        The case file it came from.
    option : str, optional
        The command-line option (or API keyword) that set the key, if one did; it is named in
        place of the file.

    ``str(error)`` is the whole message: who set the value (the option, else the file), then
    ``message`` as a sentence.
    """

    def __init__(
        self, message: str, *, key: str | None = None, file: str | None = None, option: str | None = None
    ):
        super().__init__(message)
        self.message, self.key, self.file, self.option = message, key, file, option

    @property
    def source(self) -> str | None:
        """Who set the offending value: ``option --cl`` (``argument cl`` from the API), or the file."""
        if self.option:
            return f"{'option' if self.option.startswith('-') else 'argument'} {self.option}"
        return self.file

    def located(self, *, file: str | None = None, option: str | None = None) -> CaseError:
        """This error with ``file`` and ``option`` filled in where it has none yet."""
        located = self.__class__.__new__(self.__class__, *self.args)
        located.__dict__.update(self.__dict__)
        located.file = self.file or file
        located.option = self.option or option
        return located

    def __str__(self) -> str:
        text = self.message if self.message.endswith((".", "?", "!")) else self.message + "."
        return f"{self.source}: {text}" if self.source else text


class IntegrationError(FlightsimError, RuntimeError):
    """The integration failed: non-finite state or derivative, step size collapse, budget."""


class WorkerMismatch(FlightsimError, RuntimeError):
    """A Dask worker lacks a package the answer depends on, or has another version of it
    (:func:`flightsim.integrate.distributed.check_workers`)."""
