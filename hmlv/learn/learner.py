"""Weight learning on compiled domains: objective + optimiser, one call.

:func:`learn_compiled` takes one ``(CompiledModel, Evidence)`` pair per
training domain (all domains share the clause list, so parameter ``k`` means
the same clause everywhere), builds the objective the method needs, runs the
optimiser and returns a :class:`LearnResult`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from hmlv.errors import LearningError
from hmlv.ground.model import CompiledModel, Evidence
from hmlv.learn import optimize
from hmlv.learn.expect import CountStats, ExactEngine, MapEngine, MCSatEngine, default_samples
from hmlv.learn.network import LearningNetwork, build_learning_network, variable_atoms
from hmlv.learn.objective import GaussianPrior
from hmlv.learn.options import LearnOptions
from hmlv.learn.pll import PseudoLikelihood
from hmlv.learn.result import IterationRecord, LearnResult
from hmlv.learn.templates import TrainingWorld, ground_templates
from hmlv.learn.weights import WeightMap, weight_map_of

__all__ = ["learn_compiled", "build_networks", "check_memory", "log_odds_start",
           "periodic_iteration", "missing_atoms"]


def _check_aligned(models: Sequence[CompiledModel]) -> None:
    first = models[0]
    for m in models[1:]:
        if len(m.clauses) != len(first.clauses) or any(
                a.formulas != b.formulas for a, b in zip(m.clauses, first.clauses, strict=True)):
            raise LearningError(
                "the training databases give different clause lists (a '+' formula expands "
                "differently); hmlv needs the same clauses in every database")


def build_networks(worlds: Sequence[TrainingWorld], maps: Sequence[WeightMap],
                   non_evidence: set[str]) -> list[LearningNetwork]:
    """The learning network of every domain for discriminative learning."""
    return [build_learning_network(w, m, variable_atoms(w, non_evidence))
            for w, m in zip(worlds, maps, strict=True)]


class _Summed:
    """Sum the count statistics of several domains (they share the parameters)."""

    def __init__(self, engines: list) -> None:
        self.engines = engines

    def stats(self, w: np.ndarray) -> CountStats:
        parts = [e.stats(w) for e in self.engines]
        if len(parts) == 1:
            return parts[0]
        mean = sum(p.mean for p in parts)
        var = sum(p.var for p in parts)
        loglik = sum(p.log_likelihood for p in parts)
        return _MultiStats(mean, var, log_likelihood=loglik, parts=tuple(parts))

    def map_counts(self, w: np.ndarray) -> np.ndarray:
        return sum(e.map_counts(w) for e in self.engines)


class _MultiStats(CountStats):
    def __init__(self, mean, var, log_likelihood, parts):
        super().__init__(mean, var, log_likelihood=log_likelihood)
        object.__setattr__(self, "parts", parts)

    def hvp(self, d: np.ndarray) -> np.ndarray:
        return sum(p.hvp(d) for p in self.parts)


def learn_compiled(domains: Sequence[tuple[CompiledModel, Evidence]], options: LearnOptions,
                   rng: np.random.Generator,
                   callback: Callable[[IterationRecord], None] | None = None) -> LearnResult:
    """Learn the weights of the domains' shared clauses.

    Parameters
    ----------
    domains : sequence of (CompiledModel, Evidence)
        One pair per training domain, compiled in ``"learn"`` mode.
    options : LearnOptions
    rng : numpy.random.Generator
        The only source of randomness (MC-SAT, MaxWalkSAT).
    callback : callable, optional
        Called with each iteration's :class:`IterationRecord` (progress).

    Returns
    -------
    LearnResult
    """
    if not domains:
        raise LearningError("no training database")
    models = [m for m, _ in domains]
    _check_aligned(models)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    for model in models:
        check_memory(model, options.mem_limit_kb)
    worlds = [ground_templates(m, e) for m, e in domains]
    maps = [weight_map_of(m) for m in models]
    wmap = maps[0]
    prior = GaussianPrior.of(wmap.prior_mean, options.effective_prior_std, options.use_prior)
    timings["ground"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    if options.periodic_output:
        callback = _periodic(callback, options, models, maps)
    out = _fit(worlds, maps, options, rng, callback, prior)
    if options.em:
        out, worlds = _expectation_maximisation(out, worlds, maps, domains, options, rng,
                                                callback, prior)
    timings["learn"] = time.perf_counter() - t1
    clause_weights = tuple(m.clause_weights(out.weights) for m in maps)
    return LearnResult(options.method, out.weights, out.success, out.n_iter, out.message,
                       out.history, clause_weights, tuple(models), timings)


def check_memory(model: CompiledModel, mem_limit_kb: int | None) -> None:
    """``-memLimit``: refuse, before grounding, a model whose full groundings (learning
    grounds every clause over all its constants) are estimated larger than the limit."""
    from hmlv.ground.memory import MemoryGuard

    guard = MemoryGuard(mem_limit_kb)
    for clause in model.clauses:
        rows = float(np.prod([model.types[t].size for t in clause.var_types], dtype=np.float64))
        info = model.formulas[clause.formulas[0]] if clause.formulas else None
        guard.check(rows, len(clause.literals) + len(clause.var_types),
                    formula=info.text if info else "?", span=info.span if info else None)


def log_odds_start(worlds: Sequence[TrainingWorld], maps: Sequence[WeightMap]) -> np.ndarray:
    """``-dInitWithLogOdds``: each weight's start, the log odds of its clauses' groundings
    being true in the training worlds, ``log((true + 1) / (false + 1))``, signed as the
    clause's coefficient (a weight stored on the negated clause starts negated)."""
    n_weights = maps[0].n_weights
    true = np.zeros(n_weights)
    total = np.zeros(n_weights)
    for world, wmap in zip(worlds, maps, strict=True):
        learned = np.flatnonzero(wmap.index >= 0)
        counts = world.clause_true_counts()
        sizes = np.array([g.n_groundings for g in world.groundings], dtype=np.float64)
        np.add.at(true, wmap.index[learned], counts[learned])
        np.add.at(total, wmap.index[learned], sizes[learned])
    sign = np.ones(n_weights)
    learned = np.flatnonzero(maps[0].index >= 0)
    sign[maps[0].index[learned][::-1]] = np.sign(maps[0].coef[learned][::-1])
    return sign * np.log((true + 1.0) / (total - true + 1.0))


