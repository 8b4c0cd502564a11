#!/usr/bin/env python3
"""Count a `pbd bench speech --verbose` per-trial log the way the bench's JSON does.

A run stopped before its end prints no JSON; its per-trial lines (stderr, "ok   {...}" or
"FAIL {...}", or a .trials.jsonl file of the bare objects) still hold every finished trial.
This counts them per source and split as SpeechSplit::add (bench/speech_bench.cpp) does:
commands recognized (after YES when asked back), asked back, non-commands accepted,
carried out, and carried out among the commands that are asked back (core/confirmation.cpp:
EXECUTE ACTION, REPEAT ACTION UNTIL DONE, DELETE LAST POSE, DELETE ALL POSES).

Usage: scripts/speech_trials_summary.py LOG [LOG ...]
"""
import collections
import json
import sys

ASKED_BACK = {"execute_action", "repeat_action_until_done", "delete_last_pose", "delete_all_poses"}


def load(paths):
    rows = []
    for path in paths:
        for line in open(path):
            line = line.strip()
            correct = None
            if line.startswith("ok ") or line.startswith("FAIL "):
                word, line = line.split(" ", 1)
                correct = word == "ok"
                line = line.lstrip()
            if not line.startswith("{"):
                continue  # progress lines
            row = json.loads(line)
            if correct is not None:
                row["correct"] = correct
            rows.append(row)
    return rows


def split_of(row):
    return "third list" if row["third_list"] else "held out" if row["held_out"] else "tuning"


def correct(row):
    if "correct" in row:
        return row["correct"]
    # A bare log line: the bench's rule (one acceptance, the right command, its YES heard when asked).
    return row["accepted"] == row["expected"] and (not row["asked"] or row["confirmed"])


def main():
    counts = collections.defaultdict(collections.Counter)
    for row in load(sys.argv[1:]):
        for key in ((row["source"], split_of(row)), (row["source"], "all")):
            c = counts[key]
            if row["expected"]:
                c["commands"] += 1
                c["recognized"] += correct(row)
                c["asked"] += row["asked"]
            else:
                c["non-commands"] += 1
                c["accepted"] += row["accepted"] is not None
                c["carried out"] += row["carried_out"] > 0
                c["asked-back kind carried out"] += row["carried_out"] > 0 and row["accepted"] in ASKED_BACK
    for (source, split), c in sorted(counts.items()):
        line = f"{source:13s} {split:10s}"
        if c["commands"]:
            line += f" commands {c['recognized']}/{c['commands']} ({100.0 * c['recognized'] / c['commands']:.1f}%),"
            line += f" asked {c['asked']};"
        if c["non-commands"]:
            line += f" non-commands accepted {c['accepted']}/{c['non-commands']}, carried out {c['carried out']},"
            line += f" EXECUTE/REPEAT/DELETE carried out {c['asked-back kind carried out']}"
        print(line)


if __name__ == "__main__":
    main()
