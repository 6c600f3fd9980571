"""What the twin's linear fit of a full field leaves out, along OpenFAST's own FF16A trajectory.

The twin takes a TurbSim field as its 12-channel linear fit over the rotor disk about the fixed
hub point (furl_twin/wind/grid.py, `GridField.linear_field`): the rotor reads it at its centre with
the in-plane gradient of its normal wind, the tail fin reads the same plane extrapolated to the
fin's point (furl_twin/model/dynamics/lagrange.py). OpenFAST samples the field at every blade node
and at the fin's reference point. Here, at OpenFAST's yaw, furl and rotor speed every `--step` s
(reference/swrt/openfast_v5_fullfield/SWRT_FF16A.out.gz), the field itself is sampled where the
rotor and the fin are, and compared with what the twin's linear field gives there:

- the rotor disk (its true, yawed position and Taylor shift; B×N_AZ points at the blade table's
  stations): the normal wind V·â, the twin's linear field at the same points, their difference
  split into the part a linear fit over the true disk removes (the fit's own error: disk centre,
  gradient) and the residual from that fit (the eddies smaller than the rotor), RMS by ring;
- its first-order loads, quasi-steady per element: the steady BEM's ∂f_n/∂V at fixed Ω per
  station (model.rotor.bem, the element solver, induction re-solved) times the wind difference:
  thrust, in-plane moments and the yaw moment about the yaw axis;
- the tail fin: the field at its point against the linear extrapolation, and the fin's yaw and
  furl moments with each (the fin's polar and the twin's wake deficit at the state, via the
  model's own vane contract);
- the other candidates: the hub point against the disk average, the Taylor shift of the rotor's
  x-offset.

The twin's own loads at the same states (`Twin.derivatives`) give the scale, at the furl peaks.

    python scripts/ffield_residual.py [--config config/swrt.yaml] [--step 0.05] [--json OUT]
"""
from __future__ import annotations

import argparse
import gzip
import json
import math
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from furl_twin.model.geometry import field_offsets

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "reference" / "swrt" / "openfast_v5_fullfield"
N_AZ = 36  # azimuth points per station (the whole disk, as a revolution's average sees it)
PEAKS = (33.0, 108.0, 125.0)  # s, OpenFAST time: the furl peaks the twin falls short of
PEAK_HALF_S = 1.0  # s each side of a peak time searched for OpenFAST's furl maximum
N_RING_BANDS = 5  # rings (equal area) the residual's RMS is reported by


def openfast_trace() -> dict[str, np.ndarray]:
    """OpenFAST's FF16A channels (SI: rad, rad/s, N)."""
    from furl_twin.io.openfast import read_output

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "SWRT_FF16A.out"
        with gzip.open(DATA / "SWRT_FF16A.out.gz", "rb") as src, p.open("wb") as dst:
            shutil.copyfileobj(src, dst)
        out = read_output(p)
    c = out.channels
    t = out.t
    yaw = np.radians(c["NacYawP"])
    return {"t": t, "yaw": yaw, "furl": np.radians(c["TailFurlP"]), "yaw_rate": np.gradient(yaw, t),
            "furl_rate": np.radians(c["TailFurlV"]), "omega": c["RotSpeed"] * math.pi / 30.0,
            "thrust": c["RotThrust"] * 1e3}  # kN


def element_slopes(blade, options, pitch: float, rho: float, tsr_grid: np.ndarray) -> np.ndarray:
    """∂f_n/∂V per blade per unit span at fixed Ω, over ρ V: (len(tsr_grid), stations), m·(1) —
    dimensionless in λ, so f_n' = ρ V s(λ, r) at any V (central difference, induction re-solved)."""
    from furl_twin.model.rotor import bem

    R = blade.tip_radius
    out = np.empty((tsr_grid.size, blade.r.size))
    V, h = 10.0, 0.05
    for i, lam in enumerate(tsr_grid):
        om = lam * V / R
        hi = bem.bem_solve(blade, V + h, om, pitch, rho, options).fn
        lo = bem.bem_solve(blade, V - h, om, pitch, rho, options).fn
        out[i] = (hi - lo) / (2 * h) / (rho * V)
    return out


