"""sim_node's pacing decisions (flap_sim.pacing) with a fake clock and spin: no rclpy."""
import pytest

from flap_sim.pacing import Pacer, StartGate, SubscriberWait, parse_waits


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_lockstep_waits_for_the_required_names_and_applies_commands_at_their_stamp():
    clock = FakeClock()
    pacer = Pacer('lockstep', 10, ['flap_frequency', 'rudder'], timeout_s=1.0, clock=clock)
    assert pacer.tick_due(0) and not pacer.tick_due(5) and pacer.tick_due(20)
    inbox = [(0, {'flap_frequency': 20.0}), (0, {'rudder': 0.1}), (10_000_000, {'rudder': 0.2})]
    spins = []

    def spin(timeout_s):                       # one executor round: delivers the next message
        spins.append(timeout_s)
        clock.t += timeout_s
        if inbox:
            assert pacer.on_command(*inbox.pop(0)) is None     # lockstep: queued, not applied now
    assert pacer.before_step(0, 0, spin)
    assert len(spins) == 2                     # answered once both names arrived
    assert pacer.due_commands(0) == [{'flap_frequency': 20.0}, {'rudder': 0.1}]
    assert pacer.before_step(3, 3_000_000, spin) and spins[-1] == 0.0   # not a tick: one non-blocking spin
    assert pacer.due_commands(9_000_000) == []                         # stamped later: still queued
    assert pacer.due_commands(10_000_000) == [{'rudder': 0.2}]


def test_lockstep_tick_times_out_on_the_clock():
    clock = FakeClock()
    pacer = Pacer('lockstep', 10, [], timeout_s=0.5, clock=clock)

    def spin(timeout_s):
        clock.t += 0.1
    t0 = clock.t
    assert not pacer.before_step(0, 0, spin)
    assert 0.5 < clock.t - t0 < 0.7
    pacer.on_command(0, {'x': 1.0})            # any command stamped with the tick answers it
    assert pacer.before_step(0, 0, spin)


def test_free_and_realtime_apply_at_once_and_realtime_sleeps_the_lag():
    clock = FakeClock()
    free = Pacer('free', 10, clock=clock)
    assert free.on_command(5, {'a': 1.0}) == {'a': 1.0} and not free.tick_due(0)
    assert free.sleep_s(10.0) == 0.0
    rt = Pacer('realtime', 10, clock=clock)
    rt.start()
    clock.t += 0.3
    assert rt.sleep_s(0.5) == pytest.approx(0.2)
    assert rt.sleep_s(0.1) == 0.0              # behind: no sleep
    assert rt.lag_s(0.1) == pytest.approx(0.2) and rt.lag_s(0.5) == pytest.approx(-0.2)
    assert free.lag_s(0.0) == 0.0              # only realtime pacing has a wall clock to lag


def test_realtime_waits_by_spinning_until_wall_time_catches_up():
    """The realtime wait spins (commands are handled while waiting) until sim time is due; behind
    wall time it spins once without blocking; the step before it does not spin at all."""
    clock = FakeClock()
    rt = Pacer('realtime', 10, clock=clock)
    rt.start()
    spins = []

    def spin(timeout_s):          # a spin that returns early when an event comes (one per 1 ms)
        spins.append(timeout_s)
        clock.t += min(timeout_s, 0.001)

    assert rt.before_step(3, 3_000_000, spin) and spins == []
    rt.wait(0.004, spin)
    assert spins[0] == pytest.approx(0.004) and len(spins) == 4
    assert clock.t - 100.0 == pytest.approx(0.004, abs=rt.MIN_WAIT_S)
    spins.clear()
    rt.wait(0.001, spin)                        # behind: one non-blocking spin
    assert spins == [0.0]
    Pacer('free', 10, clock=clock).wait(10.0, spin)
    assert spins == [0.0]                       # free pacing never waits


def test_parse_waits_names_a_bad_entry():
    ok = parse_waits('/status', 1, ['/flap/pose:2', ''], lambda t: t.startswith('/flap'))
    assert ok == [SubscriberWait('/status', 1, False), SubscriberWait('/flap/pose', 2, True)]
    with pytest.raises(ValueError, match="'/nope:1'"):
        parse_waits('/status', 0, ['/nope:1'], lambda t: t.startswith('/flap'))
    with pytest.raises(ValueError, match='TOPIC:N'):
        parse_waits('/status', 0, ['/flap/pose'], lambda t: True)


def test_start_gate_counts_the_recorder_and_drops_the_status_wait_without_one():
    clock = FakeClock()
    waits = [SubscriberWait('/status', 1, False), SubscriberWait('/flap/pose', 2, True)]
    counts = {'/status': 0, '/flap/pose': 2}
    gate = StartGate(waits, 20.0, '/status', 1.0, with_recorder=True, clock=clock)
    assert gate.poll(counts.get, recorder_present=True) == 'wait'      # recorder: pose wants 3, status 1
    assert gate.missing(counts.get) == {'/status': '0/1', '/flap/pose': '2/3'}
    counts.update({'/status': 1, '/flap/pose': 3})
    assert gate.poll(counts.get, recorder_present=True) == 'ready'
    # no recorder in the graph: the status wait ends after status_wait_s, not after the timeout
    alone = StartGate(waits, 20.0, '/status', 1.0, with_recorder=True, clock=clock)
    counts.update({'/status': 0, '/flap/pose': 2})
    assert alone.poll(counts.get, recorder_present=False) == 'wait'
    clock.t += 1.0
    assert alone.poll(counts.get, recorder_present=False) == 'ready'
    # other waits unmet: the whole timeout
    late = StartGate(waits, 20.0, '/status', 1.0, clock=clock)
    counts['/flap/pose'] = 0
    clock.t += 5.0
    assert late.poll(counts.get, recorder_present=False) == 'wait'
    clock.t += 16.0
    assert late.poll(counts.get, recorder_present=False) == 'timeout'
