"""p14_table.py BEFORE AFTER: per seed, the grade stops' and their flat twins' torque MAE (% of
peak, FL FR RL RR), beyond 2 sigma (% front rear) and RMS sigma / RMS error (front rear), from
the evaluate runs p14_seeds.sh wrote (BEFORE -> AFTER), and the six-seed means of the fronts'
and rears' MAE."""
import statistics as st
import sys

SEEDS = (7, 8, 11, 21, 31, 41)


def read(path):
    """scenario -> (MAE FL FR RL RR, beyond 2 sigma front rear, RMS ratio front rear)."""
    mae, conf = {}, {}
    for line in open(path):
        c = [x.strip() for x in line.split("|")]
        if len(c) > 8 and c[2] == "fwd":
            mae[c[1]] = [float(x) for x in c[6].split()]
        elif len(c) > 5 and c[1] in mae and len(c[2].split()) == 2 and c[2][0].isdigit():
            conf[c[1]] = (c[2], c[3])
    return {k: (v, *conf.get(k, ("-", "-"))) for k, v in mae.items()}


def main(before, after):
    means = {}
    print("| stop | seed | MAE % FL FR RL RR | beyond 2 sigma % F R | RMS sigma / error F R |")
    print("|---|---|---|---|---|")
    for twin in ("grade", "flat"):
        for sd in SEEDS:
            b, a = read(f"{before}/{sd}-{twin}/results.md"), read(f"{after}/{sd}-{twin}/results.md")
            for sc in sorted(a):
                (mb, pb, rb), (ma, pa, ra) = b[sc], a[sc]
                name = sc if twin == "grade" else sc + " (flat twin)"
                print(f"| {name} | {sd} | {' '.join(f'{x:.2f}' for x in mb)} -> "
                      f"{' '.join(f'{x:.2f}' for x in ma)} | {pb} -> {pa} | {rb} -> {ra} |")
                for tag, m in (("before", mb), ("after", ma)):
                    k = (name.split(" ")[0] + ("" if twin == "grade" else " flat"), tag)
                    means.setdefault(k, []).append(((m[0] + m[1]) / 2, (m[2] + m[3]) / 2))
    print()
    print("| stop | fronts before -> after | rears before -> after |")
    print("|---|---|---|")
    for sc in sorted({k[0] for k in means}):
        fb = st.mean(x[0] for x in means[(sc, "before")])
        fa = st.mean(x[0] for x in means[(sc, "after")])
        rb = st.mean(x[1] for x in means[(sc, "before")])
        ra = st.mean(x[1] for x in means[(sc, "after")])
        print(f"| {sc} | {fb:.2f} -> {fa:.2f} | {rb:.2f} -> {ra:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
