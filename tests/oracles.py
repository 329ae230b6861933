"""The paper's rule bases rebuilt in two independent fuzzy libraries (test-only oracles)."""

import numpy as np

from shems_controller.fuzzy import RuleBase


def _input_centres(rb: RuleBase):
    n = len(rb.input_labels)
    c = np.linspace(-1.0, 1.0, n)
    return c, c[1] - c[0]


def pyfuzzylite_engine(rb: RuleBase, resolution: int = 2001):
    """A fuzzylite Mamdani engine with real shoulders (Ramp) as outer input sets; takes raw inputs."""
    import fuzzylite as fl

    c, h = _input_centres(rb)
    n = c.size

    def terms():
        out = [fl.Ramp(rb.input_labels[0], c[1], c[0])]
        out += [fl.Triangle(rb.input_labels[i], c[i] - h, c[i], c[i] + h) for i in range(1, n - 1)]
        return out + [fl.Ramp(rb.input_labels[-1], c[-2], c[-1])]

    oc = np.asarray(rb.output_centres)
    oh = oc[1] - oc[0]
    engine = fl.Engine(
        name=rb.name,
        input_variables=[
            fl.InputVariable(name="z", minimum=-1, maximum=1, lock_range=False, terms=terms()),
            fl.InputVariable(name="zd", minimum=-1, maximum=1, lock_range=False, terms=terms()),
        ],
        output_variables=[
            fl.OutputVariable(
                name="u",
                minimum=rb.output_range[0],
                maximum=rb.output_range[1],
                lock_range=False,
                lock_previous=False,
                default_value=fl.nan,
                aggregation=fl.Maximum(),
                defuzzifier=fl.Centroid(resolution=resolution),
                terms=[fl.Triangle(label, x - oh, x, x + oh) for label, x in zip(rb.output_labels, oc)],
            )
        ],
    )
    rules = [
        fl.Rule.create(f"if zd is {a} and z is {b} then u is {rb.rule(a, b)}")
        for a in rb.input_labels
        for b in rb.input_labels
    ]
    engine.rule_blocks = [
        fl.RuleBlock(
            name="rules",
            conjunction=fl.Minimum(),
            disjunction=fl.Maximum(),
            implication=fl.Minimum(),
            activation=fl.General(),
            rules=rules,
        )
    ]
    for rule in rules:
        rule.load(engine)

    def evaluate(z: float, zdot: float) -> float:
        engine.input_variable("z").value = z
        engine.input_variable("zd").value = zdot
        engine.process()
        return float(np.asarray(engine.output_variable("u").value).ravel()[0])

    return evaluate


def skfuzzy_simulation(rb: RuleBase, points: int = 2001, cache: bool = True):
    """A scikit-fuzzy ControlSystemSimulation of the rule base; inputs must lie in [-1, 1].

    ``cache=False`` makes every evaluation compute (scikit-fuzzy otherwise reuses results of inputs it
    has seen, which a benchmark must not count)."""
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    c, h = _input_centres(rb)
    universe = np.linspace(-1.0, 1.0, points)
    out_universe = np.linspace(*rb.output_range, points)
    z = ctrl.Antecedent(universe, "z")
    zd = ctrl.Antecedent(universe, "zd")
    u = ctrl.Consequent(out_universe, "u", defuzzify_method="centroid")
    for variable in (z, zd):
        for label, centre in zip(rb.input_labels, c):
            variable[label] = fuzz.trimf(universe, [centre - h, centre, centre + h])
    oc = np.asarray(rb.output_centres)
    oh = oc[1] - oc[0]
    for label, centre in zip(rb.output_labels, oc):
        u[label] = fuzz.trimf(out_universe, [centre - oh, centre, centre + oh])
    rules = [ctrl.Rule(zd[a] & z[b], u[rb.rule(a, b)]) for a in rb.input_labels for b in rb.input_labels]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=cache)

    def evaluate(z_value: float, zdot_value: float) -> float:
        sim.input["z"] = z_value
        sim.input["zd"] = zdot_value
        sim.compute()
        return float(sim.output["u"])

    return evaluate
