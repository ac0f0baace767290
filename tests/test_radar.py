"""Radar (ARPA) targets: TTM/TLL decoded to SI, placed from the own ship at the sentence's time,
tracked without an MMSI, and fused with AIS into one target per vessel (radar, fusion)."""

from __future__ import annotations

import json
import math

import pytest

from usv_guidance.cli import main
from usv_guidance.daemon.ais_sources import parse_ais_source
from usv_guidance.daemon.traffic import TrafficPicture
from usv_guidance.fusion import CONFIRM_REPORTS, SensorFusion
from usv_guidance.geo import LocalFrame
from usv_guidance.link.endpoints import LinkError
from usv_guidance.radar import (OwnPosition, RadarContact, RadarDecoder, RadarParams, encode_rmc, encode_tll,
                                encode_ttm)
from usv_guidance.tracking import Report, TrackerParams
from usv_guidance.units import KNOT_MPS, NM_M

FRAME = LocalFrame(59.88, 10.68)


def _checksum(body: str) -> str:
    x = 0
    for ch in body:
        x ^= ord(ch)
    return f"${body}*{x:02X}"


def test_ttm_is_decoded_to_metres_and_metres_per_second_in_each_distance_unit():
    d = RadarDecoder()
    for unit, metres in (("N", NM_M), ("K", 1000.0), ("S", 1609.344)):
        line = _checksum(f"RATTM,07,1.500,123.4,T,12.0,301.0,T,0.2,3.5,{unit},KAYAK,T,,101530.25,A")
        (c,) = d.feed(line)
        assert c.target == 7 and c.sentence == "TTM" and c.status == "T" and c.name == "KAYAK"
        assert c.range_m == pytest.approx(1.5 * metres) and c.bearing_deg == pytest.approx(123.4)
        assert c.speed_mps == pytest.approx(12.0 * metres / 3600.0) and c.course_deg == pytest.approx(301.0)
        assert c.cpa_m == pytest.approx(0.2 * metres) and c.tcpa_s == pytest.approx(210.0)
        assert c.utc_s == pytest.approx(10 * 3600 + 15 * 60 + 30.25)
    assert d.counts["TTM"] == 3 and not d.dropped


def test_what_cannot_be_used_is_dropped_and_counted_by_reason():
    d = RadarDecoder()
    good = encode_ttm(3, 1000.0, 45.0, 4.0, 225.0, 45015.5)
    lines = [good[:-2] + ("00" if good[-2:] != "00" else "11"),       # bad checksum
             good.split("*")[0],                                       # none
             _checksum("RATTM,03,,045.0,T,8.0,225.0,T,,,N,,T,,,"),      # no range
             _checksum("RATTM,03,1.0,045.0,T,8.0,225.0,T,,,X,,T,,,"),   # unknown unit
             _checksum("RATTM,03,1.0,045.0,T,8.0,225.0,T,,,N,,Z,,,"),   # unknown status
             _checksum("RATLL,04,,N,,E,,,T,"),                          # no position
             _checksum("IIMWV,271.0,R,000.2,N,A"),                      # wind: not ours
             "!AIVDM,1,1,,A,13HOI:0P0000VOHLCnHQKwvL05Ip,0*23", "garbage"]
    for line in lines:
        assert d.feed(line) == []
    assert d.dropped == {"bad-checksum": 1, "no-checksum": 1, "TTM:no-range-or-bearing": 1, "TTM:unknown-unit": 1,
                         "TTM:unknown-status": 1, "TLL:no-position": 1, "sentence-MWV": 1, "not-nmea": 2}
    assert d.feed("\\s:radar,c:1766660000*5C\\" + good)[0].target == 3      # an NMEA 4.0 tag block before it


