import numpy as np
import pytest
from scipy import io as sio

from intervalsysid.data import IOData, load_data, parse_specs, write_csv
from intervalsysid.errors import InputError


def _csv(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _good_rows(n=50, dt=0.1):
    rng = np.random.default_rng(0)
    u = rng.standard_normal(n)
    y = rng.standard_normal(n)
    return "\n".join(
        f"{k * dt:.6f},{float(a)!r},{float(b)!r}" for k, (a, b) in enumerate(zip(u, y, strict=True))
    )


def test_csv_with_time_column_gives_dt(tmp_path):
    p = _csv(tmp_path, "t,u,y\n" + _good_rows())
    d = load_data(p)
    assert d.samples == 50 and d.dt == pytest.approx(0.1)
    assert d.input_names == ("u",) and d.output_names == ("y",)


def test_csv_columns_by_name_multichannel_and_other_delimiters(tmp_path):
    p = _csv(
        tmp_path,
        "force;volts;acc1;acc2\n" + "\n".join(f"{k};{k % 3};{k % 5};{k % 7}" for k in range(30)),
    )
    d = load_data(p, inputs="force,volts", outputs=["acc2"], dt=0.5)
    assert d.u.shape == (30, 2) and d.y.shape == (30, 1)
    assert d.input_names == ("force", "volts")
    np.testing.assert_array_equal(d.y[:, 0], np.arange(30) % 7)


def test_write_csv_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    d = IOData(u=rng.standard_normal((40, 2)), y=rng.standard_normal((40, 1)) * 1e-8, dt=0.02)
    write_csv(tmp_path / "r.csv", d)
    back = load_data(tmp_path / "r.csv", inputs="u1,u2", outputs="y")
    np.testing.assert_array_equal(back.u, d.u)
    np.testing.assert_array_equal(back.y, d.y)
    assert back.dt == pytest.approx(0.02, rel=1e-12)


def test_npz_and_mat_variable_and_column_selection(tmp_path):
    rng = np.random.default_rng(2)
    arr = rng.standard_normal((100, 3))
    np.savez(tmp_path / "d.npz", u=arr[:, 0], y=arr[:, 1:], dt=0.25)
    d = load_data(tmp_path / "d.npz")
    assert d.dt == 0.25 and d.y.shape == (100, 2)
    sio.savemat(tmp_path / "d.mat", {"rec": arr, "Ts": 0.5})
    m = load_data(tmp_path / "d.mat", inputs="rec:1", outputs="rec:2-3")
    assert m.dt == 0.5
    np.testing.assert_array_equal(m.u[:, 0], arr[:, 0])
    np.testing.assert_array_equal(m.y, arr[:, 1:])
    assert m.output_names == ("rec:2", "rec:3")
    # channels stored in rows (MATLAB habit) are read the same
    sio.savemat(tmp_path / "t.mat", {"rec": arr.T})
    t = load_data(tmp_path / "t.mat", inputs="rec:1", outputs="rec:3", dt=1.0)
    np.testing.assert_array_equal(t.y[:, 0], arr[:, 2])


def test_parse_specs():
    assert parse_specs(["a,b", "c"]) == ["a", "b", "c"]


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "is empty"),
        ("t,u,y\n", "header but no data rows"),
        ("1,2,3\n4,5,6\n", "no header row"),
        ("t,u,y\n0,1,2\n0.1,abc,3\n", "non-numeric cell 'abc' in column 'u' at line 3"),
        ("t,u,y\n0,1,2\n0.1,,3\n", "empty cell in column 'u' at line 3"),
        ("t,u,y\n0,1,2\n0.1,nan,3\n0.2,1,1\n", "non-finite value"),
        ("t,u,y\n0,1,2\n0.1,inf,3\n0.2,1,1\n", "non-finite value"),
        ("t,u,y\n0,1,2\n0.1,2,3\n0.1,1,1\n", "does not increase at sample 3"),
        ("t,u,y\n0,1,2\n0.1,2,3\n0.3,1,1\n0.4,1,1\n", "not uniform"),
        ("t,u,y\n0,0,2\n0.1,0,3\n0.2,0,1\n", "zero everywhere"),
        ("t,u,y\n0,3,2\n0.1,3,3\n0.2,3,1\n", "is constant"),
        ("t,u,y\n0,1,2\n", "1 sample"),
        ("u,y\n1,2\n2,3\n3,1\n", "sampling period .* is unknown: give --dt"),
        ("t,u,y\n0,1,2\n0.1,2\n", "fields where"),
    ],
)
def test_bad_csv_gives_one_line_messages(tmp_path, text, message):
    p = _csv(tmp_path, text)
    with pytest.raises(InputError, match=message) as info:
        load_data(p)
    assert "\n" not in str(info.value)


def test_unknown_column_lists_the_columns(tmp_path):
    p = _csv(tmp_path, "t,force,acc\n" + _good_rows())
    with pytest.raises(InputError, match=r"no column 'u' .*columns: t, force, acc.*--input NAME"):
        load_data(p)


def test_zero_dt_and_disagreeing_dt(tmp_path):
    p = _csv(tmp_path, "t,u,y\n" + _good_rows())
    with pytest.raises(InputError, match="must be positive"):
        load_data(_csv(tmp_path, "u,y\n1,2\n2,3\n3,1\n", "n.csv"), dt=0.0)
    with pytest.raises(InputError, match="disagrees"):
        load_data(p, dt=0.2)


