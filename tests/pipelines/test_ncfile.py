"""workspace.nc written without xarray is the file xarray writes: the same bytes.

``softreach sweep`` writes its workspace with netCDF4 directly (pipelines.files.netcdf), to start in
a fraction of the time; every reader (the report, fit, validate, other tools) must see exactly
the file ``xarray.Dataset.to_netcdf`` wrote before.
"""

import numpy as np
import pytest
import xarray as xr

from pipelines.config import parse_config
from pipelines.files.netcdf import Contents, Field, write_netcdf
from pipelines.stages import WORKSPACE, sweep_stage
from pipelines.sweep.solve import sweep_contents

GRID = {"Fe": {"values": [0.0, 2.0, 4.0]}, "Fc": {"values": [0.0, 5.0, 10.0]}}

STUDIES = {
    "the study's axes Fe, Fc": {"sweep": GRID},
    # a robot axis (properties become variables on it) and a second chamber in pressure (a
    # force coordinate that is not a dimension)
    "a robot axis and a pressure axis": {
        "robot": {"elements": 10},
        "sweep": {**GRID, "robot.length": {"values": [0.08, 0.108]},
                  "pressure2": {"values": [0.0, 40e3]}},
    },
}


@pytest.mark.parametrize("study", list(STUDIES))
def test_the_file_has_the_bytes_xarray_writes(study, tmp_path):
    contents = sweep_contents(parse_config(STUDIES[study]), show_progress=False)
    write_netcdf(contents, tmp_path / "direct.nc")
    contents.to_dataset().to_netcdf(tmp_path / "xarray.nc")
    assert (tmp_path / "direct.nc").read_bytes() == (tmp_path / "xarray.nc").read_bytes()


def test_the_sweep_stage_writes_what_run_sweep_returns(tmp_path):
    config = parse_config({"sweep": GRID})
    path = sweep_stage(config, tmp_path)
    with xr.open_dataset(path) as written:
        expected = sweep_contents(config, show_progress=False).to_dataset()
        xr.testing.assert_identical(
            written.drop_attrs(deep=False), expected.drop_attrs(deep=False)
        )
        assert set(written.attrs) == set(expected.attrs)
        for name in set(expected.attrs) - {"solve_time"}:  # the solve's wall time differs
            np.testing.assert_equal(written.attrs[name], expected.attrs[name])
    assert path == tmp_path / WORKSPACE


def test_a_coordinate_on_no_variable_s_dims_is_named_globally_as_xarray_does(tmp_path):
    contents = Contents(
        {"a": Field(("i",), np.arange(3.0), {"units": "m"})},
        {"i": Field(("i",), np.arange(3)), "lonely": Field(("j",), np.array([1.5, 2.5]))},
        {"title": "t", "names": ["p", "q"], "one": ["p"]},
    )
    write_netcdf(contents, tmp_path / "direct.nc")
    contents.to_dataset().to_netcdf(tmp_path / "xarray.nc")
    assert (tmp_path / "direct.nc").read_bytes() == (tmp_path / "xarray.nc").read_bytes()


def test_a_type_the_writer_does_not_reproduce_is_refused():
    with pytest.raises(TypeError, match="bool"):
        Field(("i",), np.array([True, False]))
