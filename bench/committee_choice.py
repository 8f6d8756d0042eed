#!/usr/bin/python3
"""How --method committee was chosen: every candidate committee scored from
each tracker's beats, run once per file and cached.

  bench/committee_choice.py [--robodance BIN] [--cache DIR] DIR[:even|:odd] ...

Each DIR holds X.wav/.flac/.ogg/.mp3 with X.beats. DIR:even scores only the
files of even index in sorted order, DIR:odd the others: the committee was
chosen on valid:even (the held-out MIDI songs) and the synthesised corpus:

  bench/committee_choice.py /work/dev-data/valid:even ../shared/corpus/synth

Prints, per committee
(members, agreement measure, margin the others must beat the learned method
by), mean F and CMLt per DIR and how many files left the learned method.
"""
import argparse, glob, os, subprocess, sys, warnings
import concurrent.futures as cf
import numpy as np
import mir_eval

warnings.filterwarnings("ignore")
TRACKERS = {"learned": ["--method", "learned"], "causal": ["--method", "learned", "--realtime"],
            "mf": ["--method", "multifeature"], "paper": ["--method", "paper"]}
COMMITTEES = [["learned", "causal", "mf", "paper"], ["learned", "mf", "paper"], ["learned", "causal", "mf"]]


def times(text):
    v = []
    for line in text.splitlines():
        try:
            v.append(float(line.split()[0]))
        except (ValueError, IndexError):
            pass
    return mir_eval.beat.trim_beats(np.array(sorted(v)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--robodance", default=os.path.join(os.path.dirname(__file__), "..", "build", "release", "robodance"))
    ap.add_argument("--cache", default="/tmp/robodance-committee-cache")
    a = ap.parse_args()
    sets = {}
    for spec in a.dirs:
        d, _, half = spec.rpartition(":") if spec.endswith((":even", ":odd")) else (spec, "", "")
        refs = sorted(glob.glob(os.path.join(d, "*.beats")))
        if not refs:
            sys.exit(f"committee_choice: {d}: no .beats files")
        if half:
            refs = refs[0 if half == "even" else 1::2]
        files = []
        for r in refs:
            base = r[:-6]
            audio = next((base + e for e in (".wav", ".flac", ".ogg", ".mp3") if os.path.exists(base + e)), None)
            if audio:
                files.append((r, audio))
        sets[spec] = files
    # One cache folder per build of the binary: a rebuild starts afresh.
    st = os.stat(a.robodance)
    cache = os.path.join(os.path.abspath(a.cache), f"{st.st_size}-{st.st_mtime_ns}")
    os.makedirs(cache, exist_ok=True)

    def beats_of(audio, t):
        key = os.path.join(cache, os.path.abspath(audio).replace("/", "_") + "." + t)
        if not os.path.exists(key):
            p = subprocess.run([a.robodance, "beats", audio] + TRACKERS[t], capture_output=True, text=True)
            if p.returncode != 0:  # not cached: a failure is not an empty answer
                sys.exit(f"committee_choice: {audio} ({t}): {p.stderr.strip()}")
            with open(key + ".tmp", "w") as f:
                f.write(p.stdout)
            os.replace(key + ".tmp", key)
        return times(open(key).read())

    jobs = [(au, t) for files in sets.values() for _, au in files for t in TRACKERS]
    with cf.ThreadPoolExecutor(os.cpu_count() or 1) as ex:
        list(ex.map(lambda j: beats_of(*j), jobs))

    per = {}
    for d, files in sets.items():
        rows = []
        for ref_p, au in files:
            ref = times(open(ref_p).read())
            c = {t: beats_of(au, t) for t in TRACKERS}
            sc = {t: (mir_eval.beat.f_measure(ref, c[t]), mir_eval.beat.continuity(ref, c[t])[1]) for t in TRACKERS}
            f = {(x, y): mir_eval.beat.f_measure(c[x], c[y]) for x in TRACKERS for y in TRACKERS if x != y}
            ig = {(x, y): 0.5 * (mir_eval.beat.information_gain(c[x], c[y]) + mir_eval.beat.information_gain(c[y], c[x]))
                  for x in TRACKERS for y in TRACKERS if x != y}
            rows.append((sc, {"F": f, "IG": ig}))
        per[d] = rows

    print("committee".ljust(24) + "agree".ljust(6) + "margin".ljust(8) + "".join(os.path.basename(d.rstrip("/")).rjust(22)[-22:] for d in sets))
    for members in COMMITTEES:
        for measure, margins in (("F", (0, 0.02, 0.05, 0.1, 0.2)), ("IG", (0, 0.1, 0.2, 0.4))):
            for margin in margins:
                cells = []
                for d in sets:
                    picks = []
                    for sc, ag in per[d]:
                        mean = {m: np.mean([ag[measure][(m, o)] for o in members if o != m]) for m in members}
                        best = members[0]
                        for m in members[1:]:
                            if mean[m] > mean[best]:
                                best = m
                        picks.append(best if mean[best] > mean["learned"] + margin else "learned")
                    rows = per[d]
                    F = np.mean([r[0][p][0] for r, p in zip(rows, picks)]) if rows else float("nan")
                    C = np.mean([r[0][p][1] for r, p in zip(rows, picks)]) if rows else float("nan")
                    cells.append(f"{F:.3f}/{C:.3f} ({sum(p != 'learned' for p in picks)})".rjust(22))
                print(",".join(members).ljust(24) + measure.ljust(6) + f"{margin:<8}" + "".join(cells))
    for t in TRACKERS:
        cells = []
        for d in sets:
            rows = per[d]
            cells.append(f"{np.mean([r[0][t][0] for r in rows]):.3f}/{np.mean([r[0][t][1] for r in rows]):.3f}".rjust(22))
        print(t.ljust(38) + "".join(cells))


if __name__ == "__main__":
    sys.exit(main())