def _map_counts(engine: _Summed, subsequent: int | None):
    """The voted perceptron's MAP counts; from the second call on with ``subsequent``
    MaxWalkSAT flips (``-dMwsMaxSubsequentSteps``) when given."""
    def counts(w: np.ndarray) -> np.ndarray:
        out = engine.map_counts(w)
        if subsequent is not None:
            for part in engine.engines:
                part.max_steps = int(subsequent)
        return out

    return counts


def periodic_iteration(iteration: int) -> bool:
    """Whether ``-periodic`` writes after ``iteration``: 1, 2, 5, 10, 20, 50, 100, ..."""
    while iteration >= 10 and iteration % 10 == 0:
        iteration //= 10
    return iteration in (1, 2, 5)


def _periodic(callback, options: LearnOptions, models, maps):
    """The callback that also writes ``PATH.<iteration>`` on ``-periodic``'s schedule."""
    from hmlv.learn.writer import write_learned_mln

    def on_iteration(record: IterationRecord) -> None:
        if callback is not None:
            callback(record)
        if record.weights is None or not periodic_iteration(record.iteration):
            return
        clause_weights = tuple(m.clause_weights(record.weights) for m in maps)
        snapshot = LearnResult(options.method, record.weights, False, record.iteration,
                               f"after iteration {record.iteration}", (), clause_weights,
                               tuple(models), {})
        write_learned_mln(f"{options.periodic_output}.{record.iteration}", models[0], snapshot)

    return on_iteration


def _fit(worlds: Sequence[TrainingWorld], maps: Sequence[WeightMap], options: LearnOptions,
         rng: np.random.Generator, callback, prior: GaussianPrior) -> optimize.OptimOutcome:
    """One run of the method's optimiser on the training worlds as they stand."""
    wmap = maps[0]
    w0 = log_odds_start(worlds, maps) if options.init_log_odds and options.discriminative \
        else None
    if options.method == "pll":
        predicates = set(options.non_evidence) or None
        objective = PseudoLikelihood(worlds, maps, prior, predicates,
                                     options.g_equal_pred_weight)
        out = optimize.lbfgs(objective.evaluate, np.zeros(wmap.n_weights),
                             max_iter=options.g_max_iter, conv_thresh=options.g_conv_thresh,
                             callback=callback)
    else:
        nets = build_networks(worlds, maps, set(options.non_evidence))
        train = sum(n.train_counts for n in nets)
        if options.method == "vp" and options.vp_inference == "map":
            engine = _Summed([MapEngine(n, rng, options.mws_max_steps, tries=options.mws_tries)
                              for n in nets])
            out = optimize.voted_perceptron(
                _map_counts(engine, options.mws_subsequent_steps), train, prior,
                n_iter=options.n_iter, w0=w0,
                learning_rate=options.learning_rate, per_weight=options.per_weight,
                rescale_counts=sum(n.total_train_counts for n in nets),
                momentum=options.momentum, callback=callback,
                max_seconds=options.max_seconds)
        else:
            engine = _Summed([_engine(n, options, rng) for n in nets])
            if options.method == "vp":
                out = optimize.voted_perceptron(
                    lambda w: engine.stats(w).mean, train, prior, n_iter=options.n_iter,
                    learning_rate=options.learning_rate, per_weight=options.per_weight,
                    rescale_counts=sum(n.total_train_counts for n in nets),
                    momentum=options.momentum, average=False, callback=callback,
                    max_seconds=options.max_seconds, w0=w0)
            else:
                solver = (optimize.diagonal_newton if options.method == "dn"
                          else optimize.scaled_conjugate_gradient)
                out = solver(engine.stats, train, prior, n_iter=options.n_iter,
                             cg_lambda=options.cg_lambda, max_lambda=options.cg_max_lambda,
                             min_ll_change=options.cg_min_ll_change,
                             precondition=options.cg_precondition, callback=callback,
                             max_seconds=options.max_seconds,
                             average=options.averages_iterates, w0=w0)
    return out


