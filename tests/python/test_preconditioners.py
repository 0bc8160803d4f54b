"""The three CG preconditioners solve the same problem: a second algorithm
(the dense active set) is the truth, on a rough profile and on a time run."""

import numpy as np
import pytest

import viscorough as vr


@pytest.fixture(scope="module")
def rough():
    return vr.self_affine_profile(4.5e-6, 4.5e-4, 0.6, scales=16, seed=3)


@pytest.mark.parametrize("separation", [0.1, 0.35, 1.0])
def test_preconditioners_agree_with_active_set(rough, separation):
    s = separation * rough.h_rms
    reference = vr.elastic_contact(rough, E=1e6, separation=s, solver="active-set")
    iterations = {}
    for preconditioner in ("cluster", "fft", "none"):
        solution = vr.elastic_contact(
            rough, E=1e6, separation=s, preconditioner=preconditioner
        )
        # Measured: load differences 4e-12 to 2.1e-10 relative at tol 1e-10 (a gap
        # error becomes a pressure error amplified up to ~N by the inverse
        # kernel); contact sets identical.
        assert solution.load == pytest.approx(reference.load, rel=1e-8)
        assert np.array_equal(solution.pressure > 0, reference.pressure > 0)
        iterations[preconditioner] = solution.iterations
    # What the preconditioners are for (iteration counts are deterministic):
    # measured cluster 23-46, fft 37-89, none 103-248 on these cases.
    assert iterations["cluster"] < iterations["none"]
    assert iterations["fft"] < iterations["none"]


def test_preconditioners_give_the_same_cycle(rough):
    material = vr.Material.standard_linear_solid(E0=1e6, E_inf=1e7, tau=0.1)
    law = vr.SinusoidalSeparation.from_dimensionless(0.35, 0.035, 6.8, rough.h_rms, 0.1)
    works = {}
    for preconditioner in ("cluster", "fft", "none"):
        result = vr.simulate(rough, material, law, steps_per_cycle=16, cycles=2,
                             preconditioner=preconditioner)
        works[preconditioner] = result.dissipated_work()[-1]
    # Measured: W agrees to 1.5e-10 (fft) and 5.1e-10 (none) relative to cluster.
    assert works["fft"] == pytest.approx(works["cluster"], rel=1e-8)
    assert works["none"] == pytest.approx(works["cluster"], rel=1e-8)


def test_unknown_preconditioner_raises(rough):
    with pytest.raises(ValueError, match="preconditioner"):
        vr.elastic_contact(rough, E=1e6, separation=rough.h_rms, preconditioner="ilu")


def test_cluster_preconditioner_that_stagnates_falls_back_to_fft():
    """A state set far from the run's (the paper's solid at Omega = 600: the
    internal variable made periodic for the first cycle's increments and the
    last pressure shifted by its level error, -E0 C q_mean, as a periodic-state
    jump tried for slow Prony modes set it), from the previous-cycle warm start:
    the cluster preconditioner's balanced step cycled there and missed the
    tolerance in 20000 iterations (a residual stuck near 2). The solve now
    goes on with the FFT inverse kernel once the cluster's best residual has
    not halved in 200 iterations, and the run is the one the FFT
    preconditioner alone gives (truth)."""
    from viscorough import _core
    from viscorough.study import Study

    profile = Study.paper(realizations=1, **{
        "profile.scales": 32, "profile.points_per_min_wavelength": 8}).make_profile(0, 0)
    material = vr.Material.standard_linear_solid(1e6, 1e7, 0.1, 0.5)
    law = vr.SinusoidalSeparation(0.35 * profile.h_rms, 0.035 * profile.h_rms, 6000.0)
    steps = 32
    step = law.period / steps
    (creep,), (tau,) = material.creep_coefficients, material.times
    decay, weight = np.exp(-step / tau), -np.expm1(-step / tau) / (step / tau)

    def stepper(preconditioner):
        return _core.Stepper(
            profile.heights, [profile.heights.size], [profile.length],
            material.to_core(), solver_options=_core.SolverOptions(
                tol=1e-10, max_iterations=20000, preconditioner=preconditioner),
            warm_start_period=steps)

    def cycle(run, k):
        times = step * np.arange(k * steps + 1, (k + 1) * steps + 1)
        return run.run(list(times), _core.Control.separation, list(law(times)), [])

    runs, start = {}, float(law(np.zeros(1))[0])
    for preconditioner in ("cluster", "fft"):
        run = runs[preconditioner] = stepper(preconditioner)
        run.reset(_core.Start.relaxed, _core.Control.separation, start)
        run.run([0.0], _core.Control.separation, [start], [])
    internal = runs["cluster"].state()[:, 0].copy()
    for run in runs.values():
        cycle(run, 0)
    pressures = runs["cluster"].last_cycle_pressures()
    mean, periodic = np.zeros_like(internal), np.zeros_like(internal)
    for phase in range(1, steps + 1):
        increment = weight * (pressures[phase] - pressures[phase - 1])
        internal = decay * internal + increment
        periodic = decay * periodic + increment
        mean += internal / steps
    far = runs["cluster"].state()
    far[:, 0] = periodic / (1.0 - decay**steps)  # the cycle's periodic internal state
    far[:, 1] -= material.E0 * creep * mean
    # Each run keeps its previous-cycle warm start, which from the far state
    # is a far-off first guess.
    loads = {}
    for preconditioner, run in runs.items():
        run.set_state(far)
        loads[preconditioner] = np.asarray(cycle(run, 1).load)
    # Measured: 3.2e-10 relative (tol 1e-10); the bound is the module's. With
    # the fallback disabled the cluster run raised ConvergenceError.
    np.testing.assert_allclose(loads["cluster"], loads["fft"], rtol=1e-8)


def test_cold_solve_beyond_the_coarse_bound_agrees_with_fft():
    """More contact patches than the coarse space has levels (1024): the
    grouped coarse space and, in this cold solve, MPRGP's Gamma = 3. Truth:
    the FFT preconditioner's solution (no coarse space, Gamma = 1)."""
    n = 16384
    x = np.arange(n) / n
    # 2048 crests of 8 points each on a long wave: every crest touches.
    heights = 1e-6 * (np.cos(2 * np.pi * 2048 * x) + 0.3 * np.cos(2 * np.pi * 3 * x))
    profile = vr.Profile(heights - heights.mean(), length=0.01)
    s = 0.2 * profile.h_rms
    solutions = {preconditioner: vr.elastic_contact(profile, E=1e6, separation=s,
                                                    preconditioner=preconditioner)
                 for preconditioner in ("cluster", "fft")}
    touching = solutions["cluster"].pressure > 0
    patches = int(np.count_nonzero(touching & ~np.roll(touching, 1)))
    assert patches > 1024
    # Measured: the same contact set, loads 1.5e-10 apart (tol 1e-10; 192
    # iterations against 376).
    assert np.array_equal(touching, solutions["fft"].pressure > 0)
    assert solutions["cluster"].load == pytest.approx(solutions["fft"].load, rel=1e-8)
