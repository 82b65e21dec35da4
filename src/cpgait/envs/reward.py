"""The environment's reward (:class:`cpgait.envs.walker.CpgaitEnv`'s docstring): the tracking of the
command speed, the servos' work and the stability margin of a policy step, each a term of the
step's ``info``, and the command an episode tracks."""

from __future__ import annotations

import math


def episode_command(options: dict, command_range_mps, command_speed_mps, np_random, cfg) -> float:
    """The command speed [m/s] of an episode: the reset's ``options["command_speed_mps"]``, else one
    drawn from ``command_range_mps`` (low, high) with ``np_random``, else ``command_speed_mps``, else
    the speed ``cfg`` plans (``WalkConfig.planned_speed_mps``: stroke x frequency / beta)."""
    if "command_speed_mps" in options:
        return float(options["command_speed_mps"])
    if command_range_mps is not None:
        return float(np_random.uniform(*command_range_mps))
    if command_speed_mps is not None:
        return float(command_speed_mps)
    return cfg.planned_speed_mps


def reward(weights: dict, track_scale_mps: float, command_mps: float, speed_mps: float, energy_j: float,
           ssm_m: float) -> tuple[float, dict]:
    """``(reward, info)`` of a policy step: ``weights`` (``track``, ``energy``, ``margin``), the
    forward speed ``speed_mps`` [m/s] against ``command_mps``, the servos' positive work
    ``energy_j`` [J] and the mean static stability margin ``ssm_m`` [m]; ``info`` holds each term
    (``reward_track``, ``reward_energy``, ``reward_margin``) and the measurements."""
    track = weights["track"] * math.exp(-((speed_mps - command_mps) / track_scale_mps) ** 2)
    info = {"reward_track": track, "reward_energy": -weights["energy"] * energy_j,
            "reward_margin": weights["margin"] * ssm_m, "speed_mps": speed_mps, "energy_j": energy_j, "ssm_m": ssm_m,
            "command_speed_mps": command_mps}
    return track + info["reward_energy"] + info["reward_margin"], info
