"""One resource budget per run, checked before the work it limits starts.

Small inputs must not buy unbounded resources: a few-MB archive that unpacks to many GB, a
modelDescription that declares a million variables, a step so small that the time grid
alone needs gigabytes.  A `ResourceBudget` is made once per run (or per `swap`/`export`) and
charged by everything the run unpacks and allocates, across all its archives (the SSP and
every FMU in it), so the limits are per run, not per archive:

* `max_unpacked_bytes`: the declared sizes of all members of all archives (checked before a
  member is written; the zip reader stops at the declared size);
* `max_members`: members of all archives;
* `max_variables`: ScalarVariables of one modelDescription (counted in its bytes before it is
  parsed) and `max_model_description_bytes` its size;
* `max_steps` and `max_samples`: communication steps, and recorded rows x signals, of the
  time loop (checked before its arrays are allocated).

Exceeding one is bad input: `InputError` naming the file and the limit.  NavLoop's own SSP
unpacks (with its five FMUs) to 4.7 MB in 166 members, at most 97 variables per FMU, and the
longest maneuver takes 7,530 steps and records about 16,000 values; the defaults leave room
for much larger vendor FMUs (1 GiB; 50,000 variables cost fmpy about 120 MB) and for step
studies down to 1e-4 s, yet keep one run within a few GB.
"""
from __future__ import annotations

from dataclasses import dataclass

from navloop.errors import InputError

__all__ = ["ResourceBudget"]


@dataclass
class ResourceBudget:
    """Limits of one run and what it has used of them so far (see the module docstring).

    Attributes
    ----------
    max_unpacked_bytes : int
        Declared sizes of all members of all archives of the run (1 GiB).
    max_members : int
        Members of all archives of the run.
    max_variables : int
        ScalarVariables of one modelDescription.
    max_model_description_bytes : int
        Size of one modelDescription file (64 MiB).
    max_steps : int
        Communication steps of the time loop.
    max_samples : int
        Recorded rows x signals of the time loop.
    unpacked_bytes, members : int
        Charged so far by `charge_archive`.
    """
    max_unpacked_bytes: int = 1 << 30
    max_members: int = 10_000
    max_variables: int = 50_000
    max_model_description_bytes: int = 64 << 20
    max_steps: int = 10_000_000
    max_samples: int = 50_000_000
    unpacked_bytes: int = 0
    members: int = 0

    def charge_archive(self, where: str, members: int, unpacked_bytes: int) -> None:
        """Count one archive's members and declared sizes before it is unpacked.

        Parameters
        ----------
        where : str
            The archive, for the message.
        members : int
            Its member count.
        unpacked_bytes : int
            The sum of its members' declared sizes.

        Raises
        ------
        InputError
            The run's member count or unpacked bytes would exceed the budget.
        """
        if self.members + members > self.max_members:
            raise InputError(where, f"{members} archive members: more than the run's budget of "
                                    f"{self.max_members} ({self.members} used already)")
        if self.unpacked_bytes + unpacked_bytes > self.max_unpacked_bytes:
            raise InputError(where, f"unpacks to {unpacked_bytes / 2**20:.0f} MiB: more than the run's budget of "
                                    f"{self.max_unpacked_bytes / 2**30:g} GiB across all its archives "
                                    f"({self.unpacked_bytes / 2**20:.0f} MiB used already; zip bomb?)")
        self.members += members
        self.unpacked_bytes += unpacked_bytes

    def check_model_description(self, where: str, path) -> None:
        """Variable count and size of a modelDescription file, before it is read and parsed
        (counted in 4 MiB blocks: the check itself needs no memory).

        Parameters
        ----------
        where : str
            The file, for the message.
        path : path-like
            The ``modelDescription.xml``.

        Raises
        ------
        InputError
            More than `max_variables` ScalarVariables, or larger than `max_model_description_bytes`.
        """
        tag = b"<ScalarVariable"
        n, size, tail = 0, 0, b""
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(4 << 20), b""):
                size += len(block)
                chunk = tail + block
                n += chunk.count(tag)
                tail = chunk[-(len(tag) - 1):]
        if n > self.max_variables:
            raise InputError(where, f"declares {n} variables: more than the budget of {self.max_variables}")
        if size > self.max_model_description_bytes:
            raise InputError(where, f"{size / 2**20:.0f} MiB: more than "
                                    f"{self.max_model_description_bytes / 2**20:g} MiB")

    def check_time_grid(self, where: str, steps: float, samples: float) -> None:
        """Communication steps and recorded rows x signals, before they are allocated.

        Parameters
        ----------
        where : str
            What the message names (the system or run).
        steps : float
            Communication steps the loop would take.
        samples : float
            Recorded rows x signals it would allocate.

        Raises
        ------
        InputError
            More than `max_steps` steps or `max_samples` samples.
        """
        if not steps <= self.max_steps:
            raise InputError(where, f"{steps:.3g} communication steps: more than the budget of {self.max_steps:.3g}"
                                    " (a larger step or a shorter run)")
        if not samples <= self.max_samples:
            raise InputError(where, f"{samples:.3g} recorded values (rows x signals): more than the budget of "
                                    f"{self.max_samples:.3g} (a longer recording interval or fewer signals)")
