"""The OpenTURNS bridge: a scenario's dispersions and outputs as OpenTURNS objects.

OpenTURNS is the library reliability engineers trust; through this bridge its
algorithms (subset simulation, NAIS, FORM, Sobol' estimators, ...) run on the
sepmj model:

* `joint_distribution(sc)`: the `[[dispersions]]` as an `ot.JointDistribution`
  with the same marginal laws (normal, truncated normal, uniform), bounds, and
  the Gaussian copula of `uncertainty.correlation_matrix` (an `ot.NormalCopula`
  of the same correlation of the underlying normal scores). Its inverse
  iso-probabilistic transform (generalized Nataf: lower Cholesky factor, normal
  CDF, marginal quantiles) is `uncertainty.normal_to_physical`.
* `model_function(sc, text)`: an `ot.Function` of the physical inputs x (P,)
  whose sample evaluation runs the whole sample as batched MuJoCo worlds,
  chunk by chunk, as tasks on the one executor interface (`sepmj.exec`): in
  process, or on a Dask cluster given a `distributed.Client`. Its output is a
  QUANTITY (in its unit) or an EVENT's margin g (g < 0 is the event; the
  quantity's unit), grammar in `sepmj.uq.quantities`.
* `vectorized_function(g, dim)`: the same wrapping of any vectorized numpy
  g (n, P) -> (n,), counting the points it evaluates.

A world that fails numerically gives NaN, as everywhere in sepmj. The rare-event
methods (`sepmj.uq.reliability.rare`) count a NaN margin as a failure for the
estimate they steer by, and report the estimate with it counted as safe too.

Pure statistics: nothing here draws.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import openturns as ot

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario
from sepmj.exec import worker
from sepmj.exec.base import make_executor
from sepmj.uq import mc, quantities, uncertainty
from sepmj.uq.uncertainty import Param

# Worlds per engine batch (one executor task): bounds memory; results do not depend on it.
BRIDGE_CHUNK = 1024


def marginal(q: Param) -> ot.Distribution:
    """One resolved dispersion as an OpenTURNS 1-d distribution, same law and support."""
    if q.law == "normal":
        return ot.Normal(q.nominal, q.scale)
    if q.law == "uniform":
        return ot.Uniform(q.lo, q.hi)
    if q.law == "truncnormal":
        return ot.TruncatedNormal(q.nominal, q.scale, q.lo, q.hi)
    raise SepmjError(f"{q.path}: law {q.law!r} has no OpenTURNS counterpart in the bridge")


def joint_distribution(sc: Scenario) -> ot.JointDistribution:
    """The scenario's dispersions, in file order, as one `ot.JointDistribution`.

    Marginals by `marginal`; the copula is `ot.NormalCopula` of
    `uncertainty.correlation_matrix(sc)` (the correlation of the normal scores,
    as ours), or the independent copula without correlations.

    Raises:
        SepmjError: no dispersions.
    """
    params = uncertainty.resolve(sc)
    if not params:
        raise SepmjError("the scenario has no [[dispersions]]: nothing is random")
    margs = [marginal(q) for q in params]
    for m, q in zip(margs, params, strict=True):
        m.setDescription([q.path])
    corr = uncertainty.correlation_matrix(sc)
    if np.array_equal(corr, np.eye(len(params))):
        return ot.JointDistribution(margs)
    r = ot.CorrelationMatrix(len(params))
    for i in range(len(params)):
        for j in range(i):
            r[i, j] = float(corr[i, j])
    return ot.JointDistribution(margs, ot.NormalCopula(r))


def vectorized_function(
    g: Callable[[np.ndarray], np.ndarray], dim: int, *, name: str = "g"
) -> tuple[ot.Function, list[int]]:
    """A vectorized numpy g (n, dim) -> (n,) as an `ot.Function` of dim inputs, one output.

    Returns:
        (the function, a counter [points evaluated]: OpenTURNS copies functions
        inside its algorithms, so their own call counters can read 0).
    """
    count = [0]

    def sample(x) -> np.ndarray:
        xa = np.asarray(x, dtype=float).reshape(-1, dim)
        count[0] += len(xa)
        return np.asarray(g(xa), dtype=float).reshape(-1, 1)

    f = ot.PythonFunction(dim, 1, func_sample=sample)
    f.setOutputDescription([name])
    return f, count


def batch_task(sc: Scenario, x: np.ndarray, what, nthread: int) -> tuple[np.ndarray, int]:
    """The task an executor runs: the worlds x (n, P) as one batch.

    Args:
        what: a `quantities.Quantity` or `quantities.Event`.

    Returns:
        ((n,) the quantity or the event's margin, NaN where a world failed;
        the number of failed worlds).
    """
    worker.setup()
    params = uncertainty.resolve(sc)
    res = mc.run_samples(sc, params, x, nthread=nthread)
    if isinstance(what, quantities.Event):
        k = what.threshold_param
        y = what.margin(res, x[:, k] if k is not None else None)
    else:
        y = np.where(res.failed, np.nan, what.values(res))
    return np.asarray(y, dtype=float), int(np.count_nonzero(res.failed))


class EngineModel:
    """The sepmj model as a vectorized function of physical inputs x (n, P) -> (n,).

    Each call runs the n worlds in chunks of `chunk`, one executor task each
    (`make_executor`: in process on a batch of `nthread` threads, or one
    single-threaded batch per task on the Dask cluster of `client`, the
    chunks then no larger than n / workers so that every worker gets one). Counts
    the worlds it ran (`runs`) and those that failed (`failed`).

    Args:
        sc: the scenario; its dispersions, in file order, are the inputs.
        text: a QUANTITY, or an EVENT (then the output is its margin g, in the
            quantity's unit; `event` is set).
        client: a `distributed.Client`, or None (in process).
        nthread: batch threads in process (0: all CPUs).
        chunk: worlds per task.
    """

    def __init__(
        self,
        sc: Scenario,
        text: str,
        *,
        client=None,
        nthread: int = 0,
        chunk: int = BRIDGE_CHUNK,
    ) -> None:
        self.sc, self.client, self.chunk = sc, client, int(chunk)
        self.nthread = 1 if client is not None else nthread
        self.params = uncertainty.resolve(sc)
        if not self.params:
            raise SepmjError("the scenario has no [[dispersions]]: nothing is random")
        paths = [q.path for q in self.params]
        if _looks_like_event(text):
            self.event = quantities.parse_event(text, sc, paths)
            self.what = self.event
            self.name = f"g[{self.event.text}]"
        else:
            self.event = None
            self.what = quantities.parse_quantity(text, sc)
            self.name = self.what.text
        self.runs = 0
        self.failed = 0

    @property
    def dim(self) -> int:
        return len(self.params)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, dtype=float))
        y = np.empty(len(x))
        size = self.chunk
        if self.client is not None:  # spread a batch over every worker of the cluster
            workers = max(1, len(self.client.scheduler_info().get("workers", {})))
            size = max(1, min(size, -(-len(x) // workers)))
        spans = [(a, min(a + size, len(x))) for a in range(0, len(x), size)]
        tasks = ((s, batch_task, (self.sc, x[s[0] : s[1]], self.what, self.nthread)) for s in spans)

        def on_done(s, f) -> None:
            vals, nfail = f.result()
            y[s[0] : s[1]] = vals
            self.failed += nfail

        from sepmj.uq import runner

        with make_executor(client=self.client, threads=1, tasks=len(spans)) as ex:
            runner.run_tasks(ex, tasks, on_done)
        self.runs += len(x)
        return y

    def function(self) -> ot.Function:
        """This model as an `ot.Function` (P inputs named by path, one output)."""
        f, _ = vectorized_function(self, self.dim, name=self.name)
        f.setInputDescription([q.path for q in self.params])
        return f


def _looks_like_event(text: str) -> bool:
    return text.strip() == "recontact" or any(c in text for c in "<>")


def model_function(sc: Scenario, text: str, *, client=None, nthread: int = 0) -> ot.Function:
    """The scenario's QUANTITY, or EVENT margin, as an `ot.Function` of x (P,) (`EngineModel`)."""
    return EngineModel(sc, text, client=client, nthread=nthread).function()


# FORM's central-difference step in physical units, as ours in standard units
# (`reliability.form.FORM_STEP_U`): a tenth of each input's sigma.
FORM_STEP_SIGMA = 0.1


def threshold_event(sc: Scenario, event: str, **kw) -> tuple[ot.ThresholdEvent, EngineModel]:
    """The EVENT as an `ot.ThresholdEvent` {g(X) < 0}, X ~ `joint_distribution(sc)`.

    The margin's gradient is central differences of FORM_STEP_SIGMA sigma per
    input: one batch of 2P worlds (OpenTURNS' default step, 1e-5 in the
    input's own unit, is below the engine's integration noise for a thrust
    in newtons).

    Args:
        kw: `EngineModel` options (client, nthread, chunk).

    Returns:
        (the event, the model that counts its worlds).
    """
    model = EngineModel(sc, event, **kw)
    if model.event is None:
        raise SepmjError(f"{event!r} is a quantity, not an event (QUANTITY<THRESHOLD)")
    f = model.function()
    sig = [FORM_STEP_SIGMA * q.sigma for q in model.params]
    f.setGradient(ot.CenteredFiniteDifferenceGradient(sig, f.getEvaluation()))
    x = ot.RandomVector(joint_distribution(sc))
    return ot.ThresholdEvent(ot.CompositeRandomVector(f, x), ot.Less(), 0.0), model


def form_algorithm(event: ot.ThresholdEvent, solver: ot.OptimizationAlgorithm | None = None):
    """`ot.FORM` of the event from the origin of standard space (the inputs' medians),
    by `ot.AbdoRackwitz` unless another solver is given."""
    solver = solver or ot.AbdoRackwitz()
    dim = event.getAntecedent().getDimension()
    solver.setStartingPoint([0.0] * dim)
    try:  # OpenTURNS >= 1.24: the start is the solver's, in standard space
        return ot.FORM(solver, event)
    except TypeError:
        return ot.FORM(solver, event, event.getAntecedent().getDistribution().getMedian())


def descent_starts(
    event: ot.ThresholdEvent, n_axes: int | None = None, radius: float = 2.0
) -> list[list[float]]:
    """Starting points for a multi-start FORM, in standard space: the origin, and a
    point at `radius` along the descent direction of g on each of the n_axes inputs
    with the largest |dg/du| at the origin (all inputs by default).

    The gradient is OpenTURNS' own (the bridge's central differences, one batch of
    2P worlds), of g composed with the inverse iso-probabilistic transform. A limit
    state with several points of g = 0 that satisfy the optimality test (the paper
    case at +3 s has two, beta 2.05 and 3.27) sends a local search from the origin
    to either; starts along the most important descent directions find the nearer.

    Returns:
        (1 + n_axes) points, each a list of P floats.
    """
    dist = event.getAntecedent().getDistribution()
    dim = dist.getDimension()
    g = ot.ComposedFunction(event.getFunction(), dist.getInverseIsoProbabilisticTransformation())
    grad = np.array(g.gradient([0.0] * dim)).ravel()
    order = np.argsort(-np.abs(grad), kind="stable")[: dim if n_axes is None else n_axes]
    starts = [[0.0] * dim]
    for i in order:
        u = [0.0] * dim
        u[int(i)] = -radius * float(np.sign(grad[i]) or 1.0)
        starts.append(u)
    return starts


def form_multistart(event: ot.ThresholdEvent, starts: list[list[float]]):
    """`ot.FORM` (AbdoRackwitz) from each start; the result of smallest beta among the
    runs that end on the limit state, with the number of starts that failed.

    Returns:
        (the `ot.FORMResult`, or None if every start failed; failures, int).
    """
    best, failed = None, 0
    for u0 in starts:
        solver = ot.AbdoRackwitz()
        solver.setStartingPoint(list(u0))
        algo = ot.FORM(solver, event)
        try:
            algo.run()
        except Exception:  # noqa: BLE001 - OpenTURNS raises its own on a failed search
            failed += 1
            continue
        res = algo.getResult()
        if best is None or res.getHasoferReliabilityIndex() < best.getHasoferReliabilityIndex():
            best = res
    return best, failed
