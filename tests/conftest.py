import os

os.environ.setdefault("MPLBACKEND", "Agg")
# the suite tests the pure-Python loop, the reference (bit-identity with the frozen loop, the
# Gymnasium environment against impctl run, ...); tests/test_kernel.py switches the compiled kernel
# on per test and compares it with this path
os.environ["IMPCTL_KERNEL"] = "0"