def frames(g, yaw: float, hub_h: float):
    """World rotor centre, unit axis â and in-plane unit vectors (ê₁ lateral, ê₂ = â × ê₁) at yaw,
    where the kernel places them (model.geometry.field_offsets)."""
    from furl_twin.model.frames import rot_z

    dc, aw, _ = field_offsets(g, yaw, 0.0)
    centre = np.array([0.0, 0.0, hub_h]) + dc
    e1 = np.cross(aw, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    return centre, aw, e1, np.cross(aw, e1), rot_z(yaw)


def measure(config: str, step: float) -> dict:
    from furl_twin.io.config import load_config, rotor_inputs
    from furl_twin.model import dispatch, geometry, params as P
    from furl_twin.model.dynamics import lagrange
    from furl_twin.sim.twin import OUT_NAMES, Twin
    from furl_twin.wind.turbsim import read_turbsim

    spec = load_config(config)
    v = spec.values
    hub_h, R, rho = float(v["hub_height"]), float(v["R"]), float(v["rho"])
    field = read_turbsim(DATA / "FF16A.bts")
    twin = Twin(spec)
    p, T = twin.params[0], twin._T
    g = geometry.from_values(v)
    blade, options, pitch = rotor_inputs(v)
    rs = blade.r
    dr = np.gradient(rs)
    dr[0], dr[-1] = 0.5 * (rs[1] - rs[0]), 0.5 * (rs[-1] - rs[-2])
    tsr_grid = np.linspace(1.0, 14.0, 27)
    slopes = element_slopes(blade, options, pitch, rho, tsr_grid)
    nb = blade.n_blades
    psi = 2 * np.pi * np.arange(N_AZ) / N_AZ
    cr, cos_az = np.repeat(rs, N_AZ), np.tile(np.cos(psi), rs.size)
    sin_az = np.tile(np.sin(psi), rs.size)
    area_w = np.repeat(rs * dr, N_AZ)  # dA ∝ r dr dψ
    band = np.minimum((np.repeat(rs, N_AZ) / R) ** 2 * N_RING_BANDS, N_RING_BANDS - 1e-9).astype(int)

    of = openfast_trace()
    ts = np.arange(25.0, 150.0 - 1e-9, step)
    ix = np.searchsorted(of["t"], ts - 1e-9)
    lin = field.linear_field(ts, (0.0, 0.0, hub_h), R)
    hub_pt = field.velocity_at(ts, np.array([[0.0, 0.0, hub_h]]))[:, 0]
    rows = []
    for n, t in enumerate(ts):
        k = ix[n]
        yaw, furl = of["yaw"][k], of["furl"][k]
        centre, aw, e1, e2, rz = frames(g, yaw, hub_h)
        pts = centre + cr[:, None] * (cos_az[:, None] * e1 + sin_az[:, None] * e2)
        true = field.velocity_at(np.array([t]), pts[None])[0]
        J = lin[n, 3:].reshape(3, 3).T  # J[i, j] = ∂u_i/∂x_j
        u0 = lin[n, :3]
        twin_v = u0 + (pts - np.array([0.0, 0.0, hub_h])) @ J.T
        un_true, un_twin = true @ aw, twin_v @ aw
        # the area-weighted linear fit over the true disk
        X = np.column_stack([np.ones(cr.size), cr * cos_az, cr * sin_az])
        W = area_w / area_w.sum()
        coef = np.linalg.lstsq(X * np.sqrt(W)[:, None], un_true * np.sqrt(W), rcond=None)[0]
        un_fit = X @ coef
        resid = un_true - un_fit
        fit_err = un_fit - un_twin
        # per-element loads: ρ V s(λ, r) δV per blade per span; the revolution's average spreads B blades over N_AZ
        vn = max(coef[0], 1.0)
        lam = of["omega"][k] * R / vn
        s_r = np.array([np.interp(lam, tsr_grid, slopes[:, i]) for i in range(rs.size)])
        kq = np.repeat(rho * vn * s_r * dr, N_AZ) * nb / N_AZ  # N per (m/s) at each point
        rc_rel = centre - np.array([0.0, 0.0, hub_h])

        def loads(dv):
            dT = kq * dv
            thrust = dT.sum()
            lever = rc_rel[None, :] + cr[:, None] * (cos_az[:, None] * e1 + sin_az[:, None] * e2)
            m = np.cross(lever, dT[:, None] * aw[None, :]).sum(axis=0)
            m_plane = np.cross(cr[:, None] * (cos_az[:, None] * e1 + sin_az[:, None] * e2), dT[:, None] * aw[None, :]).sum(axis=0)
            return thrust, m[2], m_plane @ e2, m_plane @ e1  # thrust, yaw (about z), in-plane yaw, tilt

        l_res, l_fit, l_all = loads(resid), loads(fit_err), loads(un_true - un_twin)
        # the fin: its point, the field there against the twin's linear extrapolation
        cp, sp = math.cos(furl), math.sin(furl)
        vp = g.tail_at(furl)[1]
        dvp = np.array(lagrange._drot(p, P.V_PAR, cp, sp))
        fin_w = np.array([0.0, 0.0, hub_h]) + field_offsets(g, yaw, furl)[2]
        fin_true = field.velocity_at(np.array([t]), fin_w[None, None])[0, 0]
        fin_lin = u0 + J @ (fin_w - np.array([0.0, 0.0, hub_h]))
        x = np.array([[yaw, furl, of["yaw_rate"][k], of["furl_rate"][k], of["omega"][k], 0.0]])
        aux = dict(zip(OUT_NAMES[6:], twin.derivatives(x, lin[n][None])[1][0]))
        b = aux["wake_deficit"]
        cx, cy, cz = lagrange._rot(p, P.C_PAR, cp, sp)
        sx, sy, sz = lagrange._rot(p, P.S_PAR, cp, sp)
        thd, psd = of["yaw_rate"][k], of["furl_rate"][k]

        def fin_moments(w):
            wn = rz.T @ w
            rux = (1 - b) * wn[0] - (thd * -vp[1] + psd * dvp[0])
            ruy = (1 - b) * wn[1] - (thd * vp[0] + psd * dvp[1])
            ruz = (1 - b) * wn[2] - psd * dvp[2]
            fx, fy, fz, _ = dispatch.vane_force(p[P.VANE_MODEL], p, T, rux, ruy, ruz, cx, cy, cz, sx, sy, sz)
            return vp[0] * fy - vp[1] * fx, dvp[0] * fx + dvp[1] * fy + dvp[2] * fz

        fy_true, ff_true = fin_moments(fin_true)
        fy_lin, ff_lin = fin_moments(fin_lin)
        rows.append({
            "t": t, "furl_deg": math.degrees(furl), "yaw_deg": math.degrees(yaw),
            "resid_rms": float(np.sqrt(np.sum(W * resid ** 2))),
            "resid_ring": [float(np.sqrt(np.sum(W[band == i] * resid[band == i] ** 2) / W[band == i].sum()))
                           for i in range(N_RING_BANDS)],
            "fit_err_rms": float(np.sqrt(np.sum(W * fit_err ** 2))),
            "centre_err": float(coef[0] - (u0 + J @ rc_rel) @ aw),
            "hub_vs_disk": float(hub_pt[n] @ aw - coef[0]),
            "taylor_shift": float((u0 + J @ rc_rel) @ aw - (u0 + J @ np.array([0.0, rc_rel[1], 0.0])) @ aw),
            "dT_resid": l_res[0], "dQyaw_resid": l_res[1], "dMyaw_plane_resid": l_res[2], "dMtilt_resid": l_res[3],
            "dT_fit": l_fit[0], "dQyaw_fit": l_fit[1],
            "dT_all": l_all[0], "dQyaw_all": l_all[1],
            "fin_err": (fin_true - fin_lin).tolist(),
            "fin_yaw_true": fy_true, "fin_yaw_lin": fy_lin, "fin_furl_true": ff_true, "fin_furl_lin": ff_lin,
            "twin_thrust": aux["thrust"], "twin_yaw_rotor": aux["yaw_moment_rotor"], "twin_yaw_vane": aux["yaw_moment_vane"],
            "twin_furl": aux["furl_moment"], "openfast_thrust": of["thrust"][k],
        })
    return {"rows": rows, "step": step}


def jacobian(w: np.ndarray) -> np.ndarray:
    """J[i, j] = ∂u_i/∂x_j of a 12-channel linear field [u, v, w, ∂/∂x (3), ∂/∂y (3), ∂/∂z (3)]."""
    return np.asarray(w[3:], dtype=float).reshape(3, 3).T


def disk_fit_wind(w: np.ndarray, coef: np.ndarray, dc: np.ndarray, aw: np.ndarray, e1: np.ndarray,
                  e2: np.ndarray) -> np.ndarray:
    """The 12-channel field about the hub point whose value at the rotor centre (offset dc) and whose
    in-plane gradient are a fit over the true disk, coef (3 [value, ∂/∂s₁, ∂/∂s₂], 3 components)
    along ê₁, ê₂; along the axis â it keeps w's own derivative (Taylor's)."""
    ga = jacobian(w) @ aw
    J = np.outer(coef[1], e1) + np.outer(coef[2], e2) + np.outer(ga, aw)
    out = np.empty(12)
    out[:3] = coef[0] - J @ dc
    out[3:] = J.T.reshape(-1)
    return out


def closed_loop(config: str, mode: str, step: float = 0.01) -> dict:
    """The twin from OpenFAST's state at 25 s to 150 s, its 12-channel wind made each step from its own
    state: "twin" the linear field alone (the fixed disk about the hub point, as before the fin's own
    point); "disk" the area-weighted linear fit over the rotor's true (yawed, Taylor-shifted) disk,
    N_RINGS × N_RING_POINTS points as grid.py; "fin" the fixed disk's plane with the fin at the
    field's own value (furl_twin.sim.fin_wind.advance with disk=False, its point every step);
    "disk+fin" both (the product's path for a sampled field, fin_wind.advance, made here step by
    step from this script's own fit). Returns furl and yaw RMSE (deg) and correlation against OpenFAST over t ≥ 25 s."""
    from furl_twin.io.config import load_config
    from furl_twin.model import geometry
    from furl_twin.sim import fin_wind
    from furl_twin.sim.twin import Twin
    from furl_twin.wind.grid import disk_points
    from furl_twin.wind.turbsim import read_turbsim

    spec = load_config(config)
    v = spec.values
    hub_h, R = float(v["hub_height"]), float(v["R"])
    hub = np.array([0.0, 0.0, hub_h])
    field = read_turbsim(DATA / "FF16A.bts")
    of = openfast_trace()
    twin = Twin(spec)
    g = geometry.from_values(v)
    k0 = int(np.searchsorted(of["t"], 25.0 - 1e-9))
    twin.reset()
    twin.t = 25.0
    twin.set_state(yaw=of["yaw"][k0], furl=of["furl"][k0], yaw_rate=of["yaw_rate"][k0], furl_rate=of["furl_rate"][k0],
                   rotor_speed=of["omega"][k0])
    d = disk_points(R)
    X = np.column_stack([np.ones(len(d)), d])
    pinv = np.linalg.pinv(X)
    ts = np.arange(25.0, 150.0 - 1e-9, step)
    lin_all = field.linear_field(ts, hub, R)
    yaw, furl = np.empty(ts.size + 1), np.empty(ts.size + 1)
    yaw[0], furl[0] = twin.x[0, 0], twin.x[0, 1]
    if mode == "fin":
        out = fin_wind.advance(twin, field, ts, step, lin_all, update_s=step, disk=False)  # the fin's point every step
        yaw[1:], furl[1:] = out.yaw[:, 0], out.furl[:, 0]
    else:
        for n, t in enumerate(ts):
            th, psi = twin.x[0, 0], twin.x[0, 1]
            w = lin_all[n].copy()
            centre, aw, e1, e2, _ = frames(g, th, hub_h)
            dc = centre - hub
            if mode in ("disk", "disk+fin"):
                pts = centre + d[:, :1] * e1 + d[:, 1:] * e2
                c = pinv @ field.velocity_at(np.array([t]), pts[None])[0]  # (3 [value, ∂/∂s1, ∂/∂s2], 3 comp)
                w = disk_fit_wind(w, c, dc, aw, e1, e2)
            if mode == "disk+fin":
                df = geometry.field_offsets(g, th, psi)[2]
                w = fin_wind.with_fin_value(w, field.velocity_at(np.array([t]), (hub + df)[None, None])[0, 0], df, dc, aw)
            twin.advance(w[None], step)
            yaw[n + 1], furl[n + 1] = twin.x[0, 0], twin.x[0, 1]
    tt = np.append(ts, ts[-1] + step)
    out = {"mode": mode}
    for key, tr in (("furl", furl), ("yaw", yaw)):
        ref = np.interp(tt, of["t"], of[key])
        out[f"{key}_rmse_deg"] = float(np.degrees(np.sqrt(np.mean((tr - ref) ** 2))))
        out[f"{key}_corr"] = float(np.corrcoef(tr, ref)[0, 1])
    for tp in PEAKS:
        sel = np.abs(tt - tp) <= 2.0
        out[f"furl_max_{tp:g}s_deg"] = float(np.degrees(furl[sel].max()))
    return out


def rms(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def summary(res: dict) -> dict:
    rows = res["rows"]
    col = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    t, furl = col["t"], col["furl_deg"]
    out = {"over_time": {
        "resid_rms_mps": rms(col["resid_rms"]),
        "resid_ring_rms_mps": [rms(col["resid_ring"][:, i]) for i in range(N_RING_BANDS)],
        "fit_err_rms_mps": rms(col["fit_err_rms"]),
        "centre_err_rms_mps": rms(col["centre_err"]),
        "hub_vs_disk_rms_mps": rms(col["hub_vs_disk"]),
        "taylor_shift_rms_mps": rms(col["taylor_shift"]),
        "dT_resid_rms_N": rms(col["dT_resid"]), "dQyaw_resid_rms_Nm": rms(col["dQyaw_resid"]),
        "dMtilt_resid_rms_Nm": rms(col["dMtilt_resid"]),
        "dT_fit_rms_N": rms(col["dT_fit"]), "dQyaw_fit_rms_Nm": rms(col["dQyaw_fit"]),
        "fin_err_rms_mps": [rms(col["fin_err"][:, i]) for i in range(3)],
        "fin_dyaw_rms_Nm": rms(col["fin_yaw_true"] - col["fin_yaw_lin"]),
        "fin_dfurl_rms_Nm": rms(col["fin_furl_true"] - col["fin_furl_lin"]),
        "twin_yaw_rotor_rms_Nm": rms(col["twin_yaw_rotor"]), "twin_thrust_mean_N": float(np.mean(col["twin_thrust"])),
        "twin_furl_rms_Nm": rms(col["twin_furl"]),
    }, "peaks": []}
    for tp in PEAKS:
        sel = np.flatnonzero(np.abs(t - tp) <= PEAK_HALF_S)
        i = sel[np.argmax(furl[sel])]
        # the second before the peak: what drove the tail up
        w = (t > t[i] - 1.0) & (t <= t[i])
        m = {k: float(np.mean(col[k][w])) for k in ("dT_resid", "dQyaw_resid", "dT_fit", "dQyaw_fit", "dQyaw_all",
                                                       "twin_thrust", "twin_yaw_rotor", "twin_yaw_vane", "twin_furl",
                                                       "fin_yaw_true", "fin_yaw_lin", "fin_furl_true", "fin_furl_lin",
                                                       "resid_rms", "fit_err_rms", "hub_vs_disk", "centre_err",
                                                       "openfast_thrust")}
        m["fin_err"] = np.mean(col["fin_err"][w], axis=0).tolist()
        out["peaks"].append({"t": float(t[i]), "furl_deg": float(furl[i]), "yaw_deg": float(col["yaw_deg"][i]), **m})
    return out


def md(s: dict) -> str:
    o = s["over_time"]
    lines = ["| quantity (t ≥ 25 s) | RMS over time |", "|---|---|",
             f"| residual of the true disk's linear fit, normal wind (m/s), all / by ring (inner → outer) | "
             f"{o['resid_rms_mps']:.2f} / " + ", ".join(f"{x:.2f}" for x in o["resid_ring_rms_mps"]) + " |",
             f"| true disk's fit less the twin's (m/s) | {o['fit_err_rms_mps']:.2f} (centre {o['centre_err_rms_mps']:.2f}) |",
             f"| hub point less the disk average (m/s) | {o['hub_vs_disk_rms_mps']:.2f} |",
             f"| Taylor shift of the rotor's x-offset (m/s) | {o['taylor_shift_rms_mps']:.3f} |",
             f"| residual's thrust (N) / yaw moment (N·m) / tilt (N·m) | {o['dT_resid_rms_N']:.0f} / {o['dQyaw_resid_rms_Nm']:.0f} / {o['dMtilt_resid_rms_Nm']:.0f} |",
             f"| fit error's thrust (N) / yaw moment (N·m) | {o['dT_fit_rms_N']:.0f} / {o['dQyaw_fit_rms_Nm']:.0f} |",
             f"| fin: field at its point less the extrapolation, u v w (m/s) | " + ", ".join(f"{x:.2f}" for x in o["fin_err_rms_mps"]) + " |",
             f"| fin: its yaw / furl moment change (N·m) | {o['fin_dyaw_rms_Nm']:.0f} / {o['fin_dfurl_rms_Nm']:.0f} |",
             f"| scale: the twin's rotor yaw moment / fin furl moment (N·m), mean thrust (N) | {o['twin_yaw_rotor_rms_Nm']:.0f} / {o['twin_furl_rms_Nm']:.0f}, {o['twin_thrust_mean_N']:.0f} |",
             "", "| furl peak (OpenFAST) | residual RMS (m/s): ΔT, ΔQ_yaw | fit error: ΔT, ΔQ_yaw | twin at the state: T, rotor Q_yaw, fin Q_yaw, fin Q_furl | fin Q_yaw, Q_furl with the field at its point | fin's wind less the extrapolation, u v w (m/s) | hub − disk (m/s) |",
             "|---|---|---|---|---|---|---|"]
    for p in s["peaks"]:
        lines.append(f"| {p['t']:.1f} s, {p['furl_deg']:.1f}° (yaw {p['yaw_deg']:.1f}°) | {p['resid_rms']:.2f}: {p['dT_resid']:+.0f} N, {p['dQyaw_resid']:+.0f} N·m | "
                     f"{p['dT_fit']:+.0f} N, {p['dQyaw_fit']:+.0f} N·m | {p['twin_thrust']:.0f} N, {p['twin_yaw_rotor']:+.0f}, "
                     f"{p['twin_yaw_vane']:+.0f}, {p['twin_furl']:+.0f} N·m | {p['fin_yaw_true']:+.0f}, {p['fin_furl_true']:+.0f} N·m "
                     f"(extrapolated {p['fin_yaw_lin']:+.0f}, {p['fin_furl_lin']:+.0f}) | "
                     + ", ".join(f"{x:+.2f}" for x in p["fin_err"]) + f" | {p['hub_vs_disk']:+.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(REPO / "config" / "swrt.yaml"))
    ap.add_argument("--step", type=float, default=0.05, help="sampling step along OpenFAST's trajectory (s)")
    ap.add_argument("--json", help="write the summary as JSON here")
    ap.add_argument("--closed-loop", nargs="*", choices=("twin", "disk", "fin", "disk+fin"),
                    help="also run the twin with each of these winds made from its own state (slow)")
    args = ap.parse_args(argv)
    if args.closed_loop:
        for mode in args.closed_loop:
            print(json.dumps(closed_loop(args.config, mode)))
        return 0
    s = summary(measure(args.config, args.step))
    print(md(s))
    if args.json:
        Path(args.json).write_text(json.dumps(s, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
