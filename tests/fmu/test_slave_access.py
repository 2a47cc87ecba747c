"""The slaves' fast getters and setters (twolink_shared/slave.py): pythonfmu's answers and errors, cached per tuple."""
import pytest

from controller_fmu.flmpc_controller_slave import FLMPCController


@pytest.fixture()
def slave():
    slave = FLMPCController(instance_name="controller", resources="/tmp", visible=False)
    slave.exit_initialization_mode()
    return slave


def refs(slave, *names):
    by_name = {v.name: v.value_reference for v in slave.vars.values()}
    return [by_name[name] for name in names]


def test_real_and_integer_access(slave):
    assert slave.get_integer(refs(slave, "status", "n_dropped")) == [0, 0]
    slave.set_real(refs(slave, "q[1]", "qd[2]"), [0.25, -1.5])
    assert slave.get_real(refs(slave, "q[1]", "qd[2]", "tau[1]")) == [0.25, -1.5, 0.0]
    assert slave.get_real(refs(slave, "qd[2]", "q[1]")) == [-1.5, 0.25]  # another tuple, another list
    slave.set_integer(refs(slave, "N2"), [15])
    assert slave.parameters["N2"] == 15 and slave.get_integer(refs(slave, "N2")) == [15]
    assert all(type(v) is int for v in slave.get_integer(refs(slave, "status", "N2")))


@pytest.mark.parametrize("call", ["get_integer", "get_real", "set_real", "set_integer"])
def test_wrong_type_or_reference_is_a_type_error(slave, call):
    wrong = refs(slave, "tau[1]" if call.endswith("integer") else "status")
    for vrs in (wrong, [9999]):
        with pytest.raises(TypeError, match=f"valueReference {vrs[0]}"):
            getattr(slave, call)(vrs, *([[1]] if call.startswith("set") else []))


def test_outputs_are_not_settable(slave):
    with pytest.raises(TypeError, match="no settable Real"):
        slave.set_real(refs(slave, "tau[1]"), [1.0])


def test_variables_of_one_dict_are_read_and_written_in_one_call_in_the_order_asked(slave):
    inputs = refs(slave, "qd[2]", "q[1]", "r[2]")
    slave.set_real(inputs, [-1.5, 0.25, 0.75])
    assert [slave.inputs[name] for name in ("qd[2]", "q[1]", "r[2]")] == [-1.5, 0.25, 0.75]
    assert slave.get_real(inputs) == [-1.5, 0.25, 0.75]
    slave.outputs.update({"tau[2]": -3.0, "v[1]": 2.5})
    assert slave.get_real(refs(slave, "v[1]", "tau[2]", "tau[1]")) == [2.5, -3.0, 0.0]
    assert all(type(v) is float for v in slave.get_real(refs(slave, "v[1]", "tau[2]")))


def test_a_restored_state_s_dicts_are_read_not_the_ones_they_replaced(slave):
    outputs = refs(slave, "tau[1]", "tau[2]")
    inputs = refs(slave, "q[1]", "q[2]")
    assert slave.get_real(outputs) == [0.0, 0.0]  # the readers are made and cached now
    slave.set_real(inputs, [0.1, 0.2])
    saved = slave._get_fmu_state()
    slave.set_real(inputs, [0.3, 0.4])
    slave.outputs = {**slave.outputs, "tau[1]": 9.0}  # a state restore replaces the dicts
    assert slave.get_real(outputs) == [9.0, 0.0]
    slave._set_fmu_state(saved)
    assert slave.get_real(inputs) == [0.1, 0.2] and slave.get_real(outputs) == [0.0, 0.0]


def test_the_uarray_scan_runs_again_only_after_new_imports(monkeypatch):
    """Every object is scanned (50 ms in a process holding cvxpy): once, and again only when modules came in."""
    import gc
    import sys
    import types

    import scipy.fft  # noqa: F401 (scipy's uarray functions)
    from twolink_shared import slave as shared

    scans, objects = [], gc.get_objects
    monkeypatch.setattr(gc, "get_objects", lambda: scans.append(1) or objects())
    monkeypatch.setattr(shared, "_SCANNED_AT", [0])
    shared.pin_uarray_functions()
    shared.pin_uarray_functions()
    assert len(scans) == 1
    functions = [o for o in objects() if type(o) is sys.modules[shared.UARRAY]._Function]
    assert functions and all(id(f) in shared._PINNED for f in functions)
    monkeypatch.setitem(sys.modules, "twolink_test_new_module", types.ModuleType("twolink_test_new_module"))
    shared.pin_uarray_functions()
    assert len(scans) == 2
