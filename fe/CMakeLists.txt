# The fe module: not built yet (see its issue).
