"""`quasistatic.import_model`: a kept public description becomes a model the pipeline takes,
and a bad file is a located ModelError."""

import pathlib

import pytest

import quasistatic as qs

ROOT = pathlib.Path(__file__).resolve().parents[3]
CURIO = ROOT / "models/zoo/sources/curio/curio_description"


def test_curio_imports_into_an_isostatic_model_that_holds_its_weight():
    imported = qs.import_model(
        CURIO / "urdf/curio.urdf.xacro", packages={"curio_description": CURIO}
    )
    assert imported["text"].lstrip().startswith("//")
    p = qs.Pipeline.from_str(imported["text"], file="curio.ron")
    s = p.state()
    m = p.mobility(s)
    assert (m["rank"]["mobility"], m["rank"]["hyperstatism"]) == (1, 0)
    placed = p.place("flat", 0.0, chains=["exact"])
    assert placed["status"] == "placed"
    assert "diagnosis" in imported and imported["diagnosis"]


def test_a_malformed_file_is_a_located_model_error(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r">\n  <link name="a">\n</robot>\n')
    with pytest.raises(qs.ModelError) as e:
        qs.import_model(bad)
    assert "bad.urdf:" in str(e.value)
