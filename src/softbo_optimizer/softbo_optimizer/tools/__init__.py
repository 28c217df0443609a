"""Command-line tools over recorded bags: `replay` and `report`."""
