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


@pytest.mark.parametrize("before", ["active", "operator"])
def test_after_an_autopilot_reboot_it_never_asks_again_even_with_arm(before):
    """Issue 31: --arm arms once, at start. After a reboot (real, or one a spoofer made look
    like one) the daemon waits for the operator, whatever it did before."""
    a = Authority(arm=True)
    a.observe(True, True, "GUIDED", 0.0)
    if before == "operator":
        a.observe(True, False, "HOLD", 1.0)
    step = a.rebooted()
    assert step.state is State.WAITING and "waiting for the operator" in step.say
    for t in range(2, 100):                 # back disarmed in HOLD: nothing asked, nothing said
        step = a.observe(False, False, "HOLD", float(t))
        assert step.state is State.WAITING and not (step.ask_arm or step.ask_guided or step.say or step.steering)
    step = a.observe(True, True, "GUIDED", 100.0)   # the operator arms and selects GUIDED
    assert step.steering and "GUIDED" in step.say


@pytest.mark.parametrize("armed,mode,why", [(False, "MANUAL", "MANUAL"), (True, "HOLD", "disarmed")])
def test_an_operator_who_takes_the_boat_while_it_engages_is_obeyed_at_once(armed, mode, why):
    """While the daemon asks to arm and select GUIDED, the operator selects another mode, or
    disarms the boat after it had armed: it stops asking at once and stands by."""
    a = Authority(arm=True)
    assert a.observe(False, False, "HOLD", 0.0).ask_guided
    if why == "disarmed":
        assert a.observe(True, False, "HOLD", 0.5).state is State.ENGAGING     # it armed
        step = a.observe(False, False, "HOLD", 1.0)                            # and the operator disarmed
    else:
        step = a.observe(armed, False, mode, 1.0)
    assert step.state is State.OPERATOR and why in step.say and not (step.ask_arm or step.ask_guided)
    for t in range(2, 60):
        step = a.observe(armed if why != "disarmed" else False, False, mode, float(t))
        assert not (step.ask_arm or step.ask_guided or step.steering)
    assert a.observe(True, True, "GUIDED", 60.0).steering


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


# --- issue 31: time stamps that run ahead are not a reboot, and never re-engage ----------------
def _spoofed_ahead(d, boat, t0, seconds, out, ahead_s, walk_m, burst=1):
    """``sail``, with a spoofer's fixes once a second beside the autopilot's five: ``burst`` of
    them 10 ms apart, stamped ``ahead_s`` ahead of the autopilot's time, ``walk_m`` further
    north each (0: her true position)."""
    t, k = t0, 0
    for _ in range(int(round(seconds / 0.2))):
        t += 0.2
        if abs(t - round(t)) < 1e-6:
            d.on_message(heartbeat(armed=boat.armed, mode=boat.mode), 0, t)
            for j in range(burst):
                k += 1
                d.on_message(position(t + ahead_s + 0.01 * j, 0.0, walk_m * k, 0.0, 2.0), 0, t + 0.05 + 0.01 * j)
        d.on_message(position(t, 0.0, 0.0, 0.0, 2.0), 0, t)
        for _, msg in d.tick(t + 0.1):
            boat.apply(msg)
            out.append((t, msg))
    return t


def _refused_or_undone(d) -> int:
    return d.counters["time_boot_ms:implausible-jump"] + d.counters["time_boot_ms:pulled-ahead"]


@pytest.mark.parametrize("walk_m,burst", [(0.0, 1), (10.0, 1), (0.0, 3), (10.0, 3)])
def test_fixes_stamped_ahead_in_hold_are_no_reboot_and_the_operators_hold_stands(walk_m, burst):
    """Issue 31: the boat in HOLD (the operator's), 25 fixes stamped 5 s ahead at her true
    position made 18 false reboots and the daemon (--arm) sent DO_SET_MODE GUIDED 4 times.
    Now: not one reboot, not one command, not one setpoint, and the boat stays in HOLD. One
    such fix a second is refused and counted; a burst of three that agree is believed for a
    moment, and undone by the genuine frames that follow (counted as pulled ahead). With
    fixes that walk 10 m a frame as well."""
    d = GuidanceDaemon(DaemonConfig(arm=True, open_water=True), mission=MissionSpec(ORIGIN, (FRAME.enu2geodetic(0.0, 2000.0),), 2.0))
    boat, out = Boat(), []
    t = sail(d, boat, 0.0, 5.0, out)
    assert boat.mode == MODE_GUIDED
    boat.mode = MODE_HOLD                                   # the operator takes her
    t = sail(d, boat, t, 3.0, out)
    assert d.authority.state is State.OPERATOR
    t_attack = t
    t = _spoofed_ahead(d, boat, t, 30.0, out, 5.0, walk_m, burst)
    t = sail(d, boat, t, 1.0, out)                          # the genuine frames after the last
    assert d.counters["autopilot-reboot"] == 0
    if burst == 1:
        assert d.counters["time_boot_ms:implausible-jump"] == 30 and d.counters["time_boot_ms:pulled-ahead"] == 0
    else:    # two refused, the third believed, undone by the genuine ones
        assert d.counters["time_boot_ms:implausible-jump"] == 60 and d.counters["time_boot_ms:pulled-ahead"] == 30
    assert not kinds(out, "COMMAND_LONG", t_attack) and not kinds(out, "SET_POSITION_TARGET_GLOBAL_INT", t_attack)
    assert boat.mode == MODE_HOLD and d.authority.state is State.OPERATOR
    assert not [s for s in said(out, t_attack) if "restarted" in s]


