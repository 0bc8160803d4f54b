"""Studies of areal surfaces: the [surface] section (issue 13), its errors (key
and line), its cases through the execution into a store, resume, and the
fingerprint.

Truths: a case's W~ is simulate on the seed rule's surface with W~ =
W/(E0 h_rms^2 lambda) of a square cell (DESIGN.md section 10), computed here by
hand; h_rms and m2 are exact similarities on surfaces too (section 10 with
section 8); a profile extruded across a square cell gives the 1D study's W~.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_bad_key_is_located, counting, line_of, write

import viscorough as vr
from viscorough.execution import case_memory, run_case, run_study
from viscorough.report import write_report
from viscorough.store import StoreMismatchError, open_results
from viscorough.study import (
    GridSpec,
    ProfileSpec,
    SearchSpec,
    SolverSpec,
    Study,
    StudyError,
    SurfaceSpec,
)

EXAMPLE = Path(__file__).parents[2] / "examples" / "surface_study_small.toml"
RESULTS = ("work", "cycles", "work_max", "omega_max", "peak_at_edge",
           "search_converged", "search_omega", "search_work", "solver_calls",
           "wavelength", "status")

SURFACE_TEXT = """\
name = "tiny-surface"
realizations = 2
seed = 5

[material]
E0 = 1e6
E_inf = 1e7
tau = 0.1

[surface]
h_rms = 4.5e-6
m2 = 4.5e-4
hurst = 0.6
rolloff = 2
scales = 4
points_per_min_wavelength = 4

[law]
s0 = 0.35
ds = 0.035

[frequencies]
omega = [1.0, 6.8]

[grid]
hurst = [0.6, 0.8]

[search]
omega_min = 2.0
omega_max = 20.0
points_per_decade = 2
tolerance = 0.05
max_evaluations = 8

