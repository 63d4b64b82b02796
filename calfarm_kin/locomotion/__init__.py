"""Walking on body-velocity commands [vx, vy, wz]: the model-based trot and the learned path.

`ModelBasedWalker` (default, no training) and `OnnxPolicy` (a trained policy) share the
`Locomotion` interface: `reset(sim)`, `command(vx, vy, wz)`, `step(sim) -> LegCommand` at 50 Hz.
`run_walk` is the `calfarm simulate --scenario walk` rollout.
"""

from .controller import ModelBasedWalker, WalkerOptions
from .gait import GaitSchedule, stand, trot
from .interface import CommandLimits, LegCommand, Locomotion, VelocityCommand, check_command
from .run import WalkOptions, WalkResult, random_commands, run_walk
from .world import WorldOptions, load_walking_robot, walking_simulator

__all__ = ["ModelBasedWalker", "WalkerOptions", "GaitSchedule", "trot", "stand",
           "CommandLimits", "LegCommand", "Locomotion", "VelocityCommand", "check_command",
           "WalkOptions", "WalkResult", "run_walk", "random_commands", "WorldOptions",
           "load_walking_robot", "walking_simulator"]