@pytest.mark.parametrize("burst", [1, 3])
def test_fixes_stamped_ahead_while_sailing_do_not_stop_or_restart_her(burst):
    """The same spoof while she sails her mission in GUIDED: no reboot, no failsafe stop, and a
    setpoint every period from her true fixes (those stamped ahead and believed a moment are
    withdrawn)."""
    d = GuidanceDaemon(DaemonConfig(arm=True, open_water=True), mission=MissionSpec(ORIGIN, (FRAME.enu2geodetic(0.0, 2000.0),), 2.0))
    boat, out = Boat(), []
    t = sail(d, boat, 0.0, 5.0, out)
    t_attack = t
    t = _spoofed_ahead(d, boat, t, 30.0, out, 5.0, 0.0, burst)
    t = sail(d, boat, t, 1.0, out)
    assert d.counters["autopilot-reboot"] == 0 and _refused_or_undone(d) == 30 * burst
    assert boat.mode == MODE_GUIDED and d.authority.state is State.ACTIVE
    sps = kinds(out, "SET_POSITION_TARGET_GLOBAL_INT", t_attack)
    assert len(sps) >= 0.9 * 31.0 * d.config.rate_hz
    assert not [s for s in said(out, t_attack) if "failsafe" in s or "restarted" in s], said(out, t_attack)
    assert d.own.fix.time_boot_ms <= int(round(t * 1000)) + 1     # her true fix, not one stamped ahead


def test_a_mode_flapping_every_second_is_said_a_few_times_a_minute_not_every_time(caplog):
    """Issue 31: MANUAL <-> GUIDED every second gave 50 STATUSTEXTs a minute. Each kind goes out
    three times at once, then once per 10 s, saying how many were held back; the log has all."""
    import logging

    from usv_guidance.daemon.outbox import BURST, REFILL_S

    d = GuidanceDaemon(DaemonConfig(arm=True, open_water=True), mission=MissionSpec(ORIGIN, (FRAME.enu2geodetic(0.0, 2000.0),), 2.0))
    boat, out = Boat(), []
    t = sail(d, boat, 0.0, 5.0, out)
    t0 = t
    with caplog.at_level(logging.INFO, logger="usv_guidance.daemon"):
        for k in range(60):                 # the operator's switch flaps for a minute
            boat.mode = MODE_MANUAL if k % 2 == 0 else MODE_GUIDED
            t = sail(d, boat, t, 1.0, out)
    sent = said(out, t0)
    taken = [x for x in sent if x.startswith("operator has the boat")]
    back = [x for x in sent if x.startswith("GUIDED again")]
    limit = BURST + 60.0 / REFILL_S + 1
    assert 3 <= len(taken) <= limit and 3 <= len(back) <= limit, sent
    assert any(x.endswith("like it not sent)") for x in d.out.statustexts), list(d.out.statustexts)[-5:]
    logged = [r.getMessage() for r in caplog.records if r.getMessage().startswith("operator has the boat")]
    assert len(logged) == 30                # every one in the log
    assert d.out.suppressed == 60 - len(taken) - len(back)


def test_a_statustext_kind_is_its_words_and_the_vessel_it_names_not_its_measures():
    from usv_guidance.daemon.outbox import text_kind

    a = text_kind("head-on with 257000001: alter to starboard; starboard 35 deg, CPA 62 m")
    assert a == text_kind("head-on with 257000001: alter to starboard; starboard 60 deg, CPA 151.5 m")
    assert a != text_kind("head-on with 257000002: alter to starboard; starboard 35 deg, CPA 62 m")
    assert text_kind("position refused: a jump of 1834 m (10 so far)") == text_kind(
        "position refused: a jump of 9 m (100 so far)")