def test_tll_and_the_own_ship_s_gnss_sentences_give_signed_degrees():
    d = RadarDecoder()
    (tll,) = d.feed(encode_tll(12, -33.5125, -70.25, 3600.0, name="BUOY"))
    assert (tll.lat_deg, tll.lon_deg, tll.name, tll.utc_s) == (pytest.approx(-33.5125), pytest.approx(-70.25), "BUOY", 3600.0)
    (own,) = d.feed(encode_rmc(59.88, 10.68, 3.0, 90.0, 45015.5))
    assert isinstance(own, OwnPosition) and own.sentence == "RMC"
    assert (own.lat_deg, own.lon_deg, own.cog_deg) == (pytest.approx(59.88), pytest.approx(10.68), 90.0)
    assert own.sog_mps == pytest.approx(3.0, abs=0.05 * KNOT_MPS)
    assert d.feed(_checksum("GPRMC,123015.50,V,5952.8000,N,01040.8000,E,5.8,90.0,251226,,,N")) == []
    assert d.dropped["RMC:no-fix"] == 1


def test_encoded_sentences_decode_to_what_was_encoded():
    d = RadarDecoder()
    (c,) = d.feed(encode_ttm(42, 2345.6, 359.95, 5.5, 0.04, 86399.5, status="Q", name="X"))
    assert c.range_m == pytest.approx(2345.6, abs=0.5 * 0.001 * NM_M)          # to 0.001 NM
    assert abs((c.bearing_deg - 359.95 + 180.0) % 360.0 - 180.0) <= 0.05 + 1e-9     # to 0.1 deg, 360 as 0
    assert c.speed_mps == pytest.approx(5.5, abs=0.03) and c.status == "Q" and c.utc_s == pytest.approx(86399.5)


def _picture() -> TrafficPicture:
    from collections import Counter

    p = TrafficPicture(216.0, Counter(), safe_distance_m=50.0)
    p.set_frame(FRAME)
    return p


def test_a_ttm_is_placed_from_where_the_own_ship_was_at_its_own_time():
    """The own ship sails north at 5 m/s; a TTM measured 4 s before it is heard puts the target
    where range and bearing say from where she was then, 20 m further south than from now."""
    p = _picture()
    p.set_utc(1_766_620_000.0, 0.0)                         # UTC at our clock's 0
    utc0 = 1_766_620_000.0 % 86400.0
    for k in range(11):
        p.on_own(float(k), 0.0, 5.0 * k, 0.0, 0.0, 5.0)
    p.on_nmea(encode_ttm(5, 500.0, 90.0, 0.0, 0.0, utc0 + 6.0), 10.0)    # measured at 6 s, heard at 10 s
    (t,) = list(p.targets(10.0))
    assert t.target_id == "radar:5" and t.mmsi is None
    assert t.east_m == pytest.approx(500.0, abs=1.0) and t.north_m == pytest.approx(30.0, abs=1.0)
    # a radar clock that disagrees with the autopilot's is not believed: heard is measured
    p.on_nmea(encode_ttm(6, 500.0, 270.0, 0.0, 0.0, utc0 + 5000.0), 10.0)
    assert p.counters["radar:time-disagrees"] == 1
    six = next(t for t in p.targets(10.0) if t.target_id == "radar:6")
    assert six.north_m == pytest.approx(50.0, abs=1.0)
    # no own position near its time: not placed
    p.on_nmea(encode_ttm(7, 500.0, 0.0, 0.0, 0.0, None), 100.0)
    assert p.counters["radar:no-own-position"] == 1


def test_relative_bearing_and_relative_motion_are_made_true_with_the_own_heading_and_velocity():
    p = _picture()
    for k in range(3):
        p.on_own(float(k), 0.0, 4.0 * k, 90.0, 0.0, 4.0)     # heading east, sailing north (a current)
    # 1 NM on the starboard beam (relative 90 deg of heading 90: true 180), moving 4 m/s south relative
    body = f"RATTM,01,1.000,90.0,R,{4.0 / KNOT_MPS:.2f},180.0,R,,,N,,T,,,"
    p.on_nmea(_checksum(body), 2.0)
    (t,) = list(p.targets(2.0))
    assert t.east_m == pytest.approx(0.0, abs=1.0) and t.north_m == pytest.approx(8.0 - NM_M, abs=1.0)
    assert t.sog_mps == pytest.approx(0.0, abs=0.05)        # relative south 4 + own north 4: she lies still


