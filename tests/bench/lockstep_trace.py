#!/usr/bin/env python3
"""Per-round timeline of a lockstep run from PLIANT_LOCKSTEP_TRACE files (runtime/src/lockstep_trace.hpp).

    PLIANT_LOCKSTEP_TRACE=/tmp/tr pliant launch deployments/dough_shape_control.xml ...
    tests/bench/lockstep_trace.py /tmp/tr [--master bench]

Prints, in microseconds (median / mean / p90 over the rounds of the run), where a round's wall
time goes: the master's grant write, each follower's receive (source timestamp -> its listener),
its executor's wake-up, its work, its reply write, the reply's delivery to the master's take; the
container hub's fan-out and gather; and the time between a settled instant and the next grant
(pacing included). Not part of the suite.
"""
import collections
import glob
import os
import statistics
import sys


def load(path):
    ev = []
    with open(path) as f:
        for line in f:
            p = line.split()
            if len(p) != 6:
                continue
            ev.append((int(p[0]), p[1], int(p[2]), int(p[3]), int(p[4]), int(p[5])))
    return ev


def stats(xs):
    if not xs:
        return "-"
    xs = sorted(xs)
    p90 = xs[min(len(xs) - 1, int(0.9 * len(xs)))]
    return f"{statistics.median(xs) / 1e3:8.1f} {statistics.fmean(xs) / 1e3:8.1f} {p90 / 1e3:8.1f}  (n={len(xs)})"


def main():
    d = sys.argv[1]
    master = "bench"
    if "--master" in sys.argv:
        master = sys.argv[sys.argv.index("--master") + 1]
    files = glob.glob(os.path.join(d, "*.trace"))
    by_name = {}
    for f in files:
        name = os.path.basename(f).rsplit(".", 2)[0]
        by_name[name] = load(f)
    m = by_name.get(master)
    if not m:
        sys.exit(f"no trace of master '{master}' in {d}")
    pub = {}
    pub_write = []
    quiet = {}
    own = {}
    takes = collections.defaultdict(list)  # (g, r) -> [(take_t, src_t, idx)]
    for t, e, g, r, a, b in m:
        if e == "pub":
            pub.setdefault((g, r), a)  # before the write() call
            pub_write.append(t - a)
        elif e == "quiet":
            quiet[g] = t
        elif e == "own":
            own[(g, r)] = t
        elif e == "rd":
            takes[(g, r)].append((t, a, b // 1000000))
    rounds = sorted(pub)
    # Round length: its grant write to the master's decision (next round out, or quiet).
    length, per_instant, gap = [], collections.Counter(), []
    for i, k in enumerate(rounds):
        g, r = k
        per_instant[g] += 1
        nxt = rounds[i + 1] if i + 1 < len(rounds) else None
        if nxt and nxt[0] == g:
            length.append(pub[nxt] - pub[k])
        elif g in quiet:
            length.append(quiet[g] - pub[k])
        if nxt and nxt[0] != g and g in quiet:
            gap.append(pub[nxt] - quiet[g])
    print(f"{len(rounds)} rounds in {len(per_instant)} grants: {len(rounds) / max(1, len(per_instant)):.2f} rounds per grant")
    hist = collections.Counter(per_instant.values())
    print("rounds per grant:", dict(sorted(hist.items())))
    print(f"{'':44s} {'median':>8s} {'mean':>8s} {'p90':>8s}   (us)")
    print(f"{'round: grant write -> master decides':44s} {stats(length)}")
    print(f"{'settled -> next grant out (pacing, reads)':44s} {stats(gap)}")
    print(f"{'master: grant write() call':44s} {stats(pub_write)}")
    own_d = [own[k] - pub[k] for k in rounds if k in own]
    print(f"{'master: own round (after write)':44s} {stats(own_d)}")
    # The last reply of a round: who and when.
    last = []
    lastwho = collections.Counter()
    take_lat = []
    for k in rounds:
        ts = takes.get(k)
        if not ts:
            continue
        tl = max(ts)
        last.append(tl[0] - pub[k])
        for t, src, idx in ts:
            take_lat.append(t - src)
        srcmax = max(ts, key=lambda x: x[1])
        lastwho[srcmax[2]] += 1
    print(f"{'grant write -> last reply taken':44s} {stats(last)}")
    print(f"{'reply written -> master took it':44s} {stats(take_lat)}")
    print("last writer by member index:", dict(lastwho.most_common(6)))
    # Followers.
    for name, ev in sorted(by_name.items()):
        if name == master:
            continue
        rx, run, ran, done = {}, {}, {}, {}
        srcs = {}
        hub = name.endswith(".hub")
        hrx, hwoke, hpub, hdone_last = {}, {}, {}, {}
        for t, e, g, r, a, b in ev:
            k = (g, r)
            if e in ("rx", "mrx"):
                rx.setdefault(k, t)
                if e == "rx":
                    srcs.setdefault(k, a)
            elif e == "run":
                run.setdefault(k, t)
            elif e == "ran":
                ran[k] = t
            elif e == "done":
                done[k] = t
            elif e == "hrx":
                hrx.setdefault(k, t)
                srcs.setdefault(k, a)
            elif e == "hwoke":
                hwoke[k] = (t, a)
            elif e == "hdone":
                hdone_last[k] = t
            elif e == "hpub":
                hpub[k] = t
        if hub:
            print(f"-- {name}")
            print(f"{'  grant write -> hub took it':44s} {stats([hrx[k] - pub[k] for k in hrx if k in pub])}")
            print(f"{'  hub took -> members handed (fan-out)':44s} {stats([hwoke[k][0] - hrx[k] for k in hwoke if k in hrx])}")
            woke = [hwoke[k][1] for k in hwoke]
            print(f"{'  members woken per round (mean)':44s} {statistics.fmean(woke) if woke else 0:8.2f}")
            print(f"{'  fan-out done -> last member reported':44s} {stats([hdone_last[k] - hwoke[k][0] for k in hdone_last if k in hwoke and hdone_last[k] > hwoke[k][0]])}")
            print(f"{'  hub took -> reply written':44s} {stats([hpub[k] - hrx[k] for k in hpub if k in hrx])}")
            continue
        if not run:
            continue
        rows = [
            ("grant write -> listener", [rx[k] - pub[k] for k in rx if k in pub]),
            ("listener -> executor runs it", [run[k] - rx[k] for k in run if k in rx]),
            ("work (timers / drain)", [ran[k] - run[k] for k in ran if k in run]),
            ("reply (next_due + write)", [done[k] - ran[k] for k in done if k in ran]),
        ]
        if name.startswith("arm") and name != "arm0_controller":
            continue  # one member stands for all
        print(f"-- {name}")
        for label, xs in rows:
            print(f"{'  ' + label:44s} {stats(xs)}")


if __name__ == "__main__":
    main()
