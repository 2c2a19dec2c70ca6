"""Authoring: build the FMUs from `fmus/` and `navloop_models` (`build`), the C Compensator
(`build_c`), the system structures (`ssp_authoring`) and parameter sets (`parameter_sets`) under
`ssp/`; `sources` says where those sources live (checkout or installed wheel)."""

__all__: list[str] = []  # a namespace: import the modules
