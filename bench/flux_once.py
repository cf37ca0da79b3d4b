"""Each pair flux evaluated once instead of twice (an idea of issue 11), measured: is it faster?

    python bench/flux_once.py [THREADS] [TIME_S]        (defaults: 2, 20e-9)

Advances the default droplet (cpu, f64) to TIME_S and times, after ``ti.sync()`` (medians of 15,
two rounds), the flux pass as it is (every list entry evaluates its pair: each pair twice) against
the pair fluxes evaluated once and gathered:

* rows: the start of each of the 9 rows of cells in every particle's list (the build could record
  it for free: it is timed here as a pass of its own, and not counted);
* scan: the offsets of each particle's upper entries (j > i) in a compact store;
* once, upper: the pairs j > i evaluated with i as the left state (as the scheme orders them), the mass
  and momentum fluxes stored (4 values a pair);
* once, gather: every particle sums its entries, the upper ones from its own part of the store, the
  lower ones (j < i) from j's part: found by searching j's row of cells that holds i (the mirror of the
  row in which i sees j); with ``--no-search`` the lower entries read a wrong slot, to time the gather
  alone (the results are then wrong).
Prints the largest difference of the gathered rates from the flux pass's (round-off: the compiler
orders the arithmetic differently).
"""
import sys

import numpy as np
import taichi as ti
from flux_parts import droplet_at  # bench/ is the script's directory
from passes import timed as timed10

from laserdrop import backend
from laserdrop.sph.riemann import interface_state
from laserdrop.sph.scheme import R_TINY, SPHALE

