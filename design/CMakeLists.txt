# The design module: not built yet (see its issue).
