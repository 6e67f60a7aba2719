"""One policy class per task, built from perception, behavior, planning and control, plus the
baselines. Import the module you need; this package imports nothing (it must stay sim-free)."""
