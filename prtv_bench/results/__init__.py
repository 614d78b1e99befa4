"""Results folders: Table I and the checks (:mod:`.tables`), writing and reading the folder
(:mod:`.folder`)."""
