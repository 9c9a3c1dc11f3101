#!/usr/bin/env python3
"""Regenerate the VAL-verdict corpus of temporal PDDL plans.

Usage:
    python3 generate.py VALIDATE BENCHMARKS_ROOT LPG [--kairos KAIROS] [options]

    VALIDATE        path of VAL's `Validate` binary (github.com/KCL-Planning/VAL)
    BENCHMARKS_ROOT folder holding ipc-2002/*, ipc-2004/*, ipc-2008/* benchmark folders
    LPG             path of the LPG-td binary (the one shipped in the `up-lpg` wheel)
    --kairos PATH   optional second planner: the `kairos` command of `kairos-planner`

For every benchmark folder and each of its first problems the planner(s) are run with a
short time limit; each plan found is written in IPC format, systematically broken
(seeded, deterministic mutations, see README.md), and every plan is checked with
`Validate -t 0.001 DOMAIN PROBLEM PLAN`. The verdicts go to manifest.tsv.

Standard library only; it downloads and builds nothing. With --reuse-plans the planners
are not run: the existing `<set>/<problem>.<planner>.plan` files of the output folder
are used as the unmutated plans, so only VAL is needed.
"""

import argparse
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import zlib
from decimal import Decimal

TOLERANCE = "0.001"
TOL = Decimal(TOLERANCE)
HAPPENING_WINDOW = TOL / 10  # VAL merges happenings within tolerance/10 of the first
MAX_STEPS = 160  # larger plans are skipped to keep the corpus small

# Planner-only rewrites of a domain (VAL always gets the original file): LPG crashes
# on a parent type spelled `objects` (crew-planning declares `... - objects`).
LPG_DOMAIN_FIXES = [(re.compile(r"-\s+objects\s*\)", re.I), "- object)")]

STEP_RE = re.compile(
    r"^\s*([0-9]+(?:\.[0-9]+)?)\s*:\s*\(([^()]*)\)\s*(?:\[\s*([0-9]+(?:\.[0-9]+)?)\s*\])?"
)
TIL_DEL_RE = re.compile(
    r"\(\s*at\s+([0-9]+(?:\.[0-9]+)?)\s+\(\s*not\s*\(([^()]*)\)\s*\)\s*\)", re.I
)
TIL_RE = re.compile(r"\(\s*at\s+[0-9]+(?:\.[0-9]+)?\s+\(", re.I)


# --------------------------------------------------------------------------- plans


class Step:
    __slots__ = ("time", "name", "args", "dur")

    def __init__(self, time, name, args, dur):
        self.time = time  # Decimal
        self.name = name  # str, lower case
        self.args = args  # list of str, lower case
        self.dur = dur  # Decimal or None

    def copy(self):
        return Step(self.time, self.name, list(self.args), self.dur)

    def end(self):
        return self.time + (self.dur or Decimal(0))


def parse_plan_text(text):
    steps = []
    for line in text.splitlines():
        line = line.split(";", 1)[0]
        m = STEP_RE.match(line)
        if not m:
            continue
        words = m.group(2).split()
        if not words:
            continue
        dur = Decimal(m.group(3)) if m.group(3) is not None else None
        steps.append(Step(Decimal(m.group(1)), words[0].lower(), [w.lower() for w in words[1:]], dur))
    return steps


def fmt(d, places):
    """Plain decimal with at least `places` decimals (more only where needed, <= 6)."""
    if d < 0:
        d = Decimal(0)
    for p in range(places, 7):
        q = d.quantize(Decimal(1).scaleb(-p))
        if q == d:
            return format(q, "f")
    return format(d.quantize(Decimal("0.000001")), "f")


def plan_to_text(steps, places, force_places=None):
    out = []
    for s in steps:
        if force_places is not None:
            t = format(s.time.quantize(Decimal(1).scaleb(-force_places)), "f")
        else:
            t = fmt(s.time, places)
        head = "(" + " ".join([s.name] + s.args) + ")"
        line = "%s: %s" % (t, head)
        if s.dur is not None:
            if force_places is not None:
                line += " [%s]" % format(s.dur.quantize(Decimal(1).scaleb(-force_places)), "f")
            else:
                line += " [%s]" % fmt(s.dur, places)
        out.append(line)
    return "\n".join(out) + "\n"


def decimals_of(steps):
    best = 3
    for s in steps:
        for v in (s.time, s.dur):
            if v is not None:
                best = max(best, -v.as_tuple().exponent)
    return min(best, 6)


