"""Many independent robots in one process: N Simulators whose compiled steps run in one call.

    from flap_sim.batch import BatchSimulator
    batch = BatchSimulator.from_scenario('hover_open_loop', n=16, seeds=range(16))
    batch.set_commands(3, {'rudder': 0.1})        # robot 3
    batch.step()                                  # every robot still running: one 1 ms step
    batch.sims[3].true_state()

Each robot is a whole Simulator (its own MjModel and MjData, drives, wake, sensors, seed), so a
robot in the batch follows the same trajectory as the same Simulator stepped alone, bit for bit
(tests/sim/test_batch.py). What the batch shares is the call: Simulator.step() pays, per robot and
step, one Python -> compiled call that unboxes the ~90 arrays of step.simulator_step's arguments;
the batch unboxes them once (a numba typed List of every robot's argument tuple, built at start)
and one compiled loop runs every running robot's step. The Python parts of the step (scheduled
commands, wind, sensors, end checks) stay per robot: Simulator._begin_step / _end_step.

N MjData on one MjModel (share_model, the default): the physics of every robot goes through the
first robot's MjModel, so a step touches one model and N data instead of N of each (less memory
traffic; `flap bench sim --robots` measures the layouts). Every robot's model is the same robot,
and the only model fields a run writes are the passive hinges' spring equilibrium and stoppers
(m.qpos_spring, m.jnt_range: the bias servos move them; simulator module docstring), which
the drives write (step.simulator_step -> drives.apply_drives) when the bias moved; the batch makes
each robot write its own values at the start of its step (batch_step), before MuJoCo reads them,
and robots are stepped one after the other, so each robot's substeps see its own values and the
numbers do not change. (Fixed-body mode, which writes an armature into its
model, does not use the compiled step and is refused.) One MjModel holding N robots would let MuJoCo
run them in one call (cheaper still for bare MuJoCo, same benchmark), but the step's indices and
kernels are per robot model; it is not done.

Per-strip outputs (the message layer's aero elements) are not produced in a batch: every substep
runs the totals-only kernel, like Simulator.step() when no strips are due.
"""
from __future__ import annotations

import numba
import numpy as np
from numba.typed import List

from .simulator import Simulator
from .step import mujoco_functions, simulator_step


# The typed List of argument tuples is made and changed only inside these cached functions: numba
# compiles a typed List's methods per item type, which from Python (List().append) costs ~10 s in
# every process; from compiled code they are compiled once and cached with the caller.
@numba.njit(cache=True)
def _new_list(item):
    out = List()
    out.append(item)
    return out


@numba.njit(cache=True)
def _push(lst, item):
    lst.append(item)


@numba.njit(cache=True)
def _put(lst, i, item):
    lst[i] = item


@numba.njit(cache=True)
def batch_step(fns, n_sub, strip_from, robots, active, shared):
    """simulator_step for every robot r with active[r] (robots: typed List of argument tuples
    (m_addr, d_addr, sub_dt, mj, kin_out, acc_out, mjv, wind, flow_out, wrench_bodies, k_tot,
    k_strip, drives, wake, dt), the order of CompiledStep's). shared: the robots share one MjModel,
    so each robot's hinge springs and stoppers are written into it before its step (the drives
    write them only when the bias moved: clearing last_bias makes them write), and cleared again
    after it, so that a Simulator.step() outside the batch writes them into the robot's own model."""
    for r in range(len(robots)):
        if active[r]:
            a = robots[r]
            if shared:
                a[12].servos.last_bias[:] = np.nan
            simulator_step(fns, a[0], a[1], n_sub, strip_from, a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9],
                           a[10], a[11], a[12], a[13], a[14])
            if shared:                     # and into its own model at its next step outside the batch
                a[12].servos.last_bias[:] = np.nan


