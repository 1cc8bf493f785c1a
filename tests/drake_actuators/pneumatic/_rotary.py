"""The rotary pneumatic actuator the pneumatic tests share: the arm-safety case's valve, a
0.0044 m^2 chamber group on a 31.5 mm pinion, 75 mm of stroke between the chamber volumes."""

from diagrams.cases import arm_safety as case
from drake_actuators.pneumatic.actuator import PneumaticActuatorParams

AG, RP = 0.0044, 0.0315
V01, V02 = 2e-5, 2e-5 + 0.0044 * 0.075
ACTUATOR = PneumaticActuatorParams(valve=case.VALVE, piston_area=AG, pinion_radius=RP,
                                   volume_1_at_zero=V01, volume_2_at_zero=V02,
                                   coulomb_friction=104.0, static_friction=144.0,
                                   viscous_friction=355.0, stick_velocity=1e-4,
                                   motor_torque_limit=11.6)
