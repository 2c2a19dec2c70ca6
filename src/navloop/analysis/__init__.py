"""Analysis library: functions that take plain data or data frames and return results.

The `navloop` CLI formats and plots what these return (STYLE.md: analysis is a library
with a CLI on top).
"""

__all__: list[str] = []  # a namespace: import the modules
