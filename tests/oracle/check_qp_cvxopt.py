#!/usr/bin/python3
"""The firmware's dual active-set QP (firmware/qp/) against cvxopt (Debian's python3-cvxopt).

Reads the problems and cfk's answers that cfk-qp-problems writes (one JSON object a line) and
checks every one:
  - cfk optimal: cvxopt.solvers.qp solves the same problem (at 1e-13, else 1e-11, else 1e-9) and the two
    objectives agree within 1e-8 relative (of max(|f|, 1)) -- where cvxopt does not converge
    (degenerate vertices), cfk's objective must not be above cvxopt's and the KKT check decides; cfk's x and multipliers satisfy the
    KKT conditions within 1e-9 (stationarity |Hx + g - A^T lambda|, primal feasibility, dual
    feasibility lambda >= 0, complementarity |lambda_i (a_i x - b_i)|), each measured on the rows
    scaled to unit length, stationarity relative to the largest of the terms that cancel and
    complementarity to the largest multiplier;
  - cfk infeasible: an LP (cvxopt.solvers.lp: the smallest t >= 0 with a_i x + t |a_i| >= b_i,
    within the bounds) needs t > 1e-9: the constraints really admit no x;
  - no other status is acceptable for these problems (no iteration cap, no refusal).
Prints counts per kind and the worst residuals; exits 1 on any failure.
  check_qp_cvxopt.py PROBLEMS.jsonl [--min N]
"""
import json
import sys

import numpy as np
from cvxopt import matrix, solvers

NO_BOUND = 1e299
OBJECTIVE_TOL = 1e-8
KKT_TOL = 1e-9
INFEASIBLE_TOL = 1e-9


def constraints(p):
    """Every constraint as rows of A x >= b: the general rows, then the finite bounds."""
    n = len(p["g"])
    A, b, kinds = [], [], []
    for r in p["rows"]:
        A.append(r["a"])
        b.append(r["b"])
        kinds.append(("row", len(kinds)))
    for j in range(n):
        if abs(p["lower"][j]) < NO_BOUND:
            e = [0.0] * n
            e[j] = 1.0
            A.append(e)
            b.append(p["lower"][j])
            kinds.append(("lower", j))
    for j in range(n):
        if abs(p["upper"][j]) < NO_BOUND:
            e = [0.0] * n
            e[j] = -1.0
            A.append(e)
            b.append(-p["upper"][j])
            kinds.append(("upper", j))
    return np.array(A, dtype=float).reshape(-1, n), np.array(b, dtype=float), kinds


def multipliers(p, kinds):
    m = p["multipliers"]
    out = []
    for kind, i in kinds:
        out.append(m["rows"][i] if kind == "row" else m[kind][i])
    return np.array(out, dtype=float)


def cvxopt_qp(H, g, A, b):
    """cvxopt's answer at the tightest tolerance (1e-13, 1e-11, 1e-9 in turn) at which it converges,
    on the problem equilibrated for it (x = D y with D = diag(H)^-1/2, so that y's Hessian has a unit
    diagonal: the slack's weight of up to 1e6 otherwise defeats its convergence test)."""
    D = 1.0 / np.sqrt(np.diag(H))
    H, g = H * D[:, None] * D[None, :], g * D
    A = A * D[None, :] if len(A) else A
    keep = np.linalg.norm(A, axis=1) > 0 if len(A) else np.zeros(0, dtype=bool)
    A, b = A[keep], b[keep]
    scale = np.linalg.norm(A, axis=1) if len(A) else np.zeros(0)
    G = -(A / scale[:, None]) if len(A) else np.zeros((0, len(g)))
    h = -(b / scale) if len(A) else np.zeros(0)
    if len(A):  # the same half-space given twice (a row and a scaled copy) once: cvxopt's KKT system needs it
        _, first = np.unique(np.round(np.hstack([G, h[:, None]]), 12), axis=0, return_index=True)
        first = np.sort(first)
        G, h = G[first], h[first]
    best = None
    for tol in (1e-13, 1e-11, 1e-9):
        solvers.options.update({"show_progress": False, "abstol": tol, "reltol": tol, "feastol": tol, "maxiters": 200})
        try:
            r = solvers.qp(matrix(H), matrix(g), matrix(G), matrix(h)) if len(G) else solvers.qp(matrix(H), matrix(g))
        except (ValueError, ArithmeticError):  # its scaling update fails near a degenerate optimum
            continue
        best = r
        if r["status"] == "optimal":
            break
    if best is None:
        return "failed", np.full(len(g), np.nan), np.inf
    r = best
    y = np.array(r["x"]).ravel()
    return r["status"], D * y, 0.5 * y @ H @ y + g @ y


def least_violation(A, b):
    """min t s.t. a_i x + t |a_i| >= b_i, t >= 0: the smallest uniform relaxation (as a distance)."""
    norms = np.linalg.norm(A, axis=1)
    A, b, norms = A[norms > 0], b[norms > 0], norms[norms > 0]  # a zero row here reads 0 >= b <= 0
    A = A[:, np.any(A != 0, axis=0)]  # a variable no constraint mentions changes nothing
    n = A.shape[1]
    c = np.zeros(n + 1)
    c[-1] = 1.0
    G = np.hstack([-A, -norms[:, None]])
    h = -b
    G = np.vstack([G, np.hstack([np.zeros(n), [-1.0]])])
    h = np.append(h, 0.0)
    solvers.options.update({"show_progress": False, "abstol": 1e-12, "reltol": 1e-12, "feastol": 1e-12, "maxiters": 200})
    r = solvers.lp(matrix(c), matrix(G), matrix(h))
    return np.array(r["x"]).ravel()[-1] if r["x"] is not None else float("inf")


