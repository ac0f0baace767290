"""Who has the boat: the daemon never takes it back from its operator (daemon.authority)."""

import pytest
from mavhelpers import FRAME, ORIGIN, heartbeat, position

from usv_guidance.daemon.authority import ENGAGE_TIMEOUT_S, RETRY_S, Authority, State
from usv_guidance.daemon.core import DaemonConfig, GuidanceDaemon, MissionSpec
from usv_guidance.link.mav import MODE_GUIDED, MODE_HOLD, MODE_MANUAL, mavlink


# --- the state machine, transition by transition -------------------------------------------
def test_without_arm_it_waits_for_the_operator_and_never_asks():
    a = Authority(arm=False)
    first = a.observe(False, False, "HOLD", 0.0)
    assert first.state is State.WAITING and "waiting for the operator" in first.say   # said once
    assert not (first.ask_arm or first.ask_guided)
    for t in range(1, 30):
        step = a.observe(False, False, "HOLD", float(t))
        assert step.state is State.WAITING and not (step.ask_arm or step.ask_guided or step.say)
    step = a.observe(True, True, "GUIDED", 30.0)       # WAITING -> ACTIVE
    assert step.state is State.ACTIVE and step.steering and "GUIDED" in step.say


def test_armed_in_guided_at_start_is_taken_up_at_once():
    step = Authority(arm=True).observe(True, True, "GUIDED", 0.0)   # a daemon restarted mid-mission
    assert step.state is State.ACTIVE and not (step.ask_arm or step.ask_guided)


def test_arm_asks_once_at_start_retries_a_lost_command_and_then_gives_up():
    a = Authority(arm=True)
    first = a.observe(False, False, "HOLD", 0.0)          # WAITING -> ENGAGING
    assert first.state is State.ENGAGING and first.ask_arm and first.ask_guided
    asks = [t for t in (0.5 * k for k in range(1, 40)) if (a.observe(False, False, "HOLD", t).ask_arm)]
    assert asks == pytest.approx([RETRY_S * k for k in range(1, int(ENGAGE_TIMEOUT_S / RETRY_S))])
    assert a.state is State.WAITING                       # ENGAGING -> WAITING after the timeout
    for t in range(20, 200):                              # and it never asks again
        step = a.observe(False, False, "HOLD", float(t))
        assert not (step.ask_arm or step.ask_guided)
    assert a.observe(True, True, "GUIDED", 200.0).state is State.ACTIVE   # the operator did it


def test_on_a_slow_link_the_engage_timeout_grows_by_two_round_trips():
    """Issue 12: with 2 s each way, asks and answers are 4 s late; the daemon once gave up
    engaging ("could not arm in 10 s") before the autopilot's armed heartbeat came."""
    a = Authority(arm=True)
    a.observe(False, False, "HOLD", 0.0, link_rtt_s=4.0)
    assert a.observe(False, False, "HOLD", ENGAGE_TIMEOUT_S + 7.9, link_rtt_s=4.0).state is State.ENGAGING
    assert a.observe(True, True, "GUIDED", ENGAGE_TIMEOUT_S + 7.95, link_rtt_s=4.0).state is State.ACTIVE
    late = Authority(arm=True)
    late.observe(False, False, "HOLD", 0.0, link_rtt_s=4.0)
    step = late.observe(False, False, "HOLD", ENGAGE_TIMEOUT_S + 8.0, link_rtt_s=4.0)
    assert step.state is State.WAITING and f"in {ENGAGE_TIMEOUT_S + 8.0:.0f} s" in step.say


def test_engaging_an_autopilot_that_arms_first_and_changes_mode_later():
    a = Authority(arm=True)
    a.observe(False, False, "HOLD", 0.0)
    step = a.observe(True, False, "HOLD", 0.5)            # armed, not yet GUIDED: still engaging
    assert step.state is State.ENGAGING
    step = a.observe(True, False, "HOLD", 2.5)            # asks GUIDED again, not arming
    assert step.ask_guided and not step.ask_arm
    assert a.observe(True, True, "GUIDED", 3.0).state is State.ACTIVE    # ENGAGING -> ACTIVE


@pytest.mark.parametrize("armed,mode,why", [(True, "HOLD", "HOLD"), (True, "MANUAL", "MANUAL"),
                                            (False, "GUIDED", "disarmed")])
