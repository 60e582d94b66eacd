"""What each notebook must record at scale="ci": (key, op, value) or (key, callable, None)."""

EXPECTATIONS = {
    "00_quickstart": [
        ("n_preset_fields", ">=", 8),
        ("figures", "==", ["quickstart_voigt_order.png", "quickstart_voigt_order.pdf"]),
    ],
}
