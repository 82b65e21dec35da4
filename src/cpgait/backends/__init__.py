"""Backends: where joint references go.

Every backend keeps the one contract of :mod:`.contract`: a subclass of its ``Backend`` that says
by four capabilities what it offers (a compiled plant that senses forces, a video, a push, a
real-time device), so a walk reads the contract instead of asking which methods a backend defines:

    start(q0)         move to the start pose q0, shape (n_legs, 3) [rad]
    metrics()         what it adds to metrics.json
    close()           stop safely and release resources (idempotent)

The kinematic walker needs none: its plant is compiled into the step loop.

Backends are context managers (``with backend: ...`` closes them). Leg order is
:func:`cpgait.legs.leg_names`, joint order :data:`cpgait.legs.JOINTS`.

Packages: :mod:`.kinematic` (the ideal walker), :mod:`.mujoco` (physics), :mod:`.ssc32` (Lynxmotion SSC-32 / SSC-32U servo controller: driver, wire protocol,
serial and dry-run transports, calibration, real-time loop). The backends a walk can drive
(``--backend``) and how each is made: :data:`cpgait.backends.plants.BACKEND_KINDS`.
"""
