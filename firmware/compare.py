#!/usr/bin/env python3
"""Compare the firmware's output (QEMU, float or double) with the host's double reference.

Each line "key 0x<bits> <decimal>" carries the exact IEEE value in its bits (8 hex digits: float, 16: double).
Tolerances (|fw - ref| <= abs_tol + rel_tol * |ref|):
  double image: 1e-12 absolute + 1e-12 relative on every value (the same IEEE double arithmetic on both sides;
                only libm's sin/cos/acos/sqrt may differ in the last bits between newlib and glibc).
  float image:  angles and h (theta, h, h_min, h_max, margin, reach ends, bounds): 1e-4 rad (1e-4 for h);
                rates (theta0_dot, q_dot): 1e-4 rad/s; torques: 1e-4 N m + 1e-3 relative;
                alpha: 1e-6 relative (single roundings of Table 1 arithmetic);
                b0..b4 (powers of w, ill-conditioned: b0 ~ 39 is a sum of terms ~ 1e2): 1e-4 relative;
                min_T, topt_T (durations under joint limits, s): 1e-4 relative (test_limits' float tolerance);
                min_T_bound, topt_T_bound (which bound sets them, an index): exact.
                Not compared for float: reach_lo_b4, reach_hi_b4 (a b4 that reaches each end: the feasible b4
                window shrinks to a point there like the square root of the distance to the end, and the core takes
                its midpoint 1e-7 of the interval width inside, so in float it is set by rounding; measured 7 %
                apart from double). The ends themselves (reach_lo, reach_hi) are compared.
Exit status 0 when every key of the reference is present and within tolerance, 1 otherwise.
"""
import struct
import sys


def parse(path):
    values, text = {}, []
    with open(path, errors="replace") as f:
        for line in f:
            parts = line.split()
            # keys may contain one space ("t=2.5 theta0"): the value field is the one starting with 0x
            idx = next((i for i, p in enumerate(parts) if p.startswith("0x") and len(p) in (10, 18)), None)
            if idx is None:
                text.append(line.rstrip("\n"))
                continue
            key = " ".join(parts[:idx])
            h = parts[idx][2:]
            if len(h) == 16:
                v = struct.unpack(">d", bytes.fromhex(h))[0]
            else:
                v = struct.unpack(">f", bytes.fromhex(h))[0]
            values[key] = v
    return values, text


def tolerance(key, is_float):
    if not is_float:
        return (0.0, 0.0) if key.endswith("_bound") else (1e-12, 1e-12)
    name = key.split()[-1]
    if name.startswith("alpha"):
        return 0.0, 1e-6
    if name in ("b0", "b1", "b2", "b3", "b4"):
        return 0.0, 1e-4
    if name in ("reach_lo_b4", "reach_hi_b4"):
        return None
    if name in ("min_T", "topt_T"):
        return 0.0, 1e-4
    if name.endswith("_bound"):
        return 0.0, 0.0
    if name.startswith("tau"):
        return 1e-4, 1e-3
    return 1e-4, 0.0  # angles (rad), h, margin, rates (rad/s), interval ends and bounds (rad)


def main():
    if len(sys.argv) != 4 or sys.argv[3] not in ("float", "double"):
        sys.exit("usage: compare.py REFERENCE.txt FIRMWARE.txt float|double")
    ref, _ = parse(sys.argv[1])
    fw, fw_text = parse(sys.argv[2])
    is_float = sys.argv[3] == "float"
    bad, worst, skipped = 0, {}, 0
    if "done" not in fw_text:
        print("firmware did not finish (no 'done' line):", *fw_text[-5:], sep="\n  ")
        bad += 1
    for key, r in ref.items():
        if key not in fw:
            print(f"MISSING {key}")
            bad += 1
            continue
        tol = tolerance(key, is_float)
        if tol is None:
            skipped += 1
            print(f"  (not compared) {key}: firmware {fw[key]:.9g} host {r:.9g}")
            continue
        a, rel = tol
        err = abs(fw[key] - r)
        lim = a + rel * abs(r)
        cls = key.split()[-1]
        if err / (lim if lim > 0 else 1) > worst.get(cls, (0, 0, 0))[0]:
            worst[cls] = (err / (lim if lim > 0 else 1), err, key)
        if not err <= lim:
            print(f"DIFFERS {key}: firmware {fw[key]!r} host {r!r} |diff| {err:.3g} > {lim:.3g}")
            bad += 1
    print(f"{sys.argv[3]} image vs host double: {len(ref) - skipped} values compared, {bad} outside tolerance")
    identical = sum(1 for k, r in ref.items() if k in fw and struct.pack(">d", fw[k]) == struct.pack(">d", r))
    print(f"  {identical} of {len(ref)} values bit-identical to the host's")
    for cls, (ratio, err, key) in sorted(worst.items()):
        print(f"  {cls:12s} max |diff| {err:.3g} ({ratio:.2g} of its tolerance, at {key})")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
