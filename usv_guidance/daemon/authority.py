"""Who has the boat: the daemon's authority over the autopilot, a small state machine.

The daemon steers only while the autopilot is armed and in GUIDED *and* nobody has taken
the boat from it since. It never takes the boat back from its skipper: a mode change or a
disarm it did not command means the operator (or the autopilot's own failsafe) has taken
over, and it stands by until GUIDED is selected again.

States::

    WAITING  -- armed & GUIDED --------------------------------------------> ACTIVE
       |  (with --arm, once, at start)
       v
    ENGAGING -- armed & GUIDED --------------------------------------------> ACTIVE
       |  not there after ENGAGE_TIMEOUT_S: "could not arm / select GUIDED"
       +------------------------------------------------------------------> WAITING

    ACTIVE   -- disarmed, or any mode but GUIDED (not commanded by us) ----> OPERATOR
    OPERATOR -- armed & GUIDED again (the operator selects GUIDED) --------> ACTIVE
    ACTIVE   -- mission complete --------------------------------------------> FINISHED

* **WAITING**: no setpoints. Without ``--arm`` the operator arms and selects GUIDED (the
  daemon says once that it waits for that). A daemon
  started while the boat is already armed in GUIDED (a restart mid-mission) goes straight
  to ACTIVE.
* **ENGAGING** (``--arm`` only): the daemon asks to arm and select GUIDED, and asks again every
  ``RETRY_S`` while the autopilot has not got there (a lost packet on a radio link), for at
  most ``ENGAGE_TIMEOUT_S``. That is the only time it ever commands arming or GUIDED: once,
  at start, never again in the daemon's life. An autopilot that arms first and changes mode
  a moment later is still engaging; one whose mode changes to anything but the one it had
  when the daemon began asking and GUIDED (the operator chose HOLD meanwhile), or that
  is disarmed after it had armed, has been taken by its operator: OPERATOR at once, with no
  further ask.
* **ACTIVE**: the daemon sends setpoints. Its own failsafe (no position, no heartbeat: a
  zero-speed setpoint) is a condition inside ACTIVE, not a state: the boat is still the
  daemon's to stop.
* **OPERATOR**: the operator selected another mode (HOLD, MANUAL, RTL, AUTO ...) or disarmed
  (``disarm force`` too), or the autopilot did on its own (a fence breach, a radio
  failsafe). No setpoint and no command is sent; a STATUSTEXT says so once. When the boat
  is armed and in GUIDED again -- the operator selected GUIDED, or re-armed in GUIDED -- the
  daemon resumes the mission where it stands.
* **After an autopilot reboot** (``rebooted``): WAITING, and never ENGAGING again, ``--arm``
  or not -- the daemon engages only when the operator arms and selects GUIDED (issue 31: a
  stream of positions stamped ahead once made the real ones look like a reboot, and a
  daemon that re-engaged on each put a boat its operator held in HOLD back into GUIDED).
* **FINISHED**: the mission is complete. With ``--arm`` the daemon asks HOLD once (its own
  command: not a takeover). While the boat stays in GUIDED it is held with zero-speed
  setpoints; nothing else is sent.

Pure logic: the caller passes each observation with the time (seconds, any monotonic
clock) and gets back what to say and what to ask.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

ENGAGE_TIMEOUT_S = 10.0   # --arm: how long the daemon keeps asking to arm and select GUIDED
RETRY_S = 2.0             # --arm: how often it asks again while engaging


class State(enum.Enum):
    WAITING = "waiting"
    ENGAGING = "engaging"
    ACTIVE = "active"
    OPERATOR = "operator"
    FINISHED = "finished"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Step:
    """What one observation asks of the daemon."""

    state: State
    say: str | None = None           # a STATUSTEXT (changed state), else None
    severity: str = "info"
    ask_arm: bool = False            # send an arm command now
    ask_guided: bool = False         # send a GUIDED mode command now

    @property
    def steering(self) -> bool:
        """Setpoints may be sent."""
        return self.state is State.ACTIVE


class Authority:
    """The daemon's authority over the autopilot (see the module docstring)."""

    def __init__(self, arm: bool, engage_timeout_s: float = ENGAGE_TIMEOUT_S, retry_s: float = RETRY_S) -> None:
        self.arm = arm
        self.engage_timeout_s = engage_timeout_s
        self.retry_s = retry_s
        self.state = State.WAITING
        self._engage_t0: float | None = None
        self._last_ask = -float("inf")
        self._engaged_once = False
        self._waiting_said = False
        self._engage_mode: str | None = None      # the mode when the daemon began asking
        self._engage_armed = False                # armed since it began asking

    def rebooted(self) -> Step:
        """The autopilot restarted (it comes back disarmed, in its initial mode): WAITING, and
        the daemon never asks to arm or select GUIDED again -- the operator does that."""
        self.arm = False
        self._waiting_said = True               # said here, not again on the next heartbeat
        if self.state is not State.FINISHED:
            self.state = State.WAITING
        return Step(self.state, "autopilot restarted: waiting for the operator to arm and select GUIDED",
                    "warning")

    def forbid_arming(self) -> None:
        """The daemon may not arm the boat itself (``water``: it does not know its water);
        the operator still may, and is then obeyed."""
        self.arm = False

    def observe(self, armed: bool, guided: bool, mode_name: str, now_s: float, link_rtt_s: float = 0.0) -> Step:
        """The autopilot's latest state (from its heartbeat) at ``now_s``. ``link_rtt_s``, the
        measured round trip, lengthens the engage timeout by two of it: on a slow link each
        ask and its answer are that late (a 4 s round trip had it give up in 10 s)."""
        ready = armed and guided
        s = self.state
        if s is State.FINISHED:
            return Step(s)
        if s is State.ACTIVE:
            if ready:
                return Step(s)
            self.state = State.OPERATOR
            why = "disarmed" if not armed else mode_name
            return Step(self.state, f"operator has the boat ({why}): standing by", "warning")
        if s is State.OPERATOR:
            if not ready:
                return Step(s)
            self.state = State.ACTIVE
            return Step(self.state, "GUIDED again: resuming the mission", "notice")
        # WAITING or ENGAGING
        if ready:
            self.state = State.ACTIVE
            return Step(self.state, "armed in GUIDED: guidance steering", "notice")
        if s is State.WAITING:
            if not self.arm and not self._waiting_said:   # said once, so the operator knows
                self._waiting_said = True
                return Step(s, "waiting for the operator to arm and select GUIDED")
            if not self.arm or self._engaged_once:
                return Step(s)
            self._engaged_once = True
            self.state = State.ENGAGING
            self._engage_t0 = now_s
            self._engage_mode, self._engage_armed = mode_name, armed
            return self._ask(armed, now_s, "asking the autopilot to arm and select GUIDED")
        # ENGAGING
        if (mode_name not in (self._engage_mode, "GUIDED")) or (self._engage_armed and not armed):
            # not what the daemon asked for: the operator took the boat while it was asking
            self.state = State.OPERATOR
            why = "disarmed" if self._engage_armed and not armed else mode_name
            return Step(self.state, f"operator has the boat ({why}) while the daemon was engaging: standing by",
                        "warning")
        self._engage_armed = self._engage_armed or armed
        allowed_s = self.engage_timeout_s + 2.0 * max(0.0, link_rtt_s)
        if now_s - self._engage_t0 >= allowed_s:
            self.state = State.WAITING
            what = "select GUIDED" if armed else "arm"
            return Step(self.state, f"could not {what} in {allowed_s:.0f} s: waiting for the operator",
                        "warning")
        if now_s - self._last_ask >= self.retry_s:
            return self._ask(armed, now_s, None)
        return Step(s)

    def _ask(self, armed: bool, now_s: float, say: str | None) -> Step:
        self._last_ask = now_s
        return Step(self.state, say, "info", ask_arm=not armed, ask_guided=True)

    def finish(self) -> Step:
        """The mission is complete: with ``--arm``, ask HOLD (our own command)."""
        if self.state is State.FINISHED:
            return Step(self.state)
        self.state = State.FINISHED
        return Step(self.state, "mission complete: holding", "info")
