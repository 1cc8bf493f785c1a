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
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA as P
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


# --- declared parameters (param / parameters) --------------------------------------------

from drake_actuators.params import field_info, param, parameters  # noqa: E402


@parameters
class _Valve(Params):
    """A test parameter set."""

    supply: float = param("Pa", "> 0", "Ps, the supply pressure.")
    tank: float = param("Pa", "[0, supply)", "Pt.", default=0.0)
    efficiency: float = param("-", "(0, 1]", "eta.", default=1.0)
    leak: float = param("m^3/(s Pa)", ">= 0", "Cl.", default=0.0)
    gain: float | None = param("1/V", "> 0", "Optional gain.", default=None)


@parameters
class _Bounded(Params):
    offset: float = param("m", None, "Only finite.", default=0.0)
    minimum: float = param("Pa", "> 0", "p_min.", default=1.0)
    initial: float = param("Pa", ">= minimum", "p_0.", default=3.0)
    lower: float = param("m", "< upper", "Lower stop.", default=0.0)
    upper: float = param("m", None, "Upper stop.", default=1.0)


def test_declared_bounds_are_checked_with_field_value_unit_and_bound():
    assert _Valve(supply=1e6).tank == 0.0
    with pytest.raises(ValueError, match=r"_Valve.supply = -1.0 \[Pa\] is not allowed: must be > 0"):
        _Valve(supply=-1.0)
    with pytest.raises(ValueError, match=r"_Valve.tank = 2000000.0 \[Pa\] is not allowed: must be in "
                                         r"\[0.0, 1000000.0\) \(the bound supply = 1000000.0\)"):
        _Valve(supply=1e6, tank=2e6)
    with pytest.raises(ValueError, match=r"efficiency = 0.0 \[-\] .*must be in \(0.0, 1.0\]"):
        _Valve(supply=1e6, efficiency=0.0)
    with pytest.raises(ValueError, match=r"leak = -1e-12 .*must be >= 0"):
        _Valve(supply=1e6, leak=-1e-12)
    with pytest.raises(ValueError, match="must be finite"):
        _Valve(supply=float("inf"))
    # a field only required finite names its unit too
    with pytest.raises(ValueError, match=r"_Bounded.offset = inf \[m\] is not allowed: must be "
                                         r"finite$"):
        _Bounded(offset=float("inf"))
    # a one-sided bound naming a field names it with its value; two-sided: the interval
    with pytest.raises(ValueError, match=r"_Bounded.initial = 1.0 \[Pa\] is not allowed: must be "
                                         r">= minimum = 2.0$"):
        _Bounded(minimum=2.0, initial=1.0)
    with pytest.raises(ValueError, match=r"_Bounded.lower = 3.0 \[m\] is not allowed: must be < "
                                         r"upper = 1.0$"):
        _Bounded(lower=3.0)
    with pytest.raises(ValueError, match="must be a finite real number"):
        _Valve(supply="1e6")
    # an optional field: None passes, a value is checked
    assert _Valve(supply=1e6, gain=None).gain is None
    with pytest.raises(ValueError, match=r"gain = 0.0 \[1/V\] is not allowed: must be > 0"):
        _Valve(supply=1e6, gain=0.0)
    # replace() goes through the same checks
    with pytest.raises(ValueError, match="tank"):
        _Valve(supply=1e6).replace(supply=1.0, tank=10.0)


def test_declarations_write_the_attributes_docstring_and_field_info():
    doc = _Valve.__doc__
    assert doc.startswith("A test parameter set.\n\nAttributes\n----------\n")
    assert "supply : float\n    [Pa], > 0. Ps, the supply pressure." in doc
    assert "tank : float\n    [Pa], [0, supply) (default 0.0). Pt." in doc
    assert "efficiency : float\n    (0, 1] (default 1.0). eta." in doc  # "-": no unit shown
    info = field_info(_Valve)
    assert list(info) == ["supply", "tank", "efficiency", "leak", "gain"]
    assert info["leak"] == {"unit": "m^3/(s Pa)", "bound": ">= 0", "doc": "Cl."}
    assert field_info(_Valve(supply=1.0)) == info


def test_a_bound_that_does_not_parse_fails_where_it_is_declared():
    with pytest.raises(ValueError, match="bound '>> 0' is not understood"):
        param("m", ">> 0", "x")
    with pytest.raises(ValueError, match="not understood"):
        param("m", "[0, 1", "x")


def test_migrated_parameter_sets_keep_their_messages():
    from diagrams.cases.leal_junior_2016 import LEAL_JUNIOR_2016_ESEA_MOTOR
    from drake_actuators.electrical.dc_motor import DCMotorParams
    with pytest.raises(ValueError, match=r"DCMotorParams.armature_resistance = -1.0 \[Ohm\] is "
                                         r"not allowed: must be > 0"):
        LEAL_JUNIOR_2016_ESEA_MOTOR.replace(armature_resistance=-1.0)
    assert field_info(DCMotorParams)["rotor_inertia"]["unit"] == "kg m^2"
    assert "viscous_friction : float\n    [N m s/rad], >= 0 (default 0.0)." in DCMotorParams.__doc__


def test_parameters_refuses_a_class_that_would_not_check_its_bounds():
    with pytest.raises(TypeError, match="@parameters needs a subclass of Params"):
        @parameters
        class NotParams:
            x: float = param("m", "> 0", "x.")