# --------------------------------------------------------------------------- planners


def run_lpg(lpg, domain, problem, time_limit, seed, tmp):
    dom_text = open(domain).read()
    fixed = dom_text
    for rx, rep in LPG_DOMAIN_FIXES:
        fixed = rx.sub(rep, fixed)
    if fixed != dom_text:
        domain = os.path.join(tmp, "planner-domain.pddl")
        with open(domain, "w") as f:
            f.write(fixed)
    out = os.path.join(tmp, "lpg.sol")
    for f in os.listdir(tmp):
        if f.startswith("lpg.sol"):
            os.unlink(os.path.join(tmp, f))
    cmd = [lpg, "-o", domain, "-f", problem, "-n", "1", "-cputime", str(time_limit),
           "-seed", str(seed), "-out", out]
    try:
        subprocess.run(cmd, cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       timeout=time_limit + 20)
    except subprocess.TimeoutExpired:
        return None
    if not os.path.exists(out):
        return None
    steps = parse_plan_text(open(out).read())
    return steps or None


def run_kairos(kairos, domain, problem, time_limit, seed, tmp):
    cmd = [kairos, "solve", domain, problem, "--timeout", str(time_limit), "--no-anytime",
           "--threads", "1", "--seed", str(seed)]
    try:
        p = subprocess.run(cmd, cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                           timeout=time_limit + 20, universal_newlines=True)
    except subprocess.TimeoutExpired:
        return None
    if p.returncode != 0:
        return None
    steps = parse_plan_text(p.stdout)
    return steps or None


# --------------------------------------------------------------------------- VAL


FAILURE_PATTERNS = [
    re.compile(p)
    for p in (
        r"^Plan failed because of unsatisfied precondition in:",
        r"^Failed duration constraint in ",
        r"^Mutex violation: ",
        r"^Conflict over ownership of resource: ",
        r" both assigns to and updates expression ",
        r" assigns to expression .* twice",
        r"^Violation in conditional effect in ",
        r"^Failure in application of effects for temporal conditional effect",
        r"^Attempt to ",
        r"^Goal not satisfied",
        r"^Plan failed to execute",
        r"^Bad plan description!",
    )
]


def run_val(validate, domain, problem, plan, verbose=False):
    cmd = [validate] + (["-v"] if verbose else []) + ["-t", TOLERANCE, domain, problem, plan]
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
    except subprocess.TimeoutExpired:
        return None, "", "timeout"
    return (p.returncode, p.stdout.decode("utf-8", "replace"),
            p.stderr.decode("utf-8", "replace"))


def clean(s):
    return " ".join(s.replace("\t", " ").split())


def first_reason(text):
    lines = text.splitlines()
    start = 0
    for i, l in enumerate(lines):
        if l.startswith("Plan Validation details") or l.startswith("Checking plan:"):
            start = i
    for i in range(start, len(lines)):
        l = lines[i].rstrip()
        for rx in FAILURE_PATTERNS:
            if rx.search(l):
                if l.endswith(":") and i + 1 < len(lines):
                    l = l + " " + lines[i + 1].strip()
                return clean(l)
    return ""


def verdict_of(validate, domain, problem, plan):
    rc, out, err = run_val(validate, domain, problem, plan)
    if rc is None:
        return "error", "", "VAL timed out", ""
    lines = [l.strip() for l in out.splitlines()]
    value = ""
    for l in lines:
        if l.startswith("Value:"):
            value = l.split(":", 1)[1].strip()
            break
    if "Plan valid" in lines:
        return "valid", value, "", rc
    if "Plan valid (subject to further invariant checks)" in lines:
        return "valid", value, "Plan valid (subject to further invariant checks)", rc
    if rc == 1 and ("Plan invalid" in lines or "Plan failed to execute" in lines):
        _, vout, _ = run_val(validate, domain, problem, plan, verbose=True)
        reason = first_reason(vout) or first_reason(out)
        return "invalid", "", reason, rc
    # anything else: VAL could not judge the plan
    if rc < 0:  # killed by a signal: recorded as a shell would show it
        return "error", "", "Validate crashed (signal %d)" % -rc, 128 - rc
    if "Bad plan description!" in lines:
        reason = "Bad plan description!"
    elif err.strip():
        reason = clean(err.strip().splitlines()[0])
    else:
        reason = first_reason(out)
    return "error", "", reason, rc


