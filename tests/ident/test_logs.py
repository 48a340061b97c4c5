"""Tests of twoinertia.ident.logs: round trips, unit conversions, and every error message."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from twoinertia.ident import Log, LogError, read_log, require_duration, write_log_csv

DT = 5e-4  # s, 2 kHz sampling
N = 50
BITS = 20
# CSV is written with 17 significant digits: a float64 round trip is exact.
EXACT = 0.0
# Counts -> rad is one multiplication: exact up to rounding.
ROUNDING_RTOL = 1e-15


def _columns(seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "t": np.arange(N) * DT,
        "tau_M": rng.normal(0.0, 0.1, N),
        "theta_M": np.cumsum(rng.normal(0.0, 1e-3, N)),
        "theta_L": np.cumsum(rng.normal(0.0, 1e-3, N)),
    }


def _write_csv(path: Path, header: list[str], rows: list[list[str]]) -> Path:
    path.write_text("\n".join([",".join(header)] + [",".join(r) for r in rows]) + "\n")
    return path


def _small_csv(tmp_path: Path, edit=None) -> Path:
    """Five-row CSV with an extra text column; ``edit(rows)`` may spoil a cell."""
    header = ["t", "tau_M", "theta_M", "theta_L", "comment"]
    rows = [[f"{k * DT!r}", "0.1", f"{k * 1e-3!r}", f"{k * 0.9e-3!r}", "ok"] for k in range(5)]
    if edit is not None:
        edit(rows)
    return _write_csv(tmp_path / "log.csv", header, rows)


def _error(path: Path, **kw) -> str:
    with pytest.raises(LogError) as info:
        read_log(path, **kw)
    msg = str(info.value)
    assert "\n" not in msg, "error messages must be one line for the CLI"
    assert str(path) in msg
    return msg


# ----------------------------------------------------------------------------- round trips


def test_csv_round_trip_is_exact_and_extra_columns_are_ignored(tmp_path):
    c = _columns()
    path = write_log_csv(tmp_path / "a.csv", **c, extra={"T_s": np.ones(N)})
    assert path.read_text().splitlines()[0] == "t,tau_M,theta_M,theta_L,T_s"
    log = read_log(path)
    for k, v in c.items():
        np.testing.assert_allclose(getattr(log, k), v, rtol=EXACT, atol=EXACT)
    assert log.dt == pytest.approx(DT)
    assert log.n == N


def test_npz_round_trip(tmp_path):
    c = _columns(1)
    np.savez(tmp_path / "a.npz", **c, other=np.zeros(3))
    log = read_log(tmp_path / "a.npz")
    for k, v in c.items():
        np.testing.assert_allclose(getattr(log, k), v, rtol=EXACT, atol=EXACT)


def test_mat_round_trip_with_row_vectors(tmp_path):
    c = _columns(2)
    # savemat stores 1-D arrays as 1 x n matrices; the reader squeezes them.
    scipy.io.savemat(tmp_path / "a.mat", {**c, "note": "bench 3"})
    log = read_log(tmp_path / "a.mat")
    for k, v in c.items():
        np.testing.assert_allclose(getattr(log, k), v, rtol=EXACT, atol=EXACT)


def test_custom_column_names(tmp_path):
    c = _columns(3)
    np.savez(tmp_path / "a.npz", time=c["t"], i=c["tau_M"], m=c["theta_M"], ld=c["theta_L"])
    log = read_log(tmp_path / "a.npz", col_t="time", col_tau="i", col_theta_M="m", col_theta_L="ld")
    np.testing.assert_allclose(log.theta_L, c["theta_L"], rtol=EXACT, atol=EXACT)


def test_encoder_counts_and_torque_constant_convert_to_si(tmp_path):
    rng = np.random.default_rng(4)
    counts_M = rng.integers(-(2**BITS), 2**BITS, N)
    counts_L = counts_M + rng.integers(-1000, 1000, N)  # a twist of up to 6 mrad: plausible
    current = rng.normal(0.0, 2.0, N)  # A
    kt = 0.35  # N m/A
    np.savez(
        tmp_path / "c.npz", t=np.arange(N) * DT, tau_M=current, theta_M=counts_M, theta_L=counts_L
    )
    log = read_log(tmp_path / "c.npz", encoder_bits=BITS, kt=kt)
    np.testing.assert_allclose(log.theta_M, counts_M * 2 * math.pi / 2**BITS, rtol=ROUNDING_RTOL)
    np.testing.assert_allclose(log.theta_L, counts_L * 2 * math.pi / 2**BITS, rtol=ROUNDING_RTOL)
    np.testing.assert_allclose(log.tau_M, kt * current, rtol=ROUNDING_RTOL)
    # one count is 2 pi / 2**20 rad = 5.99e-6 rad (the paper's 20-bit encoders)
    np.savez(tmp_path / "one.npz", t=[0.0, DT], tau_M=[0.0, 0.0], theta_M=[0, 1], theta_L=[0, 0])
    one = read_log(tmp_path / "one.npz", encoder_bits=BITS)
    assert one.theta_M[1] == pytest.approx(5.992e-6, rel=1e-3)


def test_non_integer_counts_with_encoder_bits_are_rejected(tmp_path):
    msg = _error(_small_csv(tmp_path), encoder_bits=BITS)
    assert "'theta_M'" in msg and "row 2 (line 3)" in msg and "integer" in msg


# ----------------------------------------------------------------------------- error cases


@pytest.mark.parametrize("suffix", [".csv", ".npz", ".mat"])
def test_missing_column_is_named_with_the_columns_found(tmp_path, suffix):
    c = _columns()
    del c["theta_L"]
    path = tmp_path / f"m{suffix}"
    if suffix == ".csv":
        _write_csv(path, list(c), [[repr(c[k][i]) for k in c] for i in range(N)])
    elif suffix == ".npz":
        np.savez(path, **c)
    else:
        scipy.io.savemat(path, c)
    msg = _error(path)
    assert "missing column 'theta_L'" in msg
    assert "'theta_M'" in msg and "'tau_M'" in msg and "'t'" in msg


def test_non_numeric_cell_gives_row_line_and_column(tmp_path):
    def spoil(rows):
        rows[2][2] = "0.00x"

    msg = _error(_small_csv(tmp_path, spoil))
    assert "row 3 (line 4)" in msg and "'theta_M'" in msg and "'0.00x'" in msg


def test_non_numeric_in_an_ignored_column_is_fine(tmp_path):
    log = read_log(_small_csv(tmp_path))
    assert log.n == 5


def test_short_csv_row_is_reported(tmp_path):
    def spoil(rows):
        rows[1] = rows[1][:2]

    msg = _error(_small_csv(tmp_path, spoil))
    assert "row 2 (line 3)" in msg and "'theta_M'" in msg


def test_non_numeric_npz_value_gives_row_and_column(tmp_path):
    c = _columns()
    bad = c["tau_M"].astype(object)
    bad[7] = "abc"
    np.savez(tmp_path / "s.npz", **{**c, "tau_M": bad.astype(str)})
    msg = _error(tmp_path / "s.npz")
    assert "row 8" in msg and "'tau_M'" in msg


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_value_gives_row_and_column(tmp_path, value):
    def spoil(rows):
        rows[3][3] = value

    msg = _error(_small_csv(tmp_path, spoil))
    assert "row 4 (line 5)" in msg and "'theta_L'" in msg and "not finite" in msg


def test_non_monotonic_time_gives_row_and_times(tmp_path):
    def spoil(rows):
        rows[3][0] = rows[1][0]

    msg = _error(_small_csv(tmp_path, spoil))
    assert "not increasing" in msg and "row 4 (line 5)" in msg
    assert f"t = {DT!r} s" in msg


def test_non_uniform_time_gives_row_and_times(tmp_path):
    t = np.arange(N) * DT
    t[20:] += 0.3 * DT  # one late sample edge: a jitter of 30 %
    c = {**_columns(), "t": t}
    np.savez(tmp_path / "u.npz", **c)
    msg = _error(tmp_path / "u.npz")
    assert "not uniformly sampled" in msg and "row 21" in msg and f"{float(t[20])!r}" in msg


def test_csv_time_printed_with_few_digits_is_still_uniform(tmp_path):
    rows = [[f"{k * DT:.4f}", "0", "0", "0"] for k in range(N)]
    log = read_log(_write_csv(tmp_path / "r.csv", ["t", "tau_M", "theta_M", "theta_L"], rows))
    assert log.dt == pytest.approx(DT, rel=1e-9)


def test_empty_files_are_rejected(tmp_path):
    for name in ("e.csv", "e.npz", "e.mat"):
        (tmp_path / name).write_bytes(b"")
        assert "empty" in _error(tmp_path / name)
    header_only = _write_csv(tmp_path / "h.csv", ["t", "tau_M", "theta_M", "theta_L"], [])
    assert "no data rows" in _error(header_only)
    np.savez(tmp_path / "z.npz", t=[], tau_M=[], theta_M=[], theta_L=[])
    assert "no data rows" in _error(tmp_path / "z.npz")


def test_unknown_file_type_and_missing_file(tmp_path):
    (tmp_path / "log.xlsx").write_bytes(b"PK")
    msg = _error(tmp_path / "log.xlsx")
    assert "unknown file type '.xlsx'" in msg and ".csv" in msg
    assert "no such file" in _error(tmp_path / "absent.csv")


def test_garbage_npz_is_a_log_error(tmp_path):
    (tmp_path / "g.npz").write_bytes(b"not a zip file at all")
    assert "cannot read npz" in _error(tmp_path / "g.npz")


def test_require_duration_says_how_long_the_record_must_be():
    c = _columns()
    log = Log(**c, source="bench.csv")
    require_duration(log, N, "anything")
    with pytest.raises(
        LogError, match=r"bench.csv: record too short: 50 samples .* at least 400 samples \(0.2 s\)"
    ):
        require_duration(log, 400, "nperseg=100")


def test_log_validates_its_arrays():
    c = _columns()
    with pytest.raises(LogError, match="different lengths"):
        Log(**{**c, "theta_L": c["theta_L"][:-1]})
    assert Log(**c).dtheta.shape == (N,)
    with pytest.raises(ValueError, match="read-only"):
        Log(**c).theta_M[0] = 1.0


# ----------------------------------------------------------------------------- atomic writing


def test_write_log_csv_leaves_nothing_behind_on_error(tmp_path):
    c = _columns()
    target = tmp_path / "keep.csv"
    target.write_text("previous contents\n")
    with pytest.raises(LogError, match="not finite"):
        write_log_csv(target, **{**c, "theta_M": np.full(N, np.nan)})
    with pytest.raises(LogError, match="duplicate extra column"):
        write_log_csv(target, **c, extra={"tau_M": np.zeros(N)})
    assert target.read_text() == "previous contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.csv"]


# ----------------------------------------------------------------------------- formats and mapping


def _mat73(path: Path, arrays: dict, struct: dict | None = None) -> Path:
    """A MATLAB v7.3 file as MATLAB writes it: HDF5 with a 512-byte text header,
    column vectors stored transposed (1 x n) with a MATLAB_class attribute."""
    import h5py

    with h5py.File(path, "w", userblock_size=512) as fh:
        for name, a in arrays.items():
            ds = fh.create_dataset(name, data=np.asarray(a, dtype=float)[None, :])
            ds.attrs["MATLAB_class"] = np.bytes_("double")
        if struct:
            g = fh.create_group("rec")
            g.attrs["MATLAB_class"] = np.bytes_("struct")
            for name, a in struct.items():
                g.create_dataset(name, data=np.asarray(a, dtype=float)[None, :])
        fh.create_dataset("label", data=np.array([[104, 105]], dtype=np.uint16))
        fh["label"].attrs["MATLAB_class"] = np.bytes_("char")
    with path.open("r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: test HDF5 schema 1.00 .")
    return path


def test_mat73_round_trip_with_struct_fields(tmp_path):
    c = _columns(5)
    path = _mat73(tmp_path / "v73.mat", {"t": c["t"], "tau_M": c["tau_M"]}, struct=c)
    log = read_log(path, columns={"theta_M": "rec.theta_M", "theta_L": "rec.theta_L"})
    for k, v in c.items():
        np.testing.assert_allclose(getattr(log, k), v, rtol=EXACT, atol=EXACT)
    msg = _error(path, columns={"theta_M": "rec.nope"})
    assert "missing column 'rec.nope'" in msg and "'rec.theta_L'" in msg


def test_parquet_round_trip_and_errors(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    c = _columns(6)
    r = np.sin(np.arange(N))
    pq.write_table(pa.table({**c, "exc": r, "note": ["x"] * N}), tmp_path / "a.parquet")
    log = read_log(tmp_path / "a.parquet", columns={"r": "exc"})
    np.testing.assert_allclose(log.r, r, rtol=EXACT, atol=EXACT)
    np.testing.assert_allclose(log.tau_M, c["tau_M"], rtol=EXACT, atol=EXACT)
    assert "missing column 'absent'" in _error(
        tmp_path / "a.parquet", columns={"theta_L": "absent"}
    )
    (tmp_path / "bad.parquet").write_bytes(b"PAR1 not really")
    assert "cannot read parquet" in _error(tmp_path / "bad.parquet")
    msg = _error(tmp_path / "a.parquet", columns={"tau_M": "note"})
    assert "row 1, column 'note'" in msg and "not a number" in msg


def test_every_column_can_be_mapped_and_r_is_read_when_present(tmp_path):
    c = _columns(7)
    renamed = {"time": c["t"], "iq": c["tau_M"], "enc_m": c["theta_M"], "enc_l": c["theta_L"]}
    path = tmp_path / "m.csv"
    write_log_csv(path, **c, extra={"r": np.ones(N)})
    assert read_log(path).r is not None  # a column named r is picked up
    np.savez(tmp_path / "m.npz", **renamed, ref=np.arange(N, dtype=float))
    mapping = {"t": "time", "tau_M": "iq", "theta_M": "enc_m", "theta_L": "enc_l", "r": "ref"}
    log = read_log(tmp_path / "m.npz", columns=mapping)
    np.testing.assert_allclose(log.r, np.arange(N), rtol=EXACT, atol=EXACT)
    assert read_log(tmp_path / "m.npz", columns={**mapping, "r": "ref"}).head(5).r.size == 5
    assert "missing column 'exc'" in _error(tmp_path / "m.npz", columns={**mapping, "r": "exc"})
    assert "unknown column name(s) ['torque']" in _error(
        tmp_path / "m.npz", columns={"torque": "iq"}
    )


def test_fast_and_precise_csv_readers_agree(tmp_path):
    rng = np.random.default_rng(9)
    n = 5000
    c = {
        "t": np.arange(n) * DT,
        "tau_M": rng.normal(size=n),
        "theta_M": rng.normal(size=n),
    }
    c["theta_L"] = c["theta_M"] + rng.normal(scale=1e-3, size=n)  # a plausible twist
    path = write_log_csv(tmp_path / "big.csv", **c, extra={"r": rng.normal(size=n)})
    text = path.read_text().splitlines()
    # Comment and blank lines, padded header names: the fast path handles them too.
    path.write_text("# bench 3\n\n" + text[0].replace(",", " , ") + "\n" + "\n".join(text[1:]))
    from twoinertia.ident.logs import _read_csv_fast

    assert _read_csv_fast(path, ["t", "tau_M", "theta_M", "theta_L"], ["r"]) is not None
    fast, slow = read_log(path), read_log(path, fast=False)
    for k in ("t", "tau_M", "theta_M", "theta_L", "r"):
        np.testing.assert_array_equal(getattr(fast, k), getattr(slow, k))
        np.testing.assert_array_equal(getattr(fast, k), c[k] if k != "r" else fast.r)


def test_fast_csv_path_failure_keeps_the_line_numbers(tmp_path):
    # The fast reader refuses "1_0" (Python's float would take it) and a NaN
    # is found by validation: both messages come from the precise reader.
    def spoil(rows):
        rows[2][3] = "nan"

    path = _small_csv(tmp_path, spoil)
    text = path.read_text()
    path.write_text("# comment\n" + text)
    msg = _error(path)
    assert "row 3 (line 5)" in msg and "'theta_L'" in msg and "not finite" in msg


# ----------------------------------------------------------------------------- units sanity
# Reference: the envelope of twoinertia.limits (LOG_DT, LOG_MAX_TWIST_SPAN_RAD) and the
# encoder quantum 2 pi / 2**b rad = 360 / 2**b deg.


@pytest.mark.parametrize("bits", [12, 16, 20, 24])
def test_degree_steps_are_told_from_radian_steps(tmp_path, bits):
    from twoinertia.limits import PlausibilityWarning

    c = _columns()
    q = 2 * math.pi / 2**bits
    rad = {
        **c,
        "theta_M": np.round(c["theta_M"] / q) * q,
        "theta_L": np.round(c["theta_L"] / q) * q,
    }
    np.savez(tmp_path / "rad.npz", **rad)
    read_log(tmp_path / "rad.npz")  # no warning, no error: warnings are errors here
    deg = {**rad, "theta_M": np.degrees(rad["theta_M"]), "theta_L": np.degrees(rad["theta_L"])}
    np.savez(tmp_path / "deg.npz", **deg)
    msg = _error(tmp_path / "deg.npz")
    assert f"360/2**{bits}" in msg and "--angle-unit deg" in msg
    with pytest.warns(PlausibilityWarning, match="degrees"):
        read_log(tmp_path / "deg.npz", force=True)
    np.testing.assert_allclose(
        read_log(tmp_path / "deg.npz", angle_unit="deg").theta_M, rad["theta_M"], rtol=1e-14
    )


@pytest.mark.parametrize(("scale", "unit"), [(1e3, "ms"), (1e6, "us")])
def test_a_time_column_in_ms_or_us_is_named_and_converted(tmp_path, scale, unit):
    c = _columns()
    np.savez(tmp_path / "t.npz", **{**c, "t": scale * c["t"]})
    assert f"--time-unit {unit}" in _error(tmp_path / "t.npz")
    log = read_log(tmp_path / "t.npz", time_unit=unit)
    np.testing.assert_allclose(log.dt, DT, rtol=1e-12)


def test_the_sample_step_envelope_edges(tmp_path):
    from twoinertia.limits import LOG_DT

    c = _columns()
    for dt, ok in ((0.999 * LOG_DT.hi, True), (1.01 * LOG_DT.hi, False), (1.001 * LOG_DT.lo, True)):
        np.savez(tmp_path / "e.npz", **{**c, "t": np.arange(N) * dt})
        if ok:
            assert read_log(tmp_path / "e.npz").dt == pytest.approx(dt, rel=1e-12)
        else:
            assert "sample step" in _error(tmp_path / "e.npz")


def test_a_twist_span_beyond_the_envelope_is_refused(tmp_path):
    from twoinertia.limits import LOG_MAX_TWIST_SPAN_RAD

    c = _columns()
    wide = c["theta_M"] - np.linspace(0, 1.01 * LOG_MAX_TWIST_SPAN_RAD, N)
    np.savez(tmp_path / "w.npz", **{**c, "theta_L": wide})
    assert "spans" in _error(tmp_path / "w.npz")
    narrow = c["theta_M"] - np.linspace(0, 0.99 * LOG_MAX_TWIST_SPAN_RAD, N)
    np.savez(tmp_path / "n.npz", **{**c, "theta_L": narrow})
    read_log(tmp_path / "n.npz")


def test_counts_without_encoder_bits_and_copied_columns(tmp_path):
    c = _columns()
    counts = {
        **c,
        "theta_M": np.round(c["theta_M"] / 6e-6),
        "theta_L": np.round(c["theta_L"] / 6e-6),
    }
    np.savez(tmp_path / "c.npz", **counts)
    assert "--encoder-bits" in _error(tmp_path / "c.npz")
    np.savez(tmp_path / "d.npz", **{**c, "tau_M": c["theta_L"]})
    msg = _error(tmp_path / "d.npz")
    assert "'tau_M' and 'theta_L' hold identical values" in msg


def test_bom_duplicates_and_delimiters_in_csv(tmp_path):
    c = _columns()
    good = write_log_csv(tmp_path / "g.csv", **c)
    text = good.read_text()
    (tmp_path / "bom.csv").write_text("\ufeff" + text, encoding="utf-8")
    for fast in (True, False):
        np.testing.assert_array_equal(read_log(tmp_path / "bom.csv", fast=fast).t, c["t"])
    (tmp_path / "dup.csv").write_text(text.replace("theta_L", "theta_M", 1))
    assert "'theta_M' appears 2 times" in _error(tmp_path / "dup.csv")
    for sep, name in ((";", "';'"), ("\t", "tab"), ("|", "'|'")):
        (tmp_path / "s.csv").write_text(text.replace(",", sep))
        assert f"{name}-separated" in _error(tmp_path / "s.csv")


def test_require_excitation(tmp_path):
    from twoinertia.ident.logs import Log, require_excitation

    c = _columns()
    require_excitation(Log.from_columns(c, "ok"))
    with pytest.raises(LogError, match="no excitation.*'tau_M'"):
        require_excitation(Log.from_columns({**c, "tau_M": np.zeros(N)}, "flat"))


def test_unquantized_and_radian_logs_are_not_taken_for_degrees(tmp_path):
    for seed in range(20):
        c = _columns(seed)
        scale = 10.0 ** (seed % 5 - 2)  # angles from 1e-2 to 1e2 times those of _columns
        wide = scale * c["theta_M"]
        np.savez(tmp_path / "u.npz", **{**c, "theta_M": wide, "theta_L": wide - c["theta_L"]})
        read_log(tmp_path / "u.npz")  # no error, no warning


@pytest.mark.parametrize("moves", ["always", "seldom"])
def test_degree_steps_are_found_in_long_logs(tmp_path, moves):
    # Long enough that the degree check samples every k-th step; an angle that
    # moves in only a few hundred of them is checked on all its steps.
    # Reference: the quantum 360 / 2**20 deg of the steps written here.
    n, bits = 100_000, 20
    rng = np.random.default_rng(5)
    q = 2 * math.pi / 2**bits
    if moves == "always":
        counts = np.cumsum(rng.integers(1, 4, n))
    else:
        counts = np.zeros(n)
        counts[rng.choice(n, 300, replace=False)] = 1
        counts = np.cumsum(counts)
    theta_M = counts * q
    theta_L = (counts - np.round(rng.normal(0, 1e-3, n) / q)) * q
    cols = {"t": np.arange(n) * DT, "tau_M": rng.normal(0, 0.1, n)}
    np.savez(tmp_path / "rad.npz", **cols, theta_M=theta_M, theta_L=theta_L)
    read_log(tmp_path / "rad.npz")  # radians: no warning, no error
    np.savez(tmp_path / "deg.npz", **cols, theta_M=np.degrees(theta_M), theta_L=np.degrees(theta_L))
    assert f"360/2**{bits}" in _error(tmp_path / "deg.npz")


@pytest.mark.parametrize("where", [1, 77_777, 99_998])
def test_one_off_step_in_a_long_csv_is_found_by_row(tmp_path, where):
    # Reference: the one time stamp moved here (row where + 1, 1-based).
    n = 100_000
    c = {k: np.resize(v, n) for k, v in _columns().items()}
    t = np.arange(n) * DT
    t[where] += 0.4 * DT
    path = tmp_path / "long.csv"
    write = {"t": t, "tau_M": c["tau_M"], "theta_M": c["theta_M"], "theta_L": c["theta_M"] - 1e-4}
    np.savetxt(path, np.column_stack(list(write.values())), delimiter=",", fmt="%.17g",
               header=",".join(write), comments="")  # fmt: skip
    msg = _error(path)
    assert f"not uniformly sampled: step at row {where + 1} (line {where + 2})" in msg
    assert "2 step(s) off" in msg