[solver]
steps_per_cycle = 16
tol = 1e-10
"""

PROFILE_SECTION = """\
[profile]
h_rms = 4.5e-6
m2 = 4.5e-4
hurst = 0.6
rolloff = 2
scales = 4
points_per_min_wavelength = 4
"""


def surface_section(text: str) -> tuple:
    """(start, end) of the [surface] section in `text`."""
    start = text.index("[surface]")
    return start, text.index("[law]")


@pytest.fixture(scope="module")
def study() -> Study:
    """32 x 32 points, two realizations, H = 0.6 and 0.8, two Omega and a
    small search: 4 cases of a few hundredths of a second each."""
    return Study.from_toml_text(SURFACE_TEXT)


@pytest.fixture(scope="module")
def reference(study, tmp_path_factory):
    return run_study(study, tmp_path_factory.mktemp("surface") / "r.zarr",
                     serial=True, progress=False, similarity=False)


# ----------------------------------------------------------------------------
# The section


def test_surface_section_reads_and_round_trips(study):
    spec = study.surface
    assert study.profile is None and study.geometry is spec
    assert (spec.h_rms, spec.m2, spec.hurst) == (4.5e-6, 4.5e-4, 0.6)
    assert (spec.rolloff, spec.scales, spec.points_per_min_wavelength) == (2, 4, 4)
    assert spec.grid_points == 32 * 32
    assert case_memory(study)[1] == 32 * 32
    assert [p.hurst for p in study.points()] == [0.6, 0.8]
    again = Study.from_toml_text(study.to_toml())
    assert again == study and again.fingerprint() == study.fingerprint()
    assert "[surface]" in study.to_toml() and "[profile]" not in study.to_toml()
    # Left out, the generator keys take self_affine_surface's defaults (512^2).
    defaults = SurfaceSpec(h_rms=1e-6, m2=1e-4, hurst=0.7)
    assert (defaults.scales, defaults.points_per_min_wavelength) == (16, 8)
    assert defaults.grid_points == 512**2


def test_make_geometry_follows_the_seed_rule(study):
    for point, hurst in enumerate((0.6, 0.8)):
        for realization in range(2):
            surface = study.make_geometry(point, realization)
            assert isinstance(surface, vr.Surface)
            truth = vr.self_affine_surface(4.5e-6, 4.5e-4, hurst, rolloff=2, scales=4,
                                           points_per_min_wavelength=4,
                                           seed=5 + realization)
            np.testing.assert_array_equal(surface.heights, truth.heights)
            assert surface.size == truth.size
    # The name from before surfaces still works.
    np.testing.assert_array_equal(study.make_profile(0, 1).heights,
                                  study.make_geometry(0, 1).heights)


def test_both_or_neither_section_is_refused(tmp_path):
    both = SURFACE_TEXT.replace("[law]", PROFILE_SECTION + "\n[law]")
    path = write(tmp_path, both)
    with pytest.raises(StudyError, match="not both") as caught:
        Study.from_toml(path)
    assert caught.value.key == "surface"
    assert caught.value.line == line_of(both, "[surface]")
    assert str(caught.value).startswith(f"{path}:{caught.value.line}: surface: give "
                                        "the [profile] section")

    start, end = surface_section(SURFACE_TEXT)
    neither = SURFACE_TEXT[:start] + SURFACE_TEXT[end:]
    with pytest.raises(StudyError, match=r"profile: missing: the \[profile\] section "
                                         r"\(a line profile.* or the \[surface\] "
                                         "section") as caught:
        Study.from_toml(write(tmp_path, neither))
    assert caught.value.key == "profile"

    # The same rule in Python.
    spec = SurfaceSpec(h_rms=1e-6, m2=1e-4, hurst=0.7)
    with pytest.raises(StudyError, match="not both"):
        Study(profile=ProfileSpec(h_rms=1e-6, m2=1e-4, hurst=0.7), surface=spec)
    with pytest.raises(StudyError, match="profile: missing"):
        Study()
    with pytest.raises(StudyError, match="surface: must be a SurfaceSpec"):
        Study(surface=ProfileSpec(h_rms=1e-6, m2=1e-4, hurst=0.7))


@pytest.mark.parametrize(
    "old, new, key, needle, words",
    [
        # a missing statistic: the line of the section
        ("hurst = 0.6\n", "", "surface.hurst", "[surface]", "missing (or give a "
         "surface file)"),
        # out of range, by the generator's own rule
        ("hurst = 0.6\n", "hurst = 1.2\n", "surface.hurst", "hurst = 1.2", "(0, 1)"),
        ("points_per_min_wavelength = 4", "points_per_min_wavelength = 2",
         "surface.points_per_min_wavelength", "points_per_min_wavelength", ">= 3"),
        ("rolloff = 2", 'rolloff = 2\namplitudes = "uniform"', "surface.amplitudes",
         "amplitudes", "gaussian"),
        # a profile's key in a surface section, with a suggestion
        ("rolloff = 2", "rolloff = 2\nlength = 1e-3", "surface.length", "length",
         "allowed:"),
        ("rolloff = 2", "rolloff = 2\nperiodise = 'wrap'", "surface.periodise",
         "periodise", "did you mean 'periodize'"),
        # a file's key with a generated surface is not silently ignored
        ("rolloff = 2", 'rolloff = 2\nperiodize = "wrap"', "surface.periodize",
         "periodize", "only with a surface file"),
    ],
)
def test_bad_surface_keys_name_the_key_and_the_line(tmp_path, old, new, key, needle,
                                                   words):
    assert_bad_key_is_located(tmp_path, SURFACE_TEXT, old, new, key, needle, words)


# ----------------------------------------------------------------------------
# A measured map


def measured_text(tmp_path, lines: str, realizations: int = 1) -> str:
    start, end = surface_section(SURFACE_TEXT)
    text = SURFACE_TEXT[:start] + "[surface]\n" + lines + "\n" + SURFACE_TEXT[end:]
    text = text.replace("realizations = 2", f"realizations = {realizations}")
    return text.replace("hurst = [0.6, 0.8]", "m2 = [1e-3]\nh_rms = [2e-6]")


def save_map(tmp_path, name: str = "map.npy") -> np.ndarray:
    """A 24 x 16 map in um: two cosines and a tilt (removed by detrend)."""
    x = np.arange(24)[:, None] / 24
    y = np.arange(16)[None, :] / 16
    heights = (np.cos(2 * np.pi * 2 * x) + 0.5 * np.sin(2 * np.pi * 3 * y)
               + 0.3 * x + 0.1 * y)
    np.save(tmp_path / name, heights)
    return heights


def test_a_map_file_without_periodize_is_refused(tmp_path):
    save_map(tmp_path)
    text = measured_text(tmp_path, 'file = "map.npy"\nsize = [24.0, 16.0]\n'
                                   'unit = "um"')
    with pytest.raises(StudyError, match="surface.periodize: missing: a measured map "
                                         "is not periodic") as caught:
        Study.from_toml(write(tmp_path, text))
    assert caught.value.line == line_of(text, "[surface]")

    for lines, key, words in (
            ('file = "map.npy"\nsize = [24.0]\nperiodize = "wrap"', "surface.size",
             "two lengths"),
            ('file = "map.npy"\nsize = [24.0, 16.0]\nperiodize = "tile"',
             "surface.periodize", "'mirror', 'wrap'"),
            ('file = "map.npy"\nsize = [24.0, 16.0]\nperiodize = "wrap"\nhurst = 0.7',
             "surface.hurst", "leave it out with a surface file"),
            ('file = "map.npy"\nsize = [24.0, 16.0]\nperiodize = "wrap"\nscales = 8',
             "surface.scales", "only for a generated surface"),
            ('file = "absent.npy"\nsize = [24.0, 16.0]\nperiodize = "wrap"',
             "surface.file", "cannot read the surface")):
        bad = measured_text(tmp_path, lines)
        with pytest.raises(StudyError, match=words) as caught:
            Study.from_toml(write(tmp_path, bad))
        assert caught.value.key == key, lines
        needle = key.split(".")[1] + " ="
        assert caught.value.line == line_of(bad, needle), lines

    # One realization, and H cannot be varied.
    lines = 'file = "map.npy"\nsize = [24.0, 16.0]\nperiodize = "wrap"'
    with pytest.raises(StudyError, match="a surface file is one realization"):
        Study.from_toml(write(tmp_path, measured_text(tmp_path, lines, 2)))
    with pytest.raises(StudyError, match="a measured surface's H cannot be varied"):
        Study.from_toml(write(tmp_path, measured_text(tmp_path, lines).replace(
            "[grid]\n", "[grid]\nhurst = [0.6]\n")))


def test_a_measured_map_scaled_to_each_point(tmp_path):
    save_map(tmp_path)
    text = measured_text(tmp_path, 'file = "map.npy"\nsize = [24.0, 16.0]\n'
                                   'unit = "um"\nperiodize = "mirror"')
    study = Study.from_toml(write(tmp_path, text))
    assert Path(study.surface.file) == tmp_path / "map.npy"  # relative to the study
    truth = vr.Surface.from_file(tmp_path / "map.npy", size=(24.0, 16.0), unit="um",
                                 periodize="mirror")
    base, scaled, slope = (study.make_geometry(p, 0) for p in range(3))
    np.testing.assert_array_equal(base.heights, truth.heights)
    assert base.shape == (48, 32) and base.size == pytest.approx((48e-6, 32e-6))
    assert np.isnan(study.points()[0].hurst)
    assert study.points()[0].h_rms == pytest.approx(truth.h_rms, rel=1e-12)
    # The m2 point: the map's shape with m2 = 1e-3 (the full gradient) and
    # the same h_rms; the h_rms point: heights and periods x 2e-6 / h_rms.
    assert slope.m2 == pytest.approx(1e-3, rel=1e-9)
    assert slope.h_rms == pytest.approx(truth.h_rms, rel=1e-12)
    factor = 2e-6 / truth.h_rms
    np.testing.assert_allclose(scaled.heights, factor * truth.heights, rtol=1e-12)
    assert scaled.size == pytest.approx((factor * 48e-6, factor * 32e-6), rel=1e-12)
    assert study.similarity_key(0, 0) == study.similarity_key(2, 0)
    assert Study.from_toml_text(study.to_toml()) == study
    # The fingerprint follows the file's content, not its path.
    fingerprint = study.fingerprint()
    np.save(tmp_path / "map.npy", 2 * np.load(tmp_path / "map.npy"))
    assert study.fingerprint() != fingerprint


# ----------------------------------------------------------------------------
# Running


def test_stored_work_is_simulate_on_the_seed_rules_surface(study, reference):
    """Each case against simulate on vr.self_affine_surface(seed = seed + r),
    W~ = W/(E0 h_rms^2 lambda) by hand (a square cell, lambda = Lx): the first
    Omega from the relaxed state, the second from the first one's steady state
    (run_case's continuation in Omega)."""
    material = study.material.build()
    assert np.all(reference["status"] == 1)
    for point, hurst in enumerate((0.6, 0.8)):
        for realization in range(2):
            surface = vr.self_affine_surface(4.5e-6, 4.5e-4, hurst, rolloff=2,
                                             scales=4, points_per_min_wavelength=4,
                                             seed=5 + realization)
            length = surface.size[0]
            assert surface.size[1] == length
            works, start = [], None
            for omega in study.omega:
                law = vr.SinusoidalSeparation.from_dimensionless(
                    0.35, 0.035, omega, surface.h_rms, 0.1)
                result = vr.simulate(surface, material, law, cycles=None,
                                     start=start, options=study.solver)
                start = result.final_state
                works.append(result.dissipated_work()[-1]
                             / (1e6 * surface.h_rms**2 * length))
                # and viscorough.dimensionless says the same
                assert vr.dimensionless(result).dissipated_work[-1] == \
                    pytest.approx(works[-1], rel=1e-14)
            case = reference.sel(point=point, realization=realization)
            # The same simulations: equal to round-off (measured: 1.5e-16, the
            # order of the divisions by lambda and by Lx Ly).
            np.testing.assert_allclose(case["work"], works, rtol=1e-14)
            assert float(case["wavelength"]) == length
    # The search found a maximum inside its range, at least the listed values.
    assert np.all(reference["work_max"] >= reference["work"].max("omega") * (1 - 1e-12))
    assert np.all(reference["peak_at_edge"] == 0)


def test_h_rms_and_m2_are_exact_similarities_on_surfaces(tmp_path):
    """Every combination of two h_rms and two m2, each computed (similarity
    off): W~ and W~_max are the base point's; then the same with the copies."""
    study = Study(
        surface=SurfaceSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.7, rolloff=2, scales=4,
                            points_per_min_wavelength=4),
        omega=(1.0, 6.8), realizations=1, seed=2,
        grid=GridSpec(h_rms=(4.5e-6, 1.3e-6), m2=(4.5e-4, 2.1e-3), mode="product"),
        search=SearchSpec(omega_min=2.0, omega_max=20.0, points_per_decade=2,
                          tolerance=0.05, max_evaluations=8),
        solver=SolverSpec(steps_per_cycle=16, tol=1e-10),
    )
    computed = run_study(study, tmp_path / "all.zarr", serial=True, progress=False,
                         similarity=False)
    assert np.all(computed["solver_calls"] > 0)
    # The four surfaces differ (periods 0.13 to 1 of the base's) ...
    lengths = computed["wavelength"].values[:, 0]
    assert lengths.max() / lengths.min() > 4
    # ... but pose one dimensionless problem. Measured: W~ equal to 9e-16,
    # W~_max to 3e-15 and Omega_max to 1.5e-14 relative; 1e-9 leaves room for
    # round-off to steer CG differently within its tolerance (1e-10).
    for name in ("work", "work_max", "omega_max"):
        values = computed[name].values
        np.testing.assert_allclose(values, np.broadcast_to(values[:1], values.shape),
                                   rtol=1e-9, err_msg=name)
    copied = run_study(study, tmp_path / "copies.zarr", serial=True, progress=False)
    assert int((copied["solver_calls"] > 0).sum()) == 1  # one problem computed
    np.testing.assert_allclose(copied["work"], computed["work"], rtol=1e-9)
    np.testing.assert_array_equal(copied["wavelength"], computed["wavelength"])


