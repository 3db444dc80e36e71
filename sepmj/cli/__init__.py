"""The `sepmj` command line: one module per command; `sepmj.cli.main` is the entry."""
