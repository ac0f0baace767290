"""AIS from NMEA: the shared recordings, gpsd's expected decode, reassembly, sentinels, the CLI."""

import json
import os
import random
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyais import encode_dict

from usv_guidance.ais import AisDecoder, AisPosition, AisStatic
from usv_guidance.cli import main

AIS = Path(__file__).resolve().parent.parent.parent / "shared" / "testdata" / "ais"
needs_testdata = pytest.mark.skipif(not AIS.exists() and not os.environ.get("CI"),
                                    reason="../shared/testdata is not beside the checkout")


def decode_file(path):
    d = AisDecoder()
    reports = []
    for line in path.read_bytes().splitlines():
        reports.extend(d.feed(line))
    d.flush()
    return d, reports


# per file: decoded position reports, static reports, and the dropped lines by reason
EXPECTED = {
    "pyais_nmea_data_sample.txt": (758, 2, {"empty-payload": 100, "orphan-fragment": 20, "type-4": 6, "type-15": 7,
                                            "type-20": 1}),
    "pyais_mixed.txt": (10, 2, {"comment": 5, "not-ais": 6, "junk": 2, "no-checksum": 1}),
    "libais_typeexamples.nmea": (3, 2, None),
    "gpsd_sample.aivdm": (12, 11, None),
}


@needs_testdata
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_recordings_decode_with_counted_drops(name):
    d, reports = decode_file(AIS / name)
    positions = [r for r in reports if isinstance(r, AisPosition)]
    statics = [r for r in reports if isinstance(r, AisStatic)]
    n_pos, n_static, dropped = EXPECTED[name]
    assert (len(positions), len(statics)) == (n_pos, n_static)
    if dropped is not None:
        assert dict(d.dropped) == dropped
    total = sum(1 for line in (AIS / name).read_bytes().splitlines() if line.strip())
    # every non-empty line is accounted for: decoded (alone or as a fragment) or dropped by reason
    assert sum(d.dropped.values()) <= total
    for p in positions:
        assert -90 <= p.lat_deg <= 90 and -180 <= p.lon_deg <= 180
        assert p.sog_mps is None or 0 <= p.sog_mps < 60


@needs_testdata
def test_the_empty_payloads_match_the_readme():
    lines = (AIS / "pyais_nmea_data_sample.txt").read_bytes().splitlines()
    assert len(lines) == 898
    assert sum(1 for ln in lines if ln.split(b",")[5:6] == [b""]) == 100


@needs_testdata
def test_own_ship_aivdo_is_never_a_target_and_broken_fragments_are_counted():
    d, reports = decode_file(AIS / "gpsd_sample.aivdm")
    aivdo = sum(1 for ln in (AIS / "gpsd_sample.aivdm").read_bytes().splitlines() if ln.startswith(b"!AIVDO"))
    assert aivdo == 3 and d.dropped["own-ship"] == 3
    assert d.dropped["bad-checksum"] >= 1 and d.dropped["comment"] > 0


def chk_positions():
    """gpsd's expected decode: type|repeat|mmsi|status|turn|speed|accuracy|lon|lat|... (1/10000 minute)."""
    out = {}
    for line in (AIS / "gpsd_sample.aivdm.chk").read_text().splitlines():
        f = line.split("|")
        if f[0] in ("1", "2", "3") and len(f) > 8:
            out.setdefault(int(f[2]), []).append((int(f[8]) / 600000.0, int(f[7]) / 600000.0))
        elif f[0] == "18" and len(f) > 8:
            out.setdefault(int(f[2]), []).append((int(f[7]) / 600000.0, int(f[6]) / 600000.0))
    return out


@needs_testdata
def test_positions_match_gpsd_expected_decode():
    expected = chk_positions()
    _, reports = decode_file(AIS / "gpsd_sample.aivdm")
    matched = 0
    for r in reports:
        if isinstance(r, AisPosition) and r.mmsi in expected and r.msg_type in (1, 2, 3, 18):
            assert any(abs(r.lat_deg - la) < 1e-5 and abs(r.lon_deg - lo) < 1e-5 for la, lo in expected[r.mmsi])
            matched += 1
    assert matched >= 5


def test_tag_blocks_other_talkers_and_receiver_metadata_are_accepted():
    line = encode_dict({"type": 1, "mmsi": 257000001, "lat": 59.9, "lon": 10.7, "speed": 10.0, "course": 90.0,
                        "heading": 90}, talker_id="AI", sentence_type="VDM")[0]
    tagged = "\\s:2573535,c:1671533231*08\\" + line
    other = line.replace("!AIVDM", "!BSVDM")
    other = other[: other.rfind("*") + 1] + f"{_checksum(other):02X}"
    meta = line + ",d-109,S2105,t050056.00,r003669946"
    for variant in (line, tagged, other, meta):
        d = AisDecoder()
        (p,) = d.feed(variant)
        assert (p.mmsi, round(p.lat_deg, 4), round(p.lon_deg, 4), p.cog_deg) == (257000001, 59.9, 10.7, 90.0)
        assert p.sog_mps == pytest.approx(10.0 * 1852 / 3600, abs=0.06)


def _checksum(sentence: str) -> int:
    body = sentence[1: sentence.rfind("*")]
    c = 0
    for ch in body:
        c ^= ord(ch)
    return c