def test_resume_recomputes_nothing_finished(study, reference, tmp_path, monkeypatch):
    path = tmp_path / "r.zarr"
    calls = counting(monkeypatch, fail_after=2)
    with pytest.raises(KeyboardInterrupt):
        run_study(study, path, serial=True, progress=False, similarity=False)
    first = list(calls)
    assert int((open_results(path)["status"] == 1).sum()) == 2
    calls = counting(monkeypatch)
    ds = run_study(study, path, serial=True, progress=False, similarity=False)
    assert sorted(calls) == sorted(set(study.cases()) - set(first))
    for name in RESULTS:  # bit for bit: a case is a function of the study
        np.testing.assert_array_equal(ds[name], reference[name], err_msg=name)
    calls = counting(monkeypatch)
    run_study(study, path, serial=True, progress=False, similarity=False)
    assert calls == []


def test_a_profile_studys_store_does_not_resume_a_surface_study(tmp_path):
    start, end = surface_section(SURFACE_TEXT)
    profile_text = SURFACE_TEXT[:start] + PROFILE_SECTION + "\n" + SURFACE_TEXT[end:]
    profile_study = Study.from_toml_text(profile_text).replace(
        realizations=1, **{"grid.hurst": (), "search.enabled": False})
    surface_study = Study.from_toml_text(SURFACE_TEXT).replace(
        realizations=1, **{"grid.hurst": (), "search.enabled": False})
    # The same numbers in either section: different studies.
    assert profile_study.canonical()["profile"] == surface_study.canonical()["surface"]
    assert profile_study.fingerprint() != surface_study.fingerprint()
    path = tmp_path / "r.zarr"
    run_study(profile_study, path, serial=True, progress=False)
    with pytest.raises(StoreMismatchError, match=r"surface: '\(absent\)' -> "):
        run_study(surface_study, path, serial=True, progress=False)


