"""The decision layer: one small module per rule, each an objective over candidate
manoeuvres, and one arbiter that combines them (after MOOS-IvP's behaviours and helm, and
SB-MPC's scenario search). The global LSDA-APF descent is the ``waypoint`` behaviour's
reference; ``planners.lsda_apf`` hands the arbiter a ``Situation`` whenever an encounter
is open."""
