#!/usr/bin/env python3
"""Where the slow grants of a lockstep run went, from PLIANT_LOCKSTEP_TRACE files.

    PLIANT_LOCKSTEP_TRACE=/tmp/tr build/bin/dough_eval speed deployment domain:=84
    tests/bench/lockstep_slow_grants.py /tmp/tr [--master bench] [--ms 20]

For every grant whose next grant left more than --ms later it splits each round into
  reply    grant write -> the last participant's reply written (source timestamp): the followers'
           work, or the grant reaching them late;
  deliver  reply written -> taken by the master's clock_done listener (runner.cpp DoneListener,
           "drx"/"dro" events): DDS delivery to the master;
  take     last reply taken -> the master's executor reading it ("rd"): in round 0 this includes
           the master's own timers, which run after the grant went out.
and marks rounds the master had to resend (its kLockstepResendNs). It then lists the rounds
whose replies were all in while the executor was not woken for > --ms (a lost wake-up would
show here). Not part of the suite.
"""
import collections
import glob
import os
import sys


def load(path):
    out = []
    with open(path) as f:
        for line in f:
            p = line.split()
            if len(p) == 6:
                out.append((int(p[0]), p[1], int(p[2]), int(p[3]), int(p[4]), int(p[5])))
    return sorted(out)


def main():
    d = sys.argv[1]
    master = sys.argv[sys.argv.index("--master") + 1] if "--master" in sys.argv else "bench"
    limit = float(sys.argv[sys.argv.index("--ms") + 1]) * 1e6 if "--ms" in sys.argv else 20e6
    files = glob.glob(os.path.join(d, master + ".*.trace"))
    if not files:
        sys.exit(f"no trace of master '{master}' in {d}")
    m = load(files[0])
    if not any(e == "drx" for _, e, *_ in m):
        sys.exit("no drx events: a runtime from before the DoneListener trace")
    pubs = collections.defaultdict(list)
    by_grant = collections.defaultdict(list)
    for ev in m:
        by_grant[ev[2]].append(ev)
        if ev[1] == "pub":
            pubs[ev[2]].append((ev[0], ev[3], ev[5]))
    grants = sorted(pubs)
    slow_sum, slow_n = 0, 0
    for i, g in enumerate(grants[:-1]):
        dt = pubs[grants[i + 1]][0][0] - pubs[g][0][0]
        if dt <= limit:
            continue
        slow_n += 1
        slow_sum += dt
        rounds = collections.defaultdict(lambda: {"drx": [], "rd": []})
        for t, e, _, r, a, b in by_grant[g]:
            if e == "pub":
                rounds[r].setdefault("pub", t)
            elif e in ("drx", "dro"):
                rounds[r]["drx"].append((t, a))
            elif e == "rd":
                rounds[r]["rd"].append(t)
        parts = []
        for r, R in sorted(rounds.items()):
            if "pub" not in R or not R["drx"]:
                continue
            reply = max(a for _, a in R["drx"]) - R["pub"]
            deliver = max(t - a for t, a in R["drx"])
            take = max(R["rd"] or [0]) - max(t for t, _ in R["drx"])
            resent = sum(1 for _, rr, _ in pubs[g] if rr == r) > 1
            parts.append(f"r{r} reply {reply / 1e6:.1f} deliver {deliver / 1e6:.1f} take {take / 1e6:.1f}"
                         + (" RESENT" if resent else ""))
        print(f"grant {g} (t = {pubs[g][0][2] / 1e9:.3f} s): {dt / 1e6:.1f} ms | " + " | ".join(parts))
    print(f"{len(grants)} grants, {slow_n} over {limit / 1e6:.0f} ms, {slow_sum / 1e6:.0f} ms in them")
    late = []
    for i, (t, e, g, r, a, b) in enumerate(m):
        if e == "drx" and b == 0:
            nxt = next(((t2, e2) for t2, e2, *_ in m[i + 1:] if e2 in ("wake", "rd")), None)
            if nxt and nxt[0] - t > limit:
                late.append((g, r, (nxt[0] - t) / 1e6, nxt[1]))
    print(f"rounds complete but the executor not there within {limit / 1e6:.0f} ms: {len(late)}")
    for g, r, ms, e in late:
        print(f"  grant {g} round {r}: {ms:.1f} ms (next {e}{', master busy with its own round 0' if r == 0 and e == 'rd' else ''})")


if __name__ == "__main__":
    main()
