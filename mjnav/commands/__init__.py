"""The ``mjnav`` subcommands beyond ``scenes``: demo, gallery, record and bench.

Only this package and ``mjnav.cli`` may import ``agents`` or ``viz``, and only inside the
command functions, so that ``import mjnav`` never needs torch or Rerun.
"""