args = [a for a in sys.argv[1:] if not a.startswith("--")]
SEARCH = "--no-search" not in sys.argv
threads = int(args[0]) if args else 2
t_state = float(args[1]) if len(args) > 1 else 20e-9
sim = droplet_at(threads, t_state)
cfg = sim.cfg
ps, nl, sch = sim.ps, sim.nl, sim.scheme
n = ps.n
NR = 9  # rows of cells of a 3D list
cap_pairs = int(nl.pairs() // 2 + 16)
rowstart = ti.field(ti.i32, (n, NR + 1))  # first entry of each row of cells in i's list
urow = ti.field(ti.i32, (n, NR + 1))  # upper entries (j > i) of i's list before each row
ustart = ti.field(ti.i32, n + 1)  # offset of i's upper entries in the store
mf_s = ti.field(float, cap_pairs)
mom_s = ti.Vector.field(3, float, cap_pairs, layout=ti.Layout.SOA)
dm2 = ti.field(float, n)
dmom2 = ti.Vector.field(3, float, n)
dw2 = ti.field(float, n)


@ti.kernel
def rows(nx: ti.i32, ny: ti.i32):
    for i in range(n):
        ci = nl.cell_of[i]
        yi = (ci // nx) % ny
        zi = ci // (nx * ny)
        q = 0
        up = 0
        rowstart[i, 0] = 0
        urow[i, 0] = 0
        for k in range(nl.count[i]):
            j = nl.nbr[i, k]
            cj = nl.cell_of[j]
            qj = ((cj // nx) % ny - yi + 1) + 3 * (cj // (nx * ny) - zi + 1)
            while q < qj:
                q += 1
                rowstart[i, q] = k
                urow[i, q] = up
            up += ti.cast(j > i, ti.i32)
        while q < NR:
            q += 1
            rowstart[i, q] = nl.count[i]
            urow[i, q] = up


@ti.kernel
def scan():
    for _ in range(1):
        run = 0
        for i in range(n):
            ustart[i] = run
            run += urow[i, NR]
        ustart[n] = run


@ti.data_oriented
class Once(SPHALE):
    @ti.kernel
    def upper(self):
        """The pairs j > i, i the left state; mass and momentum flux stored at i's next upper slot."""
        ps, nl, eos = self.ps, self.nl, self.eos
        for i in range(ps.n):
            pos = ustart[i]
            x_i, p_i, pc_i = ps.x[i], ps.p_half[i], ps.p[i]
            u_i, rho_i, c_i, u0_i = ps.u_half[i], ps.rho_half[i], ps.c[i], ps.u0[i]
            gp_i, gu_i = self._grads(i)
            for k in range(nl.count[i]):
                j = nl.nbr[i, k]
                if j > i:
                    x_j, p_j, pc_j = ps.x[j], ps.p_half[j], ps.p[j]
                    u_j, rho_j, c_j, u0_j = ps.u_half[j], ps.rho_half[j], ps.c[j], ps.u0[j]
                    gp_j, gu_j = self._grads(j)
                    d = x_j - x_i
                    r = d.norm()
                    e = d / ti.max(r, R_TINY)
                    s_l, u_l = self._reconstruct(0.5 * d, p_i, u_i, rho_i, c_i, gp_i, gu_i, p_j, u_j, rho_j)
                    s_r, u_r = self._reconstruct(-0.5 * d, p_j, u_j, rho_j, c_j, gp_j, gu_j, p_i, u_i, rho_i)
                    rho_l, p_l, c_l = s_l[0], s_l[1], s_l[2]
                    rho_r, p_r, c_r = s_r[0], s_r[1], s_r[2]
                    un_l = u_l.dot(e)
                    un_r = u_r.dot(e)
                    s = 0.5 * (u0_i + u0_j).dot(e)
                    star = self.riemann(eos, rho_l, un_l, p_l, c_l, rho_r, un_r, p_r, c_r)
                    st = interface_state(star, s, rho_l, un_l, p_l, rho_r, un_r, p_r)
                    mf = (st[1] - s) * (rho_l if st[1] >= s else rho_r)
                    if ti.min(pc_i, pc_j) <= eos.p_floor:
                        mf = 0.0
                    ut = u_r - un_r * e
                    if mf >= 0.0:
                        ut = u_l - un_l * e
                    mf_s[pos] = mf
                    mom_s[pos] = mf * (st[1] * e + ut) + st[2] * e
                    pos += 1

    @ti.kernel
    def gather(self):
        """Every particle's rates from the stored pair fluxes (the volume terms computed here)."""
        ps, nl = self.ps, self.nl
        for i in range(ps.n):
            acc_w = 0.0
            acc_s = 0.0
            acc_l = 0.0
            acc_m = 0.0
            acc_mom = ti.Vector.zero(float, 3)
            x_i, h_i, u_i = ps.x[i], ps.h[i], ps.u_half[i]
            pos = ustart[i]
            q = 0
            for k in range(nl.count[i]):
                j = nl.nbr[i, k]
                while rowstart[i, q + 1] <= k:
                    q += 1
                swap = j < i
                sgn = -1.0 if swap else 1.0
                d_ij = ps.x[j] - x_i
                d = ti.select(swap, -d_ij, d_ij)
                r = d.norm()
                e = d / ti.max(r, R_TINY)
                coef = -self.kernel.dw(r, 0.5 * (h_i + ps.h[j])) * ps.w[j]
                at = pos
                if swap and ti.static(SEARCH):  # i sits in j's mirror row
                    qq = NR - 1 - q
                    m = rowstart[j, qq]
                    up = urow[j, qq]
                    while nl.nbr[j, m] != i:
                        up += ti.cast(nl.nbr[j, m] > j, ti.i32)
                        m += 1
                    at = ustart[j] + up
                elif not swap:
                    pos += 1
                mf = mf_s[at]
                flux_mom = mom_s[at]
                acc_m += -2.0 * coef * sgn * mf
                acc_mom += -2.0 * coef * sgn * flux_mom
                acc_w += coef * sgn * (ps.u_half[j] - u_i).dot(e)
                if ti.static(self.shifting):
                    acc_s += coef * sgn * (ps.du[j] + ps.du[i]).dot(e)
                acc_l += coef * r
            lam = acc_l / self.dim
            dw2[i] = ps.w[i] * self.transport.volume_rate(acc_w, acc_s, lam)
            dm2[i] = ps.w[i] * acc_m
            dmom2[i] = ps.w[i] * acc_mom


def timed(fn) -> float:
    """Median of 15 calls [ms] (bench/passes.py's timing)."""
    return timed10(fn, 15)


def main() -> None:
    s = cfg["scheme"]
    once = Once(ps, sch.eos, sch.kernel, nl, s["riemann"], s["limiter"], s["order"], sim.transport)
    nx, ny = nl.dims[0], nl.dims[1]
    rows(nx, ny)
    scan()
    print(f"droplet at t = {sim.t:.3g} s, {n} particles, {nl.pairs()} list entries, {ustart.to_numpy()[n]} upper; "
          f"cpu, f64, {threads} threads; lower entries {'searched' if SEARCH else 'NOT searched (timing only)'}")
    once.upper()
    once.gather()
    sch.fluxes()
    backend.sync()
    for name, a, b in (("dm", ps.dm, dm2), ("dmom", ps.dmom, dmom2), ("dw", ps.dw, dw2)):
        x, y = a.to_numpy()[:n], b.to_numpy()[:n]
        diff = "bitwise equal" if np.array_equal(x, y) else f"largest difference {np.abs(x - y).max():.3e}"
        print(f"  {name}: {diff} (largest value {np.abs(x).max():.3e})")
    for _ in range(2):
        res = {"twice (the flux pass)": timed(sch.fluxes), "rows (free in a build)": timed(lambda: rows(nx, ny)),
               "scan": timed(scan), "once: upper": timed(once.upper), "once: gather": timed(once.gather)}
        total = res["scan"] + res["once: upper"] + res["once: gather"]
        print("  " + ", ".join(f"{k} {v:.2f} ms" for k, v in res.items()) + f" | once in all {total:.2f} ms")


if __name__ == "__main__":
    main()
