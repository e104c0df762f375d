"""A Gymnasium vector env of FlapEnvs whose simulators step together (flap_sim.batch).

    import gymnasium, flap_sim.gym
    envs = gymnasium.make_vec('flap_sim/Hover-v0', num_envs=16, vectorization_mode='vector_entry_point')
    envs = BatchFlapVectorEnv(16, scenario='hover')          # the same, directly
    obs, infos = envs.reset(seed=1)                            # seeds 1, 2, ... 16
    obs, rewards, terminations, truncations, infos = envs.step(actions)    # actions (16, 4)

Each sub-environment is a FlapEnv (flap_sim.gym: the same observation, action, reward, seeds); their
Simulators are the robots of one BatchSimulator, so each simulator step of all of them is one
compiled call and their physics shares one MjModel. A sub-environment gives the same episode as
the FlapEnv alone with the same seed, bit for bit (tests/gym/test_gym_env.py). Autoreset: next step
(gymnasium's default, AutoresetMode.NEXT_STEP): the step after an episode ends resets that
sub-environment (its action is ignored; reward 0). infos: 'end_reason', 't_s', 'position_error_m',
'attitude_error' per sub-environment (with the '_key' masks of gymnasium's vector infos).
"""
from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .batch import BatchSimulator
from .gym import FlapEnv

_INFO_KEYS = ('end_reason', 't_s', 'position_error_m', 'attitude_error')


class BatchFlapVectorEnv(VectorEnv):
    """num_envs FlapEnvs (keyword arguments: FlapEnv's) stepped as one batch (module docstring)."""

    metadata = {'autoreset_mode': AutoresetMode.NEXT_STEP, 'render_modes': []}

    def __init__(self, num_envs: int, **kwargs):
        if num_envs < 1:
            raise ValueError(f'BatchFlapVectorEnv: num_envs {num_envs}: need at least 1')
        self.envs = [FlapEnv(**kwargs) for _ in range(num_envs)]
        self.num_envs = num_envs
        self.single_observation_space = self.envs[0].observation_space
        self.single_action_space = self.envs[0].action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.batch: BatchSimulator | None = None
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)

    def reset(self, *, seed=None, options=None):
        if seed is None or isinstance(seed, int):
            super().reset(seed=seed)
        seeds = [None] * self.num_envs if seed is None else (
            [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed))
        obs, infos = [], {}
        for i, env in enumerate(self.envs):
            o, info = env.reset(seed=seeds[i], options=options)
            obs.append(o)
            infos = self._add_info(infos, {k: info[k] for k in _INFO_KEYS}, i)
        self.batch = BatchSimulator([env.sim for env in self.envs])
        self._autoreset[:] = False
        return np.stack(obs), infos

    def step(self, actions):
        if self.batch is None:
            raise RuntimeError('BatchFlapVectorEnv: call reset() before step()')
        actions = np.asarray(actions)
        n = self.num_envs
        obs = np.zeros((n,) + self.single_observation_space.shape, dtype=np.float32)
        rewards = np.zeros(n)
        terms, truncs = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
        infos: dict = {}
        stepping = []
        for i, env in enumerate(self.envs):
            if self._autoreset[i]:
                o, info = env.reset()
                self.batch.replace(i, env.sim)
                obs[i] = o
                infos = self._add_info(infos, {k: info[k] for k in _INFO_KEYS}, i)
            else:
                env._begin_action(actions[i])
                stepping.append(i)
        sims = self.batch.sims
        running = [i for i in stepping if sims[i].end_reason is None]
        for _ in range(self.envs[0].steps_per_action):
            if not running:
                break
            self.batch.step()
            for i in running:
                self.envs[i]._take_samples()
            running = [i for i in running if sims[i].end_reason is None]
        for i in stepping:
            o, r, te, tr, info = self.envs[i]._finish_action()
            obs[i], rewards[i], terms[i], truncs[i] = o, r, te, tr
            infos = self._add_info(infos, {k: info[k] for k in _INFO_KEYS}, i)
        self._autoreset = terms | truncs
        return obs, rewards, terms, truncs, infos
