"""The threshold-table encode gives the reference chain's bytes, value for value
(`uint8_table.reference_bytes`: the chain on each value among equal neighbours)."""

from __future__ import annotations

import numpy as np
import pytest

from rasterizer.image.encode import to_display
from rasterizer.image.quantize import to_uint8
from rasterizer.image import uint8_table
from rasterizer.image.uint8_table import display_bytes, reference_bytes, table_applies, thresholds
from rasterizer.image.write import display_uint8
from rasterizer.scene.schema import OutputSettings

OUTPUTS = [
    OutputSettings(),
    OutputSettings(encoding="linear"),
    OutputSettings(encoding="gamma", gamma=2.2),
    OutputSettings(encoding="gamma", gamma=0.45),
    OutputSettings(exposure=-3.5),
    OutputSettings(exposure=1.25, encoding="gamma", gamma=1.8),
    OutputSettings(exposure=64.0),
    OutputSettings(exposure=-64.0),
]


def _hard_values(output: OutputSettings) -> np.ndarray:
    """The floats around every threshold, special values and a random spread."""
    t = thresholds(output)[1:256]
    t = t[np.isfinite(t)]
    near = [t]
    for direction in (-np.inf, np.inf):
        x = t
        for _ in range(3):
            x = np.nextafter(x, direction)
            near.append(x)
    rng = np.random.default_rng(5)
    special = np.array([np.nan, -np.nan, np.inf, -np.inf, 0.0, -0.0, 5e-324, -5e-324, 1e-300, 1.0, 1e300,
                        np.finfo(np.float64).max, -1.0, 0.0031308, 0.04045, 0.5])
    spread = np.concatenate([rng.random(20_000), rng.random(5_000) * 4 - 1, 10.0 ** rng.uniform(-30, 5, 5_000)])
    return np.concatenate(near + [special, spread])


@pytest.mark.parametrize("output", OUTPUTS, ids=lambda o: f"{o.encoding}-{o.gamma}-{o.tone}-{o.exposure}")
def test_table_bytes_equal_the_reference_chain(output):
    values = _hard_values(output)
    expected = reference_bytes(values, output)
    n = len(values) - len(values) % 3
    image = values[:n].reshape(-1, 1, 3)
    np.testing.assert_array_equal(display_bytes(image, output).reshape(-1), expected[:n])
    # Every byte value occurs among the values next to the thresholds.
    assert len(np.unique(expected)) == 256 or output.exposure != 0.0


@pytest.mark.parametrize("output", OUTPUTS, ids=lambda o: f"{o.encoding}-{o.gamma}-{o.tone}-{o.exposure}")
def test_the_numpy_search_gives_the_kernels_bytes(output):
    # A first run whose encode kernel is not compiled searches the same table in NumPy.
    values = _hard_values(output)
    n = len(values) - len(values) % 3
    image = values[:n].reshape(-1, 1, 3)
    by_kernel = display_bytes(image, output)
    uint8_table.use_kernel(False)
    try:
        by_search = display_bytes(image, output)
    finally:
        uint8_table.use_kernel(True)
    np.testing.assert_array_equal(by_search, by_kernel)
    np.testing.assert_array_equal(by_search.reshape(-1), reference_bytes(values[:n], output))


def test_reinhard_is_no_staircase_so_it_takes_the_chain():
    # x / (1 + x) steps back by an ulp where 1 + x rounds up: the table would misplace
    # a threshold, so the curve is left to the reference chain.
    output = OutputSettings(tone="reinhard")
    assert display_bytes(np.full((1, 1, 3), 0.5), output) is None


def test_thresholds_are_the_first_value_of_each_byte():
    output = OutputSettings()
    table = thresholds(output)
    assert table.shape == (257,) and np.isnan(table[256])
    t = table[1:256]
    assert np.all(np.diff(t) > 0)
    np.testing.assert_array_equal(reference_bytes(t, output), np.arange(1, 256))
    np.testing.assert_array_equal(reference_bytes(np.nextafter(t, -np.inf), output), np.arange(0, 255))


def test_display_uint8_uses_the_table_only_where_bytes_are_per_value():
    rng = np.random.default_rng(1)
    rgb = rng.random((37, 53, 3)) * 1.5
    for output in (OutputSettings(), OutputSettings(dither=True), OutputSettings(dither="noise", dither_seed=3),
                   OutputSettings(range="normalize"), OutputSettings(tone="reinhard", exposure=1.0)):
        reference = to_uint8(to_display(rgb, output), dither=output.dither, seed=output.dither_seed)
        np.testing.assert_array_equal(display_uint8(rgb, output), reference)
    assert table_applies(OutputSettings()) and not table_applies(OutputSettings(dither=True))
    assert not table_applies(OutputSettings(range="normalize")) and not table_applies(OutputSettings(tone="reinhard"))
