"""docs/flight.md's team measurement is what ``metaswarm fly --uavs 3 ... --json`` printed for
each case and seed, stored in docs/flight-results/team-uavs3.jsonl (one line per flight: case,
seed, and the command's JSON): the page's sentence on the separation and the terrain is the one
these flights give."""

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "flight.md"
STORED = ROOT / "docs" / "flight-results" / "team-uavs3.jsonl"


def flights() -> list[dict]:
    return [json.loads(line) for line in STORED.read_text().splitlines() if line.strip()]


def finding(records: list[dict]) -> str:
    """The sentence the page must hold, computed from the stored flights."""
    by_case: dict[int, list[dict]] = {}
    for r in records:
        by_case.setdefault(r["case"], []).append(r)
    parts = []
    for case in sorted(by_case):
        rs = by_case[case]
        seeds = sorted(r["seed"] for r in rs)
        kept = sum(r["result"]["separation_kept"] for r in rs)
        closest = min(r["result"]["min_separation"] for r in rs)
        arcs = min(r["result"]["min_separation_arcs"] for r in rs)
        parts.append(f"case {case}: kept on {kept} of {len(rs)} seeds ({seeds[0]}–{seeds[-1]}), closest {closest:.2f} "
                     f"(arcs bound {arcs:.2f})")
    tracks = [u for r in records for u in r["result"]["uavs"]]
    under = sum(u["under_length"] > 0 for u in tracks)
    return (f"Team of three, separation 2: {'; '.join(parts)}; {under} of {len(tracks)} flown tracks went under "
            f"the terrain.")


def test_every_stored_team_flight_is_a_three_ucav_flight_of_its_seed():
    records = flights()
    assert {r["case"] for r in records} == {1, 2, 3}
    for r in records:
        assert r["result"]["seed"] == r["seed"] and len(r["result"]["uavs"]) == 3 and r["result"]["separation"] == 2.0
        assert len(r["result"]["pairs"]) == 3
        assert r["result"]["min_separation"] == min(p["min_separation"] for p in r["result"]["pairs"])
        assert r["result"]["separation_kept"] == (r["result"]["min_separation"] >= 2.0)
    seeds = {case: sorted(r["seed"] for r in records if r["case"] == case) for case in (1, 2, 3)}
    assert all(s == list(range(len(s))) for s in seeds.values())  # seeds 0, 1, ... with none missing


def test_the_page_states_what_the_stored_team_flights_give():
    assert finding(flights()) in PAGE.read_text(encoding="utf-8")
