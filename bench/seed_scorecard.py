#!/usr/bin/python3
"""The paper's 14 text results (docs/model.md 7.1) against finished `splash dem run` folders and
`splash dem threshold` folders: issue 25's scorecard.

Two steps, so that the scorecard can be regenerated from committed files alone:

  /usr/bin/python3 bench/seed_scorecard.py extract MANIFEST.toml -o numbers.json
      reads every run named in the manifest (dem.h5 and summary.json; threshold.json) and writes
      the numbers each result needs (needs python3-h5py, python3-numpy);
  /usr/bin/python3 bench/seed_scorecard.py render numbers.json -o scorecard.md
      writes the Markdown table: result, measured value, its standard error, agree / disagree /
      not measured, the runs it comes from and their settings;
  /usr/bin/python3 bench/seed_scorecard.py compare numbers.json LABEL_A LABEL_B
      two runs observable by observable, the difference in combined standard errors (the bed
      depth study).

Manifest (TOML):

  title = "..."
  [[run]]               # one per case: regime from s (>= 100: saltation)
  dir = "path/to/case"  # a splash dem run --output-dir
  label = "s = 2000, 2 Theta_t, L_x = 1000 d"
  [threshold]
  saltation = "path/to/threshold/dir"   # splash dem threshold --output-dir (optional)
  bedload = "path/to/threshold/dir"

Profiles are read from observables/energy_balance_plot_units (g~ = (s-1) g / s, U units, heights
z_above_bed in d from the bed surface z0). Errors are the runs' block standard errors; a band mean
combines its bins' errors as if independent (rough). What "within and slightly above the bed",
"the transport layer" and "much" mean here is written beside each row.
"""
import argparse
import json
import math
import sys
import tomllib


# ---------------------------------------------------------------------------------------------
# extract


def _band(z, y, se, a, b):
    import numpy as np

    sel = (z >= a) & (z < b) & np.isfinite(y)
    n = int(sel.sum())
    if n == 0:
        return None, None
    e = se[sel]
    e = e[np.isfinite(e)]
    return float(y[sel].mean()), float(np.sqrt((e**2).sum()) / n) if e.size else None


def _integral(z, y, a, b):
    import numpy as np

    sel = (z >= a) & (z < b) & np.isfinite(y)
    if sel.sum() < 2:
        return None
    dz = float(np.median(np.diff(z)))
    return float(y[sel].sum() * dz)


def _read_run(d):
    """A run folder's summary.json, resolved configuration, energy-balance profile columns
    (z_above_bed and the rest) and the raw profiles item 14 needs (None where absent)."""
    import h5py

    with open(f"{d}/summary.json") as f:
        s = json.load(f)
    with h5py.File(f"{d}/dem.h5", "r") as f:
        g = f["observables/energy_balance_plot_units"]
        z = g["z_above_bed"][:]
        col = {k: g[k][:] for k in g.keys()}
        cfg = f["parameters"].attrs["resolved_config"]
        cfg = cfg.decode() if isinstance(cfg, bytes) else str(cfg)
        prof = f["profiles"]
        raw = {
            "ext_x": (prof["external_force_above_x"][:] if "external_force_above_x" in prof
                      else None),
            "plane_z": prof["plane_z"][:] if "plane_z" in prof else None,
            "fluid_z": prof["fluid_node_z"][:] if "fluid_node_z" in prof else None,
            "fluid_u": prof["fluid_u"][:] if "fluid_u" in prof else None,
            "pz": prof["z"][:],
            "pvx": prof["velocity_x"][:],
            "pdens": prof["density"][:],
        }
    return s, cfg, z, col, raw


