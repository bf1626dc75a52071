"""One module per ``symkin`` subcommand, each with ``add_args(parser)`` and ``run(args)``."""
