"""The FFNN spatial subsystem of Models 1 and 2 (sections 3 and 4).

:class:`FFNNSpatial` turns the temporal source's output into joint references through a trained
:class:`~.ffnn.FFNN` (``neutral_body``, ``table_index(beta)``, ``solve(cphase, tab, df, signal) ->
SpatialOutput``); the step loop (:mod:`cpgait.pipeline.step`) runs its compiled kernel.

**Network input** (built from the controller's ``signal (B, N, d)`` and companded phase
``cphase (B, N)``, Eq. 4.1), per the network's ``input_kind``:

=========  ==================================================================================
``acpo``   Model 2: the ACPO node vector after companding of its phase, magnitude kept:
           ``|q| (cos 2 pi c, sin 2 pi c)``. A ``unit`` network rescales it to the unit circle
           (the normalisation of section 4.2); a ``raw`` one sees the magnitude swings of Fig. 9.
``uv``     Model 1: ``|s| (sin 2 pi c, cos 2 pi c)`` (Eq. 3.1 at the companded phase; |s| = 1).
``ramp``   Model 1: ``c``.
``ctrnn``  Model 1: the state of the pacemaker the network was trained on (Beer's 1995 oscillator
           unless given) at phase ``c``, as in training (:func:`~.training.reference_input`).
=========  ==================================================================================

plus the ``mode`` input (Model 1's shape selector) when the network has one. A ``mode`` outside
the trained range is **refused** (:class:`CpgaitError`) when the stage is built, never clamped:
the chapter's Fig. 6 shows the modulation is unreliable even inside the range.

**One network, every leg.** A network is trained on one leg's IK (recorded in the file, LF by
default). Legs are mounted at different yaws, so the trained leg's joint angles are not another
leg's. The stage therefore maps the network's output through foot space: FK of the trained leg
gives its foot position; minus the trained leg's neutral foot, rotated into the body frame, that
is the foot-path offset (the path the network learned, ripple included); each leg adds it to its
own neutral foot position, adds the displacement factor DF, and its IK gives its joints. This is
exact for any mount yaw and leg count (the training targets are the same body-frame path at every
leg's neutral point) and for the trained leg at DF = 0 it returns the network's own angles (to IK
round-trip precision, ~1e-12 rad).

**DF in foot space.** The network outputs joint angles, so DF (section 4.1) cannot be added to
them: it is added to the foot targets between FK and IK as above. Targets outside a leg's
workspace are clamped to the nearest reachable point (:func:`cpgait.kinematics.q_from_foot_body`
with ``clamp=True``) and flagged in ``clamped``; ``feet_body`` is then FK of the clamped joints.

The stage does not depend on beta beyond the companded phase (no tables): ``table_index`` only
numbers the betas it has seen.

**One implementation.** Network input, forward pass, FK and the hip -> body rotation are the
compiled kernels of :mod:`._neural_kernel`; :attr:`FFNNSpatial.kernel` is their named container
(:class:`~._neural_kernel.FFNNStageParams`), built once here, and the compiled walk calls
:func:`~._neural_kernel.ffnn_offsets_into` with it. This class validates and wraps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import kinematics
from ..errors import CpgaitError, check_finite, check_shape
from ..robots.spec import RobotSpec
from . import _neural_kernel as NK
from . import ffnn as F
from .parametric import SpatialOutput

#: The temporal source kinds a network of each input kind can be driven by.
COMPATIBLE_SOURCES = {"acpo": ("acpo",), "uv": ("uv",), "ramp": ("ramp",), "ctrnn": ("ctrnn",)}


@dataclass
class FFNNSpatial:
    """A trained FFNN as the spatial stage of a robot (module docstring).

    Attributes:
        robot: the robot; must be the one the network was trained for (``net.robot``).
        net: the network.
        temporal_kind: the temporal source's kind (``acpo``, ``uv``, ``ramp``, ``ctrnn``); must fit
            the network's ``input_kind`` (:data:`COMPATIBLE_SOURCES`).
        mode: the ``mode`` input, required iff the network has one, inside its trained range.
        pacemaker: for ``ctrnn`` networks, the pacemaker whose cycle the network was trained on
            (default :func:`~.training.default_pacemaker`).
        knee: IK knee branch, default the leg's.
        kernel: the stage as the kernels' named container (built here from the above).
    """

    robot: RobotSpec
    net: F.FFNN
    temporal_kind: str
    mode: float | None = None
    pacemaker: object = None
    knee: str | None = None
    _betas: list = field(default_factory=list, init=False, repr=False)
    kernel: NK.FFNNStageParams = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        net = self.net
        if self.robot.leg.topology == "generic":   # the network's joint space is one leg's closed-form chain
            raise CpgaitError(f"spatial = 'ffnn' is not allowed with robot {self.robot.name!r} (generic legs, one "
                              f"chain per leg); spatial = 'parametric' is required")
        if net.robot is not None and net.robot != self.robot.name:
            raise CpgaitError(f"the network was trained for robot {net.robot!r}; this robot is {self.robot.name!r}")
        leg = net.leg if net.leg is not None else self.robot.leg_names[0]
        if leg not in self.robot.leg_names:
            raise CpgaitError(f"the network was trained on leg {leg!r}; robot {self.robot.name!r} has legs "
                              f"{', '.join(self.robot.leg_names)}")
        if net.n_outputs != 3:
            raise CpgaitError(f"the network has {net.n_outputs} outputs; a 3-joint leg needs 3")
        ok = COMPATIBLE_SOURCES[net.input_kind]
        if self.temporal_kind not in ok:
            raise CpgaitError(f"the network was trained on input {net.input_kind!r}; temporal source "
                              f"{self.temporal_kind!r} cannot drive it (use --temporal {ok[0]})")
        if self.mode is not None:
            self.mode = float(self.mode)
        if net.input_kind == "ctrnn" and self.pacemaker is None:
            from .training import default_pacemaker
            self.pacemaker = default_pacemaker()
        net.network_input(np.zeros(F.INPUT_KINDS[net.input_kind]) + 0.5, self.mode)  # validates mode
        self._leg_index = self.robot.leg_index(leg)
        self._neutral = self.robot.neutral_feet_body()
        xyz, rot = self.robot.hip_frames
        self._rot = rot[self._leg_index]                                      # hip -> body of the trained leg
        self._neutral_hip = self.robot.neutral_feet_hip()[self._leg_index]
        self.kernel = stage_params(self)

    @classmethod
    def from_config(cls, cfg, robot: RobotSpec) -> "FFNNSpatial":
        """The stage of a resolved :class:`~cpgait.pipeline.config.WalkConfig` on ``robot``: its
        weights file, the temporal source it is driven by and its mode (:func:`build_ffnn_spatial`)."""
        return build_ffnn_spatial(robot, cfg.weights_file, cfg.temporal, cfg.mode)

    def kernel_fields(self) -> dict:
        """Its field of the step loop's ``Spatial``: the network's container."""
        return {"ffnn": self.kernel}

    @property
    def input_dim(self) -> int:
        """d, the dimension of the network's reference input."""
        return F.INPUT_KINDS[self.net.input_kind]

    @property
    def neutral_body(self) -> np.ndarray:
        """Neutral foot positions ``(N, 3)`` [m, body frame]."""
        return self._neutral

    @property
    def trained_leg(self) -> str:
        """The leg whose IK the network learned."""
        return self.robot.leg_names[self._leg_index]

    def table_index(self, beta: float) -> int:
        """A number for ``beta`` (the network needs no per-beta table)."""
        beta = float(beta)
        if beta not in self._betas:
            self._betas.append(beta)
        return self._betas.index(beta)

    # ---- the stage ------------------------------------------------------------------------
    def _rows(self, cphase, signal):
        """``(cphase (R,), signal (R, d_s), batch shape)`` for the kernels; signal None: unit magnitude."""
        c = np.asarray(cphase, dtype=float)
        check_finite("cphase", c)
        shape = c.shape
        rows = NK.as_kernel_array(c).reshape(-1)
        if signal is None or self.net.input_kind in ("ramp", "ctrnn"):   # magnitude unused / unit
            return rows, np.ones((rows.shape[0], 1)), shape
        sig = np.asarray(signal, dtype=float)
        if sig.ndim == 0:
            raise CpgaitError(f"signal has shape {sig.shape}; (..., d) matching cphase {shape} is expected")
        check_finite("signal", sig)
        sig = np.broadcast_to(sig, shape + sig.shape[-1:])
        return rows, NK.as_kernel_array(sig).reshape(rows.shape[0], sig.shape[-1]), shape

    def network_reference(self, cphase: np.ndarray, signal=None) -> np.ndarray:
        """The network's reference input ``(..., d)`` for companded phases ``(...)`` (module docstring).

        signal: the temporal source's output ``(..., d_s)``; its magnitude is kept for ``acpo``/``uv``
        (None: unit magnitude). Kernel :func:`._neural_kernel.reference_into`.
        """
        c, sig, shape = self._rows(cphase, signal)
        out = np.empty((c.shape[0], self.input_dim))
        NK.reference_into(self.kernel, c, sig, np.empty(NK.scratch_size(self.kernel)), out)
        return out.reshape(shape + (self.input_dim,))

    def network_q(self, cphase: np.ndarray, signal=None) -> np.ndarray:
        """The network's joint angles ``(..., 3)`` [rad] (the trained leg's joint space); kernel
        :func:`._neural_kernel.ffnn_q_into`."""
        c, sig, shape = self._rows(cphase, signal)
        out = np.empty((c.shape[0], 3))
        NK.ffnn_q_into(c, sig, self.kernel, np.empty(NK.scratch_size(self.kernel)), out)
        return out.reshape(shape + (3,))

    def path_offset_body(self, cphase: np.ndarray, signal=None) -> np.ndarray:
        """Foot-path offsets ``(..., 3)`` [m, body frame] from the neutral foot: FK of the network's
        output, rotated hip -> body; kernel :func:`._neural_kernel.ffnn_offsets_into`."""
        c, sig, shape = self._rows(cphase, signal)
        out = np.empty((c.shape[0], 3))
        NK.ffnn_offsets_into(c, sig, self.kernel, np.empty(NK.scratch_size(self.kernel)), out)
        return out.reshape(shape + (3,))

    def solve(self, cphase: np.ndarray, tab_idx=None, df_xy=None, signal=None) -> SpatialOutput:
        """Joint references for companded phases ``(B, N)``, DF ``(B, 2)`` [m] and the source's
        ``signal`` ``(B, N, d)``: network -> FK -> + neutral + DF -> IK (clamped, flagged)."""
        cphase = np.asarray(cphase, dtype=float)
        if cphase.ndim != 2 or cphase.shape[1] != self.robot.n_legs:
            raise CpgaitError(f"cphase has shape {cphase.shape}; expected (B, {self.robot.n_legs})")
        feet = self._neutral + self.path_offset_body(cphase, signal)
        if df_xy is not None:
            df = np.asarray(df_xy, dtype=float)
            check_shape("df_xy", df, (2,))
            feet[..., :2] += np.broadcast_to(df, cphase.shape[:1] + (2,))[:, None, :]
        q, clamped = kinematics.q_from_foot_body(self.robot, feet, clamp=True, knee=self.knee)
        if clamped.any():
            feet = np.where(clamped[..., None], kinematics.foot_body_from_q(self.robot, q), feet)
        return SpatialOutput(feet, q, clamped)

    def check_reachable(self, beta: float = 0.5, df_xy=(0.0, 0.0), samples: int = 512) -> None:
        """Raise :class:`~cpgait.kinematics.WorkspaceError` if the network's path (unit-magnitude input)
        with DF leaves any leg's workspace."""
        c = np.arange(samples) / samples
        feet = self._neutral + self.path_offset_body(np.broadcast_to(c[:, None], (samples, self.robot.n_legs)))
        feet[..., :2] += np.asarray(df_xy, dtype=float)
        kinematics.check_reachable(self.robot, feet, what="FFNN foot path (with DF)", knee=self.knee)


