"""flap_sim.batch: robots stepped in one compiled call follow the trajectory of the same robot stepped alone."""
import numpy as np
import pytest

from flap_sim.batch import BatchSimulator
from flap_sim.simulator import EndReason, Simulator


@pytest.mark.parametrize('share_model', [True, False])
def test_batch_gives_each_robot_its_single_trajectory_bit_for_bit(share_model):
    seeds = [1, 5, 9]
    batch = BatchSimulator.from_scenario('hover_open_loop', n=3, seeds=seeds, share_model=share_model)
    batch.set_commands(1, {'rudder': 0.3, 'wing_bias_left': -0.2})
    batch.run(40)
    batch.sims[2].run(20)                       # a robot stepped alone in between (its own model)
    batch.run(20)
    for i, seed in enumerate(seeds):
        single = Simulator(scenario='hover_open_loop', seed=seed)
        if i == 1:
            single.set_commands({'rudder': 0.3, 'wing_bias_left': -0.2})
        single.run(80 if i == 2 else 60)
        b = batch.sims[i]
        assert b.step_count == single.step_count
        for x, y in ((b.data.qpos, single.data.qpos), (b.data.qvel, single.data.qvel),
                     (b.wake.induced, single.wake.induced), (b.aero.force_total, single.aero.force_total)):
            assert np.array_equal(x, y)
    # the commands reached only robot 1
    assert not np.array_equal(batch.sims[0].data.qpos, batch.sims[1].data.qpos)


def test_a_robot_that_ends_stops_while_the_others_go_on():
    batch = BatchSimulator.from_scenario({'name': 'drop', 'duration': 0.5, 'ground': {'enabled': True},
                                          'start': {'position': [0.0, 0.0, 0.3], 'flapping': False},
                                          'commands': {'flap_frequency': 0.0}}, n=2)
    batch.sims[1].data.qpos[2] = 5.0            # robot 1 starts higher: it is still falling later
    reasons = batch.run(400)
    assert reasons[0] == EndReason.GROUND
    assert reasons[1] is None and batch.sims[1].step_count == 400 > batch.sims[0].step_count
