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

    def evaluate(z, zdot):
        """u for one input pair (floats) or for arrays of them (fuzzylite 8 evaluates arrays element-wise in one
        call: the same values, 30 times faster than one call per pair for 500 pairs)."""
        engine.input_variable("z").value = z
        engine.input_variable("zd").value = zdot
        engine.process()
        u = np.asarray(engine.output_variable("u").value, dtype=float)
        return u if np.ndim(z) else float(u.ravel()[0])

    return evaluate


def skfuzzy_simulation(rb: RuleBase, points: int = 2001, cache: bool = True):
    """A scikit-fuzzy ControlSystemSimulation of the rule base as ``evaluate(z, zdot) -> outputs``; inputs must
    lie in [-1, 1].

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

    def evaluate(z_values, zdot_values) -> np.ndarray:
        """The outputs of scikit-fuzzy's simulation for the inputs (floats or equal-length arrays), in one
        compute: scikit-fuzzy 0.5 takes arrays, each element evaluated as alone (on 2026-12-22 the same bits as
        50 inputs one at a time)."""
        sim.input["z"] = np.atleast_1d(np.asarray(z_values, dtype=float))
        sim.input["zd"] = np.atleast_1d(np.asarray(zdot_values, dtype=float))
        sim.compute()
        return np.atleast_1d(np.asarray(sim.output["u"], dtype=float))

    return evaluate


class PreviousBatchPlant:
    """The plant engine before issue 18 (test-only oracle): every integration step the (30 x 40) Newmark map
    ``[q; v; a]_{j+1} = T(c_semi) [q; v; a; F_{j+1}]`` of the textbook average-acceleration step (beta = 1/4,
    gamma = 1/2) on the 30-state [q, q', q''], c_semi held over the control period, factorised afresh for each new
    damping (no Woodbury, no composition); the same start (:func:`shems_plant.plant.stationary_state`), inputs and
    observation columns as :class:`shems_plant.plant.BatchPlant`, whose input sampler it borrows."""

    def __init__(self, params):
        from shems_plant.model import N_DOF
        from shems_plant.plant import BatchPlant, reference_damping, stationary_state

        self._plant = BatchPlant(params)  # inputs, static equilibrium, checks: not what this oracle checks
        self.n, self.h, p = N_DOF, self._plant.h, self._plant
        self.x = np.zeros((p.n_scenarios, 4 * N_DOF))  # [q, v, a, F_{j+1}]
        for i, (par, model, road, engine) in enumerate(zip(p.params, p.models, p.roads, p.engines)):
            self.x[i, : 3 * N_DOF] = stationary_state(model, road, engine, self.h, reference_damping(par))
        self._c_semi, self._T = None, None
        self.step = 0

    @property
    def finished(self):
        return self.step >= self._plant.n_steps

    def step_map(self, c_semi):
        """(N, 30, 40) T of the textbook step for c_semi (N, 4): S(c_semi) = K + 2/h C + 4/h^2 M solved afresh."""
        n, h, maps = self.n, self.h, []
        for model, c in zip(self._plant.models, c_semi):
            M, C, K = model.M, model.damping(c), model.K
            S = K + (2 / h) * C + (4 / h**2) * M
            rhs = np.hstack([(4 / h**2) * M + (2 / h) * C, (4 / h) * M + C, M, np.eye(n)])  # S q_{j+1} = rhs x
            q1 = np.linalg.solve(S, rhs)
            a1 = (4 / h**2) * (q1 - np.hstack([np.eye(n), np.zeros((n, 3 * n))]))
            a1 -= np.hstack([np.zeros((n, n)), (4 / h) * np.eye(n), np.eye(n), np.zeros((n, n))])
            v1 = np.hstack([np.zeros((n, n)), np.eye(n), (h / 2) * np.eye(n), np.zeros((n, n))]) + (h / 2) * a1
            maps.append(np.vstack([q1, v1, a1]))
        return np.array(maps)

    def observe(self):
        """The observation of the current step: the engine's columns from the old state (a BatchObservation)."""
        from shems_plant.plant import _STATE_OUTPUTS, OBSERVATION_SIZE, OBSERVATION_SLICES, BatchObservation

        n, p = self.n, self._plant
        q, v, a = self.x[:, :n] - p.q_static, self.x[:, n : 2 * n], self.x[:, 2 * n : 3 * n]
        G, Ge = np.array([m.G_mount for m in p.models]), np.array([m.G_engine_point for m in p.models])
        values = np.empty((p.n_scenarios, OBSERVATION_SIZE))
        values[:, OBSERVATION_SLICES["z_rel"]] = np.einsum("nij,nj->ni", G, q)
        values[:, OBSERVATION_SLICES["zdot_rel"]] = np.einsum("nij,nj->ni", G, v)
        values[:, OBSERVATION_SLICES["zdot_engine"]] = np.einsum("nij,nj->ni", Ge, v)
        values[:, OBSERVATION_SLICES["body"]] = a[:, :3]  # z_b, phi, theta
        values[:, OBSERVATION_SLICES["engine_accel"]] = a[:, 3:6]  # z_e, phi_e, theta_e
        values[:, _STATE_OUTPUTS:] = p._inputs_from(self.step * p.substeps, 1)[0, :, n:]
        return BatchObservation(self.step, self.step * p.control_period, values)

    def advance(self, c_semi):
        """One control period of ``substeps`` textbook steps with c_semi (N, 4) held."""
        n, p = self.n, self._plant
        if self._c_semi is None or not np.array_equal(c_semi, self._c_semi):
            self._T, self._c_semi = self.step_map(c_semi), np.array(c_semi, dtype=float)
        forces = p._inputs_from(self.step * p.substeps + 1, p.substeps)[:, :, :n]
        for force in forces:
            self.x[:, 3 * n :] = force
            self.x[:, : 3 * n] = np.einsum("nij,nj->ni", self._T, self.x)
        self.step += 1

    @property
    def state(self):
        """(q, q', q'') (N, 10) each."""
        n = self.n
        return self.x[:, :n].copy(), self.x[:, n : 2 * n].copy(), self.x[:, 2 * n : 3 * n].copy()