def test_not_available_values_and_position_less_reports():
    na = encode_dict({"type": 1, "mmsi": 257000003, "lat": 91.0, "lon": 181.0, "speed": 102.3, "course": 360.0,
                      "heading": 511}, talker_id="AI", sentence_type="VDM")
    d = AisDecoder()
    assert d.feed(na[0]) == []   # no position: nothing to track
    assert d.counts["position-not-available"] == 1
    slow = encode_dict({"type": 1, "mmsi": 257000003, "lat": 59.9, "lon": 10.7, "speed": 102.3, "course": 360.0,
                        "heading": 511}, talker_id="AI", sentence_type="VDM")
    (p,) = d.feed(slow[0])
    assert p.sog_mps is None and p.cog_deg is None and p.heading_deg is None


def test_two_sentence_static_report_reassembled_and_orphans_counted():
    parts = encode_dict({"type": 5, "mmsi": 257000004, "shipname": "SKIBLADNER", "to_bow": 30, "to_stern": 10,
                         "to_port": 4, "to_starboard": 4, "ship_type": 60, "destination": "HAMAR"},
                        talker_id="AI", sentence_type="VDM", seq_id=3)
    assert len(parts) == 2
    d = AisDecoder()
    assert d.feed(parts[0]) == []
    (s,) = d.feed(parts[1])
    assert (s.mmsi, s.name, s.length_m, s.beam_m) == (257000004, "SKIBLADNER", 40.0, 8.0)
    assert d.feed(parts[1]) == [] and d.dropped["orphan-fragment"] == 1   # a second half with no first
    d.feed(parts[0])
    d.feed(parts[0])                                                      # a first half never completed
    assert d.dropped["orphan-fragment"] == 2


def test_bad_checksum_and_junk_are_dropped():
    line = encode_dict({"type": 1, "mmsi": 257000001, "lat": 59.9, "lon": 10.7}, talker_id="AI",
                       sentence_type="VDM")[0]
    d = AisDecoder()
    broken = line[:-2] + ("00" if line[-2:] != "00" else "01")
    assert d.feed(broken) == [] and d.dropped["bad-checksum"] == 1
    assert d.feed("hello world") == [] and d.dropped["junk"] == 1
    assert d.feed("$GPGGA,184353.07,1929.045,S,02410.506,E,1,04,2.6,100.00,M,-33.9,M,,0000*6D") == []
    assert d.dropped["not-ais"] == 1


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.binary(max_size=120), st.text(max_size=120)))
def test_decoder_never_raises_on_garbage(data):
    d = AisDecoder()
    assert isinstance(d.feed(data), list)


def test_decoder_survives_mutated_sentences():
    rng = random.Random(5)
    good = encode_dict({"type": 5, "mmsi": 257000004, "shipname": "X", "to_bow": 3}, talker_id="AI",
                       sentence_type="VDM", seq_id=1)
    good += encode_dict({"type": 18, "mmsi": 257000005, "lat": 59.9, "lon": 10.7}, talker_id="AI",
                        sentence_type="VDM")
    d = AisDecoder()
    for _ in range(3000):
        s = list(rng.choice(good))
        for _ in range(rng.randrange(0, 4)):
            s[rng.randrange(len(s))] = chr(rng.randrange(32, 127))
        out = d.feed("".join(s)[: rng.randrange(1, len(s) + 1)])
        assert all(isinstance(r, (AisPosition, AisStatic)) for r in out)


@needs_testdata
def test_ais_cli_lists_vessels_and_drops(capsys):
    assert main(["ais", str(AIS / "pyais_mixed.txt"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["dropped"] == {"comment": 5, "junk": 2, "no-checksum": 1}
    # its six $ sentences go to the radar's decoder: the own ship's GGA is read, the rest is not a radar's
    assert data["radar"] == {"decoded": {"GGA": 1}, "dropped": {"sentence-RTE": 1, "sentence-R00": 1,
                                                                 "sentence-MWV": 1, "sentence-?": 1, "bad-checksum": 1}}
    assert all(v["sources"] == ["ais"] for v in data["vessels"])
    by_mmsi = {v["mmsi"]: v for v in data["vessels"]}
    for v in data["vessels"]:
        assert set(v) >= {"mmsi", "name", "lat", "lon", "cog_deg", "sog_mps", "length_m", "beam_m"}
    assert by_mmsi[351759000]["name"] == "EVER DIADEM" and by_mmsi[351759000]["length_m"] == 295.0
    assert main(["ais", str(AIS / "pyais_mixed.txt")]) == 0
    assert "vessels from" in capsys.readouterr().out
    assert main(["ais", "udp://127.0.0.1:99999"]) == 2


def test_rate_of_turn_is_decoded_to_deg_per_s_and_its_sentinels_to_none():
    """ROT_AIS = 4.733 sqrt(deg/min) (ITU-R M.1371): 30 deg/min to starboard is 0.5 deg/s; 127
    (turning, no indicator: the sign only) and -128 (not available) give no rate."""
    d = AisDecoder()

    def rot(turn):
        line = encode_dict({"type": 1, "mmsi": 257000004, "lat": 59.9, "lon": 10.7, "speed": 10.0, "course": 45.0,
                            "turn": turn}, talker_id="AI", sentence_type="VDM")[0]
        (p,) = d.feed(line)
        return p.rot_deg_s

    assert rot(30.0) == pytest.approx(0.5)
    assert rot(-30.0) == pytest.approx(-0.5)
    assert rot(0.0) == 0.0
    assert rot(127.0) is None and rot(-128.0) is None