def test_an_acquiring_target_gives_its_position_and_a_lost_one_nothing():
    p = _picture()
    for k in range(3):
        p.on_own(float(k), 0.0, 0.0, 0.0)
    p.on_nmea(encode_ttm(9, 800.0, 0.0, 6.0, 180.0, None, status="Q"), 1.0)
    (t,) = list(p.targets(1.0))
    assert t.north_m == pytest.approx(800.0, abs=1.0) and t.sog_mps == 0.0      # its course and speed not taken
    p.on_nmea(encode_ttm(9, 700.0, 0.0, 6.0, 180.0, None, status="L"), 2.0)
    assert p.counters["radar:lost"] == 1 and p.fusion.radar.tracks["radar:9"].updates == 1


def _ais(fusion: SensorFusion, t: float, e: float, n: float, cog: float = 180.0, sog: float = 4.0,
         mmsi: int = 257000001) -> None:
    fusion.on_ais(Report(str(mmsi), t, e, n, cog, sog, mmsi, 40.0, 10.0))


def _radar(fusion: SensorFusion, target: int, t: float, e: float, n: float, cog: float = 180.0, sog: float = 4.0):
    rng = math.hypot(e, n)
    brg = math.degrees(math.atan2(e, n)) % 360.0
    return fusion.on_radar(RadarContact(target, "TTM", "T", None, rng, brg, True, sog, cog, True), t, FRAME)


def _fusion_with_own() -> SensorFusion:
    f = SensorFusion(TrackerParams(max_uncertainty_m=50.0))
    for k in range(0, 121):
        f.note_own(float(k), 0.0, 0.0, 0.0)
    return f


def test_a_vessel_seen_by_ais_and_radar_becomes_one_target_after_three_scans_and_a_kayak_stays_its_own():
    f = _fusion_with_own()
    for k in range(6):
        t = 2.5 * k
        if k % 4 == 0:
            _ais(f, t, 10.0, 1000.0 - 4.0 * t)
        _radar(f, 1, t, 25.0, 1000.0 - 4.0 * t)                 # the ferry, 15 m from her AIS position
        _radar(f, 2, t, -300.0, 600.0, 90.0, 1.0)               # a kayak without AIS
        ids = {x.target_id for x in f.traffic(t)}
        if k + 1 < CONFIRM_REPORTS:
            assert ids == {"257000001", "radar:1", "radar:2"}, k
        else:
            assert ids == {"257000001", "radar:2"}, k
    assert f.sources("257000001") == ("ais", "radar") and f.sources("radar:2") == ("radar",)
    kayak = next(x for x in f.traffic(12.5) if x.target_id == "radar:2")
    assert kayak.mmsi is None and kayak.sog_mps == pytest.approx(1.0, abs=0.1)


def test_two_vessels_close_together_are_not_merged_when_their_motion_differs():
    """A ferry heading south and a boat without AIS crossing her bow eastward, 33-62 m apart:
    close enough for the position gate, but not moving as one vessel."""
    f = _fusion_with_own()
    for k in range(4):
        t = 2.5 * k
        _ais(f, t, 0.0, 1000.0 - 4.0 * t)
        _radar(f, 1, t, -15.0 + 4.0 * t, 1030.0, 90.0, 4.0)
    assert len(f.traffic(7.5)) == 2 and f.pairs == {}


def test_a_pair_parts_when_the_ais_position_leaves_the_radar_s_and_each_is_avoided_again():
    """A spoofer's AIS, or a target swap: the radar keeps seeing her where she is, the AIS says
    she is drifting east of where the radar sees her, 30 m more each report. Once three reports
    in a row fall out of the gate the two are two targets again; and an AIS track that has
    heard nothing new is never the reason to part (test below)."""
    f = _fusion_with_own()
    for k in range(4):
        _ais(f, 2.5 * k, 0.0, 1000.0 - 10.0 * k)
        _radar(f, 1, 2.5 * k, 0.0, 1000.0 - 10.0 * k)
    assert f.pairs == {"radar:1": "257000001"}
    k = 4
    while f.pairs and k < 20:
        _ais(f, 2.5 * k, 30.0 * (k - 3), 1000.0 - 10.0 * k)
        _radar(f, 1, 2.5 * k, 0.0, 1000.0 - 10.0 * k)
        k += 1
    assert f.pairs == {} and f.stats["separated"] == 1
    apart_m = math.hypot(*(f.ais.tracks["257000001"].state[i] - f.radar.tracks["radar:1"].state[i] for i in (0, 1)))
    assert apart_m > 100.0                              # parted only once well out of the gate
    assert {x.target_id for x in f.traffic(2.5 * k)} == {"257000001", "radar:1"}