class BatchSimulator:
    """N free-flying Simulators stepped together (module docstring). sims: Simulators of one robot
    description (the same substeps and argument types); each keeps its own state and end reason.
    share_model: step every robot's MjData with the first robot's MjModel (module docstring)."""

    def __init__(self, sims: list[Simulator], share_model: bool = True):
        if not sims:
            raise ValueError('BatchSimulator: needs at least one Simulator')
        self.sims = list(sims)
        self.substeps = self.sims[0].substeps
        self._fns = mujoco_functions()
        self._model = self.sims[0].model if share_model else None    # kept alive: every robot steps with it
        self._shared = bool(share_model)
        robots = _new_list(self._arguments(self.sims[0]))
        for s in self.sims[1:]:
            _push(robots, self._arguments(s))
        self._robots = robots
        self._active = np.array([s.end_reason is None for s in self.sims], dtype=np.bool_)

    def _arguments(self, s: Simulator) -> tuple:
        """Robot s's argument tuple of batch_step (its CompiledStep's, with the shared model)."""
        if s._compiled is None or s.substeps != self.substeps:
            raise ValueError('BatchSimulator: every Simulator needs the compiled step (free flight) and the same substeps')
        c = s._compiled
        _fns, m_addr, d_addr, _n = c._head
        mid = c._mid
        m = self._model
        if m is not None:                         # the physics through the first robot's model
            d = s.data
            m_addr = m._address
            mid = (mid[0], mid[1][:6] + (m.body_rootid,) + mid[1][7:], mid[2], mid[3],
                   (d.ctrl, d.qacc, d.xfrc_applied, m.qpos_spring, m.jnt_range))
        return (m_addr, d_addr, *mid, *c._tail)

    def replace(self, i: int, sim: Simulator) -> None:
        """Put a new Simulator (the same robot) in robot i's place, e.g. at an episode's reset."""
        if sim.robot.raw != self.sims[0].robot.raw:
            raise ValueError('BatchSimulator.replace: the new Simulator flies another robot description')
        _put(self._robots, i, self._arguments(sim))
        self.sims[i] = sim
        self._active[i] = sim.end_reason is None

    @classmethod
    def from_scenario(cls, scenario, n: int, seeds=None, robot=None, settings: dict | None = None,
                      share_model: bool = True) -> 'BatchSimulator':
        """n Simulators of one scenario (name, path, dict or Scenario); seeds: one per robot (default:
        the scenario's seed + robot index); robot: a RobotDescription for all (default: the scenario's)."""
        from .scenario import load_scenario, load_sim_settings
        from .robot import load_robot
        sc = load_scenario(scenario)
        seeds = list(seeds) if seeds is not None else [sc.seed + i for i in range(n)]
        if len(seeds) != n:
            raise ValueError(f'BatchSimulator: {n} robots but {len(seeds)} seeds')
        robot = robot if robot is not None else load_robot(sc.raw['robot'])
        settings = settings if settings is not None else load_sim_settings(scenario=sc)
        return cls([Simulator(robot=robot, scenario=sc, seed=int(s), settings=settings) for s in seeds], share_model)

    def __len__(self) -> int:
        return len(self.sims)

    @property
    def done(self) -> bool:
        """True when every robot's run has ended."""
        return not bool(self._active.any())

    def set_commands(self, i: int, values: dict) -> dict:
        """Simulator.set_commands of robot i."""
        return self.sims[i].set_commands(values)

    def step(self) -> list:
        """One simulator step of every robot still running; returns every robot's end reason (None
        while it runs)."""
        active = self._active
        for i, s in enumerate(self.sims):
            if s.end_reason is not None:        # ended, or aborted from outside
                active[i] = False
        running = [s for i, s in enumerate(self.sims) if active[i]]
        for s in running:
            s._begin_step()
            s._compiled.wind[:] = s.wind
        if running:
            batch_step(self._fns, self.substeps, self.substeps, self._robots, active, self._shared)
        for i, s in enumerate(self.sims):
            if not active[i]:
                continue
            c = s._compiled
            for res in (c._res_strip, c._res_tot):
                if res._derived:
                    res._overwritten()
            s.aero = c._res_tot
            s._end_step()
            if s.end_reason is not None:
                active[i] = False
        return [s.end_reason for s in self.sims]

    def run(self, steps: int) -> list:
        """step() up to `steps` times or until every run has ended; returns the end reasons."""
        for _ in range(steps):
            if self.done:
                break
            self.step()
        return [s.end_reason for s in self.sims]