def _summary_numbers(d, s, cfg):
    """The numbers summary.json gives directly, gamma(13d) in g~ U; and g~ in code units."""
    eb = s["energy_balance"]
    ss = s["steady_state"]
    sv = s["s"]
    out = {"dir": d}
    out.update(
        s=sv,
        Re=s["Re"],
        theta=s["theta"],
        theta_ratio=s["theta"] / s["theta_t"] if s.get("theta_t") else None,
        config=cfg,
        steady=ss["steady"],
        health=s.get("health", []),
        Q=s["Q"]["value"],
        Q_se=s["Q"]["se"],
        Q_reference=s["Q"].get("reference_model_md_7_3"),
        M_moving=s.get("M_moving", {}).get("value"),
        M_moving_se=s.get("M_moving", {}).get("se"),
        M_moving_reference=s.get("M_moving", {}).get("reference_model_md_7_3"),
        N_fly=s.get("N_fly"),
        p_coll_all=eb.get("P_coll_whole_range"),
        p_coll_all_se=eb.get("P_coll_whole_range_se"),
        p_coll_m4=eb.get("P_coll_above_minus_4d"),
        p_coll_m4_se=eb.get("P_coll_above_minus_4d_se"),
        gamma13_mass=eb.get("gamma_13d_mass_weighted"),
        gamma13_mass_se=eb.get("gamma_13d_mass_weighted_se"),
        gamma13_number=eb.get("gamma_13d_number_weighted"),
        gamma13_number_se=eb.get("gamma_13d_number_weighted_se"),
        txx_tzz=eb.get("Txx_over_Tzz_0_2d_above_bed"),
        closures={
            "T1": ss.get("method_of_planes_T1_max_error"),
            "T2": ss.get("method_of_planes_T2_max_error"),
            "T3": ss.get("stress_closure_max_relative_error"),
            "E1": eb.get("E1_residual_beyond_3se"),
            "E2": eb.get("E2_residual_beyond_3se"),
            "E2c": eb.get("E2c_residual_beyond_3se"),
        },
    )
    # Convert gamma(13d) to g~ U (the summary is in U^3/d; g~ = 1/s in code units).
    g_red = 1.0 / sv
    for k in ("gamma13_mass", "gamma13_mass_se", "gamma13_number", "gamma13_number_se"):
        if out[k] is not None:
            out[k] = out[k] / g_red
    return out, g_red


def _transport_layer_top(z, rho):
    """The transport layer: from the bed surface up to the height below which 90 % of the mass
    above z0 + 1 d lies (above the resting and creeping top grains; tens of d in saltation,
    about 2 d in bedload; bench/dem_layer.py's "90 % height"). None where there is no mass."""
    import numpy as np

    ok = np.isfinite(rho) & (z >= 1)
    zz, rr = z[ok], rho[ok]
    z90 = None
    if rr.sum() > 0:
        cm = np.cumsum(rr) / rr.sum()
        z90 = float(zz[min(np.searchsorted(cm, 0.9), zz.size - 1)])
    return z90


def _gamma_bands(out, z, col):
    """gamma(z) and the E3 ratio by band."""
    for a, b in ((0, 1), (1, 2), (2, 4)):
        m, e = _band(z, col["gamma_z"], col["gamma_z_se"], a, b)
        out[f"gamma_z_{a}_{b}"], out[f"gamma_z_{a}_{b}_se"] = m, e
        m, e = _band(z, col["gamma_e3"], col["gamma_e3_se"], a, b)
        out[f"gamma_e3_{a}_{b}"], out[f"gamma_e3_{a}_{b}_se"] = m, e


def _dissipation(out, z, col, z90):
    """Results 4 and 5: collisional against drag dissipation, and Gamma^coll_ii's maxima."""
    import numpy as np

    gc, gd = col["gamma_coll_ii"], col["gamma_drag_ii"]
    # 4: which dissipation dominates, within and slightly above the bed (-2 .. +2 d) and in the
    # transport layer (0 .. z90).
    def frac(mask):
        n = int(mask.sum())
        return None if n == 0 else float(((gc > gd) & mask).sum() / n)

    fin = np.isfinite(gc) & np.isfinite(gd)
    out["coll_gt_drag_bed"] = frac(fin & (z >= -2) & (z < 2))
    out["coll_gt_drag_layer"] = frac(fin & (z >= 0) & (z < (z90 or 0)))
    # 5: local maxima of Gamma^coll_ii below the bed surface, of its running mean over 1 d (the
    # packing's layers make a maximum at every layer of grains otherwise): the one in -4.5..-2.5 d.
    dzb = float(np.median(np.diff(z)))
    w = max(1, int(round(1.0 / dzb)))
    gs = np.convolve(np.where(fin, gc, 0.0), np.ones(w) / w, mode="same")
    half = max(1, int(round(0.5 / dzb)))
    maxima = [float(z[k]) for k in range(half, len(z) - half)
              if -8 <= z[k] < 0 and fin[k] and gs[k] == gs[k - half:k + half + 1].max()
              and gs[k] > gs[k - half] and gs[k] > gs[k + half]]
    inside = [m for m in maxima if -4.5 <= m <= -2.5]
    out["coll_local_max_z"] = inside[0] if inside else None
    out["coll_local_maxima"] = maxima


