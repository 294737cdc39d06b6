"""Every import path the documentation and the gallery used before the package was
grouped into folders still works, and a moved module's former path is its new home.

The paths are those the pages and examples named (modules, and names in them);
``import aeroelastic.simulation`` must give the very module
``aeroelastic.transient.simulation``, so that code patching one is seen by the other.
"""

import importlib

import pytest

import aeroelastic

DOCUMENTED = (
    "aeroelastic",
    "aeroelastic.aero.dlm",
    "aeroelastic.aero.dlm.beam_surface_gaf",
    "aeroelastic.aero.dlm.doublet_lattice_gaf",
    "aeroelastic.aero.gaf",
    "aeroelastic.aero.gaf.GafTable",
    "aeroelastic.aero.gaf_cache",
    "aeroelastic.aero.minimum_state",
    "aeroelastic.aero.piston",
    "aeroelastic.aero.planform",
    "aeroelastic.aero.rational",
    "aeroelastic.aero.rational.section_roger",
    "aeroelastic.aero.roger",
    "aeroelastic.aero.roger.fit_roger",
    "aeroelastic.aero.section",
    "aeroelastic.aero.section.section_matrices",
    "aeroelastic.aero.strip",
    "aeroelastic.aero.strip.strip_gaf",
    "aeroelastic.aero.theodorsen",
    "aeroelastic.atmosphere",
    "aeroelastic.beam_rod",
    "aeroelastic.bounded_force.outer_flutter_speed",
    "aeroelastic.bounds.linear_bound",
    "aeroelastic.budget.set_limits",
    "aeroelastic.campaign.run_campaign",
    "aeroelastic.casefile",
    "aeroelastic.casefile.load_case",
    "aeroelastic.compiler",
    "aeroelastic.compiler.assemble",
    "aeroelastic.compiler.collect_switching",
    "aeroelastic.compiler.flatten",
    "aeroelastic.compiler.layout",
    "aeroelastic.compiler.resolve_connections",
    "aeroelastic.component",
    "aeroelastic.component.Component",
    "aeroelastic.component.Contribution",
    "aeroelastic.component.NonlinearForce",
    "aeroelastic.component.TwoFlange",
    "aeroelastic.component.TwoFlange.spread",
    "aeroelastic.components",
    "aeroelastic.components.BeamRodStructure",
    "aeroelastic.components.CoulombFriction",
    "aeroelastic.components.ExternalForce",
    "aeroelastic.components.ExudynActuator",
    "aeroelastic.components.FreeplaySpring",
    "aeroelastic.components.LinearDamper",
    "aeroelastic.components.LinearSpring",
    "aeroelastic.components.Mass",
    "aeroelastic.components.ModalStructure",
    "aeroelastic.components.PiecewiseLinearSpring",
    "aeroelastic.components.Preload",
    "aeroelastic.components.PrescribedMotion",
    "aeroelastic.components.RigidPitchMode",
    "aeroelastic.components.RogerAero",
    "aeroelastic.components.SymbolicComponent",
    "aeroelastic.components.SymbolicSpring",
    "aeroelastic.components.TypicalSection",
    "aeroelastic.components.exudyn_actuator",
    "aeroelastic.components.roger_aero.lag_chains",
    "aeroelastic.condition.FlightCondition",
    "aeroelastic.describing_function.describing_function_lco",
    "aeroelastic.describing_function.lco_at_speed",
    "aeroelastic.describing_function.lco_speed_range",
    "aeroelastic.equations",
    "aeroelastic.equations.CompiledEquations.guard_matrix",
    "aeroelastic.exudyn_backend.simulate_exudyn",
    "aeroelastic.flight",
    "aeroelastic.flutter",
    "aeroelastic.flutter.FlutterResult",
    "aeroelastic.flutter.FrequencyDomainModel",
    "aeroelastic.flutter.FrequencyDomainModel.divergence",
    "aeroelastic.flutter.analysis",
    "aeroelastic.flutter.analysis.automatic_flutter",
    "aeroelastic.flutter.analysis.case_flutter",
    "aeroelastic.flutter.analysis.frequency_domain_model",
    "aeroelastic.flutter.analysis.parse_speeds",
    "aeroelastic.flutter.damping_from_eigenvalues",
    "aeroelastic.flutter.k_method",
    "aeroelastic.flutter.matched",
    "aeroelastic.flutter.matched.matched_point",
    "aeroelastic.flutter.pk_method",
    "aeroelastic.flutter.pk_roots",
    "aeroelastic.flutter.statespace",
    "aeroelastic.flutter.statespace.statespace_method",
    "aeroelastic.fmu",
    "aeroelastic.fmu.build_binary",
    "aeroelastic.fmu.export_fmu",
    "aeroelastic.fmu.table",
    "aeroelastic.modes",
    "aeroelastic.modes.case_modes",
    "aeroelastic.modes.plot_modes",
    "aeroelastic.nastran",
    "aeroelastic.nastran.deck_gaf",
    "aeroelastic.nastran.gaf_table_from_nastran",
    "aeroelastic.nastran.read_flutter_summary",
    "aeroelastic.nastran.read_normal_modes",
    "aeroelastic.nonlinear_flutter.boundary_task",
    "aeroelastic.nonlinear_flutter.limit_cycle_onset",
    "aeroelastic.nonlinear_flutter.nonlinear_flutter_speed",
    "aeroelastic.nonlinear_flutter.nonlinear_flutter_speeds",
    "aeroelastic.nonlinear_flutter.set_band",
    "aeroelastic.outputs.case_outputs",
    "aeroelastic.outputs.output_limits",
    "aeroelastic.outputs.output_solution",
    "aeroelastic.outputs.surface_outputs",
    "aeroelastic.periodic",
    "aeroelastic.periodic.basin_map",
    "aeroelastic.periodic.continuation.continue_branch",
    "aeroelastic.periodic.continuation.hopf_orbit",
    "aeroelastic.periodic.continuation.hopf_point",
    "aeroelastic.periodic.continue_branch",
    "aeroelastic.periodic.cycle_guess",
    "aeroelastic.periodic.doubled_orbit",
    "aeroelastic.periodic.find_cycle",
    "aeroelastic.periodic.flip_vector",
    "aeroelastic.periodic.hopf_orbit",
    "aeroelastic.periodic.hopf_point",
    "aeroelastic.periodic.period_doubling_cascade",
    "aeroelastic.periodic.plot_basin_map",
    "aeroelastic.periodic.rest_point",
    "aeroelastic.periodic.switch_branch",
    "aeroelastic.periodic.time_marched_points",
    "aeroelastic.plotting.plot_boundary",
    "aeroelastic.ports",
    "aeroelastic.ports.Port",
    "aeroelastic.ports.VectorPort",
    "aeroelastic.progress.status",
    "aeroelastic.provenance.case_digest",
    "aeroelastic.response.classify",
    "aeroelastic.response.plot_bifurcation",
    "aeroelastic.response.spectrum",
    "aeroelastic.settle.settled_run",
    "aeroelastic.settle.settled_runs",
    "aeroelastic.simulation",
    "aeroelastic.simulation.simulate_batch",
    "aeroelastic.solvers",
    "aeroelastic.solvers.cost",
    "aeroelastic.solvers.cvode_compiled",
    "aeroelastic.solvers.exact",
    "aeroelastic.solvers.exact.mode_tables",
    "aeroelastic.solvers.propagate",
    "aeroelastic.solvers.segment",
    "aeroelastic.sweep.batch_size",
    "aeroelastic.sweep.run_sweep",
    "aeroelastic.verdicts.decide",
    "aeroelastic.window",
    "aeroelastic.window.PERIODS",
)


