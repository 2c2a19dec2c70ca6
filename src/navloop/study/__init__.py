"""NavLoop's study on top of the generic co-simulation: the maneuvers of seed Table 3
(`maneuvers`), the compensation modes of seed Table 4 (`modes`), one run and its terminal error
(`runs`), the parallel campaign (`campaign`), one run exported as an SSP and the vendor-FMU swap
(`export`), the Table 4 report (`report`), run and campaign figures (`plots`), and the runs of
the lead-time sweep (`tau_sweep`)."""

__all__: list[str] = []  # a namespace: import the modules
