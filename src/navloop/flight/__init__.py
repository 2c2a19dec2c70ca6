"""Flight records: the format (`record`), writing one from a co-simulation (`recorder`),
and replaying one through the Compensator and StrapdownINS FMUs (`replay`)."""
__all__: list[str] = []  # a namespace: import the modules
