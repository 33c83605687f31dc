"""The twin of a real car: replay a log on the 7-DOF truth, calibrate the truth to it.

:mod:`truthsim.twin.replay` drives the truth with a log's measured steer and speed and
compares the twin's signals with the measured ones; :mod:`truthsim.twin.calibrate` fits the
vehicle's and the sensors' parameters to the measured yaw rate and lateral acceleration and
:mod:`truthsim.twin.calibration_files` writes the calibrated vehicle; both read the sensors
through :mod:`truthsim.twin.sensor_errors`.
The user's guide is ``docs/guide/twin.md``.
"""
