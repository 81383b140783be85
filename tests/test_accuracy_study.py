"""The accuracy study (benchmarks/accuracy/) on a tiny image: invariants of
its measurements, not timings (docs/accuracy.md has those)."""

import csv
import math
import sys

import numpy as np
import pytest

from benchmarks import accuracy as acc

SIZE = (48, 36)


@pytest.fixture(scope="module")
def study():
    had_matplotlib = "matplotlib" in sys.modules
    st = acc.Study()
    acc.run_study(["spheres"], ["tessellation", "supersampling", "visibility", "backend", "precision", "shadow_map",
                                "pcf", "reference"],
                  quick=True, size=SIZE, repeats=1, keep_images=True, study=st)
    if not had_matplotlib:
        assert "matplotlib" not in sys.modules, "the study itself must not need matplotlib"
    return st


def rmse(st, knob, value, series=""):
    row = acc.pick(st.rows, "spheres", knob, value, series)
    assert row is not None, (knob, value, series)
    return row["rmse"]


def test_rows_carry_the_csv_columns_and_finite_errors(study, tmp_path):
    assert study.rows
    for r in study.rows:
        assert set(acc.CSV_COLUMNS) <= set(r)
        assert r["time_ms"] > 0 and r["runs"] >= 1
        assert math.isfinite(r["rmse"]) and r["rmse"] >= 0 and r["max_error"] >= r["rmse"] - 1e-15
    path = tmp_path / "accuracy.csv"
    acc.write_csv(study.rows, path)
    with open(path, newline="") as f:
        read = list(csv.DictReader(f))
    assert list(read[0]) == list(acc.CSV_COLUMNS)
    assert len(read) == len(study.rows)


@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_error_falls_as_tessellation_rises(study, shading):
    e1, e3, e5 = (rmse(study, "tessellation", k, shading) for k in (1, 3, 5))
    assert e1 > e3 > e5


def test_error_falls_as_samples_rise(study):
    assert rmse(study, "supersampling", 1) > rmse(study, "supersampling", 4)
    assert rmse(study, "supersampling", 2) > rmse(study, "supersampling", 4)


def test_the_ray_cast_reference_against_itself_is_exact(study):
    row = acc.pick(study.rows, "spheres", "reference", "self")
    assert row["rmse"] == 0.0 and row["max_error"] == 0.0 and row["psnr"] == math.inf
    assert "visibility=raycast" in row["settings"]


def test_ray_cast_at_one_sample_beats_the_tessellated_sphere(study):
    # Exact geometry: what is left is aliasing; the rasterized level-1 sphere adds its facets.
    assert rmse(study, "visibility", "raycast") < rmse(study, "tessellation", 1, "phong")


def test_backends_give_the_same_image_and_error(study):
    a, b = rmse(study, "backend", "numba"), rmse(study, "backend", "numpy")
    assert a == pytest.approx(b, rel=1e-9, abs=1e-12)
    img_numba = study.images["spheres", "backend", "numba", ""]
    img_numpy = study.images["spheres", "backend", "numpy", ""]
    np.testing.assert_allclose(img_numba, img_numpy, rtol=0, atol=1e-9)


def test_scanline_and_zbuffer_agree(study):
    assert rmse(study, "visibility", "scanline") == pytest.approx(rmse(study, "visibility", "zbuffer"), abs=1e-12)


def test_float32_shading_is_measured_against_the_float64_render(study):
    """The precision rows are real renders: float32 lighting differs from
    float64 (by float32 rounding, far below one 8-bit step in RMSE) and the
    row says by how much."""
    e64, e32 = rmse(study, "precision", "float64"), rmse(study, "precision", "float32")
    assert abs(e32 - e64) < 1e-5
    row = acc.pick(study.rows, "spheres", "precision", "float32")
    assert 0 < row["vs_float64_max"] < 1e-4
    assert 0 <= row["vs_float64_8bit"] < 0.01
    assert "float32" in row["settings"]
    assert not np.array_equal(study.images["spheres", "precision", "float32", ""],
                              study.images["spheres", "precision", "float64", ""])


def test_pareto_front_is_monotone(study):
    front = acc.pareto_front(acc.pareto_points(study.rows, "spheres"))
    assert front
    assert all(a["time_ms"] <= b["time_ms"] and a["rmse"] > b["rmse"] for a, b in zip(front, front[1:]))


def test_reading_is_computed_from_the_rows(study):
    text = "\n".join(acc.reading(study.rows, study.settings))
    ss1 = acc.pick(study.rows, "spheres", "supersampling", 1)
    assert f"{ss1['rmse']:.4f}" in text


def test_shadow_rows_are_measured_against_ray_cast_shadows(study):
    """The shadow knobs' truth is the ray cast with shadow rays: leaving the
    shadows out (the base render) is far from it, every shadow map is nearer,
    and a fine map nearer than a coarse one."""
    off = rmse(study, "shadow_map", "off")
    maps = [v for v in acc.SHADOW_MAPS_QUICK if v != "off"]
    errors = {m: rmse(study, "shadow_map", m) for m in maps}
    assert all(e < off for e in errors.values()), (off, errors)
    assert errors[maps[-1]] < errors[maps[0]]
    assert ("spheres", "blinn-phong+shadows") in study.references
    truth, plain = study.references["spheres", "blinn-phong+shadows"], study.references["spheres", "blinn-phong"]
    assert (truth <= plain + 1e-12).all() and (truth < plain - 0.05).any()  # shadows only take light away
    for r in study.rows:
        if r["knob"] in ("shadow_map", "pcf") and r["value"] != "off":
            assert "shadows=map" in r["settings"] and "pcf=" in r["settings"]


def test_pcf_rows_sweep_the_filter_radius(study):
    rows = {r["value"]: r for r in study.rows if r["knob"] == "pcf"}
    assert sorted(rows) == [str(k) for k in acc.SHADOW_PCF]
    images = [study.images["spheres", "pcf", str(k), ""] for k in acc.SHADOW_PCF]
    assert not np.array_equal(images[0], images[-1])  # the filter changes the shadow's edge
    assert all(f"map{acc.SHADOW_BASE_MAP_QUICK} pcf={k}" in rows[str(k)]["settings"] for k in acc.SHADOW_PCF)
    assert all(r["rmse"] < rmse(study, "shadow_map", "off") for r in rows.values())


def test_area_sample_rows_converge_to_the_ray_cast_area_light():
    """The area_samples knob (issue 19, item 2): its truth is the ray cast under
    the same area light with AREA_REF_SAMPLES samples; one sample (a hard
    shadow) is farther from it than the most samples swept."""
    st = acc.Study()
    acc.run_study(["spheres"], ["area_samples"], quick=True, size=SIZE, repeats=1, ref_samples=1, study=st)
    rows = {r["value"]: r for r in st.rows}
    assert sorted(rows, key=int) == [str(n) for n in acc.AREA_SAMPLES_QUICK]
    assert rows["1"]["rmse"] > rows[str(acc.AREA_SAMPLES_QUICK[-1])]["rmse"]
    assert all(f"area_samples={n}" in rows[str(n)]["settings"] for n in acc.AREA_SAMPLES_QUICK)
    assert list(st.references) == [("spheres", f"blinn-phong+shadows+area{acc.AREA_REF_SAMPLES}")]