def stage_params(stage: FFNNSpatial) -> NK.FFNNStageParams:
    """The named container of ``stage`` for the kernels (:class:`~._neural_kernel.FFNNStageParams`):
    the network's :attr:`~.ffnn.FFNN.kernel` fields, the input kind code, the resolved mode, the trained
    leg's lengths, neutral hip-frame foot and hip -> body rotation, and a ctrnn network's pacemaker cycle.
    Owned, writable float64 copies, so every stage has the same kernel signature."""
    net = stage.net
    leg = stage.robot.leg
    if net.input_kind == "ctrnn":
        cycle = np.array(stage.pacemaker.cycle, dtype=float)
    else:
        cycle = np.zeros((1, 2))
    return NK.FFNNStageParams(
        *net.kernel, NK.KIND_CODES[net.input_kind], float(stage.mode) if stage.mode is not None else 0.0,
        np.array([leg.coxa_m, leg.femur_m, leg.tibia_m], dtype=float),
        np.array(stage._neutral_hip, dtype=float), np.array(stage._rot, dtype=float), cycle)


def build_ffnn_spatial(robot: RobotSpec, weights_path, temporal_kind: str, mode: float | None = None,
                       pacemaker=None) -> FFNNSpatial:
    """Load ``weights_path`` (a ``cpgait train`` file) and build the stage for ``robot`` driven by a
    ``temporal_kind`` source. Refuses (CpgaitError) a file for another robot, architecture or input,
    a missing / unexpected / out-of-range ``mode``."""
    from .ffnn_io import load_ffnn

    net = load_ffnn(weights_path, n_outputs=3, robot=robot.name)
    if net.has_mode and mode is None:
        lo, hi = net.mode_range
        raise CpgaitError(f"weights file {str(weights_path)!r} has a mode input; pass --mode in [{lo:g}, {hi:g}]")
    return FFNNSpatial(robot, net, temporal_kind, mode, pacemaker)


__all__ = ["COMPATIBLE_SOURCES", "FFNNSpatial", "build_ffnn_spatial", "stage_params"]
