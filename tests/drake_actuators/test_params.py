"""One way to vary a parameter: ``.replace`` on every parameter class, validated."""

import dataclasses
import importlib
import pkgutil

import numpy as np
import pytest

import diagrams
import drake_actuators
from drake_actuators.params import Params, UnknownParameterError, replace


def _parameter_classes_and_instances():
    """Every ``*Params``/``*Gains`` dataclass defined in drake_actuators/ and diagrams/, and the
    module-level instances of them (the literature parameter sets)."""
    classes, instances = {}, {}
    for pkg in (drake_actuators, diagrams):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            mod = importlib.import_module(info.name)
            for name, obj in vars(mod).items():
                if isinstance(obj, type) and dataclasses.is_dataclass(obj) \
                        and obj.__module__ == mod.__name__ \
                        and (name.endswith("Params") or name.endswith("Gains")):
                    classes[f"{mod.__name__}.{name}"] = obj
                elif dataclasses.is_dataclass(obj) and not isinstance(obj, type) \
                        and type(obj).__name__.endswith(("Params", "Gains")):
                    instances[f"{mod.__name__}.{name}"] = obj
    return classes, instances


CLASSES, INSTANCES = _parameter_classes_and_instances()


def test_every_parameter_class_has_replace():
    assert len(CLASSES) >= 50, sorted(CLASSES)
    # ArmSafetyParams (diagrams/arm_safety.py) keeps its own replace (dataclasses.replace)
    lacking = [n for n, c in CLASSES.items() if not issubclass(c, Params)
               and n != "diagrams.arm_safety.ArmSafetyParams"]
    assert lacking == []
    assert all(callable(getattr(c, "replace", None)) for c in CLASSES.values())


def test_replace_on_every_literature_set_round_trips_and_names_unknown_fields():
    assert len(INSTANCES) >= 40
    for name, p in INSTANCES.items():
        if not isinstance(p, Params):
            continue
        fields = [f.name for f in dataclasses.fields(p) if f.init]
        q = p.replace(**{fields[0]: getattr(p, fields[0])})
        assert type(q) is type(p) and q is not p, name
        for f in fields:
            a, b = getattr(p, f), getattr(q, f)
            assert (np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b), (name, f)
        with pytest.raises(UnknownParameterError) as err:
            p.replace(no_such_field=1.0)
        msg = str(err.value)
        assert type(p).__name__ in msg and "'no_such_field'" in msg
        assert all(repr(f) in msg for f in fields), (name, msg)


def test_replace_validates_like_a_new_instance():
    from drake_actuators.mechanical.spring_damper import SpringDamperParams
    from drake_actuators.control.pid import PidGains
    s = SpringDamperParams(stiffness=1e3, damping=1.0)
    assert s.replace(stiffness=2e3) == SpringDamperParams(stiffness=2e3, damping=1.0)
    with pytest.raises(ValueError, match=r"SpringDamperParams.stiffness = -1.0 \[N/m\] is not "
                                         r"allowed: must be > 0"):
        s.replace(stiffness=-1.0)
    with pytest.raises(ValueError, match=r"PidGains.kp = -1.0.*>= 0"):
        PidGains(1.0, 0.0, 0.0).replace(kp=-1.0)
    # an UnknownParameterError is both a TypeError (like an unknown keyword) and a ValueError
    with pytest.raises(TypeError, match=r"has no parameter 'stifness'; its parameters are "
                                        r"\['stiffness', 'damping', 'free_offset'\]"):
        s.replace(stifness=1.0)
    with pytest.raises(ValueError):
        replace(s, stifness=1.0)
    with pytest.raises(TypeError, match="dataclass instance"):
        replace(SpringDamperParams, stiffness=1.0)


def test_nested_replace():
    from diagrams.esea import LEAL_JUNIOR_2016_ESEA as P
    q = P.replace(spring__stiffness=5e4, motor__armature_resistance=2.0, supply_voltage=24.0)
    assert (q.spring.stiffness, q.spring.damping) == (5e4, P.spring.damping)
    assert q.motor.armature_resistance == 2.0 and q.supply_voltage == 24.0
    assert q.motor.torque_constant == P.motor.torque_constant and q.arm == P.arm
    with pytest.raises(UnknownParameterError, match=r"ESEAParams.spring: SpringDamperParams has "
                                                    r"no parameter 'stifness'"):
        P.replace(spring__stifness=5e4)
    with pytest.raises(UnknownParameterError, match=r"ESEAParams.supply_voltage is float, not a "
                                                    r"parameter set"):
        P.replace(supply_voltage__volts=5.0)
    with pytest.raises(ValueError, match=r"'spring' is given both whole and as"):
        P.replace(spring=P.spring, spring__stiffness=1.0)
    with pytest.raises(ValueError, match=r"SpringDamperParams.stiffness = 0.0"):
        P.replace(spring__stiffness=0.0)