# --------------------------------------------------------------------------- mutations


def shared(a, b):
    return len(set(a.args) & set(b.args))


def happenings(steps):
    hs = []
    for i, s in enumerate(steps):
        hs.append((s.time, i))
        if s.dur is not None:
            hs.append((s.end(), i))
    return hs


def borderline(steps):
    """Number of pairs of happening times that differ by (almost) exactly tolerance/10:
    whether VAL merges such happenings is decided by floating-point rounding."""
    ts = sorted(float(t) for t, _ in happenings(steps))
    n = 0
    for i in range(len(ts)):
        for j in range(i + 1, len(ts)):
            d = ts[j] - ts[i]
            if d > 0.00015:
                break
            if abs(d - 0.0001) < 2e-7:
                n += 1
    return n


def tils(problem_text):
    """Deleting timed initial literals: list of (time, [args])."""
    res = []
    for m in TIL_DEL_RE.finditer(problem_text):
        words = m.group(2).split()
        res.append((Decimal(m.group(1)), [w.lower() for w in words[1:]], words[0].lower()))
    return res


def mutations(steps, problem_text, rng, errors=False, rewrites=False):
    """Yield (tag, new_steps, description)."""
    n = len(steps)
    idx = list(range(n))
    has_til = bool(TIL_RE.search(problem_text))

    def mod(i, **kw):
        new = [s.copy() for s in steps]
        for k, v in kw.items():
            setattr(new[i], k, v)
        return new

    # plans VAL cannot judge (only for one plan per set)
    if errors:
        i = rng.choice(idx)
        yield ("badname%d" % (i + 1), mod(i, name=steps[i].name + "-nosuchaction"),
               "step %d names an action the domain does not define" % (i + 1))
        cand = [i for i in idx if steps[i].args]
        if cand:
            i = rng.choice(cand)
            args = list(steps[i].args)
            args[rng.randrange(len(args))] = "nosuchobject"
            yield ("badobj%d" % (i + 1), mod(i, args=args),
                   "step %d has an argument that is not an object of the problem" % (i + 1))

    # valid-leaning rewrites
    if n >= 2:
        order = idx[:]
        for _ in range(5):
            rng.shuffle(order)
            if order != idx:
                break
        if order != idx:
            yield "shuffle", [steps[i].copy() for i in order], "steps listed in a shuffled order"
    if rewrites and not has_til:
        new = [s.copy() for s in steps]
        for s in new:
            s.time += Decimal(10)
        yield "shift10", new, "every start time +10"
    if rewrites:
        yield "fmt6", [s.copy() for s in steps], "same plan, numbers written with 6 decimals"

    # (a) start earlier
    cand = [i for i in idx if steps[i].time > Decimal("0.01") and steps[i].dur]
    if cand:
        i = rng.choice(cand)
        t = steps[i].time - steps[i].dur / 2
        if t < 0:
            t = Decimal(0)
        yield "early%d" % (i + 1), mod(i, time=t), "step %d starts earlier by half its duration" % (i + 1)
    cand = [i for i in idx if steps[i].time > Decimal("0.01")]
    if cand:
        i = rng.choice(cand)
        yield "zero%d" % (i + 1), mod(i, time=Decimal(0)), "step %d moved to time 0" % (i + 1)

    # (b) drop steps
    for i in sorted(rng.sample(idx, min(2, n))):
        new = [s.copy() for j, s in enumerate(steps) if j != i]
        yield "drop%d" % (i + 1), new, "step %d removed" % (i + 1)

    # (c) halve a duration
    cand = [i for i in idx if steps[i].dur and steps[i].dur > 0]
    if cand:
        i = rng.choice(cand)
        yield "halfdur%d" % (i + 1), mod(i, dur=steps[i].dur / 2), "step %d duration halved" % (i + 1)

    # (d) past a time window / deadline (timed initial literals that delete a fact)
    windows = tils(problem_text)
    if windows:
        cand = []
        for c, targs, pred in windows:
            for i in idx:
                s = steps[i]
                if s.time < c and targs and set(targs) <= set(s.args):
                    cand.append((c, i, pred))
        if not cand:
            for c, targs, pred in windows:
                for i in idx:
                    if steps[i].time < c and set(targs) & set(steps[i].args):
                        cand.append((c, i, pred))
        if cand:
            c, i, pred = rng.choice(sorted(cand))
            yield ("late%d" % (i + 1), mod(i, time=c + 1),
                   "step %d starts 1 after the window/deadline of (%s ...) closes at %s" % (i + 1, pred, c))
            s = steps[i]
            if s.dur and c - s.dur > s.time:
                yield ("endat%d" % (i + 1), mod(i, time=c - s.dur),
                       "step %d moved so that it ends exactly when (%s ...) is deleted at %s"
                       % (i + 1, pred, c))
            if s.dur and s.dur > Decimal("0.01") and c - s.dur / 2 > s.time:
                yield ("straddle%d" % (i + 1), mod(i, time=c - s.dur / 2),
                       "step %d moved to start before and end after the close of (%s ...) at %s"
                       % (i + 1, pred, c))

    # (e) two interfering steps at the same time
    pairs = []
    for i in idx:
        for j in idx:
            if i != j and abs(steps[i].time - steps[j].time) > TOL:
                k = shared(steps[i], steps[j])
                if k:
                    pairs.append((-k, abs(steps[i].time - steps[j].time), i, j))
    if pairs:
        pairs.sort()
        _, _, i, j = rng.choice(pairs[:8])
        yield ("same%d-%d" % (j + 1, i + 1), mod(j, time=steps[i].time),
               "step %d gets the start time of step %d (they share objects)" % (j + 1, i + 1))

    # (f) shift later by 0.0005, landing within the tolerance of an interfering happening
    delta = Decimal("0.0005")
    cand = []
    for i in idx:
        s = steps[i]
        mine = [s.time + delta] + ([s.end() + delta] if s.dur is not None else [])
        best = None
        for j in idx:
            if j == i or not shared(s, steps[j]):
                continue
            for h in [steps[j].time] + ([steps[j].end()] if steps[j].dur is not None else []):
                for m in mine:
                    d = abs(m - h)
                    if d < TOL and (best is None or d < best):
                        best = d
        if best is not None:
            cand.append((best, i))
    if cand:
        cand.sort()
        cand = [c for c in cand if abs(c[0] - HAPPENING_WINDOW) > Decimal("0.0000002")]
    if cand:
        close = [c for c in cand if c[0] < HAPPENING_WINDOW] or cand
        _, i = rng.choice(close[:8])
        yield ("tol%d" % (i + 1), mod(i, time=steps[i].time + delta),
               "step %d starts 0.0005 later, within the tolerance of an interfering happening" % (i + 1))


