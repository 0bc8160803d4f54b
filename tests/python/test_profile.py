"""Profile: statistics and PSD against closed forms; file readers round-trip."""

import sys
import types

import numpy as np
import pytest

from viscorough.profile import Profile

# ----------------------------------------------------------------- statistics


@pytest.mark.parametrize("n_points", [64, 63])
def test_psd_and_moments_of_known_cosines(n_points):
    """Cosines on the period's wavenumbers: C(q_k) = A^2 / (2 dq) exactly."""
    length = 2.5e-3
    dq = 2 * np.pi / length
    x = np.arange(n_points) * length / n_points
    modes = {2: (3.0, 0.3), 7: (0.5, -2.0), 20: (0.01, 1.0)}  # k: (A, phase)
    heights = 5.0 + sum(a * np.cos(k * dq * x + phi) for k, (a, phi) in modes.items())
    expected = np.zeros(n_points // 2)
    for k, (a, _) in modes.items():
        expected[k - 1] = a**2 / (2 * dq)
    if n_points % 2 == 0:
        # The Nyquist mode (-1)^i has mean square 1 and is counted once.
        heights = heights + np.cos(np.pi * np.arange(n_points))
        expected[-1] = 1.0 / dq
    profile = Profile(heights, length)

    q, psd = profile.psd()
    np.testing.assert_allclose(q, dq * np.arange(1, n_points // 2 + 1), rtol=1e-15)
    # Measured max deviation 1.2e-16 of max(C): FFT round-off.
    np.testing.assert_allclose(psd, expected, rtol=0, atol=1e-13 * expected.max())
    h_rms_squared = np.sum(expected) * dq
    m2 = np.sum(q**2 * expected) * dq
    assert profile.h_rms**2 == pytest.approx(h_rms_squared, rel=1e-13)
    assert np.sum(psd) * dq == pytest.approx(h_rms_squared, rel=1e-13)
    assert profile.m2 == pytest.approx(m2, rel=1e-13)
    assert np.sum(q**2 * psd) * dq == pytest.approx(profile.m2, rel=1e-13)


def test_m2_is_the_mean_square_of_the_analytic_slope():
    """Against h'(x) differentiated by hand, sampled (a second algorithm)."""
    n_points, length = 4096, 1.0
    x = np.arange(n_points) * length / n_points
    rng = np.random.default_rng(0)
    modes = [(k, rng.normal(), rng.uniform(-np.pi, np.pi)) for k in range(1, 40)]
    q = 2 * np.pi / length
    heights = sum(a * np.cos(k * q * x + phi) for k, a, phi in modes)
    slope = sum(-a * k * q * np.sin(k * q * x + phi) for k, a, phi in modes)
    profile = Profile(heights, length)
    # Sampled mean square of a trigonometric polynomial below Nyquist is exact;
    # measured relative difference 7e-16.
    assert profile.m2 == pytest.approx(np.mean(slope**2), rel=1e-12)
    assert profile.h_rms == pytest.approx(np.sqrt(np.mean(heights**2)), rel=1e-14)


def test_scaled_scales_the_statistics():
    profile = Profile(np.sin(np.linspace(0, 6 * np.pi, 90, endpoint=False)), 2.0)
    scaled = profile.scaled(height_factor=3.0, length_factor=0.5)
    assert scaled.length == 1.0
    assert scaled.h_rms == pytest.approx(3.0 * profile.h_rms, rel=1e-14)
    assert scaled.m2 == pytest.approx(36.0 * profile.m2, rel=1e-14)


@pytest.mark.parametrize(
    "heights, length, message",
    [
        (np.zeros((4, 4)), 1.0, "1D array"),
        (np.zeros(7), 1.0, ">= 8 points"),
        (np.r_[np.zeros(9), np.nan], 1.0, "finite"),
        (np.zeros(16), 0.0, "length must be finite and > 0"),
        (np.zeros(16), np.inf, "length must be finite and > 0"),
    ],
)
def test_constructor_rejects_bad_input(heights, length, message):
    with pytest.raises(ValueError, match=message):
        Profile(heights, length)


# -------------------------------------------------------------- file readers

N_POINTS, SPACING = 200, 2.5e-6  # in the file's unit


def zero_trend_heights(n_points=N_POINTS):
    """Cosines symmetric about the centre of the record, over whole periods.

    Their mean and least-squares slope are exactly zero, so mean and tilt
    removal must give them back unchanged.
    """
    centred = np.arange(n_points) - 0.5 * (n_points - 1)
    return 1.5 * np.cos(2 * np.pi * 3 * centred / n_points) + 0.4 * np.cos(
        2 * np.pi * 17 * centred / n_points
    )


def positions(n_points=N_POINTS, start=0.0):
    return start + SPACING * np.arange(n_points)


@pytest.mark.parametrize("delimiter", [",", ";", " ", "\t", "   "])
@pytest.mark.parametrize(
    "header", ["", "# measured profile\n# x h\n", "x,h\n", "x;h\n"]
)
def test_text_round_trip(tmp_path, delimiter, header):
    heights = zero_trend_heights()
    path = tmp_path / "scan.csv"
    body = "\n".join(
        f"{float(x)!r}{delimiter}{float(h)!r}"
        for x, h in zip(positions(start=0.7), heights)
    )
    path.write_text(header + body + "\n\n")
    profile = Profile.from_file(path)
    assert profile.size == N_POINTS
    # lambda = N * spacing (the record is one period); x re-based to 0.
    assert profile.length == pytest.approx(N_POINTS * SPACING, rel=1e-9)
    # Measured max error 4e-17 on heights of order 1.
    np.testing.assert_allclose(profile.heights, heights, rtol=0, atol=1e-13)


@pytest.mark.parametrize(
    "unit, metres",
    [("m", 1.0), ("mm", 1e-3), ("um", 1e-6), ("µm", 1e-6), ("nm", 1e-9)],
)
def test_units_scale_both_columns(tmp_path, unit, metres):
    heights = zero_trend_heights()
    path = tmp_path / "scan.txt"
    np.savetxt(path, np.column_stack([positions(), heights]))
    profile = Profile.from_file(path, unit=unit)
    assert profile.length == pytest.approx(N_POINTS * SPACING * metres, rel=1e-12)
    np.testing.assert_allclose(
        profile.heights, heights * metres, rtol=0, atol=1e-13 * metres
    )


def test_tilt_removal_is_exact_on_a_tilted_cosine(tmp_path):
    heights = zero_trend_heights()
    x = positions(start=3e-3)
    tilted = heights + 250.0 * x - 7.0  # slope 250: the tilt spans 0.125, offset 7
    path = tmp_path / "tilted.csv"
    np.savetxt(path, np.column_stack([x, tilted]), delimiter=",")
    profile = Profile.from_file(path)
    # Measured max error 9e-16 (round-off of the offset 7 and the fit).
    np.testing.assert_allclose(profile.heights, heights, rtol=0, atol=1e-12)


def test_tilt_removal_is_the_least_squares_line(tmp_path):
    """A random record: compare with numpy.polyfit (a second algorithm)."""
    rng = np.random.default_rng(1)
    x = positions()
    heights = np.cumsum(rng.normal(size=N_POINTS))
    path = tmp_path / "walk.npy"
    np.save(path, np.column_stack([x, heights]))
    expected = heights - np.polyval(np.polyfit(x, heights, 1), x)
    # Measured max difference 9e-15 on heights of order 16.
    np.testing.assert_allclose(
        Profile.from_file(path).heights, expected, rtol=0, atol=1e-11
    )


def test_mean_only_detrend_keeps_a_periodic_profile(tmp_path):
    x = positions()
    period = N_POINTS * SPACING
    heights = np.sin(2 * np.pi * x / period)  # its least-squares slope is not 0
    path = tmp_path / "periodic.npy"
    np.save(path, np.column_stack([x, 2.0 + heights]))
    kept = Profile.from_file(path, detrend="mean")
    np.testing.assert_allclose(kept.heights, heights, rtol=0, atol=1e-13)
    tilted = Profile.from_file(path)  # default "tilt" removes a real slope
    assert np.max(np.abs(tilted.heights - heights)) > 0.5


def test_npy_round_trips(tmp_path):
    heights = zero_trend_heights()
    two_columns = tmp_path / "xh.npy"
    np.save(two_columns, np.column_stack([positions(), heights]))
    one_column = tmp_path / "h.npy"
    np.save(one_column, heights)
    from_pairs = Profile.from_file(two_columns, unit="um")
    from_heights = Profile.from_file(one_column, length=N_POINTS * SPACING, unit="um")
    for profile in (from_pairs, from_heights):
        assert profile.size == N_POINTS
        assert profile.length == pytest.approx(N_POINTS * SPACING * 1e-6, rel=1e-12)
        np.testing.assert_allclose(profile.heights, heights * 1e-6, rtol=0, atol=1e-19)


def test_height_only_text_needs_length(tmp_path):
    path = tmp_path / "h.txt"
    np.savetxt(path, zero_trend_heights())
    profile = Profile.from_file(path, length=1.0, unit="mm")
    assert profile.length == pytest.approx(1e-3)
    with pytest.raises(ValueError, match="pass length="):
        Profile.from_file(path)


def test_spacing_tolerance(tmp_path):
    x = positions()
    x[50] += 1e-4 * SPACING  # within the default relative tolerance 1e-3
    path = tmp_path / "jitter.npy"
    np.save(path, np.column_stack([x, zero_trend_heights()]))
    Profile.from_file(path)
    with pytest.raises(ValueError, match=r"row 50: non-uniform spacing"):
        Profile.from_file(path, spacing_rtol=1e-5)


# ----------------------------------------------------------------- bad files


def write_rows(path, rows, header=""):
    path.write_text(header + "".join(row + "\n" for row in rows))
    return path


def good_rows(n_points=N_POINTS):
    pairs = zip(positions(n_points), zero_trend_heights(n_points))
    return [f"{float(x)!r},{float(h)!r}" for x, h in pairs]


def test_missing_file_and_directory_raise_oserror(tmp_path):
    with pytest.raises(FileNotFoundError):
        Profile.from_file(tmp_path / "absent.csv")
    with pytest.raises(FileNotFoundError):
        Profile.from_file(tmp_path / "absent.npy")
    with pytest.raises(OSError):
        Profile.from_file(tmp_path)


def bad_text_cases():
    rows = good_rows()
    ragged = rows.copy()
    ragged[3] += ",1.0"
    words = rows.copy()
    words[9] = "0.1,oops"
    nan = rows.copy()
    nan[5] = "0.1,nan"
    uneven = rows.copy()
    uneven[20] = f"{float(positions()[20] + 0.01 * SPACING)!r},0.0"
    backwards = rows[::-1]
    return [
        (ragged, "", r"line 4: 3 columns, the first data line has 2"),
        (words, "x,h\n", r"line 11: non-numeric value in '0.1,oops'"),
        (rows, "x,h\nunits: m\n", r"line 2: non-numeric"),
        (["1,2,3"] + rows, "", r"line 1: 3 columns, expected 2 \(x, h\) or 1 \(h\)"),
        (nan, "", r"line 6: NaN or inf"),
        (uneven, "# header\n", r"line 22: non-uniform spacing: x = "),
        (backwards, "", r"x must increase"),
        (rows[:7], "", r"7 points, a profile needs >= 8"),
        ([], "# only a comment\n\n", r"no numeric data rows"),
    ]


@pytest.mark.parametrize("rows, header, message", bad_text_cases())
def test_bad_text_files_raise(tmp_path, rows, header, message):
    path = write_rows(tmp_path / "bad.csv", rows, header)
    with pytest.raises(ValueError, match=message) as error:
        Profile.from_file(path)
    assert str(path) in str(error.value)


def test_binary_file_without_surface_topography(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "SurfaceTopography", None)  # import fails
    path = tmp_path / "scan.sur"
    path.write_bytes(b"\x89SUR\x00\x01\x02" * 40)
    with pytest.raises(ValueError, match="binary content.*SurfaceTopography"):
        Profile.from_file(path)


def bad_npy_cases():
    x, h = positions(), zero_trend_heights()
    h_nan = h.copy()
    h_nan[12] = np.nan
    return [
        (np.column_stack([x, h, h]), {}, r"expected shape \(N,\) .* got \(200, 3\)"),
        (np.vstack([x, h]), {}, r"got \(2, 200\)"),
        (np.zeros((2, 3, 4)), {}, r"got \(2, 3, 4\)"),
        (h, {}, "pass length="),
        (h, {"length": -1.0}, "length must be finite and > 0"),
        (np.column_stack([x, h]), {"length": 1.0}, "pass length only for height-only"),
        (np.column_stack([x, h_nan]), {}, r"row 12: height is nan"),
        (np.array(["a", "b"] * 10), {}, "numeric array"),
        (h + 1j, {}, "real numbers"),
    ]


@pytest.mark.parametrize("array, arguments, message", bad_npy_cases())
def test_bad_npy_files_raise(tmp_path, array, arguments, message):
    path = tmp_path / "bad.npy"
    np.save(path, array)
    with pytest.raises(ValueError, match=message):
        Profile.from_file(path, **arguments)


def test_unreadable_npy_raises(tmp_path):
    not_npy = tmp_path / "text.npy"
    not_npy.write_text("0,1\n1,2\n")
    with pytest.raises(ValueError, match="cannot read as .npy"):
        Profile.from_file(not_npy)
    pickled = tmp_path / "objects.npy"
    np.save(pickled, np.array([{"h": 1.0}] * 10, dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match="cannot read as .npy"):
        Profile.from_file(pickled)
    truncated = tmp_path / "truncated.npy"
    np.save(truncated, np.zeros((100, 2)))
    truncated.write_bytes(truncated.read_bytes()[:200])
    with pytest.raises(ValueError, match="cannot read as .npy"):
        Profile.from_file(truncated)


@pytest.mark.parametrize(
    "arguments, message",
    [
        ({"unit": "inch"}, "unit must be one of 'm', 'mm', 'um', 'nm'"),
        ({"detrend": "quadratic"}, "detrend must be 'tilt' or 'mean'"),
        ({"spacing_rtol": 0.0}, "spacing_rtol must be finite and > 0"),
    ],
)
def test_bad_reader_arguments_raise(tmp_path, arguments, message):
    path = write_rows(tmp_path / "good.csv", good_rows())
    with pytest.raises(ValueError, match=message):
        Profile.from_file(path, **arguments)


# -------------------------------------------------- SurfaceTopography line scans


class FakeLineScan:
    """What Profile needs of a SurfaceTopography UniformLineScan."""

    def __init__(self, x, heights, unit):
        self._x, self._heights, self.unit = x, heights, unit

    def positions_and_heights(self):
        return self._x, self._heights


def test_line_scan_uses_its_unit():
    heights = zero_trend_heights()
    scan = FakeLineScan(positions(start=1.0), heights + 3.0, unit="µm")
    profile = Profile.from_line_scan(scan)
    assert profile.length == pytest.approx(N_POINTS * SPACING * 1e-6, rel=1e-9)
    np.testing.assert_allclose(profile.heights, heights * 1e-6, rtol=0, atol=1e-19)
    in_nm = Profile.from_line_scan(scan, unit="nm")
    assert in_nm.length == pytest.approx(N_POINTS * SPACING * 1e-9, rel=1e-9)


def test_line_scan_errors():
    heights = zero_trend_heights()
    with pytest.raises(ValueError, match="states no unit"):
        Profile.from_line_scan(FakeLineScan(positions(), heights, unit=None))
    with pytest.raises(ValueError, match="line scan, not a 2D topography"):
        Profile.from_line_scan(FakeLineScan(np.zeros((4, 4)), np.zeros((4, 4)), "m"))
    with pytest.raises(TypeError, match="positions_and_heights"):
        Profile.from_line_scan(object())


def test_instrument_files_go_through_surface_topography(tmp_path, monkeypatch):
    heights = zero_trend_heights()
    read = []

    def read_topography(path):
        read.append(path)
        return FakeLineScan(positions(), heights, unit="nm")

    fake = types.ModuleType("SurfaceTopography")
    fake.read_topography = read_topography
    monkeypatch.setitem(sys.modules, "SurfaceTopography", fake)
    path = tmp_path / "scan.opd"
    path.write_bytes(b"\x00\x01binary")
    profile = Profile.from_file(path)
    assert read == [str(path)]
    np.testing.assert_allclose(profile.heights, heights * 1e-9, rtol=0, atol=1e-22)
