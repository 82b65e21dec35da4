"""The temporal subsystem: *when* each leg moves.

- :mod:`.acpo`       ACPO coupled oscillators (Eq. 1.3-1.5), the chapter's Models 2 and 3.
- :mod:`.ctrnn`      continuous-time recurrent neural networks (Eq. 1.1-1.2) and pacemakers.
- :mod:`.references` the UV circle (Eq. 3.1) and the cyclic ramp, Model 1's references.
- :mod:`.integrate`  the fixed-step RK4 integrator every source shares.
- :mod:`.sources`    one step interface over all of them, used by the controller.
"""
