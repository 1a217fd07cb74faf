# The runtime module: not built yet (see its issue).