# --------------------------------------------------------------------------- main


def problems_of(folder):
    return sorted(f for f in os.listdir(folder) if re.match(r"^p\d+\.pddl$", f))


def domain_of(folder, problem):
    stem = problem[:-5]
    d = "domain-%s.pddl" % stem
    return d if os.path.exists(os.path.join(folder, d)) else "domain.pddl"


def find_sets(root):
    sets = []
    for year in sorted(os.listdir(root)):
        ydir = os.path.join(root, year)
        if not (year.startswith("ipc-") and os.path.isdir(ydir)):
            continue
        for name in sorted(os.listdir(ydir)):
            if os.path.isdir(os.path.join(ydir, name)) and problems_of(os.path.join(ydir, name)):
                sets.append(year + "/" + name)
    return sets


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("validate")
    ap.add_argument("benchmarks")
    ap.add_argument("lpg")
    ap.add_argument("--kairos", help="kairos binary (second planner, optional)")
    ap.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
    ap.add_argument("--problems", type=int, default=3, help="first N problems of each set")
    ap.add_argument("--min-solved", type=int, default=3,
                    help="try further problems (up to --max-problems) until this many are solved")
    ap.add_argument("--max-problems", type=int, default=8)
    ap.add_argument("--time-limit", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--reuse-plans", action="store_true",
                    help="do not run planners (LPG and --kairos are then not used); use the "
                         "unmutated *.lpg.plan / *.kairos.plan files already in --out")
    ap.add_argument("--sets", nargs="*", help="only these sets (e.g. ipc-2002/rovers-time-simple-automatic)")
    a = ap.parse_args()

    root = os.path.abspath(a.benchmarks)
    out = os.path.abspath(a.out)
    planners = [("lpg", a.lpg, run_lpg)]
    if a.kairos or a.reuse_plans:
        planners.append(("kairos", a.kairos, run_kairos))
    sets = a.sets or find_sets(root)

    # collect base plans
    bases = []  # (set, problem, planner, steps)
    tmp = tempfile.mkdtemp(prefix="corpus-gen-")
    try:
        for st in sets:
            folder = os.path.join(root, st)
            setdir = os.path.join(out, st.replace("/", "__"))
            probs = problems_of(folder)
            for pname, pbin, prun in planners:
                solved = 0
                for k, prob in enumerate(probs[: a.max_problems]):
                    if k >= a.problems and solved >= a.min_solved:
                        break
                    stem = prob[:-5]
                    dom = domain_of(folder, prob)
                    if a.reuse_plans:
                        f = os.path.join(setdir, "%s.%s.plan" % (stem, pname))
                        steps = parse_plan_text(open(f).read()) if os.path.exists(f) else None
                    else:
                        steps = prun(pbin, os.path.join(folder, dom), os.path.join(folder, prob),
                                     a.time_limit, a.seed, tmp)
                    status = "no plan" if not steps else "%d steps" % len(steps)
                    if steps and len(steps) > MAX_STEPS:
                        status += " (too long, skipped)"
                        steps = None
                    print("%-62s %-9s %-7s %s" % (st, prob, pname, status), file=sys.stderr)
                    if steps:
                        solved += 1
                        bases.append((st, prob, pname, steps))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    # write plans (fresh set folders) and validate
    for st in sets:
        setdir = os.path.join(out, st.replace("/", "__"))
        if os.path.isdir(setdir):
            for f in os.listdir(setdir):
                if f.endswith(".plan"):
                    os.unlink(os.path.join(setdir, f))
    rows = []
    with_errors = set()
    with_rewrites = set()
    for st, prob, pname, steps in bases:
        folder = os.path.join(root, st)
        dom = domain_of(folder, prob)
        stem = prob[:-5]
        setname = st.replace("/", "__")
        setdir = os.path.join(out, setname)
        os.makedirs(setdir, exist_ok=True)
        places = decimals_of(steps)
        problem_text = open(os.path.join(folder, prob)).read()
        rng = random.Random(zlib.crc32(("%s/%s/%s/%d" % (st, prob, pname, a.seed)).encode()))

        variants = [("", steps, "plan as found by the planner", None)]
        base_border = borderline(steps)
        base_valid = None
        seen = set()
        errors = st not in with_errors
        rewrites = (st, pname) not in with_rewrites
        for tag, new, desc, force in variants + [
                (t, s, d, 6 if t == "fmt6" else None)
                for t, s, d in mutations(steps, problem_text, rng, errors, rewrites)]:
            if tag and borderline(new) > base_border:
                continue  # would hinge on floating-point rounding at the tolerance
            text = plan_to_text(new, places, force)
            if text in seen:
                continue
            seen.add(text)
            fname = "%s.%s%s.plan" % (stem, pname, ("." + tag) if tag else "")
            path = os.path.join(setdir, fname)
            with open(path, "w") as f:
                f.write(text)
            verdict, value, reason, rc = verdict_of(
                a.validate, os.path.join(folder, dom), os.path.join(folder, prob), path)
            if not tag:
                base_valid = verdict == "valid"
            rows.append((st, dom, prob, setname + "/" + fname, verdict, value, reason, str(rc),
                         pname, tag or "base", desc))
            if not tag and not base_valid:
                break  # mutations of a plan VAL rejects say little
        if base_valid:
            with_errors.add(st)
            with_rewrites.add((st, pname))
        print("%-62s %-9s %-7s base %s" % (st, prob, pname, "valid" if base_valid else "NOT VALID"),
              file=sys.stderr)

    manifest = os.path.join(out, "manifest.tsv")
    if a.sets and os.path.exists(manifest):  # keep the lines of the sets not redone
        with open(manifest) as f:
            next(f, None)
            for line in f:
                r = line.rstrip("\n").split("\t")
                if r and r[0] not in sets:
                    rows.append(tuple(r))
    rows.sort(key=lambda r: (r[0], r[3]))
    with open(manifest, "w") as f:
        f.write("\t".join(["set", "domain", "problem", "plan", "verdict", "value", "reason",
                           "exit_code", "planner", "mutation", "description"]) + "\n")
        for r in rows:
            f.write("\t".join(clean(x) for x in r) + "\n")
    counts = {}
    for r in rows:
        counts[r[4]] = counts.get(r[4], 0) + 1
    print("plans: %d  %s" % (len(rows), "  ".join("%s: %d" % kv for kv in sorted(counts.items()))),
          file=sys.stderr)


if __name__ == "__main__":
    main()
