"""One module per ``torque-observer`` subcommand: ``add_arguments(parser)`` and ``run(args)``."""
