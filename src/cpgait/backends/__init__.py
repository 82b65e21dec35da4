"""Backends: where joint references go.

Every backend offers the same small interface, so a walk does not care whether it drives
an ideal kinematic model, a MuJoCo simulation or real servos:

    start(q_stance)   move safely to the stance pose q_stance, shape (n_legs, 3) [rad]
    apply(q_ref)      send one control step's references, shape (n_legs, 3) [rad]
    read()            a small dataclass with what the backend measured or sent
    close()           stop safely and release resources (idempotent)

Backends are context managers (``with backend: ...`` closes them). Leg order is
:func:`cpgait.legs.leg_names`, joint order :data:`cpgait.legs.JOINTS`.

Packages: :mod:`.kinematic` (the ideal walker), :mod:`.mujoco` (physics), :mod:`.ssc32` (Lynxmotion SSC-32 / SSC-32U servo controller: driver, wire protocol,
serial and dry-run transports, calibration, real-time loop). The backends a walk can drive
(``--backend``) and how each is made: :data:`cpgait.backends.plants.BACKEND_KINDS`.
"""
