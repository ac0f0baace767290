"""The imperfect world: what lies between the sea and what the planner is told.

* ``spec``: the scenario's ``[sea]`` table (``SeaSpec``) -- the AIS channel's noise, loss and
  latency, the own GNSS, the hull that differs from its model, a current and leeway;
* ``ais_channel``: when each vessel reports (ITU-R M.1371-5's Class A and B intervals) and
  what a report says (noise, loss, latency, its own time stamp);
* ``sea_world``: one run's sea -- every guided vessel's own ``Tracker`` fed by the channel (the
  planner sees targets only through it, as in the daemon), her GNSS fixes, her real hull.

Pure: a seeded ``numpy.random.Generator`` is the only source of chance, the simulator's
clock the only time.
"""