def test_the_track_that_knows_better_where_she_is_now_gives_the_fused_position():
    """Her AIS report is 60 s old (a Class B boat overdue); the radar saw her 1 s ago: the
    radar's position is hers, her hull is the AIS's."""
    f = _fusion_with_own()
    for k in range(4):
        _ais(f, 2.5 * k, 0.0, 800.0 - 10.0 * k, 180.0, 4.0)
        _radar(f, 1, 2.5 * k, 0.0, 800.0 - 10.0 * k, 180.0, 4.0)
    assert f.pairs
    # the AIS falls silent; she slows to 2 m/s, which the radar sees
    t = 7.5
    for k in range(1, 25):
        t = 7.5 + 2.5 * k
        _radar(f, 1, t, 0.0, 770.0 - 2.0 * (t - 7.5), 180.0, 2.0)
    (x,) = list(f.traffic(t))
    assert x.target_id == "257000001" and x.mmsi == 257000001
    assert x.north_m == pytest.approx(770.0 - 2.0 * (t - 7.5), abs=15.0)
    assert x.sog_mps == pytest.approx(2.0, abs=0.3)
    assert x.radius_m >= 20.0                    # half her 40 m hull is kept


def test_radar_tracks_are_given_up_after_the_radar_timeout():
    f = _fusion_with_own()
    _radar(f, 1, 0.0, 0.0, 500.0, 0.0, 0.0)
    assert len(f.traffic(29.0)) == 1 and len(f.traffic(31.0)) == 0


def test_the_radar_s_accuracy_grows_with_range_as_imo_allows():
    p = RadarParams()
    assert p.position_sigma_m(100.0) == 25.0                    # the 50 m floor, halved
    assert p.position_sigma_m(10_000.0) == pytest.approx(10_000.0 * math.radians(1.0))   # 1 deg of bearing


def test_a_radar_source_error_names_the_radar_flag():
    with pytest.raises(LinkError, match="--radar"):
        parse_ais_source("udp://0.0.0.0:99999", "--radar")
    assert parse_ais_source("serial:///dev/ttyUSB1?baud=4800", "--radar").baud == 4800