def test_an_operator_takeover_and_the_return_to_guided(armed, mode, why):
    a = Authority(arm=True)
    a.observe(True, True, "GUIDED", 0.0)
    step = a.observe(armed, mode == "GUIDED", mode, 1.0)  # ACTIVE -> OPERATOR
    assert step.state is State.OPERATOR and not step.steering and why in step.say
    for t in range(2, 100):                               # it stands by: no setpoints, no commands
        step = a.observe(armed, mode == "GUIDED", mode, float(t))
        assert step.state is State.OPERATOR and not (step.steering or step.ask_arm or step.ask_guided or step.say)
    step = a.observe(True, True, "GUIDED", 100.0)         # OPERATOR -> ACTIVE
    assert step.steering and "resuming" in step.say


def test_finished_is_final():
    a = Authority(arm=True)
    a.observe(True, True, "GUIDED", 0.0)
    assert a.finish().state is State.FINISHED             # ACTIVE -> FINISHED
    step = a.observe(True, False, "HOLD", 1.0)            # our own HOLD is no takeover
    assert step.state is State.FINISHED and not step.say
    assert not a.observe(True, True, "GUIDED", 2.0).steering


# --- the daemon against an autopilot that obeys it, and an operator --------------------------
class Boat:
    """A fake autopilot: obeys the daemon's arm and mode commands; the operator can override."""

    def __init__(self, armed=False, mode=MODE_HOLD):
        self.armed, self.mode = armed, mode

    def apply(self, msg):
        if msg.get_type() != "COMMAND_LONG":
            return
        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = msg.param1 == 1
        elif msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            self.mode = int(msg.param2)


def sail(d, boat, t0, seconds, out):
    t = t0
    for _ in range(int(round(seconds / 0.2))):
        t += 0.2
        if abs(t - round(t)) < 1e-6:
            d.on_message(heartbeat(armed=boat.armed, mode=boat.mode), 0, t)
        d.on_message(position(t, 0.0, 0.0, 0.0, 2.0), 0, t)
        for _, msg in d.tick(t):
            boat.apply(msg)
            out.append((t, msg))
    return t


def kinds(out, kind, since=-1.0):
    return [m for t, m in out if t > since and m.get_type() == kind]


def said(out, since=-1.0):
    return [m.text for m in kinds(out, "STATUSTEXT", since)]


@pytest.mark.parametrize("takeover", ["HOLD", "MANUAL", "disarm"])
def test_daemon_with_arm_obeys_an_operator_and_resumes_on_guided(takeover):
    d = GuidanceDaemon(DaemonConfig(arm=True, open_water=True), mission=MissionSpec(ORIGIN, (FRAME.enu2geodetic(0.0, 2000.0),), 2.0))
    boat, out = Boat(), []
    t = sail(d, boat, 0.0, 5.0, out)
    assert boat.armed and boat.mode == MODE_GUIDED and kinds(out, "SET_POSITION_TARGET_GLOBAL_INT")
    if takeover == "disarm":
        boat.armed = False
    else:
        boat.mode = MODE_HOLD if takeover == "HOLD" else MODE_MANUAL
    t_over = t
    t = sail(d, boat, t, 31.0, out)
    # nothing for 30 s after the first heartbeat that shows it: no setpoint, no command
    after = t_over + 1.0
    assert not kinds(out, "SET_POSITION_TARGET_GLOBAL_INT", after)
    assert not kinds(out, "COMMAND_LONG", t_over)
    if takeover == "disarm":      # not re-armed, not even after "disarm force"
        assert not boat.armed
    else:                         # not put back in GUIDED
        assert boat.mode != MODE_GUIDED
    assert any("operator has the boat" in s for s in said(out, t_over)), said(out, t_over)
    # the operator selects GUIDED (and arms, after a disarm): the mission resumes
    boat.armed, boat.mode = True, MODE_GUIDED
    t_back = t
    sail(d, boat, t, 5.0, out)
    assert kinds(out, "SET_POSITION_TARGET_GLOBAL_INT", t_back)
    assert any("resuming" in s for s in said(out, t_back))
    assert d.authority.state is State.ACTIVE
