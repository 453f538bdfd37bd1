"""The `jaxcontact` command line: one module per command (`demo`, `fit`, `generate`, `curve`,
`reproduce`, `tables`, `identifiability`), what they share in `common`, and the parser and `main` in
`main`. The command line owns its process: `main` enables float64 once, before any command runs."""

from .main import build_parser as build_parser, main as main

__all__ = ["build_parser", "main"]
