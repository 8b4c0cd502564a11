#!/usr/bin/env python3
"""Choose the speech rejection thresholds on the tuning split of `pbd bench speech`.

Reads per-trial lines (`pbd bench speech --tuning-only --verbose` writes them to stderr,
or the .trials.jsonl files in bench/results/) and recomputes every trial's decision for
each combination of thresholds on the logged ratios (speech/src/recognizer.cpp's rule:
utterance ratio, one-word ratio, worst word, silence). The rule (speech/README.md):
keep >= 98% of the built voices' tuning commands, then the fewest tuning non-commands
accepted, then the most eSpeak tuning commands kept, then the most lenient thresholds.
The confirmation round (YES) is not recomputed: a command counts when it alone is heard.

It then tries, under the same rule, one combined score in place of the word threshold:
worst word + a * utterance ratio - b * the phone loop's own score per frame (how well the
model fits the audio at all), over a grid of a, b and its threshold. Last, two extra
rejections on top of the four thresholds: duration sanity (the command's frames per phone
of its pronunciation inside [lo, hi]: speech far faster or slower than a speaker says the
command) and a floor on the n-best margin (the best command's lead over the next one).

Usage: scripts/speech_word_threshold.py TRIALS [TRIALS ...]
"""
import json
import math
import sys


def load(paths):
    rows = []
    for path in paths:
        for line in open(path):
            line = line.strip()
            if line.startswith("ok ") or line.startswith("FAIL "):
                line = line.split(" ", 1)[1].lstrip()
            if line.startswith("{"):
                rows.append(json.loads(line))
    return rows


def utterances(rows):
    """(trial index, utterance, one word, words, silence, right command, reference, extras) per decoded
    utterance; extras holds the frames per phone and the n-best margin."""
    out = []
    for i, r in enumerate(rows):
        for u in r["utterances"]:
            if not u["hypothesis"] or u["outcome"] == "no_speech":
                continue
            if u["utterance_llr"] == 0 and u["worst_word_llr"] == 0:
                continue  # no final state: out of grammar whatever the thresholds
            right = bool(r["expected"]) and u["hypothesis"].replace(" ", "_").startswith(r["expected"][:8])
            out.append((i, u["utterance_llr"], len(u["hypothesis"].split()) == 1, u["worst_word_llr"],
                        u["silence_llr"], right, u["reference_score"],
                        {"frames_per_phone": u["frames_per_phone"], "margin": u["margin"]}))
    return out


def evaluate(rows, utts, utt, single, word, sil, score=lambda u, w, ref: w, extra=lambda x: True):
    """(built commands, eSpeak commands, non-commands accepted) with `score` >= `word` and `extra`
    true of the utterance's extras."""
    accepted = [0] * len(rows)
    right = [0] * len(rows)
    for i, u, one, w, s, ok, ref, extras in utts:
        if u >= (single if one else utt) and score(u, w, ref) >= word and s >= sil and extra(extras):
            accepted[i] += 1
            right[i] += ok
    built = espeak = false_accepts = 0
    for i, r in enumerate(rows):
        if r["expected"]:
            correct = accepted[i] == 1 and right[i] == 1
            if r["source"] == "built_voices":
                built += correct
            else:
                espeak += correct
        elif accepted[i]:
            false_accepts += 1
    return built, espeak, false_accepts


def grid(lo, hi, step):
    n = int(round((hi - lo) / step))
    return [round(lo + k * step, 2) for k in range(n + 1)]


def main():
    rows = [r for r in load(sys.argv[1:]) if not r["held_out"]]
    utts = utterances(rows)
    built_total = sum(1 for r in rows if r["expected"] and r["source"] == "built_voices")
    need = math.ceil(0.98 * built_total)
    print(f"tuning trials: {len(rows)}; built-voice commands {built_total} (need {need}), "
          f"non-commands {sum(1 for r in rows if not r['expected'])}")
    print("defaults before (utt -3.4, one word -1.8, word -5.2, silence -3.6):",
          evaluate(rows, utts, -3.4, -1.8, -5.2, -3.6))
    best = []
    for utt in grid(-3.4, -1.4, 0.2):
        for single in grid(-1.8, -0.6, 0.2):
            for word in grid(-5.2, -2.8, 0.2):
                for sil in grid(-3.6, -1.2, 0.3):
                    b, e, fa = evaluate(rows, utts, utt, single, word, sil)
                    if b >= need:
                        best.append((fa, -e, -b, utt, single, word, sil))
    best.sort()
    print("(false accepts, -eSpeak commands, -built commands, utt, one word, word, silence), best first:")
    for b in best[:5]:
        print(b)
    combined = []
    for a in (0, 0.25, 0.5, 1.0, 2.0):
        for b in (0, 0.5, 1.0):
            for t in grid(-8.0, 0.0, 0.1):
                built, espeak, fa = evaluate(rows, utts, -3.4, -1.8, t, -3.6, lambda u, w, ref: w + a * u - b * ref)
                if built >= need:
                    combined.append((fa, -espeak, -built, a, b, t))
    combined.sort()
    print("combined score w + a*u - b*ref: (false accepts, -eSpeak commands, -built commands, a, b, threshold):")
    for c in combined[:5]:
        print(c)
    extras = []
    for utt in grid(-3.4, -2.2, 0.2):
        for single in grid(-1.8, -1.0, 0.2):
            for word in grid(-4.4, -2.8, 0.2):
                for lo in [0] + grid(6.0, 8.0, 0.2):
                    for hi in (16, 18, 20, math.inf):
                        for margin in (-math.inf, 0.5, 1.0, 1.5):
                            keep = lambda x: lo <= x["frames_per_phone"] <= hi and x["margin"] >= margin
                            b, e, fa = evaluate(rows, utts, utt, single, word, -3.6, extra=keep)
                            if b >= need:
                                extras.append((fa, -e, -b, utt, single, word, lo, hi, margin))
    extras.sort()
    print("frames per phone in [lo, hi] and margin >= m: (false accepts, -eSpeak commands, -built commands,"
          " utt, one word, word, lo, hi, m), best first:")
    for x in extras[:5]:
        print(x)
    every = [x for x in extras if -x[2] == built_total]
    print("the same keeping every built-voice command:", every[0] if every else None)


if __name__ == "__main__":
    main()
