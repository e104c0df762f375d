"""flap_sim/Hover-v0 and flap_tools/Task-v0: Gymnasium's checker, seeded resets, termination on the
simulator's end reasons, the torque + thrust action, and the vector env (short horizons, real MuJoCo)."""
import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import flap_sim.gym  # noqa: F401  (registers flap_sim/Hover-v0)
import flap_tools.gym  # noqa: F401  (registers flap_tools/Task-v0)
from flap_msgs_py.contract import ACTUATOR_JOINTS
from flap_sim.gym import OBS_LAYOUT, OBS_SIZE, FlapEnv


def _hover_action(env) -> np.ndarray:
    a = np.zeros(4, dtype=np.float32)
    a[ACTUATOR_JOINTS.index('flap_frequency')] = env.unwrapped.robot.f_hover_hz
    return a


def _rollout(env, seed, n, action=None):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(_hover_action(env) if action is None else action)
        out.append(np.append(obs, r))
        if term or trunc:
            break
    return out


@pytest.mark.filterwarnings('ignore:.*Box:UserWarning')
def test_hover_env_passes_gymnasium_checker():
    env = gymnasium.make('flap_sim/Hover-v0', duration_s=0.2)
    check_env(env.unwrapped)
    assert env.observation_space.shape == (OBS_SIZE,) and env.observation_space.dtype == np.float32
    assert env.unwrapped.steps_per_action == 10            # config/gym.yaml: 10 ms of 1 ms steps
    lo, hi = env.action_space.low, env.action_space.high
    assert lo[ACTUATOR_JOINTS.index('rudder')] < 0.0 < hi[ACTUATOR_JOINTS.index('rudder')]


def test_seeded_reset_reproduces_the_episode_and_seeds_differ():
    env = FlapEnv(duration_s=0.3)
    a = _rollout(env, 7, 10)
    b = _rollout(env, 7, 10)
    c = _rollout(env, 8, 10)
    assert len(a) == len(b) == 11
    assert all(np.array_equal(x, y) for x, y in zip(a, b))              # bit-identical
    assert not all(np.array_equal(x, y) for x, y in zip(a[1:], c[1:]))  # sensor noise from another seed
    # the observation is the sensors: pose 1.5 m up at the start, reference = the start point
    assert a[0][OBS_LAYOUT['position']][2] == pytest.approx(1.5)
    assert np.allclose(a[-1][OBS_LAYOUT['p_d']], [0.0, 0.0, 1.5])


def test_dropping_to_the_ground_terminates_with_the_end_reason():
    env = FlapEnv(scenario='drop_to_ground')
    env.reset(seed=1)
    zero = np.zeros(4, dtype=np.float32)                                 # no flapping: it falls 0.3 m
    for k in range(100):
        obs, r, term, trunc, info = env.step(zero)
        if term or trunc:
            break
    assert term and not trunc
    assert info['end_reason'] == 'ground_contact'
    assert 0.1 < info['t_s'] < 0.5
    # the rest of the episode is charged at the cost cap
    cap = env.settings['reward']['cost_cap']
    assert r < -cap * (env.sim.n_steps - env.sim.step_count) / env.steps_per_action


def test_duration_truncates():
    env = FlapEnv(duration_s=0.05)
    env.reset(seed=2)
    flags = [env.step(_hover_action(env))[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]


@pytest.mark.filterwarnings('ignore:.*Box:UserWarning', 'ignore:.*unwrapped:UserWarning', 'ignore:.*spec:UserWarning')
def test_task_env_torque_action_goes_through_the_allocation():
    made = gymnasium.make('flap_tools/Task-v0', task='v_circle', action='torque', duration_s=0.1)
    assert made.action_space.shape == (4,)
    env = flap_tools.gym.make_task_env(task='v_circle', action='torque', duration_s=0.1)
    check_env(env)
    w = env.unwrapped
    assert w.scenario.name == 'v_circle'
    hover = np.array([0.0, 0.0, 0.0, 9.81], dtype=np.float32)
    cmd = env.action(hover)
    assert cmd[ACTUATOR_JOINTS.index('flap_frequency')] == pytest.approx(w.robot.f_hover_hz, rel=1e-6)
    pitch = env.action(np.array([0.0, 0.5 * env.action_space.high[1], 0.0, 9.81], dtype=np.float32))
    assert pitch[0] == pitch[1] != 0.0                                 # a pitch torque moves both biases alike
    # the reference moves along the circle: p_d after 0.1 s differs from the start
    env.reset(seed=1)
    assert w.reference.kind == 'position'
    for _ in range(10):
        obs, *_ = env.step(hover)
    assert obs[OBS_LAYOUT['p_d']][1] > 0.05


def test_sync_vector_env_steps_robots_with_different_seeds():
    n = 3
    venv = gymnasium.vector.SyncVectorEnv([lambda: FlapEnv(duration_s=0.1) for _ in range(n)])
    obs, _ = venv.reset(seed=[1, 2, 3])
    act = np.tile(_hover_action(venv.envs[0]), (n, 1))
    for _ in range(3):
        obs, rew, term, trunc, info = venv.step(act)
    assert obs.shape == (n, OBS_SIZE) and rew.shape == (n,)
    assert not term.any()
    assert len({obs[i].tobytes() for i in range(n)}) == n             # three seeds, three noise streams
    venv.close()


def test_batched_vector_env_matches_each_env_alone_and_autoresets():
    from flap_sim.gym_vector import BatchFlapVectorEnv
    venv = gymnasium.make_vec('flap_sim/Hover-v0', num_envs=3, vectorization_mode='vector_entry_point',
                              duration_s=0.05)
    assert isinstance(venv, BatchFlapVectorEnv)
    obs, _ = venv.reset(seed=[4, 5, 6])
    acts = np.tile(_hover_action(venv.envs[0]), (3, 1))
    acts[1, ACTUATOR_JOINTS.index('rudder')] = 0.3
    steps = [venv.step(acts) for _ in range(6)]
    alone = FlapEnv(duration_s=0.05)
    o, _ = alone.reset(seed=5)
    assert np.array_equal(o, obs[1])
    for k in range(5):
        o, r, term, trunc, _ = alone.step(acts[1])
        assert np.array_equal(o, steps[k][0][1]) and r == steps[k][1][1]
        assert (term, trunc) == (steps[k][2][1], steps[k][3][1])
    assert steps[4][3].all()                                        # 50 ms: truncated together
    assert not steps[5][3].any() and (steps[5][1] == 0.0).all()     # next step: reset (reward 0)
    assert steps[5][4]['t_s'][0] == 0.0
