"""Every FMU in the dist directory is a valid FMI 2.0 FMU with our archive layout."""

from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import fmu_files


def test_dist_holds_fmus(dist_dir):
    assert sorted(dist_dir.glob("*.fmu")), f"no .fmu files in {dist_dir}"


def test_every_fmu_validates(dist_dir):
    fmus = sorted(dist_dir.glob("*.fmu"))
    assert fmus, f"no .fmu files in {dist_dir}"
    for fmu in fmus:
        problems = validate_fmu(str(fmu))
        assert problems == [], f"{fmu.name}:\n" + "\n".join(problems)
        md = read_model_description(str(fmu))
        identifiers = {i.modelIdentifier for i in (md.coSimulation, md.modelExchange) if i}
        assert identifiers == {fmu.stem}, (fmu.name, identifiers)
        files = fmu_files(fmu)
        # One modelDescription.xml for the binaries of every platform (tests/python/test_platforms.py).
        assert files == ["modelDescription.xml", f"binaries/linux64/{fmu.stem}.so",
                         f"binaries/win64/{fmu.stem}.dll", f"binaries/darwin64/{fmu.stem}.dylib",
                         "documentation/index.html", "model.png"], files
        # generationTool names the version; generationDateAndTime is the commit's time
        # (reproducible), in UTC.
        assert md.generationTool.startswith("auv-fmu "), md.generationTool
        assert md.generationDateAndTime and md.generationDateAndTime.endswith("Z"), \
            md.generationDateAndTime