def test_missing_file_directory_and_unknown_format(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_data(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="is a directory"):
        load_data(tmp_path)
    (tmp_path / "x.xlsx").write_text("?")
    with pytest.raises(InputError, match="unknown data format"):
        load_data(tmp_path / "x.xlsx")


def test_mat_problems_name_the_fix(tmp_path):
    sio.savemat(tmp_path / "d.mat", {"robot": np.ones((10, 2)) * np.arange(10)[:, None]})
    with pytest.raises(InputError, match=r"no variable 'u' .*robot 10x2.*--input robot:1"):
        load_data(tmp_path / "d.mat", dt=1)
    with pytest.raises(InputError, match="outside 1..2"):
        load_data(tmp_path / "d.mat", inputs="robot:1", outputs="robot:3", dt=1)
    with pytest.raises(InputError, match="VARIABLE:3-30"):
        load_data(tmp_path / "d.mat", inputs="robot:x", outputs="robot:2", dt=1)
    # a v7.3 (HDF5) file: the 128-byte MATLAB header with version 0x0200
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116, b" ") + b"\0" * 8 + b"\x00\x02IM"
    (tmp_path / "h.mat").write_bytes(header + b"\0" * 512)
    with pytest.raises(InputError, match="v7.3"):
        load_data(tmp_path / "h.mat", dt=1)
    (tmp_path / "bad.mat").write_bytes(b"not a mat file at all" * 10)
    with pytest.raises(InputError, match="cannot read"):
        load_data(tmp_path / "bad.mat", dt=1)


def test_mismatched_lengths(tmp_path):
    np.savez(tmp_path / "d.npz", u=np.arange(10.0), y=np.arange(12.0))
    with pytest.raises(InputError, match="different lengths"):
        load_data(tmp_path / "d.npz", dt=1)
    with pytest.raises(InputError, match="same length"):
        IOData(u=np.arange(10.0), y=np.arange(9.0), dt=1.0)


def test_loading_a_long_csv_does_not_copy_the_data_more_than_needed(tmp_path):
    """Peak memory while loading, against the arrays it returns.

    Measured: a 1e6-sample CSV (t, u, y) loads in 0.7 s with a traced peak of 64 MB for
    16 MB of data (the parsed table is 24 MB; numpy's parser holds about 2.7 times its
    output while it reads).  The bound here is 6 times the returned arrays.
    """
    import tracemalloc

    n = 100_000
    rng = np.random.default_rng(0)
    table = np.column_stack([np.arange(n) * 0.01, rng.standard_normal(n), rng.standard_normal(n)])
    path = tmp_path / "long.csv"
    np.savetxt(path, table, delimiter=",", header="t,u,y", comments="", fmt="%.17g")
    tracemalloc.start()
    try:
        d = load_data(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    data_bytes = d.u.nbytes + d.y.nbytes
    assert d.samples == n and d.dt == pytest.approx(0.01)
    assert peak < 6 * data_bytes, (peak, data_bytes)


def test_header_names_made_of_number_letters_are_names(tmp_path):
    # 'f1', 'a1', 'e', 'inf1' are names; the header test once took them for numbers.
    lines = ["t,f1,e,a1,nan_count"] + [f"{k * 0.1},{(-1) ** k},{k},{k % 3},0" for k in range(50)]
    (tmp_path / "h.csv").write_text("\n".join(lines))
    d = load_data(tmp_path / "h.csv", inputs="f1", outputs="a1")
    assert d.input_names == ("f1",) and d.samples == 50 and d.dt == pytest.approx(0.1)


def test_a_latin_1_csv_is_read(tmp_path):
    lines = ["t,u,y,température"] + [f"{k * 0.1},{(-1) ** k},{k % 3},{k}" for k in range(50)]
    (tmp_path / "l.csv").write_bytes("\n".join(lines).encode("latin-1"))
    d = load_data(tmp_path / "l.csv", outputs="température")
    assert d.output_names == ("température",) and d.y[-1, 0] == 49


def test_comments_blank_lines_and_crlf_pass_the_row_check(tmp_path):
    rows = [
        f"{k * 0.1},{(-1) ** k},{k % 3}" + (" # a,b,c" if k % 7 == 0 else "") for k in range(50)
    ]
    text = "\r\n".join(["# made by hand, with commas", "t,u,y", "", *rows, "# end, done", ""])
    (tmp_path / "c.csv").write_text(text)
    assert load_data(tmp_path / "c.csv").samples == 50
    # whitespace-separated: a row with an extra field is refused
    (tmp_path / "w.txt").write_text("t u y\n0 1 2\n0.1 2 3 4\n")
    with pytest.raises(InputError, match="line 3 of 'w.txt' has 4 fields"):
        load_data(tmp_path / "w.txt")


def test_a_very_long_row_is_refused_without_reading_it_whole(tmp_path):
    from intervalsysid.data import MAX_LINE_BYTES

    with open(tmp_path / "x.csv", "w") as fh:
        fh.write("t,u,y\n0,1,2\n")
        fh.write("0.1,2,3" + ",4" * (MAX_LINE_BYTES // 2 + 10) + "\n")
    with pytest.raises(InputError, match="line 3 of 'x.csv' is longer than 1 MB"):
        load_data(tmp_path / "x.csv")


def test_only_the_chosen_variables_of_an_archive_are_read(tmp_path, monkeypatch):
    rng = np.random.default_rng(0)
    np.savez(
        tmp_path / "d.npz",
        u=rng.standard_normal(100),
        y=rng.standard_normal(100),
        big=np.zeros((1000, 1000)),
        dt=0.5,
    )
    from intervalsysid import data as data_module

    read: list[list[str]] = []
    original = data_module._Variables._read_npz

    def spy(self, names):
        read.append(list(names))
        return original(self, names)

    monkeypatch.setattr(data_module._Variables, "_read_npz", spy)
    d = load_data(tmp_path / "d.npz")
    assert d.dt == 0.5 and sorted(n for names in read for n in names) == ["dt", "u", "y"]
