"""`interface_problems`: the one connector/parameter-vs-FMU check of the master and of `navloop swap`."""
from types import SimpleNamespace

from navloop.cosim.fmu import interface_problems
from navloop.cosim.ssp import Component, Connector, Parameter


def _variables(**causalities):
    return {name: SimpleNamespace(name=name, causality=c) for name, c in causalities.items()}


def test_every_problem_is_reported_not_just_the_first():
    comp = Component("C", "resources/C.fmu",
                     connectors=[Connector("u", "input", "Real"), Connector("y", "output", "Real"),
                                 Connector("missing", "input", "Real")],
                     parameters=[("resources/components/C.ssv", Parameter("k", "Real", 1.0)),
                                 ("resources/components/C.ssv", Parameter("gone", "Real", 2.0))])
    fmu = _variables(u="output", y="output", k="parameter")
    problems = interface_problems(comp, fmu, "C.fmu", parameters=True)
    assert len(problems) == 3
    assert any("'u'" in p and "declared input but the FMU says output" in p for p in problems)
    assert any("'missing'" in p and "no such variable" in p for p in problems)
    assert any("'gone'" in p and "resources/components/C.ssv" in p for p in problems)
    # the master checks connectors only (it binds parameters itself, with their own messages)
    assert len(interface_problems(comp, fmu, "C.fmu")) == 2


def test_a_matching_fmu_has_no_problems():
    comp = Component("C", "resources/C.fmu", connectors=[Connector("u", "input", "Real")],
                     parameters=[("inline", Parameter("k", "Real", 1.0))])
    assert interface_problems(comp, _variables(u="input", k="parameter"), "C.fmu", parameters=True) == []