def test_an_extruded_profile_gives_the_1d_studys_work(tmp_path):
    """A 1D study's profile, extruded across a square cell and read back as a
    map (wrap, mean): the surface study's W~ per unit lambda is the 1D W~
    (DESIGN.md section 10, the first truth of the 2D code)."""
    start, end = surface_section(SURFACE_TEXT)
    profile_text = SURFACE_TEXT[:start] + PROFILE_SECTION.replace(
        "scales = 4", "scales = 8") + "\n" + SURFACE_TEXT[end:]
    line = Study.from_toml_text(profile_text).replace(
        realizations=1, **{"grid.hurst": (), "search.enabled": False})
    profile = line.make_geometry(0, 0)
    surface = vr.Surface.extruded(profile, profile.length, 8)
    np.save(tmp_path / "extruded.npy", surface.heights)
    lines = (f'file = "{tmp_path / "extruded.npy"}"\nsize = [{profile.length!r}, '
             f'{profile.length!r}]\nperiodize = "wrap"\ndetrend = "mean"')
    text = SURFACE_TEXT[:start] + "[surface]\n" + lines + "\n\n" + SURFACE_TEXT[end:]
    areal = Study.from_toml_text(text.replace("realizations = 2", "realizations = 1")
                                 .replace("hurst = [0.6, 0.8]", "")).replace(
        **{"search.enabled": False})
    one = run_case(line, 0, 0)
    two = run_case(areal, 0, 0)
    assert two.wavelength == pytest.approx(one.wavelength, rel=1e-15)
    # Measured: 1.8e-11 relative (the 2D and 1D solves stop within CG's
    # tolerance, 1e-10, by different iterations).
    np.testing.assert_allclose(two.work, one.work, rtol=1e-9)
    assert np.all(one.work > 0)


