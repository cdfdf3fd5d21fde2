"""OpenSim's Gait2354 subject01 pipeline (tests/data/gait2354_subject01, see its README) for the
motion-analysis tests: the scaled model imported by pedspine, the same model as pedspine
converts it written back as .osim (knee translation splines -> the import's lines), and
OpenSim 4.6's own InverseKinematicsTool / InverseDynamicsTool run on that model."""

from __future__ import annotations

import shutil
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data" / "gait2354_subject01"
REFERENCE = DATA / "OutputReference"
OSIM = REFERENCE / "subject01_simbody.osim"
IK_SETUP = DATA / "subject01_Setup_IK.xml"
ID_SETUP = DATA / "subject01_Setup_InverseDynamics.xml"
TRC = DATA / "subject01_walk1.trc"
GRF = DATA / "subject01_walk1_grf.mot"
GRF_XML = DATA / "subject01_walk1_grf.xml"
REFERENCE_IK = REFERENCE / "subject01_walk1_ik.mot"
REFERENCE_ID = REFERENCE / "ResultsInverseDynamics" / "inverse_dynamics.sto"
LINEARISED = "subject01_linearised.osim"


def import_model(folder: Path):
    """pedspine's import of the scaled model, loaded."""
    from pedspine.model import Model
    from pedspine.osim import import_osim

    result = import_osim(OSIM, folder)
    return Model.load(result.sidecar_path, check_schema=False)


def opensim_folder(folder: Path) -> Path:
    """A folder with the linearised .osim and copies of the trial files (OpenSim's tools
    resolve paths against their set-up's folder)."""
    from pedspine.osim import read_osim, write_osim_file

    write_osim_file(read_osim(OSIM), folder / LINEARISED)
    for f in (TRC, GRF, GRF_XML, REFERENCE_IK):
        shutil.copy(f, folder / f.name)
    return folder


def opensim_ik(folder: Path, time_range: tuple[float, float] | None = None) -> Path:
    """OpenSim's InverseKinematicsTool on the linearised model with the pipeline's set-up;
    returns the folder (``ik.mot`` and ``ik_marker_errors.sto`` in it)."""
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    text = IK_SETUP.read_text().replace("subject01_simbody.osim", LINEARISED)
    text = text.replace("subject01_walk1_ik.mot", "ik.mot")
    if time_range is not None:
        wanted = f"<time_range> {time_range[0]} {time_range[1]}</time_range>"
        text = text.replace("<time_range> 0.4 1.6</time_range>", wanted)
    setup = folder / "setup_ik.xml"
    setup.write_text(text)
    model = osim.Model(str(folder / LINEARISED))
    tool = osim.InverseKinematicsTool(str(setup), False)
    tool.setModel(model)
    tool.setResultsDir(str(folder))
    tool.run()
    return folder


def opensim_id(folder: Path) -> Path:
    """OpenSim's InverseDynamicsTool on the linearised model with the pipeline's set-up and
    OpenSim's reference IK; returns the ``inverse_dynamics.sto`` written."""
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    text = ID_SETUP.read_text().replace("subject01_simbody.osim", LINEARISED)
    text = text.replace("ResultsInverseDynamics", "id_results")
    setup = folder / "setup_id.xml"
    setup.write_text(text)
    model = osim.Model(str(folder / LINEARISED))
    tool = osim.InverseDynamicsTool(str(setup), False)
    tool.setModel(model)
    tool.run()
    return folder / "id_results" / "inverse_dynamics.sto"


def reserve_force_set(folder: Path, coordinates, optimal_force: float = 1.0) -> Path:
    """A ForceSet file of CoordinateActuators (unbounded control) on ``coordinates``, as
    pedspine's default reserves."""
    items = "".join(
        f'<CoordinateActuator name="reserve_{c}"><coordinate>{c}</coordinate>'
        f"<optimal_force>{optimal_force!r}</optimal_force><min_control>-1e12</min_control>"
        "<max_control>1e12</max_control></CoordinateActuator>"
        for c in coordinates
    )
    path = folder / "reserves.xml"
    path.write_text(
        f'<?xml version="1.0"?><OpenSimDocument Version="40000"><ForceSet name="reserves">'
        f"<objects>{items}</objects></ForceSet></OpenSimDocument>"
    )
    return path


def opensim_so(
    folder: Path, coordinates, time_range: tuple[float, float], *, physiology: bool = True
):
    """OpenSim's AnalyzeTool + StaticOptimization on the linearised model (in ``folder``, see
    :func:`opensim_folder`) with OpenSim's reference IK, the ground reactions, 6 Hz low-pass
    and reserves on ``coordinates``. Returns the activation Storage read by pedspine."""
    from pedspine.motion.storage import read_storage
    from pedspine.osim.peer import import_opensim

    osim = import_opensim()
    reserves = reserve_force_set(folder, coordinates)
    setup = folder / "setup_so.xml"
    setup.write_text(f"""<?xml version="1.0"?><OpenSimDocument Version="40000">
<AnalyzeTool name="so"><model_file>{LINEARISED}</model_file>
<replace_force_set>false</replace_force_set><force_set_files>{reserves.name}</force_set_files>
<results_directory>so_results</results_directory><output_precision>12</output_precision>
<initial_time>{time_range[0]!r}</initial_time><final_time>{time_range[1]!r}</final_time>
<AnalysisSet name="Analyses"><objects><StaticOptimization name="StaticOptimization">
<on>true</on><start_time>{time_range[0]!r}</start_time><end_time>{time_range[1]!r}</end_time>
<step_interval>1</step_interval><in_degrees>true</in_degrees>
<use_model_force_set>true</use_model_force_set><activation_exponent>2</activation_exponent>
<use_muscle_physiology>{str(physiology).lower()}</use_muscle_physiology>
<optimizer_convergence_criterion>1e-08</optimizer_convergence_criterion>
<optimizer_max_iterations>1000</optimizer_max_iterations>
</StaticOptimization></objects></AnalysisSet>
<external_loads_file>{GRF_XML.name}</external_loads_file>
<coordinates_file>{REFERENCE_IK.name}</coordinates_file>
<lowpass_cutoff_frequency_for_coordinates>6</lowpass_cutoff_frequency_for_coordinates>
</AnalyzeTool></OpenSimDocument>""")
    osim.AnalyzeTool(str(setup)).run()
    return read_storage(folder / "so_results" / "so_StaticOptimization_activation.sto")
