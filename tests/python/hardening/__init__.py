"""Helpers of the hardening tests (tests/python/test_hardening_*.py): a ctypes binding of the
FMI 2.0 C API of an FMU's shared library, the random-call fuzz driver, and C sources."""
