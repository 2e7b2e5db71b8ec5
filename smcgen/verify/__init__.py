"""Checks of a generated folder beyond the compile: libFuzzer (fuzz.py), Frama-C EVA (eva.py),
stack use and operation counts (bounds.py). docs/verification.md says what each proves."""
