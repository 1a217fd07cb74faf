# The reduce module: not built yet (see its issue).
