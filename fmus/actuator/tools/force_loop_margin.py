"""Linear analysis of the actuator's force loop (docs/actuator.md, "Force loop"): closed-loop poles, gain margin
and 5 Hz tracking of the coupler preset on a mass m on a spring k to ground, and the search that chose the
preset's gains. Merritt's linearisation about null at mid-stroke, Coulomb friction left out (it only adds
damping), rod-velocity compensation kvf included. Run: .venv/bin/python fmus/actuator/tools/force_loop_margin.py

    (V_t/4β) s P_L = Kq X_v − A s Y − C_l P_L,   F = A P_L − b s Y,   (m s² + k) Y = F
    X_v = G_v(s) U,   U = (kpf + kif/s)(F_ref − F)/F_max + kvf s Y / v_max
"""
import numpy as np

P = np.polynomial.polynomial
# Coupler preset (fmus/actuator/src/presets.rs)
F_RATED, PS, PT, STROKE = 3500e3, 21e6, 0.3e6, 0.200
A = F_RATED / PS
V_DEAD = A * 0.010 + 2e-3
BETA, C_LEAK, B_VISC = 1.2e9, 5e-12, 1e4 * A / 0.03
KV = (500e-3 / 60) / np.sqrt(6.895e6 / 2)
EPS = 1e5
PM = 0.5 * (PS + PT)
KQ = KV * (PS - PM) / ((PS - PM) ** 2 + EPS**2) ** 0.25
V_T = 2 * (V_DEAD + A * STROKE)
F_MAX = (PS - PT) * A
V_MAX = KV * np.sqrt((PS - PT) / 2) / A


def char_poly(m, k, kpf, kif, kvf, fv, zv):
    wv = 2 * np.pi * fv
    zl = np.array([k, 0.0, m])
    col = np.array([C_LEAK, V_T / (4 * BETA)])
    gn, gd = np.array([wv * wv]), np.array([wv * wv, 2 * zv * wv, 1.0])
    cn, cd = np.array([kif, kpf]) / F_MAX, np.array([0.0, 1.0])
    rho = KQ / (A * V_MAX)
    t1 = P.polymul(P.polymul(col, P.polyadd(zl, [0, B_VISC])), gd) / A
    t2 = P.polymul(P.polysub(gd, rho * kvf * gn), [0, A])
    return P.polyadd(P.polymul(P.polyadd(t1, t2), cd), KQ * P.polymul(gn, P.polymul(cn, zl)))


def stable(m, k, kpf, kif, kvf, fv=80.0, zv=0.7):
    return max(P.polyroots(char_poly(m, k, kpf, kif, kvf, fv, zv)).real) < 0


def gain_margin(m, k, kpf, kif, kvf, fv=80.0, zv=0.7):
    """Largest factor on (kpf, kif) that keeps the loop stable (5 % resolution); < 1: unstable as given."""
    if not stable(m, k, kpf, kif, kvf, fv, zv):
        g = 1.0
        while g > 1e-3 and not stable(m, k, kpf * g, kif * g, kvf, fv, zv):
            g /= 1.05
        return g
    g = 1.0
    while g < 100 and stable(m, k, kpf * g * 1.05, kif * g * 1.05, kvf, fv, zv):
        g *= 1.05
    return g


def tracking(m, k, kpf, kif, kvf, f, fv=80.0, zv=0.7):
    """F/F_ref at f [Hz]."""
    s = 2j * np.pi * f
    wv = 2 * np.pi * fv
    zl = m * s * s + k
    col = V_T / (4 * BETA) * s + C_LEAK
    gv = wv * wv / (s * s + 2 * zv * wv * s + wv * wv)
    c = (kpf + kif / s) / F_MAX
    d = col * (1 + B_VISC * s / zl) / A + (1 - KQ / (A * V_MAX) * kvf * gv) * A * s / zl
    loop = KQ * gv * c / d
    return loop / (1 + loop)


LOADS = [(m, k) for m in (200, 450, 2000, 10000, 85000) for k in (1e8, 2e8, 5e8, 1e9, 2e9, 1e12)]
TRACK = [(200, 5e8), (2000, 5e8), (450, 1e9), (85000, 4.5e8)]

if __name__ == "__main__":
    print(f"A = {A:.4f} m2, Kq = {KQ:.4e} m3/s, v_max = {V_MAX:.4f} m/s, F_max = {F_MAX:.4e} N, "
          f"k_h = {4 * BETA * A * A / V_T:.4e} N/m")
    for label, (kpf, kif, kvf) in [("former preset", (20, 200, 0)), ("preset", (6, 120, 0.9))]:
        gm = min((gain_margin(m, k, kpf, kif, kvf), m, k) for (m, k) in LOADS)
        print(f"{label}: kpf {kpf}, kif {kif}, kvf {kvf}: least gain margin {gm[0]:.2f} (m = {gm[1]:g} kg, k = {gm[2]:g} N/m)")
        for m, k in TRACK + [(200, 1e12)]:
            t = tracking(m, k, kpf, kif, kvf, 5.0)
            print(f"   m = {m:>6g} kg, k = {k:8.1e} N/m: GM {gain_margin(m, k, kpf, kif, kvf):5.2f}, 5 Hz "
                  f"{20 * np.log10(abs(t)):+.2f} dB {np.degrees(np.angle(t)):+.1f} deg, |1 - F/F_ref| {abs(1 - t):.3f}")
    print("search (80 Hz valve): gain margin >= 2 over all loads, least worst 5 Hz error first")
    rows = []
    for kvf in (0, 0.25, 0.5, 0.7, 0.8, 0.9, 1.0):
        for kpf in (2, 3, 4, 5, 6, 8):
            for r in (5, 10, 15, 20):
                gm = min(gain_margin(m, k, kpf, kpf * r, kvf) for (m, k) in LOADS)
                err = max(abs(1 - tracking(m, k, kpf, kpf * r, kvf, 5.0)) for (m, k) in TRACK)
                if gm >= 2.0:
                    rows.append((err, gm, kvf, kpf, kpf * r))
    for row in sorted(rows)[:6]:
        print("   worst |1 - F/F_ref| %.3f, gain margin %.2f: kvf %g, kpf %g, kif %g" % row)
