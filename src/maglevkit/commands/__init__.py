"""Subcommands of ``maglev``: one module each, registered in :data:`maglevkit.cli.COMMANDS`."""
