"""Policy level: memory, inverse models, the ask/tell simplex and the episodes that spend movements."""
