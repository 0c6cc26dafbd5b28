"""Calibration of the built-in world to the simulator or robot a team plays on (issue 16, docs/calibration.md).

``rig`` (what is driven: a UDP simulator/field or the built-in world on a virtual clock), ``session`` (the
scripted test motions inside a safe box, with the watchdog), ``fits`` (the world's own motion models fitted to
raw vision by least squares), ``plots`` (one picture per fit), ``cli`` (`tactic calibrate`). Needs the
``calibrate`` extra (scipy, matplotlib).
"""
