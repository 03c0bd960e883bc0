import json, cmath, math, sys
# (isopile, docs/psi6.py: the order check of the report's "Differences from the paper")
# |psi_6| per disk over its geometric neighbours (centre distance < r_i + r_j + 0.2 sigma0,
# periodic in x), disks above y = 2; a triangular patch has |psi_6| near 1, a random packing ~0.4-0.6.
for f in sys.argv[1:]:
    d = json.load(open(f)); L = d['width']; m = d['mobile']; n = len(m)
    nb = [[] for _ in m]
    for i in range(n):
        for j in range(i + 1, n):
            dx = m[j]['x'] - m[i]['x']; dx -= L * round(dx / L); dy = m[j]['y'] - m[i]['y']
            if dx * dx + dy * dy < (m[i]['radius'] + m[j]['radius'] + 0.2) ** 2:
                a = math.atan2(dy, dx); nb[i].append(a); nb[j].append(a + math.pi)
    ks = [k for k in range(n) if m[k]['y'] > 2.0 and len(nb[k]) >= 4]
    psi = [abs(sum(cmath.exp(6j * a) for a in nb[k])) / len(nb[k]) for k in ks]
    six = sum(1 for k in ks if len(nb[k]) == 6) / len(ks)
    print(f"{f.split('/')[-1]:24s} mean|psi6| {sum(psi)/len(psi):.3f}  frac |psi6|>0.8 {sum(p>0.8 for p in psi)/len(psi):.3f}  frac with 6 neighbours {six:.3f}")
