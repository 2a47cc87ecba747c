"""The plant's per-joint torque clip: every side of it, each joint at its own limit, in Plant and the FMU."""
import pytest

from orchestrator.cosim.instance import FmuInstance
from plant_fmu.plant import Plant, PlantSettings

X0 = (0.4, -0.3, -0.2, 0.5)
DT = 0.01

# (commanded, applied) with the paper's limits |tau1| <= 200, |tau2| <= 100 N.m, written out by hand.
# A torque between the two limits (150) tells a joint's own limit from the other joint's.
PAPER_LIMITS = [
    ((250.0, 50.0), (200.0, 50.0)),        # joint 1, upper side
    ((-250.0, -50.0), (-200.0, -50.0)),    # joint 1, lower side
    ((50.0, 150.0), (50.0, 100.0)),        # joint 2, upper side: 150 is within joint 1's limit, not joint 2's
    ((-50.0, -150.0), (-50.0, -100.0)),    # joint 2, lower side
    ((150.0, -150.0), (150.0, -100.0)),    # 150 passes on joint 1, is clipped on joint 2
    ((-150.0, 150.0), (-150.0, 100.0)),
    ((1e6, -1e6), (200.0, -100.0)),        # both clipped, opposite sides
    ((-1e6, 1e6), (-200.0, 100.0)),
    ((199.0, -99.0), (199.0, -99.0)),      # just within: untouched
    ((200.0, -100.0), (200.0, -100.0)),    # on the limits
]
# Limits of our own, joint 2's the larger: the clip must read each joint's limit, whichever is larger.
OWN_LIMITS = (30.0, 70.0)
OWN = [
    ((50.0, 50.0), (30.0, 50.0)),
    ((-50.0, -50.0), (-30.0, -50.0)),
    ((20.0, 90.0), (20.0, 70.0)),
    ((-20.0, -90.0), (-20.0, -70.0)),
]


def reference_step(tau):
    """The state after one step of the unsaturated arm under `tau` (the clip is what is tested, not the integrator)."""
    return Plant(settings=PlantSettings.from_state(X0, saturate=False)).step(*tau, DT)


@pytest.mark.parametrize("commanded, applied", PAPER_LIMITS)
def test_plant_clips_each_joint_at_its_own_paper_limit(commanded, applied):
    plant = Plant(settings=PlantSettings.from_state(X0))
    assert plant.actuate(*commanded) == applied
    x = plant.step(*commanded, DT)
    assert plant.tau_applied == applied
    assert x == reference_step(applied)


@pytest.mark.parametrize("commanded, applied", OWN)
def test_plant_clips_each_joint_at_its_own_configured_limit(commanded, applied):
    plant = Plant(settings=PlantSettings.from_state(X0, tau_max=OWN_LIMITS))
    plant.step(*commanded, DT)
    assert plant.tau_applied == applied
    assert plant.x == reference_step(applied)


def test_without_saturation_the_torque_passes_unclipped():
    plant = Plant(settings=PlantSettings.from_state(X0, saturate=False))
    plant.step(1e3, -1e3, DT)
    assert plant.tau_applied == (1e3, -1e3)


def test_the_clip_changes_the_motion():
    """Guards the tests above: the torques they clip move the arm differently from the ones applied."""
    for commanded, applied in PAPER_LIMITS[:8]:
        assert reference_step(commanded) != reference_step(applied)


@pytest.fixture(scope="module")
def plant_fmu(fmu_dir):
    return fmu_dir / "TwoLinkPlant.fmu"


def fmu_step(plant_fmu, commanded, limits=None):
    with FmuInstance(plant_fmu, "plant") as fmu:
        for name, value in zip(("q_start[1]", "qd_start[1]", "q_start[2]", "qd_start[2]"), X0):
            fmu.set(name, value)
        if limits is not None:
            fmu.set("tau_max[1]", limits[0])
            fmu.set("tau_max[2]", limits[1])
        fmu.initialize()
        fmu.set("tau[1]", commanded[0])
        fmu.set("tau[2]", commanded[1])
        fmu.do_step(0.0, DT)
        return ((fmu.get("tau_applied[1]"), fmu.get("tau_applied[2]")),
                tuple(fmu.get(n) for n in ("q[1]", "qd[1]", "q[2]", "qd[2]")))


@pytest.mark.parametrize("commanded, applied", PAPER_LIMITS[:6])
def test_plant_fmu_clips_each_joint_at_its_own_paper_limit(plant_fmu, commanded, applied):
    got_applied, x = fmu_step(plant_fmu, commanded)
    assert got_applied == applied
    assert x == reference_step(applied)


@pytest.mark.parametrize("commanded, applied", OWN)
def test_plant_fmu_clips_each_joint_at_its_tau_max_parameter(plant_fmu, commanded, applied):
    got_applied, x = fmu_step(plant_fmu, commanded, OWN_LIMITS)
    assert got_applied == applied
    assert x == reference_step(applied)
