"""What each notebook must record at scale="ci": (key, op, value) or (key, callable, None)."""


def _slopes_ok(s):
    """stretch-dominated slopes ~1, bending-dominated ~2"""
    bending = {"sc_C44", "bcc_E1"}
    return all(abs(v - (2.0 if k in bending else 1.0)) < 0.03 for k, v in s.items())


EXPECTATIONS = {
    "00_quickstart": [
        ("n_preset_fields", ">=", 8),
        ("figures", "==", ["quickstart_voigt_order.png", "quickstart_voigt_order.pdf"]),
    ],
    "01_homogenization": [
        ("slopes", _slopes_ok, None),
        ("sc_C11_over_rho", lambda v: abs(v - 1 / 3) < 1e-12, None),
        ("octet_affine_rel_error", "<", 1e-3),
        ("octant_vs_general_max_rel_diff", "<", 1e-10),
        # a correctness floor, not a speed claim (speed is reported by the benchmark)
        ("bench", lambda b: b["trusses_per_s"] > 0 and b["count"] >= 100, None),
    ],
}