def _heat_flux(out, z, col, top):
    """Results 6 and 7: the heat flux q_zii and the temperature gradient in the layer 0 .. top."""
    import numpy as np

    # 6: collisional against kinetic heat flux q_zii over the transport layer.
    qc = col["q_c_zii"]
    qk = col["q_zii"] - qc
    ic, ik = _integral(z, np.abs(qc), 0, top), _integral(z, np.abs(qk), 0, top)
    out["q_coll_over_kin"] = ic / ik if ic is not None and ik else None
    # 7: the sign of dq_zii/dz in the layer, at z ~ d; dT/dz there and high up.
    q = col["q_zii"]
    T = col["T"]
    dz = np.gradient(z)
    dq = np.gradient(q) / dz
    dT = np.gradient(T) / dz
    lay = (z >= 0) & (z < top) & np.isfinite(dq)
    out["dq_positive_layer"] = float((dq[lay] > 0).mean()) if lay.any() else None
    near = (z >= 0.5) & (z < 1.5) & np.isfinite(dq)
    out["dq_near_d"] = float(dq[near].mean()) if near.any() else None
    # dT/dz: its sign change nearest to z = d, and its size high up relative to its maximum.
    ok = np.isfinite(dT) & (z > -1) & (z < 4)
    zc = None
    if ok.sum() > 2:
        zs, ds = z[ok], dT[ok]
        ch = np.where(np.sign(ds[:-1]) != np.sign(ds[1:]))[0]
        if ch.size:
            zc = float(zs[ch[np.argmin(np.abs(zs[ch] - 1.0))]])
    out["dT_sign_change_z"] = zc
    # "High up": the upper half of the transport layer (z90 / 2 .. z90; above it the profile
    # holds a few per cent of the grains and its derivative is noise).
    hi = np.isfinite(dT) & (z >= 0.5 * top) & (z < top) if top > 0 else np.zeros_like(z, bool)
    mx = np.nanmax(np.abs(dT[(z >= 0) & np.isfinite(dT)])) if np.isfinite(dT).any() else None
    out["dT_high_over_max"] = (
        float(np.abs(dT[hi]).mean() / mx) if hi.any() and mx and mx > 0 else None
    )


def _drag_and_slip(out, s, raw, g_red):
    """14: mean horizontal drag acceleration of the moving grains over g~ (the drag on everything
    above the plane nearest z0, over M_moving: the resting top grains feel little), and the
    fluid-particle velocity difference of the moving layer over sqrt(s g~ d) (= 1 U in code
    units): density-weighted over the bins above z0 whose mean velocity exceeds 0.05 U."""
    import numpy as np

    ext_x, plane_z = raw["ext_x"], raw["plane_z"]
    fluid_z, fluid_u = raw["fluid_z"], raw["fluid_u"]
    pz, pvx, pdens = raw["pz"], raw["pvx"], raw["pdens"]
    z0 = s["bed_surface_z0"]
    out["drag_accel_over_g"] = None
    mm = out["M_moving"]
    if ext_x is not None and plane_z is not None and mm:
        k = int(np.argmin(np.abs(plane_z - z0)))
        out["drag_accel_over_g"] = float(ext_x[k]) / mm / g_red
    out["slip_over_U"] = None
    if fluid_z is not None and fluid_u is not None:
        sel = (pz >= z0) & np.isfinite(pvx) & np.isfinite(pdens) & (pdens > 0) & (pvx > 0.05)
        if sel.any():
            uf = np.interp(pz[sel], fluid_z, fluid_u)
            w = pdens[sel]
            out["slip_over_U"] = float(((uf - pvx[sel]) * w).sum() / w.sum())


