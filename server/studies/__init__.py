"""Studies: the researcher's studies, each a row with its kind, protocol and status (docs/studies.md)."""
