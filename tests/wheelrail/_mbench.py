"""Reader of CONTACT's reference outputs for the Manchester benchmark case A-2.2 (test helper)."""

from __future__ import annotations


def read_ref_out(path):
    """[(y_ws [mm], roll_ws [rad], [patch dicts with ycp_r, ycp_w, deltcp, zcp_w, fn, approach])] per case."""
    lines = path.read_text(errors="replace").splitlines()
    cases = []
    current = None
    i = 0
    while i < len(lines):
        s = lines[i].strip()
        if s.startswith("S_WS") and "Y_WS" in s:
            v = lines[i + 1].split()
            current = {"y_ws": float(v[1]), "z_ws": float(v[2]), "roll_ws": float(v[3]), "patches": []}
            cases.append(current)
        elif s.startswith("XCP(TR)") and current is not None:
            v = lines[i + 1].split()
            w = lines[i + 4].split()
            current["patches"].append({"ycp_tr": float(v[1]), "deltcp": float(v[3]), "ycp_r": float(v[4]),
                                       "ycp_w": float(w[1]), "zcp_w": float(w[2])})
        elif s.startswith("FN ") and current is not None and current["patches"]:
            v = lines[i + 1].split()
            current["patches"][-1]["fn"] = float(v[0])
        elif s.startswith("FN/G") and current is not None and current["patches"]:
            v = lines[i + 1].split()
            current["patches"][-1]["approach"] = float(v[3])
        i += 1
    return cases