def resolve(path):
    """The object a dotted path names: the longest importable module, then attributes."""
    parts = path.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for name in parts[cut:]:
            obj = getattr(obj, name)
        return obj
    raise ModuleNotFoundError(path)


@pytest.mark.parametrize("path", DOCUMENTED)
def test_a_documented_path_imports(path):
    assert resolve(path) is not None


@pytest.mark.parametrize("old", sorted(aeroelastic.MOVED))
def test_a_former_module_path_is_its_new_home(old):
    new = importlib.import_module(f"aeroelastic.{aeroelastic.MOVED[old]}")
    assert importlib.import_module(f"aeroelastic.{old}") is new
    # imported by its former name first, it is still the module of its new home, to relative imports too
    assert new.__spec__.name == new.__name__ == f"aeroelastic.{aeroelastic.MOVED[old]}"
    assert getattr(aeroelastic, old.split(".")[0]) is not None  # attribute access after `import aeroelastic`


def test_from_a_former_path_import_a_name():
    from aeroelastic.casefile import load_case
    from aeroelastic.casefiles import load_case as new
    from aeroelastic.simulation import simulate
    from aeroelastic.transient.simulation import simulate as simulate_new

    assert load_case is new and simulate is simulate_new


def test_a_former_path_imported_first_leaves_relative_imports_quiet():
    # a fresh interpreter: the former path is the first import of the module, then a function of it
    # makes a deferred relative import; Python warns (ImportWarning) if the module's spec is the alias's
    import subprocess
    import sys

    code = ("import warnings; warnings.simplefilter('error')\n"
            "import aeroelastic.simulation as s\n"
            "from aeroelastic.transient.simulation import simulate\n"
            "assert s.__spec__.name == 'aeroelastic.transient.simulation', s.__spec__.name\n"
            "from aeroelastic.casefiles import load_case\n"
            "simulate(load_case('freeplay-oscillator').compile(), 1.0, solver='exact')\n")
    # the timeout only guards against a hang: a cold numba cache on a loaded machine took over 120 s
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_a_path_that_never_existed_still_fails():
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("aeroelastic.simulations")
    with pytest.raises(AttributeError, match="no attribute 'simulations'"):
        aeroelastic.simulations
