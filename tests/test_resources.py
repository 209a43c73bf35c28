"""Tests of aeotts_mj/core/resources.py: where the shipped MJCF and terrain files are found.

Against the layouts its docstring names (an installed wheel's ``aeotts_mj/data/<name>``,
a source checkout's ``<repo>/<name>``), built in a temporary folder, the wheel layout
declared in pyproject.toml, and the error a missing directory gives, as the model builder
and the shipped-runway lookup pass it on.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from aeotts_mj.engines import model
from aeotts_mj.core import resources
from aeotts_mj.laws import terrain
from aeotts_mj.core.params import RunwayParams

NAMES = ("mjcf", "terrain", "examples")


@pytest.fixture
def fake_package(tmp_path, monkeypatch):
    """An empty package folder in place of aeotts_mj's: ``<tmp>/site/aeotts_mj``."""
    pkg = tmp_path / "site" / "aeotts_mj"
    pkg.mkdir(parents=True)
    monkeypatch.setattr(resources, "_PKG", pkg)
    return pkg


def test_this_installation_has_the_shipped_files():
    mj = resources.mjcf_dir()
    for f in ("scene.xml", "tug.xml", "aircraft.xml"):
        assert (mj / f).is_file(), f
    seed = RunwayParams().seed
    for c in terrain.SHIPPED_CLASSES:
        for ext in (".bin", ".json"):
            assert (resources.terrain_dir() / f"runway_{c}_seed{seed}{ext}").is_file(), (c, ext)
    assert resources.mjcf_dir() == resources.data_dir("mjcf")
    assert resources.terrain_dir() == resources.data_dir("terrain")


@pytest.mark.parametrize("name", NAMES)
def test_checkout_layout(fake_package, name):
    (fake_package.parent / name).mkdir()
    assert resources.data_dir(name) == fake_package.parent / name


@pytest.mark.parametrize("name", NAMES)
def test_installed_layout_wins_over_a_checkout(fake_package, name):
    (fake_package.parent / name).mkdir()
    (fake_package / "data" / name).mkdir(parents=True)
    assert resources.data_dir(name) == fake_package / "data" / name


def test_a_file_is_not_a_data_directory(fake_package):
    (fake_package.parent / "mjcf").write_text("not a folder")
    with pytest.raises(FileNotFoundError):
        resources.data_dir("mjcf")


@pytest.mark.parametrize("name", NAMES)
def test_missing_directory_names_both_places(fake_package, name):
    with pytest.raises(FileNotFoundError) as err:
        resources.data_dir(name)
    msg = str(err.value)
    assert f"the {name}/ directory of aeotts-mj is missing" in msg
    assert str(fake_package / "data") in msg and str(fake_package.parent) in msg
    assert "\n" not in msg                      # the CLI prints it as one line (exit 2)


def test_wheel_layout_matches_pyproject():
    """The wheel must put the folders where data_dir looks first: aeotts_mj/data/<name>."""
    # the checkout the tests belong to (the package under test may be an installed copy)
    pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
    doc = tomllib.loads(pyproject.read_text(encoding="utf-8"))
    include = doc["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    assert include == {name: f"aeotts_mj/data/{name}" for name in NAMES}


def test_missing_mjcf_is_the_clear_error_of_the_model_build(fake_package, paper):
    with pytest.raises(FileNotFoundError, match="the mjcf/ directory of aeotts-mj is missing"):
        model.build(paper, terrain.flat_profile(paper.runway))


def test_missing_terrain_is_a_terrain_error(fake_package):
    with pytest.raises(terrain.TerrainError, match="the terrain/ directory of aeotts-mj is missing"):
        terrain.shipped_runway(terrain.SHIPPED_CLASSES[0])


def test_missing_runway_file_is_named(fake_package):
    (fake_package / "data" / "terrain").mkdir(parents=True)
    with pytest.raises(terrain.TerrainError, match="shipped runway missing"):
        terrain.shipped_runway(terrain.SHIPPED_CLASSES[0])
