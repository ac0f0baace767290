"""``usv-guidance ais``: what an NMEA recording or a live source holds -- AIS vessels and a
radar's ARPA targets, one entry per vessel, seen by AIS, radar or both (``fusion``)."""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import Counter
from pathlib import Path

from usv_guidance.errors import UsvGuidanceError
from usv_guidance.wording import counted


def cmd_ais(args: argparse.Namespace) -> int:
    from usv_guidance.ais import AisPosition, AisStatic
    from usv_guidance.daemon.ais_sources import open_ais_source, parse_ais_source
    from usv_guidance.daemon.traffic import TrafficPicture

    # the daemon's own picture (AIS and radar tracks, one target for a vessel seen by both), with
    # the own ship from the NMEA's GNSS sentences and a frame centred on the first position heard
    picture = TrafficPicture(math.inf, Counter(), own_from_nmea=True)
    vessels: dict[int, dict] = {}
    src = args.source
    t0 = time.monotonic()
    if "://" not in src or src.startswith("file://"):
        path = Path(src[len("file://"):] if src.startswith("file://") else src)
        try:
            lines = path.read_bytes().splitlines()
        except FileNotFoundError:
            raise UsvGuidanceError("file not found", source=str(path)) from None
        except OSError as exc:
            raise UsvGuidanceError(f"cannot read: {exc.strerror or exc}", source=str(path)) from exc
        feed = list(zip(lines, nmea_line_times_s(lines)))
        picture.utc_minus_local_s = 0.0        # the file's times are seconds of the UTC day
    else:
        source = open_ais_source(parse_ais_source(src))
        feed = []
        end = t0 + args.seconds
        # a radar's sentence times, on this machine's clock: UTC now, less the time since t0
        picture.utc_minus_local_s = time.time() - (time.monotonic() - t0)
        while time.monotonic() < end:
            now = time.monotonic()
            feed.extend((line, now - t0) for line in source.poll(now))
            time.sleep(0.02)
        source.close()
    t_end = max((t for _, t in feed), default=0.0)
    for line, t in feed:
        for r in picture.on_nmea(line, t):
            if not isinstance(r, (AisPosition, AisStatic)):
                continue
            v = vessels.setdefault(r.mmsi, {"mmsi": r.mmsi, "name": None, "lat": None, "lon": None, "cog_deg": None,
                                            "sog_mps": None, "length_m": None, "beam_m": None, "age_s": None,
                                            "positions": 0, "sources": ["ais"]})
            if isinstance(r, AisPosition):
                v.update(lat=r.lat_deg, lon=r.lon_deg, cog_deg=r.cog_deg, sog_mps=r.sog_mps, _t=t)
                v["positions"] += 1
            elif isinstance(r, AisStatic):
                v.update({k: val for k, val in (("name", r.name), ("length_m", r.length_m), ("beam_m", r.beam_m))
                          if val is not None})
    picture.ais.flush()
    for v in vessels.values():
        if "_t" in v:
            v["age_s"] = round(t_end - v.pop("_t"), 1)
    listing = sorted(vessels.values(), key=lambda v: v["mmsi"])
    listing += _radar_listing(picture, vessels, t_end)
    radar = {"decoded": dict(picture.radar.counts), "dropped": dict(picture.radar.dropped)}
    if args.json:
        print(json.dumps({"vessels": listing, "decoded": dict(picture.ais.counts), "dropped": dict(picture.ais.dropped),
                          "radar": radar}, indent=1))
        return 0
    print(f"{counted(len(listing), 'vessel')} from {src}")
    print(f"  {'MMSI':>9}  {'name':<20} {'lat':>10} {'lon':>11} {'COG':>5} {'SOG m/s':>7} {'age s':>6}  {'seen by':<9}  size")
    for v in listing:
        fmt = (lambda x, f: f.format(x) if x is not None else "-")
        size = f"{v['length_m']:.0f} x {v['beam_m']:.0f} m" if v["length_m"] and v["beam_m"] else "-"
        print(f"  {fmt(v['mmsi'], '{}'):>9}  {(v['name'] or '-'):<20} {fmt(v['lat'], '{:.5f}'):>10} "
              f"{fmt(v['lon'], '{:.5f}'):>11} {fmt(v['cog_deg'], '{:.0f}'):>5} {fmt(v['sog_mps'], '{:.1f}'):>7} "
              f"{fmt(v['age_s'], '{:.0f}'):>6}  {'+'.join(v['sources']):<9}  {size}")
    print(f"decoded: {dict(picture.ais.counts)}")
    print(f"dropped: {dict(picture.ais.dropped) or 'none'}")
    if radar["decoded"] or radar["dropped"]:
        print(f"radar and GNSS sentences: decoded {radar['decoded'] or 'none'}, dropped {radar['dropped'] or 'none'}")
    return 0


def _radar_listing(picture, vessels: dict[int, dict], t_end_s: float) -> list[dict]:
    """The radar's targets: a paired one marks its AIS vessel as seen by both (and names its
    radar target), one without a partner is listed on its own, with no MMSI."""
    from usv_guidance.fusion import RADAR

    def number_of(rid: str) -> int:       # "radar:3", or "radar:3/2" (a second place for target 3: tracking)
        return int(rid[len(RADAR):].split("/")[0])

    fusion = picture.fusion
    fusion.traffic(t_end_s)          # pairs whose tracks ended are undone (the listing keeps every track)
    out = []
    for rid, track in sorted(fusion.radar.tracks.items(), key=lambda kv: (number_of(kv[0]), kv[0])):
        number = number_of(rid)
        aid = fusion.pairs.get(rid)
        vessel = vessels.get(fusion.ais.tracks[aid].mmsi) if aid in fusion.ais.tracks else None
        if vessel is not None:
            vessel["sources"] = ["ais", "radar"]
            vessel["radar_target"] = number
            continue
        e, n, _, _, cog, sog = track.state
        lat, lon = picture.frame.enu2geodetic(e, n)
        out.append({"mmsi": None, "name": picture.radar_names.get(number), "lat": lat, "lon": lon,
                    "cog_deg": round(cog, 1), "sog_mps": round(sog, 2), "length_m": None, "beam_m": None,
                    "age_s": round(t_end_s - track.last_report_s, 1), "positions": track.updates, "sources": ["radar"],
                    "radar_target": number})
    return out


def nmea_line_times_s(lines: list[bytes]) -> list[float]:
    """When each line of an NMEA recording was made, in seconds of the UTC day: its NMEA 4.0 tag
    block's ``c:`` time, else its own UTC field (TTM, TLL, RMC, GGA, GLL), else the line
    before's. Lines before the first time take the first; a time that falls back by more than
    12 h is the next day."""
    import pynmea2

    from usv_guidance.daemon.ais_sources import TAG_TIME
    from usv_guidance.radar import utc_s_of_day

    raw: list[float | None] = []
    for line in lines:
        m = TAG_TIME.match(line.strip())
        t = None
        if m:
            t = float(m.group(1)) % 86400.0
        else:
            text = line.decode("ascii", "replace").strip()
            if "$" in text:
                try:
                    t = utc_s_of_day(getattr(pynmea2.parse(text[text.index("$"):]), "timestamp", None))
                except Exception:      # pynmea2 raises many kinds; a line without a time keeps the last one
                    t = None
        raw.append(t)
    first = next((t for t in raw if t is not None), 0.0)
    out, last, day = [], first, 0.0
    for t in raw:
        if t is not None:
            if t + day < last - 43200.0:
                day += 86400.0
            last = t + day
        out.append(last)
    return out
