"""The ``dd2lm`` command: one console script, one module per subcommand group."""