def extract_run(d):
    """Every number the scorecard needs from one finished `splash dem run` folder."""
    s, cfg, z, col, raw = _read_run(d)
    out, g_red = _summary_numbers(d, s, cfg)
    z90 = _transport_layer_top(z, col["rho"])
    out["z90"] = z90
    _gamma_bands(out, z, col)
    _dissipation(out, z, col, z90)
    _heat_flux(out, z, col, z90 or 0)
    # 8: <v_x>/sqrt(T) and R near and within the bed (-1 .. +1 d).
    for name, key in (("vx_over_sqrtT", "velocity_x_over_sqrt_T"), ("R", "shear_ratio_R")):
        m, e = _band(z, col[key], col[key + "_se"], -1, 1)
        out[name], out[name + "_se"] = m, e
    # 10: Gamma^coll_zz and Gamma^coll_ii integrated over z >= 0.
    out["coll_zz_int"] = _integral(z, col["gamma_coll_zz"], 0, 1e9)
    out["coll_ii_int"] = _integral(z, col["gamma_coll_ii"], 0, 1e9)
    _drag_and_slip(out, s, raw, g_red)
    return out


def extract(manifest_path, out_path):
    with open(manifest_path, "rb") as f:
        m = tomllib.load(f)
    res = {"title": m.get("title", "scorecard"), "manifest": manifest_path, "runs": [],
           "threshold": {}}
    for r in m.get("run", []):
        e = extract_run(r["dir"])
        e["label"] = r.get("label", r["dir"])
        res["runs"].append(e)
    for regime, d in m.get("threshold", {}).items():
        with open(f"{d}/threshold.json") as f:
            t = json.load(f)
        t["dir"] = d
        res["threshold"][regime] = t
    with open(out_path, "w") as f:
        json.dump(res, f, indent=1)


# ---------------------------------------------------------------------------------------------
# render


