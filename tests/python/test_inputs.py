"""Python-native inputs with nothing silently ignored, and exceptions by kind (issue 37, items 3
and 4), each test run from a temporary folder outside the source tree: channels as a dict for
files and arrays alike, where as a mask or an expression, DataFrames and the file's own column
names, options that do not apply refused, a disabled effect's parameter refused, list indices in
set; unknown keys as KeyError with the nearest keys, wrong types as TypeError, an override's error
naming the call, a missing file named in a scenario as FileNotFoundError, no numpy warning, and
messages that say each thing once in Python's formatting."""
import os
import warnings
from pathlib import Path

import numpy as np
import pytest

import quadsun

SOURCE = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def outside_the_tree(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy (or other) warning may leak from an input
        yield


def small(n=21, sets=()):
    return quadsun.scenario("horyu4", [f"attitudes.alpha_x_deg.n={n}",
                                       f"attitudes.alpha_y_deg.n={n}", *sets])


def file_columns(out):
    """A simulation's recording as the CSV's own columns, channels under other names."""
    return {"t": out.t, "sun_x": out.sun[:, 0], "sun_y": out.sun[:, 1], "sun_z": out.sun[:, 2],
            "V4": out.signals[:, 0], "V2": out.signals[:, 1], "V3": out.signals[:, 2],
            "V1": out.signals[:, 3]}


SWAP = {"A": "V4", "B": "V2", "C": "V3", "D": "V1"}


# --- inputs ------------------------------------------------------------------------------------

def test_channels_as_a_dict_apply_to_arrays_and_files_alike():
    s = small()
    out = s.simulate()
    reference = quadsun.calibrate(s, out)
    cols = file_columns(out)
    in_memory = quadsun.calibrate(s, cols, channels=SWAP)
    assert in_memory.to_toml().split("\n", 3)[3] == reference.to_toml().split("\n", 3)[3]
    wrong = quadsun.calibrate(s, cols, channels={"A": "V1", "B": "V2", "C": "V3", "D": "V4"})
    assert wrong.fit_rms_mm > 10 * reference.fit_rms_mm  # the mapping is used, not ignored
    with open("rec.csv", "w") as f:
        f.write(",".join(cols) + "\n")
        for k in range(len(out.t)):
            f.write(",".join(repr(float(v[k])) for v in cols.values()) + "\n")
    from_file = quadsun.calibrate(s, "rec.csv", channels=SWAP)
    assert abs(from_file.fit_rms_mm - reference.fit_rms_mm) < 1e-9
    with pytest.raises(quadsun.BadValueError, match="no column 'V9'"):
        quadsun.calibrate(s, cols, channels={**SWAP, "D": "V9"})
    with pytest.raises(quadsun.BadValueError, match="all four channels"):
        quadsun.calibrate(s, cols, channels={"A": "V4"})


def test_the_files_own_column_names_and_dataframes_are_recordings():
    pd = pytest.importorskip("pandas")
    s = small()
    out = s.simulate()
    cols = {"t": out.t, "sun_x": out.sun[:, 0], "sun_y": out.sun[:, 1], "sun_z": out.sun[:, 2],
            "A": out.signals[:, 0], "B": out.signals[:, 1], "C": out.signals[:, 2],
            "D": out.signals[:, 3]}
    cal = quadsun.calibrate(s, out)
    for rec in (cols, pd.DataFrame(cols), out.to_dataframe()):
        assert quadsun.calibrate(s, rec).fit_rms_mm == cal.fit_rms_mm
        p = cal.process_recording(rec)
        assert np.array_equal(p.error, cal.process_recording(out).error, equal_nan=True)
    d = quadsun.diagnose(s, pd.DataFrame(cols), effects=["detector_offset"])
    assert d.explained


def test_where_takes_a_boolean_mask_or_the_expression():
    s = small()
    out = s.simulate()
    cal = quadsun.calibrate(s)
    inner = np.abs(out.alpha_x) <= 5
    by_mask = cal.process_recording(out, where=inner)
    by_text = cal.process_recording(out, where="abs(alpha_x_deg) <= 5")
    assert len(by_mask.error) == int(inner.sum()) == len(by_text.error)
    assert by_mask.stats["samples"] == by_text.stats["samples"]
    with pytest.raises(quadsun.BadValueError, match="the mask has 3 values for 441 samples"):
        cal.process_recording(out, where=np.ones(3, bool))
    with pytest.raises(quadsun.BadTypeError, match="boolean mask"):
        cal.process_recording(out, where=np.ones(441))
    with pytest.raises(quadsun.BadValueError, match="needs the recording in memory"):
        cal.process_recording(SOURCE / "tests/data/recordings/dev_null/recording.csv",
                              where=np.ones(5, bool))


def test_options_that_do_not_apply_are_refused():
    s = small()
    out = s.simulate()
    cases = [
        (lambda: quadsun.calibrate(s, order=5, algorithm="poly2d"), "order: applies to poly"),
        (lambda: quadsun.calibrate(s, order_2d=3), "order_2d: applies to poly2d, not poly"),
        (lambda: quadsun.calibrate(s, k_G=0.97), "k_G: applies to poly_gap, not poly"),
        (lambda: quadsun.calibrate(s, gap_aware_sum=True), "gap_aware_sum: apply only with "
                                                          "compensate_saturation"),
        (lambda: quadsun.calibrate(s, saturation_level=1.2), "saturation_level: apply only"),
        (lambda: quadsun.calibrate(s, k=0.1), "k: apply only with compensate_saturation"),
        (lambda: quadsun.calibrate(s, channels=SWAP), "channels: apply to a recording"),
        (lambda: quadsun.calibrate(s, out, reference_V=2.5), "reference_V: applies only with "
                                                             "invert=True"),
        (lambda: quadsun.diagnose(s, out, fit_intensity=True), "fit_intensity: applies only "
                                                               "with truthless=True"),
    ]
    for call, message in cases:
        with pytest.raises(quadsun.BadValueError) as e:
            call()
        assert message in str(e.value), (message, str(e.value))
    # Given where they apply, each is taken.
    assert quadsun.calibrate(s, algorithm="poly", order=5).algorithm == "poly"
    assert quadsun.calibrate(s, algorithm="poly2d", order_2d=3).algorithm == "poly2d"
    assert quadsun.calibrate(s, algorithm="poly_gap", k_G=0.97).k_G == 0.97


def test_a_disabled_effects_parameter_is_refused_and_enabled_it_is_taken():
    s = small()
    with pytest.raises(quadsun.BadValueError) as e:
        s.set("effects.gain_mismatch.gains", [1.05, 1.0, 1.0, 1.0])
    assert str(e.value).startswith("set('effects.gain_mismatch.gains', [1.05, 1.0, 1.0, 1.0]): "
                                   "effect 'gain_mismatch' is disabled")
    assert s.get("effects.gain_mismatch.gains") == [1.0, 1.0, 1.0, 1.0]  # unchanged
    s.set("effects.gain_mismatch.enabled", True).set("effects.gain_mismatch.gains[1]", 1.05)
    assert s.get("effects.gain_mismatch.gains") == [1.0, 1.05, 1.0, 1.0]
    assert s.get("effects.gain_mismatch.gains[1]") == 1.05
    s.set("effects.gain_mismatch.gains[3]", np.float64(0.95))
    assert s.get("effects.gain_mismatch.gains") == [1.0, 1.05, 1.0, 0.95]
    with pytest.raises(KeyError, match="has 4 elements"):
        s.set("effects.gain_mismatch.gains[4]", 1.0)
    # The same rule for the overrides of load (the command line's --set).
    with pytest.raises(quadsun.BadValueError, match="sets item 'effects.noise.shot_V=0.001'"):
        quadsun.scenario("horyu4", ["effects.noise.enabled=false", "effects.noise.shot_V=0.001"])


# --- exceptions by kind ------------------------------------------------------------------------

def test_an_unknown_key_is_a_key_error_naming_the_call_and_the_nearest_keys():
    s = small()
    with pytest.raises(KeyError) as e:
        s.set("sensor.heigth_mm", 4.0)
    err = e.value
    assert isinstance(err, quadsun.BadKeyError)
    assert str(err) == ("set('sensor.heigth_mm', 4.0): unknown key 'sensor.heigth_mm' "
                        "(nearest: 'sensor.height_mm')")
    assert err.nearest == ["sensor.height_mm"] and err.file is None and err.line is None
    with pytest.raises(KeyError, match=r"nearest: 'effects.noise'"):
        s.set("effects.nosie.enabled", True)
    with pytest.raises(KeyError) as e:
        quadsun.Scenario.from_toml('[sensor]\npinhole_diamter_mm = 0.3\n', name="t.toml")
    assert e.value.nearest == ["sensor.pinhole_diameter_mm"]
    assert "t.toml:2: unknown key" in str(e.value)  # in a file, the file and line
    with pytest.raises(KeyError) as e:  # get names the nearest keys the same way
        s.get("sensor.heigth_mm")
    assert e.value.nearest == ["sensor.height_mm"]


def test_wrong_types_are_type_errors_and_values_say_each_thing_once():
    s = small()
    with pytest.raises(TypeError) as e:
        s.set("sensor.height_mm", "high")
    assert str(e.value) == "set('sensor.height_mm', 'high'): expected a number"
    with pytest.raises(ValueError) as e:
        s.set("sensor.height_mm", -1.0)
    assert str(e.value) == "set('sensor.height_mm', -1.0): must be finite and > 0 (got -1)"
    with pytest.raises(ValueError) as e:
        quadsun.calibrate(s, algorithm="nonsense")
    assert str(e.value) == "algorithm must be one of poly, poly_gap, poly2d, lut (got 'nonsense')"
    with pytest.raises(ValueError) as e:
        quadsun.areas([0.0], [0.0], -1.0)
    assert "(got -1)" in str(e.value) and "000" not in str(e.value)
    with pytest.raises(ValueError) as e:
        quadsun.calibrate(s).process([[0.5, np.inf, 0.5, 0.5]])
    assert str(e.value) == "signals row 0 column 1: not finite (inf)"
    with pytest.raises(TypeError, match="channels: expected a dict"):
        quadsun.calibrate(s, s.simulate(), channels=3)


def test_a_missing_file_named_inside_a_scenario_is_file_not_found():
    Path("s.toml").write_text((SOURCE / "scenarios" / "horyu4.toml").read_text().replace(
        'kind = "grid"', 'kind = "file"\npath = "nowhere.csv"', 1))
    with pytest.raises(FileNotFoundError) as e:
        quadsun.Scenario.load("s.toml")
    assert isinstance(e.value, quadsun.Error) and "nowhere.csv" in str(e.value)
    assert e.value.line is not None  # the line that names it
    with pytest.raises(FileNotFoundError) as e:
        quadsun.scenario("horyu4", ["attitudes.kind=file", "attitudes.path=nowhere.csv"])
    assert e.value.strerror.startswith("sets item 'attitudes.path=nowhere.csv': names a file "
                                       "that cannot be opened")