def test_ais_json_lists_a_fused_vessel_and_a_radar_only_one(tmp_path, capsys):
    """A recording of an AIS receiver, a radar and the own ship's GNSS: the ferry is seen by both
    and listed once, with both sources; the kayak is seen by the radar alone, without an MMSI."""
    from pyais import encode_dict

    lines = []
    lat0, lon0 = 59.88, 10.68
    for k in range(12):
        utc = 36000.0 + 2.5 * k
        lines.append(encode_rmc(lat0, lon0, 0.0, 0.0, utc))
        ferry_n = 1000.0 - 4.0 * 2.5 * k
        if k % 4 == 0:
            lat, lon = FRAME.enu2geodetic(10.0, ferry_n)
            tag = f"c:{int(1766620800 + utc)}"         # 2026-12-25 00:00 UTC + the time of day
            x = 0
            for ch in tag:
                x ^= ord(ch)
            for s in encode_dict({"type": 1, "mmsi": 257000001, "lat": lat, "lon": lon, "speed": 4.0 / KNOT_MPS,
                                  "course": 180.0}, talker_id="AI", sentence_type="VDM"):
                lines.append(f"\\{tag}*{x:02X}\\{s}")
        lines.append(encode_ttm(1, math.hypot(0.0, ferry_n), 0.0, 4.0, 180.0, utc, name="FERRY"))
        klat, klon = FRAME.enu2geodetic(-300.0, 600.0)
        lines.append(encode_tll(2, klat, klon, utc, name="KAYAK"))
    path = tmp_path / "mixed.nmea"
    path.write_text("\r\n".join(lines) + "\r\n")
    assert main(["ais", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    vessels = data["vessels"]
    assert len(vessels) == 2, vessels
    ferry, kayak = vessels
    assert ferry["mmsi"] == 257000001 and ferry["sources"] == ["ais", "radar"] and ferry["radar_target"] == 1
    assert kayak["mmsi"] is None and kayak["sources"] == ["radar"] and kayak["name"] == "KAYAK"
    assert kayak["lat"] == pytest.approx(klat, abs=1e-4) and kayak["lon"] == pytest.approx(klon, abs=2e-4)
    assert data["radar"]["decoded"] == {"RMC": 12, "TTM": 12, "TLL": 12}
    assert main(["ais", str(path)]) == 0
    out = capsys.readouterr().out
    assert "2 vessels from" in out and "ais+radar" in out and "KAYAK" in out


def test_mangled_radar_sentences_never_raise_and_never_make_a_non_finite_target():
    import random

    rng = random.Random(7)
    p = _picture()
    p.set_utc(1_766_620_000.0, 0.0)
    for k in range(5):
        p.on_own(float(k), 0.0, 0.0, 0.0)
    good = [encode_ttm(3, 1000.0, 45.0, 4.0, 225.0, 1_766_620_002.0 % 86400.0), encode_tll(4, 59.89, 10.69, None),
            _checksum("RATTM,05,1.0,90.0,R,8.0,180.0,R,,,K,,T,,,"), encode_rmc(59.88, 10.68, 3.0, 90.0, 45015.5)]
    for _ in range(3000):
        s = list(rng.choice(good))
        for _ in range(rng.randrange(0, 4)):
            s[rng.randrange(len(s))] = chr(rng.randrange(32, 127))
        text = "".join(s)[: rng.randrange(1, len(s) + 1)]
        if rng.random() < 0.3:          # a valid checksum over the mangled body: the fields themselves are bad
            text = _checksum(text.lstrip("$").split("*")[0])
        p.on_nmea(text, 2.0)
    assert p.counters["radar-handler-error"] == 0
    for t in p.targets(3.0):
        assert all(math.isfinite(v) for v in (t.east_m, t.north_m, t.cog_deg, t.sog_mps, t.radius_m)), t


def test_one_nmea_source_may_carry_ais_and_radar_and_each_goes_to_its_decoder():
    from pyais import encode_dict

    p = _picture()
    for k in range(3):
        p.on_own(float(k), 0.0, 0.0, 0.0)
    lat, lon = FRAME.enu2geodetic(0.0, 500.0)
    (ais,) = encode_dict({"type": 1, "mmsi": 257000001, "lat": lat, "lon": lon, "speed": 5.0, "course": 180.0},
                         talker_id="AI", sentence_type="VDM")
    p.on_nmea(ais, 1.0)
    p.on_nmea(encode_ttm(8, 900.0, 90.0, 1.0, 0.0), 1.0)
    assert p.ais.counts["position"] == 1 and p.radar.counts["TTM"] == 1
    assert {t.target_id for t in p.targets(1.0)} == {"257000001", "radar:8"}


def test_a_radar_target_reported_in_two_places_is_listed_twice_not_a_crash(tmp_path, capsys):
    """A radar's target number jumps 5 km (a target swap, a ghost): the tracker keeps both places
    (``radar:1`` and ``radar:1/2``, both avoided), and ``ais --json`` lists both as target 1."""
    lines = []
    for k in range(4):
        utc = 36000.0 + 2.5 * k
        lines.append(encode_rmc(59.88, 10.68, 0.0, 0.0, utc))
        lines.append(encode_ttm(1, 500.0 if k < 2 else 5500.0, 90.0, 0.0, 0.0, utc))
    path = tmp_path / "jump.nmea"
    path.write_text("\n".join(lines) + "\n")
    assert main(["ais", str(path), "--json"]) == 0
    vessels = json.loads(capsys.readouterr().out)["vessels"]
    assert [v["radar_target"] for v in vessels] == [1, 1] and all(v["mmsi"] is None for v in vessels)
    assert sorted(round(FRAME.geodetic2enu(v["lat"], v["lon"])[0], -2) for v in vessels) == [500.0, 5500.0]
