"""Voyage cost, Eq. (15): cost = alpha * cost_price + beta * cost_time.

The paper names the two parts (economic cost: distance sailed and heading
changes; time cost) but not their units. Here:

* ``cost_price_m`` = path length in metres + ``turn_cost_m_per_deg`` (default
  0.01 m per degree: a 90 deg alteration costs as much as 0.9 m of sailing, the
  rudder drag of a small USV) times the sum of absolute course changes;
* ``cost_time_s`` = time to the goal in seconds (the whole run if not reached);
* alpha = beta = 1 (Table 2), so the total adds metres and seconds as the paper does.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CostWeights:
    alpha: float = 1.0
    beta: float = 1.0
    turn_cost_m_per_deg: float = 0.01


def voyage_cost(path_length_m: float, total_turn_deg: float, time_s: float, weights: CostWeights = CostWeights()) -> dict:
    price = path_length_m + weights.turn_cost_m_per_deg * total_turn_deg
    # Eq. (15): cost = alpha cost_price + beta cost_time
    total = weights.alpha * price + weights.beta * time_s
    return {"total": total, "price_m": price, "time_s": time_s, "turn_deg": total_turn_deg}