def fmt(v, se=None, p=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    s = f"{v:.{p}g}"
    if se is not None and isinstance(se, (int, float)) and math.isfinite(se):
        s += f" +- {se:.2g}"
    return s


def _run_names(rs):
    return ", ".join(r["label"] for r in rs) or "none"


def _verdict(ok):
    return "not measured" if ok is None else ("agree" if ok else "**disagree**")


def _rows_thresholds(n, add):
    """1: the thresholds, from the manifest's threshold ladders."""
    for regime, ref, tol in (("bedload", 0.12, 0.10), ("saltation", 0.004, 0.25)):
        t = n["threshold"].get(regime)
        if t is None:
            add(1, f"Theta_t = {ref} ({regime}), within {tol:.0%}", "n/a", "", "not measured",
                "no threshold ladder in the manifest")
            continue
        v, se = t["theta_t"], t["theta_t_se"]
        sysv = t.get("theta_t_systematic")
        ok = abs(v - ref) <= tol * ref
        add(1, f"Theta_t = {ref} ({regime}), within {tol:.0%}", fmt(v, None, 4),
            f"{se:.2g} (stat), {fmt(sysv, None, 2)} (Q vs M_moving)", _verdict(ok),
            f"{t['dir']}: {t['fit']['load']} over {t['fit']['rungs']} rungs with N_fly >= "
            f"{t.get('min_flying', 'n/a')}")


def _rows_p_coll(salt, bed, add):
    """2, 3: P^coll over the whole column."""
    sel = [r for r in salt if r["theta_ratio"] and 2 <= r["theta_ratio"] <= 4]
    for r in sel:
        v, se = r["p_coll_all"], r["p_coll_all_se"]
        ok = None if v is None else 0.45 - 2 * (se or 0) <= v <= 0.55 + 2 * (se or 0)
        add(2, "P^coll (whole column) in 45-55 % (saltation, 2-4 Theta_t)", fmt(v), fmt(se),
            _verdict(ok), f"{r['label']}; z - z0 >= -4 d: {fmt(r['p_coll_m4'], r['p_coll_m4_se'])}")
    if not sel:
        add(2, "P^coll in 45-55 % (saltation)", "n/a", "", "not measured", "no saltation run")
    if bed and salt:
        bmax = max(r["p_coll_all"] for r in bed)
        smin = min(r["p_coll_all"] for r in salt)
        add(3, "P^coll significantly less in bedload", f"bedload max {bmax:.3f}, saltation min "
            f"{smin:.3f}", "", _verdict(bmax < smin - 0.05),
            f"{_run_names(bed)} / {_run_names(salt)}")
    else:
        add(3, "P^coll significantly less in bedload", "n/a", "", "not measured",
            "needs both regimes")


def _rows_dissipation(salt, bed, add):
    """4: which dissipation dominates; 5: Gamma^coll_ii's maximum below the bed surface."""
    for r in salt:
        v = r["coll_gt_drag_bed"]
        add(4, "saltation: Gamma^coll_ii > Gamma^drag_ii within and slightly above the bed",
            f"{fmt(v)} of the bins at -2..2 d", "", _verdict(None if v is None else v > 0.5),
            r["label"])
    for r in bed:
        v = r["coll_gt_drag_layer"]
        add(4, "bedload: Gamma^drag_ii > Gamma^coll_ii almost everywhere in the layer",
            f"coll > drag in {fmt(v)} of the bins at 0..z90 = {fmt(r['z90'])} d", "",
            _verdict(None if v is None else v < 0.2), r["label"])
    for r in salt + bed:
        v = r["coll_local_max_z"]
        ms = ", ".join(f"{m:.2f}" for m in r["coll_local_maxima"]) or "none"
        add(5, "Gamma^coll_ii local maximum at -4 .. -3 d (the paper: an artefact of its forced "
            "bottom)", f"local maxima of the 1 d running mean at {ms} d", "",
            _verdict(v is not None), r["label"])


def _rows_heat_flux(salt, bed, add):
    """6: collisional against kinetic heat flux; 7: dq_zii/dz and dT/dz."""
    for r in salt:
        v = r["q_coll_over_kin"]
        add(6, "saltation: collisional q much smaller than kinetic", f"abs(q_c) / abs(q_k) = {fmt(v)}",
            "", _verdict(None if v is None else v < 0.5), r["label"])
    for r in bed:
        v = r["q_coll_over_kin"]
        add(6, "bedload: collisional q much larger than kinetic", f"abs(q_c) / abs(q_k) = {fmt(v)}", "",
            _verdict(None if v is None else v > 2), r["label"])
    for r in salt:
        v = r["dq_positive_layer"]
        h = r["dT_high_over_max"]
        add(7, "saltation: dq_zii/dz > 0 over most of the transport layer",
            f"dq/dz > 0 in {fmt(v)} of the bins at 0..{fmt(r['z90'])} d (90 % of the mass above "
            "1 d)", "", _verdict(None if v is None else v > 0.5), r["label"])
        add(7, "saltation: dT/dz -> 0 at large heights",
            f"mean abs(dT/dz) over z90/2..z90 / its maximum = {fmt(h)}", "",
            _verdict(None if h is None else h < 0.1), r["label"])
    for r in bed:
        v = r["dq_near_d"]
        zc = r["dT_sign_change_z"]
        add(7, "bedload: dq_zii/dz < 0 at z ~ d, dT/dz changes sign there",
            f"dq/dz at 0.5-1.5 d = {fmt(v)}; dT/dz sign change at {fmt(zc)} d", "",
            _verdict(None if v is None else v < 0 and zc is not None and 0 <= zc <= 2),
            r["label"])


def _rows_bed_ratios(salt, bed, add):
    """8: <v_x>/sqrt(T) and R, bedload against saltation (only with both regimes)."""
    if salt and bed:
        for key, name in (("vx_over_sqrtT", "<v_x>/sqrt(T)"), ("R", "R")):
            b = min(r[key] for r in bed if r[key] is not None)
            s_ = max(r[key] for r in salt if r[key] is not None)
            add(8, f"{name} much larger in bedload (near and within the bed, -1..1 d)",
                f"bedload min {b:.3g}, saltation max {s_:.3g}", "", _verdict(b > 2 * s_),
                f"{_run_names(bed)} / {_run_names(salt)}")


def _rows_saltation_stresses(salt, add):
    """9-11: saltation's T_xx/T_zz, Gamma^coll_zz against Gamma^coll_ii, gamma(z) at the bed."""
    for r in salt:
        v = r["txx_tzz"]
        add(9, "saltation: T_xx/T_zz > 1", fmt(v), "", _verdict(None if v is None else v > 1),
            r["label"])
    for r in salt:
        a, b = r["coll_zz_int"], r["coll_ii_int"]
        add(10, "saltation: Gamma^coll_zz < 0 while Gamma^coll_ii > 0 (z >= 0)",
            f"int Gamma^coll_zz = {fmt(a)}, int Gamma^coll_ii = {fmt(b)} (g~ U rho_p)", "",
            _verdict(None if a is None or b is None else a < 0 < b), r["label"])
    for r in salt:
        v, se = r["gamma_z_0_1"], r["gamma_z_0_1_se"]
        add(11, "saltation: gamma(z) > 0 near the bed (0-1 d)",
            f"{fmt(v, se)} g~U; 1-2 d {fmt(r['gamma_z_1_2'], r['gamma_z_1_2_se'])}; 2-4 d "
            f"{fmt(r['gamma_z_2_4'], r['gamma_z_2_4_se'])}; E3 P(>z)/M(>z) at 0-1 d "
            f"{fmt(r['gamma_e3_0_1'], r['gamma_e3_0_1_se'])}", "",
            _verdict(None if v is None else v > 0), r["label"])


def _rows_gamma13_and_drag(salt, bed, add):
    """12: gamma(13d) near threshold (the saltation run of lowest Theta/Theta_t); 13: the
    experiments' result, not the DEM's; 14: drag acceleration and slip velocity."""
    low = sorted([r for r in salt if r["theta_ratio"]], key=lambda r: r["theta_ratio"])
    if low:
        r = low[0]
        v, se = r["gamma13_mass"], r["gamma13_mass_se"]
        ok = None if v is None or se is None else v + 1.96 * se < 0
        add(12, "DEM gamma(13d +- 5d) negative near threshold",
            f"{fmt(v)} g~U, 95 % [{fmt(v - 1.96 * se)}, {fmt(v + 1.96 * se)}] (mass-weighted, "
            f"block SE)" if v is not None and se is not None else "n/a",
            fmt(se), _verdict(ok), r["label"])
    add(13, "experiments: gamma(13d +- 5d) > 0 near threshold; fine > coarse > DEM", "-", "",
        "not a DEM result", "splash compare (PTV)")
    for r in salt + bed:
        a, b = r["drag_accel_over_g"], r["slip_over_U"]
        ok = None if a is None or b is None else 0.1 <= abs(a) <= 10 and 0.1 <= abs(b) <= 10
        add(14, "drag acceleration ~ g~; fluid-particle velocity difference ~ sqrt(s g~ d)",
            f"drag/(m g~) = {fmt(a)}; <u - v_x> / U = {fmt(b)}", "", _verdict(ok), r["label"])


def _results_table(n, numbers_path, rows):
    """The title, where the numbers come from, and one line per result row."""
    lines = [f"# {n['title']}", "",
             f"Generated by `bench/seed_scorecard.py render {numbers_path}` from "
             f"`{n['manifest']}` (numbers in `{numbers_path}`).", "",
             "| # | paper (model.md 7.1) | measured | se | verdict | runs |",
             "|---|---|---|---|---|---|"]
    for num, target, measured, se, v, src in rows:
        lines.append(f"| {num} | {target} | {measured} | {se} | {v} | {src} |")
    return lines


def _runs_table(runs):
    """Closures of every run: its settings, Q and M_moving against model.md 7.3, and its checks."""
    lines = ["", "## Runs", "",
             "| run | s | Theta/Theta_t | steady | N_fly | Q (x 7.3) | M_moving (x 7.3) | T1 | T2 "
             "| T3 | E1* | E2* | E2[c]* | health |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        c = r["closures"]
        qr = r["Q"] / r["Q_reference"] if r.get("Q_reference") else None
        mr = r["M_moving"] / r["M_moving_reference"] if r.get("M_moving_reference") and \
            r.get("M_moving") is not None else None
        pct = lambda x: "n/a" if x is None else f"{100 * x:.2f} %"
        lines.append(
            f"| {r['label']} | {r['s']:g} | {fmt(r['theta_ratio'])} | {r['steady']} | "
            f"{fmt(r.get('N_fly'))} | {fmt(r['Q'], r['Q_se'])} ({fmt(qr, None, 2)}) | "
            f"{fmt(r['M_moving'], r['M_moving_se'])} ({fmt(mr, None, 2)}) | {pct(c['T1'])} | "
            f"{pct(c['T2'])} | {pct(c['T3'])} | {pct(c['E1'])} | {pct(c['E2'])} | "
            f"{pct(c['E2c'])} | {'; '.join(r['health']) or 'all checks passed'} |")
    lines += ["", "Tolerances: T1-T3 2 %, E1*-E2[c]* (beyond 3 block SE, over the peak flux) 5 %. "
              "M_moving within 30 % of (Theta - Theta_t)/0.63 in both regimes; Q within a factor "
              "2 of model.md 7.3 at s = 2000 only (7.3 revision 2).", ""]
    return lines


def render(numbers_path, out_path):
    """The scorecard's Markdown: one row per result and run, then the runs' own checks."""
    with open(numbers_path) as f:
        n = json.load(f)
    salt = [r for r in n["runs"] if r["s"] >= 100]
    bed = [r for r in n["runs"] if r["s"] < 100]
    rows = []

    def add(num, target, measured, se, verdict, source):
        rows.append((num, target, measured, se, verdict, source))

    _rows_thresholds(n, add)
    _rows_p_coll(salt, bed, add)
    _rows_dissipation(salt, bed, add)
    _rows_heat_flux(salt, bed, add)
    _rows_bed_ratios(salt, bed, add)
    _rows_saltation_stresses(salt, add)
    _rows_gamma13_and_drag(salt, bed, add)
    lines = _results_table(n, numbers_path, rows) + _runs_table(n["runs"])
    with open(out_path, "w") as f:
        f.write("\n".join(lines))


# ---------------------------------------------------------------------------------------------
# compare: two runs of the numbers file, observable by observable (issue 25 item 4: the bed depth)

PAIRS = [
    ("Q", "Q_se", "Q (rho_p d U)"),
    ("M_moving", "M_moving_se", "M_moving (rho_p d)"),
    ("p_coll_all", "p_coll_all_se", "P^coll, whole column"),
    ("p_coll_m4", "p_coll_m4_se", "P^coll, z - z0 >= -4 d"),
    ("gamma13_mass", "gamma13_mass_se", "gamma(13d +- 5d), mass-weighted (g~ U)"),
    ("gamma13_number", "gamma13_number_se", "gamma(13d +- 5d), number-weighted (g~ U)"),
    ("gamma_z_0_1", "gamma_z_0_1_se", "gamma(z), 0-1 d (g~ U)"),
    ("gamma_z_1_2", "gamma_z_1_2_se", "gamma(z), 1-2 d (g~ U)"),
]


def compare(numbers_path, a, b, out_path):
    with open(numbers_path) as f:
        n = json.load(f)
    runs = {r["label"]: r for r in n["runs"]}
    ra, rb = runs[a], runs[b]
    lines = [f"| observable | {a} | {b} | difference / combined se |", "|---|---|---|---|"]
    for k, e, name in PAIRS:
        va, vb, ea, eb = ra.get(k), rb.get(k), ra.get(e), rb.get(e)
        z = None
        if None not in (va, vb, ea, eb) and (ea**2 + eb**2) > 0:
            z = (vb - va) / math.sqrt(ea**2 + eb**2)
        lines.append(f"| {name} | {fmt(va, ea, 4)} | {fmt(vb, eb, 4)} | {fmt(z, None, 2)} |")
    text = "\n".join(lines) + "\n"
    if out_path:
        with open(out_path, "w") as f:
            f.write(text)
    print(text, end="")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("extract")
    e.add_argument("manifest")
    e.add_argument("-o", "--output", required=True)
    r = sub.add_parser("render")
    r.add_argument("numbers")
    r.add_argument("-o", "--output", required=True)
    c = sub.add_parser("compare")
    c.add_argument("numbers")
    c.add_argument("label_a")
    c.add_argument("label_b")
    c.add_argument("-o", "--output")
    a = ap.parse_args()
    if a.cmd == "extract":
        extract(a.manifest, a.output)
    elif a.cmd == "render":
        render(a.numbers, a.output)
    else:
        compare(a.numbers, a.label_a, a.label_b, a.output)


if __name__ == "__main__":
    sys.exit(main())
