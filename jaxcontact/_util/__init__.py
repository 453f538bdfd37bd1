"""The leaves: validation, files and bundled data, padding and casting, powers, lookups. Nothing
here imports from the rest of jaxcontact."""