# ----------------------------------------------------------------------------
# The example and the report


def test_example_file_and_its_report(tmp_path):
    study = Study.from_toml(EXAMPLE)
    assert study.surface.grid_points == 128 * 128
    assert study.realizations == 4 and [p.hurst for p in study.points()] == [
        0.6, 0.6, 0.6, 0.9]
    # h_rms and m2 points are the base's problem: 2 of 4 points computed.
    keys = {study.similarity_key(*case) for case in study.cases()}
    assert len(keys) == 2 * study.realizations
    # The report describes the surface grid (a tiny run stands in for it).
    small = study.replace(realizations=1, omega=(6.8,), **{
        "surface.scales": 1, "surface.points_per_min_wavelength": 4,
        "grid.hurst": (), "grid.m2": (), "search.enabled": False,
        "solver.steps_per_cycle": 8})
    ds = run_study(small, tmp_path / "r.zarr", serial=True, progress=False)
    report = write_report(ds, tmp_path / "report").read_text()
    assert ("* surface grid: 16 x 16 points (N0 = 4, 1 scales, 4 points on the "
            "shortest wavelength), amplitudes deterministic") in report
    assert "W~ = w lambda/(E0 h_rms^2)" in ds.attrs["conventions"]
    assert math.isfinite(float(ds["work"][0, 0, 0]))


def test_the_base_case_figures_of_a_surface_study(study, tmp_path):
    # viscorough reproduce draws the example case of the study: for a surface
    # a cross-section (as Fig. 2), the pressure map (Fig. 3) and the loops.
    from viscorough.demo import base_case_figures

    written = base_case_figures(study, tmp_path)
    assert sorted(written) == ["fig2", "fig3", "fig4"]
    assert written["fig2"].name == "fig2_surface_section.png"
    assert written["fig3"].name == "fig3_pressure_map.png"
    for path in written.values():
        assert path.is_file() and path.with_suffix(".svg").is_file()