#: largest number of EM rounds (``-withEM``): each re-fills the missing atoms and re-learns
EM_ROUNDS = 10


def missing_atoms(world: TrainingWorld, evidence: Evidence,
                  predicates: Sequence[str]) -> np.ndarray:
    """bool[n_atoms]: the atoms ``-withEM`` fills in.

    These are the ``?`` lines of every predicate, and the atoms of ``predicates``
    (the ``-ne`` and ``-ow`` predicates) that the database lists neither true nor
    false.
    """
    missing = np.zeros(world.n_atoms, dtype=bool)
    listed = np.zeros(world.n_atoms, dtype=bool)
    chosen = set(predicates)
    for p, pred in enumerate(world.model.predicates):
        ev = evidence.by_predicate.get(pred.name)
        if ev is not None:
            for lines in (ev.true, ev.false):
                if len(lines):
                    listed[np.atleast_1d(world.atoms.encode(p, lines))] = True
            if len(ev.unknown):
                missing[np.atleast_1d(world.atoms.encode(p, ev.unknown))] = True
        if pred.name in chosen and not world.computed[p]:
            lo, hi = int(world.atoms.offsets[p]), int(world.atoms.offsets[p + 1])
            missing[lo:hi] |= ~listed[lo:hi]
    return missing


def _complete(world: TrainingWorld, wmap: WeightMap, missing: np.ndarray, w: np.ndarray,
              rng: np.random.Generator) -> TrainingWorld:
    """The E step of hard EM: the missing atoms set to a MAP state under ``w``, given the
    rest of the world (exact per component when small, else MaxWalkSAT)."""
    from hmlv.infer import maxwalksat

    if not missing.any():
        return world
    lnet = build_learning_network(world, wmap, missing)
    network = lnet.with_weights(w)
    if network.n_vars == 0:
        return world
    state = maxwalksat.run(network, None, maxwalksat.Options(), rng).state
    truth = world.truth.copy()
    truth[network.var_atom] = np.asarray(state) > 0
    return replace(world, truth=truth)


def _expectation_maximisation(out, worlds, maps, domains, options: LearnOptions, rng,
                              callback, prior):
    """``-withEM``: alternate filling the missing atoms (MAP under the learned weights)
    and re-learning, until the filled values repeat or :data:`EM_ROUNDS` rounds."""
    queries = () if options.query_evidence else options.non_evidence
    chosen = [p for p in (*queries, *options.open_world) if p not in options.closed_world]
    masks = [missing_atoms(w, e, chosen) for w, (_, e) in zip(worlds, domains, strict=True)]
    for round_ in range(1, EM_ROUNDS + 1):
        filled = [_complete(w, m, mask, out.weights, rng)
                  for w, m, mask in zip(worlds, maps, masks, strict=True)]
        if all(np.array_equal(a.truth, b.truth) for a, b in zip(filled, worlds, strict=True)):
            return replace(out, message=f"{out.message}; EM settled after {round_} "
                                        f"round(s)"), worlds
        worlds = filled
        out = _fit(worlds, maps, options, rng, callback, prior)
    return replace(out, message=f"{out.message}; EM stopped after {EM_ROUNDS} rounds"), worlds


#: WalkSAT flips allowed for the jump of each ``sampler="samplesat"`` step
SAMPLESAT_WALK_STEPS = 1000
#: single-flip sweeps after each jump (they make the jump's biased solution closer to uniform)
SAMPLESAT_SWEEPS = 3


def _engine(lnet: LearningNetwork, options: LearnOptions, rng: np.random.Generator):
    if options.inference == "exact":
        return ExactEngine(lnet)
    n_samples = default_samples(options.max_steps, lnet.min_groundings)
    if options.sampler == "samplesat":
        return MCSatEngine(lnet, n_samples, rng, n_chains=1, walk_steps=SAMPLESAT_WALK_STEPS,
                           sweeps=SAMPLESAT_SWEEPS, accumulate=True)
    return MCSatEngine(lnet, n_samples, rng, pair_moves=options.pair_moves)