def main():
    path = sys.argv[1]
    minimum = int(sys.argv[sys.argv.index("--min") + 1]) if "--min" in sys.argv else 10000
    counts, failures = {}, []
    worst = {"objective": 0.0, "stationarity": 0.0, "primal": 0.0, "dual": 0.0, "complementarity": 0.0, "infeasible_margin": float("inf")}
    total = 0
    with open(path) as f:
        for line in f:
            p = json.loads(line)
            total += 1
            kind = p["kind"]
            H, g = np.array(p["H"]), np.array(p["g"])
            A, b, kinds = constraints(p)
            c = counts.setdefault(kind, {"problems": 0, "optimal": 0, "infeasible": 0})
            c["problems"] += 1
            if p["status"] == "optimal":
                c["optimal"] += 1
                x, lam = np.array(p["x"]), multipliers(p, kinds)
                norms = np.linalg.norm(A, axis=1) if len(A) else np.zeros(0)
                live = norms > 0
                An, bn, ln = A[live] / norms[live, None], b[live] / norms[live], lam[live] * norms[live]
                # Relative to the size of the terms that must cancel.
                stationarity = np.max(np.abs(H @ x + g - An.T @ ln)) / max(1.0, np.max(np.abs(g)), np.max(np.abs(H @ x)),
                                                                          np.max(np.abs(An.T @ ln)) if len(ln) else 0.0)
                slack = An @ x - bn if len(An) else np.zeros(0)
                primal = max(0.0, -np.min(slack)) if len(slack) else 0.0
                dual = max(0.0, -np.min(ln)) if len(ln) else 0.0
                complementarity = np.max(np.abs(ln * slack)) / max(1.0, np.max(ln)) if len(ln) else 0.0
                status, x_ref, f_ref = cvxopt_qp(H, g, A, b)
                gap = abs(p["objective"] - f_ref) / max(1.0, abs(f_ref))
                for name, v in (("objective", gap if status == "optimal" or gap <= OBJECTIVE_TOL else 0.0), ("stationarity", stationarity), ("primal", primal), ("dual", dual),
                                ("complementarity", complementarity)):
                    worst[name] = max(worst[name], v)
                if status != "optimal":
                    # cvxopt did not converge (degenerate vertices defeat its KKT solves): cfk's KKT
                    # certificate above decides, and cfk's objective may not be above cvxopt's.
                    c["cvxopt_unconverged"] = c.get("cvxopt_unconverged", 0) + 1
                    if gap <= OBJECTIVE_TOL:
                        c["unconverged_agree"] = c.get("unconverged_agree", 0) + 1
                    if p["objective"] - f_ref > OBJECTIVE_TOL * max(1.0, abs(f_ref)):
                        failures.append(f"problem {p['index']} (kind {kind}): objective {p['objective']:.15g} above cvxopt's {f_ref:.15g} ({status})")
                elif gap > OBJECTIVE_TOL:
                    failures.append(f"problem {p['index']} (kind {kind}): objective {p['objective']:.15g} vs cvxopt {f_ref:.15g} ({status}), gap {gap:.2e}")
                if max(stationarity, primal, dual, complementarity) > KKT_TOL:
                    failures.append(f"problem {p['index']} (kind {kind}): KKT residuals stationarity {stationarity:.2e} primal {primal:.2e} "
                                    f"dual {dual:.2e} complementarity {complementarity:.2e}")
            elif p["status"] == "infeasible":
                c["infeasible"] += 1
                t = least_violation(A, b)
                worst["infeasible_margin"] = min(worst["infeasible_margin"], t)
                if not t > INFEASIBLE_TOL:
                    failures.append(f"problem {p['index']} (kind {kind}): cfk says infeasible, but a relaxation of {t:.2e} suffices")
            else:
                failures.append(f"problem {p['index']} (kind {kind}): status {p['status']}")
    print(f"{total} problems checked against cvxopt")
    print("| kind | problems | cfk optimal | cfk infeasible (LP confirms) | cvxopt not converged | of those, objectives within 1e-8 |")
    print("|---:|---:|---:|---:|---:|---:|")
    for kind in sorted(counts):
        c = counts[kind]
        print(f"| {kind} | {c['problems']} | {c['optimal']} | {c['infeasible']} | {c.get('cvxopt_unconverged', 0)} | "
              f"{c.get('unconverged_agree', 0)} |")
    print("worst: objective gap {objective:.2e}, stationarity {stationarity:.2e}, primal {primal:.2e}, dual {dual:.2e}, "
          "complementarity {complementarity:.2e}; smallest relaxation of an infeasible problem {infeasible_margin:.2e}".format(**worst))
    if total < minimum:
        failures.append(f"only {total} problems, fewer than {minimum}")
    for f in failures[:20]:
        print("FAIL:", f)
    if failures:
        print(f"{len(failures)} failures")
        sys.exit(1)


if __name__ == "__main__":
    main()
