"""User-facing input errors: one line naming the file, row or element and the problem.

Library code raises `InputError`; the CLI prints `navloop: error: <where>: <problem>` and
exits with status 2, without a traceback.
"""
from __future__ import annotations

__all__ = ["InputError"]


class InputError(Exception):
    """Bad input from a user: a file, a row, an element, a parameter or an argument.

    Parameters
    ----------
    where : str
        What is wrong, as the user names it: a file, ``file: row 12``, an SSP element, a flag
        (``--tau``).  Empty: the message is the problem alone.
    problem : str
        What is wrong with it, one line.

    Attributes
    ----------
    where, problem : str
        As given; ``str(error)`` is ``"<where>: <problem>"``.
    """

    def __init__(self, where: str, problem: str):
        super().__init__(f"{where}: {problem}" if where else problem)
        self.where = where
        self.problem = problem

    def __reduce__(self):  # picklable across processes (isolated runs, campaign workers)
        return (InputError, (self.where, self.problem))
